#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

using namespace isc3;

TEST(Mapping, BoxCornersMapOntoBoxCorners) {
  const Config c;
  TouchToPanda m(c.spaces);
  const Vec3 lo = m.map(to_vec(c.spaces.touch_lo_mm)), hi = m.map(to_vec(c.spaces.touch_hi_mm));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(lo[i], c.spaces.panda_lo_mm[i], 1e-12);
    EXPECT_NEAR(hi[i], c.spaces.panda_hi_mm[i], 1e-12);
  }
  // Scale per axis: 400/368, 400/250, 400/320.
  EXPECT_NEAR(m.scale()[0], 400.0 / 368.0, 1e-15);
  EXPECT_NEAR(m.scale()[1], 400.0 / 250.0, 1e-15);
  EXPECT_NEAR(m.scale()[2], 400.0 / 320.0, 1e-15);
  // Touch centre maps to Panda centre (0, 0, 200).
  const Vec3 mid = m.map(0.5 * (to_vec(c.spaces.touch_lo_mm) + to_vec(c.spaces.touch_hi_mm)));
  EXPECT_NEAR(mid[0], 0.0, 1e-12);
  EXPECT_NEAR(mid[1], 0.0, 1e-12);
  EXPECT_NEAR(mid[2], 200.0, 1e-12);
}

TEST(Mapping, RoundTrip) {
  TouchToPanda m(Config{}.spaces);
  Rng r(3);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 x(r.uniform(-105, 263), r.uniform(-100, 150), r.uniform(-220, 100));
    EXPECT_LT((m.unmap(m.map(x)) - x).norm(), 1e-10);
  }
}

TEST(Noise, SigmaFromPsnr) {
  const Config c;
  EXPECT_DOUBLE_EQ(panda_range_sq_mm2(c.spaces), 480000.0);
  EXPECT_NEAR(std::sqrt(sigma2_from_psnr(30.0)), 21.9089, 1e-4);  // docs/spec.md §3: 30 dB -> 21.9 mm
  EXPECT_NEAR(std::sqrt(sigma2_from_psnr(40.0)), 6.9282, 1e-4);   // 40 dB -> 6.9 mm
  EXPECT_NEAR(psnr_from_sigma2(sigma2_from_psnr(23.5)), 23.5, 1e-12);
  EXPECT_NEAR(channel_sigma2(480.0, 0.025), 480.0 - 0.000625, 1e-12);
  EXPECT_EQ(channel_sigma2(0.0001, 0.025), 0.0);
}

TEST(Noise, ChannelNoiseHasTheConfiguredSigma) {
  ChannelConfig cc;
  const double sigma = std::sqrt(sigma2_from_psnr(30.0));
  Channel ch(cc, sigma, Rng(5));
  const int n = 50000;
  double s2 = 0, s1 = 0;
  for (int i = 0; i < n; ++i) {
    auto p = ch.step(true, Vec3(1, 2, 3));
    ASSERT_TRUE(p);
    const Vec3 d = p->value_mm - Vec3(1, 2, 3);
    s1 += d.sum();
    s2 += d.squaredNorm();
  }
  const double var = s2 / (3.0 * n);
  EXPECT_NEAR(var / (sigma * sigma), 1.0, 5 * std::sqrt(2.0 / (3 * n)));
  EXPECT_NEAR(s1 / (3.0 * n), 0.0, 5 * sigma / std::sqrt(3.0 * n));
}

// The energy view: a packet's channel noise variance is sigma_c^2 max(d, 0.1) under the average power model.
TEST(Noise, AveragePowerScalesTheNoiseOfEveryPacket) {
  ChannelConfig cc;
  cc.power_model = "average";
  const double sigma = std::sqrt(sigma2_from_psnr(20.0));  // 69.3 mm
  const int n = 50000;
  for (const double d : {1.0, 0.25, 0.04}) {
    Channel ch(cc, sigma, Rng(11), d);
    const double want = sigma * sigma * std::max(d, 0.1);
    EXPECT_DOUBLE_EQ(ch.sigma_mm() * ch.sigma_mm(), want);
    double s2 = 0;
    int delivered = 0;
    for (int i = 0; i < n; ++i) {
      const bool send = i % 3 != 2;  // what is not sent costs nothing and changes nothing
      auto p = ch.step(send, Vec3(1, 2, 3));
      ASSERT_EQ(p.has_value(), send);
      if (!p) continue;
      s2 += (p->value_mm - Vec3(1, 2, 3)).squaredNorm();
      ++delivered;
    }
    // The sample variance over 3 * delivered normal draws: relative std sqrt(2 / (3 delivered)) = 0.0045; 5 of them.
    const double var = s2 / (3.0 * delivered);
    EXPECT_NEAR(var / want, 1.0, 5 * std::sqrt(2.0 / (3.0 * delivered))) << "d = " << d;
  }
}

