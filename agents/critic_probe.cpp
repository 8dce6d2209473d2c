#include "agents/critic_probe.hpp"

#include <cmath>
#include <cstdio>

#include "agents/env_builder.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/rl_loop.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

std::vector<CriticProbeRow> probe_gain_critic(const std::string& run_dir, const std::string& scheme, const Config& cfg,
                                              const std::vector<double>& psnr_db, int episodes, uint64_t seed,
                                              int grid_points) {
  if (episodes < 1) throw Error("probe_gain_critic: episodes must be >= 1");
  if (grid_points < 2) throw Error("probe_gain_critic: grid_points must be >= 2");
  const std::string path = run_dir + "/checkpoint.isc3nn";
  nn::TensorFileReader in(path);
  if (in.description().rfind("isc3 rl checkpoint", 0) != 0)
    throw Error(path + ": not a training checkpoint of isc3 train (description \"" + in.description().substr(0, 60) + "\")");
  if (!in.has("td3.q1.layer0.weight"))
    throw Error(path + ": holds no TD3 critic (only hr-madrl and case3 train one)");
  Rng init(0);
  Td3 td3(td3_options(cfg), init);
  td3.load_from(in, "td3.");
  const ObsScale scale = obs_scale_of(cfg);
  const EnvBuilder builder = EnvBuilder::for_scheme(scheme, cfg, run_dir);
  std::unique_ptr<TeleopEnv> env = builder.make();

  std::vector<CriticProbeRow> rows;
  for (double psnr : psnr_db) {
    std::vector<Eigen::Matrix<float, 5, 1>> states;
    for (int e = 0; e < episodes; ++e) {
      env->reset(seed + uint64_t(e), builder.episode_psnr_db(psnr));
      while (true) {
        const SlotInfo info = env->step_auto();
        if (info.fault) break;
        states.push_back(normalise_gain_obs(env->gain_obs(), scale));  // what μ acted on in this slot
        if (info.terminated || info.truncated) break;
      }
    }
    CriticProbeRow row;
    row.psnr_db = psnr;
    row.states = long(states.size());
    if (states.empty()) {
      rows.push_back(row);
      continue;
    }
    const Eigen::Index n = Eigen::Index(states.size());
    Eigen::MatrixXf s(5, n);
    for (Eigen::Index i = 0; i < n; ++i) s.col(i) = states[size_t(i)];
    const Eigen::MatrixXf k = td3.actor().forward(s);
    row.mean_k = double(k.mean());
    row.saturated = double((k.array().abs() > 0.95f).cast<float>().mean());
    const Eigen::MatrixXf q = td3.critic1().forward(critic_input(s, k));
    const Eigen::MatrixXf dk = td3.critic1().backward(Eigen::MatrixXf::Ones(1, n), nn::ParamGrads::InputOnly).bottomRows(1);
    row.mean_abs_q = double(q.cwiseAbs().mean());
    row.relative_slope = row.mean_abs_q > 0 ? double(dk.cwiseAbs().mean()) / row.mean_abs_q : 0.0;
    for (int g = 0; g < grid_points; ++g) {
      const float kg = -1.f + 2.f * float(g) / float(grid_points - 1);
      row.grid_k.push_back(kg);
      row.grid_q.push_back(double(td3.critic1().forward(critic_input(s, Eigen::MatrixXf::Constant(1, n, kg))).mean()));
    }
    rows.push_back(row);
  }
  return rows;
}

std::string critic_probe_table(const std::vector<CriticProbeRow>& rows) {
  std::string out = "| PSNR dB | states | mean k | |k| > 0.95 | mean |Q| | |dQ/dk| / |Q| | Q(k) − Q(0), % of |Q|, k =";
  char buf[64];
  if (!rows.empty())
    for (double k : rows.front().grid_k) {
      std::snprintf(buf, sizeof buf, " %+.2f", k);
      out += buf;
    }
  out += " |\n|---|---|---|---|---|---|---|\n";
  for (const CriticProbeRow& r : rows) {
    std::snprintf(buf, sizeof buf, "| %.0f | %ld | %+.2f | %.2f | %.3f | %.4f |", r.psnr_db, r.states, r.mean_k,
                  r.saturated, r.mean_abs_q, r.relative_slope);
    out += buf;
    // Q(0) is the grid's middle point when the grid has an odd count; otherwise the mean of the two middle ones.
    const size_t m = r.grid_q.size();
    const double q0 = m == 0 ? 0.0 : (m % 2 ? r.grid_q[m / 2] : 0.5 * (r.grid_q[m / 2 - 1] + r.grid_q[m / 2]));
    for (double q : r.grid_q) {
      std::snprintf(buf, sizeof buf, " %+.2f", r.mean_abs_q > 0 ? 100.0 * (q - q0) / r.mean_abs_q : 0.0);
      out += buf;
    }
    out += " |\n";
  }
  return out;
}

}  // namespace isc3
