// Finite-difference checks of every backward pass (double precision): each layer, an MLP per activation,
// a 3-layer LSTM over 20 steps (outputs and final state), the step-wise decoder path and the full
// encoder-decoder. Loss = Σ R ⊙ output with a fixed random R, so dL/doutput = R.
#include <gtest/gtest.h>

#include "core/nn/nn.hpp"
#include "gradcheck.hpp"

namespace isc3::nn {
namespace {

using testing::flat;
using testing::numeric_gradient;
using testing::random_matrix;
using testing::relative_error;
using Mat = MatX<double>;

constexpr double kTolerance = 1e-6;

TEST(NnGradcheck, ActivationsMatchFiniteDifferences) {
  Rng rng(11);
  for (Activation a : {Activation::Identity, Activation::Relu, Activation::Tanh, Activation::Sigmoid}) {
    Mat x = random_matrix(7, 5, rng, 2.0);
    const Mat R = random_matrix(7, 5, rng);
    auto loss = [&] {
      Mat y = x;
      activate<double>(a, y);
      return (R.array() * y.array()).sum();
    };
    Mat y = x;
    activate<double>(a, y);
    Mat dy = R;
    activation_backward<double>(a, y, dy);
    const VecX<double> numeric = numeric_gradient(flat(x), loss);
    EXPECT_LT(relative_error(flat(dy), numeric), kTolerance) << activation_name(a);
  }
}

TEST(NnGradcheck, DenseWeightsBiasAndInput) {
  Rng rng(12);
  Parameters<double> p;
  Dense<double> dense(p, "d", 6, 4, rng);
  Mat x = random_matrix(6, 3, rng);
  const Mat R = random_matrix(4, 3, rng);
  auto loss = [&] {
    Mat y(4, 3);
    dense.forward(p, x, y);
    return (R.array() * y.array()).sum();
  };
  p.zero_grad();
  dense.backward_params(p, x, R);
  Mat dx(6, 3);
  dense.backward_input(p, R, dx);
  EXPECT_LT(relative_error(p.grads(), numeric_gradient(p.values(), loss)), kTolerance);
  EXPECT_LT(relative_error(flat(dx), numeric_gradient(flat(x), loss)), kTolerance);
}

TEST(NnGradcheck, MlpEveryActivation) {
  for (Activation hidden : {Activation::Relu, Activation::Tanh, Activation::Sigmoid}) {
    for (Activation out : {Activation::Identity, Activation::Tanh}) {
      Rng rng(13);
      Mlp<double> mlp({5, 8, 7, 3}, hidden, out, rng);
      Mat x = random_matrix(5, 4, rng);
      const Mat R = random_matrix(3, 4, rng);
      auto loss = [&] { return (R.array() * mlp.forward(x).array()).sum(); };
      mlp.forward(x);
      mlp.params().zero_grad();
      const Mat dx = mlp.backward(R);
      EXPECT_LT(relative_error(mlp.params().grads(), numeric_gradient(mlp.params().values(), loss)), kTolerance)
          << mlp.description();
      EXPECT_LT(relative_error(flat(const_cast<Mat&>(dx)), numeric_gradient(flat(x), loss)), kTolerance)
          << mlp.description();
    }
  }
}

TEST(NnGradcheck, MlpInputOnlyLeavesParameterGradientsAlone) {
  Rng rng(14);
  Mlp<double> mlp({3, 6, 2}, Activation::Relu, Activation::Identity, rng);
  const Mat x = random_matrix(3, 5, rng);
  mlp.forward(x);
  mlp.params().zero_grad();
  const Mat dx = mlp.backward(random_matrix(2, 5, rng), ParamGrads::InputOnly);
  EXPECT_EQ(mlp.params().grads().squaredNorm(), 0.0);
  EXPECT_GT(dx.squaredNorm(), 0.0);
}

// Loss over outputs and the final state of a 3-layer LSTM over 20 steps, batch 2, with an initial state.
TEST(NnGradcheck, ThreeLayerLstmOverTwentySteps) {
  Rng rng(15);
  const int in = 3, H = 5, L = 3, T = 20, B = 2;
  Lstm<double> lstm(in, H, L, rng);
  Mat x = random_matrix(in, T * B, rng);
  LstmState<double> init;
  init.h = random_matrix(H, L * B, rng, 0.5);
  init.c = random_matrix(H, L * B, rng, 0.5);
  const Mat R = random_matrix(H, T * B, rng);
  LstmState<double> Rf;
  Rf.h = random_matrix(H, L * B, rng);
  Rf.c = random_matrix(H, L * B, rng);
  auto loss = [&] {
    const Mat& y = lstm.forward(x, B, &init);
    const LstmState<double> fin = lstm.final_state();
    return (R.array() * y.array()).sum() + (Rf.h.array() * fin.h.array()).sum() + (Rf.c.array() * fin.c.array()).sum();
  };
  loss();
  lstm.params().zero_grad();
  const Mat dx = lstm.backward(R, &Rf);
  LstmState<double> dinit = lstm.init_grad();
  EXPECT_LT(relative_error(lstm.params().grads(), numeric_gradient(lstm.params().values(), loss)), kTolerance);
  EXPECT_LT(relative_error(flat(const_cast<Mat&>(dx)), numeric_gradient(flat(x), loss)), kTolerance);
  EXPECT_LT(relative_error(flat(dinit.h), numeric_gradient(flat(init.h), loss)), kTolerance);
  EXPECT_LT(relative_error(flat(dinit.c), numeric_gradient(flat(init.c), loss)), kTolerance);
}

// The step-wise path (used by the decoder) equals the sequence path, forward and backward.
TEST(NnGradcheck, StepwiseLstmEqualsSequencePath) {
  Rng rng(16);
  const int in = 2, H = 4, L = 2, T = 6, B = 3;
  Parameters<double> p;
  LstmStack<double> stack(p, "s", in, H, L, rng);
  const Mat x = random_matrix(in, T * B, rng);
  const Mat R = random_matrix(H, T * B, rng);
  stack.forward_sequence(p, x, B, nullptr);
  const Mat y_seq = stack.outputs();
  p.zero_grad();
  stack.backward_sequence(p, R, nullptr, ParamGrads::Accumulate);
  const VecX<double> g_seq = p.grads();
  const Mat dx_seq = stack.input_grad();

  stack.begin(T, B, nullptr);
  for (int t = 0; t < T; ++t) stack.forward_step(p, x.middleCols(t * B, B));
  EXPECT_LT((Mat(stack.outputs()) - y_seq).norm(), 1e-12);
  p.zero_grad();
  stack.begin_backward(nullptr);
  Mat dx_step(in, T * B);
  for (int t = T; t-- > 0;) dx_step.middleCols(t * B, B) = stack.backward_step(p, R.middleCols(t * B, B));
  stack.end_backward(p, ParamGrads::Accumulate);
  EXPECT_LT((p.grads() - g_seq).norm(), 1e-12);
  EXPECT_LT((dx_step - dx_seq).norm(), 1e-12);
}

// The batch-1 stateful step equals the sequence forward.
TEST(NnGradcheck, SingleStepApiEqualsSequenceForward) {
  Rng rng(17);
  Lstm<double> lstm(3, 6, 3, rng);
  const Mat x = random_matrix(3, 9, rng);
  const Mat y = lstm.forward(x, 1);
  lstm.reset();
  for (int t = 0; t < 9; ++t) EXPECT_LT((lstm.step(x.col(t)) - y.col(t)).norm(), 1e-12) << t;
  const LstmState<double> fin = lstm.final_state();
  EXPECT_LT((lstm.state().h - fin.h).norm(), 1e-12);
  EXPECT_LT((lstm.state().c - fin.c).norm(), 1e-12);
  lstm.reset();
  EXPECT_EQ(lstm.state().h.squaredNorm(), 0.0);
  LstmState<double> explicit_state = lstm.zero_state();
  for (int t = 0; t < 9; ++t) lstm.step(x.col(t), explicit_state);
  EXPECT_LT((explicit_state.h - fin.h).norm(), 1e-12);
  EXPECT_EQ(lstm.state().h.squaredNorm(), 0.0);  // the internal state was not touched
}

TEST(NnGradcheck, FullEncoderDecoder) {
  for (bool residual : {true, false}) {
    Rng rng(18);
    EncoderDecoderConfig cfg;
    cfg.input_size = 3;
    cfg.hidden_size = 5;
    cfg.num_layers = 3;
    cfg.input_steps = 8;
    cfg.output_steps = 5;
    cfg.residual = residual;
    LstmEncoderDecoder<double> net(cfg, rng);
    const int B = 2;
    Mat x = random_matrix(3, cfg.input_steps * B, rng);
    const Mat R = random_matrix(3, cfg.output_steps * B, rng);
    auto loss = [&] { return (R.array() * net.forward(x, B).array()).sum(); };
    loss();
    net.params().zero_grad();
    const Mat dx = net.backward(R);
    EXPECT_LT(relative_error(net.params().grads(), numeric_gradient(net.params().values(), loss)), kTolerance)
        << net.description();
    EXPECT_LT(relative_error(flat(const_cast<Mat&>(dx)), numeric_gradient(flat(x), loss)), kTolerance)
        << net.description();
  }
}

// TD3's actor objective −mean Q(s, μ(s)): dL/dθ_actor through a critic that is not updated.
TEST(NnGradcheck, ActorGradientThroughCritic) {
  Rng rng(19);
  const int s_dim = 4, a_dim = 2, B = 5;
  Mlp<double> actor({s_dim, 8, a_dim}, Activation::Relu, Activation::Tanh, rng);
  Mlp<double> critic({s_dim + a_dim, 8, 1}, Activation::Relu, Activation::Identity, rng);
  const Mat s = random_matrix(s_dim, B, rng);
  auto loss = [&] {
    Mat sa(s_dim + a_dim, B);
    sa.topRows(s_dim) = s;
    sa.bottomRows(a_dim) = actor.forward(s);
    return -critic.forward(sa).mean();
  };
  loss();
  actor.params().zero_grad();
  critic.params().zero_grad();
  const Mat dq = Mat::Constant(1, B, -1.0 / B);
  const Mat dsa = critic.backward(dq, ParamGrads::InputOnly);
  actor.backward(dsa.bottomRows(a_dim));
  EXPECT_EQ(critic.params().grads().squaredNorm(), 0.0);
  EXPECT_LT(relative_error(actor.params().grads(), numeric_gradient(actor.params().values(), loss)), kTolerance);
}

}  // namespace
}  // namespace isc3::nn
