// Adam against the update written out by hand (PyTorch's formula), clipping, Polyak, losses, init.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/nn/nn.hpp"
#include "core/rng.hpp"
#include "gradcheck.hpp"

namespace isc3::nn {
namespace {

using Mat = MatX<double>;

TEST(NnAdam, MatchesTheBiasCorrectedUpdateByHand) {
  Parameters<double> p;
  p.add("w", 3, 1);
  p.values() << 1.0, -2.0, 0.5;
  Adam<double> adam(p);
  double m[3] = {0, 0, 0}, v[3] = {0, 0, 0}, theta[3] = {1.0, -2.0, 0.5};
  for (int t = 1; t <= 5; ++t) {
    const double g[3] = {0.1 * t, -0.3, 2.0 / t};
    for (int k = 0; k < 3; ++k) {
      p.grads()[k] = g[k];
      m[k] = 0.9 * m[k] + 0.1 * g[k];
      v[k] = 0.999 * v[k] + 0.001 * g[k] * g[k];
      const double mh = m[k] / (1 - std::pow(0.9, t)), vh = v[k] / (1 - std::pow(0.999, t));
      theta[k] -= 1e-3 * mh / (std::sqrt(vh) + 1e-8);
    }
    adam.step(p);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.values()[k], theta[k], 1e-12) << "t=" << t << " k=" << k;
  }
  // The first step moves every parameter by lr (the bias correction's point).
  EXPECT_EQ(adam.steps(), 5);
}

TEST(NnAdam, GradientNormClipping) {
  Parameters<double> p;
  p.add("w", 2, 1);
  p.grads() << 3.0, 4.0;
  const double norm = clip_grad_norm(p, 1.0);
  EXPECT_DOUBLE_EQ(norm, 5.0);
  EXPECT_NEAR(p.grads().norm(), 1.0, 1e-6);
  p.grads() << 0.3, 0.4;
  clip_grad_norm(p, 1.0);
  EXPECT_DOUBLE_EQ(p.grads()[0], 0.3);  // below the limit: untouched
}

TEST(NnParameters, PolyakAveragingAndCopy) {
  Rng rng(1);
  Mlp<double> online({3, 4, 1}, Activation::Relu, Activation::Identity, rng);
  Mlp<double> target = online;  // a target network is a copy
  EXPECT_EQ(target.params().values(), online.params().values());
  const VecX<double> before = target.params().values();
  online.params().values().array() += 1.0;
  polyak_update(target.params(), online.params(), 0.005);
  EXPECT_LT((target.params().values() - (before.array() + 0.005).matrix()).norm(), 1e-12);
  target.params().copy_from(online.params());
  EXPECT_EQ(target.params().values(), online.params().values());
  Mlp<double> other({3, 5, 1}, Activation::Relu, Activation::Identity, rng);
  EXPECT_THROW(polyak_update(other.params(), online.params(), 0.1), Error);
  // The copy computes with its own weights.
  const Mat x = Mat::Ones(3, 1);
  EXPECT_DOUBLE_EQ(target.forward(x)(0, 0), online.forward(x)(0, 0));
}

TEST(NnInit, PyTorchBoundsAndSeededDeterminism) {
  Rng a(7), b(7), c(8);
  Mlp<float> m1({100, 50, 1}, Activation::Relu, Activation::Identity, a);
  Mlp<float> m2({100, 50, 1}, Activation::Relu, Activation::Identity, b);
  Mlp<float> m3({100, 50, 1}, Activation::Relu, Activation::Identity, c);
  EXPECT_EQ(m1.params().values(), m2.params().values());
  EXPECT_NE(m1.params().values(), m3.params().values());
  const auto w0 = m1.params().value(m1.layer(0).weight_index());
  EXPECT_LE(w0.cwiseAbs().maxCoeff(), 0.1f);  // 1/sqrt(100)
  EXPECT_GT(w0.cwiseAbs().maxCoeff(), 0.099f);
  // Uniform(-b, b) has standard deviation b / sqrt(3).
  const double sd = std::sqrt(double(w0.array().square().mean()));
  EXPECT_NEAR(sd, 0.1 / std::sqrt(3.0), 0.002);
  Lstm<float> lstm(3, 64, 3, a);
  EXPECT_LE(lstm.params().values().cwiseAbs().maxCoeff(), 0.125f);  // 1/sqrt(64)
}

TEST(NnLoss, MseAndHuberValuesAndGradients) {
  Mat p(2, 2), t(2, 2);
  p << 0.0, 3.0, -1.0, 0.5;
  t << 0.5, 0.0, -1.0, 0.0;
  Mat g;
  EXPECT_DOUBLE_EQ(mse_loss(p, t, &g), (0.25 + 9.0 + 0.0 + 0.25) / 4);
  EXPECT_DOUBLE_EQ(g(0, 1), 2 * 3.0 / 4);
  // δ = 1: |d| = 0.5 -> 0.125; |d| = 3 -> 2.5; 0 -> 0; 0.5 -> 0.125
  EXPECT_DOUBLE_EQ(huber_loss(p, t, 1.0, &g), (0.125 + 2.5 + 0.0 + 0.125) / 4);
  EXPECT_DOUBLE_EQ(g(0, 1), 1.0 / 4);
  EXPECT_DOUBLE_EQ(g(0, 0), -0.5 / 4);
  EXPECT_DOUBLE_EQ(huber_loss(p, t, 2.0), (0.125 + 2 * (3 - 1.0) + 0 + 0.125) / 4);
  Rng rng(3);
  for (double delta : {0.3, 1.0, 5.0}) {
    Mat x = testing::random_matrix(3, 4, rng, 3.0);
    const Mat y = testing::random_matrix(3, 4, rng, 3.0);
    const Mat w = testing::random_matrix(3, 4, rng).cwiseAbs();
    Mat grad;
    huber_loss(x, y, delta, &grad);
    auto loss = [&] { return huber_loss(x, y, delta); };
    EXPECT_LT(testing::relative_error(testing::flat(grad), testing::numeric_gradient(testing::flat(x), loss)), 1e-6);
    weighted_huber_loss(x, y, w, delta, &grad);
    auto wloss = [&] { return weighted_huber_loss(x, y, w, delta); };
    EXPECT_LT(testing::relative_error(testing::flat(grad), testing::numeric_gradient(testing::flat(x), wloss)), 1e-6);
  }
  EXPECT_THROW(mse_loss(Mat(2, 2), Mat(2, 3)), Error);
}

}  // namespace
}  // namespace isc3::nn
