// isc3 against the committed libtorch reference vectors (tests/data/nn/torch_reference.json). The
// vectors come from test_nn_torch (built with -DISC3_WITH_TORCH=ON), which recomputes them with libtorch.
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

}  // namespace
}  // namespace isc3::nn
