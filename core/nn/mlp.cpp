#include "core/nn/mlp.hpp"

#include <type_traits>

#include "core/error.hpp"
#include "core/nn/gemm.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3::nn {

template <typename S>
Mlp<S>::Mlp(std::vector<int> sizes, Activation hidden, Activation output, Rng& rng)
    : sizes_(std::move(sizes)), hidden_(hidden), output_(output) {
  if (sizes_.size() < 2) throw Error("nn: an MLP needs at least an input and an output size");
  for (size_t l = 0; l + 1 < sizes_.size(); ++l)
    layers_.emplace_back(params_, "layer" + std::to_string(l), sizes_[l], sizes_[l + 1], rng);
  acts_.resize(sizes_.size());
  deltas_.resize(sizes_.size());
  infer_ = make_buffers();
}

template <typename S>
typename Mlp<S>::Buffers Mlp<S>::make_buffers() const {
  Buffers b(sizes_.size());
  for (size_t l = 0; l < sizes_.size(); ++l) b[l].setZero(sizes_[l]);
  return b;
}

template <typename S>
std::string Mlp<S>::description() const {
  std::string s = "mlp ";
  for (size_t l = 0; l < sizes_.size(); ++l) {
    if (l) s += '-';
    s += std::to_string(sizes_[l]);
  }
  s += " ";
  s += activation_name(hidden_);
  s += " ";
  s += activation_name(output_);
  return s;
}

template <typename S>
const typename Mlp<S>::Mat& Mlp<S>::forward(const Eigen::Ref<const Mat>& x) {
  if (x.rows() != in_size())
    throw Error("nn: " + description() + ": forward input has " + std::to_string(x.rows()) + " rows, expected " +
                std::to_string(in_size()));
  const Eigen::Index batch = x.cols();
  acts_[0] = x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    acts_[l + 1].resize(layers_[l].out(), batch);
    layers_[l].forward(params_, acts_[l], acts_[l + 1]);
    activate<S>(l + 1 == layers_.size() ? output_ : hidden_, acts_[l + 1]);
  }
  return acts_.back();
}

template <typename S>
const typename Mlp<S>::Mat& Mlp<S>::backward(const Eigen::Ref<const Mat>& dy, ParamGrads mode) {
  if (dy.rows() != out_size() || dy.cols() != acts_.back().cols())
    throw Error("nn: " + description() + ": backward gradient is " + std::to_string(dy.rows()) + "x" +
                std::to_string(dy.cols()) + ", the last forward output was " + std::to_string(out_size()) + "x" +
                std::to_string(acts_.back().cols()));
  const size_t L = layers_.size();
  deltas_[L] = dy;
  activation_backward<S>(output_, acts_[L], deltas_[L]);
  for (size_t l = L; l-- > 0;) {
    if (mode == ParamGrads::Accumulate) layers_[l].backward_params(params_, acts_[l], deltas_[l + 1]);
    deltas_[l].resize(layers_[l].in(), dy.cols());
    layers_[l].backward_input(params_, deltas_[l + 1], deltas_[l]);
    if (l > 0) activation_backward<S>(hidden_, acts_[l], deltas_[l]);
  }
  return deltas_[0];
}

template <typename S>
const typename Mlp<S>::Vec& Mlp<S>::infer(const Eigen::Ref<const Vec>& x) {
  return static_cast<const Mlp<S>&>(*this).infer(x, infer_);
}

template <typename S>
const typename Mlp<S>::Vec& Mlp<S>::infer(const Eigen::Ref<const Vec>& x, Buffers& buffers) const {
  if (x.size() != in_size())
    throw Error("nn: " + description() + ": infer input has " + std::to_string(x.size()) + " values, expected " +
                std::to_string(in_size()));
  if (buffers.size() != sizes_.size()) throw Error("nn: " + description() + ": infer buffers do not fit (make_buffers())");
  const size_t L = layers_.size();
  for (size_t l = 0; l < L; ++l) {
    const auto& layer = layers_[l];
    Vec& y = buffers[l + 1];
    const Activation act = l + 1 == L ? output_ : hidden_;
    if constexpr (std::is_same_v<S, float>) {
      const float* in = l == 0 ? x.data() : buffers[l].data();
      if ((act == Activation::Relu || act == Activation::Identity) &&
          detail::dense_batch1(layer.out(), layer.in(), params_.value(layer.weight_index()).data(), in,
                               params_.value(layer.bias_index()).data(), y.data(), act == Activation::Relu))
        continue;
    }
    if (l == 0)
      detail::gemm<S>(false, params_.value(layer.weight_index()), false, x, false, y);
    else
      detail::gemm<S>(false, params_.value(layer.weight_index()), false, buffers[l], false, y);
    y += params_.value(layer.bias_index()).col(0);
    activate<S>(act, y);
  }
  return buffers.back();
}

template <typename S>
void Mlp<S>::save(const std::string& path) const {
  TensorFileWriter out(description());
  params_.save_into(out);
  out.write(path);
}

template <typename S>
void Mlp<S>::load(const std::string& path) {
  TensorFileReader in(path);
  params_.load_from(in);
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace isc3::nn
