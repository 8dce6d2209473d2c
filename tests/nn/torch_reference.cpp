// test_nn_torch: computes forward outputs and gradients of an MLP and a 3-layer LSTM with libtorch
// (double precision, torch's own initialisation), checks isc3 against them (1e-5 relative), and with
// ISC3_NN_WRITE_REFERENCE=1 writes them to tests/data/nn/torch_reference.json for test_nn in CI.
// The only torch translation unit of the tests.
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>

#include "reference_compare.hpp"

namespace isc3::nn {
namespace {

using reference::json;

// A torch tensor whose memory order is isc3's column-major layout with `rows` = its last dimension.
json raw_to_json(const torch::Tensor& t) {
  const auto c = t.contiguous().to(torch::kFloat64);
  const int64_t rows = c.dim() == 0 ? 1 : c.size(-1);
  const int64_t cols = c.numel() / rows;
  const double* p = c.data_ptr<double>();
  return json{{"rows", rows}, {"cols", cols}, {"data", std::vector<double>(p, p + c.numel())}};
}
// A torch weight [out, in] (or bias [out]) as an isc3 (out x in) matrix.
json param_to_json(const torch::Tensor& t) { return raw_to_json(t.dim() == 2 ? t.t() : t); }

json mlp_case(const std::vector<int>& sizes, const std::string& hidden, int batch, uint64_t seed) {
  torch::manual_seed(seed);
  std::vector<torch::nn::Linear> layers;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    layers.emplace_back(sizes[l], sizes[l + 1]);
    layers.back()->to(torch::kFloat64);
  }
  auto x = torch::randn({batch, sizes.front()}, torch::kFloat64).requires_grad_(true);
  auto R = torch::randn({batch, sizes.back()}, torch::kFloat64);
  torch::Tensor h = x;
  for (size_t l = 0; l < layers.size(); ++l) {
    h = layers[l]->forward(h);
    if (l + 1 < layers.size()) h = hidden == "relu" ? torch::relu(h) : torch::tanh(h);
  }
  (R * h).sum().backward();
  json c{{"sizes", sizes}, {"hidden", hidden}, {"output", "identity"}, {"x", raw_to_json(x)}, {"R", raw_to_json(R)},
         {"y", raw_to_json(h.detach())}, {"dx", raw_to_json(x.grad())}};
  for (size_t l = 0; l < layers.size(); ++l) {
    const std::string n = "layer" + std::to_string(l);
    c["params"][n + ".weight"] = param_to_json(layers[l]->weight.detach());
    c["params"][n + ".bias"] = param_to_json(layers[l]->bias.detach());
    c["grads"][n + ".weight"] = param_to_json(layers[l]->weight.grad());
    c["grads"][n + ".bias"] = param_to_json(layers[l]->bias.grad());
  }
  return c;
}

json lstm_case(int input, int hidden, int layers, int T, int B, uint64_t seed) {
  torch::manual_seed(seed);
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(input, hidden).num_layers(layers));
  lstm->to(torch::kFloat64);
  auto x = torch::randn({T, B, input}, torch::kFloat64).requires_grad_(true);
  auto h0 = (0.5 * torch::randn({layers, B, hidden}, torch::kFloat64)).requires_grad_(true);
  auto c0 = (0.5 * torch::randn({layers, B, hidden}, torch::kFloat64)).requires_grad_(true);
  auto R = torch::randn({T, B, hidden}, torch::kFloat64);
  auto Rh = torch::randn({layers, B, hidden}, torch::kFloat64);
  auto Rc = torch::randn({layers, B, hidden}, torch::kFloat64);
  auto out = lstm->forward(x, std::make_tuple(h0, c0));
  auto y = std::get<0>(out);
  auto hT = std::get<0>(std::get<1>(out)), cT = std::get<1>(std::get<1>(out));
  ((R * y).sum() + (Rh * hT).sum() + (Rc * cT).sum()).backward();
  json c{{"input", input}, {"hidden", hidden}, {"layers", layers}, {"batch", B}, {"steps", T},
         {"x", raw_to_json(x)}, {"h0", raw_to_json(h0)}, {"c0", raw_to_json(c0)},
         {"R", raw_to_json(R)}, {"Rh", raw_to_json(Rh)}, {"Rc", raw_to_json(Rc)},
         {"y", raw_to_json(y.detach())}, {"hT", raw_to_json(hT.detach())}, {"cT", raw_to_json(cT.detach())},
         {"dx", raw_to_json(x.grad())}, {"dh0", raw_to_json(h0.grad())}, {"dc0", raw_to_json(c0.grad())}};
  for (const auto& kv : lstm->named_parameters()) {
    c["params"]["lstm." + kv.key()] = param_to_json(kv.value().detach());
    c["grads"]["lstm." + kv.key()] = param_to_json(kv.value().grad());
  }
  return c;
}

json make_reference() {
  torch::set_num_threads(1);
  json ref;
  ref["generator"] = std::string("libtorch ") + TORCH_VERSION + ", double precision, tests/nn/torch_reference.cpp";
  ref["mlp"] = json::array({mlp_case({6, 16, 16, 1}, "relu", 5, 1), mlp_case({3, 8, 2}, "tanh", 4, 2)});
  ref["lstm"] = lstm_case(3, 8, 3, 6, 2, 3);
  return ref;
}

TEST(NnTorch, MlpAndLstmMatchLibtorch) {
  const json ref = make_reference();
  for (const auto& c : ref.at("mlp")) reference::compare_mlp(c);
  reference::compare_lstm(ref.at("lstm"));
  if (const char* w = std::getenv("ISC3_NN_WRITE_REFERENCE"); w && std::string(w) == "1") {
    const std::string path = std::string(ISC3_TEST_DATA_DIR) + "/nn/torch_reference.json";
    std::ofstream(path) << ref.dump() << "\n";
    std::printf("wrote %s\n", path.c_str());
  }
}

}  // namespace
}  // namespace isc3::nn
