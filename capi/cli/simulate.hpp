#pragma once
// One run of a scheme on one trajectory, recorded slot by slot for rendering (`isc3 render`, the demo).
#include <cstdint>
#include <optional>
#include <string>

#include "capi/cli/commands.hpp"

#include "core/config.hpp"
#include "core/trajectory.hpp"
#include "envs/teleop_env.hpp"
#include "render/trajectory_video.hpp"

namespace isc3::cli {

struct SimulatedRun {
  SlotSeries series;
  EpisodeSummary summary;
  std::string modules;  // what the scheme used (files, parameters)
};

// Runs `scheme` (agents/schemes.hpp names) at psnr_db over the whole trajectory (Touch mm, any rate:
// resampled to the slot rate), seeded with seed.
SimulatedRun simulate_scheme(const Config& cfg, const std::string& scheme, double psnr_db, const Trajectory& traj,
                             uint64_t seed, const std::string& models_dir = "");

// One run's slots as CSV (slot, t in s, pen and hand in Panda-space mm, sent, predicted, e_mm, the
// channel noise's std per axis sigma_mm, warmup), for plot_trajectory.py --runs. Atomic.
void write_run_csv(const std::string& path, const SlotSeries& series, double slot_hz);

// `isc3 render --trajectory FILE --scheme NAME --psnr DB --out video.mp4 [--size WxH] [--fps N]`.
struct RenderCommandArgs {
  std::string trajectory;   // CSV (t,x,y,z in s and Touch mm)
  std::string scheme = "case1";
  double psnr_db = 20;
  std::string out;          // .mp4 or .png (the last slot)
  std::string size = "640x480";
  double fps = 30;
  double seconds = 0;       // > 0: only the first seconds of the trajectory
  std::string meshes_dir;   // a directory of the official Franka meshes
  std::optional<uint64_t> seed;
  bool anti_alias = false;
};
int render_command(const Global& g, const RenderCommandArgs& a);

}  // namespace isc3::cli
