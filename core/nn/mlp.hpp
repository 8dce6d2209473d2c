#pragma once
// Multilayer perceptron from a size list, e.g. {6, 64, 128, 128, 64, 1} (docs/spec.md §5), with one activation
// for the hidden layers and one for the output. Column-major batches: x is (in x B), y is (out x B).
//
//   Mlp<float> net({6, 64, 128, 128, 64, 1}, Activation::Relu, Activation::Identity, rng);
//   const auto& y = net.forward(x);          // training path, remembers activations
//   net.params().zero_grad();
//   const auto& dx = net.backward(dL_dy);    // adds dL/dθ into params().grads(), returns dL/dx
//   adam.step(net.params());
//   const auto& y1 = net.infer(x1);          // one sample, allocates nothing
#include <string>
#include <vector>

#include "core/nn/layers.hpp"

namespace isc3::nn {

template <typename S>
class Mlp {
 public:
  using Scalar = S;
  using Mat = MatX<S>;
  using Vec = VecX<S>;

  Mlp(std::vector<int> sizes, Activation hidden, Activation output, Rng& rng);

  // Training path: returns the output (out x B), valid until the next forward(); keeps what backward needs.
  const Mat& forward(const Eigen::Ref<const Mat>& x);
  // dy = dL/dy (out x B) for the batch of the last forward(). Adds dL/dθ into params().grads() (unless
  // InputOnly) and returns dL/dx (in x B), valid until the next call.
  const Mat& backward(const Eigen::Ref<const Mat>& dy, ParamGrads mode = ParamGrads::Accumulate);
  // Inference for one sample: no allocation, no cache; the result is valid until the next infer().
  const Vec& infer(const Eigen::Ref<const Vec>& x);
  // The same on read-only weights with the caller's activations (make_buffers()), so that one set of
  // weights serves many users (every env of a vector env); the result lives in `buffers`.
  using Buffers = std::vector<Vec>;
  Buffers make_buffers() const;
  const Vec& infer(const Eigen::Ref<const Vec>& x, Buffers& buffers) const;

  Parameters<S>& params() { return params_; }
  const Parameters<S>& params() const { return params_; }
  const std::vector<int>& sizes() const { return sizes_; }
  int in_size() const { return sizes_.front(); }
  int out_size() const { return sizes_.back(); }
  const Dense<S>& layer(int i) const { return layers_[size_t(i)]; }
  int num_layers() const { return int(layers_.size()); }
  // "mlp 6-64-128-128-64-1 relu identity": written into model files.
  std::string description() const;

  void save(const std::string& path) const;
  void load(const std::string& path);  // throws isc3::Error naming the file, the tensor and the shapes

 private:
  std::vector<int> sizes_;
  Activation hidden_, output_;
  Parameters<S> params_;
  std::vector<Dense<S>> layers_;
  std::vector<Mat> acts_;    // acts_[0]: input, acts_[l + 1]: output of layer l after its activation
  std::vector<Mat> deltas_;  // deltas_[l]: dL/d acts_[l]
  std::vector<Vec> infer_;   // preallocated single-sample activations
};

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace isc3::nn
