// Known-optimum tasks: each learning algorithm (the agents' own classes and update code, as the trainer
// uses them) must reach a stated fraction of an optimum computed in the test, on each of 3 seeds, and
// its untrained policy must not. Small networks (the agents' `hidden` option) keep each task at seconds.
//
//   lock MDP (D3QN, PPO categorical head): 6 states, 2 actions, continuing. In state s the code action
//     c_s advances (s → s + 1, reward 0; from the last state: reward 5 and back to 0); the other action
//     pays a distractor 0.1 and resets to 0. With probability 0.1 the other action's effect happens
//     (slip). γ = 0.9. V* by value iteration; a policy's value V^π by policy evaluation, both exact.
//     Asserted: V^π(0) of the greedy policy ≥ 0.9 V*(0).
//   scalar LQR (TD3, SAC, PPO Gaussian head): x' = x + u + w, w ~ N(0, 0.1²), u = k ∈ [−1, 1],
//     reward −(x² + u²), γ = 0.9; episodes start from x0 ~ U(−1.5, 1.5) and end (terminal) with
//     probability 0.1 after each step. Optimal u = −K* x with K* from the Riccati equation discounted by
//     γ (1 − 0.1) (K* = 0.558, so |u*| < 1 wherever the task starts).
//     Asserted: the deterministic policy's expected discounted return (Monte Carlo, common random
//     numbers) ≥ 0.9 of the Riccati policy's, and its least-squares gain over x ∈ [−1, 1] within 25 % of K*.
//     (Within 10 % is met by most seeds, not all: docs/rl.md, "Known-optimum tests".)
//   held LQR (TD3 with a held decision, [agents] gain_hold; agents/gain_hold.hpp): the scalar LQR with
//     u chosen every N = 3 steps and held for 3; the learner sees one macro step per decision,
//     discounted by γ³. The optimum is linear, u = −K₃ x, with K₃ = 0.344 from the Riccati recursion of
//     the macro step (K* = 0.558 per step). Asserted: ≥ 0.9 of the held optimum's return and the gain
//     within 25 % of K₃, on every seed; the untrained policy meets neither.
//   skip-error bandit (D3QN with the mirror feature, [agents] update_features = "mirror"): one step per
//     episode; the fourth feature e ~ U(0, 2) is the error the Tx expects if it skips, the paper's three are
//     noise; sending pays e − 1, skipping 0. The optimum sends iff e > 1 (mean reward ¼). Asserted: the
//     four-input D3QN's greedy policy ≥ 0.9 of it; the same D3QN on the paper's three features (it cannot
//     see e, so its best is 0) ≤ 0.2 of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "agents/d3qn.hpp"
#include "agents/gain_hold.hpp"
#include "agents/ppo.hpp"
#include "agents/replay_buffer.hpp"
#include "agents/sac.hpp"
#include "agents/td3.hpp"
#include "core/rng.hpp"

using namespace isc3;

namespace {

constexpr std::array<uint64_t, 3> kSeeds{1, 2, 3};
const std::vector<int> kSmallHidden{64, 64};
constexpr double kGamma = 0.9;

// ------------------------------------------------------------------------------------------ lock MDP

struct LockMdp {
  static constexpr int kStates = 6;
  static constexpr std::array<int, kStates> kCode{1, 0, 0, 1, 0, 1};
  static constexpr double kSlip = 0.1, kDistractor = 0.1, kPrize = 5.0;

