#include "envs/vector_env.hpp"

#include <algorithm>
#include <chrono>

#include "core/error.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define ISC3_CPU_RELAX() _mm_pause()
#else
#define ISC3_CPU_RELAX() std::this_thread::yield()
#endif

namespace isc3 {

namespace {

constexpr uint64_t kFieldBits = 17;  // next and end: indices in [0, 65536]
constexpr uint64_t kFieldMask = (uint64_t(1) << kFieldBits) - 1;
constexpr uint32_t kGenerationMask = (uint32_t(1) << 30) - 1;

uint64_t pack(uint32_t generation, int next, int end) {
  return (uint64_t(generation) << (2 * kFieldBits)) | (uint64_t(next) << kFieldBits) | uint64_t(end);
}
uint32_t generation_of(uint64_t w) { return uint32_t(w >> (2 * kFieldBits)); }
int next_of(uint64_t w) { return int((w >> kFieldBits) & kFieldMask); }
int end_of(uint64_t w) { return int(w & kFieldMask); }

using Clock = std::chrono::steady_clock;

// One step of a bounded spin: false once `spin` has passed since start. The first microseconds
// spin on the CPU (a wake-up takes tens of µs on this VM); after that each step yields, so on a
// loaded machine the thread we wait for (or anyone else) gets the core instead of our spinning.
bool relax_until(Clock::time_point start, std::chrono::duration<double, std::micro> spin) {
  const auto waited = Clock::now() - start;
  if (waited >= spin) return false;
  if (waited < std::chrono::microseconds(5)) ISC3_CPU_RELAX();
  else std::this_thread::yield();
  return true;
}

// Phase 1 (channel, SFE, receiver) costs 0.1-0.2 µs per env (measured; docs/benchmarks.md), far less
// than a pool dispatch: the calling thread does it alone unless there are this many envs.
constexpr int kPhase1PoolMinEnvs = 512;

}  // namespace

ThreadPool::ThreadPool(int threads, double spin_us) : spin_us_(spin_us) {
  const int t = std::max(threads, 1);
  blocks_ = std::make_unique<Block[]>(size_t(t));
  for (int i = 1; i < t; ++i) workers_.emplace_back([this, i] { worker(i); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  for (auto& t : workers_) t.join();
}

int ThreadPool::work(int t, uint32_t g) {
  const int num_threads = threads();
  int count = 0;
  for (int s = 0; s < num_threads; ++s) {
    Block& b = blocks_[size_t((t + s) % num_threads)];
    uint64_t w = b.word.load(std::memory_order_acquire);
    while (generation_of(w) == g && next_of(w) < end_of(w)) {
      // Success means the block still belongs to job g, so job_ and ctx_ are g's (the acquire
      // pairs with the caller's release store of the block, made after job_ and ctx_).
      if (b.word.compare_exchange_weak(w, w + (uint64_t(1) << kFieldBits), std::memory_order_acq_rel,
                                       std::memory_order_acquire)) {
        job_.load(std::memory_order_relaxed)(ctx_.load(std::memory_order_relaxed), next_of(w));
        ++count;
        w = b.word.load(std::memory_order_acquire);
      }
    }
  }
  return count;
}

void ThreadPool::worker(int t) {
  uint32_t seen = 0;
  const auto spin = std::chrono::duration<double, std::micro>(spin_us_);
  for (;;) {
    uint32_t g = generation_.load(std::memory_order_acquire);
    if (g == seen) {
      const auto start = Clock::now();
      while ((g = generation_.load(std::memory_order_acquire)) == seen) {
        if (!relax_until(start, spin)) generation_.wait(seen, std::memory_order_acquire);
      }
    }
    if (stop_.load(std::memory_order_relaxed)) return;
    seen = g;
    const int count = work(t, g);
    if (count > 0) {
      done_.fetch_add(count, std::memory_order_acq_rel);
      done_.notify_one();
    }
  }
}

void ThreadPool::run_job(int n, Job job, void* ctx) {
  if (workers_.empty() || n <= 1) {
    for (int i = 0; i < n; ++i) job(ctx, i);
    return;
  }
  if (n > int(kFieldMask)) throw Error("ThreadPool::run: n = " + std::to_string(n) + " is above 131071");
  const int num_threads = threads();
  const uint32_t g = (generation_.load(std::memory_order_relaxed) + 1) & kGenerationMask;
  job_.store(job, std::memory_order_relaxed);
  ctx_.store(ctx, std::memory_order_relaxed);
  done_.store(0, std::memory_order_relaxed);
  for (int t = 0; t < num_threads; ++t)
    blocks_[size_t(t)].word.store(pack(g, int(int64_t(t) * n / num_threads), int(int64_t(t + 1) * n / num_threads)),
                                  std::memory_order_release);
  generation_.store(g, std::memory_order_release);
  generation_.notify_all();

  const int mine = work(0, g);
  int done = done_.fetch_add(mine, std::memory_order_acq_rel) + mine;
  // The others hold at most one item each now: spin for it, then sleep.
  const auto start = Clock::now();
  const auto spin = std::chrono::duration<double, std::micro>(spin_us_);
  while (done != n && relax_until(start, spin)) done = done_.load(std::memory_order_acquire);
  while ((done = done_.load(std::memory_order_acquire)) != n) done_.wait(done, std::memory_order_acquire);
}

void write_update_obs(const UpdateObs& o, float* out) {
  for (int j = 0; j < 3; ++j) out[j] = static_cast<float>(o[j]);
}
void write_gain_obs(const GainObs& o, float* out) {
  for (int j = 0; j < 5; ++j) out[j] = static_cast<float>(o[j]);
}

VectorEnv::VectorEnv(int n, int threads, const std::function<std::unique_ptr<TeleopEnv>(int)>& make, double spin_us)
    : pool_(threads, spin_us) {
  if (n < 1 || n > 65536) throw Error("vector env: n = " + std::to_string(n) + " is out of range [1, 65536]");
  for (int i = 0; i < n; ++i) envs_.push_back(make(i));
  episodes_.assign(size_t(n), 0);
  errors_.resize(size_t(n));
}

template <class F>
void VectorEnv::run_all(F&& f, bool on_pool) {
  const int n = size();
  auto guarded = [&](int i) {
    try {
      f(i);
    } catch (...) {
      errors_[size_t(i)] = std::current_exception();
    }
  };
  if (on_pool) pool_.run(n, guarded);
  else
    for (int i = 0; i < n; ++i) guarded(i);
  for (auto& e : errors_) {
    if (!e) continue;
    const std::exception_ptr first = e;
    for (auto& x : errors_) x = nullptr;
    std::rethrow_exception(first);
  }
}

GainObs VectorEnv::update_one(int i, const int32_t* a) {
  TeleopEnv& e = *envs_[size_t(i)];
  if (!e.update_policy() && !a) throw Error("vector env: the update agent is external and no actions were given");
  const int ai = e.update_policy() ? *e.builtin_update_action() : a[i];
  return e.act_update(ai);
}

SlotInfo VectorEnv::gain_one(int i, const float* k) {
  TeleopEnv& e = *envs_[size_t(i)];
  if (!e.gain_policy() && !k) throw Error("vector env: the gain agent is external and no actions were given");
  const double ki = e.gain_policy() ? e.gain_policy()->act(e.gain_obs()) : double(k[i]);
  SlotInfo s = e.act_gain(ki);
  if (s.terminated || s.truncated) {
    const long c = ++episodes_[size_t(i)];
    e.reset(seed_ + uint64_t(i) + uint64_t(size()) * uint64_t(c));
  }
  return s;
}

void VectorEnv::reset(uint64_t seed, float* update_obs) {
  seed_ = seed;
  run_all(
      [&](int i) {
        episodes_[size_t(i)] = 0;
        const UpdateObs o = envs_[size_t(i)]->reset(seed + uint64_t(i));
        if (update_obs) write_update_obs(o, update_obs + 3 * i);
      },
      true);
}

void VectorEnv::step_update(const int32_t* a, float* gain_obs) {
  run_all(
      [&](int i) {
        const GainObs g = update_one(i, a);
        if (gain_obs) write_gain_obs(g, gain_obs + 5 * i);
      },
      size() >= kPhase1PoolMinEnvs);
}

void VectorEnv::step_gain(const float* k, SlotInfo* info, float* update_obs) {
  run_all(
      [&](int i) {
        const SlotInfo s = gain_one(i, k);
        if (info) info[i] = s;
        if (update_obs) write_update_obs(envs_[size_t(i)]->update_obs(), update_obs + 3 * i);
      },
      true);
}

void VectorEnv::step(const int32_t* a, const float* k, SlotInfo* info, float* update_obs, float* gain_obs) {
  run_all(
      [&](int i) {
        const GainObs g = update_one(i, a);
        if (gain_obs) write_gain_obs(g, gain_obs + 5 * i);
        const SlotInfo s = gain_one(i, k);
        if (info) info[i] = s;
        if (update_obs) write_update_obs(envs_[size_t(i)]->update_obs(), update_obs + 3 * i);
      },
      true);
}

}  // namespace isc3
