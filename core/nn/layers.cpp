#include "core/nn/layers.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/nn/gemm.hpp"
#include "core/rng.hpp"

namespace isc3::nn {

std::string_view activation_name(Activation a) {
  switch (a) {
    case Activation::Identity: return "identity";
    case Activation::Relu: return "relu";
    case Activation::Tanh: return "tanh";
    case Activation::Sigmoid: return "sigmoid";
  }
  return "?";
}

Activation activation_from_name(std::string_view name) {
  for (Activation a : {Activation::Identity, Activation::Relu, Activation::Tanh, Activation::Sigmoid})
    if (activation_name(a) == name) return a;
  throw Error("nn: unknown activation '" + std::string(name) + "' (identity, relu, tanh, sigmoid)");
}

// ReLU as plain column loops: Eigen's select() over Ref blocks was not vectorised (6 ns per element).
template <typename S>
void relu_forward(Eigen::Ref<MatX<S>> y) {
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    S* c = y.data() + j * y.outerStride();
    for (Eigen::Index i = 0; i < y.rows(); ++i) c[i] = c[i] > S(0) ? c[i] : S(0);
  }
}

template <typename S>
void relu_backward(const Eigen::Ref<const MatX<S>>& y, Eigen::Ref<MatX<S>> dy) {
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    const S* yc = y.data() + j * y.outerStride();
    S* dc = dy.data() + j * dy.outerStride();
    for (Eigen::Index i = 0; i < y.rows(); ++i) dc[i] = yc[i] > S(0) ? dc[i] : S(0);
  }
}

template <typename S>
void activate(Activation a, Eigen::Ref<MatX<S>> y) {
  switch (a) {
    case Activation::Identity: return;
    case Activation::Relu: relu_forward<S>(y); return;
    case Activation::Tanh: y = y.array().tanh().matrix(); return;
    case Activation::Sigmoid: y = y.array().logistic().matrix(); return;
  }
}

template <typename S>
void activation_backward(Activation a, const Eigen::Ref<const MatX<S>>& y, Eigen::Ref<MatX<S>> dy) {
  switch (a) {
    case Activation::Identity: return;
    case Activation::Relu: relu_backward<S>(y, dy); return;
    case Activation::Tanh: dy.array() *= S(1) - y.array().square(); return;
    case Activation::Sigmoid: dy.array() *= y.array() * (S(1) - y.array()); return;
  }
}

template <typename S>
Dense<S>::Dense(Parameters<S>& params, const std::string& name, int in, int out, Rng& rng) : in_(in), out_(out) {
  if (in <= 0 || out <= 0)
    throw Error("nn: dense layer '" + name + "' needs positive sizes, got " + std::to_string(in) + " -> " +
                std::to_string(out));
  weight_ = params.add(name + ".weight", out, in);
  bias_ = params.add(name + ".bias", out, 1);
  const double bound = 1.0 / std::sqrt(double(in));
  auto w = params.value(weight_);
  for (Eigen::Index k = 0; k < w.size(); ++k) w.data()[k] = S(rng.uniform(-bound, bound));
  auto b = params.value(bias_);
  for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = S(rng.uniform(-bound, bound));
}

template <typename S>
void Dense<S>::forward(const Parameters<S>& p, const Eigen::Ref<const MatX<S>>& x, Eigen::Ref<MatX<S>> y) const {
  detail::gemm<S>(false, p.value(weight_), false, x, false, y);
  y.colwise() += p.value(bias_).col(0);
}

template <typename S>
void Dense<S>::backward_params(Parameters<S>& p, const Eigen::Ref<const MatX<S>>& x,
                               const Eigen::Ref<const MatX<S>>& dy) const {
  detail::gemm<S>(true, dy, false, x, true, p.grad(weight_));
  detail::add_row_sums<S>(dy, p.grad(bias_));
}

template <typename S>
void Dense<S>::backward_input(const Parameters<S>& p, const Eigen::Ref<const MatX<S>>& dy,
                              Eigen::Ref<MatX<S>> dx) const {
  detail::gemm<S>(false, p.value(weight_), true, dy, false, dx);
}

template void activate<float>(Activation, Eigen::Ref<MatX<float>>);
template void activate<double>(Activation, Eigen::Ref<MatX<double>>);
template void activation_backward<float>(Activation, const Eigen::Ref<const MatX<float>>&, Eigen::Ref<MatX<float>>);
template void activation_backward<double>(Activation, const Eigen::Ref<const MatX<double>>&, Eigen::Ref<MatX<double>>);
template class Dense<float>;
template class Dense<double>;

}  // namespace isc3::nn
