// `isc3 train hr-madrl|case3|case5|case6|case7`: paper Algorithm 3 (agents/hr_madrl_trainer.hpp), then
// a deterministic evaluation of the trained policies against Case 1 on held-out trajectories.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "agents/hr_madrl_trainer.hpp"
#include "agents/policy_models.hpp"
#include "capi/cli/commands.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "envs/policies.hpp"

namespace isc3::cli {

int train_rl(const Global& g, const TrainRlArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  if (a.trajectories) cfg.env.trajectories = *a.trajectories;
  cfg.env.psnr_mode = "train_range";
  cfg.validate();
  TrainerOptions o;
  o.scheme = parse_scheme(a.scheme);
  o.out_dir = a.out_dir.empty() ? "out/rl/" + scheme_name(o.scheme) : a.out_dir;
  if (a.episodes) o.episodes = *a.episodes;
  o.checkpoint_every = a.checkpoint_every;
  o.resume = !a.fresh;
  if (a.fresh) std::filesystem::remove(o.out_dir + "/checkpoint.isc3nn");
  HrMadrlTrainer trainer(cfg, o);
  const TrainResult r = trainer.run();
  std::printf("train %s: %zu episodes, %lld slots collected (%.1f s, %.0f slots/s), %lld updates (%.1f s, %.1f updates/s)\n",
              scheme_name(o.scheme).c_str(), r.curve.size(), (long long)r.collected_slots, r.collect_s,
              r.collect_s > 0 ? double(r.collected_slots) / r.collect_s : 0.0, (long long)r.gradient_updates, r.update_s,
              r.update_s > 0 ? double(r.gradient_updates) / r.update_s : 0.0);
  std::printf("wrote %s/curve.csv%s%s%s%s\n", o.out_dir.c_str(), r.update_policy_path.empty() ? "" : ", ",
              r.update_policy_path.c_str(), r.gain_policy_path.empty() ? "" : ", ", r.gain_policy_path.c_str());
  if (a.eval_episodes <= 0) return 0;

  // Evaluation on held-out trajectories: the trained pair and Case 1 (send every sample, fixed gain).
  Config ecfg = cfg;
  if (!a.eval_trajectories.empty()) ecfg.env.trajectories = a.eval_trajectories;
  std::unique_ptr<UpdatePolicy> up = r.update_policy_path.empty() ? std::unique_ptr<UpdatePolicy>(new AlwaysSend)
                                                                  : load_update_policy(r.update_policy_path, ecfg);
  std::unique_ptr<GainPolicy> gp = r.gain_policy_path.empty()
                                       ? std::unique_ptr<GainPolicy>(new FixedGain(ecfg.control.fixed_gain, ecfg.control.k_max))
                                       : load_gain_policy(r.gain_policy_path, ecfg);
  const AlwaysSend case1_update;
  const FixedGain case1_gain(ecfg.control.fixed_gain, ecfg.control.k_max);
  std::string csv = "scheme,psnr_db,dc,dc_after_warmup,se_mm,se_ci95_mm,se_p95_mm,episodes\n";
  std::printf("evaluation on %s, %d episodes per PSNR, seed %llu\n", ecfg.env.trajectories.c_str(), a.eval_episodes,
              (unsigned long long)cfg.seed);
  std::printf("%-10s %8s %8s %10s %12s\n", "scheme", "PSNR dB", "DC", "S_e mm", "95% CI mm");
  for (double psnr : a.eval_psnr) {
    for (int which = 0; which < 2; ++which) {
      const EvalResult e = which == 0 ? evaluate_policies(ecfg, *up, *gp, psnr, a.eval_episodes, cfg.seed + 1000)
                                      : evaluate_policies(ecfg, case1_update, case1_gain, psnr, a.eval_episodes, cfg.seed + 1000);
      const std::string name = which == 0 ? scheme_name(o.scheme) : "case1";
      std::printf("%-10s %8.1f %8.3f %10.2f %12.2f\n", name.c_str(), psnr, e.dc, e.se_mm, e.se_ci95_mm);
      char line[256];
      std::snprintf(line, sizeof line, "%s,%.2f,%.5f,%.5f,%.4f,%.4f,%.4f,%d\n", name.c_str(), psnr, e.dc, e.dc_after_warmup,
                    e.se_mm, e.se_ci95_mm, e.se_p95_mm, e.episodes);
      csv += line;
    }
  }
  write_file_atomic(o.out_dir + "/eval.csv", csv);
  std::printf("wrote %s/eval.csv\n", o.out_dir.c_str());
  return 0;
}

}  // namespace isc3::cli
