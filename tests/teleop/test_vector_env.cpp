// The vector env's thread pool and fused step: every index runs exactly once whatever the thread
// count, the fused step equals the two-phase step and a single env seeded seed + i (after its c-th
// auto-reset seed + i + n c), errors come back in index order, and the pool adds no allocations of
// its own to a slot (it counts operator new: std::function, vectors; the envs' own allocations are
// the same in both runs).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "core/error.hpp"
#include "envs/vector_env.hpp"

using namespace isc3;

namespace {
std::atomic<long> g_news{0};
}  // namespace

// Counting replacements of the global allocation functions (forwarding to malloc), for the test below.
// GCC cannot see that the replaced operator new allocates with malloc, so it takes the free() in the
// replaced operator delete for a mismatch: the warning is silenced for these definitions only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace {

Config vec_config(long length_slots) {
  Config c;
  c.episode.length_slots = length_slots;
  c.episode.warmup_slots = 10;
  c.env.psnr_mode = "fixed";
  c.channel.psnr_db = 30.0;
  return c;
}

struct Trace {
  std::vector<std::vector<double>> e_mm, gain_obs, update_obs;
  bool operator==(const Trace&) const = default;
};

// n envs for `slots` slots with actions that differ per env and slot; fused or two-phase.
Trace run_vector(const Config& c, const std::shared_ptr<const TrajectorySource>& src, int n, int threads,
                 int slots, bool fused) {
  VectorEnv v(n, threads, [&](int) { return std::make_unique<TeleopEnv>(c, src); });
  std::vector<float> uo(static_cast<size_t>(3 * n)), go(static_cast<size_t>(5 * n)), k(static_cast<size_t>(n));
  std::vector<int32_t> a(static_cast<size_t>(n));
  std::vector<SlotInfo> info(static_cast<size_t>(n));
  v.reset(100, uo.data());
  Trace tr;
  tr.e_mm.resize(static_cast<size_t>(n));
  tr.gain_obs.resize(static_cast<size_t>(n));
  tr.update_obs.resize(static_cast<size_t>(n));
  for (int t = 0; t < slots; ++t) {
    for (int i = 0; i < n; ++i) {
      a[size_t(i)] = (t + i) % 2;
      k[size_t(i)] = float(0.1 * ((t * 7 + i) % 11) - 0.5);
    }
    if (fused) {
      v.step(a.data(), k.data(), info.data(), uo.data(), go.data());
    } else {
      v.step_update(a.data(), go.data());
      v.step_gain(k.data(), info.data(), uo.data());
    }
    for (int i = 0; i < n; ++i) {
      tr.e_mm[size_t(i)].push_back(info[size_t(i)].e_mm);
      for (int j = 0; j < 5; ++j) tr.gain_obs[size_t(i)].push_back(go[size_t(5 * i + j)]);
      for (int j = 0; j < 3; ++j) tr.update_obs[size_t(i)].push_back(uo[size_t(3 * i + j)]);
    }
  }
  return tr;
}

}  // namespace

TEST(ThreadPool, RunsEveryIndexExactlyOnceOverManyJobs) {
  for (int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads, /*spin_us=*/threads == 3 ? 0.0 : 50.0);  // 0: every job wakes sleeping workers
    std::vector<int> hits(1000);
    for (int job = 0; job < 300; ++job) {
      const int n = 1 + (job * 37) % 97;  // includes n < threads and n = 1
      auto f = [&](int i) { ++hits[size_t(i)]; };
      pool.run(n, f);
      for (int i = 0; i < 1000; ++i) {
        ASSERT_EQ(hits[size_t(i)], i < n ? 1 : 0) << "threads " << threads << " job " << job << " index " << i;
        hits[size_t(i)] = 0;
      }
    }
  }
}

TEST(ThreadPool, ABlockingItemDoesNotStopTheOthers) {
  // Item 0 (the caller's block) waits until every other item has run: only possible if the
  // worker takes items from the caller's block too.
  ThreadPool pool(2);
  const int n = 8;
  std::atomic<int> others{0};
  auto f = [&](int i) {
    if (i == 0) {
      while (others.load() < n - 1) std::this_thread::yield();
    } else {
      others.fetch_add(1);
    }
  };
  pool.run(n, f);
  EXPECT_EQ(others.load(), n - 1);
}

