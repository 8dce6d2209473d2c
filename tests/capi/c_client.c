/* A C99 client of libisc3: every call and every error path of the C ABI. Exit 0 on success. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "isc3/isc3.h"

static int failures = 0;
#define CHECK(cond)                                                        \
  do {                                                                     \
    if (!(cond)) {                                                         \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                          \
    }                                                                      \
  } while (0)
#define CHECK_STATUS(call, want)                                                                       \
  do {                                                                                                 \
    isc3_status s_ = (call);                                                                           \
    if (s_ != (want)) {                                                                                \
      fprintf(stderr, "%s:%d: %s returned %d, want %d (%s)\n", __FILE__, __LINE__, #call, (int)s_, \
              (int)(want), isc3_last_error());                                                         \
      ++failures;                                                                                      \
    }                                                                                                  \
  } while (0)
#define CHECK_MSG(fragment)                                                                \
  do {                                                                                     \
    if (!strstr(isc3_last_error(), (fragment))) {                                          \
      fprintf(stderr, "%s:%d: message '%s' lacks '%s'\n", __FILE__, __LINE__, isc3_last_error(), \
              (fragment));                                                                 \
      ++failures;                                                                          \
    }                                                                                      \
  } while (0)

#define SMALL "[episode]\nlength_slots = 120\nwarmup_slots = 10\n[env]\npsnr_mode = \"fixed\"\n"
static const char* kSmall = SMALL;

/* The learned modules from assets/models (ISC3_SOURCE_DIR: the source tree, set by CMake): the MINE
 * SFE and the streaming LSTM SFR with external agents, and with the learned agents too (D3QN update,
 * TD3 gain; the actions passed are then ignored). */
#ifndef ISC3_SOURCE_DIR
#error "ISC3_SOURCE_DIR (the source tree, whose assets/models the model tests load) is not defined"
#endif
#define MODEL_FILE(name) "'" ISC3_SOURCE_DIR "/assets/models/" name "'"
#define LEARNED_MODULES SMALL "sfe_model = " MODEL_FILE("sfe_mine.isc3nn") "\nsfr_model = " MODEL_FILE("sfr_lstm.isc3nn") "\n"
static const char* kLearnedModules = LEARNED_MODULES;
static const char* kLearned = LEARNED_MODULES "update_policy = \"model\"\nupdate_model = " MODEL_FILE(
    "hr-madrl_update.isc3nn") "\ngain_policy = \"model\"\ngain_model = " MODEL_FILE("hr-madrl_gain.isc3nn") "\n";

static void test_version(void) {
  isc3_version_info v = isc3_version();
  CHECK(v.abi == ISC3_ABI_VERSION);
  CHECK(v.struct_size == sizeof v);
  CHECK(v.major == ISC3_VERSION_MAJOR && v.minor == ISC3_VERSION_MINOR && v.patch == ISC3_VERSION_PATCH);
  CHECK(v.major >= 0 && v.minor >= 0);
}

static void test_create_errors(void) {
  isc3_env_id env;
  isc3_env_def def = isc3_default_env_def();
  CHECK_STATUS(isc3_env_create(NULL, &env), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_env_create(&def, NULL), ISC3_ERR_INVALID_ARGUMENT);
  def.abi_version = ISC3_ABI_VERSION + 1;
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_ABI_MISMATCH);
  CHECK_MSG("ABI");
  CHECK(env.index == 0 && env.generation == 0);
  def = isc3_default_env_def();
  def.struct_size = sizeof(def) - 8;
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_ABI_MISMATCH);
  CHECK_STATUS(isc3_env_create_toml("[channel]\nloss_p = 2.0\n", &env), ISC3_ERR_CONFIG);
  CHECK_MSG("channel.loss_p");
  CHECK_MSG("[0, 1]");
  CHECK_STATUS(isc3_env_create_toml("[channel]\nnope = 1\n", &env), ISC3_ERR_CONFIG);
  CHECK_MSG("unknown key 'channel.nope'");
  CHECK_STATUS(isc3_env_create_toml("[channel\n", &env), ISC3_ERR_CONFIG);
  CHECK_MSG("syntax");
  def = isc3_default_env_def();
  def.psnr_db = 500.0;
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_CONFIG);
  CHECK_MSG("psnr_db");
  CHECK_STATUS(isc3_env_create_toml("[env]\nupdate_policy = \"model\"\n", &env), ISC3_ERR_CONFIG);
  CHECK_MSG("env.update_model");
  CHECK_STATUS(isc3_env_create_toml("[env]\nsfe_model = \"/nonexistent/sfe.isc3nn\"\n", &env), ISC3_ERR_IO);
  CHECK_MSG("/nonexistent/sfe.isc3nn");
  def = isc3_default_env_def();
  def.config_path = "/nonexistent/isc3.toml";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_IO);
  CHECK_MSG("/nonexistent/isc3.toml");
  CHECK_MSG("isc3_env_create: ");
}

