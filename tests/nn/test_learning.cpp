// Learning checks with small configurations (a few seconds in Release): the networks, losses and Adam
// work together.
#include <gtest/gtest.h>

#include <cmath>

#include "core/nn/nn.hpp"
#include "core/rng.hpp"

namespace isc3::nn {
namespace {

// An MLP 1-32-32-1 (tanh) fits f(x) = sin(2x) + 0.3 x² on [−1.5, 1.5] to MSE < 1e-3 on held-out points.
TEST(NnLearning, MlpFitsOneDimensionalFunction) {
  using Mat = MatX<float>;
  Rng rng = Rng::stream(1, "nn-test-mlp");
  auto f = [](double x) { return std::sin(2 * x) + 0.3 * x * x; };
  const int n = 256;
  Mat x(1, n), y(1, n), xt(1, n), yt(1, n);
  for (int k = 0; k < n; ++k) {
    x(0, k) = float(rng.uniform(-1.5, 1.5));
    y(0, k) = float(f(x(0, k)));
    xt(0, k) = float(-1.5 + 3.0 * (k + 0.5) / n);
    yt(0, k) = float(f(xt(0, k)));
  }
  Mlp<float> mlp({1, 32, 32, 1}, Activation::Tanh, Activation::Identity, rng);
  Adam<float> adam(mlp.params(), {.lr = 1e-2});
  Mat grad;
  for (int it = 0; it < 3000; ++it) {
    mse_loss<float>(mlp.forward(x), y, &grad);
    mlp.params().zero_grad();
    mlp.backward(grad);
    adam.step(mlp.params());
  }
  const float test_mse = mse_loss<float>(mlp.forward(xt), yt);
  RecordProperty("test_mse", std::to_string(test_mse));
  EXPECT_LT(test_mse, 1e-3f);
}

// Noisy sinusoids with random phase, amplitude and period (16-32 steps), noise σ = 0.05. The encoder-
// decoder (1 -> 2x16 LSTM) reads T = 24 steps and predicts the next M = 10. On held-out sequences its MSE
// against the noisy future must be at least 10x lower than holding the last value (measured: about 65x).
TEST(NnLearning, LstmPredictsNoisySinusoidBetterThanHoldingLastValue) {
  using Mat = MatX<float>;
  Rng rng = Rng::stream(2, "nn-test-lstm");
  EncoderDecoderConfig cfg;
  cfg.input_size = 1;
  cfg.hidden_size = 16;
  cfg.num_layers = 2;
  cfg.input_steps = 24;
  cfg.output_steps = 10;
  const int T = cfg.input_steps, M = cfg.output_steps;
  auto make_batch = [&](int B, Mat& x, Mat& y) {
    x.resize(1, T * B);
    y.resize(1, M * B);
    for (int b = 0; b < B; ++b) {
      const double period = rng.uniform(16, 32), phase = rng.uniform(0, 2 * M_PI), amp = rng.uniform(0.5, 1.0);
      for (int t = 0; t < T + M; ++t) {
        const float v = float(amp * std::sin(2 * M_PI * t / period + phase) + 0.05 * rng.normal());
        if (t < T)
          x(0, t * B + b) = v;
        else
          y(0, (t - T) * B + b) = v;
      }
    }
  };
  LstmEncoderDecoder<float> net(cfg, rng);
  Adam<float> adam(net.params(), {.lr = 1e-2, .max_grad_norm = 1.0});
  Mat x, y, grad;
  const int B = 32;
  for (int it = 0; it < 400; ++it) {
    make_batch(B, x, y);
    mse_loss<float>(net.forward(x, B), y, &grad);
    net.params().zero_grad();
    net.backward(grad);
    adam.step(net.params());
  }
  const int Btest = 256;
  make_batch(Btest, x, y);
  const float model_mse = mse_loss<float>(net.forward(x, Btest), y);
  Mat hold(1, M * Btest);
  for (int m = 0; m < M; ++m) hold.middleCols(m * Btest, Btest) = x.middleCols((T - 1) * Btest, Btest);
  const float hold_mse = mse_loss<float>(hold, y);
  RecordProperty("model_mse", std::to_string(model_mse));
  RecordProperty("hold_mse", std::to_string(hold_mse));
  std::printf("noisy sinusoid, next %d steps: model MSE %.5f, hold-last MSE %.5f, ratio %.1f\n", M, model_mse,
              hold_mse, hold_mse / model_mse);
  EXPECT_LT(model_mse * 10, hold_mse);
}

}  // namespace
}  // namespace isc3::nn
