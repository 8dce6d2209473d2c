#include "core/nn/loss.hpp"

#include "core/error.hpp"

namespace isc3::nn {

namespace {
template <typename S>
void check_shapes(const char* what, const MatX<S>& a, const MatX<S>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.size() == 0)
    throw Error(std::string("nn: ") + what + ": prediction is " + std::to_string(a.rows()) + "x" +
                std::to_string(a.cols()) + ", target is " + std::to_string(b.rows()) + "x" + std::to_string(b.cols()));
}
}  // namespace

template <typename S>
S mse_loss(const MatX<S>& prediction, const MatX<S>& target, MatX<S>* grad) {
  check_shapes("mse_loss", prediction, target);
  const S n = S(prediction.size());
  if (grad) *grad = (S(2) / n) * (prediction - target);
  return (prediction - target).squaredNorm() / n;
}

template <typename S>
S huber_loss(const MatX<S>& prediction, const MatX<S>& target, S delta, MatX<S>* grad) {
  check_shapes("huber_loss", prediction, target);
  if (!(delta > S(0))) throw Error("nn: huber_loss: delta must be > 0");
  const S n = S(prediction.size());
  const auto d = (prediction - target).array();
  const auto a = d.abs();
  const S total = (a <= delta).select(S(0.5) * d.square(), delta * (a - S(0.5) * delta)).sum();
  if (grad) *grad = (d.max(-delta).min(delta) / n).matrix();
  return total / n;
}

template <typename S>
S weighted_huber_loss(const MatX<S>& prediction, const MatX<S>& target, const MatX<S>& weight, S delta,
                      MatX<S>* grad) {
  check_shapes("weighted_huber_loss", prediction, target);
  check_shapes("weighted_huber_loss (weights)", prediction, weight);
  if (!(delta > S(0))) throw Error("nn: weighted_huber_loss: delta must be > 0");
  const S n = S(prediction.size());
  const auto d = (prediction - target).array();
  const auto a = d.abs();
  const S total =
      (weight.array() * (a <= delta).select(S(0.5) * d.square(), delta * (a - S(0.5) * delta))).sum();
  if (grad) *grad = (weight.array() * d.max(-delta).min(delta) / n).matrix();
  return total / n;
}

template float mse_loss<float>(const MatX<float>&, const MatX<float>&, MatX<float>*);
template double mse_loss<double>(const MatX<double>&, const MatX<double>&, MatX<double>*);
template float huber_loss<float>(const MatX<float>&, const MatX<float>&, float, MatX<float>*);
template double huber_loss<double>(const MatX<double>&, const MatX<double>&, double, MatX<double>*);
template float weighted_huber_loss<float>(const MatX<float>&, const MatX<float>&, const MatX<float>&, float,
                                          MatX<float>*);
template double weighted_huber_loss<double>(const MatX<double>&, const MatX<double>&, const MatX<double>&, double,
                                            MatX<double>*);

}  // namespace isc3::nn
