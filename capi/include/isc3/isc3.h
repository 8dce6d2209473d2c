/* isc3: the stable C ABI (C99). Every call returns an isc3_status; on failure the message is in
 * isc3_last_error() (thread-local, valid until the next isc3 call on the same thread).
 * Nothing in this library aborts, exits or throws across this boundary. */
#ifndef ISC3_ISC3_H
#define ISC3_ISC3_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define ISC3_API __declspec(dllexport)
#else
#define ISC3_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped on every incompatible change of a struct or a call below. */
#define ISC3_ABI_VERSION 1

typedef enum isc3_status {
  ISC3_OK = 0,
  ISC3_ERR_INVALID_ARGUMENT = 1, /* null pointer, wrong size, NaN/Inf, out-of-range value */
  ISC3_ERR_STALE_HANDLE = 2,     /* destroyed or never-created handle */
  ISC3_ERR_ABI_MISMATCH = 3,     /* header and library disagree on ISC3_ABI_VERSION */
  ISC3_ERR_CONFIG = 4,           /* bad configuration (message names key, value, range) */
  ISC3_ERR_IO = 5,               /* file missing, unreadable, corrupt */
  ISC3_ERR_STATE = 6,            /* call not valid now (e.g. step before reset) */
  ISC3_ERR_INTERNAL = 7          /* a bug: please report with the message */
} isc3_status;

typedef struct isc3_version_info {
  int major, minor, patch;
  int abi; /* ISC3_ABI_VERSION of the library */
} isc3_version_info;

/* Library version and ABI version. */
ISC3_API isc3_version_info isc3_version(void);

/* The message of the last failed call on this thread ("" if none). Valid until the next isc3 call
 * on this thread. */
ISC3_API const char* isc3_last_error(void);


/* ------------------------------------------------------------------ handles
 * Handles are small value structs (Box2D style): all-zero is null; a destroyed handle is detected
 * (ISC3_ERR_STALE_HANDLE) because its generation no longer matches. */
typedef struct isc3_env_id {
  uint32_t index;
  uint32_t generation;
} isc3_env_id;

typedef struct isc3_vec_id {
  uint32_t index;
  uint32_t generation;
} isc3_vec_id;

/* ------------------------------------------------------------------ definition
 * Fill with isc3_default_env_def(), then change what you need. */
typedef struct isc3_env_def {
  int abi_version;          /* ISC3_ABI_VERSION of the caller's header: checked at create */
  size_t struct_size;       /* sizeof(isc3_env_def) of the caller: checked at create */
  const char* config_toml;  /* TOML text (see `isc3 config --defaults`); NULL: defaults. Copied. */
  const char* config_path;  /* a TOML file instead of config_toml (giving both is ISC3_ERR_CONFIG);
                               NULL: none. */
  double psnr_db;           /* > -1000: fixed PSNR (dB) for every episode, overriding [env] psnr_mode;
                               default -1e9 (use the config). Range [-20, 120]. */
  int64_t episode_slots;    /* > 0: slots per episode, overriding [episode] length_slots; default 0 */
} isc3_env_def;

ISC3_API isc3_env_def isc3_default_env_def(void);

/* ------------------------------------------------------------------ agents, observations, actions
 * Two agents act in each slot, update (Tx) first, then gain (Rx):
 *   update: observation (3) float32 [m_i (SFE statistic), tau_i (slots since the last send),
 *           sigma^2 (mm^2)]; action int32 a in {0, 1} (1 = send).
 *   gain:   observation (5) float32 [dx (3, mm) = reconstruction - hand, a_i as seen by the Rx
 *           (1 if a packet arrived), sigma^2 (mm^2)]; action float32 k in [-1, 1]
 *           (clipped), K = K_max (1 + k) / 2.
 * The first [episode] warmup_slots slots force a = 1. */
#define ISC3_AGENT_UPDATE 0
#define ISC3_AGENT_GAIN 1
#define ISC3_UPDATE_OBS_DIM 3
#define ISC3_GAIN_OBS_DIM 5

typedef enum isc3_dtype { ISC3_FLOAT32 = 0, ISC3_INT32 = 1 } isc3_dtype;

typedef struct isc3_space_spec {
  char name[32];     /* e.g. "update.observation" */
  isc3_dtype dtype;
  int discrete;      /* 1: values 0 .. n-1 */
  int64_t n;         /* number of discrete values (discrete only) */
  int ndim;          /* 1 */
  int64_t shape[4];
  double low[8];     /* per element bounds (first shape[0] entries); +-1e300 for unbounded */
  double high[8];
} isc3_space_spec;

