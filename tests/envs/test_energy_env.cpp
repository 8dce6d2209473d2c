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

namespace {
int64_t sends(const std::vector<SlotInfo>& slots) {
  int64_t n = 0;
  for (const auto& s : slots) n += s.a;
  return n;
}
}  // namespace

// The budget guard (docs/env.md "The budget guard"): a Tx that would send every slot is held to d L
// packets in the episode, warm-up included, at a steady rate after the warm-up; one that sends less
// than its budget is left alone, bit for bit; the per-packet view has no budget to guard.
TEST(EnergyEnv, TheBudgetGuardHoldsTheSendsToTheCommittedDutyCycle) {
  for (double d : {0.1, 0.25, 0.5}) {
    Config c = case1_config("average", d);
    c.channel.budget_burst = 2;
    TeleopEnv env(c);
    const auto slots = episode(env);
    const int64_t n = sends(slots), budget = int64_t(std::floor(d * 240 + 1e-9));
    // Every warm-up slot sends; after it the 240 - 20 slots carry d 240 - 20 packets in all.
    EXPECT_LE(n, budget) << d;
    EXPECT_GE(n, budget - 1) << d;
    for (int i = 0; i < 20; ++i) EXPECT_EQ(slots[size_t(i)].a, 1);
    // Steady: no stretch after the warm-up without a send longer than twice the mean gap.
    const double gap = 220.0 / double(std::max<int64_t>(1, n - 20));
    int64_t run = 0, longest = 0;
    for (size_t i = 20; i < slots.size(); ++i) longest = std::max(longest, run = slots[i].a ? 0 : run + 1);
    EXPECT_LE(double(longest), 2 * gap + 1) << d;
  }
  // A commitment below the warm-up's share leaves no packets after it.
  {
    Config c = case1_config("average", 0.05);
    c.channel.budget_burst = 1;
    TeleopEnv env(c);
    EXPECT_EQ(sends(episode(env)), 20);
  }
  // Every 16th sample with d = 0.25: 13 sends after the warm-up (slots 32, 48, ..., 224) against a
  // budget of 40, with 13 slots of tokens before the first: the same episode bit for bit.
  Config off = case1_config("average", 0.25), on = off;
  off.env.update_policy = on.env.update_policy = "every_s";
  off.env.every_s = on.env.every_s = 16;
  on.channel.budget_burst = 1;
  TeleopEnv a(off), b(on);
  const auto sa = episode(a), sb = episode(b);
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].a, sb[i].a) << i;
    EXPECT_EQ(sa[i].e_mm, sb[i].e_mm) << i;
  }
  EXPECT_EQ(sends(sb), 20 + 13);
  // The per-packet view ignores it.
  Config per = case1_config("per_packet", 0.25), per_guard = per;
  per_guard.channel.budget_burst = 2;
  TeleopEnv p(per), q(per_guard);
  EXPECT_EQ(sends(episode(p)), 240);
  EXPECT_EQ(sends(episode(q)), 240);
  // A burst below one packet would never send: refused.
  Config bad = case1_config("average", 0.25);
  bad.channel.budget_burst = 0.5;
  EXPECT_THROW(bad.validate(), Error);
}
