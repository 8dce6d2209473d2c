/* isc3: the stable C ABI (C99). Every call returns an isc3_status; on failure the message is in
 * isc3_last_error() (thread-local, valid until the next isc3 call on the same thread).
 * Nothing in this library aborts, exits or throws across this boundary.
 *
 * Units: positions and distances in mm (Panda workspace frame), variances in mm^2, time in slots
 * (the slot rate is [time] slot_hz of the config, 120 Hz by default), PSNR in dB, gains in 1/s,
 * rewards dimensionless (see docs/env.md), fractions in [0, 1].
 *
 * Threading
 *   - Calls on different handles may run concurrently on any threads.
 *   - Calls on one handle are serialised by the library: a second thread calling into an env or a
 *     vector env that another thread is inside waits until that call returns. The result is as if
 *     the calls ran one after the other, in some order; interleaving two episodes' steps on one
 *     handle is still the caller's business.
 *   - Destroying a handle while another thread is inside a call on it is safe: the running call
 *     finishes on a live object, the handle is stale from the moment destroy returns, and the
 *     object is freed when the last running call on it returns.
 *   - A vector env steps its envs on its own pool of `threads` worker threads (created at
 *     isc3_vec_create, joined at destroy); a vector call returns when every env has finished.
 *   - A model (isc3_model_id) is immutable: isc3_env_create_from_model and isc3_vec_create_from_model
 *     on one model run in parallel on any threads (they take no lock), and isc3_model_destroy may
 *     come at any time (see "model" below).
 *   - isc3_env_render draws with the env's own off-screen context, on the calling thread (OSMesa's
 *     llvmpipe may add its own worker threads; LP_NUM_THREADS=0 keeps it on the calling thread).
 *   - isc3_last_error() is per thread. isc3_version() may be called at any time. */
#ifndef ISC3_ISC3_H
#define ISC3_ISC3_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* ISC3_API: exported when building libisc3 (ISC3_BUILDING_LIBRARY), imported when using it. */
#if defined(_WIN32)
#if defined(ISC3_BUILDING_LIBRARY)
#define ISC3_API __declspec(dllexport)
#else
#define ISC3_API __declspec(dllimport)
#endif
#elif defined(ISC3_BUILDING_LIBRARY)
#define ISC3_API __attribute__((visibility("default")))
#else
#define ISC3_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* The version of this header (the project version; a mismatch with the build fails to compile
 * libisc3); isc3_version() gives the library's at run time. */
#define ISC3_VERSION_MAJOR 0
#define ISC3_VERSION_MINOR 1
#define ISC3_VERSION_PATCH 0
/* Bumped on every incompatible change of a struct or a call below (docs/capi.md lists them). */
#define ISC3_ABI_VERSION 3

typedef enum isc3_status {
  ISC3_OK = 0,
  ISC3_ERR_INVALID_ARGUMENT = 1, /* null pointer, wrong struct size, NaN/Inf, out-of-range value */
  ISC3_ERR_STALE_HANDLE = 2,     /* null, destroyed, never-created or other-kind handle */
  ISC3_ERR_ABI_MISMATCH = 3,     /* def.abi_version or def.struct_size differ from the library's */
  ISC3_ERR_CONFIG = 4,           /* bad configuration (message names key, value, range) */
  ISC3_ERR_IO = 5,               /* file missing, unreadable, not a regular file, too large, corrupt */
  ISC3_ERR_STATE = 6,            /* call not valid now (e.g. step before reset) */
  ISC3_ERR_INTERNAL = 7          /* a bug: please report with the message */
} isc3_status;

/* Messages are at most this many bytes (longer ones are cut, ending in "..."). */
#define ISC3_MAX_ERROR_BYTES 1024

typedef struct isc3_version_info {
  uint32_t struct_size; /* sizeof(isc3_version_info) of the library */
  int32_t major, minor, patch;
  int32_t abi;          /* ISC3_ABI_VERSION of the library */
} isc3_version_info;

/* Library version and ABI version. */
ISC3_API isc3_version_info isc3_version(void);

/* The message of the last failed call on this thread ("" if none), naming the call. Valid until
 * the next isc3 call on this thread. */
ISC3_API const char* isc3_last_error(void);

