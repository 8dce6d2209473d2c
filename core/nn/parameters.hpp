#pragma once
// Parameters of a network as two contiguous buffers (values and gradients) plus a table of named
// tensors that live in them. Everything that treats parameters as a whole (Adam, Polyak averaging
// θ' ← ρθ + (1−ρ)θ', copying weights into a target network, gradient clipping, saving) works on the flat
// buffers; layers see their tensors as Eigen::Map views. Layers keep only tensor indices, so a network
// can be copied (a target network is `auto target = online;`) without re-seating anything.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace isc3::nn {

template <typename S>
using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;  // column-major; features x batch
template <typename S>
using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// What backward() computes besides dL/dinput. InputOnly is for pushing a gradient through a
// network that is not being trained by this loss (e.g. dQ/da through the critic into the actor).
enum class ParamGrads { Accumulate, InputOnly };

struct TensorSpec {
  std::string name;   // e.g. "layer0.weight", as in the model file
  int rows = 0, cols = 0;
  Eigen::Index offset = 0;  // into values()/grads()
};

class TensorFileWriter;
class TensorFileReader;

template <typename S>
class Parameters {
 public:
  using Scalar = S;
  using Map = Eigen::Map<MatX<S>>;
  using ConstMap = Eigen::Map<const MatX<S>>;

  // Registers a rows x cols tensor (zero-filled) and returns its index. Only during construction.
  int add(std::string name, int rows, int cols);

  Map value(int i) { return Map(values_.data() + specs_[i].offset, specs_[i].rows, specs_[i].cols); }
  ConstMap value(int i) const { return ConstMap(values_.data() + specs_[i].offset, specs_[i].rows, specs_[i].cols); }
  Map grad(int i) { return Map(grads_.data() + specs_[i].offset, specs_[i].rows, specs_[i].cols); }
  ConstMap grad(int i) const { return ConstMap(grads_.data() + specs_[i].offset, specs_[i].rows, specs_[i].cols); }

  VecX<S>& values() { return values_; }
  const VecX<S>& values() const { return values_; }
  VecX<S>& grads() { return grads_; }
  const VecX<S>& grads() const { return grads_; }
  const std::vector<TensorSpec>& tensors() const { return specs_; }
  Eigen::Index size() const { return values_.size(); }
  void zero_grad() { grads_.setZero(); }

  // Same tensor names and shapes in the same order (required by copy_from / polyak / Adam state).
  bool same_layout(const Parameters& other) const;
  void copy_from(const Parameters& other);  // values only; throws on a layout mismatch

  // Writes every tensor as prefix + name; reads them back checking every name and shape.
  void save_into(TensorFileWriter& out, const std::string& prefix = {}) const;
  void load_from(const TensorFileReader& in, const std::string& prefix = {});

 private:
  std::vector<TensorSpec> specs_;
  VecX<S> values_;
  VecX<S> grads_;
};

// θ_target ← ρ θ_source + (1 − ρ) θ_target (docs/spec.md §5, ρ = 0.005). Throws on a layout mismatch.
template <typename S>
void polyak_update(Parameters<S>& target, const Parameters<S>& source, double rho);

extern template class Parameters<float>;
extern template class Parameters<double>;

}  // namespace isc3::nn
