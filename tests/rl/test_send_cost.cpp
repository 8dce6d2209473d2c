// The rate knob (agents/send_cost.hpp): the cost per send's interpolation over PSNR knots, its dual
// step, the greedy duty cycle, and a known-optimum task for D3QN with the send cost.
//
//   constrained bandit: a context (PSNR 20 or 40 dB, read from the normalised σ² feature as in the
//     trainer) and u ~ U(0, 1); sending pays s_p u (s_20 = 1, s_40 = 0.4), skipping pays 0; every
//     step ends (a bandit). Maximising the mean reward subject to a duty cycle ≤ D in each context sends
//     iff u > 1 − D; the Lagrange multiplier of that constraint is λ*_p = s_p (1 − D) and the
//     constrained optimum's mean reward is s_p (1 − (1 − D)²) / 2.
//     Asserted on 3 seeds: the greedy duty cycle within 0.05 of D and λ within 10 % of λ*_p in both
//     contexts, the mean reward ≥ 0.9 of the constrained optimum; without the send cost the same
//     D3QN sends (almost) always (seed 1).
//   the set-point bandit: the same with sending paying s_p (u − 0.8), so the reward alone sends iff
//     u > 0.8 (DC 0.2). A set point DC = 0.5 sends iff u > 0.5, with a negative multiplier (a bonus per
//     send) λ*_p = s_p (1 − D − 0.8) = −0.3 s_p. Asserted on 3 seeds: DC within 0.05 of 0.5, λ within
//     0.05 s_p of λ*_p (the threshold on u it sets within 0.05 of the optimal one), and the greedy choice the optimal one on ≥ 90 % of a grid of u; the cap on the same
//     bandit keeps λ = 0 and the reward's own DC 0.2 (seed 1).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "agents/d3qn.hpp"
#include "agents/replay_buffer.hpp"
#include "agents/send_cost.hpp"
#include "agents/soft_send.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

using namespace isc3;

namespace {
constexpr double kRange = 480000.0;  // the default Panda box's range², mm²
float feature_of(double psnr_db) { return float(normalise_sigma2(sigma2_from_psnr(psnr_db, kRange))); }
SendCost five_knots(double target = 0.2, double step = 0.1) { return SendCost(target, step, 10, 50, 5, kRange); }
}  // namespace

