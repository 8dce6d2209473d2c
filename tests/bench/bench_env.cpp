// Teleoperation env throughput: slots per second of one env, of the vector env on 1 and 2 threads
// (two-phase and fused step), of plain threads stepping their own envs without any synchronisation
// (the ceiling of in-process scaling), and of the C ABI. After the table it prints the 2-thread /
// 1-thread ratio of each vector case, per repetition, and the slot against the physics floor:
// the full learned slot (hr-madrl: SFE, D3QN, streaming SFR, TD3), the plain slot, the drive alone and
// the bare ODE steps, interleaved, with the learned modules alone (BM_SlotVsFloor).
// Run: build/bin/bench_env --benchmark_min_time=2 [--benchmark_repetitions=3]
//      build/bin/bench_env --benchmark_filter=SlotVsFloor      (the floor comparison alone)
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <atomic>
#include <barrier>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "agents/env_builder.hpp"
#include "agents/policy_models.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/nn/gemm.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/kinematics.hpp"
#include "envs/ode_arm.hpp"
#include "envs/panda_drive.hpp"
#include "envs/teleop_env.hpp"
#include "envs/vector_env.hpp"
#include "isc3/isc3.h"

using namespace isc3;

#if defined(__x86_64__)
#include <immintrin.h>
#include "tests/support/bench_stats.hpp"
#define ISC3_BENCH_RELAX() _mm_pause()
#else
#define ISC3_BENCH_RELAX() std::this_thread::yield()
#endif

using isc3::test_support::median;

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

// Resets are outside the timing here (the vector cases below include their auto-resets).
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

// The cost of one episode reset (synthetic trajectory + IK to the start pose).
void BM_SingleEnvReset(benchmark::State& st) {
  const Config c = bench_config();
  TeleopEnv env(c, source(c));
  uint64_t seed = 1;
  for (auto _ : st) benchmark::DoNotOptimize(env.reset(seed++));
}
BENCHMARK(BM_SingleEnvReset)->Unit(benchmark::kMicrosecond)->UseRealTime();

// n envs stepped together, auto-resets included; counts env-slots per second.
void vector_env_slots(benchmark::State& st, bool fused) {
  const Config c = bench_config();
  const int n = int(st.range(0)), threads = int(st.range(1));
  VectorEnv v(n, threads, [&](int) { return std::make_unique<TeleopEnv>(c, source(c)); });
  std::vector<float> uo(static_cast<size_t>(3 * n)), go(static_cast<size_t>(5 * n)), k(static_cast<size_t>(n), 0.0f);
  std::vector<int32_t> a(static_cast<size_t>(n), 1);
  std::vector<SlotInfo> info(static_cast<size_t>(n));
  v.reset(7, uo.data());
  for (auto _ : st) {
    if (fused) {
      v.step(a.data(), k.data(), info.data(), uo.data(), go.data());
    } else {
      v.step_update(a.data(), go.data());
      v.step_gain(k.data(), info.data(), uo.data());
    }
  }
  st.counters["env-slots/s"] = benchmark::Counter(double(st.iterations()) * n, benchmark::Counter::kIsRate);
}
void BM_VectorEnvSlot(benchmark::State& st) { vector_env_slots(st, false); }
void BM_VectorEnvFusedSlot(benchmark::State& st) { vector_env_slots(st, true); }
// CPU column: the whole process (all threads, spinning included), so CPU / n is the work per env-slot.
BENCHMARK(BM_VectorEnvSlot)->Args({2, 1})->Args({2, 2})->Args({8, 1})->Args({8, 2})->Unit(benchmark::kMicrosecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_VectorEnvFusedSlot)->Args({8, 1})->Args({8, 2})->Unit(benchmark::kMicrosecond)->UseRealTime()->MeasureProcessCPUTime();