/* ------------------------------------------------------------------ handles
 * Handles are small value structs (Box2D style): all-zero is null; a destroyed handle is detected
 * (ISC3_ERR_STALE_HANDLE) because its generation no longer matches; a handle of one kind (env,
 * vector env, model) given where another kind is expected is ISC3_ERR_STALE_HANDLE too (the index
 * carries the kind). */
typedef struct isc3_env_id {
  uint32_t index;
  uint32_t generation;
} isc3_env_id;

typedef struct isc3_vec_id {
  uint32_t index;
  uint32_t generation;
} isc3_vec_id;

typedef struct isc3_model_id {
  uint32_t index;
  uint32_t generation;
} isc3_model_id;

/* ------------------------------------------------------------------ definition
 * Fill with isc3_default_env_def() (inline: it records this header's ABI version and struct
 * size, which isc3_env_create, isc3_vec_create and isc3_model_create check against the
 * library's), then change what you need. Strings are copied at create. */
#define ISC3_PSNR_FROM_CONFIG (-1e9)

typedef struct isc3_env_def {
  uint32_t struct_size;      /* sizeof(isc3_env_def) of the caller's header */
  int32_t abi_version;       /* ISC3_ABI_VERSION of the caller's header */
  const char* config_toml;   /* TOML text (see `isc3 config --defaults`); NULL: defaults */
  const char* config_path;   /* a TOML file instead (at most 1 MiB; giving both is ISC3_ERR_CONFIG;
                                missing, unreadable or not a regular file: ISC3_ERR_IO); NULL: none */
  double psnr_db;            /* dB in [-20, 120]: fixed PSNR for every episode, overriding [env]
                                psnr_mode; ISC3_PSNR_FROM_CONFIG (default): the config's. NaN: CONFIG */
  int64_t episode_slots;     /* slots in [1, 1e8]: overrides [episode] length_slots; 0 (default): the config's */
  const char* update_policy; /* overrides [env] update_policy: "external", "always", "every_s" or
                                "model"; NULL (default): the config's */
  const char* gain_policy;   /* overrides [env] gain_policy: "external", "fixed" or "model";
                                NULL (default): the config's */
} isc3_env_def;

static inline isc3_env_def isc3_default_env_def(void) {
  isc3_env_def d;
  memset(&d, 0, sizeof d);
  d.struct_size = (uint32_t)sizeof(isc3_env_def);
  d.abi_version = ISC3_ABI_VERSION;
  d.psnr_db = ISC3_PSNR_FROM_CONFIG;
  return d;
}

/* ------------------------------------------------------------------ agents, observations, actions
 * Two agents act in each slot, update (Tx) first, then gain (Rx):
 *   update: observation (3) float32 [m_i (SFE statistic, unbounded), tau_i (slots since
 *           the last send, in [0, [episode] length_slots]), sigma^2 (mm^2, in [0, the variance at
 *           -20 dB])]; action int32 a in {0, 1} (1 = send).
 *   gain:   observation (5) float32 [dx (3, mm) = reconstruction - hand, a_i as seen by the Rx
 *           (1 if a packet arrived), sigma^2 (mm^2)]; action float32 k in [-1, 1]
 *           (clipped), K = K_max (1 + k) / 2 (1/s).
 * The first [episode] warmup_slots slots force a = 1. */
#define ISC3_AGENT_UPDATE 0
#define ISC3_AGENT_GAIN 1
#define ISC3_UPDATE_OBS_DIM 3
#define ISC3_GAIN_OBS_DIM 5

typedef enum isc3_dtype { ISC3_FLOAT32 = 0, ISC3_INT32 = 1 } isc3_dtype;

/* Set struct_size = sizeof(isc3_space_spec) before isc3_env_spec. */
typedef struct isc3_space_spec {
  uint32_t struct_size;
  char name[32];     /* e.g. "update.observation", NUL-terminated */
  int32_t dtype;     /* isc3_dtype */
  int32_t discrete;  /* 1: values 0 .. n-1 */
  int64_t n;         /* number of discrete values (discrete only) */
  int32_t ndim;      /* 1 */
  int64_t shape[4];
  double low[8];     /* per element bounds (first shape[0] entries), in the element's unit;
                        -INFINITY / +INFINITY where unbounded */
  double high[8];
} isc3_space_spec;

