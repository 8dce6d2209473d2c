#pragma once
// `isc3 sweep`: a training grid and an evaluation grid from a TOML file, dealt across processes (MPI
// ranks). Ranks exchange plain text; the transport (MPI) is the CLI's, the grid logic and the merge
// are here. Docs: docs/cluster.md.
//
//   config = "eval.toml"          # optional: the run's configuration
//   schemes = ["case1", "kalman", "all"]
//   psnr_db = [10, 20, 30]
//   trajectories = ["data/test"]
//   seeds = 2   slots = 1200   models = "assets/models"   out = "results.csv"   threads = 1
//   seed = 1    traces = "traces"   trace_psnr = 20
//   power = "average"   commit = "previous"   # the energy view (agents/evaluation.hpp); default: the config's
//   [tune]  scheme = "deadband_hold"  param = "k"  values = [0.01, 0.02]
//   [train] schemes = ["hr-madrl", "case3"]  seeds = [1, 2, 3]  trajectories = "data/train"
//   [train.seeds_of] hr-madrl = [1, 2, 3, 4, 5]   (a scheme's own seeds)
//           out = "runs"  episodes = 2000  checkpoint_every = 10
//   [train.variants.slow]  "agents.eps_decay" = 0.001
// Relative paths are relative to the sweep file.
//
// Training grid: the runs (variant, scheme, seed) in that order, run i on rank i % n, each in
// <out>/[<variant>/]<scheme>/seed<S>/ and trained by HrMadrlTrainer from its own checkpoint (a
// finished run, run_finished(), is skipped; an unfinished one resumes). Evaluation grid: the file's
// schemes, then every trained run as its scheme with its run directory as models directory, labelled
// [<variant>/]<scheme>/seed<S>; rank r of n runs the tasks r, r + n, ... (agents/evaluation.hpp: any
// split gives the same rows). The transport: every rank reads the file, calls train_share(rank, n),
// waits for all ranks (a barrier), calls run_evaluation(request, rank, n) and sends rank_payload();
// rank 0 calls merge_rank_payloads() and write_eval_outputs() with the grid's runs.
#include <string>
#include <vector>

#include "agents/evaluation.hpp"
#include "agents/hr_madrl_trainer.hpp"

namespace isc3 {

// One key of a config variant: a dotted config key and its TOML value, set with Config::set.
struct ConfigSetting {
  std::string key, value;
  std::string where;  // "sweep.toml:12: [train.variants.NAME]" for messages
};
struct TrainVariant {
  std::string name;
  std::vector<ConfigSetting> settings;
};

struct TrainRun {
  std::string variant;  // empty without variants
  Scheme scheme = Scheme::HrMadrl;
  uint64_t seed = 0;
  std::string dir;      // <out>/[<variant>/]<scheme>/seed<S>
  std::string group() const;  // [<variant>/]<scheme>
  std::string label() const;  // [<variant>/]<scheme>/seed<S>: the scheme column of its results rows
};

struct TrainGrid {
  std::vector<Scheme> schemes;
  std::vector<uint64_t> seeds;
  std::vector<std::pair<Scheme, std::vector<uint64_t>>> seeds_of;  // [train.seeds_of]: a scheme's own seeds
  const std::vector<uint64_t>& seeds_for(Scheme s) const;          // seeds_of's, else seeds
  std::string trajectories;  // env.trajectories of every run ("synthetic", a CSV file or a directory)
  std::string out;           // the runs directory
  int64_t episodes = -1;     // <0: [agents] episodes
  int64_t checkpoint_every = 10;
  std::vector<TrainVariant> variants;
  std::vector<TrainRun> runs() const;  // variant, scheme, seed: the last fastest
};

// A run's configuration: the base, its variant's settings, seed = the run's seed, the grid's
// trajectories, PSNR drawn from the training range (as `isc3 train`); validated.
Config train_run_config(const Config& base, const TrainGrid& grid, const TrainRun& run);
TrainerOptions train_run_options(const TrainGrid& grid, const TrainRun& run);

// Trains the runs i with i % stride == offset (rank offset of stride), skipping finished ones; a line
// per run start and finish on stderr naming `who` (e.g. "sweep rank 1/4"), the run and the time.
struct TrainShare {
  int64_t trained = 0;  // runs trained (or resumed) to their end here
  int64_t skipped = 0;  // runs found finished
};
TrainShare train_share(const Config& base, const TrainGrid& grid, size_t offset, size_t stride, const std::string& who);

struct SweepSpec {
  std::string config_path;   // empty: the caller's configuration
  EvalRequest request;       // everything but request.cfg, which the caller loads (config_path)
  bool has_seed = false;     // the file sets `seed` (then request.cfg.seed = seed after loading)
  uint64_t seed = 0;
  std::string out = "results.csv";
  std::string tune, tune_param;
  std::vector<double> tune_values;
  bool has_train = false;    // a [train] table: train first, then evaluate every run as well
  TrainGrid train;
};
// Throws isc3::Error naming the file, the line and the key.
SweepSpec read_sweep_file(const std::string& path);

// "all" expands to every scheme of the catalogue (agents/schemes.hpp).
std::vector<std::string> expand_scheme_names(const std::vector<std::string>& names);

// One rank's rows as text for rank 0 (a CSV line per row; a failed rank sends "!" and its message).
std::string rank_payload(const std::vector<EvalRow>& rows, const std::string& error);
// Rank 0: every rank's payload, in rank order, back into the grid's task order. Throws with the first
// failed rank's message, or if a rank returned too few rows.
std::vector<EvalRow> merge_rank_payloads(const std::vector<std::string>& payloads);

// Results over training seeds: per (run group, PSNR) in the rows' first-appearance order, each
// seed's mean DC and S_e over its rows, then the mean with a Student-t 95 % interval over seeds
// (mean_ci), the min and the max. Rows of other schemes are left out.
struct SeedSummaryRow {
  std::string group;  // [<variant>/]<scheme>
  double psnr_db = 0;
  MeanCi dc, se_mm;   // over seeds (n = the number of seeds)
  double dc_min = 0, dc_max = 0, se_min = 0, se_max = 0;
};
std::vector<SeedSummaryRow> summarize_over_seeds(const std::vector<EvalRow>& rows, const std::vector<TrainRun>& runs);
std::string seeds_csv(const std::vector<SeedSummaryRow>& s);

// What eval and sweep write once the rows exist: <out>, <stem>.summary.csv, when tuning
// <stem>.tuning.csv, and with trained runs <stem>.seeds.csv (each atomic).
struct EvalOutputs {
  std::string results, summary, tuning, seeds;  // paths (tuning, seeds empty unless tuned, trained)
  std::vector<SummaryRow> summary_rows;
  std::vector<TunePoint> tune_points;
  std::vector<SeedSummaryRow> seed_rows;
};
EvalOutputs write_eval_outputs(const std::string& out, const std::vector<EvalRow>& rows, const std::string& tune = "",
                               const std::string& tune_param = "", const std::vector<double>& tune_values = {},
                               const std::vector<TrainRun>& runs = {});

}  // namespace isc3
