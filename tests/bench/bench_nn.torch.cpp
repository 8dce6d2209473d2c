// The libtorch side of bench_nn (the only torch translation unit of the benchmark): the same cases with
// torch::nn modules, float, one intra-op thread. Batch-first tensors as torch users write them.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

// libopenblas0-pthread keeps its own thread pool, which torch::set_num_threads does not reach.
extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace {

torch::nn::Sequential make_mlp() {
  return torch::nn::Sequential(torch::nn::Linear(6, 64), torch::nn::ReLU(), torch::nn::Linear(64, 128),
                               torch::nn::ReLU(), torch::nn::Linear(128, 128), torch::nn::ReLU(),
                               torch::nn::Linear(128, 64), torch::nn::ReLU(), torch::nn::Linear(64, 1));
}

void torch_mlp_b1_forward(benchmark::State& state) {
  auto mlp = make_mlp();
  torch::NoGradGuard no_grad;
  auto x = torch::rand({1, 6});
  for (auto _ : state) benchmark::DoNotOptimize(mlp->forward(x).data_ptr());
}

void torch_mlp_b1024_train(benchmark::State& state) {
  auto mlp = make_mlp();
  torch::optim::Adam adam(mlp->parameters(), torch::optim::AdamOptions(1e-3));
  auto x = torch::rand({1024, 6}), y = torch::rand({1024, 1});
  for (auto _ : state) {
    adam.zero_grad();
    auto loss = torch::mse_loss(mlp->forward(x), y);
    loss.backward();
    adam.step();
  }
}

// docs/spec.md §5 encoder-decoder: encoder LSTM reads T = 80 steps, the decoder starts from its state and the last
// input and feeds back its own (residual) outputs for M = 20 steps.
struct EncoderDecoder : torch::nn::Module {
  torch::nn::LSTM encoder{nullptr}, decoder{nullptr};
  torch::nn::Linear head{nullptr};
  EncoderDecoder() {
    encoder = register_module("encoder", torch::nn::LSTM(torch::nn::LSTMOptions(3, 64).num_layers(3)));
    decoder = register_module("decoder", torch::nn::LSTM(torch::nn::LSTMOptions(3, 64).num_layers(3)));
    head = register_module("head", torch::nn::Linear(64, 3));
  }
  torch::Tensor forward(const torch::Tensor& x) {  // x (T, B, 3) -> (M, B, 3)
    auto enc = encoder->forward(x);
    auto state = std::get<1>(enc);
    auto prev = x[x.size(0) - 1].unsqueeze(0);
    std::vector<torch::Tensor> outs;
    for (int m = 0; m < 20; ++m) {
      auto dec = decoder->forward(prev, state);
      state = std::get<1>(dec);
      prev = prev + head->forward(std::get<0>(dec));
      outs.push_back(prev);
    }
    return torch::cat(outs, 0);
  }
};

void torch_lstm_b1_forward(benchmark::State& state) {
  auto net = std::make_shared<EncoderDecoder>();
  torch::NoGradGuard no_grad;
  auto x = torch::rand({80, 1, 3});
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(x).data_ptr());
}

void torch_lstm_train(benchmark::State& state, int B) {
  auto net = std::make_shared<EncoderDecoder>();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  auto x = torch::rand({80, B, 3}), y = torch::rand({20, B, 3});
  torch::mse_loss(net->forward(x), y).backward();  // one untimed step, as on the isc3 side
  for (auto _ : state) {
    adam.zero_grad();
    auto loss = torch::mse_loss(net->forward(x), y);
    loss.backward();
    adam.step();
  }
}
void torch_lstm_b1_train(benchmark::State& state) { torch_lstm_train(state, 1); }
void torch_lstm_b1024_train(benchmark::State& state) { torch_lstm_train(state, 1024); }

}  // namespace

void register_torch_nn_benchmarks() {
  torch::set_num_threads(1);
  if (openblas_set_num_threads) openblas_set_num_threads(1);
  torch::manual_seed(0);
  benchmark::RegisterBenchmark("mlp_b1_forward/torch", torch_mlp_b1_forward)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("mlp_b1024_train/torch", torch_mlp_b1024_train)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1_forward/torch", torch_lstm_b1_forward)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1_train/torch", torch_lstm_b1_train)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1024_train/torch", torch_lstm_b1024_train)
      ->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime()
      ->Iterations(3);
}
