// A gain decision that lasts (agents/gain_hold.hpp, [agents] gain_hold): the macro step the gain learner
// sees, a gain policy file that acts every N slots, and the trainer's refusal where no gain is learned.
// Its known-optimum task is in tests/rl/test_known_optimum.cpp (KnownOptimum.Td3WithAHeldDecision...).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "agents/d3qn.hpp"
#include "agents/gain_hold.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/policy_models.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"
#include "tests/support/rl_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {
GainObsF state(float x) {
  GainObsF s = GainObsF::Zero();
  s[0] = x;
  return s;
}
}  // namespace

// N = 3, γ = 0.5: slots 0-5 with rewards 1..6. The decision of slot 0 closes in slot 3 with
// R = 1 + 0.5·2 + 0.25·3 = 2.75 and s' = the state of slot 3; the one of slot 3 closes at the terminal
// slot 5 with R = 4 + 0.5·5 + 0.25·6 = 8 and done; a decision cut short by reset() is dropped.
TEST(GainHold, TheMacroStepSumsTheDiscountedRewardsOfItsSlots) {
  GainHold h(3, 0.5);
  EXPECT_DOUBLE_EQ(h.discount(), 0.125);
  std::vector<Transition> closed;
  for (int slot = 0; slot < 6; ++slot) {
    EXPECT_EQ(h.due(), slot % 3 == 0) << slot;
    if (h.due())
      if (auto t = h.decide(state(float(slot)), 0.1f * float(slot))) closed.push_back(*t);
    EXPECT_FLOAT_EQ(h.action(), 0.1f * float(slot - slot % 3));
    h.add(slot + 1.0);
  }
  if (auto t = h.terminal()) closed.push_back(*t);
  ASSERT_EQ(closed.size(), 2u);
  EXPECT_FLOAT_EQ(closed[0].sg[0], 0);
  EXPECT_FLOAT_EQ(closed[0].k, 0);
  EXPECT_FLOAT_EQ(closed[0].r_gain, 2.75f);
  EXPECT_FLOAT_EQ(closed[0].sg_next[0], 3);
  EXPECT_FALSE(closed[0].done);
  EXPECT_FLOAT_EQ(closed[1].sg[0], 3);
  EXPECT_FLOAT_EQ(closed[1].k, 0.3f);
  EXPECT_FLOAT_EQ(closed[1].r_gain, 8.0f);
  EXPECT_TRUE(closed[1].done);
  EXPECT_FALSE(h.terminal()) << "closed once";

  // A decision that the episode's end cuts short has no next state: reset() drops it.
  h.reset();
  EXPECT_TRUE(h.due());
  EXPECT_FALSE(h.decide(state(7), 0.5f));
  h.add(1);
  h.reset();
  EXPECT_FALSE(h.decide(state(8), 0.5f)) << "the decision before reset() is not closed into the next episode";

  // N = 1 closes a decision in every slot with its own reward: the paper's per-slot transition.
  GainHold one(1, 0.99);
  EXPECT_DOUBLE_EQ(one.discount(), 0.99);
  EXPECT_FALSE(one.decide(state(0), 0.2f));
  one.add(-4);
  ASSERT_TRUE(one.due());
  const auto t = one.decide(state(1), 0.3f);
  ASSERT_TRUE(t);
  EXPECT_FLOAT_EQ(t->r_gain, -4.0f);
  EXPECT_FLOAT_EQ(t->sg_next[0], 1);

  EXPECT_THROW(GainHold(0, 0.9), Error);
  EXPECT_THROW(GainHold(2, 1.5), Error);
  EXPECT_THROW(GainHold(2, std::nan("")), Error);
}