  struct Outcome {
    int next;
    double reward;
  };
  // The effect of action a in state s (before slipping).
  static Outcome effect(int s, int a) {
    if (a != kCode[size_t(s)]) return {0, kDistractor};
    return s + 1 < kStates ? Outcome{s + 1, 0.0} : Outcome{0, kPrize};
  }
  static Outcome step(int s, int a, Rng& rng) { return effect(s, rng.bernoulli(kSlip) ? 1 - a : a); }
  // Three bits of s, as ±1.
  static Eigen::Vector3f obs(int s) {
    return {(s & 1) ? 1.f : -1.f, (s & 2) ? 1.f : -1.f, (s & 4) ? 1.f : -1.f};
  }
  static double q(int s, int a, const std::array<double, kStates>& v) {
    double total = 0;
    for (int taken : {a, 1 - a}) {
      const Outcome o = effect(s, taken);
      total += (taken == a ? 1.0 - kSlip : kSlip) * (o.reward + kGamma * v[size_t(o.next)]);
    }
    return total;
  }
  // V* (value iteration) or, with a policy, V^π (iterative policy evaluation); both converge as γ^n.
  static std::array<double, kStates> values(const std::array<int, kStates>* policy = nullptr) {
    std::array<double, kStates> v{};
    for (int it = 0; it < 2000; ++it) {
      std::array<double, kStates> next{};
      for (int s = 0; s < kStates; ++s)
        next[size_t(s)] = policy ? q(s, (*policy)[size_t(s)], v) : std::max(q(s, 0, v), q(s, 1, v));
      v = next;
    }
    return v;
  }
  template <typename Greedy>
  static double fraction_of_optimum(Greedy&& greedy) {
    std::array<int, kStates> pi{};
    for (int s = 0; s < kStates; ++s) pi[size_t(s)] = greedy(obs(s));
    return values(&pi)[0] / values()[0];
  }
};

// ------------------------------------------------------------------------------------------ scalar LQR

struct Lqr {
  static constexpr double kA = 1.0, kB = 1.0, kQ = 1.0, kR = 1.0, kNoiseSd = 0.1, kX0 = 1.5, kEnd = 0.1;
  // The episode ends (terminal) with probability p after each step, so the future is discounted by
  // γ' = γ (1 − p): P = q + γ' a² P − (γ' a b P)² / (r + γ' b² P), K* = γ' a b P / (r + γ' b² P).
  static constexpr double kGammaEff = kGamma * (1 - kEnd);
  static double optimal_gain() {
    double p = kQ;
    for (int it = 0; it < 10000; ++it)
      p = kQ + kGammaEff * kA * kA * p - std::pow(kGammaEff * kA * kB * p, 2) / (kR + kGammaEff * kB * kB * p);
    return kGammaEff * kA * kB * p / (kR + kGammaEff * kB * kB * p);
  }
  // Expected discounted cost of u = −K x from x0 ~ U(−x0, x0): P_K (E x0² + γ' σ_w² / (1 − γ')) with
  // P_K = (q + r K²) / (1 − γ' (a − b K)²); infinite when the closed loop is not γ'-stable.
  static double linear_policy_cost(double k) {
    const double closed = kGammaEff * std::pow(kA - kB * k, 2);
    if (closed >= 1) return INFINITY;
    return (kQ + kR * k * k) / (1 - closed) *
           (kX0 * kX0 / 3 + kGammaEff * kNoiseSd * kNoiseSd / (1 - kGammaEff));
  }
  static Eigen::Matrix<float, 5, 1> obs(double x) {
    Eigen::Matrix<float, 5, 1> o = Eigen::Matrix<float, 5, 1>::Zero();
    o[0] = float(x);
    return o;
  }
  static double start(Rng& rng) { return rng.uniform(-kX0, kX0); }
  static double reward(double x, double u) { return -(kQ * x * x + kR * u * u); }
  static double next(double x, double u, Rng& rng, double b = kB) { return kA * x + b * u + kNoiseSd * rng.normal(); }
  static bool ends(Rng& rng) { return rng.bernoulli(kEnd); }
  // Least-squares gain of u(x) = −K x over 41 points of [−1, 1].
  template <typename Policy>
  static double fitted_gain(Policy&& policy) {
    double sxu = 0, sxx = 0;
    for (int i = -20; i <= 20; ++i) {
      const double x = i / 20.0;
      sxu += x * std::clamp(double(policy(obs(x))), -1.0, 1.0);
      sxx += x * x;
    }
    return -sxu / sxx;
  }
  // Expected discounted cost of a policy by Monte Carlo: 1000 episodes of 60 steps weighted by γ'^t
  // (γ'^60 < 1e-5), the same starts and noise for every policy (common random numbers).
  template <typename Policy>
  static double policy_cost(Policy&& policy) {
    Rng rng(20261216);
    double total = 0;
    for (int e = 0; e < 1000; ++e) {
      double x = start(rng), w = 1;
      for (int t = 0; t < 60; ++t, w *= kGammaEff) {
        const double u = std::clamp(double(policy(obs(x))), -1.0, 1.0);
        total += w * -reward(x, u);
        x = next(x, u, rng);
      }
    }
    return total / 1000;
  }
  static double riccati_policy_cost() {
    const double k = optimal_gain();
    return policy_cost([k](const Eigen::Matrix<float, 5, 1>& o) { return -k * double(o[0]); });
  }
};

struct LqrResult {
  double gain;             // least-squares K of the deterministic policy
  double return_fraction;  // J(Riccati policy) / J(policy), Monte Carlo
};
template <typename Policy>
LqrResult lqr_result(Policy&& policy) {
  return {Lqr::fitted_gain(policy), Lqr::riccati_policy_cost() / Lqr::policy_cost(policy)};
}
// Each seed: the learned policy has ≥ 90 % of the optimal return and its gain is within gain_tolerance
// of K*; the untrained one has neither.
void expect_lqr(const char* name, uint64_t seed, const LqrResult& untrained, const LqrResult& learned,
                double gain_tolerance, const std::string& extra = "") {
  const double k_star = Lqr::optimal_gain();
  std::printf("%s LQR seed %llu: K* %.4f; untrained K %.4f, return fraction %.3f; learned K %.4f (%+.1f %%), "
              "return fraction %.4f%s\n",
              name, (unsigned long long)seed, k_star, untrained.gain, untrained.return_fraction, learned.gain,
              100 * (learned.gain / k_star - 1), learned.return_fraction, extra.c_str());
  EXPECT_LT(untrained.return_fraction, 0.9);
  EXPECT_GT(std::abs(untrained.gain - k_star), gain_tolerance * k_star);
  EXPECT_GE(learned.return_fraction, 0.9);
  EXPECT_LE(std::abs(learned.gain - k_star), gain_tolerance * k_star);
}

// Off-policy training on the LQR: `act(s, t)` chooses k at step t, `learn(batch)` is one update. With
// action_effect = 0 the action changes nothing (x' = x + w): every policy is optimal, the critic is flat.
template <typename Act, typename Learn>
void train_off_policy_lqr(uint64_t seed, int steps, Act&& act, Learn&& learn, double action_effect = Lqr::kB) {
  Rng env_rng = Rng::stream(seed, "lqr-env"), sample_rng = Rng::stream(seed, "lqr-replay");
  ReplayBuffer replay(steps);
  Batch batch;
  double x = Lqr::start(env_rng);
  for (int t = 0; t < steps; ++t) {
    const double k = std::clamp(double(act(Lqr::obs(x), t)), -1.0, 1.0);
    Transition tr;
    tr.sg = Lqr::obs(x);
    tr.k = float(k);
    tr.r_gain = float(Lqr::reward(x, action_effect != 0 ? k : 0.0));
    x = Lqr::next(x, k, env_rng, action_effect);
    tr.sg_next = Lqr::obs(x);
    tr.done = Lqr::ends(env_rng);
    replay.add(tr);
    if (tr.done) x = Lqr::start(env_rng);
    if (replay.size() >= 64) {
      replay.sample(64, sample_rng, batch);
      learn(batch);
    }
  }
}

constexpr int kRandomSteps = 500;  // uniform actions first (TD3's start steps)
constexpr double kPriorWeight = 0.05;  // the gain prior's w in the tests (docs/rl.md "The learned gain")

}  // namespace

