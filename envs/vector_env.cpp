#include "envs/vector_env.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace isc3 {

namespace {

// Phase 1 (channel, SFE, receiver) costs 0.1-0.2 µs per env (measured; docs/benchmarks.md), far less
// than a pool dispatch: the calling thread does it alone unless there are this many envs.
constexpr int kPhase1PoolMinEnvs = 512;

}  // namespace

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