// A gain policy file written with gain_hold = 5 gives the network's action in slots 0, 5, 10, ... after
// reset() and holds it in between whatever the observation; without the key it acts in every slot.
TEST(GainHold, APolicyFileCarriesTheHoldAndActsEveryNthSlot) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_gain_hold";
  fs::create_directories(dir);
  Rng rng(5);
  Td3 td3({}, rng);
  const std::string held_path = (dir / "held.isc3nn").string(), plain_path = (dir / "plain.isc3nn").string();
  save_policy(held_path, PolicyKind::Td3Gain, td3.actor(), ObsScale{}, "test", 0, 5);
  save_policy(plain_path, PolicyKind::Td3Gain, td3.actor(), ObsScale{});
  auto held = load_gain_policy(held_path, Config{});
  auto plain = load_gain_policy(plain_path, Config{});
  EXPECT_EQ(dynamic_cast<const NetGainPolicy&>(*held).gain_hold(), 5);
  EXPECT_EQ(dynamic_cast<const NetGainPolicy&>(*plain).gain_hold(), 1);
  for (int pass = 0; pass < 2; ++pass) {
    held->reset();
    Rng obs(13);
    double decided = 0;
    int changes = 0;
    for (int slot = 0; slot < 40; ++slot) {
      GainObs o;
      o << obs.uniform(-30, 30), obs.uniform(-30, 30), obs.uniform(-30, 30), double(obs.below(2)), obs.uniform(5, 50000);
      const double k_plain = plain->act(o);
      EXPECT_DOUBLE_EQ(k_plain, double(td3.act(normalise_gain_obs(o, ObsScale{}))));
      const double k = held->act(o);
      if (slot % 5 == 0) {
        EXPECT_DOUBLE_EQ(k, k_plain) << "pass " << pass << " slot " << slot;
        changes += slot > 0 && k != decided;
        decided = k;
      } else {
        EXPECT_DOUBLE_EQ(k, decided) << "held in slot " << slot;
      }
    }
    EXPECT_GT(changes, 3) << "the decisions differ with the observation";
  }
  // A hold on an update policy, or of a bad size, is refused at save and at load, naming the file.
  D3qn q({}, rng);
  EXPECT_THROW(save_policy(held_path, PolicyKind::D3qnUpdate, q.online(), ObsScale{}, "", 0, 5), Error);
  EXPECT_THROW(save_policy(held_path, PolicyKind::Td3Gain, td3.actor(), ObsScale{}, "", 0, 0), Error);
  for (double bad : {0.0, 2.5, 5000.0, std::nan("")}) {
    const std::string path = (dir / "bad.isc3nn").string();
    nn::TensorFileWriter out("isc3-policy gain td3; bad");
    td3.actor().params().save_into(out, "net.");
    const double sc[2] = {ObsScale{}.tau_slots, ObsScale{}.dx_mm};
    out.add("obs_scale", sc, 2, 1);
    out.add("gain_hold", &bad, 1, 1);
    out.write(path);
    try {
      load_gain_policy(path, Config{});
      ADD_FAILURE() << "gain_hold " << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.isc3nn"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("gain_hold"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

// The learner's discount is γ^N with a hold; the schemes without a learned off-policy gain refuse it.
TEST(GainHold, TheTrainerDiscountsByTheHoldAndRefusesItWithoutALearnedGain) {
  Config cfg = test_support::small_rl_config();
  EXPECT_DOUBLE_EQ(td3_options(cfg).gamma, cfg.agents.gamma);
  cfg.agents.gain_hold = 10;
  EXPECT_NEAR(td3_options(cfg).gamma, std::pow(cfg.agents.gamma, 10), 1e-15);
  EXPECT_NEAR(sac_options(cfg).gamma, std::pow(cfg.agents.gamma, 10), 1e-15);
  for (Scheme scheme : {Scheme::Case5, Scheme::Case7}) {
    TrainerOptions o;
    o.scheme = scheme;
    o.progress = false;
    o.out_dir = (fs::temp_directory_path() / ("isc3_test_gain_hold_refuses_" + scheme_name(scheme))).string();
    try {
      HrMadrlTrainer(cfg, o).run();
      ADD_FAILURE() << scheme_name(scheme) << " trained with gain_hold";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("gain_hold"), std::string::npos) << e.what();
    }
    fs::remove_all(o.out_dir);
  }
}