TEST(KnownOptimum, OptimaByValueIterationAndRiccati) {
  // The code policy is optimal, and the distractor alone is worth less than a quarter of it.
  const auto v = LockMdp::values();
  std::array<int, LockMdp::kStates> code = LockMdp::kCode, wrong{};
  for (int s = 0; s < LockMdp::kStates; ++s) wrong[size_t(s)] = 1 - code[size_t(s)];
  EXPECT_NEAR(LockMdp::values(&code)[0], v[0], 1e-9);
  EXPECT_LT(LockMdp::values(&wrong)[0], v[0] / 4);
  std::printf("lock MDP: V*(0) = %.4f, distractor policy %.4f\n", v[0], LockMdp::values(&wrong)[0]);
  // Riccati: a fixed point, and the linear-policy cost is smallest there.
  const double k = Lqr::optimal_gain();
  EXPECT_NEAR(k, 0.5579, 1e-4);
  EXPECT_LT(Lqr::linear_policy_cost(k), Lqr::linear_policy_cost(k * 0.95));
  EXPECT_LT(Lqr::linear_policy_cost(k), Lqr::linear_policy_cost(k * 1.05));
  // The Monte Carlo evaluation agrees with the closed form, and ranks the gains the same way.
  EXPECT_NEAR(Lqr::riccati_policy_cost(), Lqr::linear_policy_cost(k), 0.02 * Lqr::linear_policy_cost(k));
  for (double f : {0.9, 1.1})
    EXPECT_LT(Lqr::riccati_policy_cost(),
              Lqr::policy_cost([&](const Eigen::Matrix<float, 5, 1>& o) { return -f * k * double(o[0]); }));
}

