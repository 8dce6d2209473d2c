// `isc3 critic` (agents/critic_probe.hpp) on a run whose TD3 critic is known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "agents/critic_probe.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"
#include "tests/support/rl_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {
// Q1(s, k) = a (k + 2) + b for k in [−1, 1], whatever s: the first layer passes k + 2 (> 0, so ReLU
// keeps it) in its unit 0, the hidden layers pass unit 0 on, the output scales it. μ(s) = tanh(c).
void make_known(Td3& td3, float a, float b, float c) {
  auto& q = td3.critic1();
  auto& p = q.params();
  for (int l = 0; l < q.num_layers(); ++l) {
    p.value(q.layer(l).weight_index()).setZero();
    p.value(q.layer(l).bias_index()).setZero();
  }
  p.value(q.layer(0).weight_index())(0, 5) = 1.f;  // critic input [s (5); k]
  p.value(q.layer(0).bias_index())(0, 0) = 2.f;
  for (int l = 1; l + 1 < q.num_layers(); ++l) p.value(q.layer(l).weight_index())(0, 0) = 1.f;
  const int last = q.num_layers() - 1;
  p.value(q.layer(last).weight_index())(0, 0) = a;
  p.value(q.layer(last).bias_index())(0, 0) = b;
  auto& m = td3.actor();
  const auto& out = m.layer(m.num_layers() - 1);
  m.params().value(out.weight_index()).setZero();
  m.params().value(out.bias_index())(0, 0) = c;
}
}  // namespace

TEST(CriticProbe, ReadsAKnownCriticsSlopeAndGrid) {
  const fs::path dir = fs::temp_directory_path() / ("isc3_critic_probe_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  Config cfg = test_support::small_rl_config();
  cfg.episode.length_slots = 120;
  cfg.agents.episodes = 2;
  TrainerOptions o;
  o.scheme = Scheme::Case3;
  o.out_dir = dir.string();
  HrMadrlTrainer(cfg, o).run();  // the run's policy files, which play the probe's episodes

  Rng init(1);
  Td3 td3(td3_options(cfg), init);
  constexpr float kA = 0.5f, kB = -4.f, kC = 0.3f;
  make_known(td3, kA, kB, kC);
  nn::TensorFileWriter out("isc3 rl checkpoint v2 case3; known critic");
  td3.save_into(out, "td3.");
  out.write((dir / "checkpoint.isc3nn").string());

  const auto rows = probe_gain_critic(dir.string(), "case3", cfg, {20, 40}, 2, 5, 5);
  ASSERT_EQ(rows.size(), 2u);
  const double k = std::tanh(double(kC));
  for (const CriticProbeRow& r : rows) {
    EXPECT_EQ(r.states, 2 * 120);  // the gain observation of every slot
    EXPECT_NEAR(r.mean_k, k, 1e-6);
    EXPECT_EQ(r.saturated, 0.0);
    const double q_mu = kA * (k + 2) + kB;
    EXPECT_NEAR(r.mean_abs_q, std::abs(q_mu), 1e-5);
    EXPECT_NEAR(r.relative_slope, kA / std::abs(q_mu), 1e-5);
    ASSERT_EQ(r.grid_q.size(), 5u);
    for (size_t g = 0; g < 5; ++g) {
      EXPECT_NEAR(r.grid_k[g], -1.0 + 0.5 * double(g), 1e-6);
      EXPECT_NEAR(r.grid_q[g], kA * (r.grid_k[g] + 2) + kB, 1e-5);
    }
  }
  const std::string table = critic_probe_table(rows);
  EXPECT_NE(table.find("| 20 | 240 | +0.29 | 0.00 |"), std::string::npos) << table;

  // A run without a TD3 critic, and a file that is no checkpoint, are refused with the file's name.
  nn::TensorFileWriter bare("isc3 rl checkpoint v2 case5");
  bare.write((dir / "checkpoint.isc3nn").string());
  try {
    probe_gain_critic(dir.string(), "case3", cfg, {20}, 1, 5);
    FAIL() << "no TD3 critic accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("holds no TD3 critic"), std::string::npos) << e.what();
  }
  nn::TensorFileWriter other("isc3-policy gain td3");
  other.write((dir / "checkpoint.isc3nn").string());
  EXPECT_THROW(probe_gain_critic(dir.string(), "case3", cfg, {20}, 1, 5), Error);
  fs::remove_all(dir);
}