/* What happened in one slot. Positions in Panda-space mm (workspace frame). */
typedef struct isc3_step_info {
  int64_t slot;           /* index in the episode */
  int32_t a;              /* applied update decision (forced to 1 in warm-up) */
  int32_t delivered;      /* 1 if a packet reached the Rx */
  int32_t warmup;
  int32_t terminated;     /* end of the trajectory segment */
  int32_t truncated;      /* step limit or physics fault */
  int32_t fault;          /* the physics produced NaN/Inf; the episode was cut */
  double reward_update;   /* r_i */
  double reward_gain;     /* -v_i */
  double e_mm;            /* control error ||hand - sensed target|| */
  double gain_K;          /* 1/s */
  double dc;              /* duty cycle so far */
  double sigma2_mm2;      /* total noise variance per axis */
  double psnr_db;
  double x_hat_b[3];      /* sensed target */
  double x_tilde[3];      /* Rx reconstruction */
  double x_bar[3];        /* hand after the slot */
} isc3_step_info;

/* ------------------------------------------------------------------ single environment */

/* Creates an environment. On failure *out is null and the message says why (config key, value,
 * range, file:line). */
ISC3_API isc3_status isc3_env_create(const isc3_env_def* def, isc3_env_id* out);
/* Same, with config TOML text only (NULL: defaults). */
ISC3_API isc3_status isc3_env_create_toml(const char* config_toml, isc3_env_id* out);
ISC3_API isc3_status isc3_env_destroy(isc3_env_id env);
ISC3_API int isc3_env_is_valid(isc3_env_id env);

/* Observation and action spaces of an agent (ISC3_AGENT_UPDATE or ISC3_AGENT_GAIN). */
ISC3_API isc3_status isc3_env_spec(isc3_env_id env, int agent, isc3_space_spec* observation,
                                   isc3_space_spec* action);

/* New episode from seed. update_obs: caller buffer of ISC3_UPDATE_OBS_DIM floats (may be NULL). */
ISC3_API isc3_status isc3_env_reset(isc3_env_id env, uint64_t seed, float* update_obs);

/* Phase 1 of a slot: the update action. gain_obs: ISC3_GAIN_OBS_DIM floats (may be NULL). */
ISC3_API isc3_status isc3_env_step_update(isc3_env_id env, int32_t a, float* gain_obs);
/* Phase 2: the gain action; moves the robot one slot. info may be NULL; update_obs (3 floats, may
 * be NULL) receives the next slot's update observation (unchanged when the episode ended). */
ISC3_API isc3_status isc3_env_step_gain(isc3_env_id env, float k, isc3_step_info* info, float* update_obs);
/* Both phases. The gain action k is applied after a (use the two-phase calls when the gain agent
 * must see this slot's gain observation). gain_obs (5 floats, may be NULL) receives the gain
 * observation the slot used. */
ISC3_API isc3_status isc3_env_step(isc3_env_id env, int32_t a, float k, isc3_step_info* info, float* update_obs,
                                   float* gain_obs);
/* Renders the current state off-screen (OSMesa): the arm, the last 2 s of the pen's and the hand's
 * paths, sent samples and predicted stretches. rgb: caller buffer of width * height * 3 bytes, rows
 * top-down (an "rgb_array"). width, height in [16, 8192]. Needs at least one stepped slot. */
ISC3_API isc3_status isc3_env_render(isc3_env_id env, uint8_t* rgb, int32_t width, int32_t height);
/* Number of slots of the current episode. */
ISC3_API isc3_status isc3_env_episode_slots(isc3_env_id env, int64_t* out);

/* ------------------------------------------------------------------ vector environment
 * n environments stepped on a thread pool; env i is seeded seed + i and equals a single env reset
 * with seed + i. Auto-reset: when env i ends (terminated or truncated), the info row reports the
 * final slot and the observation rows already hold the first observation of its next episode,
 * reset with seed + i + n * (episode count of env i). Buffers are row-major (n x dim). */
ISC3_API isc3_status isc3_vec_create(const isc3_env_def* def, int32_t n, int32_t threads, isc3_vec_id* out);
ISC3_API isc3_status isc3_vec_destroy(isc3_vec_id vec);
ISC3_API isc3_status isc3_vec_size(isc3_vec_id vec, int32_t* n);
ISC3_API isc3_status isc3_vec_reset(isc3_vec_id vec, uint64_t seed, float* update_obs /* n x 3 */);
ISC3_API isc3_status isc3_vec_step_update(isc3_vec_id vec, const int32_t* a /* n */, float* gain_obs /* n x 5 */);
ISC3_API isc3_status isc3_vec_step_gain(isc3_vec_id vec, const float* k /* n */, isc3_step_info* info /* n */,
                                        float* update_obs /* n x 3 */);
ISC3_API isc3_status isc3_vec_step(isc3_vec_id vec, const int32_t* a, const float* k, isc3_step_info* info,
                                   float* update_obs, float* gain_obs);

#ifdef __cplusplus
}
#endif

#endif /* ISC3_ISC3_H */