/* Files: missing, not regular, too large, corrupt are ISC3_ERR_IO; NaN PSNR is CONFIG. */
static void write_text(const char* path, const char* text) {
  FILE* f = fopen(path, "wb");
  CHECK(f != NULL);
  if (!f) return;
  fputs(text, f);
  fclose(f);
}
static void test_statuses(void) {
  isc3_env_id env;
  isc3_vec_id vec = {0, 0};
  isc3_env_def def = isc3_default_env_def();
  char* big;
  size_t i;
  def.config_path = ".";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_IO); /* a directory */
  CHECK_MSG("not a regular file");
  def.config_path = "/dev/zero";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_IO);
  write_text("capi_big.toml", "");
  {
    FILE* f = fopen("capi_big.toml", "wb");
    for (i = 0; f && i < (1u << 20) + 16; ++i) fputc('#', f);
    if (f) fclose(f);
  }
  def.config_path = "capi_big.toml";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_IO);
  CHECK_MSG("too large");
  remove("capi_big.toml");
  write_text("capi_small.toml", kSmall);
  def.config_path = "capi_small.toml";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_OK);
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  remove("capi_small.toml");
  def = isc3_default_env_def();
  def.psnr_db = NAN;
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_CONFIG);
  CHECK_MSG("psnr_db");
  def.psnr_db = 30.0;
  def.update_policy = "sometimes";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_ERR_CONFIG);
  CHECK_MSG("def.update_policy = \"sometimes\" is not one of");
  def.update_policy = "always";
  def.gain_policy = "fixed";
  CHECK_STATUS(isc3_env_create(&def, &env), ISC3_OK);
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  /* A corrupt model file and a corrupt or missing trajectory file. */
  write_text("capi_bad.isc3nn", "ISC3TNSR but not really a tensor file");
  CHECK_STATUS(isc3_env_create_toml("[env]\nsfe_model = \"capi_bad.isc3nn\"\n", &env), ISC3_ERR_IO);
  CHECK_MSG("capi_bad.isc3nn");
  remove("capi_bad.isc3nn");
  write_text("capi_bad.csv", "t,x,y,z\n0,1,2\n");
  CHECK_STATUS(isc3_env_create_toml("[env]\ntrajectories = \"capi_bad.csv\"\n", &env), ISC3_ERR_IO);
  CHECK_MSG("capi_bad.csv");
  remove("capi_bad.csv");
  CHECK_STATUS(isc3_env_create_toml("[env]\ntrajectories = \"/nonexistent/t.csv\"\n", &env), ISC3_ERR_IO);
  /* Bounded messages: a 4 MB unknown key. */
  big = (char*)malloc((4u << 20) + 64);
  CHECK(big != NULL);
  if (big) {
    strcpy(big, "[channel]\n");
    for (i = strlen(big); i < (4u << 20); ++i) big[i] = 'k';
    strcpy(big + i, " = 1\n");
    CHECK_STATUS(isc3_env_create_toml(big, &env), ISC3_ERR_CONFIG);
    CHECK(strlen(isc3_last_error()) <= ISC3_MAX_ERROR_BYTES);
    CHECK(strlen(isc3_last_error()) > 100);
    CHECK(strcmp(isc3_last_error() + strlen(isc3_last_error()) - 3, "...") == 0);
    free(big);
  }
  /* Handles carry their kind. */
  CHECK_STATUS(isc3_env_create_toml(kSmall, &env), ISC3_OK);
  memcpy(&vec, &env, sizeof vec);
  CHECK_STATUS(isc3_vec_reset(vec, 1, NULL), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("is not a vector environment handle");
  CHECK_STATUS(isc3_vec_destroy(vec), ISC3_ERR_STALE_HANDLE);
  CHECK(isc3_env_is_valid(env));
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
}