TEST(SendCost, InterpolatesOverPsnrKnotsReadFromTheSigmaFeature) {
  SendCost c = five_knots();
  EXPECT_EQ(c.knots_db(), (std::vector<double>{10, 20, 30, 40, 50}));
  c.set_costs({0, 1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(c.at_psnr(15), 0.5);
  EXPECT_DOUBLE_EQ(c.at_psnr(47.5), 3.75);
  EXPECT_DOUBLE_EQ(c.at_psnr(5), 0);   // constant beyond the ends
  EXPECT_DOUBLE_EQ(c.at_psnr(60), 4);
  for (double p : {10.0, 23.0, 50.0}) EXPECT_NEAR(c.psnr_of_feature(feature_of(p)), p, 1e-4) << p;
  EXPECT_NEAR(c.at_feature(feature_of(35)), 2.5, 1e-4);
}

TEST(SendCost, DualStepRaisesTheCostAboveTheTargetAndNeverBelowZero) {
  SendCost c = five_knots(0.2, 0.1);
  c.observe(25, 0.6);  // DC 0.4 above the target, half-way between the 20 and 30 dB knots
  EXPECT_NEAR(c.costs()[1], 0.5 * 0.1 * 0.4, 1e-12);
  EXPECT_NEAR(c.costs()[2], 0.5 * 0.1 * 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(c.costs()[0], 0);
  c.observe(20, 0.0);  // below the target: down, clamped at 0
  EXPECT_DOUBLE_EQ(c.costs()[1], 0);
  EXPECT_NEAR(c.costs()[2], 0.02, 1e-12);
  for (int i = 0; i < 1000; ++i) c.observe(50, 1.0);
  EXPECT_DOUBLE_EQ(c.costs()[4], SendCost::kMaxCost);
}

TEST(SendCost, ASetPointTakesACostOfEitherSign) {
  SendCost c(0.2, 0.1, 10, 50, 5, kRange, SendCost::Kind::SetPoint);
  c.observe(20, 0.0);  // below the target: the cost turns into a bonus per send
  EXPECT_NEAR(c.costs()[1], -0.02, 1e-12);
  c.observe(20, 0.6);
  EXPECT_NEAR(c.costs()[1], 0.02, 1e-12);
  for (int i = 0; i < 1000; ++i) c.observe(10, 0.0);
  EXPECT_DOUBLE_EQ(c.costs()[0], -SendCost::kMaxCost);
  c.set_costs({-1, 0, 1, -2, 3});  // a set point's checkpoint restores negative costs; a cap's refuses them
  EXPECT_DOUBLE_EQ(c.at_psnr(35), -0.5);
  EXPECT_THROW(c.set_costs({-11, 0, 0, 0, 0}), Error);
  EXPECT_THROW(five_knots().set_costs({-1, 0, 0, 0, 0}), Error);
}

TEST(SendCost, PenalisesOnlyTheSendsOfABatchAtTheirOwnPsnr) {
  SendCost c = five_knots();
  c.set_costs({0, 0.5, 1, 1.5, 2});
  Batch b;
  b.su = Eigen::MatrixXf::Zero(3, 3);
  b.su(2, 0) = feature_of(20);
  b.su(2, 1) = feature_of(40);
  b.su(2, 2) = feature_of(40);
  b.a = Eigen::VectorXi(3);
  b.a << 1, 1, 0;
  b.r_update = Eigen::RowVectorXf::Ones(3);
  c.penalise(b);
  EXPECT_NEAR(b.r_update[0], 0.5, 1e-4);
  EXPECT_NEAR(b.r_update[1], -0.5, 1e-4);
  EXPECT_FLOAT_EQ(b.r_update[2], 1);
}

TEST(SendCost, GreedyDutyCycleAndBadArguments) {
  EXPECT_DOUBLE_EQ(greedy_duty_cycle(100, 20, 40, 10), (20 + 80 * 0.25) / 100.0);
  EXPECT_LT(greedy_duty_cycle(100, 20, 0, 0), 0);
  EXPECT_THROW(SendCost(0, 0.1, 10, 50, 5, kRange), Error);
  EXPECT_THROW(SendCost(1.2, 0.1, 10, 50, 5, kRange), Error);
  EXPECT_THROW(SendCost(0.2, 0, 10, 50, 5, kRange), Error);
  EXPECT_THROW(SendCost(0.2, 0.1, 50, 10, 5, kRange), Error);
  EXPECT_THROW(SendCost(0.2, 0.1, 10, 50, 1, kRange), Error);
  SendCost c = five_knots();
  EXPECT_THROW(c.set_costs({1, 2}), Error);
  EXPECT_THROW(c.set_costs({0, 0, -1, 0, 0}), Error);
}

namespace {
// The constrained bandits: their contexts' PSNRs and reward scales s_p; a send pays s_p (u − offset).
constexpr double kBanditTarget = 0.3, kSetTarget = 0.5, kSetOffset = 0.8;
constexpr std::array<double, 2> kPsnr{20, 40}, kScale{1.0, 0.4};

struct BanditResult {
  std::array<double, 2> dc, cost, reward;  // per context: greedy DC, λ, mean reward of the greedy policy
  std::array<double, 2> optimal;           // share of the grid of u where the greedy choice sends iff u > 1 − D
  std::array<std::vector<double>, 2> last_dc;  // per context: the DC of the policy's own choices in each of the last 40 episodes
};

struct BanditSetup {
  bool use_cost = true;
  double target = kBanditTarget, offset = 0;
  SendCost::Kind kind = SendCost::Kind::Cap;
  double temperature = 0;  // the policy's choices: argmax Q (0) or the soft send at this T
  double fixed_u = -1;     // >= 0: every draw has this u (one state per context)
};

// D3QN on a constrained bandit, with (use_cost) or without the send cost.
BanditResult train_bandit(uint64_t seed, const BanditSetup& b) {
  const bool use_cost = b.use_cost;
  constexpr int kEpisodes = 240, kSteps = 100;  // an episode: kSteps bandit draws in one context
  Rng init = Rng::stream(seed, "bandit-init"), env = Rng::stream(seed, "bandit-env"),
      explore = Rng::stream(seed, "bandit-explore"), sample_rng = Rng::stream(seed, "bandit-replay");
  D3qn agent({.gamma = 0.9, .lr = 1e-3, .hidden = {64, 64}}, init);
  SendCost cost(b.target, 0.2, 10, 50, 5, kRange, b.kind);
  ReplayBuffer replay(5000);
  Batch batch;
  SoftSend soft(b.temperature);
  BanditResult r;
  auto obs = [](int c, double u) {
    UpdateObsF o(kUpdateObsDim);
    o << float(2 * u - 1), 0.f, feature_of(kPsnr[size_t(c)]);
    return o;
  };
  for (int e = 0; e < kEpisodes; ++e) {
    const int c = e % 2;
    const double eps = std::max(0.1, 1.0 - e / 60.0);
    long greedy = 0, greedy_sends = 0;
    soft.reset();
    for (int t = 0; t < kSteps; ++t) {
      const double draw = env.uniform(0, 1);
      const double u = b.fixed_u >= 0 ? b.fixed_u : draw;
      int a;
      if (explore.bernoulli(eps)) {
        a = int(explore.below(2));
      } else {
        a = soft.decide(agent.q_gap(obs(c, u)));
        ++greedy;
        greedy_sends += a;
      }
      Transition tr;
      tr.su = obs(c, u);
      tr.a = a;
      tr.r_update = float(a ? kScale[size_t(c)] * (u - b.offset) : 0.0);
      tr.su_next = tr.su;
      tr.done = true;
      replay.add(tr);
      if (replay.size() >= 64) {
        replay.sample(64, sample_rng, batch);
        if (use_cost) cost.penalise(batch);
        agent.update(batch);
        agent.update_target();
      }
    }
    const double dc = greedy_duty_cycle(kSteps, 0, greedy, greedy_sends);
    if (use_cost && dc >= 0) cost.observe(kPsnr[size_t(c)], dc);
    if (e >= kEpisodes - 40) r.last_dc[size_t(c)].push_back(dc);
  }
  for (int c = 0; c < 2; ++c) {  // the policy on a grid of u
    constexpr int kGrid = 400;
    double sends = 0, reward = 0, optimal = 0;
    soft.reset();
    for (int i = 0; i < kGrid; ++i) {
      const double u = b.fixed_u >= 0 ? b.fixed_u : (i + 0.5) / kGrid;
      const int a = soft.decide(agent.q_gap(obs(c, u)));
      sends += a;
      reward += a * kScale[size_t(c)] * (u - b.offset);
      optimal += a == int(u > 1 - b.target);
    }
    r.dc[size_t(c)] = sends / kGrid;
    r.reward[size_t(c)] = reward / kGrid;
    r.optimal[size_t(c)] = optimal / kGrid;
    r.cost[size_t(c)] = cost.at_psnr(kPsnr[size_t(c)]);
  }
  return r;
}
}  // namespace

TEST(KnownOptimum, D3qnWithTheSendCostMeetsTheDutyCycleOfTheConstrainedBandit) {
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const BanditResult with = train_bandit(seed, {});
    const BanditResult without = seed == 1 ? train_bandit(seed, {.use_cost = false}) : BanditResult{};  // one seed shows it
    for (int c = 0; c < 2; ++c) {
      const double optimum = kScale[size_t(c)] * (1 - (1 - kBanditTarget) * (1 - kBanditTarget)) / 2;
      const double lambda_star = kScale[size_t(c)] * (1 - kBanditTarget);
      std::printf("bandit seed %llu context %d: DC %.3f, cost %.3f (λ* %.3f), reward %.3f of %.3f\n", (unsigned long long)seed, c,
                  with.dc[size_t(c)], with.cost[size_t(c)], lambda_star, with.reward[size_t(c)], optimum);
      if (seed == 1) std::printf("bandit seed 1 context %d without the cost: DC %.3f\n", c, without.dc[size_t(c)]);
      EXPECT_NEAR(with.dc[size_t(c)], kBanditTarget, 0.05) << "context " << c;
      EXPECT_NEAR(with.cost[size_t(c)], lambda_star, 0.1 * lambda_star) << "context " << c;
      EXPECT_GE(with.reward[size_t(c)], 0.9 * optimum) << "context " << c;
      if (seed == 1) {
        EXPECT_GT(without.dc[size_t(c)], 0.9) << "context " << c;
      }
    }
  }
}

TEST(KnownOptimum, D3qnWithASetPointRaisesTheDutyCycleWhereTheRewardSendsLess) {
  const BanditSetup set{.target = kSetTarget, .offset = kSetOffset, .kind = SendCost::Kind::SetPoint};
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const BanditResult with = train_bandit(seed, set);
    BanditSetup cap = set;
    cap.kind = SendCost::Kind::Cap;
    const BanditResult capped = seed == 1 ? train_bandit(seed, cap) : BanditResult{};  // one seed shows it
    for (int c = 0; c < 2; ++c) {
      const double lambda_star = kScale[size_t(c)] * (1 - kSetTarget - kSetOffset);
      std::printf("set-point bandit seed %llu context %d: DC %.3f, cost %.3f (λ* %.3f), optimal choice on %.3f\n",
                  (unsigned long long)seed, c, with.dc[size_t(c)], with.cost[size_t(c)], lambda_star, with.optimal[size_t(c)]);
      if (seed == 1) std::printf("set-point bandit seed 1 context %d as a cap: DC %.3f, cost %.3f\n", c, capped.dc[size_t(c)], capped.cost[size_t(c)]);
      EXPECT_NEAR(with.dc[size_t(c)], kSetTarget, 0.05) << "context " << c;
      EXPECT_NEAR(with.cost[size_t(c)], lambda_star, 0.05 * kScale[size_t(c)]) << "context " << c;
      EXPECT_GE(with.optimal[size_t(c)], 0.9) << "context " << c;
      if (seed == 1) {
        EXPECT_NEAR(capped.dc[size_t(c)], 1 - kSetOffset, 0.05) << "context " << c;
        EXPECT_DOUBLE_EQ(capped.cost[size_t(c)], 0) << "context " << c;
      }
    }
  }
}

// The soft send on the indifferent bandit: one state per context (u = 0.5) where a send pays
// s_p (0.5 − 0.4) = 0.1 s_p, and a set point DC = 0.3. Every policy with DC 0.3 is optimal; a
// deterministic one sends in every slot or in none, so it cannot be one. With the soft send at T the
// dual step finds the cost λ*_p = 0.1 s_p − T logit(0.3) at which σ((0.1 s_p − λ) / T) = 0.3.
// Asserted on 3 seeds: in each of the last 40 episodes of each context the DC of the policy's own choices
// is within 0.05 of 0.3, and λ within 0.02 of λ*_p. argmax Q on the same bandit (seed 1) sends in all
// or none of a context's slots in most of those episodes (asserted: at most a quarter within 0.1 of D).
TEST(KnownOptimum, TheSoftSendMeetsASetPointThatNoDeterministicPolicyCan) {
  constexpr double kT = 0.05, kD = 0.3;
  BanditSetup soft{.target = kD, .offset = 0.4, .kind = SendCost::Kind::SetPoint, .temperature = kT, .fixed_u = 0.5};
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const BanditResult with = train_bandit(seed, soft);
    BanditSetup greedy = soft;
    greedy.temperature = 0;
    const BanditResult argmax = seed == 1 ? train_bandit(seed, greedy) : BanditResult{};
    for (int c = 0; c < 2; ++c) {
      const double lambda_star = 0.1 * kScale[size_t(c)] - kT * std::log(kD / (1 - kD));
      double worst = 0;
      for (double dc : with.last_dc[size_t(c)]) worst = std::max(worst, std::abs(dc - kD));
      std::printf("indifferent bandit seed %llu context %d: soft send's DC off by at most %.3f over the last 40 "
                  "episodes, cost %.4f (λ* %.4f)\n",
                  (unsigned long long)seed, c, worst, with.cost[size_t(c)], lambda_star);
      EXPECT_LE(worst, 0.05) << "context " << c;
      EXPECT_NEAR(with.cost[size_t(c)], lambda_star, 0.02) << "context " << c;
      if (seed == 1) {
        int near = 0;
        for (double dc : argmax.last_dc[size_t(c)]) near += std::abs(dc - kD) <= 0.1;
        std::printf("indifferent bandit seed 1 context %d with argmax Q: %d of 40 episodes within 0.1 of D, cost %.4f\n", c,
                    near, argmax.cost[size_t(c)]);
        EXPECT_LE(near, 10) << "context " << c;
      }
    }
  }
}
