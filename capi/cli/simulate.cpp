#include "capi/cli/simulate.hpp"

#include <cmath>
#include <cstdio>

#include "agents/schemes.hpp"
#include "capi/cli/cmd_render.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3::cli {

SimulatedRun simulate_scheme(const Config& cfg_in, const std::string& scheme, double psnr_db, const Trajectory& traj_in,
                             uint64_t seed, const std::string& models_dir) {
  Config cfg = cfg_in;
  const Trajectory traj = at_rate(traj_in, cfg.time.slot_hz);
  cfg.episode.length_slots = static_cast<int64_t>(traj.size());
  cfg.episode.max_steps = 0;
  const EnvBuilder build = EnvBuilder::for_scheme(scheme, cfg, models_dir.empty() ? default_models_dir() : models_dir);
  const std::unique_ptr<TeleopEnv> envp = build.make();
  TeleopEnv& env = *envp;
  env.reset(seed, build.episode_psnr_db(psnr_db), traj);
  SimulatedRun run;
  run.modules = build.modules();
  SlotSeries& s = run.series;
  s.psnr_db = {psnr_db};
  while (!env.needs_reset()) {
    const SlotInfo info = env.step_auto();
    s.pen_mm.push_back(info.x_hat_b);
    s.hand_mm.push_back(info.x_bar);
    s.q.push_back(env.plant().joint_positions());
    s.sent.push_back(static_cast<uint8_t>(info.a));
    s.predicted.push_back(static_cast<uint8_t>(!info.delivered));
    s.error_mm.push_back(info.e_mm);
    s.noise_sigma_mm.push_back(std::sqrt(info.sigma2_mm2));
    s.warmup_slots += info.warmup;
    if (info.fault) throw Error("simulate: the physics faulted at slot " + std::to_string(info.slot));
  }
  run.summary = env.summary();
  return run;
}

void write_run_csv(const std::string& path, const SlotSeries& s, double slot_hz) {
  s.validate(s.q.empty() ? 0 : int(s.q.front().size()));
  std::string text = "slot,t,pen_x,pen_y,pen_z,hand_x,hand_y,hand_z,sent,predicted,e_mm,sigma_mm,warmup\n";
  char line[320];
  for (size_t i = 0; i < s.size(); ++i) {
    const double sigma = s.noise_sigma_mm.empty() ? 0 : s.noise_sigma_mm[s.noise_sigma_mm.size() == 1 ? 0 : i];
    std::snprintf(line, sizeof line, "%zu,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%.4f,%.4f,%d\n", i, double(i) / slot_hz,
                  s.pen_mm[i].x(), s.pen_mm[i].y(), s.pen_mm[i].z(), s.hand_mm[i].x(), s.hand_mm[i].y(), s.hand_mm[i].z(),
                  s.sent.empty() ? 0 : int(s.sent[i]), s.predicted.empty() ? 0 : int(s.predicted[i]),
                  s.error_mm.empty() ? 0.0 : s.error_mm[i], sigma, int(int64_t(i) < s.warmup_slots));
    text += line;
  }
  write_file_atomic(path, text);
}

int render_command(const Global& g, const RenderCommandArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  Trajectory traj = read_trajectory_csv(a.trajectory);
  if (a.seconds > 0 && traj.duration_s() > a.seconds) {
    size_t n = 0;
    while (n < traj.size() && traj.t_s[n] - traj.t_s[0] <= a.seconds) ++n;
    traj.t_s.resize(n);
    traj.pos_mm.resize(n);
  }
  const SimulatedRun run = simulate_scheme(cfg, a.scheme, a.psnr_db, traj, cfg.seed);
  std::printf("%s at %.1f dB on %s: %lld slots, DC %.3f, S_e %.2f mm (p95 %.2f, max %.2f)\n", a.scheme.c_str(),
              a.psnr_db, a.trajectory.c_str(), static_cast<long long>(run.summary.slots), run.summary.dc,
              run.summary.error.mean, run.summary.error.p95, run.summary.error.max);
  RenderArgs ra;
  ra.out = a.out;
  ra.scheme = a.scheme;
  parse_render_size(a.size, ra);
  ra.fps = a.fps;
  ra.meshes_dir = a.meshes_dir;
  ra.anti_alias = a.anti_alias;
  return render_slots(g, ra, run.series);
}

}  // namespace isc3::cli
