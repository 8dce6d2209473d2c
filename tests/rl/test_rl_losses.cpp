// Numbers for every loss and target of the RL agents (docs/spec.md §5), on hand-made inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "agents/d3qn.hpp"
#include "agents/ppo.hpp"
#include "agents/sac.hpp"
#include "agents/td3.hpp"
#include "core/rng.hpp"

using namespace isc3;

namespace {

// Makes a network's output a constant: last layer weights 0, bias = values.
void set_constant_output(nn::Mlp<float>& net, const std::vector<float>& values) {
  auto& p = net.params();
  const int last = net.num_layers() - 1;
  const auto& layer = net.layer(last);
  p.value(layer.weight_index()).setZero();
  for (size_t i = 0; i < values.size(); ++i) p.value(layer.bias_index())(Eigen::Index(i), 0) = values[i];
}

Batch make_batch(int B, Rng& rng) {
  Batch b;
  b.su = Eigen::MatrixXf::Random(3, B);
  b.sg = Eigen::MatrixXf::Random(5, B);
  b.su_next = Eigen::MatrixXf::Random(3, B);
  b.sg_next = Eigen::MatrixXf::Random(5, B);
  b.a.resize(B);
  b.k.resize(B);
  b.r_update.resize(B);
  b.r_gain.resize(B);
  b.not_done.resize(B);
  for (int j = 0; j < B; ++j) {
    b.a[j] = int(rng.below(2));
    b.k[j] = float(rng.uniform(-1, 1));
    b.r_update[j] = float(rng.uniform(-1, 1));
    b.r_gain[j] = float(rng.uniform(-1, 0));
    b.not_done[j] = j % 4 == 3 ? 0.f : 1.f;
  }
  return b;
}

}  // namespace

TEST(D3qn, DuelingCombinationSubtractsTheMeanAdvantage) {
  Eigen::MatrixXf head(3, 2);
  head << 1, -2,   // V
      2, 0.5,      // A0
      4, 1.5;      // A1
  const Eigen::MatrixXf q = D3qn::dueling_combine(head);
  // mean A = 3: Q0 = 1 + 2 − 3 = 0, Q1 = 1 + 4 − 3 = 2; second column mean A = 1: Q = −2.5, −1.5
  EXPECT_FLOAT_EQ(q(0, 0), 0.f);
  EXPECT_FLOAT_EQ(q(1, 0), 2.f);
  EXPECT_FLOAT_EQ(q(0, 1), -2.5f);
  EXPECT_FLOAT_EQ(q(1, 1), -1.5f);
  // Backward: dQ = [1, 3] -> dV = 4, dA0 = 1 − 2 = −1, dA1 = 3 − 2 = 1.
  Eigen::MatrixXf dq(2, 1);
  dq << 1, 3;
  const Eigen::MatrixXf d = D3qn::dueling_backward(dq);
  EXPECT_FLOAT_EQ(d(0, 0), 4.f);
  EXPECT_FLOAT_EQ(d(1, 0), -1.f);
  EXPECT_FLOAT_EQ(d(2, 0), 1.f);
}

TEST(D3qn, DoubleDqnTargetPicksWithOnlineAndRatesWithTarget) {
  Rng rng(7);
  D3qn q({.gamma = 0.9}, rng);
  set_constant_output(q.online(), {0.f, 1.f, 0.f});   // online prefers a = 0
  set_constant_output(q.target(), {0.f, 0.f, 5.f});   // target: Q' = [−2.5, 2.5], prefers a = 1
  Batch b = make_batch(8, rng);
  const Eigen::RowVectorXf y = q.td_target(b);
  for (int j = 0; j < 8; ++j) {
    // Double DQN: r + γ (1 − d) Q'(s', argmax Q) = r + 0.9 (1 − d)(−2.5); vanilla DQN would use +2.5.
    EXPECT_NEAR(y[j], b.r_update[j] + 0.9f * b.not_done[j] * -2.5f, 1e-6) << j;
  }
}

TEST(D3qn, HuberAndSquaredTdLossValues) {
  Rng rng(3);
  Batch b = make_batch(4, rng);
  b.r_update << 0, 0, 0, 0;
  b.not_done.setZero();  // Y = r = 0
  b.a << 0, 1, 0, 1;
  for (bool huber : {true, false}) {
    D3qn q({.gamma = 0.99, .huber = huber}, rng);
    set_constant_output(q.online(), {0.f, 0.f, 4.f});  // Q = [−2, 2]: errors −2, 2, −2, 2
    const double loss = q.update(b);
    // Huber δ = 1: 1 · (2 − 0.5) = 1.5; squared: 4.
    EXPECT_NEAR(loss, huber ? 1.5 : 4.0, 1e-6);
  }
}

