#include "agents/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "core/error.hpp"
#include "core/nn/loss.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

using nn::Activation;

namespace {
nn::Parameters<float> make_log_std(double v) {
  nn::Parameters<float> p;
  p.add("gain_log_std", 1, 1);
  p.values()[0] = float(v);
  p.zero_grad();
  return p;
}
const double kHalfLog2Pi = 0.5 * std::log(2.0 * std::numbers::pi);

// log-softmax of two logits.
inline void log_softmax2(float l0, float l1, double& lp0, double& lp1) {
  const double m = std::max(l0, l1);
  const double lse = m + std::log(std::exp(l0 - m) + std::exp(l1 - m));
  lp0 = l0 - lse;
  lp1 = l1 - lse;
}

// Standardise advantages of a minibatch (CleanRL's norm_adv).
void standardise(Eigen::MatrixXf& adv) {
  const double mean = adv.mean();
  const double var = (adv.array() - float(mean)).square().mean();
  adv = ((adv.array() - float(mean)) / float(std::sqrt(var) + 1e-8)).matrix();
}
}  // namespace

void PpoRollout::clear() {
  su.clear(); a.clear(); logp_a.clear(); value_u.clear(); r_update.clear();
  sg.clear(); k.clear(); logp_k.clear(); value_g.clear(); r_gain.clear(); done.clear();
  last_value_u = last_value_g = 0;
}

