// The soft send (agents/soft_send.hpp): its Boltzmann probability, the error diffusion that draws the
// sends, and a D3QN update policy file that carries its temperature. Its known-optimum task is in
// tests/rl/test_send_cost.cpp (KnownOptimum.TheSoftSendMeetsASetPointThatNoDeterministicPolicyCan).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "agents/d3qn.hpp"
#include "agents/policy_models.hpp"
#include "agents/soft_send.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

using namespace isc3;
namespace fs = std::filesystem;

TEST(SoftSend, ProbabilityIsTheLogisticOfTheGapOverTheTemperature) {
  const SoftSend s(0.1);
  EXPECT_DOUBLE_EQ(s.probability(0), 0.5);
  EXPECT_NEAR(s.probability(0.1), 1 / (1 + std::exp(-1.0)), 1e-15);
  EXPECT_NEAR(s.probability(-0.2) + s.probability(0.2), 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.probability(-1e6), 0.0);
  const SoftSend greedy(0);
  EXPECT_EQ(greedy.probability(1e-9), 1.0);
  EXPECT_EQ(greedy.probability(-1e-9), 0.0);
  EXPECT_THROW(SoftSend(-0.1), Error);
  EXPECT_THROW(SoftSend(std::numeric_limits<double>::infinity()), Error);
  EXPECT_THROW(SoftSend(std::nan("")), Error);
}

TEST(SoftSend, ErrorDiffusionSendsEverySthSlotAtAConstantProbability) {
  for (int every : {1, 2, 3, 7, 10}) {
    SoftSend s(1.0);
    const double p = (1.0 + 1e-9) / every;  // a hair above 1 / every, clear of rounding at the ½ threshold
    const double gap = every == 1 ? 50.0 : std::log(p / (1 - p));  // σ(gap / 1) = p
    int last = -1, sends = 0;
    for (int t = 0; t < 10 * every; ++t) {
      if (!s.decide(gap)) continue;
      if (last >= 0) {
        EXPECT_EQ(t - last, every) << "every " << every << " at slot " << t;
      }
      last = t;
      ++sends;
    }
    EXPECT_EQ(sends, 10) << "every " << every;
  }
}

TEST(SoftSend, SendsDifferFromTheSumOfProbabilitiesByLessThanOne) {
  SoftSend s(0.05);
  Rng gaps(11);
  double sum_p = 0;
  long sends = 0;
  for (int t = 0; t < 20000; ++t) {
    const double g = gaps.uniform(-0.2, 0.2);
    sum_p += s.probability(g);
    sends += s.decide(g);
    ASSERT_LT(std::abs(double(sends) - sum_p), 1.0) << "slot " << t;
  }
  s.reset();
  EXPECT_EQ(s.accumulator(), 0);
  SoftSend greedy(0);  // T = 0 is argmax and keeps no state
  EXPECT_EQ(greedy.decide(0.01), 1);
  EXPECT_EQ(greedy.decide(-0.01), 0);
  EXPECT_EQ(greedy.decide(0.0), 0);
  EXPECT_EQ(greedy.accumulator(), 0);
}

// A policy file written with a temperature evaluates as the soft send of the same network: the same
// decisions as a SoftSend fed the network's Q gaps, reset() starts over, warm-up slots send without
// moving the accumulator; without the temperature the file is the argmax policy it always was.
TEST(SoftSend, APolicyFileCarriesTheTemperature) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_soft_send";
  fs::create_directories(dir);
  Rng rng(4);
  D3qn q({}, rng);
  const std::string soft_path = (dir / "soft.isc3nn").string(), plain_path = (dir / "plain.isc3nn").string();
  save_policy(soft_path, PolicyKind::D3qnUpdate, q.online(), ObsScale{}, "test", 1.0);
  save_policy(plain_path, PolicyKind::D3qnUpdate, q.online(), ObsScale{});
  auto soft = load_update_policy(soft_path, Config{});
  auto plain = load_update_policy(plain_path, Config{});
  EXPECT_DOUBLE_EQ(dynamic_cast<NetUpdatePolicy&>(*soft).send_temperature(), 1.0);
  EXPECT_DOUBLE_EQ(dynamic_cast<NetUpdatePolicy&>(*plain).send_temperature(), 0.0);
  for (int pass = 0; pass < 2; ++pass) {
    soft->reset();
    SoftSend ref(1.0);
    Rng obs(9);
    int sends = 0, differs = 0;
    for (int i = 0; i < 300; ++i) {
      const UpdateObs o(obs.uniform(-2, 0), double(obs.below(60)), obs.uniform(5, 50000));
      TxView tx;
      tx.warmup = i % 50 < 5;
      const int a = soft->act(o, tx);
      if (tx.warmup) {
        EXPECT_EQ(a, 1);
        continue;
      }
      const int expect = ref.decide(q.q_gap(normalise_update_obs(o, ObsScale{})));
      ASSERT_EQ(a, expect) << "pass " << pass << " slot " << i;
      sends += a;
      differs += a != plain->act(o, tx);
      EXPECT_EQ(plain->act(o, tx), q.greedy(normalise_update_obs(o, ObsScale{})));
    }
    EXPECT_GT(differs, 0);  // the soft send is not argmax
    EXPECT_GT(sends, 0);
  }
  EXPECT_THROW(save_policy(soft_path, PolicyKind::D3qnUpdate, q.online(), ObsScale{}, "", -1), Error);
  Td3 td3({}, rng);
  EXPECT_THROW(save_policy(soft_path, PolicyKind::Td3Gain, td3.actor(), ObsScale{}, "", 0.1), Error);
  // A file whose temperature is not a positive number is refused with its path.
  {
    nn::TensorFileWriter out("isc3-policy update d3qn; bad");
    q.online().params().save_into(out, "net.");
    const double sc[2] = {ObsScale{}.tau_slots, ObsScale{}.dx_mm}, bad = -0.5;
    out.add("obs_scale", sc, 2, 1);
    out.add("send_temperature", &bad, 1, 1);
    out.write((dir / "bad.isc3nn").string());
    try {
      load_update_policy((dir / "bad.isc3nn").string(), Config{});
      FAIL() << "a negative temperature was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.isc3nn"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("send_temperature"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}
