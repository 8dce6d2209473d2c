// The C ABI of the environments: handles, definition, reset/step, specs, the vector env.
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <vector>

#include "capi/capi_internal.hpp"
#include "capi/env_factory.hpp"
#include "core/fsutil.hpp"
#include "core/robot/robot_model.hpp"
#include "envs/vector_env.hpp"
#include "render/renderer.hpp"
#include "render/trajectory_video.hpp"

using namespace isc3;
using isc3::capi::guard;
using isc3::capi::AbiMismatch;
using isc3::capi::ConfigError;
using isc3::capi::StateError;

namespace {

// Generation-checked handle table (index + 1 in the handle so that all-zero is null).
template <class T>
class Registry {
 public:
  std::pair<uint32_t, uint32_t> add(std::unique_ptr<T> obj) {
    std::lock_guard<std::mutex> lk(mu_);
    uint32_t idx;
    if (!free_.empty()) {
      idx = free_.back();
      free_.pop_back();
    } else {
      idx = static_cast<uint32_t>(slots_.size());
      slots_.push_back({});
    }
    Slot& s = slots_[idx];
    s.obj = std::move(obj);
    s.generation = s.generation + 1;
    return {idx + 1, s.generation};
  }
  T* get(uint32_t index, uint32_t generation) {
    std::lock_guard<std::mutex> lk(mu_);
    if (index == 0 || index > slots_.size()) return nullptr;
    Slot& s = slots_[index - 1];
    return (s.obj && s.generation == generation) ? s.obj.get() : nullptr;
  }
  bool remove(uint32_t index, uint32_t generation) {
    std::unique_ptr<T> dead;
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (index == 0 || index > slots_.size()) return false;
      Slot& s = slots_[index - 1];
      if (!s.obj || s.generation != generation) return false;
      dead = std::move(s.obj);
      free_.push_back(index - 1);
    }
    return true;  // destroyed outside the lock
  }

 private:
  struct Slot {
    std::unique_ptr<T> obj;
    uint32_t generation = 0;
  };
  std::mutex mu_;
  std::vector<Slot> slots_;
  std::vector<uint32_t> free_;
};

// An environment with what rendering needs: the recent slots (trails) and a lazily made renderer.
struct EnvEntry {
  std::unique_ptr<TeleopEnv> env;
  SlotSeries history;  // the last kHistorySlots slots of the current episode
  std::unique_ptr<RobotModel> robot;
  std::unique_ptr<Renderer> renderer;
  static constexpr size_t kHistorySlots = 240;  // 2 s of trail at 120 Hz

  void clear_history() { history = SlotSeries{}; }
  void record(const SlotInfo& s) {
    if (history.size() >= kHistorySlots) {
      const auto drop = [](auto& v) { v.erase(v.begin()); };
      drop(history.pen_mm);
      drop(history.hand_mm);
      drop(history.q);
      drop(history.sent);
      drop(history.predicted);
      drop(history.error_mm);
    }
    history.pen_mm.push_back(s.x_hat_b);
    history.hand_mm.push_back(s.x_bar);
    history.q.push_back(env->plant().joint_positions());
    history.sent.push_back(uint8_t(s.a));
    history.predicted.push_back(uint8_t(!s.delivered));
    history.error_mm.push_back(s.e_mm);
    history.psnr_db = {s.psnr_db};
  }
};

Registry<EnvEntry>& envs() {
  static Registry<EnvEntry> r;
  return r;
}
Registry<VectorEnv>& vecs() {
  static Registry<VectorEnv> r;
  return r;
}

struct BadArg : Error {
  using Error::Error;
};
struct Stale : Error {
  using Error::Error;
};

EnvEntry& entry_of(isc3_env_id id) {
  if (id.index == 0 && id.generation == 0) throw Stale("null environment handle");
  EnvEntry* e = envs().get(id.index, id.generation);
  if (!e) throw Stale("stale or destroyed environment handle {" + std::to_string(id.index) + ", " +
                      std::to_string(id.generation) + "}");
  return *e;
}
TeleopEnv& env_of(isc3_env_id id) { return *entry_of(id).env; }
VectorEnv& vec_of(isc3_vec_id id) {
  if (id.index == 0 && id.generation == 0) throw Stale("null vector environment handle");
  VectorEnv* v = vecs().get(id.index, id.generation);
  if (!v) throw Stale("stale or destroyed vector environment handle");
  return *v;
}

