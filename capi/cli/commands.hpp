#pragma once
// The CLI's subcommands. main.cpp parses arguments (CLI11) and calls these; each returns the exit
// code (0 ok, 1 failure) and throws isc3::Error for failures with a one-line message.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"

namespace isc3 {
struct EvalOutputs;
struct EvalResult;
}  // namespace isc3

namespace isc3::cli {

struct Global {
  std::string config_path;  // --config FILE (empty: defaults)
  bool progress = false;    // --progress: show progress even when stdout is not a terminal
  Config load_config() const;
};

struct DataGenerateArgs {
  std::string out_dir;
  std::optional<int64_t> samples;  // total (train + val + test); default from [data]
  std::optional<uint64_t> seed;
  std::optional<std::string> kind;  // text | shapes | gestures | mixed
  bool paper_size = false;          // 700 000 train / 60 000 val / 120 000 test
  double test_fraction = -1;        // <0: from [data]
  double val_fraction = -1;         // <0: from [data]
};
int data_generate(const Global& g, const DataGenerateArgs& a);
int data_stats(const Global& g, const std::vector<std::string>& files, bool json);
int data_resample(const Global& g, const std::string& in, const std::string& out, double rate_hz);

int config_defaults();
int config_check(const Global& g);

struct DemoArgs {
  std::string out_dir = "out/demo";
  std::optional<uint64_t> seed;
  bool quick = false;  // smaller data, for CI smoke runs
};
int demo(const Global& g, const DemoArgs& a);

// `isc3 train hr-madrl|case3|case5|case6|case7` (capi/cli/cmd_train_rl.cpp, docs/rl.md).
struct TrainRlArgs {
  std::string scheme;                  // hr-madrl | case3 | case5 | case6 | case7
  std::string out_dir;                 // default out/rl/<scheme>
  std::optional<int64_t> episodes;     // default [agents] episodes
  std::optional<uint64_t> seed;
  std::optional<std::string> trajectories;  // training data (default env.trajectories)
  int64_t checkpoint_every = 10;
  bool fresh = false;                  // ignore an existing checkpoint
  std::optional<double> target_dc;     // [agents] target_dc (the rate knob)
  std::optional<std::string> target_dc_mode;  // [agents] target_dc_mode: cap | set
  std::optional<double> send_temperature;     // [agents] send_temperature (the soft send)
  std::optional<int64_t> gain_hold;           // [agents] gain_hold (a gain decision that lasts)
  int eval_episodes = 4;               // per PSNR after training; 0: no evaluation
  std::string eval_trajectories;       // held-out data (default: the training source)
  std::vector<double> eval_psnr{20.0, 30.0};
};
int train_rl(const Global& g, const TrainRlArgs& a);

// `isc3 train sfe` / `isc3 train sfr`: the semantic modules (docs/si.md).
struct TrainSiArgs {
  std::string data_dir;             // dataset with train/ and test/ (isc3 data generate)
  std::string out;                  // model file; checkpoint at out + ".ckpt", curve at *.loss.csv
  std::optional<uint64_t> seed;
  std::optional<int64_t> steps;     // default [sfe] / [sfr] steps
  int64_t stop_after = 0;           // stop after this many steps (checkpointed), to resume later
  bool restart = false;             // ignore an existing checkpoint
  bool plot = false;                // PNG of the loss curve
  bool no_eval = false;             // sfr: skip the horizon table
  std::string init;                 // sfr: start from this model's weights (fine-tuning)
};
int train_sfe(const Global& g, const TrainSiArgs& a);
int train_sfr(const Global& g, const TrainSiArgs& a);

// `isc3 eval`, `isc3 report`, `isc3 sweep`, `isc3 train scpc|semccc`, `isc3 baselines`
// (capi/cli/cmd_eval.cpp, cmd_report.cpp, cmd_sweep.cpp, cmd_baselines.cpp; docs/baselines.md,
// docs/results.md, docs/cluster.md).
struct EvalArgs {
  std::string schemes = "all";            // comma list (scheme parameters: name:k=v,k2=v2) or "all"
  std::string psnr = "10,20,30,40,50";    // dB, comma list
  std::vector<std::string> trajectories;  // CSV files or directories
  int seeds = 1;
  std::string out = "results.csv";        // also <stem>.summary.csv (and <stem>.tuning.csv)
  int64_t slots = -1;                     // per episode; <0 [episode] length_slots, 0 whole file
  std::string models_dir;                 // default assets/models
  int threads = 1;
  std::optional<uint64_t> seed;
  std::string traces_dir;                 // per-slot traces of seed 0, trajectory 0 at trace_psnr
  double trace_psnr = 20;
  std::string tune, tune_param, tune_values;  // tuning mode: one scheme, one parameter, its values
  bool strict = false;                    // unavailable learned schemes are an error
  std::string power;                      // per_packet | average (the energy view); empty: the config's
  std::string commit = "previous";        // the energy view's commitment: previous | fixed
};
int eval(const Global& g, const EvalArgs& a);
struct ReportArgs {
  std::string results, out_dir, models_dir, traces_dir, tuning, bound;
};
int report(const Global& g, const ReportArgs& a);
std::string make_report(const ReportArgs& a);  // returns report.md's path; throws isc3::Error
int sweep(const Global& g, const std::string& sweep_path);
// Shared by eval and sweep (cmd_eval.cpp).
std::vector<std::string> split_list(const std::string& s);  // comma list; "name:k=v,k2=v2" stays one item
std::vector<double> parse_numbers(const std::string& s, const std::string& what);
void print_eval_outputs(const EvalOutputs& o, const EvalResult& res, const std::string& tune_param);
struct TrainBaselineArgs {
  std::string scheme;  // scpc | semccc
  std::string data_dir, out;
  std::optional<uint64_t> seed;
  std::optional<int64_t> steps;
};
int train_baseline(const Global& g, const TrainBaselineArgs& a);
int baselines_list();
int curve_bands(const std::vector<std::string>& curve_files);  // `isc3 curve`: agents/curve_bands.hpp

struct CriticArgs {
  std::string run_dir;
  std::string scheme = "hr-madrl";
  std::optional<std::string> trajectories;
  std::string psnr = "10,20,30,40,50";
  int episodes = 3;
};
int critic_probe(const Global& g, const CriticArgs& a);  // `isc3 critic`: agents/critic_probe.hpp

struct SendMapArgs {
  std::string policy;
  std::string psnr = "20,40";
  std::string m = "-1,-0.5,0,0.5,1,2";
  std::string tau = "0,1,2,3,5,7,10,20,40";
  std::string e_skip = "0,2,4,6,8,10,12,16,20,24,28,32,40,48,64";
};
int send_map(const Global& g, const SendMapArgs& a);  // `isc3 sendmap`: agents/send_map.hpp

}  // namespace isc3::cli