/* A failing fused step changes nothing; messages name the user's call. */
static void test_atomic_step(void) {
  isc3_env_id env, ref;
  float uo[3], go[5], ruo[3], rgo[5];
  isc3_step_info info, rinfo;
  int i, same = 1;
  info.struct_size = rinfo.struct_size = sizeof info;
  CHECK_STATUS(isc3_env_create_toml(kSmall, &env), ISC3_OK);
  CHECK_STATUS(isc3_env_create_toml(kSmall, &ref), ISC3_OK);
  CHECK_STATUS(isc3_env_reset(env, 9, uo), ISC3_OK);
  CHECK_STATUS(isc3_env_reset(ref, 9, ruo), ISC3_OK);
  for (i = 0; i < 120; ++i) {
    if (i % 7 == 3) {
      CHECK_STATUS(isc3_env_step(env, 1, (float)NAN, &info, uo, go), ISC3_ERR_INVALID_ARGUMENT);
      CHECK_MSG("isc3_env_step: gain action k is NaN");
      CHECK_STATUS(isc3_env_step(env, 3, 0.0f, &info, uo, go), ISC3_ERR_INVALID_ARGUMENT);
      CHECK_MSG("isc3_env_step: update action a = 3");
      info.struct_size = 8;
      CHECK_STATUS(isc3_env_step(env, 1, 0.0f, &info, uo, go), ISC3_ERR_INVALID_ARGUMENT);
      CHECK_MSG("struct_size");
      info.struct_size = sizeof info;
    }
    CHECK_STATUS(isc3_env_step(env, i % 2, 0.3f, &info, uo, go), ISC3_OK);
    CHECK_STATUS(isc3_env_step(ref, i % 2, 0.3f, &rinfo, ruo, rgo), ISC3_OK);
    same &= info.e_mm == rinfo.e_mm && memcmp(uo, ruo, sizeof uo) == 0 && memcmp(go, rgo, sizeof go) == 0;
  }
  CHECK(same);
  CHECK(info.terminated);
  CHECK_STATUS(isc3_env_step(env, 1, 0.0f, &info, uo, go), ISC3_ERR_STATE);
  CHECK_MSG("isc3_env_step: ");
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  CHECK_STATUS(isc3_env_destroy(ref), ISC3_OK);
}

