#pragma once
// N teleoperation environments stepped on a thread pool. Env i is reset with seed + i (and, after
// its c-th automatic reset, seed + i + n c): it equals a single env run with that seed, whatever
// the thread count. Auto-reset: an env whose episode ended is reset in the same call, and its
// observation rows hold the new episode's first observation.
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <vector>

#include "core/thread_pool.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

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