// Maps our exception kinds to statuses on top of capi::guard's mapping.
template <class F>
isc3_status call(const char* fn, F&& f) noexcept {
  return guard(fn, [&]() -> isc3_status {
    try {
      return f();
    } catch (const Stale& e) {
      capi::set_error(std::string(fn) + ": " + e.what());
      return ISC3_ERR_STALE_HANDLE;
    } catch (const ConfigError& e) {
      capi::set_error(std::string(fn) + ": " + e.what());
      return ISC3_ERR_CONFIG;
    } catch (const StateError& e) {
      capi::set_error(std::string(fn) + ": " + e.what());
      return ISC3_ERR_STATE;
    }
  });
}

void need(bool ok, const std::string& msg) {
  if (!ok) throw BadArg(msg);
}

void fill_info(const SlotInfo& s, isc3_step_info* o) {
  std::memset(o, 0, sizeof *o);
  o->slot = s.slot;
  o->a = s.a;
  o->delivered = s.delivered;
  o->warmup = s.warmup;
  o->terminated = s.terminated;
  o->truncated = s.truncated;
  o->fault = s.fault;
  o->reward_update = s.reward_update;
  o->reward_gain = s.reward_gain;
  o->e_mm = s.e_mm;
  o->gain_K = s.gain_K;
  o->dc = s.dc;
  o->sigma2_mm2 = s.sigma2_mm2;
  o->psnr_db = s.psnr_db;
  for (int j = 0; j < 3; ++j) {
    o->x_hat_b[j] = s.x_hat_b[j];
    o->x_tilde[j] = s.x_tilde[j];
    o->x_bar[j] = s.x_bar[j];
  }
}

void check_def(const isc3_env_def* def) {
  need(def != nullptr, "def is NULL");
  if (def->abi_version != ISC3_ABI_VERSION || def->struct_size != sizeof(isc3_env_def))
    throw AbiMismatch("ABI mismatch: caller header ABI " + std::to_string(def->abi_version) + " (def size " +
                      std::to_string(def->struct_size) + "), library ABI " + std::to_string(ISC3_ABI_VERSION) +
                      " (def size " + std::to_string(sizeof(isc3_env_def)) + ")");
}

// The per-env checks of the vector calls, before anything moves.
void check_vec_update(TeleopEnv& e, int i, const int32_t* a) {
  if (e.needs_reset()) throw StateError("env " + std::to_string(i) + " needs a reset: call isc3_vec_reset");
  if (e.awaiting_gain()) throw StateError("the update actions of this slot were given already: call isc3_vec_step_gain");
  if (!e.update_policy()) {
    need(a != nullptr, "a is NULL but the update agent is external");
    need(a[i] == 0 || a[i] == 1, "a[" + std::to_string(i) + "] = " + std::to_string(a[i]) + " is not 0 or 1");
  }
}
void check_vec_gain_action(TeleopEnv& e, int i, const float* k) {
  if (!e.gain_policy()) {
    need(k != nullptr, "k is NULL but the gain agent is external");
    need(std::isfinite(k[i]), "k[" + std::to_string(i) + "] is NaN or infinite");
  }
}
// The slot rows of the last vector step, reused: no allocation per slot.
std::vector<SlotInfo>& vec_rows(int n) {
  thread_local std::vector<SlotInfo> rows;
  rows.resize(size_t(n));
  return rows;
}
void write_infos(const std::vector<SlotInfo>& rows, isc3_step_info* info) {
  if (info)
    for (size_t i = 0; i < rows.size(); ++i) fill_info(rows[i], info + i);
}
}  // namespace

extern "C" {

isc3_env_def isc3_default_env_def(void) {
  isc3_env_def d;
  std::memset(&d, 0, sizeof d);
  d.abi_version = ISC3_ABI_VERSION;
  d.struct_size = sizeof(isc3_env_def);
  d.psnr_db = -1e9;
  d.episode_slots = 0;
  return d;
}

isc3_status isc3_env_create(const isc3_env_def* def, isc3_env_id* out) {
  return call("isc3_env_create", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_env_id{0, 0};
    try {
      check_def(def);
    } catch (const AbiMismatch& e) {
      capi::set_error(std::string("isc3_env_create: ") + e.what());
      return ISC3_ERR_ABI_MISMATCH;
    }
    const EnvSetup setup = setup_from_def(*def);
    auto entry = std::make_unique<EnvEntry>();
    entry->env = make_env(setup, 0);
    auto [idx, gen] = envs().add(std::move(entry));
    *out = isc3_env_id{idx, gen};
    return ISC3_OK;
  });
}

