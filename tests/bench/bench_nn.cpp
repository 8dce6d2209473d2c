// Benchmarks of the nn module at the paper's sizes (docs/spec.md §5), float, one thread:
//   mlp_b1_forward        MLP 6-64-128-128-64-1 (ReLU), one sample, inference
//   mlp_b1024_train       the same, batch 1024: forward + MSE + backward + Adam
//   lstm_b1_forward       LSTM encoder-decoder 3 -> 3x64, encode T = 80, decode M = 20, batch 1, inference
//   lstm_b1_train         the same, batch 1: forward + MSE + backward + Adam
//   lstm_b1024_train      the same, batch 1024: forward + MSE + backward + Adam
// Built with -DISC3_WITH_TORCH=ON, each case also runs in libtorch (torch::set_num_threads(1)) and a
// table of ratios (torch time / isc3 time) is printed at the end.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

#include "core/nn/nn.hpp"
#include "core/rng.hpp"

#ifdef ISC3_BENCH_WITH_TORCH
void register_torch_nn_benchmarks();  // bench_nn.torch.cpp
#endif

namespace {

using namespace isc3;
using namespace isc3::nn;
using Mat = MatX<float>;
using Vec = VecX<float>;

Mat random_matrix(int rows, int cols, Rng& rng) {
  Mat m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = float(rng.uniform(-1, 1));
  return m;
}

void mlp_b1_forward(benchmark::State& state) {
  Rng rng(1);
  Mlp<float> mlp({6, 64, 128, 128, 64, 1}, Activation::Relu, Activation::Identity, rng);
  Vec x = random_matrix(6, 1, rng).col(0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(mlp.infer(x).data());
    x[0] += 1e-6f;
  }
}

void mlp_b1024_train(benchmark::State& state) {
  Rng rng(2);
  Mlp<float> mlp({6, 64, 128, 128, 64, 1}, Activation::Relu, Activation::Identity, rng);
  Adam<float> adam(mlp.params());
  const Mat x = random_matrix(6, 1024, rng), y = random_matrix(1, 1024, rng);
  Mat grad;
  for (auto _ : state) {
    mse_loss<float>(mlp.forward(x), y, &grad);
    mlp.params().zero_grad();
    mlp.backward(grad);
    adam.step(mlp.params());
  }
}

void lstm_b1_forward(benchmark::State& state) {
  Rng rng(3);
  LstmEncoderDecoder<float> sfr(EncoderDecoderConfig{}, rng);
  Mat window = random_matrix(3, 80, rng), prediction(3, 20);
  for (auto _ : state) {
    sfr.predict(window, prediction);
    benchmark::DoNotOptimize(prediction.data());
  }
}

void lstm_train(benchmark::State& state, int B) {
  Rng rng(4);
  LstmEncoderDecoder<float> sfr(EncoderDecoderConfig{}, rng);
  Adam<float> adam(sfr.params());
  const Mat x = random_matrix(3, 80 * B, rng), y = random_matrix(3, 20 * B, rng);
  Mat grad;
  // One untimed step first: it sizes the caches (about 1 GB at batch 1024, first touch is page faults).
  mse_loss<float>(sfr.forward(x, B), y, &grad);
  sfr.backward(grad);
  for (auto _ : state) {
    mse_loss<float>(sfr.forward(x, B), y, &grad);
    sfr.params().zero_grad();
    sfr.backward(grad);
    adam.step(sfr.params());
  }
}
void lstm_b1_train(benchmark::State& state) { lstm_train(state, 1); }
void lstm_b1024_train(benchmark::State& state) { lstm_train(state, 1024); }

// Console output as usual, plus a side-by-side table when a case ran in both implementations.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const std::string name = r.benchmark_name();
      const auto slash = name.find('/');
      if (slash == std::string::npos) continue;
      const auto end = name.find('/', slash + 1);
      // Process CPU time (all threads, so a helper thread pool cannot hide work); steadier than wall time
      // on a shared machine.
      const double us = r.GetAdjustedCPUTime() * (1e6 / benchmark::GetTimeUnitMultiplier(r.time_unit));
      times_[name.substr(0, slash)][name.substr(slash + 1, end == std::string::npos ? end : end - slash - 1)] = us;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-18s %14s %14s %10s\n", "case", "isc3 CPU us", "torch CPU us", "torch/isc3");
    for (const auto& [c, impls] : times_) {
      const auto a = impls.find("isc3"), b = impls.find("torch");
      if (a == impls.end()) continue;
      if (b == impls.end())
        std::printf("%-18s %14.1f %14s %10s\n", c.c_str(), a->second, "-", "-");
      else
        std::printf("%-18s %14.1f %14.1f %9.2fx\n", c.c_str(), a->second, b->second, b->second / a->second);
    }
  }

 private:
  std::map<std::string, std::map<std::string, double>> times_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("mlp_b1_forward/isc3", mlp_b1_forward)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("mlp_b1024_train/isc3", mlp_b1024_train)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1_forward/isc3", lstm_b1_forward)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1_train/isc3", lstm_b1_train)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
  benchmark::RegisterBenchmark("lstm_b1024_train/isc3", lstm_b1024_train)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime()->Iterations(3);
#ifdef ISC3_BENCH_WITH_TORCH
  register_torch_nn_benchmarks();
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
