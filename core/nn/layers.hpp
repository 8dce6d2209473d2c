#pragma once
// Building blocks: element-wise activations and the dense (affine) layer. Shapes are column-major with
// the batch as columns: an input batch is (in x B), a layer output (out x B).
#include <string_view>

#include "core/nn/parameters.hpp"

namespace isc3 {
class Rng;
}

namespace isc3::nn {

enum class Activation { Identity, Relu, Tanh, Sigmoid };
std::string_view activation_name(Activation a);
Activation activation_from_name(std::string_view name);  // throws on an unknown name

// y ← f(y), in place.
template <typename S>
void activate(Activation a, Eigen::Ref<MatX<S>> y);
// dy ← dy ⊙ f'(x), written with the activation's output y = f(x) (all four have that form).
template <typename S>
void activation_backward(Activation a, const Eigen::Ref<const MatX<S>>& y, Eigen::Ref<MatX<S>> dy);

// y = W x + b with W (out x in) and b (out x 1) in a Parameters buffer. Initialised like PyTorch's
// nn.Linear: W and b uniform in ±1/sqrt(in). The layer holds only tensor indices: the owning network
// passes its Parameters in.
template <typename S>
class Dense {
 public:
  Dense() = default;
  Dense(Parameters<S>& params, const std::string& name, int in, int out, Rng& rng);

  int in() const { return in_; }
  int out() const { return out_; }
  int weight_index() const { return weight_; }
  int bias_index() const { return bias_; }

  // y (out x B) = W x + b for x (in x B). y must not alias x.
  void forward(const Parameters<S>& p, const Eigen::Ref<const MatX<S>>& x, Eigen::Ref<MatX<S>> y) const;
  // dW += dy xᵀ, db += Σ_batch dy.
  void backward_params(Parameters<S>& p, const Eigen::Ref<const MatX<S>>& x,
                       const Eigen::Ref<const MatX<S>>& dy) const;
  // dx = Wᵀ dy (assigned, not added).
  void backward_input(const Parameters<S>& p, const Eigen::Ref<const MatX<S>>& dy, Eigen::Ref<MatX<S>> dx) const;

 private:
  int in_ = 0, out_ = 0, weight_ = -1, bias_ = -1;
};

extern template class Dense<float>;
extern template class Dense<double>;

}  // namespace isc3::nn
