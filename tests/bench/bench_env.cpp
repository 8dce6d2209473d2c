// Teleoperation env throughput: slots per second of one env, and of the vector env on 1 and 2
// threads (scaling ratio printed). Run: build/bin/bench_env [--benchmark_min_time=2]
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "envs/teleop_env.hpp"
#include "isc3/isc3.h"
#include "envs/vector_env.hpp"

using namespace isc3;

namespace {

Config bench_config() {
  Config c;
  c.episode.length_slots = 1200;
  c.env.psnr_mode = "fixed";
  return c;
}

std::shared_ptr<const TrajectorySource> source(const Config& c) {
  static auto s = std::make_shared<TrajectorySource>(c, "synthetic");
  return s;
}

void BM_SingleEnvSlot(benchmark::State& st) {
  const Config c = bench_config();
  TeleopEnv env(c, source(c));
  env.reset(1);
  long i = 0;
  for (auto _ : st) {
    if (env.needs_reset()) {
      st.PauseTiming();
      env.reset(++i);
      st.ResumeTiming();
    }
    benchmark::DoNotOptimize(env.step(int(i++ % 3 == 0), 0.0));
  }
  st.counters["slots/s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SingleEnvSlot)->Unit(benchmark::kMicrosecond)->UseRealTime();

// n envs stepped together; counts env-slots per second.
void BM_VectorEnvSlot(benchmark::State& st) {
  const Config c = bench_config();
  const int n = int(st.range(0)), threads = int(st.range(1));
  VectorEnv v(n, threads, [&](int) { return std::make_unique<TeleopEnv>(c, source(c)); });
  std::vector<float> uo(3 * n), go(5 * n), k(n, 0.0f);
  std::vector<int32_t> a(n, 1);
  std::vector<SlotInfo> info(n);
  v.reset(7, uo.data());
  for (auto _ : st) {
    v.step_update(a.data(), go.data());
    v.step_gain(k.data(), info.data(), uo.data());
  }
  st.counters["env-slots/s"] = benchmark::Counter(double(st.iterations()) * n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VectorEnvSlot)->Args({2, 1})->Args({2, 2})->Args({8, 1})->Args({8, 2})->Unit(benchmark::kMicrosecond)->UseRealTime();

// The same slot through the C ABI (libisc3.so): handle lookup, checks, copies.
void BM_CApiSlot(benchmark::State& st) {
  isc3_env_id env;
  if (isc3_env_create_toml("[env]\npsnr_mode = \"fixed\"\n", &env) != ISC3_OK) {
    st.SkipWithError(isc3_last_error());
    return;
  }
  float uo[3], go[5];
  isc3_step_info info;
  isc3_env_reset(env, 1, uo);
  long i = 0;
  for (auto _ : st) {
    if (info.terminated || info.truncated) {
      st.PauseTiming();
      isc3_env_reset(env, ++i, uo);
      info.terminated = info.truncated = 0;
      st.ResumeTiming();
    }
    isc3_env_step(env, int(i++ % 3 == 0), 0.0f, &info, uo, go);
  }
  isc3_env_destroy(env);
  st.counters["slots/s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CApiSlot)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
