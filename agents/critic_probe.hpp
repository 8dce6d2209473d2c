#pragma once
// The gain critic of a trained run read against its action (docs/rl.md "The learned gain"). At the
// states of episodes played by the run's own policies, per PSNR: the actor's k = μ(s), how often it is
// saturated (|k| > 0.95), the mean of Q1(s, k) over a grid of gain actions, and the critic's relative
// slope mean |∂Q1/∂k (s, μ(s))| / mean |Q1(s, μ(s))|, the quantity the gain prior's weight is set against.
#include <string>
#include <vector>

#include "core/config.hpp"

namespace isc3 {

struct CriticProbeRow {
  double psnr_db = 0;
  long states = 0;
  double mean_k = 0, saturated = 0;  // μ(s) in [−1, 1]; the share with |μ(s)| > 0.95
  double mean_abs_q = 0;             // mean |Q1(s, μ(s))|
  double relative_slope = 0;         // mean |∂Q1/∂k| / mean |Q1| at k = μ(s)
  std::vector<double> grid_k, grid_q;  // mean Q1(s, k) at each k of the grid
};

// `run_dir` holds a TD3 run of isc3 train (checkpoint.isc3nn and the scheme's policy files); `scheme`
// is the scheme it trained (hr-madrl or case3). `episodes` episodes per PSNR from cfg's trajectories,
// seeds `seed`, `seed` + 1, ...; grid of `grid_points` actions from −1 to 1. Throws isc3::Error naming
// the file when the run has no TD3 critic.
std::vector<CriticProbeRow> probe_gain_critic(const std::string& run_dir, const std::string& scheme, const Config& cfg,
                                              const std::vector<double>& psnr_db, int episodes, uint64_t seed,
                                              int grid_points = 9);
// As a Markdown table: one row per PSNR, Q over the grid relative to Q at k = 0 (in % of mean |Q|).
std::string critic_probe_table(const std::vector<CriticProbeRow>& rows);

}  // namespace isc3
