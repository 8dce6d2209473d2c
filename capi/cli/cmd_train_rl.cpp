// `isc3 train hr-madrl|case3|case5|case6|case7`: paper Algorithm 3 (agents/hr_madrl_trainer.hpp), then
// the evaluation harness (agents/evaluation.hpp) on the trained scheme, from the run's output directory
// as models directory, and Case 1 on held-out trajectories. `isc3 curve`: a curve.csv per PSNR band.
// `isc3 critic`: a run's gain critic; `isc3 sendmap`: an update policy's decisions.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "agents/critic_probe.hpp"
#include "agents/curve_bands.hpp"
#include "agents/evaluation.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/policy_models.hpp"
#include "agents/send_map.hpp"
#include "capi/cli/commands.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/signal.hpp"

namespace isc3::cli {

int train_rl(const Global& g, const TrainRlArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  if (a.trajectories) cfg.env.trajectories = *a.trajectories;
  if (a.target_dc) cfg.agents.target_dc = *a.target_dc;
  if (a.target_dc_mode) cfg.agents.target_dc_mode = *a.target_dc_mode;
  if (a.send_temperature) cfg.agents.send_temperature = *a.send_temperature;
  if (a.gain_hold) cfg.agents.gain_hold = *a.gain_hold;
  cfg.env.psnr_mode = "train_range";
  cfg.validate();
  TrainerOptions o;
  o.scheme = parse_scheme(a.scheme);
  o.out_dir = a.out_dir.empty() ? "out/rl/" + scheme_name(o.scheme) : a.out_dir;
  if (a.episodes) o.episodes = *a.episodes;
  o.checkpoint_every = a.checkpoint_every;
  o.resume = !a.fresh;
  if (a.fresh) std::filesystem::remove(o.out_dir + "/checkpoint.isc3nn");  // the replay log restarts with the first checkpoint
  HrMadrlTrainer trainer(cfg, o);
  const TrainResult r = trainer.run();
  std::printf("train %s: %zu episodes, %lld slots collected (%.1f s, %.0f slots/s), %lld updates (%.1f s, %.1f updates/s)\n",
              scheme_name(o.scheme).c_str(), r.curve.size(), (long long)r.collected_slots, r.collect_s,
              r.collect_s > 0 ? double(r.collected_slots) / r.collect_s : 0.0, (long long)r.gradient_updates, r.update_s,
              r.update_s > 0 ? double(r.gradient_updates) / r.update_s : 0.0);
  std::printf("train %s: %lld checkpoints wrote %.1f MB in %.2f s\n", scheme_name(o.scheme).c_str(),
              (long long)r.checkpoints, double(r.checkpoint_bytes) / 1e6, r.checkpoint_s);
  std::printf("wrote %s/curve.csv%s%s%s%s\n", o.out_dir.c_str(), r.update_policy_path.empty() ? "" : ", ",
              r.update_policy_path.c_str(), r.gain_policy_path.empty() ? "" : ", ", r.gain_policy_path.c_str());
  if (a.eval_episodes <= 0 || !r.finished) return 0;

  // N episodes per PSNR: one per held-out trajectory file (the first N), more seeds when there are fewer.
  const std::string source = a.eval_trajectories.empty() ? cfg.env.trajectories : a.eval_trajectories;
  std::vector<std::string> files = source == "synthetic" ? std::vector<std::string>{} : expand_csv_paths({source});
  if (files.empty()) {
    std::printf("evaluation skipped: no trajectory files to evaluate on (give --eval-trajectories DIR)\n");
    return 0;
  }
  EvalRequest req;
  req.cfg = cfg;
  req.schemes = {scheme_name(o.scheme), "case1"};
  req.psnr_db = a.eval_psnr;
  if (files.size() > size_t(a.eval_episodes)) files.resize(size_t(a.eval_episodes));
  req.trajectory_paths = files;
  req.seeds = int((a.eval_episodes + int(files.size()) - 1) / int(files.size()));
  req.models_dir = o.out_dir;
  req.skip_unavailable = false;
  std::printf("evaluation on %s: %zu trajectories x %d seeds per PSNR, seed %llu\n", source.c_str(), files.size(), req.seeds,
              (unsigned long long)cfg.seed);
  const EvalResult res = run_evaluation(req);
  const std::vector<SummaryRow> summary = summarize(res.rows);
  std::fputs(summary_table(summary).c_str(), stdout);
  write_results_csv(o.out_dir + "/eval.csv", res.rows);
  write_summary_csv(o.out_dir + "/eval.summary.csv", summary);
  write_file_atomic(card_path_of(o), rl_model_card(cfg, o, r.curve, summary_table(summary)));
  std::printf("wrote %s/eval.csv, %s/eval.summary.csv, %s\n", o.out_dir.c_str(), o.out_dir.c_str(), card_path_of(o).c_str());
  return 0;
}

int curve_bands(const std::vector<std::string>& curve_files) {
  for (const std::string& f : curve_files) {
    if (curve_files.size() > 1) std::printf("%s\n\n", f.c_str());
    std::fputs(band_progress_table(band_progress(read_curve_csv(f))).c_str(), stdout);
    if (curve_files.size() > 1) std::printf("\n");
  }
  return 0;
}

int critic_probe(const Global& g, const CriticArgs& a) {
  Config cfg = g.load_config();
  if (a.trajectories) cfg.env.trajectories = *a.trajectories;
  cfg.validate();
  const std::vector<CriticProbeRow> rows =
      probe_gain_critic(a.run_dir, a.scheme, cfg, parse_numbers(a.psnr, "--psnr"), a.episodes, cfg.seed);
  std::fputs(critic_probe_table(rows).c_str(), stdout);
  return 0;
}

int send_map(const Global& g, const SendMapArgs& a) {
  Config cfg = g.load_config();
  cfg.validate();
  std::unique_ptr<UpdatePolicy> policy = load_update_policy(a.policy, cfg);
  std::vector<int> tau;
  for (double t : parse_numbers(a.tau, "--tau")) {
    if (t < 0 || t != std::floor(t) || t > 1e6) {
      char v[32];
      std::snprintf(v, sizeof v, "%g", t);
      throw Error(std::string("--tau: ") + v + " is not a count of slots (0, 1, 2, ... up to 1e6)");
    }
    tau.push_back(int(t));
  }
  const std::vector<double> m = parse_numbers(a.m, "--m"), e = parse_numbers(a.e_skip, "--e-skip");
  std::printf("%s (%s)\n\n", a.policy.c_str(), policy->name().c_str());
  for (double psnr : parse_numbers(a.psnr, "--psnr")) {
    std::fputs(send_map_table(isc3::send_map(*policy, psnr, panda_range_sq_mm2(cfg.spaces), m, tau, e)).c_str(), stdout);
    std::printf("\n");
  }
  return 0;
}

}  // namespace isc3::cli