TEST(Noise, PowerModelFactorsExcessAndGain) {
  ChannelConfig per, avg;
  avg.power_model = "average";
  EXPECT_EQ(packet_noise_factor(per, 0.2), 1.0);
  EXPECT_EQ(packet_noise_factor(avg, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(packet_noise_factor(avg, 0.25), 0.25);
  EXPECT_DOUBLE_EQ(packet_noise_factor(avg, 0.05), 0.1);  // the 10 dB peak-to-average cap
  EXPECT_DOUBLE_EQ(packet_noise_factor(avg, 0.0), 0.1);
  avg.peak_to_average_db = 6.0;
  EXPECT_NEAR(packet_noise_factor(avg, 0.1), 0.251189, 1e-6);
  avg.peak_to_average_db = 10.0;
  EXPECT_THROW(packet_noise_factor(avg, 1.5), Error);
  EXPECT_THROW(packet_noise_factor(avg, -0.1), Error);
  EXPECT_NEAR(snr_gain_db(0.1), 10.0, 1e-12);
  EXPECT_NEAR(snr_gain_db(0.5), 3.0103, 1e-4);
  EXPECT_EQ(snr_gain_db(1.0), 0.0);
  // Sending 0.3 after committing to 0.2 spends 1.5 budgets; below 0.1 the packets cost the 10 P peak.
  EXPECT_NEAR(budget_excess(avg, 0.2, 0.3), 0.5, 1e-12);
  EXPECT_EQ(budget_excess(avg, 0.2, 0.15), 0.0);
  EXPECT_NEAR(budget_excess(avg, 0.05, 0.12), 0.2, 1e-12);
  EXPECT_EQ(budget_excess(avg, 0.05, 0.09), 0.0);
  EXPECT_EQ(budget_excess(per, 0.2, 1.0), 0.0);
  // A delivered packet's noise, sensing included: sigma_s^2 + f sigma_c^2; exactly sigma^2 when f = 1.
  const double s2 = sigma2_from_psnr(30.0);
  EXPECT_EQ(delivered_sigma2(s2, 0.025, 1.0), s2);
  EXPECT_NEAR(delivered_sigma2(s2, 0.025, 0.25), 0.025 * 0.025 + 0.25 * (s2 - 0.025 * 0.025), 1e-9);
}

TEST(Channel, NothingSentNothingArrives) {
  Channel ch(ChannelConfig{}, 1.0, Rng(1));
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(ch.step(false, Vec3::Zero()));
}

TEST(Channel, BernoulliLossRate) {
  ChannelConfig cc;
  cc.loss_model = "bernoulli";
  cc.loss_p = 0.2;
  Channel ch(cc, 0.0, Rng(8));
  const int n = 100000;
  int arrived = 0;
  for (int i = 0; i < n; ++i) arrived += ch.step(true, Vec3::Zero()).has_value();
  EXPECT_NEAR(1.0 - double(arrived) / n, 0.2, 5 * std::sqrt(0.16 / n));
  EXPECT_EQ(ch.lost(), n - arrived);
}

TEST(Channel, GilbertElliottLossesComeInBursts) {
  ChannelConfig cc;
  cc.loss_model = "gilbert_elliott";
  cc.ge_p_good_to_bad = 0.02;
  cc.ge_p_bad_to_good = 0.2;
  cc.ge_loss_good = 0.0;
  cc.ge_loss_bad = 1.0;
  Channel ch(cc, 0.0, Rng(9));
  const int n = 200000;
  int lost = 0, bursts = 0;
  bool prev_lost = false;
  for (int i = 0; i < n; ++i) {
    const bool l = !ch.step(true, Vec3::Zero()).has_value();
    lost += l;
    bursts += l && !prev_lost;
    prev_lost = l;
  }
  // Stationary P(bad) = p_gb / (p_gb + p_bg) = 0.02 / 0.22; mean burst length 1 / p_bg = 5.
  EXPECT_NEAR(double(lost) / n, 0.02 / 0.22, 0.01);
  EXPECT_NEAR(double(lost) / bursts, 5.0, 0.5);
}

TEST(Channel, ConstantDelay) {
  ChannelConfig cc;
  cc.delay_slots = 3;
  Channel ch(cc, 0.0, Rng(1));
  for (int i = 0; i < 10; ++i) {
    auto p = ch.step(i == 2, Vec3(i, 0, 0));
    if (i == 5) {
      ASSERT_TRUE(p);
      EXPECT_EQ(p->sent_slot, 2);
      EXPECT_DOUBLE_EQ(p->value_mm[0], 2.0);
    } else {
      EXPECT_FALSE(p) << "slot " << i;
    }
  }
}

// Every packet arrives delay_slots after it was sent, in order, with the ring of packets in flight full
// (sent every slot) and wrapping many times, with gaps in the sending, and with no delay.
TEST(Channel, ConstantDelayOverManySlots) {
  for (const int64_t delay : {0, 1, 4}) {
    ChannelConfig cc;
    cc.delay_slots = delay;
    Channel ch(cc, 0.0, Rng(1));
    int arrived = 0;
    const auto sent = [](int slot) { return slot >= 0 && (slot < 100 || slot % 3 == 0); };  // 133 of 200
    for (int i = 0; i < 200; ++i) {
      auto p = ch.step(sent(i), Vec3(i, 0, 0));
      ASSERT_EQ(p.has_value(), sent(i - int(delay))) << "delay " << delay << ", slot " << i;
      if (!p) continue;
      ++arrived;
      EXPECT_EQ(p->sent_slot, i - delay);
      EXPECT_EQ(p->value_mm[0], double(i - delay));
    }
    EXPECT_EQ(arrived, delay == 4 ? 132 : 133) << "delay " << delay;  // with delay 4 the last one is still under way
  }
}

TEST(Huber, Values) {
  EXPECT_DOUBLE_EQ(huber(0.0, 5.0), 0.0);
  EXPECT_DOUBLE_EQ(huber(2.0, 5.0), 2.0);
  EXPECT_DOUBLE_EQ(huber(5.0, 5.0), 12.5);   // continuous at delta: 5*5 - 12.5 = 12.5 = 25/2
  EXPECT_DOUBLE_EQ(huber(10.0, 5.0), 37.5);  // 50 - 12.5
  // Continuity of value at the threshold from below.
  EXPECT_NEAR(huber(5.0 - 1e-9, 5.0), 12.5, 1e-7);
}

TEST(UpdateReward, Constants) {
  UpdateReward r(5.0, 20.0);
  EXPECT_DOUBLE_EQ(r.c1, 12.5);
  EXPECT_DOUBLE_EQ(r.c2, 17.5 / 15.0);
  EXPECT_DOUBLE_EQ(r(1, 2.0), -2.0);
  EXPECT_DOUBLE_EQ(r(0, 2.0), (17.5 / 15.0) * (12.5 - 2.0));
}

// Paper Property 1, for many random 0 < delta_l < delta_u and errors in each region.
TEST(UpdateReward, PropertyOneHoldsForRandomThresholds) {
  Rng g(2024);
  for (int k = 0; k < 2000; ++k) {
    const double dl = g.uniform(0.01, 50.0);
    const double du = dl + g.uniform(1e-3, 100.0);
    UpdateReward r(dl, du);
    const double e_small = g.uniform(0.0, dl * (1 - 1e-9));
    EXPECT_GT(r(0, e_small), r(1, e_small)) << dl << " " << du << " " << e_small;
    EXPECT_NEAR(r(0, du), r(1, du), 1e-9 * (1 + std::abs(r(1, du))));
    const double e_big = du * (1.0 + g.uniform(1e-6, 10.0));
    EXPECT_LT(r(0, e_big), r(1, e_big)) << dl << " " << du << " " << e_big;
    // In (delta_l, delta_u) not sending still pays more (the trade-off region).
    const double e_mid = g.uniform(dl, du);
    if (e_mid < du * (1 - 1e-9)) {
      EXPECT_GT(r(0, e_mid), r(1, e_mid) - 1e-9 * (1 + std::abs(r(1, e_mid))));
    }
  }
}

// The derivative of r(a=0) for e >= delta_l is -c2 * delta_l (the paper's appendix writes
// (0.5 delta_l^2 - delta_u)/(delta_u - delta_l), a slip); it is steeper than r(a=1)'s -delta_l.
TEST(UpdateReward, SlopesAboveThreshold) {
  UpdateReward r(5.0, 20.0);
  const double h = 1e-6, e = 12.0;
  const double s0 = (r(0, e + h) - r(0, e - h)) / (2 * h), s1 = (r(1, e + h) - r(1, e - h)) / (2 * h);
  EXPECT_NEAR(s0, -r.c2 * 5.0, 1e-6);
  EXPECT_NEAR(s1, -5.0, 1e-6);
  EXPECT_LT(s0, s1);
}

TEST(Metrics, DutyCycleOnHandMadeSequence) {
  DutyCycle dc;
  const int a[] = {1, 1, 1, 0, 0, 1, 0, 0, 0, 1};
  for (int i = 0; i < 10; ++i) dc.add(a[i], i < 3);
  EXPECT_DOUBLE_EQ(dc.dc(), 5.0 / 10.0);
  EXPECT_DOUBLE_EQ(dc.dc_after_warmup(), 2.0 / 7.0);
}

TEST(Metrics, ErrorStatsOnHandMadeSequence) {
  std::vector<double> e;
  for (int i = 1; i <= 100; ++i) e.push_back(i);
  const ErrorStats s = error_stats(e);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  EXPECT_NEAR(s.p95, 95.05, 1e-12);  // numpy.percentile(1..100, 95) = 95.05
  EXPECT_EQ(s.n, 100);
  EXPECT_DOUBLE_EQ(percentile({3, 1, 2}, 50), 2.0);
  EXPECT_DOUBLE_EQ(percentile({7}, 95), 7.0);
  EXPECT_EQ(error_stats({}).n, 0);
}
