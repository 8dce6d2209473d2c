// The send map of an update policy (agents/send_map.hpp): the greedy decision over a grid of the
// policy's observation, checked on policies whose rule is known, and the thresholds read from it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "agents/d3qn.hpp"
#include "agents/policy_models.hpp"
#include "agents/send_map.hpp"
#include "agents/soft_send.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

using namespace isc3;

namespace {
constexpr double kRange = 480000.0;  // the default Panda box's range², mm²

// Sends iff τ̂ >= 3 or m >= 1, and checks that it is given the map's σ².
class TauOrM final : public UpdatePolicy {
 public:
  explicit TauOrM(double s2) : s2_(s2) {}
  int act(const UpdateObs& o, const TxView& tx) override {
    EXPECT_DOUBLE_EQ(o[2], s2_);
    EXPECT_DOUBLE_EQ(tx.sigma2_mm2, s2_);
    EXPECT_FALSE(tx.has_rx_mirror);
    return o[1] >= 3 || o[0] >= 1;
  }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<TauOrM>(*this); }
  std::string name() const override { return "tau_or_m"; }

 private:
  double s2_;
};

// A trigger on the copy of the Rx whose threshold grows with τ̂: sends iff ê_skip > 4 + 2 τ̂ mm; with
// `dip`, it also skips in a band 30-34 mm (a decision that is not monotone in ê_skip).
class GrowingTrigger final : public UpdatePolicy {
 public:
  explicit GrowingTrigger(bool dip = false) : dip_(dip) {}
  int act(const UpdateObs& o, const TxView& tx) override {
    EXPECT_TRUE(tx.has_rx_mirror);
    const double e = (tx.x_hat_b_mm - tx.rx_skip_mm).norm();
    if (dip_ && e >= 30 && e <= 34) return 0;
    return e > 4 + 2 * o[1];
  }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<GrowingTrigger>(*this); }
  std::string name() const override { return "growing_trigger"; }
  bool needs_rx_mirror() const override { return true; }

 private:
  bool dip_;
};
}  // namespace

TEST(SendMap, ReadsAPolicyOnThePaperFeatures) {
  TauOrM p(sigma2_from_psnr(40, kRange));
  const SendMap map = send_map(p, 40, kRange, {-1, 0, 1}, {0, 1, 2, 3, 10}, {0, 5, 10});
  EXPECT_FALSE(map.mirror);
  ASSERT_EQ(map.e_skip_mm.size(), 1u) << "without the copy the third axis is one point";
  ASSERT_EQ(map.sends.size(), 3u * 5u);
  for (size_t im = 0; im < 3; ++im)
    for (size_t it = 0; it < 5; ++it) EXPECT_EQ(map.send(im, it), map.tau[it] >= 3 || map.m[im] >= 1) << im << " " << it;
  const std::string t = send_map_table(map);
  EXPECT_NE(t.find("| -1.00 | . | . | . | S | S |"), std::string::npos) << t;
  EXPECT_NE(t.find("| +1.00 | S | S | S | S | S |"), std::string::npos) << t;
}

TEST(SendMap, ReadsTheThresholdOfATriggerOnTheRxCopy) {
  GrowingTrigger p;
  std::vector<double> e;
  for (double x = 0; x <= 40; x += 2) e.push_back(x);
  const SendMap map = send_map(p, 30, kRange, {0}, {0, 1, 5, 10, 20}, e);
  EXPECT_TRUE(map.mirror);
  EXPECT_DOUBLE_EQ(map.threshold_mm(0, 0), 6);   // sends iff e > 4: from 6 on the 2 mm grid
  EXPECT_DOUBLE_EQ(map.threshold_mm(0, 1), 8);   // e > 6
  EXPECT_DOUBLE_EQ(map.threshold_mm(0, 2), 16);  // e > 14
  EXPECT_DOUBLE_EQ(map.threshold_mm(0, 3), 26);  // e > 24
  EXPECT_EQ(map.threshold_mm(0, 4), -1) << "e > 44 is off the grid: never";
  const std::string t = send_map_table(map);
  EXPECT_NE(t.find("| +0.00 | 6 | 8 | 16 | 26 | never |"), std::string::npos) << t;

  GrowingTrigger dip(true);
  const SendMap d = send_map(dip, 30, kRange, {0}, {0}, e);
  EXPECT_TRUE(std::isnan(d.threshold_mm(0, 0))) << "sends from 6 mm, skips at 30-34: not a threshold";
  EXPECT_NE(send_map_table(d).find("not monotone"), std::string::npos);
}

TEST(SendMap, RefusesEmptyGridsAndNegativeTau) {
  GrowingTrigger p;
  EXPECT_THROW(send_map(p, 30, kRange, {}, {0}, {0}), Error);
  EXPECT_THROW(send_map(p, 30, kRange, {0}, {}, {0}), Error);
  EXPECT_THROW(send_map(p, 30, kRange, {0}, {-1}, {0}), Error);
  EXPECT_THROW(send_map(p, 30, kRange, {0}, {0}, {}), Error);
}

// A policy file with the soft send: the map holds its send probabilities σ(ΔQ / T), its decisions are
// p ≥ ½, and the table prints the probabilities. A greedy file's map has none.
TEST(SendMap, ReadsTheSendProbabilitiesOfTheSoftSend) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "isc3_test_send_map_soft";
  fs::create_directories(dir);
  Rng rng(7);
  D3qn q({}, rng);
  const std::string path = (dir / "soft.isc3nn").string(), plain_path = (dir / "plain.isc3nn").string();
  save_policy(path, PolicyKind::D3qnUpdate, q.online(), ObsScale{}, "", 0.05);
  save_policy(plain_path, PolicyKind::D3qnUpdate, q.online(), ObsScale{});
  const auto soft = load_update_policy(path, Config{});
  const auto plain = load_update_policy(plain_path, Config{});
  const std::vector<double> m{-1, 0, 1};
  const std::vector<int> tau{0, 2, 10, 40};
  const SendMap map = send_map(*soft, 30, kRange, m, tau, {0});
  ASSERT_EQ(map.probability.size(), m.size() * tau.size());
  const SoftSend ref(0.05);
  const double s2 = sigma2_from_psnr(30, kRange);
  int between = 0;
  for (size_t i = 0; i < m.size(); ++i)
    for (size_t j = 0; j < tau.size(); ++j) {
      const double p = ref.probability(q.q_gap(normalise_update_obs(UpdateObs(m[i], double(tau[j]), s2), ObsScale{})));
      EXPECT_NEAR(map.probability[i * tau.size() + j], p, 1e-12) << i << "," << j;
      EXPECT_EQ(map.send(i, j), p >= 0.5) << i << "," << j;
      between += p > 0.01 && p < 0.99;
    }
  EXPECT_GT(between, 0);  // the probabilities are not all 0 or 1
  EXPECT_NE(send_map_table(map).find("send probability at 30.0 dB"), std::string::npos);
  EXPECT_TRUE(send_map(*plain, 30, kRange, m, tau, {0}).probability.empty());
  fs::remove_all(dir);
}
