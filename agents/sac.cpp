#include "agents/sac.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "agents/td3.hpp"  // critic_input
#include "core/nn/loss.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

using nn::Activation;

namespace {
nn::Parameters<float> make_log_alpha(double init_alpha) {
  nn::Parameters<float> p;
  p.add("log_alpha", 1, 1);
  p.values()[0] = float(std::log(init_alpha));
  p.zero_grad();
  return p;
}
constexpr float kSquashEps = 1e-6f;
}  // namespace

Sac::Sac(const SacOptions& o, Rng& rng)
    : options_(o),
      actor_(agent_layer_sizes(kGainObsDim, o.hidden, 2, "sac"), Activation::Relu, Activation::Identity, rng),
      q1_(agent_layer_sizes(kGainObsDim + 1, o.hidden, 1, "sac"), Activation::Relu, Activation::Identity, rng),
      q2_(agent_layer_sizes(kGainObsDim + 1, o.hidden, 1, "sac"), Activation::Relu, Activation::Identity, rng),
      q1_t_(q1_),
      q2_t_(q2_),
      log_alpha_(make_log_alpha(o.init_alpha)),
      actor_adam_(actor_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      q1_adam_(q1_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      q2_adam_(q2_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      alpha_adam_(log_alpha_, nn::AdamOptions{.lr = o.lr}) {}

double Sac::alpha() const { return std::exp(double(log_alpha_.values()[0])); }

SacSample Sac::squash(const Mat& out, const Mat& eps) const {
  const Eigen::Index B = out.cols();
  SacSample s;
  s.k.resize(1, B);
  s.log_pi.resize(1, B);
  s.sigma.resize(1, B);
  s.mu = out.topRows(1);
  s.eps = eps;
  const double lo = options_.log_std_min, hi = options_.log_std_max;
  for (Eigen::Index j = 0; j < B; ++j) {
    const double log_std = lo + 0.5 * (hi - lo) * (std::tanh(double(out(1, j))) + 1.0);
    const double sigma = std::exp(log_std);
    const double u = double(out(0, j)) + sigma * double(eps(0, j));
    const double k = std::tanh(u);
    s.k(0, j) = float(k);
    s.sigma(0, j) = float(sigma);
    s.log_pi(0, j) = float(-0.5 * double(eps(0, j)) * double(eps(0, j)) - log_std - 0.5 * std::log(2 * std::numbers::pi) -
                           std::log(1.0 - k * k + kSquashEps));
  }
  return s;
}

float Sac::act_sample(const Eigen::Matrix<float, 5, 1>& s, Rng& rng) {
  const auto& out = actor_.infer(s);
  Mat o(2, 1);
  o << out[0], out[1];
  Mat e(1, 1);
  e(0, 0) = float(rng.normal());
  return squash(o, e).k(0, 0);
}

Eigen::RowVectorXf Sac::td_target(const Batch& b, Rng& rng) {
  const Eigen::Index B = b.sg_next.cols();
  Mat eps(1, B);
  for (Eigen::Index j = 0; j < B; ++j) eps(0, j) = float(rng.normal());
  const SacSample next = squash(actor_.forward(b.sg_next), eps);
  const Mat x = critic_input(b.sg_next, next.k);
  const Mat q1 = q1_t_.forward(x);
  const Mat q2 = q2_t_.forward(x);
  const float a = float(alpha());
  Eigen::RowVectorXf y(B);
  for (Eigen::Index j = 0; j < B; ++j)
    y[j] = b.r_gain[j] + float(options_.gamma) * b.not_done[j] * (std::min(q1(0, j), q2(0, j)) - a * next.log_pi(0, j));
  return y;
}

double Sac::alpha_loss(double log_alpha, const Mat& log_pi, double target_entropy, double* grad) {
  const double m = double(log_pi.mean()) + target_entropy;
  if (grad) *grad = -m;
  return -log_alpha * m;
}

SacStats Sac::update(const Batch& b, Rng& rng) {
  SacStats st;
  const Eigen::Index B = b.sg.cols();
  // Critics.
  const Mat y = td_target(b, rng);
  const Mat x = critic_input(b.sg, b.k);
  Mat grad;
  for (auto [q, adam] : {std::pair{&q1_, &q1_adam_}, std::pair{&q2_, &q2_adam_}}) {
    st.critic_loss += 0.5 * nn::mse_loss<float>(q->forward(x), y, &grad);
    q->params().zero_grad();
    q->backward(grad);
    adam->step(q->params());
  }
  // Actor: reparameterised k̃ = tanh(μ + σ ε); gradients by hand through the squashing.
  Mat eps(1, B);
  for (Eigen::Index j = 0; j < B; ++j) eps(0, j) = float(rng.normal());
  const Mat out = actor_.forward(b.sg);
  const SacSample s = squash(out, eps);
  const Mat xa = critic_input(b.sg, s.k);
  const Mat qa1 = q1_.forward(xa);
  const Mat dx1 = q1_.backward(Mat::Ones(1, B), nn::ParamGrads::InputOnly);  // dQ1/dk per sample
  const Mat qa2 = q2_.forward(xa);
  const Mat dx2 = q2_.backward(Mat::Ones(1, B), nn::ParamGrads::InputOnly);
  const double a = alpha();
  const double lo = options_.log_std_min, hi = options_.log_std_max;
  Mat dout(2, B);
  double actor_loss = 0;
  for (Eigen::Index j = 0; j < B; ++j) {
    const bool first = qa1(0, j) <= qa2(0, j);
    const double qmin = first ? qa1(0, j) : qa2(0, j);
    const double dq_dk = first ? dx1(5, j) : dx2(5, j);
    const double k = s.k(0, j);
    const double one_m_k2 = 1.0 - k * k;
    // d log π / du through k (the −log(1 − k² + ε) term) and dL/du.
    const double dlogpi_du = 2.0 * k * one_m_k2 / (one_m_k2 + kSquashEps);
    const double dL_du = (a * dlogpi_du - dq_dk * one_m_k2) / double(B);
    const double t = std::tanh(double(out(1, j)));
    const double dlogstd_draw = 0.5 * (hi - lo) * (1.0 - t * t);
    // log σ enters log π directly (−1) and through u = μ + σ ε (du/dlog σ = σ ε).
    const double dL_dlogstd = -a / double(B) + dL_du * double(s.sigma(0, j)) * double(eps(0, j));
    dout(0, j) = float(dL_du);
    dout(1, j) = float(dL_dlogstd * dlogstd_draw);
    actor_loss += (a * s.log_pi(0, j) - qmin) / double(B);
  }
  actor_.params().zero_grad();
  actor_.backward(dout);
  actor_adam_.step(actor_.params());
  st.actor_loss = actor_loss;
  // Temperature.
  double g = 0;
  st.alpha_loss = alpha_loss(log_alpha(), s.log_pi, options_.target_entropy, &g);
  log_alpha_.grads()[0] = float(g);
  alpha_adam_.step(log_alpha_);
  st.alpha = alpha();
  st.mean_log_pi = s.log_pi.mean();
  // Targets.
  nn::polyak_update(q1_t_.params(), q1_.params(), options_.polyak_rho);
  nn::polyak_update(q2_t_.params(), q2_.params(), options_.polyak_rho);
  return st;
}

}  // namespace isc3