isc3_status isc3_env_create_toml(const char* toml, isc3_env_id* out) {
  isc3_env_def d = isc3_default_env_def();
  d.config_toml = toml;
  return isc3_env_create(&d, out);
}

isc3_status isc3_env_destroy(isc3_env_id id) {
  return call("isc3_env_destroy", [&] {
    if (!envs().remove(id.index, id.generation)) throw Stale("stale, null or already destroyed environment handle");
    return ISC3_OK;
  });
}

int isc3_env_is_valid(isc3_env_id id) { return envs().get(id.index, id.generation) != nullptr; }

isc3_status isc3_env_spec(isc3_env_id id, int agent, isc3_space_spec* obs, isc3_space_spec* act) {
  return call("isc3_env_spec", [&] {
    TeleopEnv& e = env_of(id);
    need(agent == ISC3_AGENT_UPDATE || agent == ISC3_AGENT_GAIN,
         "agent = " + std::to_string(agent) + " is not ISC3_AGENT_UPDATE (0) or ISC3_AGENT_GAIN (1)");
    need(obs != nullptr || act != nullptr, "both spec outputs are NULL");
    fill_specs(e.config(), agent, obs, act);
    return ISC3_OK;
  });
}

isc3_status isc3_env_reset(isc3_env_id id, uint64_t seed, float* update_obs) {
  return call("isc3_env_reset", [&] {
    EnvEntry& en = entry_of(id);
    const UpdateObs o = en.env->reset(seed);
    en.clear_history();
    if (update_obs) write_update_obs(o, update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step_update(isc3_env_id id, int32_t a, float* gain_obs) {
  return call("isc3_env_step_update", [&] {
    TeleopEnv& e = env_of(id);
    if (e.needs_reset()) throw StateError("the episode has ended or not started: call isc3_env_reset");
    if (e.awaiting_gain()) throw StateError("this slot's update action was given already: call isc3_env_step_gain");
    int ai = a;
    if (e.update_policy()) ai = *e.builtin_update_action();
    else need(a == 0 || a == 1, "update action a = " + std::to_string(a) + " is not 0 or 1");
    const GainObs g = e.act_update(ai);
    if (gain_obs) write_gain_obs(g, gain_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step_gain(isc3_env_id id, float k, isc3_step_info* info, float* update_obs) {
  return call("isc3_env_step_gain", [&] {
    EnvEntry& en = entry_of(id);
    TeleopEnv& e = *en.env;
    if (!e.awaiting_gain())
      throw StateError(e.needs_reset() ? "the episode has ended or not started: call isc3_env_reset"
                                       : "the update action of this slot is due first: call isc3_env_step_update");
    double kk = k;
    if (e.gain_policy()) kk = e.gain_policy()->act(e.gain_obs());
    else need(std::isfinite(k), "gain action k is NaN or infinite");
    const SlotInfo s = e.act_gain(kk);
    if (!s.fault) en.record(s);
    if (info) fill_info(s, info);
    if (update_obs) write_update_obs(e.update_obs(), update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step(isc3_env_id id, int32_t a, float k, isc3_step_info* info, float* update_obs,
                          float* gain_obs) {
  const isc3_status s = isc3_env_step_update(id, a, gain_obs);
  if (s != ISC3_OK) return s;
  return isc3_env_step_gain(id, k, info, update_obs);
}

isc3_status isc3_env_render(isc3_env_id id, uint8_t* rgb, int32_t width, int32_t height) {
  return call("isc3_env_render", [&] {
    EnvEntry& en = entry_of(id);
    need(rgb != nullptr, "rgb is NULL");
    need(width >= 16 && width <= 8192 && height >= 16 && height <= 8192,
         "size " + std::to_string(width) + "x" + std::to_string(height) + " is out of range [16, 8192] per side");
    if (en.history.size() == 0) throw StateError("nothing to render yet: reset and step the environment first");
    if (!en.robot) en.robot = std::make_unique<RobotModel>(RobotModel::load_urdf(assets_dir() + "/panda/panda.urdf"));
    const auto& sp = en.env->config().spaces;
    TrajectoryVideoOptions o;
    o.render.workspace_origin_m = Eigen::Vector3d(sp.workspace_origin_m[0], sp.workspace_origin_m[1], sp.workspace_origin_m[2]);
    o.render.workspace_lo_mm = Eigen::Vector3d(sp.panda_lo_mm[0], sp.panda_lo_mm[1], sp.panda_lo_mm[2]);
    o.render.workspace_hi_mm = Eigen::Vector3d(sp.panda_hi_mm[0], sp.panda_hi_mm[1], sp.panda_hi_mm[2]);
    if (!en.renderer || en.renderer->width() != width || en.renderer->height() != height) {
      en.renderer = std::make_unique<Renderer>(width, height, o.render);
      en.renderer->set_robot(*en.robot);
    }
    o.width = width;
    o.height = height;
    o.slot_hz = en.env->config().time.slot_hz;
    o.workspace_origin_m = Eigen::Vector3d(en.env->config().spaces.workspace_origin_m[0],
                                           en.env->config().spaces.workspace_origin_m[1],
                                           en.env->config().spaces.workspace_origin_m[2]);
    o.trail_s = 0;  // the whole recorded history (the last 2 s)
    const FrameState st = trajectory_frame(*en.robot, en.history, int64_t(en.history.size()) - 1, o);
    en.renderer->draw(st);
    en.renderer->read_rgb(rgb);
    return ISC3_OK;
  });
}

isc3_status isc3_env_episode_slots(isc3_env_id id, int64_t* out) {
  return call("isc3_env_episode_slots", [&] {
    need(out != nullptr, "out is NULL");
    *out = env_of(id).episode_slots();
    return ISC3_OK;
  });
}

isc3_status isc3_vec_create(const isc3_env_def* def, int32_t n, int32_t threads, isc3_vec_id* out) {
  return call("isc3_vec_create", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_vec_id{0, 0};
    try {
      check_def(def);
    } catch (const AbiMismatch& e) {
      capi::set_error(std::string("isc3_vec_create: ") + e.what());
      return ISC3_ERR_ABI_MISMATCH;
    }
    need(n >= 1 && n <= 65536, "n = " + std::to_string(n) + " is out of range [1, 65536]");
    need(threads >= 1 && threads <= 256, "threads = " + std::to_string(threads) + " is out of range [1, 256]");
    const EnvSetup setup = setup_from_def(*def);
    auto v = std::make_unique<VectorEnv>(n, threads, [&](int i) { return make_env(setup, i); });
    auto [idx, gen] = vecs().add(std::move(v));
    *out = isc3_vec_id{idx, gen};
    return ISC3_OK;
  });
}

isc3_status isc3_vec_destroy(isc3_vec_id id) {
  return call("isc3_vec_destroy", [&] {
    if (!vecs().remove(id.index, id.generation)) throw Stale("stale, null or already destroyed vector handle");
    return ISC3_OK;
  });
}

isc3_status isc3_vec_size(isc3_vec_id id, int32_t* n) {
  return call("isc3_vec_size", [&] {
    need(n != nullptr, "n is NULL");
    *n = vec_of(id).size();
    return ISC3_OK;
  });
}

isc3_status isc3_vec_reset(isc3_vec_id id, uint64_t seed, float* update_obs) {
  return call("isc3_vec_reset", [&] {
    vec_of(id).reset(seed, update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step_update(isc3_vec_id id, const int32_t* a, float* gain_obs) {
  return call("isc3_vec_step_update", [&] {
    VectorEnv& v = vec_of(id);
    for (int i = 0; i < v.size(); ++i) check_vec_update(v.env(i), i, a);
    v.step_update(a, gain_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step_gain(isc3_vec_id id, const float* k, isc3_step_info* info, float* update_obs) {
  return call("isc3_vec_step_gain", [&] {
    VectorEnv& v = vec_of(id);
    for (int i = 0; i < v.size(); ++i) {
      TeleopEnv& e = v.env(i);
      if (!e.awaiting_gain()) throw StateError("the update actions of this slot are due first: call isc3_vec_step_update");
      check_vec_gain_action(e, i, k);
    }
    std::vector<SlotInfo>& rows = vec_rows(v.size());
    v.step_gain(k, rows.data(), update_obs);
    write_infos(rows, info);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step(isc3_vec_id id, const int32_t* a, const float* k, isc3_step_info* info, float* update_obs,
                          float* gain_obs) {
  return call("isc3_vec_step", [&] {
    VectorEnv& v = vec_of(id);
    // Both phases' checks before anything moves, then one fused pool dispatch (VectorEnv::step).
    for (int i = 0; i < v.size(); ++i) {
      check_vec_update(v.env(i), i, a);
      check_vec_gain_action(v.env(i), i, k);
    }
    std::vector<SlotInfo>& rows = vec_rows(v.size());
    v.step(a, k, rows.data(), update_obs, gain_obs);
    write_infos(rows, info);
    return ISC3_OK;
  });
}

}  // extern "C"