TEST(KnownOptimum, D3qnReachesNinetyPercentOfTheLockOptimum) {
  constexpr int kSteps = 6000, kEpisode = 30;
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Rng init = Rng::stream(seed, "lock-init"), env_rng = Rng::stream(seed, "lock-env"),
        explore = Rng::stream(seed, "lock-explore"), sample_rng = Rng::stream(seed, "lock-replay");
    D3qn agent({.gamma = kGamma, .lr = 1e-3, .hidden = kSmallHidden}, init);
    const double untrained = LockMdp::fraction_of_optimum([&](const Eigen::Vector3f& o) { return agent.greedy(o); });
    ReplayBuffer replay(kSteps);
    Batch batch;
    int s = 0;
    for (int t = 0; t < kSteps; ++t) {
      if (t % kEpisode == 0) s = 0;  // exploring starts from state 0; the cut is a time limit
      const double eps = std::max(0.05, 1.0 - double(t) / (0.6 * kSteps));
      const Eigen::Vector3f o = LockMdp::obs(s);
      const int a = explore.bernoulli(eps) ? int(explore.below(2)) : agent.greedy(o);
      const LockMdp::Outcome out = LockMdp::step(s, a, env_rng);
      Transition tr;
      tr.su = o;
      tr.a = a;
      tr.r_update = float(out.reward);
      tr.su_next = LockMdp::obs(out.next);
      replay.add(tr);
      s = out.next;
      if (replay.size() >= 64) {
        replay.sample(64, sample_rng, batch);
        agent.update(batch);
        agent.update_target();
      }
    }
    const double learned = LockMdp::fraction_of_optimum([&](const Eigen::Vector3f& o) { return agent.greedy(o); });
    std::printf("D3QN lock seed %llu: untrained %.3f, learned %.3f of V*\n", (unsigned long long)seed, untrained, learned);
    EXPECT_LT(untrained, 0.9);
    EXPECT_GE(learned, 0.9);
  }
}

TEST(KnownOptimum, PpoCategoricalHeadReachesNinetyPercentOfTheLockOptimum) {
  constexpr int kRollout = 256, kRollouts = 60;
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Rng init = Rng::stream(seed, "lock-init"), env_rng = Rng::stream(seed, "lock-env"),
        explore = Rng::stream(seed, "lock-explore"), update_rng = Rng::stream(seed, "lock-update");
    Ppo agent({.gamma = kGamma, .lr = 1e-3, .minibatch = 64, .entropy_coef = 0.01, .hidden = kSmallHidden}, init);
    const auto greedy = [&](const Eigen::Vector3f& o) { return agent.greedy_update(o); };
    const double untrained = LockMdp::fraction_of_optimum(greedy);
    PpoRollout ro;
    const Eigen::Matrix<float, 5, 1> no_gain_obs = Eigen::Matrix<float, 5, 1>::Zero();
    int s = 0;
    for (int r = 0; r < kRollouts; ++r) {
      ro.clear();
      for (int t = 0; t < kRollout; ++t) {  // one continuing chain, cut into rollouts
        float logp = 0, value = 0, logp_k = 0, value_k = 0;
        const Eigen::Vector3f o = LockMdp::obs(s);
        const int a = agent.act_update(o, explore, &logp, &value);
        const LockMdp::Outcome out = LockMdp::step(s, a, env_rng);
        ro.su.push_back(o); ro.a.push_back(a); ro.logp_a.push_back(logp); ro.value_u.push_back(value);
        ro.r_update.push_back(float(out.reward));
        // The gain head is idle: zero observation and reward, so its advantages are zero.
        const float k = agent.act_gain(no_gain_obs, explore, &logp_k, &value_k);
        ro.sg.push_back(no_gain_obs); ro.k.push_back(k); ro.logp_k.push_back(logp_k); ro.value_g.push_back(value_k);
        ro.r_gain.push_back(0.f);
        ro.done.push_back(0.f);
        s = out.next;
      }
      ro.last_value_u = agent.value_update(LockMdp::obs(s));
      agent.update(ro, update_rng);
    }
    const double learned = LockMdp::fraction_of_optimum(greedy);
    std::printf("PPO lock seed %llu: untrained %.3f, learned %.3f of V*\n", (unsigned long long)seed, untrained, learned);
    EXPECT_LT(untrained, 0.9);
    EXPECT_GE(learned, 0.9);
  }
}

