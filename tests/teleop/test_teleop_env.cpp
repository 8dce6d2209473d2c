// The teleoperation environment end to end on the ODE Panda: the two-phase slot, warm-up, the
// signal chain, rewards, determinism and the vector env.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "core/signal.hpp"
#include "envs/teleop_env.hpp"
#include "envs/vector_env.hpp"
#include "tests/support/circle.hpp"

using namespace isc3;

namespace {

using test_support::circle;

Config small_config() {
  Config c;
  c.episode.length_slots = 240;
  c.episode.warmup_slots = 20;
  c.env.psnr_mode = "fixed";
  c.channel.psnr_db = 30.0;
  return c;
}

}  // namespace

TEST(TeleopEnv, WarmupForcesSendingAndPhasesAreEnforced) {
  Config c = small_config();
  TeleopEnv env(c);
  env.reset(1, std::nullopt, circle(240));
  EXPECT_THROW(env.act_gain(0.0), Error);  // the update action comes first
  for (int i = 0; i < 20; ++i) {
    env.act_update(0);
    const SlotInfo s = env.act_gain(0.0);
    EXPECT_EQ(s.a, 1) << "warm-up slot " << i;
    EXPECT_TRUE(s.warmup);
    EXPECT_TRUE(s.delivered);
  }
  env.act_update(0);
  const SlotInfo s = env.act_gain(0.0);
  EXPECT_EQ(s.a, 0);
  EXPECT_FALSE(s.warmup);
  EXPECT_FALSE(s.delivered);
  EXPECT_THROW(env.act_update(2), Error);
  EXPECT_THROW((env.act_update(1), env.act_gain(std::nan(""))), Error);
}

TEST(TeleopEnv, ObservationsFollowTheSignalChain) {
  Config c = small_config();
  TeleopEnv env(c);
  const UpdateObs o0 = env.reset(2, 30.0, circle(240));
  const double s2 = sigma2_from_psnr(30.0);
  EXPECT_NEAR(o0[2], s2, 1e-9);
  EXPECT_EQ(o0[1], 0.0);
  long tau = 0;
  for (int i = 0; i < 100; ++i) {
    const int a = (i % 3 == 0) ? 1 : 0;
    EXPECT_EQ(env.update_obs()[1], double(tau)) << i;
    const GainObs g = env.act_update(a);
    const SlotInfo s = env.act_gain(0.0);
    // Gain observation: reconstruction minus the hand before the motion; delivered flag; sigma^2.
    EXPECT_EQ(g[3], s.delivered ? 1.0 : 0.0);
    EXPECT_NEAR(g[4], s2, 1e-9);
    // Rewards follow the update reward and the Huber error, with the default thresholds grown by the
    // noise's RMS norm (reward.delta_*_per_sigma).
    const double delta_l = c.reward.delta_l_mm + c.reward.delta_l_per_sigma * std::sqrt(3 * s2);
    const double delta_u = c.reward.delta_u_mm + c.reward.delta_u_per_sigma * std::sqrt(3 * s2);
    EXPECT_NEAR(s.reward_gain, -huber(s.e_mm, delta_l), 1e-12);
    EXPECT_NEAR(s.reward_update, UpdateReward(delta_l, delta_u)(s.a, s.e_mm), 1e-12);
    EXPECT_NEAR(s.e_mm, (s.x_bar - s.x_hat_b).norm(), 1e-12);
    tau = s.a ? 0 : tau + 1;
  }
}

// reward.delta_*_per_sigma: the thresholds grow with the noise's RMS norm σ√3 of the episode's PSNR.
TEST(TeleopEnv, RewardThresholdsCanScaleWithTheNoise) {
  Config c = small_config();
  c.reward.delta_l_per_sigma = 0.1;
  c.reward.delta_u_per_sigma = 0.4;
  TeleopEnv env(c);
  for (double psnr : {20.0, 40.0}) {
    env.reset(3, psnr, circle(240));
    const double rms = std::sqrt(3.0 * sigma2_from_psnr(psnr));  // 120 mm at 20 dB, 12 mm at 40 dB
    const UpdateReward expected(5.0 + 0.1 * rms, 20.0 + 0.4 * rms);
    int skipped = 0;
    for (int i = 0; i < 120; ++i) {
      env.act_update(i % 4 == 0 ? 1 : 0);
      const SlotInfo s = env.act_gain(0.0);
      skipped += s.a == 0;
      EXPECT_NEAR(s.reward_update, expected(s.a, s.e_mm), 1e-9 * (1 + std::abs(s.reward_update))) << psnr << " dB slot " << i;
      EXPECT_NEAR(s.reward_gain, -huber(s.e_mm, expected.delta_l), 1e-9 * (1 + std::abs(s.reward_gain)));
    }
    EXPECT_GT(skipped, 0);
  }
  // The slope of delta_l may not exceed delta_u's (delta_u > delta_l at every noise level).
  c.reward.delta_l_per_sigma = 0.5;
  EXPECT_THROW(c.validate(), Error);
}

