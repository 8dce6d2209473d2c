#pragma once
// N teleoperation environments stepped on a thread pool. Env i is reset with seed + i (and, after
// its c-th automatic reset, seed + i + n c): it equals a single env run with that seed, whatever
// the thread count. Auto-reset: an env whose episode ended is reset in the same call, and its
// observation rows hold the new episode's first observation.
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "envs/teleop_env.hpp"

namespace isc3 {

// A fixed pool that runs f(i) for i in [0, n) and returns when all are done; threads <= 1 runs
// inline. The caller is thread 0 and works too. Thread t first takes the indices of its own
// contiguous block [t n / T, (t + 1) n / T), then helps with the others' blocks, so a slow item (an
// env's auto-reset) does not leave the other threads idle. Between jobs a worker spins for
// spin_us before it sleeps, so back-to-back jobs (one per slot) skip the futex wake-up.
// run() allocates nothing; f must not throw (VectorEnv catches per env).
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

class VectorEnv {
 public:
  // make(i) builds env i (so each owns its modules and plant). spin_us: ThreadPool's spin.
  VectorEnv(int n, int threads, const std::function<std::unique_ptr<TeleopEnv>(int)>& make,
            double spin_us = ThreadPool::kDefaultSpinUs);
  int size() const { return static_cast<int>(envs_.size()); }
  int threads() const { return pool_.threads(); }
  TeleopEnv& env(int i) { return *envs_[size_t(i)]; }

  void reset(uint64_t seed, float* update_obs /* n x 3, may be null */);
  // The two phases of a slot, for callers whose gain agent observes the update outcome first.
  void step_update(const int32_t* a, float* gain_obs /* n x 5 */);
  void step_gain(const float* k, SlotInfo* info /* n */, float* update_obs /* n x 3 */);
  // Both phases in one pool dispatch, when both agents' actions are known up front (external
  // actions a / k may be null for an agent played by a built-in policy). Equals step_update(a,
  // gain_obs) then step_gain(k, info, update_obs). Any output may be null.
  void step(const int32_t* a, const float* k, SlotInfo* info /* n */, float* update_obs /* n x 3 */,
            float* gain_obs /* n x 5 */);

 private:
  // Runs f(i) for every env; the first exception (in index order) is rethrown in the caller.
  template <class F>
  void run_all(F&& f, bool on_pool);
  GainObs update_one(int i, const int32_t* a);
  SlotInfo gain_one(int i, const float* k);

  std::vector<std::unique_ptr<TeleopEnv>> envs_;
  std::vector<long> episodes_;
  std::vector<std::exception_ptr> errors_;  // one per env, reused by every call
  uint64_t seed_ = 0;
  ThreadPool pool_;
};

void write_update_obs(const UpdateObs& o, float* out);
void write_gain_obs(const GainObs& o, float* out);

}  // namespace isc3