TEST(D3qn, PolyakMovesTargetByRho) {
  Rng rng(5);
  D3qn q({.polyak_rho = 0.005}, rng);
  q.online().params().values().setConstant(1.f);
  q.target().params().values().setConstant(-1.f);
  q.update_target();
  // θ' ← 0.005 · 1 + 0.995 · (−1) = −0.99
  EXPECT_NEAR(q.target().params().values()[0], -0.99f, 1e-6);
  EXPECT_NEAR(q.target().params().values().maxCoeff(), -0.99f, 1e-6);
  EXPECT_NEAR(q.target().params().values().minCoeff(), -0.99f, 1e-6);
}

TEST(Td3, SmoothedTargetActionIsClippedNoiseAroundTheTargetActor) {
  Rng rng(11);
  Td3 td3({.policy_noise_var = 0.2, .noise_clip = 0.1}, rng);
  set_constant_output(td3.target_actor(), {std::atanh(0.5f)});  // μ'(s') = 0.5
  const int B = 4000;
  Batch b = make_batch(B, rng);
  Rng noise(99);
  const Eigen::MatrixXf k = td3.smoothed_target_action(b.sg_next, noise);
  int at_clip = 0;
  double mean = 0;
  for (int j = 0; j < B; ++j) {
    EXPECT_GE(k(0, j), 0.4f - 1e-6f);
    EXPECT_LE(k(0, j), 0.6f + 1e-6f);
    if (std::abs(std::abs(k(0, j) - 0.5f) - 0.1f) < 1e-6f) ++at_clip;
    mean += k(0, j) / B;
  }
  // σ_π = sqrt(0.2) = 0.447: P(|n| > 0.1) = 2 (1 − Φ(0.2236)) = 0.823.
  EXPECT_NEAR(double(at_clip) / B, 0.823, 0.025);
  EXPECT_NEAR(mean, 0.5, 0.005);
  // Near the action bound the result is clipped to [−1, 1].
  set_constant_output(td3.target_actor(), {std::atanh(0.97f)});
  const Eigen::MatrixXf k2 = td3.smoothed_target_action(b.sg_next, noise);
  EXPECT_LE(k2.maxCoeff(), 1.f);
  EXPECT_FLOAT_EQ(k2.maxCoeff(), 1.f);
  EXPECT_NEAR(k2.minCoeff(), 0.87f, 1e-5);
}

TEST(Td3, TargetUsesTheMinimumOfTheTwinCritics) {
  Rng rng(13);
  Td3 td3({.gamma = 0.9}, rng);
  set_constant_output(td3.target_critic1(), {3.f});
  set_constant_output(td3.target_critic2(), {-1.f});
  Batch b = make_batch(6, rng);
  const Eigen::MatrixXf k = Eigen::MatrixXf::Zero(1, 6);
  const Eigen::RowVectorXf y = td3.td_target(b, k);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(y[j], b.r_gain[j] + 0.9f * b.not_done[j] * -1.f, 1e-6);
  set_constant_output(td3.target_critic1(), {-4.f});
  const Eigen::RowVectorXf y2 = td3.td_target(b, k);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(y2[j], b.r_gain[j] + 0.9f * b.not_done[j] * -4.f, 1e-6);
}