TEST(TeleopEnv, GainActionMapsToK) {
  Config c = small_config();
  TeleopEnv env(c);
  env.reset(3, std::nullopt, circle(240));
  env.act_update(1);
  EXPECT_NEAR(env.act_gain(-1.0).gain_K, 0.0, 1e-12);
  env.act_update(1);
  EXPECT_NEAR(env.act_gain(0.0).gain_K, 15.0, 1e-12);
  env.act_update(1);
  EXPECT_NEAR(env.act_gain(1.0).gain_K, 30.0, 1e-12);
  env.act_update(1);
  EXPECT_NEAR(env.act_gain(7.0).gain_K, 30.0, 1e-12);  // clipped to [-1, 1]
}

// Sending every sample at 40 dB with a fixed gain, the hand follows the circle within a few mm;
// holding the last value without sending, the error grows far beyond it.
TEST(TeleopEnv, TrackingQualityReflectsTheScheme) {
  Config c = small_config();
  c.episode.length_slots = 480;
  TeleopEnv env(c);
  env.reset(4, 40.0, circle(480));
  while (!env.needs_reset()) env.step(1, 0.0);
  const EpisodeSummary all = env.summary();
  env.reset(4, 40.0, circle(480));
  while (!env.needs_reset()) env.step(0, 0.0);
  const EpisodeSummary none = env.summary();
  std::printf("S_e send-all %.2f mm (p95 %.2f), send-none %.2f mm; DC %.3f vs %.3f\n", all.error.mean,
              all.error.p95, none.error.mean, all.dc, none.dc);
  EXPECT_LT(all.error.mean, 15.0);
  EXPECT_GT(none.error.mean, 3 * all.error.mean);
  EXPECT_DOUBLE_EQ(all.dc, 1.0);
  EXPECT_NEAR(none.dc, 20.0 / 480.0, 1e-12);
}

TEST(TeleopEnv, SameSeedSameEpisodeOtherSeedDiffers) {
  Config c = small_config();
  auto run = [&](uint64_t seed) {
    TeleopEnv env(c);
    env.reset(seed, std::nullopt, circle(240));
    std::vector<double> out;
    int i = 0;
    while (!env.needs_reset()) {
      const SlotInfo s = env.step(i++ % 2, 0.3);
      out.push_back(s.e_mm);
      out.push_back(s.x_tilde.x());
    }
    return out;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(VectorEnv, EnvIEqualsSingleEnvWithSeedPlusI) {
  Config c = small_config();
  c.episode.length_slots = 60;
  auto src = std::make_shared<TrajectorySource>(c, "synthetic");
  const int n = 3;
  auto run_vec = [&](int threads) {
    VectorEnv v(n, threads, [&](int) { return std::make_unique<TeleopEnv>(c, src); });
    std::vector<float> uo(3 * n), go(5 * n);
    std::vector<SlotInfo> info(n);
    v.reset(100, uo.data());
    std::vector<std::vector<double>> e(n);
    std::vector<int32_t> a(n);
    std::vector<float> k(n, 0.2f);
    for (int t = 0; t < 130; ++t) {  // crosses an auto-reset at slot 60 and 120
      for (int i = 0; i < n; ++i) a[i] = (t + i) % 2;
      v.step_update(a.data(), go.data());
      v.step_gain(k.data(), info.data(), uo.data());
      for (int i = 0; i < n; ++i) e[i].push_back(info[i].e_mm);
    }
    return e;
  };
  const auto one = run_vec(1), two = run_vec(2);
  EXPECT_EQ(one, two);
  for (int i = 0; i < n; ++i) {
    TeleopEnv env(c, src);
    std::vector<double> e;
    long episode = 0;
    env.reset(100 + i);
    for (int t = 0; t < 130; ++t) {
      const SlotInfo s = env.step((t + i) % 2, 0.2f);
      e.push_back(s.e_mm);
      if (s.terminated || s.truncated) env.reset(100 + i + n * (++episode));
    }
    EXPECT_EQ(e, one[i]) << "env " << i;
  }
}
