// bench_rl: cost of HR-MADRL training (paper Algorithm 3) with the default configuration.
// Runs the trainer for a few episodes and prints the wall time, the slots per second of experience
// collection (env + acting), the gradient updates per second (one update = D3QN + TD3 critic steps
// on a batch of [agents] batch, plus the delayed actor/target steps), and the projected wall time of
// the default training ([agents] episodes). Also times one update of each agent on its own.
//
//   build/bin/bench_rl [--episodes 10] [--trajectories DIR] [--scheme hr-madrl] [--out DIR]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "agents/d3qn.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/sac.hpp"
#include "agents/td3.hpp"
#include "core/config.hpp"
#include "core/rng.hpp"

using namespace isc3;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Batch random_batch(int B, Rng& rng) {
  Batch b;
  b.su = Eigen::MatrixXf::Random(3, B);
  b.sg = Eigen::MatrixXf::Random(5, B);
  b.su_next = Eigen::MatrixXf::Random(3, B);
  b.sg_next = Eigen::MatrixXf::Random(5, B);
  b.a = Eigen::VectorXi::Zero(B);
  b.k = Eigen::RowVectorXf::Random(B);
  b.r_update = Eigen::RowVectorXf::Random(B);
  b.r_gain = -Eigen::RowVectorXf::Random(B).cwiseAbs();
  b.not_done = Eigen::RowVectorXf::Ones(B);
  for (int j = 0; j < B; ++j) b.a[j] = int(rng.below(2));
  return b;
}
}  // namespace

int main(int argc, char** argv) {
  int64_t episodes = 10;
  std::string trajectories = "synthetic", scheme = "hr-madrl", out = "/tmp/isc3_bench_rl";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--episodes")) episodes = std::stoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--trajectories")) trajectories = argv[i + 1];
    else if (!std::strcmp(argv[i], "--scheme")) scheme = argv[i + 1];
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_rl: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  Config cfg;
  cfg.env.trajectories = trajectories;
  const int B = int(cfg.agents.batch);

  // One update of each agent on a batch of B (no env).
  Rng rng(1);
  Batch b = random_batch(B, rng);
  D3qn d3qn({}, rng);
  Td3 td3({}, rng);
  Sac sac({}, rng);
  const int reps = 20;
  auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) d3qn.update(b);
  const double d3qn_ms = 1e3 * since(t0) / reps;
  t0 = Clock::now();
  for (int j = 1; j <= reps; ++j) td3.update(b, j, rng);
  const double td3_ms = 1e3 * since(t0) / reps;
  t0 = Clock::now();
  for (int i = 0; i < reps; ++i) sac.update(b, rng);
  const double sac_ms = 1e3 * since(t0) / reps;
  std::printf("one update, batch %d: D3QN %.1f ms, TD3 %.1f ms (critics every step, actor + targets every %lld), SAC %.1f ms\n",
              B, d3qn_ms, td3_ms, (long long)cfg.agents.td3_policy_delay, sac_ms);

  // The trainer itself.
  std::filesystem::remove_all(out);
  TrainerOptions o;
  o.scheme = parse_scheme(scheme);
  o.out_dir = out;
  o.episodes = episodes;
  o.checkpoint_every = episodes;
  o.resume = false;
  o.progress = false;
  t0 = Clock::now();
  HrMadrlTrainer trainer(cfg, o);
  const TrainResult r = trainer.run();
  const double wall = since(t0);
  const double per_episode = wall / double(episodes);
  std::printf("%s, %lld episodes of %lld slots (trajectories: %s)\n", scheme.c_str(), (long long)episodes,
              (long long)cfg.episode.length_slots, trajectories.c_str());
  std::printf("  wall %.1f s (%.2f s per episode); collection %.1f s = %.0f slots/s; updates %.1f s = %.1f updates/s\n",
              wall, per_episode, r.collect_s, double(r.collected_slots) / r.collect_s, r.update_s,
              double(r.gradient_updates) / r.update_s);
  const double projected = per_episode * double(cfg.agents.episodes);
  std::printf("  projected default training (%lld episodes): %.0f s = %.1f min (target: within 30 min)\n",
              (long long)cfg.agents.episodes, projected, projected / 60.0);
  return 0;
}