// TD3 with the options the LQR tests use (lr 5e-4, τ_d = 2, small networks).
Td3Options td3_lqr_options() { return {.gamma = kGamma, .lr = 5e-4, .policy_delay = 2, .hidden = kSmallHidden}; }

// TD3 trained on the LQR (or, with action_effect = 0, the flat task): 500 uniform steps, then
// μ(s) + N(0, 0.3²); `untrained`, when given, gets the policy's result before training.
std::unique_ptr<Td3> td3_on_lqr(uint64_t seed, const Td3Options& o, double action_effect = Lqr::kB,
                                LqrResult* untrained = nullptr) {
  Rng init = Rng::stream(seed, "lqr-init"), explore = Rng::stream(seed, "lqr-explore"),
      noise = Rng::stream(seed, "lqr-update");
  auto agent = std::make_unique<Td3>(o, init);
  if (untrained) *untrained = lqr_result([&](const Eigen::Matrix<float, 5, 1>& s) { return agent->act(s); });
  int j = 0;
  train_off_policy_lqr(
      seed, 10000,
      [&](const Eigen::Matrix<float, 5, 1>& s, int t) {
        return t < kRandomSteps ? explore.uniform(-1, 1) : agent->act(s) + 0.3 * explore.normal();
      },
      [&](const Batch& batch) { agent->update(batch, ++j, noise); }, action_effect);
  return agent;
}

TEST(KnownOptimum, Td3ReachesNinetyPercentOfTheLqrOptimum) {
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    LqrResult untrained;
    const auto agent = td3_on_lqr(seed, td3_lqr_options(), Lqr::kB, &untrained);
    expect_lqr("TD3", seed, untrained, lqr_result([&](const Eigen::Matrix<float, 5, 1>& o) { return agent->act(o); }), 0.25);
  }
}

// The gain prior (Td3Options::prior_weight, docs/rl.md "The learned gain"). Where the critic is
// informative it changes little: TD3 with the prior toward k₀ = 0 still meets the LQR bounds.
TEST(KnownOptimum, Td3WithTheGainPriorStillReachesNinetyPercentOfTheLqrOptimum) {
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Td3Options o = td3_lqr_options();
    o.prior_weight = kPriorWeight;
    LqrResult untrained;
    const auto agent = td3_on_lqr(seed, o, Lqr::kB, &untrained);
    expect_lqr("TD3 + prior", seed, untrained,
               lqr_result([&](const Eigen::Matrix<float, 5, 1>& s) { return agent->act(s); }), 0.25);
  }
}

// Where the action changes nothing (x' = x + w, reward −x²) every policy is optimal and the critic's
// slope in k is noise. The paper's actor follows that noise at Adam's full step size; with the prior
// the optimum of the actor's loss is k₀ itself, and the learned policy stays there.
TEST(KnownOptimum, Td3GainPriorHoldsTheActorWhereTheCriticIsFlat) {
  constexpr double kPrior = 0.3;
  // The actor settles where the critic's relative slope s equals 2 w (μ − k₀). This small critic's
  // spurious s is about 0.1 (the drift without the prior); w = 1 keeps the actor within 0.05 of k₀,
  // w = 0.2 within 0.17-0.30 (measured, docs/rl.md "The learned gain").
  constexpr double kFlatPriorWeight = 1.0;
  // Per state (Td3Options::prior_of_state, as the gain schedule gives it): k₀(x) = 0.3 + 0.4 x.
  const auto per_state = [](const Eigen::Ref<const Eigen::VectorXf>& s) { return 0.3f + 0.4f * s[0]; };
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    double drift[3] = {0, 0, 0};  // max |μ(x) − k₀(x)| over x ∈ [−1, 1]: without, constant, per state
    for (int mode = 0; mode < 3; ++mode) {
      Td3Options o = td3_lqr_options();
      o.prior_weight = mode ? kFlatPriorWeight : 0.0;
      o.prior_action = kPrior;
      if (mode == 2) o.prior_of_state = per_state;
      const auto agent = td3_on_lqr(seed, o, 0.0);
      for (int i = -20; i <= 20; ++i) {
        const Eigen::Matrix<float, 5, 1> s = Lqr::obs(i / 20.0);
        const double k0 = mode == 2 ? double(per_state(s)) : kPrior;
        drift[mode] = std::max(drift[mode], std::abs(double(agent->act(s)) - k0));
      }
    }
    std::printf("TD3 flat critic seed %llu: max |mu - k0| %.3f without the prior, %.4f with it, %.4f per state\n",
                (unsigned long long)seed, drift[0], drift[1], drift[2]);
    EXPECT_GT(drift[0], 0.3);
    EXPECT_LT(drift[1], 0.075);
    EXPECT_LT(drift[2], 0.075);
  }
}