static void test_specs(isc3_env_id env) {
  isc3_space_spec obs, act;
  obs.struct_size = act.struct_size = sizeof obs;
  CHECK_STATUS(isc3_env_spec(env, ISC3_AGENT_UPDATE, &obs, &act), ISC3_OK);
  CHECK(isinf(obs.low[0]) && obs.low[0] < 0 && isinf(obs.high[0]) && obs.high[1] == 120.0);
  CHECK(obs.shape[0] == ISC3_UPDATE_OBS_DIM && obs.dtype == ISC3_FLOAT32 && !obs.discrete);
  CHECK(act.discrete && act.n == 2 && act.dtype == ISC3_INT32);
  CHECK(strcmp(obs.name, "update.observation") == 0);
  CHECK_STATUS(isc3_env_spec(env, ISC3_AGENT_GAIN, &obs, &act), ISC3_OK);
  CHECK(obs.shape[0] == ISC3_GAIN_OBS_DIM && !act.discrete && act.low[0] == -1.0 && act.high[0] == 1.0);
  CHECK_STATUS(isc3_env_spec(env, 7, &obs, &act), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("agent = 7");
  CHECK_STATUS(isc3_env_spec(env, ISC3_AGENT_GAIN, NULL, NULL), ISC3_ERR_INVALID_ARGUMENT);
  act.struct_size = 0;
  CHECK_STATUS(isc3_env_spec(env, ISC3_AGENT_GAIN, &obs, &act), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("struct_size");
}

static double run_episode(isc3_env_id env, uint64_t seed, int every) {
  float uo[ISC3_UPDATE_OBS_DIM], go[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  double sum = 0;
  int64_t slots = 0, i;
  info.struct_size = sizeof info;
  CHECK_STATUS(isc3_env_reset(env, seed, uo), ISC3_OK);
  CHECK_STATUS(isc3_env_episode_slots(env, &slots), ISC3_OK);
  CHECK(slots == 120);
  for (i = 0; i < slots; ++i) {
    CHECK_STATUS(isc3_env_step_update(env, (i % every) == 0, go), ISC3_OK);
    CHECK_STATUS(isc3_env_step_gain(env, 0.0f, &info, uo), ISC3_OK);
    CHECK(info.slot == i);
    CHECK(isfinite(info.e_mm) && isfinite(info.reward_update) && isfinite(info.reward_gain));
    sum += info.e_mm + 1e-3 * info.x_tilde[0];
    if (i < 10) CHECK(info.a == 1 && info.warmup);
    if (i == slots - 1) CHECK(info.terminated && !info.truncated);
  }
  /* After the end the episode must be reset. */
  CHECK_STATUS(isc3_env_step_update(env, 1, go), ISC3_ERR_STATE);
  CHECK_MSG("reset");
  return sum;
}

static void test_single_env(void) {
  isc3_env_id env, stale;
  float uo[3], go[5];
  isc3_step_info info;
  double a, b, c;
  info.struct_size = sizeof info;
  CHECK_STATUS(isc3_env_create_toml(kSmall, &env), ISC3_OK);
  CHECK(isc3_env_is_valid(env));
  test_specs(env);
  /* Step before reset. */
  CHECK_STATUS(isc3_env_step_update(env, 1, go), ISC3_ERR_STATE);
  a = run_episode(env, 5, 3);
  b = run_episode(env, 5, 3);
  c = run_episode(env, 6, 3);
  CHECK(a == b);
  CHECK(a != c);
  /* Phase order and action checks. */
  CHECK_STATUS(isc3_env_reset(env, 1, uo), ISC3_OK);
  CHECK_STATUS(isc3_env_step_gain(env, 0.0f, &info, uo), ISC3_ERR_STATE);
  CHECK_STATUS(isc3_env_step_update(env, 2, go), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("a = 2");
  CHECK_STATUS(isc3_env_step_update(env, -1, go), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_env_step_update(env, 1, go), ISC3_OK);
  CHECK_STATUS(isc3_env_step_update(env, 1, go), ISC3_ERR_STATE);
  CHECK_STATUS(isc3_env_step_gain(env, (float)NAN, &info, uo), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("NaN");
  CHECK_STATUS(isc3_env_step_gain(env, (float)INFINITY, &info, uo), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_env_step_gain(env, 0.5f, NULL, NULL), ISC3_OK); /* null outputs are allowed */
  CHECK_STATUS(isc3_env_step(env, 1, 0.5f, &info, uo, go), ISC3_OK);
  CHECK(info.slot == 1 && info.gain_K == 22.5);
  CHECK_STATUS(isc3_env_episode_slots(env, NULL), ISC3_ERR_INVALID_ARGUMENT);
  /* Destroy: the handle goes stale, and a new env in the same slot does not revive it. */
  stale = env;
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  CHECK(!isc3_env_is_valid(stale));
  CHECK_STATUS(isc3_env_reset(stale, 1, uo), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("stale");
  CHECK_STATUS(isc3_env_destroy(stale), ISC3_ERR_STALE_HANDLE);
  CHECK_STATUS(isc3_env_create_toml(kSmall, &env), ISC3_OK);
  CHECK(env.index == stale.index && env.generation != stale.generation);
  CHECK_STATUS(isc3_env_reset(stale, 1, uo), ISC3_ERR_STALE_HANDLE);
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  {
    isc3_env_id null_id = {0, 0};
    isc3_env_id bogus = {12345, 7};
    CHECK_STATUS(isc3_env_reset(null_id, 1, uo), ISC3_ERR_STALE_HANDLE);
    CHECK_MSG("null");
    CHECK_STATUS(isc3_env_reset(bogus, 1, uo), ISC3_ERR_STALE_HANDLE);
  }
}

static void test_render(void) {
  enum { W = 96, H = 72 };
  static uint8_t img[W * H * 3], img2[W * H * 3];
  isc3_env_id env;
  float uo[3], go[5];
  isc3_step_info info;
  int i, differs = 0;
  info.struct_size = sizeof info;
  CHECK_STATUS(isc3_env_create_toml(kSmall, &env), ISC3_OK);
  CHECK_STATUS(isc3_env_render(env, img, W, H), ISC3_ERR_STATE); /* not reset yet */
  CHECK_MSG("isc3_env_reset");
  CHECK_STATUS(isc3_env_reset(env, 2, uo), ISC3_OK);
  CHECK_STATUS(isc3_env_render(env, img, W, H), ISC3_OK); /* right after a reset */
  for (i = 1; i < W * H * 3; ++i) differs |= img[i] != img[0];
  CHECK(differs);
  differs = 0;
  for (i = 0; i < 30; ++i) CHECK_STATUS(isc3_env_step(env, 1, 0.0f, &info, uo, go), ISC3_OK);
  CHECK_STATUS(isc3_env_render(env, NULL, W, H), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_env_render(env, img, 4, H), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("out of range");
  CHECK_STATUS(isc3_env_render(env, img, W, H), ISC3_OK);
  CHECK_STATUS(isc3_env_render(env, img2, W, H), ISC3_OK);
  CHECK(memcmp(img, img2, sizeof img) == 0); /* same state, same bytes */
  for (i = 1; i < W * H * 3; ++i) differs |= img[i] != img[0];
  CHECK(differs); /* not a blank image */
  for (i = 0; i < 60; ++i) CHECK_STATUS(isc3_env_step(env, 1, 1.0f, &info, uo, go), ISC3_OK);
  CHECK_STATUS(isc3_env_render(env, img2, W, H), ISC3_OK);
  CHECK(memcmp(img, img2, sizeof img) != 0); /* the arm and the trails moved */
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
}

static void test_builtin_policies(void) {
  /* Case 2 (every S = 3) with a fixed gain: the actions passed are ignored. */
  isc3_env_id env;
  float uo[3], go[5];
  isc3_step_info info;
  int i, sent = 0;
  info.struct_size = sizeof info;
  CHECK_STATUS(isc3_env_create_toml("[episode]\nlength_slots = 120\nwarmup_slots = 0\n"
                                    "[env]\nupdate_policy = \"every_s\"\nevery_s = 3\ngain_policy = \"fixed\"\n",
                                    &env),
               ISC3_OK);
  CHECK_STATUS(isc3_env_reset(env, 3, uo), ISC3_OK);
  for (i = 0; i < 120; ++i) {
    CHECK_STATUS(isc3_env_step(env, 0, (float)NAN, &info, uo, go), ISC3_OK); /* NaN ignored: built-in gain */
    CHECK(info.a == (i % 3 == 0));
    CHECK(info.gain_K == 15.0);
    sent += info.a;
  }
  CHECK(sent == 40);
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
}

static void test_vector_env(void) {
  enum { N = 3, SLOTS = 130 };
  isc3_env_def def = isc3_default_env_def();
  isc3_vec_id vec;
  isc3_env_id single;
  int32_t n = 0, a[N];
  float k[N], uo[N * 3], go[N * 5], suo[3], sgo[5];
  isc3_step_info info[N], sinfo;
  double vec_e[N][SLOTS];
  int t, i, ok = 1;
  info[0].struct_size = sinfo.struct_size = sizeof sinfo;
  def.config_toml = kSmall;
  CHECK_STATUS(isc3_vec_create(&def, 0, 1, &vec), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_vec_create(&def, N, 0, &vec), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_vec_create(&def, N, 2, &vec), ISC3_OK);
  CHECK_STATUS(isc3_vec_size(vec, &n), ISC3_OK);
  CHECK(n == N);
  CHECK_STATUS(isc3_vec_step_update(vec, a, go), ISC3_ERR_STATE);
  CHECK_STATUS(isc3_vec_reset(vec, 40, uo), ISC3_OK);
  CHECK_STATUS(isc3_vec_step_update(vec, NULL, go), ISC3_ERR_INVALID_ARGUMENT);
  a[0] = 0; a[1] = 5; a[2] = 1;
  CHECK_STATUS(isc3_vec_step_update(vec, a, go), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("a[1] = 5");
  for (t = 0; t < SLOTS; ++t) {
    for (i = 0; i < N; ++i) {
      a[i] = (t + i) % 2;
      k[i] = 0.25f;
    }
    CHECK_STATUS(isc3_vec_step(vec, a, k, info, uo, go), ISC3_OK);
    for (i = 0; i < N; ++i) vec_e[i][t] = info[i].e_mm;
  }
  k[1] = (float)NAN;
  CHECK_STATUS(isc3_vec_step_update(vec, a, go), ISC3_OK);
  CHECK_STATUS(isc3_vec_step_gain(vec, k, info, uo), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("k[1]");
  CHECK_STATUS(isc3_vec_destroy(vec), ISC3_OK);
  CHECK_STATUS(isc3_vec_size(vec, &n), ISC3_ERR_STALE_HANDLE);
  /* Env i equals a single env seeded 40 + i, auto-reset with 40 + i + N * episode. */
  CHECK_STATUS(isc3_env_create(&def, &single), ISC3_OK);
  for (i = 0; i < N; ++i) {
    int episode = 0;
    CHECK_STATUS(isc3_env_reset(single, (uint64_t)(40 + i), suo), ISC3_OK);
    for (t = 0; t < SLOTS; ++t) {
      CHECK_STATUS(isc3_env_step_update(single, (t + i) % 2, sgo), ISC3_OK);
      CHECK_STATUS(isc3_env_step_gain(single, 0.25f, &sinfo, suo), ISC3_OK);
      if (sinfo.e_mm != vec_e[i][t]) ok = 0;
      if (sinfo.terminated || sinfo.truncated)
        CHECK_STATUS(isc3_env_reset(single, (uint64_t)(40 + i + N * (++episode)), suo), ISC3_OK);
    }
  }
  CHECK(ok);
  CHECK_STATUS(isc3_env_destroy(single), ISC3_OK);
}

/* ------------------------------------------------------------ models */

static int is_null_env(isc3_env_id e) { return e.index == 0 && e.generation == 0; }
static int is_null_vec(isc3_vec_id v) { return v.index == 0 && v.generation == 0; }

/* Steps x and y through one episode of seed with the same actions (two-phase); returns the number of
 * slots if every observation and info was bit for bit the same, else -1. busy (unless null), an env of
 * the same model as x, is stepped with other actions between x's and y's calls: envs of one model
 * share no mutable state. */
static int same_episode(isc3_env_id x, isc3_env_id y, uint64_t seed, isc3_env_id busy) {
  float ux[3], uy[3], gx[5], gy[5], ub[3], gb[5];
  isc3_step_info ix, iy, ib;
  int t, same;
  ix.struct_size = iy.struct_size = ib.struct_size = sizeof ix;
  if (isc3_env_reset(x, seed, ux) != ISC3_OK || isc3_env_reset(y, seed, uy) != ISC3_OK) return -1;
  if (!is_null_env(busy) && isc3_env_reset(busy, seed + 1, ub) != ISC3_OK) return -1;
  same = memcmp(ux, uy, sizeof ux) == 0;
  for (t = 0; t < 1000; ++t) {
    const int32_t a = t % 3 == 0;
    const float k = 0.4f * (float)(t % 5 - 2);
    if (isc3_env_step_update(x, a, gx) != ISC3_OK) return -1;
    if (!is_null_env(busy)) {
      if (isc3_env_step(busy, !a, -k, &ib, ub, gb) == ISC3_ERR_STATE) isc3_env_reset(busy, seed + 2, ub);
    }
    if (isc3_env_step_update(y, a, gy) != ISC3_OK) return -1;
    if (isc3_env_step_gain(x, k, &ix, ux) != ISC3_OK || isc3_env_step_gain(y, k, &iy, uy) != ISC3_OK) return -1;
    same &= memcmp(gx, gy, sizeof gx) == 0 && memcmp(ux, uy, sizeof ux) == 0 && memcmp(&ix, &iy, sizeof ix) == 0;
    if (ix.terminated || ix.truncated || iy.terminated || iy.truncated) break;
  }
  return same ? t + 1 : -1;
}

/* The same for two vector envs of n <= 4 envs over `slots` fused steps (auto-resets included). */
static int same_vec(isc3_vec_id x, isc3_vec_id y, int n, uint64_t seed, int slots) {
  enum { MAXN = 4 };
  int32_t a[MAXN];
  float k[MAXN], ux[MAXN * 3], uy[MAXN * 3], gx[MAXN * 5], gy[MAXN * 5];
  isc3_step_info ix[MAXN], iy[MAXN];
  int t, i, same;
  if (n > MAXN) return 0;
  ix[0].struct_size = iy[0].struct_size = sizeof ix[0];
  if (isc3_vec_reset(x, seed, ux) != ISC3_OK || isc3_vec_reset(y, seed, uy) != ISC3_OK) return 0;
  same = memcmp(ux, uy, sizeof(float) * 3 * (size_t)n) == 0;
  for (t = 0; t < slots; ++t) {
    for (i = 0; i < n; ++i) {
      a[i] = (t + i) % 2;
      k[i] = 0.25f * (float)(i % 3);
    }
    if (isc3_vec_step(x, a, k, ix, ux, gx) != ISC3_OK || isc3_vec_step(y, a, k, iy, uy, gy) != ISC3_OK) return 0;
    same &= memcmp(ux, uy, sizeof(float) * 3 * (size_t)n) == 0 && memcmp(gx, gy, sizeof(float) * 5 * (size_t)n) == 0 &&
            memcmp(ix, iy, sizeof ix[0] * (size_t)n) == 0;
  }
  return same;
}

/* Null pointers, bad definitions, bad sizes, null, never-created and destroyed model handles. */
static void test_model_errors(void) {
  isc3_env_def def = isc3_default_env_def();
  isc3_model_id model = {1, 1}, stale;
  isc3_model_id null_id = {0, 0}, bogus = {(3u << 24) | 12345u, 7};
  isc3_env_id env = {1, 1};
  isc3_vec_id vec = {1, 1};
  CHECK_STATUS(isc3_model_create(NULL, &model), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("isc3_model_create: def is NULL");
  CHECK(model.index == 0 && model.generation == 0);
  CHECK_STATUS(isc3_model_create(&def, NULL), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("out is NULL");
  def.abi_version = ISC3_ABI_VERSION - 1; /* a caller built against the previous header */
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_ABI_MISMATCH);
  CHECK_MSG("ABI");
  def = isc3_default_env_def();
  def.struct_size = sizeof def + 8;
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_ABI_MISMATCH);
  def = isc3_default_env_def();
  def.config_toml = "[channel]\nloss_p = 2.0\n";
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_CONFIG);
  CHECK_MSG("channel.loss_p");
  def.config_toml = "[env]\nsfe_model = \"/nonexistent/sfe.isc3nn\"\n";
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_IO);
  CHECK_MSG("/nonexistent/sfe.isc3nn");
  def.config_path = "/nonexistent/isc3.toml";
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_CONFIG); /* both a path and a text */
  CHECK_MSG("not both");
  def.config_toml = NULL;
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_ERR_IO);
  CHECK_MSG("isc3_model_create: ");
  CHECK_MSG("/nonexistent/isc3.toml");
  CHECK(model.index == 0 && model.generation == 0);
  CHECK(!isc3_model_is_valid(model));

  def = isc3_default_env_def();
  def.config_toml = kSmall;
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_OK);
  CHECK(isc3_model_is_valid(model));
  CHECK_STATUS(isc3_env_create_from_model(model, NULL), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("isc3_env_create_from_model: out is NULL");
  CHECK_STATUS(isc3_vec_create_from_model(model, 2, 1, NULL), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("isc3_vec_create_from_model: out is NULL");
  CHECK_STATUS(isc3_vec_create_from_model(model, 0, 1, &vec), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("n = 0 is out of range [1, 65536]");
  CHECK(is_null_vec(vec));
  CHECK_STATUS(isc3_vec_create_from_model(model, 65537, 1, &vec), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_STATUS(isc3_vec_create_from_model(model, 2, 0, &vec), ISC3_ERR_INVALID_ARGUMENT);
  CHECK_MSG("threads = 0 is out of range [1, 256]");
  CHECK_STATUS(isc3_vec_create_from_model(model, 2, 257, &vec), ISC3_ERR_INVALID_ARGUMENT);

  CHECK_STATUS(isc3_env_create_from_model(null_id, &env), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("null model handle");
  CHECK(is_null_env(env));
  CHECK_STATUS(isc3_vec_create_from_model(null_id, 2, 1, &vec), ISC3_ERR_STALE_HANDLE);
  CHECK_STATUS(isc3_env_create_from_model(bogus, &env), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("never created model handle");
  CHECK_STATUS(isc3_model_destroy(null_id), ISC3_ERR_STALE_HANDLE);
  CHECK_STATUS(isc3_model_destroy(bogus), ISC3_ERR_STALE_HANDLE);
  CHECK(!isc3_model_is_valid(null_id) && !isc3_model_is_valid(bogus));

  /* Destroyed: the handle is stale, also once a new model takes its slot. */
  stale = model;
  CHECK_STATUS(isc3_model_destroy(model), ISC3_OK);
  CHECK(!isc3_model_is_valid(stale));
  CHECK_STATUS(isc3_model_destroy(stale), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("isc3_model_destroy: stale, destroyed or never created model handle");
  CHECK_STATUS(isc3_env_create_from_model(stale, &env), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("isc3_env_create_from_model: stale");
  CHECK(is_null_env(env));
  CHECK_STATUS(isc3_vec_create_from_model(stale, 2, 1, &vec), ISC3_ERR_STALE_HANDLE);
  CHECK(is_null_vec(vec));
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_OK);
  CHECK(model.index == stale.index && model.generation != stale.generation);
  CHECK_STATUS(isc3_env_create_from_model(stale, &env), ISC3_ERR_STALE_HANDLE);
  CHECK(!isc3_model_is_valid(stale) && isc3_model_is_valid(model));
  CHECK_STATUS(isc3_model_destroy(model), ISC3_OK);
}

/* A model handle where an env or vector env handle is expected, and the reverse: STALE_HANDLE,
 * naming both kinds; nothing is destroyed by such a call. */
static void test_model_kinds(void) {
  isc3_env_def def = isc3_default_env_def();
  isc3_model_id model, as_model;
  isc3_env_id env, as_env, made = {1, 1};
  isc3_vec_id vec, as_vec, made_vec = {1, 1};
  int32_t n = 0;
  def.config_toml = kSmall;
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_OK);
  CHECK_STATUS(isc3_env_create_from_model(model, &env), ISC3_OK);
  CHECK_STATUS(isc3_vec_create_from_model(model, 2, 1, &vec), ISC3_OK);

  memcpy(&as_env, &model, sizeof as_env);
  CHECK(!isc3_env_is_valid(as_env));
  CHECK_STATUS(isc3_env_reset(as_env, 1, NULL), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("is not an environment handle (it is a model's)");
  CHECK_STATUS(isc3_env_destroy(as_env), ISC3_ERR_STALE_HANDLE);
  memcpy(&as_vec, &model, sizeof as_vec);
  CHECK_STATUS(isc3_vec_reset(as_vec, 1, NULL), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("is not a vector environment handle (it is a model's)");
  CHECK_STATUS(isc3_vec_destroy(as_vec), ISC3_ERR_STALE_HANDLE);

  memcpy(&as_model, &env, sizeof as_model);
  CHECK(!isc3_model_is_valid(as_model));
  CHECK_STATUS(isc3_env_create_from_model(as_model, &made), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("is not a model handle (it is an environment's)");
  CHECK(is_null_env(made));
  CHECK_STATUS(isc3_model_destroy(as_model), ISC3_ERR_STALE_HANDLE);
  memcpy(&as_model, &vec, sizeof as_model);
  CHECK_STATUS(isc3_vec_create_from_model(as_model, 2, 1, &made_vec), ISC3_ERR_STALE_HANDLE);
  CHECK_MSG("is not a model handle (it is a vector environment's)");
  CHECK(is_null_vec(made_vec));
  CHECK_STATUS(isc3_model_destroy(as_model), ISC3_ERR_STALE_HANDLE);

  CHECK(isc3_model_is_valid(model) && isc3_env_is_valid(env));
  CHECK_STATUS(isc3_vec_size(vec, &n), ISC3_OK);
  CHECK(n == 2);
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  CHECK_STATUS(isc3_vec_destroy(vec), ISC3_OK);
  CHECK_STATUS(isc3_model_destroy(model), ISC3_OK);
}

/* An env and a vector env of a learned model outlive it: destroyed mid-episode, they keep stepping and
 * play like envs made by isc3_env_create / isc3_vec_create (their last destroy frees the shared state:
 * ASan checks the order). */
static void test_model_outlived(void) {
  enum { N = 3 };
  isc3_env_def def = isc3_default_env_def();
  isc3_model_id model;
  isc3_env_id env, ref, none = {0, 0}, other;
  isc3_vec_id vec, vref;
  float uo[3], go[5];
  isc3_step_info info;
  int i;
  info.struct_size = sizeof info;
  def.config_toml = kLearned;
  CHECK_STATUS(isc3_model_create(&def, &model), ISC3_OK);
  CHECK_STATUS(isc3_env_create_from_model(model, &env), ISC3_OK);
  CHECK_STATUS(isc3_vec_create_from_model(model, N, 2, &vec), ISC3_OK);
  CHECK_STATUS(isc3_env_reset(env, 5, uo), ISC3_OK);
  for (i = 0; i < 30; ++i) CHECK_STATUS(isc3_env_step(env, 1, 0.0f, &info, uo, go), ISC3_OK);
  CHECK_STATUS(isc3_model_destroy(model), ISC3_OK);
  CHECK(!isc3_model_is_valid(model));
  CHECK_STATUS(isc3_env_create_from_model(model, &other), ISC3_ERR_STALE_HANDLE);
  for (i = 30; i < 120; ++i) CHECK_STATUS(isc3_env_step(env, 1, 0.0f, &info, uo, go), ISC3_OK);
  CHECK(info.terminated);
  CHECK_STATUS(isc3_env_create(&def, &ref), ISC3_OK);
  CHECK(same_episode(env, ref, 8, none) == 120);
  CHECK_STATUS(isc3_vec_create(&def, N, 2, &vref), ISC3_OK);
  CHECK(same_vec(vec, vref, N, 3, 130));
  CHECK_STATUS(isc3_env_destroy(env), ISC3_OK);
  CHECK_STATUS(isc3_vec_destroy(vec), ISC3_OK);
  CHECK_STATUS(isc3_env_destroy(ref), ISC3_OK);
  CHECK_STATUS(isc3_vec_destroy(vref), ISC3_OK);
}

/* An env of a model and an env of isc3_env_create with the same def play bit for bit alike (every
 * observation and info, same seeds and actions): the plain config, learned modules with external
 * agents, and learned agents too. So do two envs of one model stepped in turn, and vector envs. */
static void test_model_determinism(void) {
  const char* configs[3];
  isc3_env_def def = isc3_default_env_def();
  isc3_model_id model;
  isc3_env_id from_model, from_def, second, none = {0, 0};
  isc3_vec_id vm, vd;
  int c;
  configs[0] = kSmall;
  configs[1] = kLearnedModules;
  configs[2] = kLearned;
  for (c = 0; c < 3; ++c) {
    def.config_toml = configs[c];
    CHECK_STATUS(isc3_model_create(&def, &model), ISC3_OK);
    CHECK_STATUS(isc3_env_create_from_model(model, &from_model), ISC3_OK);
    CHECK_STATUS(isc3_env_create(&def, &from_def), ISC3_OK);
    CHECK(same_episode(from_model, from_def, 11, none) == 120);
    CHECK(same_episode(from_model, from_def, 12, none) == 120); /* nothing carried over */
    CHECK_STATUS(isc3_env_create_from_model(model, &second), ISC3_OK);
    CHECK(same_episode(second, from_def, 13, from_model) == 120);
    CHECK_STATUS(isc3_vec_create_from_model(model, 3, 2, &vm), ISC3_OK);
    CHECK_STATUS(isc3_vec_create(&def, 3, 2, &vd), ISC3_OK);
    CHECK(same_vec(vm, vd, 3, 21, 130));
    CHECK_STATUS(isc3_env_destroy(from_model), ISC3_OK);
    CHECK_STATUS(isc3_env_destroy(from_def), ISC3_OK);
    CHECK_STATUS(isc3_env_destroy(second), ISC3_OK);
    CHECK_STATUS(isc3_vec_destroy(vm), ISC3_OK);
    CHECK_STATUS(isc3_vec_destroy(vd), ISC3_OK);
    CHECK_STATUS(isc3_model_destroy(model), ISC3_OK);
  }
}

int main(void) {
  test_version();
  test_create_errors();
  test_statuses();
  test_atomic_step();
  test_single_env();
  test_builtin_policies();
  test_render();
  test_vector_env();
  test_model_errors();
  test_model_kinds();
  test_model_outlived();
  test_model_determinism();
  if (failures) {
    fprintf(stderr, "c_client: %d failures\n", failures);
    return 1;
  }
  printf("c_client: all checks passed\n");
  return 0;
}
