// isc3 against the committed libtorch reference vectors (tests/data/nn/torch_reference.json). The
// vectors come from test_nn_torch (built with -DISC3_WITH_TORCH=ON), which recomputes them with libtorch.
#include <gtest/gtest-spi.h>

#include <fstream>

#include "reference_compare.hpp"

namespace isc3::nn {
namespace {

reference::json load_reference() {
  const std::string path = std::string(ISC3_TEST_DATA_DIR) + "/nn/torch_reference.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return reference::json::parse(in);
}

TEST(NnTorchReference, MlpMatchesCommittedTorchVectors) {
  const auto ref = load_reference();
  for (const auto& c : ref.at("mlp")) reference::compare_mlp(c);
}

TEST(NnTorchReference, LstmMatchesCommittedTorchVectors) {
  const auto ref = load_reference();
  reference::compare_lstm(ref.at("lstm"));
}

// The comparison is sharp: one gradient entry off by 1e-4 relative is reported.
TEST(NnTorchReference, ComparisonDetectsASmallDeviation) {
  static reference::json ref;
  ref = load_reference();
  auto& entry = ref["lstm"]["grads"]["lstm.weight_hh_l1"]["data"][5];
  entry = entry.get<double>() * (1 + 1e-4);
  EXPECT_NONFATAL_FAILURE(reference::compare_lstm(ref.at("lstm")), "worst relative difference");
}

}  // namespace
}  // namespace isc3::nn