TEST(KnownOptimum, SacReachesNinetyPercentOfTheLqrOptimum) {
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Rng init = Rng::stream(seed, "lqr-init"), explore = Rng::stream(seed, "lqr-explore"),
        noise = Rng::stream(seed, "lqr-update");
    Sac agent({.gamma = kGamma, .lr = 1e-3, .hidden = kSmallHidden}, init);
    const auto policy = [&](const Eigen::Matrix<float, 5, 1>& o) { return agent.act_deterministic(o); };
    const LqrResult untrained = lqr_result(policy);
    train_off_policy_lqr(
        seed, 5000,
        [&](const Eigen::Matrix<float, 5, 1>& o, int t) {
          return t < kRandomSteps ? explore.uniform(-1, 1) : double(agent.act_sample(o, explore));
        },
        [&](const Batch& b) { agent.update(b, noise); });
    const LqrResult learned = lqr_result(policy);
    expect_lqr("SAC", seed, untrained, learned, 0.25, ", alpha " + std::to_string(agent.alpha()));
  }
}

TEST(KnownOptimum, PpoGaussianHeadReachesNinetyPercentOfTheLqrOptimum) {
  constexpr int kRollout = 256;
  constexpr int kRollouts = 120;
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Rng init = Rng::stream(seed, "lqr-init"), env_rng = Rng::stream(seed, "lqr-env"),
        explore = Rng::stream(seed, "lqr-explore"), update_rng = Rng::stream(seed, "lqr-update");
    Ppo agent({.gamma = kGamma, .lr = 1e-3, .minibatch = 64, .hidden = kSmallHidden}, init);
    const auto policy = [&](const Eigen::Matrix<float, 5, 1>& o) { return agent.mean_gain(o); };
    const LqrResult untrained = lqr_result(policy);
    PpoRollout ro;
    const Eigen::Vector3f no_update_obs = Eigen::Vector3f::Zero();
    double x = Lqr::start(env_rng);
    for (int r = 0; r < kRollouts; ++r) {
      ro.clear();
      for (int t = 0; t < kRollout; ++t) {  // consecutive episodes; the last one is cut and bootstrapped
        float logp = 0, value = 0, logp_a = 0, value_a = 0;
        const Eigen::Matrix<float, 5, 1> o = Lqr::obs(x);
        const float k = agent.act_gain(o, explore, &logp, &value);
        const double u = std::clamp(double(k), -1.0, 1.0);
        ro.sg.push_back(o); ro.k.push_back(k); ro.logp_k.push_back(logp); ro.value_g.push_back(value);
        ro.r_gain.push_back(float(Lqr::reward(x, u)));
        // The update head is idle: zero observation and reward, so its advantages are zero.
        const int a = agent.act_update(no_update_obs, explore, &logp_a, &value_a);
        ro.su.push_back(no_update_obs); ro.a.push_back(a); ro.logp_a.push_back(logp_a); ro.value_u.push_back(value_a);
        ro.r_update.push_back(0.f);
        x = Lqr::next(x, u, env_rng);
        const bool end = Lqr::ends(env_rng);
        ro.done.push_back(end ? 1.f : 0.f);
        if (end) x = Lqr::start(env_rng);
      }
      ro.last_value_g = agent.value_gain(Lqr::obs(x));
      agent.update(ro, update_rng);
    }
    const LqrResult learned = lqr_result(policy);
    expect_lqr("PPO", seed, untrained, learned, 0.25, ", log sigma " + std::to_string(agent.log_std()));
  }
}

