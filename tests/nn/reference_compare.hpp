#pragma once
// Comparison of isc3's networks with reference vectors computed by libtorch (tests/data/nn/
// torch_reference.json, written by test_nn_torch). Matrices are stored in isc3's convention: column-major
// {"rows", "cols", "data"} with features as rows and the batch (time-major for sequences) as columns.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/nn/nn.hpp"
#include "core/rng.hpp"

namespace isc3::nn::reference {

using json = nlohmann::json;
using Mat = MatX<double>;

inline Mat mat_from_json(const json& j) {
  Mat m(j.at("rows").get<int>(), j.at("cols").get<int>());
  const auto& data = j.at("data");
  if (data.size() != size_t(m.size())) throw std::runtime_error("reference matrix has the wrong element count");
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = data[size_t(k)].get<double>();
  return m;
}

inline json mat_to_json(const Eigen::Ref<const Mat>& m) {
  json data = json::array();
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) data.push_back(m(i, j));
  return json{{"rows", m.rows()}, {"cols", m.cols()}, {"data", data}};
}

// Element-wise |a − b| ≤ tol · max(|b|, 1e-6 · max|b|): relative, with a floor for entries near zero.
inline void expect_close(const Eigen::Ref<const Mat>& actual, const json& expected_json, const std::string& what,
                         double tol = 1e-5) {
  const Mat expected = mat_from_json(expected_json);
  ASSERT_EQ(actual.rows(), expected.rows()) << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << what;
  const double floor = 1e-6 * expected.cwiseAbs().maxCoeff();
  double worst = 0;
  for (Eigen::Index k = 0; k < expected.size(); ++k) {
    const double scale = std::max(std::abs(expected.data()[k]), floor);
    worst = std::max(worst, std::abs(actual.data()[k] - expected.data()[k]) / std::max(scale, 1e-300));
  }
  EXPECT_LT(worst, tol) << what << ": worst relative difference " << worst;
}

inline void set_params(Parameters<double>& p, const json& tensors) {
  for (size_t i = 0; i < p.tensors().size(); ++i) {
    const Mat m = mat_from_json(tensors.at(p.tensors()[i].name));
    ASSERT_EQ(m.rows(), p.tensors()[i].rows) << p.tensors()[i].name;
    ASSERT_EQ(m.cols(), p.tensors()[i].cols) << p.tensors()[i].name;
    p.value(int(i)) = m;
  }
}

inline void expect_grads(const Parameters<double>& p, const json& grads, const std::string& what) {
  for (size_t i = 0; i < p.tensors().size(); ++i)
    expect_close(p.grad(int(i)), grads.at(p.tensors()[i].name), what + " d" + p.tensors()[i].name);
}

// MLP: y = mlp(x), loss = Σ R ⊙ y; compares y, dL/dθ, dL/dx.
inline void compare_mlp(const json& ref) {
  Rng rng(0);
  Mlp<double> mlp(ref.at("sizes").get<std::vector<int>>(), activation_from_name(ref.at("hidden").get<std::string>()),
                  activation_from_name(ref.at("output").get<std::string>()), rng);
  set_params(mlp.params(), ref.at("params"));
  const Mat x = mat_from_json(ref.at("x"));
  expect_close(mlp.forward(x), ref.at("y"), "mlp y");
  mlp.params().zero_grad();
  const Mat dx = mlp.backward(mat_from_json(ref.at("R")));
  expect_grads(mlp.params(), ref.at("grads"), "mlp");
  expect_close(dx, ref.at("dx"), "mlp dx");
}

// LSTM: (y, h_T, c_T) = lstm(x, h_0, c_0), loss = Σ R ⊙ y + Σ Rh ⊙ h_T + Σ Rc ⊙ c_T.
inline void compare_lstm(const json& ref) {
  Rng rng(0);
  Lstm<double> lstm(ref.at("input").get<int>(), ref.at("hidden").get<int>(), ref.at("layers").get<int>(), rng);
  set_params(lstm.params(), ref.at("params"));
  const int B = ref.at("batch").get<int>();
  LstmState<double> init{mat_from_json(ref.at("h0")), mat_from_json(ref.at("c0"))};
  const Mat x = mat_from_json(ref.at("x"));
  expect_close(lstm.forward(x, B, &init), ref.at("y"), "lstm y");
  const LstmState<double> fin = lstm.final_state();
  expect_close(fin.h, ref.at("hT"), "lstm h_T");
  expect_close(fin.c, ref.at("cT"), "lstm c_T");
  LstmState<double> dfinal{mat_from_json(ref.at("Rh")), mat_from_json(ref.at("Rc"))};
  lstm.params().zero_grad();
  const Mat dx = lstm.backward(mat_from_json(ref.at("R")), &dfinal);
  expect_grads(lstm.params(), ref.at("grads"), "lstm");
  expect_close(dx, ref.at("dx"), "lstm dx");
  expect_close(lstm.init_grad().h, ref.at("dh0"), "lstm dh0");
  expect_close(lstm.init_grad().c, ref.at("dc0"), "lstm dc0");
}

}  // namespace isc3::nn::reference
