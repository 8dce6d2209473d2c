#pragma once
// Adam with bias correction, PyTorch's defaults and update order (torch.optim.Adam, 1.13):
//   g ← g + λθ (weight decay, off by default);  m ← β1 m + (1−β1) g;  v ← β2 v + (1−β2) g²
//   θ ← θ − lr · (m / (1−β1^t)) / (sqrt(v / (1−β2^t)) + ε)
// Optional clipping of the global gradient norm first (torch.nn.utils.clip_grad_norm_: scale by
// max_norm / (‖g‖ + 1e−6) when that is below 1). The optimiser holds only its moments: the network's
// Parameters are passed to every step(), so networks can be copied or moved freely.
#include "core/nn/parameters.hpp"

namespace isc3::nn {

struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  double max_grad_norm = 0.0;  // 0: no clipping
};

template <typename S>
class Adam {
 public:
  Adam(const Parameters<S>& params, AdamOptions options = {});
  // One update from params.grads() (which it may scale when clipping; it does not zero them).
  // Returns the gradient norm before clipping.
  double step(Parameters<S>& params);
  AdamOptions& options() { return options_; }
  const AdamOptions& options() const { return options_; }
  long long steps() const { return steps_; }
  const VecX<S>& first_moment() const { return m_; }
  const VecX<S>& second_moment() const { return v_; }
  // Optimiser state in a model file under prefix ("adam.m", "adam.v", "adam.step").
  void save_into(TensorFileWriter& out, const std::string& prefix = "adam.") const;
  void load_from(const TensorFileReader& in, const std::string& prefix = "adam.");

 private:
  AdamOptions options_;
  VecX<S> m_, v_;
  long long steps_ = 0;
};

// Scales grads so that their global L2 norm is at most max_norm; returns the norm before scaling.
template <typename S>
double clip_grad_norm(Parameters<S>& params, double max_norm);

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace isc3::nn
