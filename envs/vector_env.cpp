#include "envs/vector_env.hpp"

#include <exception>

#include "core/error.hpp"

namespace isc3 {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { worker(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::worker(int) {
  long seen = 0;
  for (;;) {
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait(lk, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    ++active_;
    while (next_ < n_) {
      const int i = next_++;
      lk.unlock();
      (*job_)(i);
      lk.lock();
    }
    if (--active_ == 0) done_cv_.notify_all();
  }
}

void ThreadPool::run(int n, const std::function<void(int)>& f) {
  if (workers_.empty() || n <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::unique_lock<std::mutex> lk(mu_);
  job_ = &f;
  n_ = n;
  next_ = 0;
  ++generation_;
  ++active_;  // the caller works too
  cv_.notify_all();
  while (next_ < n_) {
    const int i = next_++;
    lk.unlock();
    f(i);
    lk.lock();
  }
  --active_;
  done_cv_.wait(lk, [&] { return active_ == 0; });
  job_ = nullptr;
}

void write_update_obs(const UpdateObs& o, float* out) {
  for (int j = 0; j < 3; ++j) out[j] = static_cast<float>(o[j]);
}
void write_gain_obs(const GainObs& o, float* out) {
  for (int j = 0; j < 5; ++j) out[j] = static_cast<float>(o[j]);
}

VectorEnv::VectorEnv(int n, int threads, const std::function<std::unique_ptr<TeleopEnv>(int)>& make)
    : pool_(threads) {
  if (n < 1 || n > 65536) throw Error("vector env: n = " + std::to_string(n) + " is out of range [1, 65536]");
  for (int i = 0; i < n; ++i) envs_.push_back(make(i));
  episodes_.assign(size_t(n), 0);
}

namespace {
// Runs f over all envs; the first exception (in index order) is rethrown in the caller.
void run_all(ThreadPool& pool, int n, const std::function<void(int)>& f) {
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  pool.run(n, [&](int i) {
    try {
      f(i);
    } catch (...) {
      errors[size_t(i)] = std::current_exception();
    }
  });
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}
}  // namespace

void VectorEnv::reset(uint64_t seed, float* update_obs) {
  seed_ = seed;
  const int n = size();
  run_all(pool_, n, [&](int i) {
    episodes_[size_t(i)] = 0;
    const UpdateObs o = envs_[size_t(i)]->reset(seed + uint64_t(i));
    if (update_obs) write_update_obs(o, update_obs + 3 * i);
  });
}

void VectorEnv::step_update(const int32_t* a, float* gain_obs) {
  const int n = size();
  run_all(serial_, n, [&](int i) {
    TeleopEnv& e = *envs_[size_t(i)];
    if (!e.update_policy() && !a) throw Error("vector env: the update agent is external and no actions were given");
    const int ai = e.update_policy() ? *e.builtin_update_action() : a[i];
    const GainObs g = e.act_update(ai);
    if (gain_obs) write_gain_obs(g, gain_obs + 5 * i);
  });
}

void VectorEnv::step_gain(const float* k, SlotInfo* info, float* update_obs) {
  const int n = size();
  run_all(pool_, n, [&](int i) {
    TeleopEnv& e = *envs_[size_t(i)];
    if (!e.gain_policy() && !k) throw Error("vector env: the gain agent is external and no actions were given");
    const double ki = e.gain_policy() ? e.gain_policy()->act(e.gain_obs()) : double(k[i]);
    SlotInfo s = e.act_gain(ki);
    if (s.terminated || s.truncated) {
      const long c = ++episodes_[size_t(i)];
      e.reset(seed_ + uint64_t(i) + uint64_t(n) * uint64_t(c));
    }
    if (info) info[i] = s;
    if (update_obs) write_update_obs(e.update_obs(), update_obs + 3 * i);
  });
}

}  // namespace isc3
