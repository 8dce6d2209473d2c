#pragma once
// N teleoperation environments stepped on a thread pool. Env i is reset with seed + i (and, after
// its c-th automatic reset, seed + i + n c): it equals a single env run with that seed, whatever
// the thread count. Auto-reset: an env whose episode ended is reset in the same call, and its
// observation rows hold the new episode's first observation.
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "envs/teleop_env.hpp"

namespace isc3 {

// A fixed pool that runs f(i) for i in [0, n) and waits. threads <= 1 runs inline.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  void run(int n, const std::function<void(int)>& f);
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  void worker(int id);
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(int)>* job_ = nullptr;
  int n_ = 0, next_ = 0, active_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

class VectorEnv {
 public:
  // make(i) builds env i (so each owns its modules and plant).
  VectorEnv(int n, int threads, const std::function<std::unique_ptr<TeleopEnv>(int)>& make);
  int size() const { return static_cast<int>(envs_.size()); }
  TeleopEnv& env(int i) { return *envs_[size_t(i)]; }

  void reset(uint64_t seed, float* update_obs /* n x 3, may be null */);
  void step_update(const int32_t* a, float* gain_obs /* n x 5 */);
  void step_gain(const float* k, SlotInfo* info /* n */, float* update_obs /* n x 3 */);

 private:
  std::vector<std::unique_ptr<TeleopEnv>> envs_;
  std::vector<long> episodes_;
  uint64_t seed_ = 0;
  ThreadPool pool_;
  // Phase 1 (channel, SFE, receiver) costs a few microseconds per env, less than waking the pool:
  // it runs on the calling thread; phase 2 (the physics) runs on the pool.
  ThreadPool serial_{1};
};

void write_update_obs(const UpdateObs& o, float* out);
void write_gain_obs(const GainObs& o, float* out);

}  // namespace isc3
