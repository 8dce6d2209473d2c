// The C ABI of the environments: handles, definition, reset/step, specs, the vector env, models.
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "capi/capi_internal.hpp"
#include "capi/env_factory.hpp"
#include "core/fsutil.hpp"
#include "core/robot/robot_model.hpp"
#include "core/signal.hpp"
#include "envs/spaces.hpp"
#include "envs/vector_env.hpp"
#include "render/renderer.hpp"
#include "render/trail_recorder.hpp"
#include "render/trajectory_video.hpp"

using namespace isc3;
using isc3::capi::StateError;

namespace {

// The kinds of handle, carried in the top byte of a handle's index.
constexpr uint32_t kEnvKind = 1, kVecKind = 2, kModelKind = 3;

// What a handle of the wrong kind is, for the messages: " (it is a model's)"; "" for no kind.
std::string owner_of(uint32_t kind) {
  switch (kind) {
    case kEnvKind: return " (it is an environment's)";
    case kVecKind: return " (it is a vector environment's)";
    case kModelKind: return " (it is a model's)";
    default: return "";
  }
}

// Generation-checked handle table. A handle's index is kind << 24 | (slot + 1), so that all-zero
// is null and a handle of one kind never names an object of another. Objects are shared: a call
// holds its object alive while it runs, so destroying a handle another thread is using frees the
// object only when that call returns. Each object carries the mutex that serialises calls on it.
template <class T>
class Registry {
 public:
  struct Object {
    std::mutex mu;
    T value;
  };
  // article, what: the kind's name in messages ("an", "environment").
  Registry(uint32_t kind, const char* article, const char* what) : kind_(kind), article_(article), what_(what) {}

  std::pair<uint32_t, uint32_t> add(std::shared_ptr<Object> obj) {
    std::lock_guard<std::mutex> lk(mu_);
    uint32_t idx;
    if (!free_.empty()) {
      idx = free_.back();
      free_.pop_back();
    } else {
      if (slots_.size() >= kMaxSlots) throw Error(std::string("too many live ") + what_ + "s (at most 16777215)");
      idx = static_cast<uint32_t>(slots_.size());
      slots_.push_back({});
    }
    Slot& s = slots_[idx];
    s.obj = std::move(obj);
    s.generation = s.generation + 1 == 0 ? 1 : s.generation + 1;
    return {kind_ << 24 | (idx + 1), s.generation};
  }
  // The object, or null when the handle is null, stale or of the other kind.
  std::shared_ptr<Object> find(uint32_t index, uint32_t generation) {
    std::lock_guard<std::mutex> lk(mu_);
    Slot* s = slot(index, generation);
    return s ? s->obj : nullptr;
  }
  // The object, or throws StaleHandle saying why.
  std::shared_ptr<Object> get(uint32_t index, uint32_t generation) {
    if (auto obj = find(index, generation)) return obj;
    throw capi::StaleHandle(why_stale(index, generation));
  }
  // Unlinks the handle and returns the object, which the caller drops after the lock is released.
  std::shared_ptr<Object> remove(uint32_t index, uint32_t generation) {
    std::shared_ptr<Object> dead;
    {
      std::lock_guard<std::mutex> lk(mu_);
      Slot* s = slot(index, generation);
      if (!s) throw capi::StaleHandle(why_stale(index, generation));
      dead = std::move(s->obj);
      free_.push_back((index & kSlotMask) - 1);
    }
    return dead;
  }

 private:
  static constexpr uint32_t kSlotMask = (1u << 24) - 1;
  static constexpr size_t kMaxSlots = kSlotMask;
  struct Slot {
    std::shared_ptr<Object> obj;
    uint32_t generation = 0;
  };
  Slot* slot(uint32_t index, uint32_t generation) {
    const uint32_t i = index & kSlotMask;
    if (index >> 24 != kind_ || i == 0 || i > slots_.size()) return nullptr;
    Slot& s = slots_[i - 1];
    return (s.obj && s.generation == generation) ? &s : nullptr;
  }
  std::string why_stale(uint32_t index, uint32_t generation) const {
    const std::string h = "handle {" + std::to_string(index) + ", " + std::to_string(generation) + "}";
    if (index == 0 && generation == 0) return std::string("null ") + what_ + " handle";
    if (index >> 24 != kind_) return h + " is not " + article_ + " " + what_ + " handle" + owner_of(index >> 24);
    return "stale, destroyed or never created " + std::string(what_) + " " + h;
  }

