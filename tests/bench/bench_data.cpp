// Operator data throughput: the synthetic operator, CSV formatting and parsing, Welch spectra.
// The CSV parser is compared with a reference a user would write first (std::getline + std::stod
// on an istringstream); the items_per_second columns give the ratio.
// Run: build/bin/bench_data [--benchmark_filter=Csv]
#include <benchmark/benchmark.h>

#include <sstream>
#include <string>

#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"

using namespace isc3;

namespace {

const SynthTrajectory& sample_trajectory() {
  static const SynthTrajectory st = synthesize_trajectory(Config{}, OperatorKind::mixed, 7200, 1, 0);
  return st;
}

// The reference: line by line with std::getline, cells with std::stod, no error positions.
Trajectory parse_with_stod(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  Trajectory tr;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    double v[4];
    for (double& x : v) {
      std::getline(row, cell, ',');
      x = std::stod(cell);
    }
    tr.push(v[0], {v[1], v[2], v[3]});
  }
  return tr;
}

void BM_SynthesizeTrajectory(benchmark::State& state) {
  const Config cfg;
  uint64_t index = 0;
  for (auto _ : state) benchmark::DoNotOptimize(synthesize_trajectory(cfg, OperatorKind::mixed, 7200, 1, index++));
  state.SetItemsProcessed(state.iterations() * 7200);
}
BENCHMARK(BM_SynthesizeTrajectory)->Unit(benchmark::kMillisecond);

void BM_FormatCsv(benchmark::State& state) {
  const Trajectory& tr = sample_trajectory().recorded;
  for (auto _ : state) benchmark::DoNotOptimize(format_trajectory_csv(tr));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(tr.size()));
}
BENCHMARK(BM_FormatCsv)->Unit(benchmark::kMillisecond);

void BM_ParseCsv(benchmark::State& state) {
  const std::string text = format_trajectory_csv(sample_trajectory().recorded);
  for (auto _ : state) benchmark::DoNotOptimize(parse_trajectory_csv(text, "bench"));
  state.SetItemsProcessed(state.iterations() * 7200);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(text.size()));
}
BENCHMARK(BM_ParseCsv)->Unit(benchmark::kMillisecond);

void BM_ParseCsvReferenceStod(benchmark::State& state) {
  const std::string text = format_trajectory_csv(sample_trajectory().recorded);
  for (auto _ : state) benchmark::DoNotOptimize(parse_with_stod(text));
  state.SetItemsProcessed(state.iterations() * 7200);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(text.size()));
}
BENCHMARK(BM_ParseCsvReferenceStod)->Unit(benchmark::kMillisecond);

void BM_TrajectoryStats(benchmark::State& state) {
  const Trajectory& tr = sample_trajectory().recorded;
  for (auto _ : state) benchmark::DoNotOptimize(trajectory_stats(tr));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(tr.size()));
}
BENCHMARK(BM_TrajectoryStats)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
