#pragma once
// The one thread pool of isc3 (the vector env steps its envs on it, the evaluation harness its
// episodes).
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace isc3 {

// A fixed pool that runs f(i) for i in [0, n) and returns when all are done; threads <= 1 runs
// inline. The caller is thread 0 and works too. Thread t first takes the indices of its own
// contiguous block [t n / T, (t + 1) n / T), then helps with the others' blocks, so a slow item (an
// env's auto-reset) does not leave the other threads idle. Between jobs a worker spins for
// spin_us before it sleeps, so back-to-back jobs (one per slot) skip the futex wake-up.
// run() allocates nothing; f must not throw (callers catch per item); n <= 131071.
class ThreadPool {
 public:
  static constexpr double kDefaultSpinUs = 100.0;
  explicit ThreadPool(int threads, double spin_us = kDefaultSpinUs);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  template <class F>
  void run(int n, F& f) {
    run_job(n, [](void* ctx, int i) { (*static_cast<F*>(ctx))(i); }, &f);
  }
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  using Job = void (*)(void* ctx, int i);
  // One block's state in one word, so that taking an index is a single compare-exchange that
  // fails if the block belongs to another job: [generation : 30][next : 17][end : 17].
  struct alignas(64) Block {
    std::atomic<uint64_t> word{0};
  };
  void run_job(int n, Job job, void* ctx);
  void worker(int t);
  // Runs the items thread t can take for generation g (own block first); returns how many.
  int work(int t, uint32_t g);

  std::vector<std::thread> workers_;
  std::unique_ptr<Block[]> blocks_;
  alignas(64) std::atomic<uint32_t> generation_{0};
  std::atomic<Job> job_{nullptr};
  std::atomic<void*> ctx_{nullptr};
  alignas(64) std::atomic<int> done_{0};
  std::atomic<bool> stop_{false};
  double spin_us_;
};

}  // namespace isc3