TEST(VectorEnv, FusedStepEqualsTwoPhaseStepAndSingleEnvsWhateverTheThreads) {
  const Config c = vec_config(50);
  auto src = std::make_shared<TrajectorySource>(c, "synthetic");
  const int n = 5, slots = 110;  // crosses the auto-resets after slots 50 and 100
  const Trace two_phase = run_vector(c, src, n, 1, slots, false);
  for (int threads : {1, 2, 3}) {
    EXPECT_EQ(run_vector(c, src, n, threads, slots, true), two_phase) << "fused, " << threads << " threads";
    EXPECT_EQ(run_vector(c, src, n, threads, slots, false), two_phase) << "two-phase, " << threads << " threads";
  }
  for (int i = 0; i < n; ++i) {
    TeleopEnv env(c, src);
    long episode = 0;
    env.reset(100 + uint64_t(i));
    std::vector<double> e;
    for (int t = 0; t < slots; ++t) {
      const SlotInfo s = env.step((t + i) % 2, double(float(0.1 * ((t * 7 + i) % 11) - 0.5)));
      e.push_back(s.e_mm);
      if (s.terminated || s.truncated) env.reset(100 + uint64_t(i) + uint64_t(n) * uint64_t(++episode));
    }
    EXPECT_EQ(e, two_phase.e_mm[size_t(i)]) << "env " << i;
  }
}

TEST(VectorEnv, FusedStepPlaysBuiltInPoliciesAndRejectsMissingActions) {
  Config c = vec_config(40);
  c.env.update_policy = "every_s";
  c.env.every_s = 3;
  c.env.gain_policy = "fixed";
  auto src = std::make_shared<TrajectorySource>(c, "synthetic");
  VectorEnv v(3, 2, [&](int) { return std::make_unique<TeleopEnv>(c, src); });
  std::vector<SlotInfo> info(3);
  v.reset(5, nullptr);
  for (int t = 0; t < 45; ++t) v.step(nullptr, nullptr, info.data(), nullptr, nullptr);
  TeleopEnv single(c, src);
  single.reset(5 + 3);  // env 0 after its first auto-reset (slot 40): seed + 0 + n * 1
  SlotInfo s;
  for (int t = 0; t < 5; ++t) s = single.step_auto();
  EXPECT_EQ(s.e_mm, info[0].e_mm);
  EXPECT_EQ(s.a, info[0].a);

  Config ext = vec_config(40);  // both agents external
  VectorEnv w(3, 2, [&](int) { return std::make_unique<TeleopEnv>(ext, src); });
  w.reset(5, nullptr);
  const std::vector<int32_t> a(3, 1);
  try {
    w.step(a.data(), nullptr, info.data(), nullptr, nullptr);
    FAIL() << "no exception for missing gain actions";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gain agent is external"), std::string::npos) << e.what();
  }
}

TEST(VectorEnv, ThePoolAddsNoAllocationsToASlot) {
  // The envs allocate in their own code (Eigen temporaries in the drive; see docs/benchmarks.md);
  // the vector env must add nothing: its step allocates what n single envs stepping the same
  // slots allocate.
  const Config c = vec_config(400);
  auto src = std::make_shared<TrajectorySource>(c, "synthetic");
  const int n = 4, warmup = 10, slots = 50;  // no auto-reset; warm-up: a thread's first ODE step allocates
  std::vector<std::unique_ptr<TeleopEnv>> singles;
  for (int i = 0; i < n; ++i) {
    singles.push_back(std::make_unique<TeleopEnv>(c, src));
    singles.back()->reset(100 + uint64_t(i));
  }
  for (int t = 0; t < warmup; ++t)
    for (int i = 0; i < n; ++i) singles[size_t(i)]->step(1, 0.0);
  const long before_singles = g_news.load();
  for (int t = 0; t < slots; ++t)
    for (int i = 0; i < n; ++i) singles[size_t(i)]->step(1, 0.0);
  const long singles_news = g_news.load() - before_singles;

  for (int threads : {1, 2}) {
    VectorEnv v(n, threads, [&](int) { return std::make_unique<TeleopEnv>(c, src); });
    std::vector<float> uo(static_cast<size_t>(3 * n)), go(static_cast<size_t>(5 * n)), k(static_cast<size_t>(n), 0.0f);
    std::vector<int32_t> a(static_cast<size_t>(n), 1);
    std::vector<SlotInfo> info(static_cast<size_t>(n));
    v.reset(100, uo.data());
    for (int t = 0; t < warmup; ++t) v.step(a.data(), k.data(), info.data(), uo.data(), go.data());
    const long before = g_news.load();
    for (int t = 0; t < slots / 2; ++t) v.step(a.data(), k.data(), info.data(), uo.data(), go.data());
    for (int t = 0; t < slots / 2; ++t) {
      v.step_update(a.data(), go.data());
      v.step_gain(k.data(), info.data(), uo.data());
    }
    // A worker's very first env step allocates its thread's ODE data once; under load the warm-up
    // may not have reached the worker, hence the threads - 1 slack (a per-slot allocation adds 50+).
    const long news = g_news.load() - before;
    EXPECT_GE(news, singles_news) << threads << " threads";
    EXPECT_LE(news, singles_news + threads - 1) << threads << " threads";
  }
}