Ppo::Ppo(const PpoOptions& o, Rng& rng)
    : options_(o),
      pi_u_(agent_layer_sizes(kUpdateObsDim, o.hidden, 2, "ppo"), Activation::Relu, Activation::Identity, rng),
      value_u_(agent_layer_sizes(kUpdateObsDim, o.hidden, 1, "ppo"), Activation::Relu, Activation::Identity, rng),
      mu_g_(agent_layer_sizes(kGainObsDim, o.hidden, 1, "ppo"), Activation::Relu, Activation::Identity, rng),
      value_g_(agent_layer_sizes(kGainObsDim, o.hidden, 1, "ppo"), Activation::Relu, Activation::Identity, rng),
      log_std_(make_log_std(o.init_log_std)),
      pi_u_adam_(pi_u_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      value_u_adam_(value_u_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      mu_g_adam_(mu_g_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      value_g_adam_(value_g_.params(), nn::AdamOptions{.lr = o.lr, .max_grad_norm = o.max_grad_norm}),
      log_std_adam_(log_std_, nn::AdamOptions{.lr = o.lr}) {}

void Ppo::gae(const std::vector<float>& r, const std::vector<float>& v, const std::vector<float>& done, float last_value,
              double gamma, double lambda, std::vector<float>& adv, std::vector<float>& ret) {
  const size_t n = r.size();
  if (v.size() != n || done.size() != n) throw Error("ppo gae: rewards, values and done differ in length");
  adv.assign(n, 0.f);
  ret.assign(n, 0.f);
  double next_adv = 0, next_value = last_value;
  for (size_t t = n; t-- > 0;) {
    const double not_done = 1.0 - done[t];
    const double delta = r[t] + gamma * not_done * next_value - v[t];
    next_adv = delta + gamma * lambda * not_done * next_adv;
    adv[t] = float(next_adv);
    ret[t] = float(next_adv + v[t]);
    next_value = v[t];
  }
}

double Ppo::clipped_surrogate(const Mat& ratio, const Mat& adv, double clip, Mat* grad) {
  const double n = double(ratio.size());
  if (grad) grad->setZero(ratio.rows(), ratio.cols());
  double loss = 0;
  for (Eigen::Index i = 0; i < ratio.size(); ++i) {
    const double r = ratio(i), A = adv(i);
    const double unclipped = r * A;
    const double clipped = std::clamp(r, 1.0 - clip, 1.0 + clip) * A;
    loss -= std::min(unclipped, clipped) / n;
    // The gradient flows only when the unclipped term is the smaller one (clip inactive or unfavourable).
    if (grad && unclipped <= clipped) (*grad)(i) = float(-A / n);
  }
  return loss;
}

int Ppo::act_update(const Eigen::Vector3f& s, Rng& rng, float* logp, float* value) {
  const auto& l = pi_u_.infer(s);
  double lp0, lp1;
  log_softmax2(l[0], l[1], lp0, lp1);
  const int a = rng.uniform() < std::exp(lp1) ? 1 : 0;
  if (logp) *logp = float(a ? lp1 : lp0);
  if (value) *value = value_u_.infer(s)[0];
  return a;
}

float Ppo::act_gain(const Eigen::Matrix<float, 5, 1>& s, Rng& rng, float* logp, float* value) {
  const double mu = mu_g_.infer(s)[0];
  const double ls = log_std();
  const double eps = rng.normal();
  const double k = mu + std::exp(ls) * eps;
  if (logp) *logp = float(-0.5 * eps * eps - ls - kHalfLog2Pi);
  if (value) *value = value_g_.infer(s)[0];
  return float(k);
}

PpoStats Ppo::update(const PpoRollout& ro, Rng& rng) {
  PpoStats st;
  const size_t n = ro.size();
  if (n == 0) return st;
  std::vector<float> adv_u, ret_u, adv_g, ret_g;
  gae(ro.r_update, ro.value_u, ro.done, ro.last_value_u, options_.gamma, options_.gae_lambda, adv_u, ret_u);
  gae(ro.r_gain, ro.value_g, ro.done, ro.last_value_g, options_.gamma, options_.gae_lambda, adv_g, ret_g);

  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  const size_t mb = std::min(n, size_t(std::max(1, options_.minibatch)));
  for (int epoch = 0; epoch < options_.epochs; ++epoch) {
    for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[size_t(rng.below(i))]);  // Fisher-Yates, own draws
    for (size_t start = 0; start + mb <= n; start += mb) {
      const Eigen::Index B = Eigen::Index(mb);
      Mat su(3, B), sg(5, B), A_u(1, B), A_g(1, B), R_u(1, B), R_g(1, B);
      for (Eigen::Index j = 0; j < B; ++j) {
        const size_t t = order[start + size_t(j)];
        su.col(j) = ro.su[t];
        sg.col(j) = ro.sg[t];
        A_u(0, j) = adv_u[t];
        A_g(0, j) = adv_g[t];
        R_u(0, j) = ret_u[t];
        R_g(0, j) = ret_g[t];
      }
      standardise(A_u);
      standardise(A_g);

      // Update agent: categorical policy.
      {
        const Mat logits = pi_u_.forward(su);
        Mat ratio(1, B), dlogits(2, B);
        std::vector<double> p1(static_cast<size_t>(B)), lpa(static_cast<size_t>(B));
        double kl = 0;
        for (Eigen::Index j = 0; j < B; ++j) {
          const size_t t = order[start + size_t(j)];
          double lp0, lp1;
          log_softmax2(logits(0, j), logits(1, j), lp0, lp1);
          lpa[size_t(j)] = ro.a[t] ? lp1 : lp0;
          p1[size_t(j)] = std::exp(lp1);
          const double log_ratio = lpa[size_t(j)] - ro.logp_a[t];
          ratio(0, j) = float(std::exp(log_ratio));
          kl += (std::exp(log_ratio) - 1.0 - log_ratio) / double(B);
        }
        Mat dratio;
        st.update_policy_loss = clipped_surrogate(ratio, A_u, options_.clip, &dratio);
        for (Eigen::Index j = 0; j < B; ++j) {
          const size_t t = order[start + size_t(j)];
          const double p[2] = {1.0 - p1[size_t(j)], p1[size_t(j)]};
          const double dlp = double(dratio(0, j)) * double(ratio(0, j));  // dρ/dlog π = ρ
          double H = 0;
          for (double q : p) H -= q * std::log(std::max(q, 1e-12));
          for (int c = 0; c < 2; ++c) {
            const double dlogp_dlogit = (ro.a[t] == c ? 1.0 : 0.0) - p[c];
            const double dH_dlogit = -p[c] * (std::log(std::max(p[c], 1e-12)) + H);
            dlogits(c, j) = float(dlp * dlogp_dlogit - options_.entropy_coef * dH_dlogit / double(B));
          }
        }
        pi_u_.params().zero_grad();
        pi_u_.backward(dlogits);
        pi_u_adam_.step(pi_u_.params());
        st.approx_kl_update = kl;

        Mat grad;
        st.update_value_loss = 0.5 * nn::mse_loss<float>(value_u_.forward(su), R_u, &grad);
        value_u_.params().zero_grad();
        value_u_.backward(0.5f * grad);
        value_u_adam_.step(value_u_.params());
      }
      // Gain agent: Gaussian policy with a state-independent log σ.
      {
        const Mat mu = mu_g_.forward(sg);
        const double ls = log_std();
        const double sigma = std::exp(ls);
        Mat ratio(1, B);
        std::vector<double> z(static_cast<size_t>(B));
        double kl = 0;
        for (Eigen::Index j = 0; j < B; ++j) {
          const size_t t = order[start + size_t(j)];
          z[size_t(j)] = (double(ro.k[t]) - double(mu(0, j))) / sigma;
          const double lp = -0.5 * z[size_t(j)] * z[size_t(j)] - ls - kHalfLog2Pi;
          const double log_ratio = lp - ro.logp_k[t];
          ratio(0, j) = float(std::exp(log_ratio));
          kl += (std::exp(log_ratio) - 1.0 - log_ratio) / double(B);
        }
        Mat dratio;
        st.gain_policy_loss = clipped_surrogate(ratio, A_g, options_.clip, &dratio);
        Mat dmu(1, B);
        double dls = -options_.entropy_coef;  // entropy = log σ + const
        for (Eigen::Index j = 0; j < B; ++j) {
          const double dlp = double(dratio(0, j)) * double(ratio(0, j));
          dmu(0, j) = float(dlp * z[size_t(j)] / sigma);          // dlog π/dμ = (k − μ)/σ²
          dls += dlp * (z[size_t(j)] * z[size_t(j)] - 1.0);        // dlog π/dlog σ = z² − 1
        }
        mu_g_.params().zero_grad();
        mu_g_.backward(dmu);
        mu_g_adam_.step(mu_g_.params());
        log_std_.grads()[0] = float(dls);
        log_std_adam_.step(log_std_);
        log_std_.values()[0] = std::clamp(log_std_.values()[0], -5.f, 1.f);
        st.approx_kl_gain = kl;

        Mat grad;
        st.gain_value_loss = 0.5 * nn::mse_loss<float>(value_g_.forward(sg), R_g, &grad);
        value_g_.params().zero_grad();
        value_g_.backward(0.5f * grad);
        value_g_adam_.step(value_g_.params());
      }
      ++st.gradient_steps;
    }
  }
  st.gain_log_std = log_std();
  return st;
}

}  // namespace isc3
