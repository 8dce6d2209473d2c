#pragma once
// Finite-difference gradient checking for the nn tests (double precision, central differences).
#include <algorithm>
#include <cmath>
#include <functional>

#include "core/nn/parameters.hpp"
#include "core/rng.hpp"

namespace isc3::nn::testing {

inline MatX<double> random_matrix(int rows, int cols, Rng& rng, double scale = 1.0) {
  MatX<double> m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = scale * rng.uniform(-1.0, 1.0);
  return m;
}

// ‖a − n‖ / max(‖a‖, ‖n‖): one number for a whole gradient, robust to entries near zero.
inline double relative_error(const Eigen::Ref<const VecX<double>>& analytic, const Eigen::Ref<const VecX<double>>& numeric) {
  const double scale = std::max({analytic.norm(), numeric.norm(), 1e-300});
  return (analytic - numeric).norm() / scale;
}

// Numeric gradient of loss() with respect to every entry of `values` (perturbed in place and restored).
inline VecX<double> numeric_gradient(Eigen::Ref<VecX<double>> values, const std::function<double()>& loss,
                                     double eps = 1e-6) {
  VecX<double> g(values.size());
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    const double saved = values[k];
    values[k] = saved + eps;
    const double up = loss();
    values[k] = saved - eps;
    const double down = loss();
    values[k] = saved;
    g[k] = (up - down) / (2 * eps);
  }
  return g;
}

inline Eigen::Map<VecX<double>> flat(MatX<double>& m) { return Eigen::Map<VecX<double>>(m.data(), m.size()); }

}  // namespace isc3::nn::testing