// The synchronisation cost of one dispatch on a 2-thread pool: item 0 (the caller's) waits until
// item 1 has run, which only the worker can do, so the time is the worker's pick-up latency plus
// the hand-back. spin_us = 0: the worker sleeps between jobs (a futex wake-up every time); 100: the
// default, with which a job that follows within 100 µs finds the worker awake.
void BM_PoolDispatch(benchmark::State& st) {
  ThreadPool pool(2, double(st.range(0)));
  std::atomic<int> second_done{0};
  auto job = [&](int i) {
    if (i == 1) {
      second_done.store(1, std::memory_order_release);
    } else {
      while (!second_done.load(std::memory_order_acquire)) ISC3_BENCH_RELAX();
    }
  };
  for (auto _ : st) {
    second_done.store(0, std::memory_order_relaxed);
    pool.run(2, job);
  }
}
BENCHMARK(BM_PoolDispatch)->ArgName("spin_us")->Arg(0)->Arg(100)->Unit(benchmark::kMicrosecond)->UseRealTime();

// 1 and 2 threads interleaved finely: each iteration steps a 1-thread vector env for 50 slots, then a
// 2-thread one for 50 slots, timing each; counters: both rates and their ratio. Load that comes and
// goes on a shared machine hits both alike, so this ratio is steadier than the separate cases'.
void BM_VectorEnvScaling(benchmark::State& st) {
  const Config c = bench_config();
  const int n = int(st.range(0));
  const bool fused = st.range(1) != 0;
  const double spin_us = double(st.range(2));
  constexpr int kSlots = 50;
  VectorEnv one(n, 1, [&](int) { return std::make_unique<TeleopEnv>(c, source(c)); });
  VectorEnv two(n, 2, [&](int) { return std::make_unique<TeleopEnv>(c, source(c)); }, spin_us);
  std::vector<float> uo(static_cast<size_t>(3 * n)), go(static_cast<size_t>(5 * n)), k(static_cast<size_t>(n), 0.0f);
  std::vector<int32_t> a(static_cast<size_t>(n), 1);
  std::vector<SlotInfo> info(static_cast<size_t>(n));
  one.reset(7, uo.data());
  two.reset(7, uo.data());
  double one_s = 0, two_s = 0;
  auto block = [&](VectorEnv& v) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < kSlots; ++s) {
      if (fused) {
        v.step(a.data(), k.data(), info.data(), uo.data(), go.data());
      } else {
        v.step_update(a.data(), go.data());
        v.step_gain(k.data(), info.data(), uo.data());
      }
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  for (auto _ : st) {
    one_s += block(one);
    two_s += block(two);
  }
  const double slots = double(st.iterations()) * kSlots * n;
  st.counters["1t env-slots/s"] = slots / one_s;
  st.counters["2t env-slots/s"] = slots / two_s;
  st.counters["2t/1t"] = one_s / two_s;
}
BENCHMARK(BM_VectorEnvScaling)->ArgNames({"n", "fused", "spin_us"})->Args({8, 0, 100})->Args({8, 1, 100})->Args({8, 1, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// The reference: `threads` persistent std::threads, each stepping its own n / threads envs for 100
// slots between two barriers (one synchronisation per 100 slots instead of one per slot). What a
// process can get at best. The threads persist, like the pool's workers (a new thread's first slot
// costs about 100 µs more: ODE's per-thread data).
void BM_PlainThreadsSlot(benchmark::State& st) {
  const Config c = bench_config();
  const int n = int(st.range(0)), threads = int(st.range(1));
  constexpr int kSlots = 100;
  std::vector<std::unique_ptr<TeleopEnv>> envs;
  for (int i = 0; i < n; ++i) {
    envs.push_back(std::make_unique<TeleopEnv>(c, source(c)));
    envs.back()->reset(7 + uint64_t(i));
  }
  std::vector<long> episodes(static_cast<size_t>(n), 0);
  auto run = [&](int t) {
    for (int s = 0; s < kSlots; ++s)
      for (int i = t * n / threads; i < (t + 1) * n / threads; ++i) {
        TeleopEnv& e = *envs[size_t(i)];
        const SlotInfo r = e.step(1, 0.0);
        if (r.terminated || r.truncated) e.reset(7 + uint64_t(i) + uint64_t(n) * uint64_t(++episodes[size_t(i)]));
      }
  };
  std::barrier sync(threads);
  std::atomic<bool> stop{false};
  std::vector<std::thread> others;
  for (int t = 1; t < threads; ++t)
    others.emplace_back([&, t] {
      for (;;) {
        sync.arrive_and_wait();
        if (stop.load()) return;
        run(t);
        sync.arrive_and_wait();
      }
    });
  for (auto _ : st) {
    sync.arrive_and_wait();
    run(0);
    sync.arrive_and_wait();
  }
  stop.store(true);
  sync.arrive_and_wait();
  for (auto& t : others) t.join();
  st.counters["env-slots/s"] = benchmark::Counter(double(st.iterations()) * n * kSlots, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlainThreadsSlot)->Args({8, 1})->Args({8, 2})->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

// The same slot through the C ABI (libisc3.so): handle lookup, checks, copies.
void BM_CApiSlot(benchmark::State& st) {
  isc3_env_id env;
  if (isc3_env_create_toml("[env]\npsnr_mode = \"fixed\"\n", &env) != ISC3_OK) {
    st.SkipWithError(isc3_last_error());
    return;
  }
  float uo[3], go[5];
  isc3_step_info info{};
  info.struct_size = sizeof info;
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

// ---- The slot against the physics floor ----
// Rounds of interleaved blocks, each timed with the thread CPU clock (wall time swings with the load of
// a shared machine; interleaving makes slow phases hit every case alike):
//   learned  an hr-madrl env (SFE, D3QN update policy, streaming SFR, TD3 gain policy; step_auto)
//   plain    the same env with the built-ins (always send, fixed gain, distance SFE, hold at the Rx)
//   drive    the drive alone: PandaDrive::step_slot on a 100 mm/s circle (10 substeps)
//   bare     10 dWorldSteps of the same model with constant gravity torques from the drive's pose (the
//            block starts from that pose, set untimed; over a block the arm stays within 1e-10 rad of
//            it: PandaModel.GravityTorqueHoldsTheOdeArmInPlace)
//   set_state  OdeArm::set_state alone (the floor of earlier runs of this benchmark included one per slot)
//   stack    the four learned modules alone, per slot: SFE statistic, D3QN act, SFR push, TD3 act
//   *-avx2   learned and stack with the AVX-512 kernels switched off (core/nn's AVX2 batch-1 path, which
//            gives the same bits): the kernels' gain measured in the same rounds
// (and each module alone). Resets happen between blocks, outside the timing.
double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

const std::string kSourceDir = ISC3_SOURCE_DIR;

struct FloorTimes {
  std::map<std::string, std::vector<double>> us;  // case -> µs per slot, one value per round
  std::vector<std::string> order;
  void add(const std::string& k, double v) {
    if (!us.count(k)) order.push_back(k);
    us[k].push_back(v);
  }
};
FloorTimes& floor_times() {
  static FloorTimes t;
  return t;
}

void BM_SlotVsFloor(benchmark::State& st) {
  constexpr int kSlots = 50;  // slots per block
  Config c = bench_config();
  const std::string models = kSourceDir + "/assets/models";
  const EnvBuilder learned_b = EnvBuilder::for_scheme("hr-madrl", c, models);
  Config pc = c;
  pc.env.update_policy = "always";
  pc.env.gain_policy = "fixed";
  const EnvBuilder plain_b = EnvBuilder::from_config(pc);
  auto learned = learned_b.make();
  auto plain = plain_b.make();
  uint64_t seed_l = 1, seed_p = 1;
  learned->reset(seed_l);
  plain->reset(seed_p);

  static const RobotModel panda = RobotModel::load_urdf(kSourceDir + "/assets/panda/panda.urdf");
  PandaDrive drive(c, panda);
  drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
  const ArmKinematics kin(panda, "panda_hand_tcp");
  OdeArmOptions o;
  OdeArm arm(panda, kin, o);
  const Eigen::VectorXd q = drive.solve_hand_mm(Eigen::Vector3d(50, 0, 200));
  const Eigen::VectorXd tau = kin.gravity_torque(q, o.gravity_m_s2), rest = Eigen::VectorXd::Zero(7);
  const int substeps = int(c.time.substeps);
  const double h = 1.0 / (c.time.slot_hz * double(substeps));
  long drive_slot = 0;

  // The modules alone, on the committed files, fed a 100 mm/s circle with 1 mm of noise.
  auto sfe = load_mine_extractor(models + "/sfe_mine.isc3nn");
  auto upd = load_update_policy(models + "/hr-madrl_update.isc3nn", c);
  auto gain = load_gain_policy(models + "/hr-madrl_gain.isc3nn", c);
  SfrStreamingReconstructor sfr(std::make_shared<const SfrModel>(SfrModel::load(models + "/sfr_lstm.isc3nn")));
  Rng noise(5);
  std::vector<Eigen::Vector3d> v(1200);
  for (size_t i = 0; i < v.size(); ++i) {
    const double t = double(i) / c.time.slot_hz;
    v[i] = Eigen::Vector3d(-100 * std::sin(2 * t), 100 * std::cos(2 * t), 0) / c.time.slot_hz +
           Eigen::Vector3d(noise.normal(), noise.normal(), noise.normal());
  }
  long mi = 0;
  TxView tx;
  double sink = 0;
  auto stack_slot = [&](int which) {  // which: -1 all four, else one module
    const Eigen::Vector3d& vi = v[size_t(mi % 1200)];
    const Eigen::Vector3d& vs = v[size_t((mi / 7 * 7) % 1200)];
    ++mi;
    double m = 0;
    if (which < 0 || which == 0) m = sfe->statistic(vi, vs);
    if (which < 0 || which == 1) sink += upd->act(UpdateObs(m, double(mi % 30), 40.0), tx);
    if (which < 0 || which == 2) {
      sfr.push(vi);
      sink += sfr.predict()[0];
    }
    if (which < 0 || which == 3) {
      GainObs g;
      g << vi, double(mi % 2), 40.0;
      sink += gain->act(g);
    }
    sink += m;
  };

  auto block = [&](auto&& body) {
    const double t0 = thread_cpu_s();
    for (int s = 0; s < kSlots; ++s) body();
    return (thread_cpu_s() - t0) * 1e6 / kSlots;
  };
  auto env_slot = [](TeleopEnv& e, uint64_t& seed) {
    if (e.needs_reset()) e.reset(++seed);
    benchmark::DoNotOptimize(e.step_auto());
  };
  FloorTimes& ft = floor_times();
  for (auto _ : st) {
    ft.add("learned", block([&] { env_slot(*learned, seed_l); }));
    if (nn::detail::has_avx512f()) {  // the same env on the AVX2 batch-1 kernels (the same bits)
      nn::detail::set_avx512_kernels_enabled(false);
      ft.add("learned-avx2", block([&] { env_slot(*learned, seed_l); }));
      ft.add("stack-avx2", block([&] { stack_slot(-1); }));
      nn::detail::set_avx512_kernels_enabled(true);
    }
    ft.add("plain", block([&] { env_slot(*plain, seed_p); }));
    ft.add("drive", block([&] {
      const double t = double(++drive_slot) * drive.slot_s();
      const Eigen::Vector3d target(50 * std::cos(2 * t), 50 * std::sin(2 * t), 200);
      drive.step_slot(15e-3 * (target - drive.hand_position_mm()));
    }));
    arm.set_state(q, rest);  // the block starts from the drive's pose; the torques hold it there
    ft.add("bare", block([&] {
      for (int k = 0; k < substeps; ++k) arm.step(tau, h);
    }));
    ft.add("set_state", block([&] { arm.set_state(q, rest); }));
    ft.add("stack", block([&] { stack_slot(-1); }));
    ft.add("sfe", block([&] { stack_slot(0); }));
    ft.add("update", block([&] { stack_slot(1); }));
    ft.add("sfr", block([&] { stack_slot(2); }));
    ft.add("gain", block([&] { stack_slot(3); }));
    if (drive_slot >= 12000) {
      drive.reset_hand_mm(Eigen::Vector3d(50, 0, 200));
      drive_slot = 0;
    }
  }
  benchmark::DoNotOptimize(sink);
  st.counters["learned/bare"] = median(ft.us["learned"]) / median(ft.us["bare"]);
}
BENCHMARK(BM_SlotVsFloor)->Iterations(400)->Unit(benchmark::kMillisecond)->UseRealTime();

void print_floor_table() {
  FloorTimes& ft = floor_times();
  if (ft.us.empty()) return;
  const double bare = median(ft.us["bare"]);
  std::printf("\nSlot against the physics floor (thread CPU µs per slot; %zu rounds of 50-slot blocks, interleaved)\n",
              ft.us["bare"].size());
  std::printf("  %-10s %9s %9s %12s\n", "case", "min", "median", "median/bare");
  for (const auto& k : ft.order) {
    const auto& x = ft.us[k];
    std::printf("  %-10s %9.2f %9.2f %11.3fx\n", k.c_str(), *std::min_element(x.begin(), x.end()), median(x),
                median(x) / bare);
  }
  // Per-round ratios (both blocks of a ratio ran back to back), median over rounds.
  auto ratio = [&](const std::string& a, const std::string& b) {
    std::vector<double> r;
    for (size_t i = 0; i < ft.us[a].size(); ++i) r.push_back(ft.us[a][i] / ft.us[b][i]);
    return median(r);
  };
  auto diff = [&](const std::string& a, const std::string& b) {
    std::vector<double> r;
    for (size_t i = 0; i < ft.us[a].size(); ++i) r.push_back(ft.us[a][i] - ft.us[b][i]);
    return median(r);
  };
  std::printf("  per-round medians: learned/bare %.3fx, plain/bare %.3fx, drive/bare %.3fx, learned/plain %.3fx\n",
              ratio("learned", "bare"), ratio("plain", "bare"), ratio("drive", "bare"), ratio("learned", "plain"));
  std::printf("  learned - plain %.2f µs per slot (the learned stack inside the env; target <= 15); modules alone %.2f µs\n",
              diff("learned", "plain"), median(ft.us["stack"]));
  if (ft.us.count("learned-avx2"))
    std::printf("  AVX2 kernels: learned - plain %.2f µs, learned/bare %.3fx, modules alone %.2f µs (AVX-512 / AVX2 %.3fx)\n",
                diff("learned-avx2", "plain"), ratio("learned-avx2", "bare"), median(ft.us["stack-avx2"]),
                ratio("stack", "stack-avx2"));
}

// The console table, then "scaling" lines: for each case run with threads 1 and 2 (same n), the
// ratio of env-slots/s, repetition by repetition (each pair ran back to back).
class ScalingReporter : public benchmark::ConsoleReporter {
 public:
  ScalingReporter() : ConsoleReporter(OO_Tabular) {}  // no colour codes: the output goes into docs
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      // Repetitions (or, with --benchmark_report_aggregates_only, their mean).
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "mean") continue;
      const auto it = r.counters.find("env-slots/s");
      if (it == r.counters.end()) continue;
      // name: BM_X/n/threads/process_time/real_time[_mean]
      const std::string name = r.benchmark_name();
      const size_t p1 = name.find('/'), p2 = name.find('/', p1 + 1), p3 = name.find('/', p2 + 1);
      if (p3 == std::string::npos) continue;
      const std::string key = name.substr(0, p2) + (r.run_type == Run::RT_Aggregate ? " (mean)" : "");
      rates_[key][name.substr(p2 + 1, p3 - p2 - 1)].push_back(it->second.value);
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    print_floor_table();
    std::printf("\nScaling (env-slots/s on 2 threads / on 1 thread, per repetition):\n");
    for (const auto& [key, by_threads] : rates_) {
      const auto one = by_threads.find("1"), two = by_threads.find("2");
      if (one == by_threads.end() || two == by_threads.end()) continue;
      std::printf("  %-32s", key.c_str());
      for (size_t i = 0; i < one->second.size() && i < two->second.size(); ++i)
        std::printf(" %.2fx", two->second[i] / one->second[i]);
      std::printf("\n");
    }
  }

 private:
  std::map<std::string, std::map<std::string, std::vector<double>>> rates_;  // case -> threads -> rates
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ScalingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
