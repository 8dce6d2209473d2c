// isc3: the command-line tool. Exit codes: 0 success, 1 failure, 2 bad usage; errors are one line.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "capi/cli/commands.hpp"
#include "capi/cli/simulate.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "isc3_paths.hpp"

using namespace isc3;

int main(int argc, char** argv) {
  CLI::App app{"isc3: teleoperation with semantic communication (ISC3) - data, training, evaluation, rendering"};
  app.set_version_flag("--version", std::string("isc3 ") + ISC3_VERSION_STRING);
  app.require_subcommand(1);
  cli::Global g;
  app.add_option("--config", g.config_path, "TOML configuration file (see `isc3 config --defaults`)")->check(CLI::ExistingFile);
  app.add_flag("--progress", g.progress, "show progress lines even when stdout is not a terminal");

  // config
  auto* config = app.add_subcommand("config", "print or check the configuration");
  bool defaults = false, check = false;
  config->add_flag("--defaults", defaults, "print the full default configuration as TOML");
  config->add_flag("--check", check, "validate the file given with --config and print it resolved");

  // data
  auto* data = app.add_subcommand("data", "operator trajectories: generate synthetic data, statistics");
  data->require_subcommand(1);
  auto* gen = data->add_subcommand("generate", "write a synthetic operator dataset (train/, val/ and test/ CSV files)");
  cli::DataGenerateArgs ga;
  gen->add_option("--out", ga.out_dir, "output directory")->required();
  gen->add_option("--samples", ga.samples, "total samples, train + val + test (default: [data] train_samples + val_samples + test_samples)")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000000}));
  gen->add_option("--seed", ga.seed, "seed (default: the config's seed)");
  gen->add_option("--kind", ga.kind, "what the operator draws")->check(CLI::IsMember({"text", "shapes", "gestures", "mixed"}));
  gen->add_flag("--paper-size", ga.paper_size, "the paper's size: 700 000 train + 60 000 val + 120 000 test samples");
  gen->add_option("--test-fraction", ga.test_fraction, "share of samples in test/ (default: from [data])")
      ->check(CLI::Range(0.0, 0.9));
  gen->add_option("--val-fraction", ga.val_fraction, "share of samples in val/ (default: from [data])")
      ->check(CLI::Range(0.0, 0.9));
  auto* stats = data->add_subcommand("stats", "statistics of trajectory CSV files (t,x,y,z in s and Touch mm)");
  std::vector<std::string> stat_files;
  bool stats_json = false;
  stats->add_option("files", stat_files, "CSV files or directories")->required();
  stats->add_flag("--json", stats_json, "print JSON instead of a table");

  auto* resample = data->add_subcommand("resample", "resample a recording to the slot rate (cubic interpolation)");
  std::string rs_in, rs_out;
  double rs_rate = 120.0;
  resample->add_option("in", rs_in, "input CSV (t,x,y,z)")->required()->check(CLI::ExistingFile);
  resample->add_option("out", rs_out, "output CSV")->required();
  resample->add_option("--rate", rs_rate, "output rate (Hz)")->capture_default_str()->check(CLI::Range(1.0, 100000.0));

  // demo: the main job
  auto* demo = app.add_subcommand("demo", "the main job on built-in defaults: data, models, evaluation, pictures");
  cli::DemoArgs da;
  demo->add_option("--out", da.out_dir, "output directory")->capture_default_str();
  demo->add_option("--seed", da.seed, "seed (default: the config's seed)");
  demo->add_flag("--quick", da.quick, "a small run (for smoke tests)");

  // train: reinforcement learning of the agents (docs/rl.md)
  auto* train = app.add_subcommand("train", "train models: the HR-MADRL agents and the learned baselines");
  train->require_subcommand(1);
  cli::TrainRlArgs ta;
  std::vector<CLI::App*> train_rl_cmds;
  for (const char* scheme : {"hr-madrl", "case3", "case5", "case6", "case7"}) {
    auto* t = train->add_subcommand(scheme, std::string("reinforcement learning (paper Algorithm 3) of ") + scheme);
    t->add_option("--config", g.config_path, "TOML configuration file")->check(CLI::ExistingFile);
    t->add_option("--out", ta.out_dir, "output directory (default out/rl/<scheme>)");
    t->add_option("--episodes", ta.episodes, "episodes (default [agents] episodes)")->check(CLI::Range(int64_t{1}, int64_t{10000000}));
    t->add_option("--seed", ta.seed, "seed (default: the config's seed)");
    t->add_option("--trajectories", ta.trajectories, "training trajectories: \"synthetic\", a CSV file or directory");
    t->add_option("--checkpoint-every", ta.checkpoint_every, "episodes between checkpoints")->check(CLI::Range(int64_t{1}, int64_t{1000000}));
    t->add_flag("--fresh", ta.fresh, "start over even if a checkpoint exists");
    t->add_option("--target-dc", ta.target_dc, "rate knob: duty cycle target of the update agent, met by a learned cost per send ([agents] target_dc)")
        ->check(CLI::Range(0.0, 1.0));
    t->add_option("--target-dc-mode", ta.target_dc_mode, "the knob's constraint: cap (DC <= D) or set (DC = D) ([agents] target_dc_mode)")
        ->check(CLI::IsMember({"cap", "set"}));
    t->add_option("--send-temperature", ta.send_temperature,
                  "T > 0: the update agent sends with probability sigmoid(dQ / T), by error diffusion ([agents] send_temperature)")
        ->check(CLI::Range(0.0, 10.0));
    t->add_option("--gain-hold", ta.gain_hold,
                  "N > 1: the learned gain agent decides every N slots and holds k ([agents] gain_hold)")
        ->check(CLI::Range(int64_t{1}, int64_t{1200}));
    t->add_option("--eval-episodes", ta.eval_episodes, "evaluation episodes per PSNR after training (0: none)")->check(CLI::Range(0, 100000));
    t->add_option("--eval-trajectories", ta.eval_trajectories, "held-out trajectories for the evaluation");
    t->add_option("--eval-psnr", ta.eval_psnr, "evaluation PSNRs in dB");
    t->callback([&ta, scheme] { ta.scheme = scheme; });
    train_rl_cmds.push_back(t);
  }
  // train sfe / sfr: the semantic modules (docs/si.md)
  cli::TrainSiArgs si;
  auto* train_sfe = train->add_subcommand("sfe", "train the SFE (MINE statistics network, paper Algorithm 1)");
  auto* train_sfr = train->add_subcommand("sfr", "train the SFR (LSTM encoder-decoder, paper Algorithm 2)");
  for (auto* t : {train_sfe, train_sfr}) {
    t->add_option("--config", g.config_path, "TOML configuration file")->check(CLI::ExistingFile);
    t->add_option("--data", si.data_dir, "dataset directory with train/ and test/ (isc3 data generate)")->required()->check(CLI::ExistingDirectory);
    t->add_option("--out", si.out, "output model file (.isc3nn)")->required();
    t->add_option("--seed", si.seed, "seed (default: the config's seed)");
    t->add_option("--steps", si.steps, "training steps (default [sfe]/[sfr] steps)")->check(CLI::Range(int64_t{1}, int64_t{100000000}));
    t->add_option("--stop-after", si.stop_after, "stop after this many steps of this run (checkpointed; rerun resumes)")->check(CLI::Range(int64_t{1}, int64_t{100000000}));
    t->add_flag("--restart", si.restart, "ignore an existing checkpoint");
    t->add_flag("--plot", si.plot, "write a PNG of the loss curve (scripts/plot_training.py)");
  }
  train_sfr->add_flag("--no-eval", si.no_eval, "skip the prediction-error table on the test split");
  train_sfr->add_option("--init", si.init, "start from this SFR model's weights (fine-tuning, e.g. with [sfr] closed_loop_fraction)")->check(CLI::ExistingFile);

  // eval / report / sweep / train scpc|semccc / baselines (capi/cli/cmd_*.cpp, docs/baselines.md)
  cli::EvalArgs ea;
  auto* eval = app.add_subcommand("eval", "evaluate schemes: one row per (scheme, PSNR, seed, trajectory), summary with 95 % CIs");
  eval->add_option("--schemes", ea.schemes, "comma list of schemes (isc3 baselines) or all")->capture_default_str();
  eval->add_option("--psnr", ea.psnr, "comma list of PSNRs in dB")->capture_default_str();
  eval->add_option("--trajectories", ea.trajectories, "trajectory CSV files or directories")->required();
  eval->add_option("--seeds", ea.seeds, "seeds per (scheme, PSNR, trajectory)")->check(CLI::Range(1, 100000))->capture_default_str();
  eval->add_option("--out", ea.out, "results CSV (also <stem>.summary.csv)")->capture_default_str();
  eval->add_option("--slots", ea.slots, "slots per episode (default [episode] length_slots; 0: whole files)");
  eval->add_option("--models", ea.models_dir, "models directory (default assets/models)");
  eval->add_option("--threads", ea.threads, "worker threads")->check(CLI::Range(1, 64));
  eval->add_option("--seed", ea.seed, "first seed (default: the config's seed)");
  eval->add_option("--traces", ea.traces_dir, "write per-slot traces (seed 0, first trajectory) at --trace-psnr here");
  eval->add_option("--trace-psnr", ea.trace_psnr, "PSNR of the traces in dB")->capture_default_str();
  eval->add_option("--tune", ea.tune, "tuning mode: sweep one parameter of this scheme (error versus DC curve)");
  eval->add_option("--param", ea.tune_param, "tuning: the parameter (e.g. k, delta, thr)");
  eval->add_option("--values", ea.tune_values, "tuning: comma list of values");
  eval->add_flag("--strict", ea.strict, "fail when a learned scheme's model files are missing");
  eval->add_option("--power", ea.power, "transmit power model (docs/env.md): per_packet (the paper) or average (the energy view); default: [channel] power_model")
      ->check(CLI::IsMember({"per_packet", "average"}));
  eval->add_option("--commit", ea.commit, "energy view: each episode commits to the scheme's DC of its previous episode, or to [channel] committed_dc (fixed)")
      ->check(CLI::IsMember({"previous", "fixed"}))->capture_default_str();
  cli::ReportArgs ra;
  auto* report = app.add_subcommand("report", "figures (PNG) and a Markdown report from a results CSV");
  report->add_option("--results", ra.results, "results CSV of isc3 eval or sweep")->required()->check(CLI::ExistingFile);
  report->add_option("--out", ra.out_dir, "output directory")->required();
  report->add_option("--models", ra.models_dir, "models directory with training curves (default assets/models)");
  report->add_option("--traces", ra.traces_dir, "trace directory of isc3 eval --traces (default <results dir>/traces)");
  report->add_option("--tuning", ra.tuning, "tuning CSV of isc3 eval --tune (error versus DC curve)");
  report->add_option("--bound", ra.bound, "receiver bound CSV of scripts/receiver_bound.py (the frontier figure)")->check(CLI::ExistingFile);
  std::string sweep_path;
  auto* sweep = app.add_subcommand("sweep", "run a sweep file's grid, split over MPI ranks (mpirun -np N isc3 sweep FILE)");
  sweep->add_option("file", sweep_path, "sweep TOML file (docs/cluster.md)")->required()->check(CLI::ExistingFile);
  cli::TrainBaselineArgs tb;
  std::vector<CLI::App*> train_baseline_cmds;
  for (const char* b : {"scpc", "semccc"}) {
    auto* t = train->add_subcommand(b, std::string("train the ") + b + " baseline (docs/baselines.md)");
    t->add_option("--config", g.config_path, "TOML configuration file")->check(CLI::ExistingFile);
    t->add_option("--data", tb.data_dir, "dataset directory with train/ (isc3 data generate)")->required()->check(CLI::ExistingDirectory);
    t->add_option("--out", tb.out, "output model file (.json; a model card .md is written next to it)")->required();
    t->add_option("--seed", tb.seed, "seed (default: the config's seed)");
    t->add_option("--steps", tb.steps, "training steps (semccc)")->check(CLI::Range(int64_t{1}, int64_t{10000000}));
    t->callback([&tb, b] { tb.scheme = b; });
    train_baseline_cmds.push_back(t);
  }
  auto* baselines = app.add_subcommand("baselines", "list the schemes that eval knows");
  auto* curve = app.add_subcommand("curve", "training curves (curve.csv) per PSNR band: the first and last 20 % of the episodes");
  std::vector<std::string> curve_files;
  curve->add_option("files", curve_files, "curve.csv files of isc3 train")->required()->check(CLI::ExistingFile);
  auto* critic = app.add_subcommand("critic", "a TD3 run's gain critic against its action, per PSNR (docs/rl.md \"The learned gain\")");
  cli::CriticArgs ca;
  critic->add_option("run", ca.run_dir, "run directory of isc3 train hr-madrl or case3 (checkpoint.isc3nn)")->required()->check(CLI::ExistingDirectory);
  critic->add_option("--scheme", ca.scheme, "the scheme the run trained")->capture_default_str();
  critic->add_option("--trajectories", ca.trajectories, "trajectory CSV files or directory (default: the config's)");
  critic->add_option("--psnr", ca.psnr, "comma list of PSNRs in dB")->capture_default_str();
  critic->add_option("--episodes", ca.episodes, "episodes per PSNR")->capture_default_str()->check(CLI::Range(1, 1000));
  auto* sendmap = app.add_subcommand("sendmap", "a trained update policy's send decision over its observation, per PSNR (docs/rl.md)");
  cli::SendMapArgs sm;
  sendmap->add_option("policy", sm.policy, "update policy file of isc3 train (e.g. RUN/hr-madrl_update.isc3nn)")->required()->check(CLI::ExistingFile);
  sendmap->add_option("--psnr", sm.psnr, "comma list of PSNRs in dB")->capture_default_str();
  sendmap->add_option("--m", sm.m, "comma list of the SFE's m_i")->capture_default_str();
  sendmap->add_option("--tau", sm.tau, "comma list of slots since the last send")->capture_default_str();
  sendmap->add_option("--e-skip", sm.e_skip, "comma list of expected skip errors in mm (policies with the mirror feature)")->capture_default_str();

  // render: simulate a scheme on a trajectory and draw it
  auto* render = app.add_subcommand("render", "simulate a scheme on a trajectory and render it (MP4 video or PNG)");
  cli::RenderCommandArgs rca;
  render->add_option("--trajectory", rca.trajectory, "trajectory CSV (t,x,y,z in s and Touch mm)")->required()->check(CLI::ExistingFile);
  render->add_option("--scheme", rca.scheme, "scheme name (see `isc3 baselines`)")->capture_default_str();
  render->add_option("--psnr", rca.psnr_db, "PSNR of the link (dB)")->capture_default_str()->check(CLI::Range(-20.0, 120.0));
  render->add_option("--out", rca.out, "output .mp4 (video) or .png (last slot)")->required();
  render->add_option("--size", rca.size, "frame size WxH")->capture_default_str();
  render->add_option("--fps", rca.fps, "video frames per second")->capture_default_str()->check(CLI::Range(1.0, 240.0));
  render->add_option("--seconds", rca.seconds, "only the first seconds of the trajectory (0: all)")->check(CLI::Range(0.0, 1e6));
  render->add_option("--meshes", rca.meshes_dir, "directory of the official Franka meshes (visual/*.dae)")->check(CLI::ExistingDirectory);
  render->add_option("--seed", rca.seed, "seed (default: the config's seed)");
  render->add_flag("--anti-alias", rca.anti_alias, "4x multisampling");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "isc3: %s (see --help)\n", e.what());
    return 2;
  }

  try {
    Progress::set_forced(g.progress);
    if (config->parsed()) {
      if (defaults) return cli::config_defaults();
      if (check) return cli::config_check(g);
      std::fprintf(stderr, "isc3 config: give --defaults or --check (see --help)\n");
      return 2;
    }
    if (gen->parsed()) return cli::data_generate(g, ga);
    if (stats->parsed()) return cli::data_stats(g, stat_files, stats_json);
    if (resample->parsed()) return cli::data_resample(g, rs_in, rs_out, rs_rate);
    if (demo->parsed()) return cli::demo(g, da);
    if (render->parsed()) return cli::render_command(g, rca);
    for (auto* t : train_rl_cmds)
      if (t->parsed()) return cli::train_rl(g, ta);
    if (train_sfe->parsed()) return cli::train_sfe(g, si);
    if (train_sfr->parsed()) return cli::train_sfr(g, si);
    if (eval->parsed()) return cli::eval(g, ea);
    if (report->parsed()) return cli::report(g, ra);
    if (sweep->parsed()) return cli::sweep(g, sweep_path);
    for (auto* t : train_baseline_cmds)
      if (t->parsed()) return cli::train_baseline(g, tb);
    if (baselines->parsed()) return cli::baselines_list();
    if (curve->parsed()) return cli::curve_bands(curve_files);
    if (critic->parsed()) return cli::critic_probe(g, ca);
    if (sendmap->parsed()) return cli::send_map(g, sm);
  } catch (const Error& e) {
    std::fprintf(stderr, "isc3: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "isc3: internal error: %s\n", e.what());
    return 1;
  }
  return 2;
}
