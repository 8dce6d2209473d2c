#include "core/thread_pool.hpp"

#include <algorithm>
#include <chrono>
#include <string>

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

}  // namespace isc3
