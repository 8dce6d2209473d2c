#include "agents/td3.hpp"

#include <algorithm>
#include <cmath>

#include "core/nn/loss.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

using nn::Activation;

Eigen::MatrixXf critic_input(const Eigen::MatrixXf& s, const Eigen::MatrixXf& k) {
  Eigen::MatrixXf x(s.rows() + k.rows(), s.cols());
  x.topRows(s.rows()) = s;
  x.bottomRows(k.rows()) = k;
  return x;
}

Td3::Td3(const Td3Options& o, Rng& rng)
    : options_(o),
      actor_(agent_layer_sizes(kGainObsDim, o.hidden, 1, "td3"), Activation::Relu, Activation::Tanh, rng),
      q1_(agent_layer_sizes(kGainObsDim + 1, o.hidden, 1, "td3"), Activation::Relu, Activation::Identity, rng),
      q2_(agent_layer_sizes(kGainObsDim + 1, o.hidden, 1, "td3"), Activation::Relu, Activation::Identity, rng),
      actor_t_(actor_),
      q1_t_(q1_),
      q2_t_(q2_),
      actor_adam_(actor_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      q1_adam_(q1_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      q2_adam_(q2_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}) {}

float Td3::act(const Eigen::Matrix<float, 5, 1>& s) { return actor_.infer(s)[0]; }

Td3::Mat Td3::smoothed_target_action(const Mat& s_next, Rng& noise_rng) {
  Mat k = actor_t_.forward(s_next);
  const double sd = std::sqrt(options_.policy_noise_var);
  for (Eigen::Index j = 0; j < k.cols(); ++j) {
    const double n = std::clamp(sd * noise_rng.normal(), -options_.noise_clip, options_.noise_clip);
    k(0, j) = float(std::clamp(double(k(0, j)) + n, -1.0, 1.0));
  }
  return k;
}

Eigen::RowVectorXf Td3::td_target(const Batch& b, const Mat& k_next) {
  const Mat x = critic_input(b.sg_next, k_next);
  const Mat q1 = q1_t_.forward(x);
  const Mat q2 = q2_t_.forward(x);
  Eigen::RowVectorXf y(x.cols());
  for (Eigen::Index j = 0; j < y.size(); ++j)
    y[j] = b.r_gain[j] + float(options_.gamma) * b.not_done[j] * std::min(q1(0, j), q2(0, j));
  return y;
}

Td3Stats Td3::update(const Batch& b, int j, Rng& noise_rng) {
  Td3Stats st;
  const Mat y = td_target(b, smoothed_target_action(b.sg_next, noise_rng));
  const Mat x = critic_input(b.sg, b.k);
  Mat grad;
  double loss = 0;
  for (auto [q, adam] : {std::pair{&q1_, &q1_adam_}, std::pair{&q2_, &q2_adam_}}) {
    const Mat& pred = q->forward(x);
    loss += nn::mse_loss<float>(pred, y, &grad);
    q->params().zero_grad();
    q->backward(grad);
    adam->step(q->params());
  }
  st.critic_loss = loss / 2;
  if (delayed_update_due(j, options_.policy_delay)) {
    st.actor_loss = actor_step(b);
    st.actor_updated = true;
    update_targets();
  }
  return st;
}

double Td3::actor_step(const Batch& b) {
  // L = −mean Q1(s, μ(s)): dL/dQ = −1/B, pushed through the critic (inputs only) into μ. With the
  // prior, L = −mean Q1 / m + w mean (μ − k₀)², m = mean |Q1| (a constant of the step).
  const Mat& k = actor_.forward(b.sg);
  const Mat& q = q1_.forward(critic_input(b.sg, k));
  const Eigen::Index B = q.cols();
  const double w = options_.prior_weight;
  const double m = w > 0 ? std::max(double(q.cwiseAbs().mean()), 1e-6) : 1.0;
  double loss = -double(q.sum()) / double(B) / m;
  const Mat dq = Mat::Constant(1, B, float(-1.0 / (double(B) * m)));
  const Mat& dx = q1_.backward(dq, nn::ParamGrads::InputOnly);
  Mat dk = dx.bottomRows(1);
  if (w > 0) {
    Mat dev = k.array() - float(options_.prior_action);
    if (options_.prior_of_state)
      for (Eigen::Index j = 0; j < B; ++j) dev(0, j) = k(0, j) - options_.prior_of_state(b.sg.col(j));
    loss += w * double(dev.squaredNorm()) / double(B);
    dk += (float(2.0 * w / double(B)) * dev);
  }
  actor_.params().zero_grad();
  actor_.backward(dk);
  actor_adam_.step(actor_.params());
  return loss;
}

void Td3::update_targets() {
  nn::polyak_update(actor_t_.params(), actor_.params(), options_.polyak_rho);
  nn::polyak_update(q1_t_.params(), q1_.params(), options_.polyak_rho);
  nn::polyak_update(q2_t_.params(), q2_.params(), options_.polyak_rho);
}

}  // namespace isc3