  const uint32_t kind_;
  const char* const article_;
  const char* const what_;
  std::mutex mu_;
  std::vector<Slot> slots_;
  std::vector<uint32_t> free_;
};

// The shared, immutable part of envs (an isc3 model): the builder and the files it loaded. Every
// env and vector env holds the one it was made from, so the model may be destroyed before them.
using Model = std::shared_ptr<const EnvBuilder>;

// An environment with what rendering needs: the recent slots (trails) and a lazily made renderer.
struct EnvEntry {
  Model model;  // first: destroyed after the env that uses it
  std::unique_ptr<TeleopEnv> env;
  SlotInfo last;          // the last stepped slot (valid when stepped)
  bool stepped = false;   // a slot was stepped since the reset
  bool was_reset = false;
  TrailRecorder trail;    // enabled by the first render
  std::unique_ptr<RobotModel> robot;
  std::unique_ptr<Renderer> renderer;
};
struct VecEntry {
  Model model;  // first: destroyed after the envs that use it
  std::unique_ptr<VectorEnv> vec;
};
using EnvRegistry = Registry<EnvEntry>;
using VecRegistry = Registry<VecEntry>;
// A model's calls take no lock (it is immutable); its object's mutex is unused.
using ModelRegistry = Registry<Model>;
constexpr double kTrailSeconds = 2.0;

EnvRegistry& envs() {
  static EnvRegistry r(kEnvKind, "an", "environment");
  return r;
}
VecRegistry& vecs() {
  static VecRegistry r(kVecKind, "a", "vector environment");
  return r;
}
ModelRegistry& models() {
  static ModelRegistry r(kModelKind, "a", "model");
  return r;
}

void need(bool ok, const std::string& msg) {
  if (!ok) throw Error(msg);
}

// Runs f(env entry) under the handle's lock; fn names the user's call in messages.
template <class F>
isc3_status with_env(const char* fn, isc3_env_id id, F&& f) noexcept {
  return capi::guard(fn, [&]() -> isc3_status {
    const auto obj = envs().get(id.index, id.generation);
    std::lock_guard<std::mutex> lk(obj->mu);
    return f(obj->value);
  });
}
template <class F>
isc3_status with_vec(const char* fn, isc3_vec_id id, F&& f) noexcept {
  return capi::guard(fn, [&]() -> isc3_status {
    const auto obj = vecs().get(id.index, id.generation);
    std::lock_guard<std::mutex> lk(obj->mu);
    return f(*obj->value.vec);
  });
}

// New handles of envs made from a model (each holds the model).
isc3_env_id add_env(const Model& model) {
  auto obj = std::make_shared<EnvRegistry::Object>();
  obj->value.model = model;
  obj->value.env = model->make();
  auto [idx, gen] = envs().add(std::move(obj));
  return isc3_env_id{idx, gen};
}
void check_vec_size(int32_t n, int32_t threads) {
  need(n >= 1 && n <= 65536, "n = " + std::to_string(n) + " is out of range [1, 65536]");
  need(threads >= 1 && threads <= 256, "threads = " + std::to_string(threads) + " is out of range [1, 256]");
}
isc3_vec_id add_vec(const Model& model, int32_t n, int32_t threads) {
  auto obj = std::make_shared<VecRegistry::Object>();
  obj->value.model = model;
  obj->value.vec = std::make_unique<VectorEnv>(n, threads, [&](int) { return model->make(); });
  auto [idx, gen] = vecs().add(std::move(obj));
  return isc3_vec_id{idx, gen};
}

void fill_info(const SlotInfo& s, isc3_step_info* o) {
  std::memset(o, 0, sizeof *o);
  o->struct_size = sizeof *o;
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

template <class S>
void check_size(const S* s, const char* what, const char* type) {
  if (s && s->struct_size != sizeof(S))
    throw Error(std::string(what) + "->struct_size = " + std::to_string(s->struct_size) + ", the library's sizeof(" +
                type + ") is " + std::to_string(sizeof(S)) + " (set it before the call; ABI " +
                std::to_string(ISC3_ABI_VERSION) + ")");
}

void check_def(const isc3_env_def* def) {
  need(def != nullptr, "def is NULL");
  if (def->abi_version != ISC3_ABI_VERSION || def->struct_size != sizeof(isc3_env_def))
    throw capi::AbiMismatch("caller header ABI " + std::to_string(def->abi_version) + " (def size " +
                            std::to_string(def->struct_size) + "), library ABI " + std::to_string(ISC3_ABI_VERSION) +
                            " (def size " + std::to_string(sizeof(isc3_env_def)) +
                            "): fill the def with isc3_default_env_def() of the matching header");
}

// The checks of one env's phases, before anything moves. calls: the user's names of the reset,
// update and gain calls, for the messages.
struct Calls {
  const char *reset, *update, *gain;
};
constexpr Calls kEnvCalls{"isc3_env_reset", "isc3_env_step_update", "isc3_env_step_gain"};
constexpr Calls kVecCalls{"isc3_vec_reset", "isc3_vec_step_update", "isc3_vec_step_gain"};

std::string env_name(int i) { return i < 0 ? std::string("the episode") : "env " + std::to_string(i); }
std::string at(const char* what, int i) { return i < 0 ? std::string(what) : std::string(what) + "[" + std::to_string(i) + "]"; }

void check_update(TeleopEnv& e, int i, const int32_t* a, const Calls& c) {
  if (e.needs_reset())
    throw StateError(env_name(i) + " has ended or not started: call " + c.reset);
  if (e.awaiting_gain())
    throw StateError("the update action of this slot was given already: call " + std::string(c.gain));
  if (!e.update_policy()) {
    need(a != nullptr, "a is NULL but the update agent is external");
    const int32_t ai = a[i < 0 ? 0 : i];
    need(ai == 0 || ai == 1, "update action " + at("a", i) + " = " + std::to_string(ai) + " is not 0 or 1");
  }
}
void check_gain(TeleopEnv& e, int i, const float* k) {
  if (!e.gain_policy()) {
    need(k != nullptr, "k is NULL but the gain agent is external");
    need(std::isfinite(k[i < 0 ? 0 : i]), "gain action " + at("k", i) + " is NaN or infinite");
  }
}
void check_awaiting_gain(TeleopEnv& e, int i, const Calls& c) {
  if (!e.awaiting_gain())
    throw StateError(e.needs_reset() ? env_name(i) + " has ended or not started: call " + c.reset
                                     : "the update action of this slot is due first: call " + std::string(c.update));
}

// The phases of a single env, after their checks.
GainObs apply_update(TeleopEnv& e, int32_t a) {
  const std::optional<int> builtin = e.builtin_update_action();
  return e.act_update(builtin ? *builtin : int(a));
}
SlotInfo apply_gain(EnvEntry& en, float k) {
  TeleopEnv& e = *en.env;
  const double kk = e.gain_policy() ? e.gain_policy()->act(e.gain_obs()) : double(k);
  const SlotInfo s = e.act_gain(kk);
  en.last = s;
  en.stepped = true;
  if (en.trail.enabled() && !s.fault)
    en.trail.record(s.x_hat_b, s.x_bar, e.plant().joint_positions(), s.a == 1, !s.delivered, s.e_mm, s.psnr_db);
  return s;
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

isc3_status isc3_env_create(const isc3_env_def* def, isc3_env_id* out) {
  return capi::guard("isc3_env_create", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_env_id{0, 0};
    check_def(def);
    *out = add_env(builder_from_def(*def));
    return ISC3_OK;
  });
}

isc3_status isc3_env_destroy(isc3_env_id id) {
  return capi::guard("isc3_env_destroy", [&] {
    envs().remove(id.index, id.generation);  // freed here, or by the last call still running on it
    return ISC3_OK;
  });
}

int isc3_env_is_valid(isc3_env_id id) { return envs().find(id.index, id.generation) != nullptr; }

isc3_status isc3_env_spec(isc3_env_id id, int agent, isc3_space_spec* obs, isc3_space_spec* act) {
  return with_env("isc3_env_spec", id, [&](EnvEntry& en) {
    need(agent == ISC3_AGENT_UPDATE || agent == ISC3_AGENT_GAIN,
         "agent = " + std::to_string(agent) + " is not ISC3_AGENT_UPDATE (0) or ISC3_AGENT_GAIN (1)");
    need(obs != nullptr || act != nullptr, "both spec outputs are NULL");
    check_size(obs, "observation", "isc3_space_spec");
    check_size(act, "action", "isc3_space_spec");
    fill_specs(en.env->config(), agent, obs, act);
    return ISC3_OK;
  });
}

isc3_status isc3_env_reset(isc3_env_id id, uint64_t seed, float* update_obs) {
  return with_env("isc3_env_reset", id, [&](EnvEntry& en) {
    const UpdateObs o = en.env->reset(seed);
    en.trail.clear();
    en.stepped = false;
    en.was_reset = true;
    if (update_obs) write_update_obs(o, update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step_update(isc3_env_id id, int32_t a, float* gain_obs) {
  return with_env("isc3_env_step_update", id, [&](EnvEntry& en) {
    check_update(*en.env, -1, &a, kEnvCalls);
    const GainObs g = apply_update(*en.env, a);
    if (gain_obs) write_gain_obs(g, gain_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step_gain(isc3_env_id id, float k, isc3_step_info* info, float* update_obs) {
  return with_env("isc3_env_step_gain", id, [&](EnvEntry& en) {
    check_awaiting_gain(*en.env, -1, kEnvCalls);
    check_gain(*en.env, -1, &k);
    check_size(info, "info", "isc3_step_info");
    const SlotInfo s = apply_gain(en, k);
    if (info) fill_info(s, info);
    if (update_obs) write_update_obs(en.env->update_obs(), update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_step(isc3_env_id id, int32_t a, float k, isc3_step_info* info, float* update_obs,
                          float* gain_obs) {
  return with_env("isc3_env_step", id, [&](EnvEntry& en) {
    // Both phases' checks before anything moves: a failing call leaves the env where it was.
    check_update(*en.env, -1, &a, {"isc3_env_reset", "isc3_env_step", "isc3_env_step_gain"});
    check_gain(*en.env, -1, &k);
    check_size(info, "info", "isc3_step_info");
    const GainObs g = apply_update(*en.env, a);
    if (gain_obs) write_gain_obs(g, gain_obs);
    const SlotInfo s = apply_gain(en, k);
    if (info) fill_info(s, info);
    if (update_obs) write_update_obs(en.env->update_obs(), update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_env_render(isc3_env_id id, uint8_t* rgb, int32_t width, int32_t height) {
  return with_env("isc3_env_render", id, [&](EnvEntry& en) {
    need(rgb != nullptr, "rgb is NULL");
    need(width >= 16 && width <= 8192 && height >= 16 && height <= 8192,
         "size " + std::to_string(width) + "x" + std::to_string(height) + " is out of range [16, 8192] per side");
    if (!en.was_reset) throw StateError("nothing to render yet: call isc3_env_reset first");
    const TeleopEnv& e = *en.env;
    const Config& cfg = e.config();
    if (!en.robot) en.robot = std::make_unique<RobotModel>(RobotModel::load_urdf(assets_dir() + "/panda/panda.urdf"));
    if (!en.trail.enabled()) en.trail.enable(kTrailSeconds, cfg.time.slot_hz, int(e.plant().joint_positions().size()));
    if (en.trail.size() == 0) {  // the trail starts at the current state
      if (en.stepped && en.last.fault) throw StateError("the episode ended in a physics fault: call isc3_env_reset");
      const Eigen::Vector3d hand = e.plant().hand_mm();
      const double psnr = psnr_from_sigma2(e.sigma2_mm2(), panda_range_sq_mm2(cfg.spaces));
      if (en.stepped)
        en.trail.record(en.last.x_hat_b, hand, e.plant().joint_positions(), en.last.a == 1, !en.last.delivered,
                        en.last.e_mm, en.last.psnr_db);
      else
        en.trail.record(hand, hand, e.plant().joint_positions(), false, false, 0.0, psnr);
    }
    const auto& sp = cfg.spaces;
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
    o.slot_hz = cfg.time.slot_hz;
    o.workspace_origin_m = o.render.workspace_origin_m;
    o.trail_s = 0;  // the whole recorded trail (its last kTrailSeconds)
    const SlotSeries series = en.trail.series();
    const FrameState st = trajectory_frame(*en.robot, series, int64_t(series.size()) - 1, o);
    en.renderer->draw(st);
    en.renderer->read_rgb(rgb);
    return ISC3_OK;
  });
}

isc3_status isc3_env_episode_slots(isc3_env_id id, int64_t* out) {
  return with_env("isc3_env_episode_slots", id, [&](EnvEntry& en) {
    need(out != nullptr, "out is NULL");
    *out = en.env->episode_slots();
    return ISC3_OK;
  });
}

isc3_status isc3_env_slot_hz(isc3_env_id id, double* out) {
  return with_env("isc3_env_slot_hz", id, [&](EnvEntry& en) {
    need(out != nullptr, "out is NULL");
    *out = en.env->config().time.slot_hz;
    return ISC3_OK;
  });
}

isc3_status isc3_env_next_gain_obs(isc3_env_id id, float* out) {
  return with_env("isc3_env_next_gain_obs", id, [&](EnvEntry& en) {
    need(out != nullptr, "out is NULL");
    if (!en.env->started()) throw StateError("call isc3_env_reset first");
    const GainObs g = en.env->next_gain_obs();
    for (int j = 0; j < kGainObsDim; ++j) out[j] = float(g[j]);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_create(const isc3_env_def* def, int32_t n, int32_t threads, isc3_vec_id* out) {
  return capi::guard("isc3_vec_create", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_vec_id{0, 0};
    check_def(def);
    check_vec_size(n, threads);
    *out = add_vec(builder_from_def(*def), n, threads);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_destroy(isc3_vec_id id) {
  return capi::guard("isc3_vec_destroy", [&] {
    vecs().remove(id.index, id.generation);  // freed here, or by the last call still running on it
    return ISC3_OK;
  });
}

isc3_status isc3_vec_size(isc3_vec_id id, int32_t* n) {
  return with_vec("isc3_vec_size", id, [&](VectorEnv& v) {
    need(n != nullptr, "n is NULL");
    *n = v.size();
    return ISC3_OK;
  });
}

isc3_status isc3_vec_reset(isc3_vec_id id, uint64_t seed, float* update_obs) {
  return with_vec("isc3_vec_reset", id, [&](VectorEnv& v) {
    v.reset(seed, update_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step_update(isc3_vec_id id, const int32_t* a, float* gain_obs) {
  return with_vec("isc3_vec_step_update", id, [&](VectorEnv& v) {
    for (int i = 0; i < v.size(); ++i) check_update(v.env(i), i, a, kVecCalls);
    v.step_update(a, gain_obs);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step_gain(isc3_vec_id id, const float* k, isc3_step_info* info, float* update_obs) {
  return with_vec("isc3_vec_step_gain", id, [&](VectorEnv& v) {
    check_size(info, "info", "isc3_step_info");
    for (int i = 0; i < v.size(); ++i) {
      check_awaiting_gain(v.env(i), i, kVecCalls);
      check_gain(v.env(i), i, k);
    }
    std::vector<SlotInfo>& rows = vec_rows(v.size());
    v.step_gain(k, rows.data(), update_obs);
    write_infos(rows, info);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_step(isc3_vec_id id, const int32_t* a, const float* k, isc3_step_info* info, float* update_obs,
                          float* gain_obs) {
  return with_vec("isc3_vec_step", id, [&](VectorEnv& v) {
    // Both phases' checks before anything moves, then one fused pool dispatch (VectorEnv::step).
    check_size(info, "info", "isc3_step_info");
    for (int i = 0; i < v.size(); ++i) {
      check_update(v.env(i), i, a, {"isc3_vec_reset", "isc3_vec_step", "isc3_vec_step_gain"});
      check_gain(v.env(i), i, k);
    }
    std::vector<SlotInfo>& rows = vec_rows(v.size());
    v.step(a, k, rows.data(), update_obs, gain_obs);
    write_infos(rows, info);
    return ISC3_OK;
  });
}

isc3_status isc3_model_create(const isc3_env_def* def, isc3_model_id* out) {
  return capi::guard("isc3_model_create", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_model_id{0, 0};
    check_def(def);
    auto obj = std::make_shared<ModelRegistry::Object>();
    obj->value = builder_from_def(*def);
    auto [idx, gen] = models().add(std::move(obj));
    *out = isc3_model_id{idx, gen};
    return ISC3_OK;
  });
}

isc3_status isc3_model_destroy(isc3_model_id id) {
  return capi::guard("isc3_model_destroy", [&] {
    models().remove(id.index, id.generation);  // the shared state lives on in the envs made from it
    return ISC3_OK;
  });
}

int isc3_model_is_valid(isc3_model_id id) { return models().find(id.index, id.generation) != nullptr; }

isc3_status isc3_env_create_from_model(isc3_model_id model, isc3_env_id* out) {
  return capi::guard("isc3_env_create_from_model", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_env_id{0, 0};
    const Model m = models().get(model.index, model.generation)->value;  // alive even if destroyed now
    *out = add_env(m);
    return ISC3_OK;
  });
}

isc3_status isc3_vec_create_from_model(isc3_model_id model, int32_t n, int32_t threads, isc3_vec_id* out) {
  return capi::guard("isc3_vec_create_from_model", [&] {
    need(out != nullptr, "out is NULL");
    *out = isc3_vec_id{0, 0};
    const Model m = models().get(model.index, model.generation)->value;
    check_vec_size(n, threads);
    *out = add_vec(m, n, threads);
    return ISC3_OK;
  });
}

}  // extern "C"