namespace {
// Mean reward of the greedy policy on the skip-error bandit over a grid of e (the noise features at 0),
// after training a D3QN with `dim` features (4: with e; 3: the paper's, without it).
double skip_error_bandit(uint64_t seed, int dim) {
  Rng init = Rng::stream(seed, "skip-init"), env = Rng::stream(seed, "skip-env"),
      explore = Rng::stream(seed, "skip-explore"), sample_rng = Rng::stream(seed, "skip-replay");
  D3qn agent({.gamma = kGamma, .lr = 1e-3, .hidden = kSmallHidden, .obs_dim = dim}, init);
  ReplayBuffer replay(4000, dim);
  Batch batch;
  auto obs = [dim](double m, double tau, double e) {
    UpdateObsF o(dim);
    o.head<3>() << float(m), float(tau), 0.f;
    if (dim == 4) o[3] = float(e);
    return o;
  };
  for (int t = 0; t < 4000; ++t) {
    const double m = env.uniform(-1, 1), tau = env.uniform(0, 1), e = env.uniform(0, 2);
    const double eps = std::max(0.1, 1.0 - t / 1500.0);
    const int a = explore.bernoulli(eps) ? int(explore.below(2)) : agent.greedy(obs(m, tau, e));
    Transition tr;
    tr.su = obs(m, tau, e);
    tr.a = a;
    tr.r_update = float(a ? e - 1.0 : 0.0);
    tr.su_next = tr.su;
    tr.done = true;
    replay.add(tr);
    if (replay.size() >= 64) {
      replay.sample(64, sample_rng, batch);
      agent.update(batch);
      agent.update_target();
    }
  }
  constexpr int kGrid = 400;
  double reward = 0;
  for (int i = 0; i < kGrid; ++i) {
    const double e = 2.0 * (i + 0.5) / kGrid;
    reward += agent.greedy(obs(0, 0.5, e)) * (e - 1.0);
  }
  return reward / kGrid;
}
}  // namespace

TEST(KnownOptimum, D3qnWithTheMirrorFeatureSendsWhenSkippingCostsMore) {
  constexpr double kOptimum = 0.25;
  for (uint64_t seed : kSeeds) {
    const double with = skip_error_bandit(seed, 4), without = skip_error_bandit(seed, 3);
    std::printf("skip-error bandit seed %llu: %.3f with the feature, %.3f without, optimum %.3f\n",
                (unsigned long long)seed, with, without, kOptimum);
    EXPECT_GE(with, 0.9 * kOptimum) << "seed " << seed;
    EXPECT_LE(without, 0.2 * kOptimum) << "seed " << seed;
  }
}

// ------------------------------------------------------------------------- the LQR with a held decision

// The scalar LQR with u decided every kHold steps and held. From a decision at x the macro step costs
// Σ_{j<N} γ'^j ((x + j u)² + u²) (+ noise terms that no policy changes) and leads to x + N u + noise, so
// with S_m = Σ_{j<N} j^m γ'^j and P the value's curvature at the next decision:
//   u = −K x, K = (S_1 + γ'^N N P) / (S_2 + S_0 + γ'^N N² P), P = S_0 + γ'^N P − K (S_1 + γ'^N N P).
struct HeldLqr {
  static constexpr int kHold = 3;
  static double optimal_gain() {
    double s0 = 0, s1 = 0, s2 = 0, w = 1;
    for (int j = 0; j < kHold; ++j, w *= Lqr::kGammaEff) {
      s0 += w;
      s1 += j * w;
      s2 += double(j) * j * w;
    }
    double p = 1, k = 0;
    for (int it = 0; it < 10000; ++it) {
      const double num = s1 + w * kHold * p, den = s2 + s0 + w * kHold * kHold * p;
      k = num / den;
      p = s0 + w * p - k * num;
    }
    return k;
  }
  // Lqr::policy_cost with the policy asked in every kHold-th step (the same starts and noise).
  template <typename Policy>
  static double policy_cost(Policy&& policy) {
    Rng rng(20261216);
    double total = 0;
    for (int e = 0; e < 1000; ++e) {
      double x = Lqr::start(rng), w = 1, u = 0;
      for (int t = 0; t < 60; ++t, w *= Lqr::kGammaEff) {
        if (t % kHold == 0) u = std::clamp(double(policy(Lqr::obs(x))), -1.0, 1.0);
        total += w * -Lqr::reward(x, u);
        x = Lqr::next(x, u, rng);
      }
    }
    return total / 1000;
  }
  template <typename Policy>
  static LqrResult result(Policy&& policy) {
    const double k = optimal_gain();
    const double best = policy_cost([k](const Eigen::Matrix<float, 5, 1>& o) { return -k * double(o[0]); });
    return {Lqr::fitted_gain(policy), best / policy_cost(policy)};
  }
};

