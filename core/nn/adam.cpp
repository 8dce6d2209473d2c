#include "core/nn/adam.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"

namespace isc3::nn {

template <typename S>
double clip_grad_norm(Parameters<S>& params, double max_norm) {
  const double norm = double(params.grads().template cast<double>().norm());
  if (max_norm > 0.0) {
    const double coef = max_norm / (norm + 1e-6);
    if (coef < 1.0) params.grads() *= S(coef);
  }
  return norm;
}

template <typename S>
Adam<S>::Adam(const Parameters<S>& params, AdamOptions options) : options_(options) {
  if (!(options.lr > 0) || !(options.beta1 >= 0 && options.beta1 < 1) || !(options.beta2 >= 0 && options.beta2 < 1) ||
      !(options.eps > 0) || options.weight_decay < 0 || options.max_grad_norm < 0)
    throw Error("nn: Adam options out of range (lr > 0, 0 <= beta < 1, eps > 0, weight_decay >= 0, max_grad_norm >= 0)");
  m_.setZero(params.size());
  v_.setZero(params.size());
}

template <typename S>
double Adam<S>::step(Parameters<S>& params) {
  if (params.size() != m_.size())
    throw Error("nn: Adam was made for " + std::to_string(m_.size()) + " parameters, got " +
                std::to_string(params.size()));
  const double norm = clip_grad_norm(params, options_.max_grad_norm);
  ++steps_;
  const S b1 = S(options_.beta1), b2 = S(options_.beta2);
  const double bc1 = 1.0 - std::pow(options_.beta1, double(steps_));
  const double bc2 = 1.0 - std::pow(options_.beta2, double(steps_));
  const S step_size = S(options_.lr / bc1);
  const S inv_sqrt_bc2 = S(1.0 / std::sqrt(bc2));
  const S eps = S(options_.eps);
  auto g = params.grads().array();
  auto theta = params.values().array();
  if (options_.weight_decay > 0) g += S(options_.weight_decay) * theta;
  m_.array() = b1 * m_.array() + (S(1) - b1) * g;
  v_.array() = b2 * v_.array() + (S(1) - b2) * g.square();
  theta -= step_size * m_.array() / (v_.array().sqrt() * inv_sqrt_bc2 + eps);
  return norm;
}

template <typename S>
void Adam<S>::save_into(TensorFileWriter& out, const std::string& prefix) const {
  out.add(prefix + "m", m_.data(), int(m_.size()), 1);
  out.add(prefix + "v", v_.data(), int(v_.size()), 1);
  const double t = double(steps_);
  out.add(prefix + "step", &t, 1, 1);
}

template <typename S>
void Adam<S>::load_from(const TensorFileReader& in, const std::string& prefix) {
  VecX<S> m(m_.size()), v(v_.size());
  double t = 0;
  in.read(prefix + "m", int(m_.size()), 1, m.data());
  in.read(prefix + "v", int(v_.size()), 1, v.data());
  in.read(prefix + "step", 1, 1, &t);
  if (!(t >= 0) || t > 9e15) throw Error(in.origin() + ": tensor '" + prefix + "step' is out of range");
  m_ = std::move(m);
  v_ = std::move(v);
  steps_ = static_cast<long long>(t);
}

template class Adam<float>;
template class Adam<double>;
template double clip_grad_norm<float>(Parameters<float>&, double);
template double clip_grad_norm<double>(Parameters<double>&, double);

}  // namespace isc3::nn
