// Benchmarks of the semantic modules (agents/sfe_mine, agents/sfr_lstm), float, one thread, at the
// paper's sizes (docs/spec.md §5: MINE 6-64-128-128-64-1; LSTM encoder-decoder 3x64, T = 80, M = 20):
//   sfr_slot/windowed     the receiver's whole per-slot work, re-encoding the last T = 80 inputs
//   sfr_slot/streaming    the same with the stateful encoder: one encoder step + one decoder step
//   sfe_statistic         one m_i (MINE forward, one sample)
//   sfr_train/T80_B64     one training step of Algorithm 2 (forward + MSE + BPTT + Adam), windows of 80
//   sfr_train/T160_B64    the same with windows of 160 (the mean of [sfr] long_window_slots batches)
//   mine_train/B512       one step of Algorithm 1 on 512 joint + 512 shuffled pairs
// After the runs a table sets the per-slot costs against the 50 µs budget of a 120 Hz slot's receiver
// share and the libtorch figure for re-encoding at batch 1 (3.6-5.6 ms measured on this machine), and
// gives training throughput in sequences (pairs) per second.
//   build-si/bin/bench_si --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/nn/loss.hpp"

namespace {

using namespace isc3;

std::shared_ptr<const SfrModel> paper_model() {
  Rng rng(1);
  return std::make_shared<const SfrModel>(SfrModel(SfrShape{}, rng));
}

Eigen::Vector3d noisy_velocity(Rng& rng) { return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 10.0; }

template <typename R>
void sfr_slot(benchmark::State& state) {
  R rx(paper_model());
  Rng rng(2);
  std::vector<Eigen::Vector3d> v(256);
  for (auto& x : v) x = noisy_velocity(rng);
  size_t k = 0;
  for (int i = 0; i < 100; ++i) rx.push(v[k++ % v.size()]);
  for (auto _ : state) {
    rx.push(v[k++ % v.size()]);
    benchmark::DoNotOptimize(rx.predict().data());
  }
}
void sfr_slot_windowed(benchmark::State& s) { sfr_slot<SfrWindowedReconstructor>(s); }
void sfr_slot_streaming(benchmark::State& s) { sfr_slot<SfrStreamingReconstructor>(s); }

void sfe_statistic(benchmark::State& state) {
  Rng rng(3);
  Mine mine(3, rng);
  MineExtractor sfe(mine.net(), 1.0, 0.0);
  Eigen::Vector3d a = noisy_velocity(rng), b = noisy_velocity(rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(sfe.statistic(a, b));
    a[0] += 1e-6;
  }
}

void sfr_train(benchmark::State& state, int T, int B) {
  Rng rng(4);
  SfrModel model(SfrShape{}, rng);
  nn::Adam<float> adam(model.net().params(), {.max_grad_norm = 1.0});
  MatXf x(3, T * B), y(3, 20 * B), grad;
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = float(rng.normal());
  for (Eigen::Index k = 0; k < y.size(); ++k) y.data()[k] = float(rng.normal());
  for (auto _ : state) {
    nn::mse_loss<float>(model.net().forward(x, B), y, &grad);
    model.net().params().zero_grad();
    model.net().backward(grad);
    adam.step(model.net().params());
  }
  state.counters["sequences_per_s"] = benchmark::Counter(double(B), benchmark::Counter::kIsIterationInvariantRate);
}
void sfr_train_T80_B64(benchmark::State& s) { sfr_train(s, 80, 64); }
void sfr_train_T160_B64(benchmark::State& s) { sfr_train(s, 160, 64); }

void mine_train(benchmark::State& state) {
  Rng rng(5);
  Mine mine(3, rng);
  MatXf x(3, 512), z(3, 512);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = float(rng.normal());
  z = 0.8f * x;
  for (auto _ : state) benchmark::DoNotOptimize(mine.train_step(x, z, rng));
  state.counters["pairs_per_s"] = benchmark::Counter(512.0, benchmark::Counter::kIsIterationInvariantRate);
}

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      us_[r.benchmark_name()] = r.GetAdjustedCPUTime() * (1e6 / benchmark::GetTimeUnitMultiplier(r.time_unit));
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-22s %12s %14s %18s\n", "case", "us", "x 50us budget", "libtorch/isc3");
    for (const char* name : {"sfr_slot/windowed", "sfr_slot/streaming", "sfe_statistic"}) {
      if (!us_.count(name)) continue;
      const double us = us_[name];
      const bool slot = std::string(name).rfind("sfr_slot", 0) == 0;
      std::printf("%-22s %12.2f %14.3f", name, us, us / 50.0);
      if (slot)
        std::printf("   %5.0f-%5.0f\n", 3600.0 / us, 5600.0 / us);
      else
        std::printf("\n");
    }
    for (const auto& [name, per_iter] : std::map<std::string, double>{{"sfr_train/T80_B64", 64}, {"sfr_train/T160_B64", 64},
                                                                       {"mine_train/B512", 512}})
      if (us_.count(name))
        std::printf("%-22s %12.0f us/step  %10.0f %s/s\n", name.c_str(), us_[name], per_iter * 1e6 / us_[name],
                    name.rfind("mine", 0) == 0 ? "pairs" : "sequences");
  }

 private:
  std::map<std::string, double> us_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("sfr_slot/windowed", sfr_slot_windowed);
  benchmark::RegisterBenchmark("sfr_slot/streaming", sfr_slot_streaming);
  benchmark::RegisterBenchmark("sfe_statistic", sfe_statistic);
  benchmark::RegisterBenchmark("sfr_train/T80_B64", sfr_train_T80_B64)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("sfr_train/T160_B64", sfr_train_T160_B64)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("mine_train/B512", mine_train)->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