TEST(KnownOptimum, TheHeldLqrOptimumIsTheMacroStepsRiccatiGain) {
  const double k = HeldLqr::optimal_gain();
  EXPECT_NEAR(k, 0.344, 0.001);
  EXPECT_GT(Lqr::optimal_gain() / k, 1.5) << "holding the action asks for a smaller gain";
  const auto cost = [](double g) { return HeldLqr::policy_cost([g](const Eigen::Matrix<float, 5, 1>& o) { return -g * double(o[0]); }); };
  EXPECT_LT(cost(k), cost(0.9 * k));
  EXPECT_LT(cost(k), cost(1.1 * k));
  EXPECT_LT(cost(k), cost(Lqr::optimal_gain()));
}

// TD3 whose decision lasts kHold steps: the trainer's GainHold makes its macro steps, its discount is
// γ^N (td3_options with [agents] gain_hold), exploration noise is drawn once per decision.
TEST(KnownOptimum, Td3WithAHeldDecisionReachesNinetyPercentOfTheHeldLqrOptimum) {
  const double k_held = HeldLqr::optimal_gain();
  for (uint64_t seed : kSeeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Rng init = Rng::stream(seed, "lqr-init"), explore = Rng::stream(seed, "lqr-explore"),
        noise = Rng::stream(seed, "lqr-update"), env_rng = Rng::stream(seed, "lqr-env"),
        sample_rng = Rng::stream(seed, "lqr-replay");
    GainHold hold(HeldLqr::kHold, kGamma);
    Td3Options o = td3_lqr_options();
    o.gamma = hold.discount();
    Td3 agent(o, init);
    const auto policy = [&](const Eigen::Matrix<float, 5, 1>& s) { return agent.act(s); };
    const LqrResult untrained = HeldLqr::result(policy);
    ReplayBuffer replay(10000);
    Batch batch;
    double x = Lqr::start(env_rng);
    int j = 0;
    for (int t = 0; t < 10000; ++t) {
      if (hold.due()) {
        const GainObsF s = Lqr::obs(x);
        const double u = t < kRandomSteps ? explore.uniform(-1, 1) : agent.act(s) + 0.3 * explore.normal();
        if (auto tr = hold.decide(s, float(std::clamp(u, -1.0, 1.0)))) replay.add(*tr);
      }
      const double u = hold.action();
      hold.add(Lqr::reward(x, u));
      x = Lqr::next(x, u, env_rng);
      if (Lqr::ends(env_rng)) {
        if (auto tr = hold.terminal()) replay.add(*tr);
        hold.reset();
        x = Lqr::start(env_rng);
      }
      if (replay.size() >= 64) {
        replay.sample(64, sample_rng, batch);
        agent.update(batch, ++j, noise);
      }
    }
    const LqrResult learned = HeldLqr::result(policy);
    std::printf("TD3 held LQR seed %llu: K3 %.4f; untrained K %.4f, return fraction %.3f; learned K %.4f (%+.1f %%), "
                "return fraction %.4f\n",
                (unsigned long long)seed, k_held, untrained.gain, untrained.return_fraction, learned.gain,
                100 * (learned.gain / k_held - 1), learned.return_fraction);
    EXPECT_LT(untrained.return_fraction, 0.9);
    EXPECT_GT(std::abs(untrained.gain - k_held), 0.25 * k_held);
    EXPECT_GE(learned.return_fraction, 0.9);
    EXPECT_LE(std::abs(learned.gain - k_held), 0.25 * k_held);
  }
}