/* What happened in one slot. Positions in Panda-space mm (workspace frame). Set struct_size =
 * sizeof(isc3_step_info) (in the first row for the vector calls) before the first step; the
 * library writes it back into every row it fills. */
typedef struct isc3_step_info {
  uint32_t struct_size;
  int32_t a;              /* applied update decision (forced to 1 in warm-up) */
  int64_t slot;           /* index in the episode, from 0 */
  int32_t delivered;      /* 1 if a packet reached the Rx */
  int32_t warmup;         /* 1 in the warm-up slots */
  int32_t terminated;     /* 1 at the end of the trajectory segment */
  int32_t truncated;      /* 1 at the step limit or a physics fault */
  int32_t fault;          /* 1: the physics produced NaN/Inf; the episode was cut */
  int32_t reserved;       /* 0 */
  double reward_update;   /* r_i of the update agent (dimensionless, docs/env.md) */
  double reward_gain;     /* -v_i of the gain agent: minus the Huber loss of e_mm (mm) */
  double e_mm;            /* control error ||hand - sensed target|| (mm) */
  double gain_K;          /* applied control gain K (1/s) */
  double dc;              /* duty cycle of the episode so far, a fraction in [0, 1] */
  double sigma2_mm2;      /* total noise variance per axis (mm^2) */
  double psnr_db;         /* PSNR of the episode (dB) */
  double x_hat_b[3];      /* sensed target (mm) */
  double x_tilde[3];      /* Rx reconstruction (mm) */
  double x_bar[3];        /* hand after the slot (mm) */
} isc3_step_info;

/* ------------------------------------------------------------------ single environment */

/* Creates an environment, reading the def's config and every file it names (to make many envs of
 * one def, make a model once: isc3_model_create). On failure *out is null and the message says why
 * (config key, value, range, file:line). */
ISC3_API isc3_status isc3_env_create(const isc3_env_def* def, isc3_env_id* out);
/* isc3_env_create with the default def and config TOML text (NULL: defaults). Inline, so the def
 * records this header's ABI version and size and the library checks them; messages name
 * isc3_env_create. */
static inline isc3_status isc3_env_create_toml(const char* config_toml, isc3_env_id* out) {
  isc3_env_def d = isc3_default_env_def();
  d.config_toml = config_toml;
  return isc3_env_create(&d, out);
}
ISC3_API isc3_status isc3_env_destroy(isc3_env_id env);
ISC3_API int isc3_env_is_valid(isc3_env_id env);

/* Observation and action spaces of an agent (ISC3_AGENT_UPDATE or ISC3_AGENT_GAIN). Either
 * output may be NULL, not both. */
ISC3_API isc3_status isc3_env_spec(isc3_env_id env, int agent, isc3_space_spec* observation,
                                   isc3_space_spec* action);

/* New episode from seed (any value). update_obs: caller buffer of ISC3_UPDATE_OBS_DIM floats (may
 * be NULL). */
ISC3_API isc3_status isc3_env_reset(isc3_env_id env, uint64_t seed, float* update_obs);

/* Phase 1 of a slot: the update action. gain_obs: ISC3_GAIN_OBS_DIM floats (may be NULL). */
ISC3_API isc3_status isc3_env_step_update(isc3_env_id env, int32_t a, float* gain_obs);
/* Phase 2: the gain action; moves the robot one slot. info may be NULL; update_obs (3 floats, may
 * be NULL) receives the next slot's update observation (unchanged when the episode ended). */
ISC3_API isc3_status isc3_env_step_gain(isc3_env_id env, float k, isc3_step_info* info, float* update_obs);
/* Both phases. The gain action k is applied after a (use the two-phase calls when the gain agent
 * must see this slot's gain observation). gain_obs (5 floats, may be NULL) receives the gain
 * observation the slot used. Both actions are checked before either phase runs: a failing call
 * leaves the env as it was. */
ISC3_API isc3_status isc3_env_step(isc3_env_id env, int32_t a, float k, isc3_step_info* info, float* update_obs,
                                   float* gain_obs);
/* Renders the current state off-screen (OSMesa): the arm, the last 2 s of the pen's and the hand's
 * paths since rendering began (the trail is recorded from the first render call of the env on),
 * sent samples and predicted stretches. rgb: caller buffer of width * height * 3 bytes, rows
 * top-down (an "rgb_array"). width, height in [16, 8192]. Needs a reset. */
