#include "core/nn/parameters.hpp"

#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"

namespace isc3::nn {

template <typename S>
int Parameters<S>::add(std::string name, int rows, int cols) {
  for (const auto& s : specs_)
    if (s.name == name) throw Error("nn: parameter '" + name + "' registered twice");
  const Eigen::Index offset = values_.size();
  specs_.push_back(TensorSpec{std::move(name), rows, cols, offset});
  const Eigen::Index n = offset + Eigen::Index(rows) * cols;
  values_.conservativeResize(n);
  grads_.conservativeResize(n);
  values_.tail(Eigen::Index(rows) * cols).setZero();
  grads_.tail(Eigen::Index(rows) * cols).setZero();
  return int(specs_.size()) - 1;
}

template <typename S>
bool Parameters<S>::same_layout(const Parameters& other) const {
  if (specs_.size() != other.specs_.size()) return false;
  for (size_t i = 0; i < specs_.size(); ++i) {
    const auto &a = specs_[i], &b = other.specs_[i];
    if (a.name != b.name || a.rows != b.rows || a.cols != b.cols) return false;
  }
  return true;
}

template <typename S>
void Parameters<S>::copy_from(const Parameters& other) {
  if (!same_layout(other)) throw Error("nn: copy_from between networks of different layouts");
  values_ = other.values_;
}

template <typename S>
void Parameters<S>::save_into(TensorFileWriter& out, const std::string& prefix) const {
  for (size_t i = 0; i < specs_.size(); ++i)
    out.add(prefix + specs_[i].name, values_.data() + specs_[i].offset, specs_[i].rows, specs_[i].cols);
}

template <typename S>
void Parameters<S>::load_from(const TensorFileReader& in, const std::string& prefix) {
  // Read into a copy first so that a failure leaves the network untouched.
  VecX<S> loaded = values_;
  for (const auto& s : specs_) in.read(prefix + s.name, s.rows, s.cols, loaded.data() + s.offset);
  values_ = std::move(loaded);
}

template <typename S>
void polyak_update(Parameters<S>& target, const Parameters<S>& source, double rho) {
  if (!target.same_layout(source)) throw Error("nn: polyak_update between networks of different layouts");
  const S r = static_cast<S>(rho);
  target.values() = r * source.values() + (S(1) - r) * target.values();
}

template class Parameters<float>;
template class Parameters<double>;
template void polyak_update<float>(Parameters<float>&, const Parameters<float>&, double);
template void polyak_update<double>(Parameters<double>&, const Parameters<double>&, double);

}  // namespace isc3::nn
