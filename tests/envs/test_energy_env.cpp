// The energy view in the teleoperation env (docs/env.md "The energy view"): the committed duty cycle
// sets every delivered packet's noise and the σ² the agents see; d = 1 is the per-packet view bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "core/signal.hpp"
#include "envs/teleop_env.hpp"
#include "tests/support/circle.hpp"

using namespace isc3;

namespace {

using test_support::circle;

Config case1_config(const std::string& power_model, double d) {
  Config c;
  c.episode.length_slots = 240;
  c.episode.warmup_slots = 20;
  c.env.psnr_mode = "fixed";
  c.channel.psnr_db = 20.0;
  c.env.update_policy = "always";
  c.env.gain_policy = "fixed";
  c.channel.power_model = power_model;
  c.channel.committed_dc = d;
  return c;
}

std::vector<SlotInfo> episode(TeleopEnv& env) {
  env.reset(7, std::nullopt, circle(240));
  std::vector<SlotInfo> out;
  SlotInfo s;
  do out.push_back(s = env.step_auto());
  while (!s.terminated && !s.truncated);
  return out;
}

}  // namespace

TEST(EnergyEnv, CommitmentOfOneIsThePerPacketViewBitForBit) {
  TeleopEnv per(case1_config("per_packet", 1.0)), avg(case1_config("average", 1.0));
  const auto a = episode(per), b = episode(avg);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(per.sigma2_mm2(), avg.sigma2_mm2());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].e_mm, b[i].e_mm) << i;
    EXPECT_EQ(a[i].x_tilde, b[i].x_tilde) << i;
    EXPECT_EQ(a[i].x_bar, b[i].x_bar) << i;
    EXPECT_EQ(a[i].reward_update, b[i].reward_update) << i;
  }
}

TEST(EnergyEnv, CommittedDutyCycleSetsThePacketNoiseAndTheObservedSigma) {
  const double s2 = sigma2_from_psnr(20.0), ss = 0.025 * 0.025;
  TeleopEnv per(case1_config("per_packet", 0.25)), avg(case1_config("average", 0.25));
  const auto a = episode(per), b = episode(avg);
  // The per-packet view ignores the commitment; the average view's packets carry σ_s² + 0.25 σ_c².
  EXPECT_EQ(per.sigma2_mm2(), s2);
  EXPECT_NEAR(avg.sigma2_mm2(), ss + 0.25 * (s2 - ss), 1e-9);
  EXPECT_EQ(avg.update_obs()[2], avg.sigma2_mm2());
  EXPECT_EQ(avg.gain_obs()[4], avg.sigma2_mm2());
  EXPECT_EQ(b.back().sigma2_mm2, avg.sigma2_mm2());
  EXPECT_EQ(b.back().psnr_db, 20.0);  // the row's PSNR stays the average power's
  // With the hold Rx and no delay, x̃ is the last packet: x̃ - x̂_b is the packet's noise. Same draws, so
  // the noise is exactly half (std ratio sqrt(0.25)) up to the sensing share.
  for (size_t i = 0; i < a.size(); ++i) {
    const Vec3 na = a[i].x_tilde - a[i].x_hat_b, nb = b[i].x_tilde - b[i].x_hat_b;
    EXPECT_NEAR((nb - 0.5 * na).norm(), 0.0, 1e-6 * (1.0 + na.norm())) << i;
  }
  avg.set_committed_dc(0.04);  // below the 10 dB cap: the peak power
  episode(avg);
  EXPECT_NEAR(avg.sigma2_mm2(), ss + 0.1 * (s2 - ss), 1e-9);
  EXPECT_THROW(avg.set_committed_dc(1.5), Error);
  EXPECT_THROW(avg.set_committed_dc(-0.5), Error);
  EXPECT_EQ(avg.committed_dc(), 0.04);
}