TEST(Td3, ActorAndTargetsUpdateEveryThirdCriticUpdate) {
  std::vector<int> due;
  for (int j = 1; j <= 20; ++j)
    if (Td3::delayed_update_due(j, 3)) due.push_back(j);
  EXPECT_EQ(due, (std::vector<int>{3, 6, 9, 12, 15, 18}));

  Rng rng(17);
  Td3 td3({.polyak_rho = 0.005, .policy_delay = 3}, rng);
  Batch b = make_batch(64, rng);
  Rng noise(1);
  const Eigen::VectorXf actor0 = td3.actor().params().values();
  const Eigen::VectorXf target_q1_0 = td3.target_critic1().params().values();
  for (int j = 1; j <= 2; ++j) {
    const Td3Stats st = td3.update(b, j, noise);
    EXPECT_FALSE(st.actor_updated);
    EXPECT_EQ(td3.actor().params().values(), actor0) << "actor moved at j = " << j;
    EXPECT_EQ(td3.target_critic1().params().values(), target_q1_0) << "target moved at j = " << j;
  }
  EXPECT_NE(td3.critic1().params().values(), target_q1_0);  // the critics did learn
  const Td3Stats st = td3.update(b, 3, noise);
  EXPECT_TRUE(st.actor_updated);
  EXPECT_NE(td3.actor().params().values(), actor0);
  // Polyak on the critic target: θ' = ρ θ + (1 − ρ) θ'_old, with θ the critic after this step.
  const Eigen::VectorXf expect = 0.005f * td3.critic1().params().values() + 0.995f * target_q1_0;
  EXPECT_LT((td3.target_critic1().params().values() - expect).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(Sac, SquashedGaussianLogProbability) {
  Rng rng(23);
  Sac sac({.log_std_min = -5, .log_std_max = 2}, rng);
  // raw so that log σ = 0: tanh(raw) = 2 (0 − (−5)) / 7 − 1
  const float raw = std::atanh(2.f * 5.f / 7.f - 1.f);
  Eigen::MatrixXf out(2, 1), eps(1, 1);
  out << 0.3f, raw;
  eps << 0.5f;
  const SacSample s = sac.squash(out, eps);
  const double u = 0.8, k = std::tanh(u);
  EXPECT_NEAR(s.k(0, 0), k, 1e-6);
  EXPECT_NEAR(s.sigma(0, 0), 1.0, 1e-5);
  // Change of variables: log N(u; μ, 1) − log(1 − k²)
  const double ref = -0.5 * 0.25 - 0.5 * std::log(2 * std::numbers::pi) - std::log(1 - k * k + 1e-6);
  EXPECT_NEAR(s.log_pi(0, 0), ref, 1e-5);
}

TEST(Sac, TemperatureLossAndGradient) {
  Eigen::MatrixXf log_pi(1, 3);
  log_pi << -2, 0, 1;  // mean −1/3
  double g = 0;
  const double loss = Sac::alpha_loss(std::log(0.5), log_pi, -1.0, &g);
  // L = −log α (mean log π + H̄) = −ln 0.5 · (−4/3) = −0.924196; dL/dlog α = 4/3
  EXPECT_NEAR(loss, -std::log(0.5) * (-4.0 / 3.0), 1e-6);
  EXPECT_NEAR(loss, -0.924196, 1e-6);
  EXPECT_NEAR(g, 4.0 / 3.0, 1e-6);
  // Entropy above target (log π low) lowers α; below target raises it.
  Rng rng(29);
  Sac sac({.lr = 1e-2, .init_alpha = 0.2}, rng);
  Batch b = make_batch(128, rng);
  Rng r2(5);
  const double a0 = sac.alpha();
  const SacStats st = sac.update(b, r2);
  if (st.mean_log_pi + -1.0 < 0) EXPECT_LT(st.alpha, a0);
  else EXPECT_GT(st.alpha, a0);
  EXPECT_NEAR(st.alpha, a0 * std::exp(st.mean_log_pi - 1.0 < 0 ? -1e-2 : 1e-2), a0 * 2e-3);  // Adam's first step is ±lr
}

TEST(Ppo, ClippedSurrogateValuesAndGradient) {
  Eigen::MatrixXf ratio(1, 5), adv(1, 5), grad;
  ratio << 0.5, 1.0, 1.5, 1.5, 0.5;
  adv << 1, 1, 1, -1, -1;
  const double loss = Ppo::clipped_surrogate(ratio, adv, 0.2, &grad);
  // min terms: 0.5, 1, 1.2 (clipped), −1.5, −0.8 (clipped) -> loss = −(0.4)/5
  EXPECT_NEAR(loss, -0.08, 1e-7);
  EXPECT_FLOAT_EQ(grad(0, 0), -0.2f);
  EXPECT_FLOAT_EQ(grad(0, 1), -0.2f);
  EXPECT_FLOAT_EQ(grad(0, 2), 0.f);
  EXPECT_FLOAT_EQ(grad(0, 3), 0.2f);
  EXPECT_FLOAT_EQ(grad(0, 4), 0.f);
}

TEST(Ppo, GeneralisedAdvantageOnHandMadeSequences) {
  std::vector<float> adv, ret;
  // Terminal at the end: the last value (7) must be ignored.
  Ppo::gae({1, 0, 2}, {0.5f, 0.2f, 0.1f}, {0, 0, 1}, 7.f, 0.9, 0.8, adv, ret);
  EXPECT_NEAR(adv[2], 1.9, 1e-6);
  EXPECT_NEAR(adv[1], -0.11 + 0.72 * 1.9, 1e-6);          // 1.258
  EXPECT_NEAR(adv[0], 0.68 + 0.72 * 1.258, 1e-5);         // 1.58576
  EXPECT_NEAR(ret[0], 1.58576 + 0.5, 1e-5);
  // Time limit: bootstrap with the last value.
  Ppo::gae({1, 0, 2}, {0.5f, 0.2f, 0.1f}, {0, 0, 0}, 7.f, 0.9, 0.8, adv, ret);
  EXPECT_NEAR(adv[2], 2 + 0.9 * 7 - 0.1, 1e-5);           // 8.2
  EXPECT_NEAR(adv[1], -0.11 + 0.72 * 8.2, 1e-5);          // 5.794
  // A terminal in the middle cuts the recursion: adv[0] sees nothing after slot 0.
  Ppo::gae({1, 0, 2}, {0.5f, 0.2f, 0.1f}, {1, 0, 0}, 7.f, 0.9, 0.8, adv, ret);
  EXPECT_NEAR(adv[0], 1 - 0.5, 1e-6);
  // λ = 1, γ = 1: advantage = return − value.
  Ppo::gae({1, 2, 3}, {0, 0, 0}, {0, 0, 1}, 0.f, 1.0, 1.0, adv, ret);
  EXPECT_NEAR(adv[0], 6, 1e-6);
  EXPECT_NEAR(adv[1], 5, 1e-6);
}
