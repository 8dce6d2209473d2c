#include "agents/d3qn.hpp"

#include "core/nn/loss.hpp"
#include "core/nn/tensor_file.hpp"

namespace isc3 {

D3qn::D3qn(const D3qnOptions& options, Rng& init_rng)
    : options_(options),
      online_(agent_layer_sizes(options.obs_dim, options.hidden, 3, "d3qn"), nn::Activation::Relu,
              nn::Activation::Identity, init_rng),
      target_(online_),
      adam_(online_.params(), nn::AdamOptions{.lr = options.lr, .max_grad_norm = options.max_grad_norm}) {}

D3qn::Mat D3qn::dueling_combine(const Mat& head) {
  Mat q(2, head.cols());
  for (Eigen::Index b = 0; b < head.cols(); ++b) {
    const float mean_a = 0.5f * (head(1, b) + head(2, b));
    q(0, b) = head(0, b) + head(1, b) - mean_a;
    q(1, b) = head(0, b) + head(2, b) - mean_a;
  }
  return q;
}

D3qn::Mat D3qn::dueling_backward(const Mat& dq) {
  Mat d(3, dq.cols());
  for (Eigen::Index b = 0; b < dq.cols(); ++b) {
    const float sum = dq(0, b) + dq(1, b);
    d(0, b) = sum;
    d(1, b) = dq(0, b) - 0.5f * sum;
    d(2, b) = dq(1, b) - 0.5f * sum;
  }
  return d;
}

D3qn::Mat D3qn::q_values(const Mat& s) { return dueling_combine(online_.forward(s)); }
D3qn::Mat D3qn::target_q_values(const Mat& s) { return dueling_combine(target_.forward(s)); }

double D3qn::q_gap(const UpdateObsF& s) {
  const auto& h = online_.infer(s);
  return double(h[2]) - double(h[1]);
}

Eigen::RowVectorXf D3qn::td_target(const Batch& b) {
  const Mat q_next_online = q_values(b.su_next);
  const Mat q_next_target = target_q_values(b.su_next);
  Eigen::RowVectorXf y(b.su_next.cols());
  for (Eigen::Index j = 0; j < y.size(); ++j) {
    const int a_star = q_next_online(1, j) > q_next_online(0, j) ? 1 : 0;
    y[j] = b.r_update[j] + float(options_.gamma) * b.not_done[j] * q_next_target(a_star, j);
  }
  return y;
}

double D3qn::update(const Batch& b) {
  const Eigen::RowVectorXf y = td_target(b);
  const Mat q = dueling_combine(online_.forward(b.su));  // forward last: backward uses its cache
  const Eigen::Index B = q.cols();
  Mat q_taken(1, B), target(1, B);
  for (Eigen::Index j = 0; j < B; ++j) {
    q_taken(0, j) = q(b.a[j], j);
    target(0, j) = y[j];
  }
  Mat grad;
  const double loss = options_.huber ? nn::huber_loss<float>(q_taken, target, float(options_.huber_delta), &grad)
                                     : nn::mse_loss<float>(q_taken, target, &grad);
  Mat dq = Mat::Zero(2, B);
  for (Eigen::Index j = 0; j < B; ++j) dq(b.a[j], j) = grad(0, j);
  online_.params().zero_grad();
  online_.backward(dueling_backward(dq));
  adam_.step(online_.params());
  return loss;
}

}  // namespace isc3