ISC3_API isc3_status isc3_env_render(isc3_env_id env, uint8_t* rgb, int32_t width, int32_t height);
/* Number of slots of the current episode. */
ISC3_API isc3_status isc3_env_episode_slots(isc3_env_id env, int64_t* out);
/* The slot rate ([time] slot_hz, Hz): one step is 1 / slot_hz seconds (the render frame rate). */
ISC3_API isc3_status isc3_env_slot_hz(isc3_env_id env, double* out);
/* The gain agent's observation of the Rx after the last slot's motion, before the next slot's packet:
 * [x~ - x_bar (3, mm), 1 if a packet arrived in the last slot, sigma^2 (mm^2)]; right after a reset
 * [0, 0, 0, 0, sigma^2]. What a caller that gives both agents their actions at once (a parallel-agents
 * view such as PettingZoo's) shows the gain agent. out: ISC3_GAIN_OBS_DIM floats. Needs a reset. */
ISC3_API isc3_status isc3_env_next_gain_obs(isc3_env_id env, float* out /* ISC3_GAIN_OBS_DIM */);

/* ------------------------------------------------------------------ vector environment
 * n in [1, 65536] environments stepped on threads in [1, 256] worker threads; env i is seeded
 * seed + i and equals a single env reset with seed + i. Auto-reset: when env i ends (terminated or
 * truncated), the info row reports the final slot and the observation rows already hold the first
 * observation of its next episode, reset with seed + i + n * (episode count of env i). Buffers are
 * row-major (n x dim). Every action is checked before any env moves: a call failing on a bad
 * action or a wrong phase changes nothing. */
ISC3_API isc3_status isc3_vec_create(const isc3_env_def* def, int32_t n, int32_t threads, isc3_vec_id* out);
ISC3_API isc3_status isc3_vec_destroy(isc3_vec_id vec);
ISC3_API isc3_status isc3_vec_size(isc3_vec_id vec, int32_t* n);
ISC3_API isc3_status isc3_vec_reset(isc3_vec_id vec, uint64_t seed, float* update_obs /* n x 3 */);
ISC3_API isc3_status isc3_vec_step_update(isc3_vec_id vec, const int32_t* a /* n */, float* gain_obs /* n x 5 */);
ISC3_API isc3_status isc3_vec_step_gain(isc3_vec_id vec, const float* k /* n */, isc3_step_info* info /* n */,
                                        float* update_obs /* n x 3 */);
ISC3_API isc3_status isc3_vec_step(isc3_vec_id vec, const int32_t* a, const float* k, isc3_step_info* info,
                                   float* update_obs, float* gain_obs);

/* ------------------------------------------------------------------ model: one definition, many envs
 * A model is what every env of one def shares, made once (MuJoCo's mjModel beside each env's
 * mjData): the config, parsed and checked, the trajectories and the learned modules' weights, each
 * file read once by isc3_model_create. It is immutable. An env or vector env made from it owns only
 * its mutable state (plant, channel, recurrent states, activations) and plays, bit for bit, like one
 * that isc3_env_create / isc3_vec_create make from the same def.
 * Reference-counted: every env and vector env made from a model keeps the shared state alive.
 * isc3_model_destroy may be called at any time, also while its envs are being used: the model handle
 * is stale from then on (no new envs from it), its envs keep working, and the shared state is freed
 * with the last of them. */

/* Reads and checks the def as isc3_env_create does (the same checks and statuses). On failure *out is
 * null. */
ISC3_API isc3_status isc3_model_create(const isc3_env_def* def, isc3_model_id* out);
ISC3_API isc3_status isc3_model_destroy(isc3_model_id model);
ISC3_API int isc3_model_is_valid(isc3_model_id model);
/* A new environment of the model (reads no config, trajectory or model file). On failure *out is
 * null. */
ISC3_API isc3_status isc3_env_create_from_model(isc3_model_id model, isc3_env_id* out);
/* A new vector env of n envs of the model on `threads` worker threads (the ranges and semantics of
 * isc3_vec_create). On failure *out is null. */
ISC3_API isc3_status isc3_vec_create_from_model(isc3_model_id model, int32_t n, int32_t threads, isc3_vec_id* out);

#ifdef __cplusplus
}
#endif

#endif /* ISC3_ISC3_H */
