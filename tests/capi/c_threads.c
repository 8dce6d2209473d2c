/* Threads against the C ABI (run under ThreadSanitizer and AddressSanitizer by scripts/sanitize.sh):
 *   1. destroy while another thread steps: rounds of create, step on a second thread, destroy on the
 *      first; the stepping thread sees ISC3_OK until the handle is stale, then ISC3_ERR_STALE_HANDLE.
 *   2. the same for a vector env.
 *   3. two threads calling into one env: every call returns OK or STATE (the other thread moved the
 *      phase), and afterwards the env plays an episode bit for bit like a fresh one (nothing corrupt).
 *   4. many threads making envs from one learned model at once, each env playing like one made by
 *      isc3_env_create; then the model destroyed while every thread holds an env and a vector env of
 *      it: they keep working (and play alike), and new envs from the model are STALE_HANDLE.
 * Usage: capi_c_threads [rounds] (default 10000). Exit 0 on success. */
#define _POSIX_C_SOURCE 200809L /* sched_yield */
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "isc3/isc3.h"

#define SMALL "[episode]\nlength_slots = 40\nwarmup_slots = 4\n[env]\npsnr_mode = \"fixed\"\n"
static const char* kSmall = SMALL;
/* Every learned module from assets/models (ISC3_SOURCE_DIR: the source tree, set by CMake). */
#ifndef ISC3_SOURCE_DIR
#error "ISC3_SOURCE_DIR (the source tree, whose assets/models the model test loads) is not defined"
#endif
#define MODEL_FILE(name) "'" ISC3_SOURCE_DIR "/assets/models/" name "'"
static const char* kLearned = SMALL "sfe_model = " MODEL_FILE("sfe_mine.isc3nn") "\nsfr_model = " MODEL_FILE(
    "sfr_lstm.isc3nn") "\nupdate_policy = \"model\"\nupdate_model = " MODEL_FILE("hr-madrl_update.isc3nn")
    "\ngain_policy = \"model\"\ngain_model = " MODEL_FILE("hr-madrl_gain.isc3nn") "\n";
static int failures = 0;

#define FAIL(...)                  \
  do {                             \
    fprintf(stderr, __VA_ARGS__);  \
    fputc('\n', stderr);           \
    ++failures;                    \
  } while (0)

/* ------------------------------------------------------------ destroy while stepping */
typedef struct {
  isc3_env_id env;
  isc3_vec_id vec;
  volatile int started; /* set once, read by the destroyer before it destroys (spin) */
  long ok_calls, stale_calls, other;
} Stepper;

static void* step_env_until_stale(void* arg) {
  Stepper* s = (Stepper*)arg;
  float uo[ISC3_UPDATE_OBS_DIM], go[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  info.struct_size = sizeof info;
  for (;;) {
    isc3_status st = isc3_env_step(s->env, 1, 0.0f, &info, uo, go);
    if (st == ISC3_ERR_STATE) st = isc3_env_reset(s->env, 1, uo); /* episode ended or not started */
    if (st == ISC3_OK) ++s->ok_calls;
    else if (st == ISC3_ERR_STALE_HANDLE) {
      ++s->stale_calls;
      return NULL;
    } else {
      ++s->other;
      return NULL;
    }
    __atomic_store_n(&s->started, 1, __ATOMIC_RELEASE);
  }
}

static void destroy_env_while_stepping(long rounds) {
  long r, ok = 0;
  for (r = 0; r < rounds; ++r) {
    Stepper s;
    pthread_t t;
    memset(&s, 0, sizeof s);
    if (isc3_env_create_toml(kSmall, &s.env) != ISC3_OK) {
      FAIL("create failed: %s", isc3_last_error());
      return;
    }
    pthread_create(&t, NULL, step_env_until_stale, &s);
    if (r % 2) /* half the rounds destroy right away, half once the stepper is inside */
      while (!__atomic_load_n(&s.started, __ATOMIC_ACQUIRE)) sched_yield();
    if (isc3_env_destroy(s.env) != ISC3_OK) FAIL("round %ld: destroy failed: %s", r, isc3_last_error());
    pthread_join(t, NULL);
    if (s.stale_calls != 1 || s.other) FAIL("round %ld: stepper ended with %ld other statuses", r, s.other);
    if (isc3_env_is_valid(s.env)) FAIL("round %ld: handle still valid after destroy", r);
    ok += s.ok_calls;
  }
  printf("destroy env while stepping: %ld rounds, %ld OK calls before the destroy\n", rounds, ok);
}

static void* step_vec_until_stale(void* arg) {
  Stepper* s = (Stepper*)arg;
  int32_t a[2] = {1, 1};
  float k[2] = {0, 0}, uo[2 * ISC3_UPDATE_OBS_DIM], go[2 * ISC3_GAIN_OBS_DIM];
  isc3_step_info info[2];
  info[0].struct_size = sizeof info[0];
  for (;;) {
    isc3_status st = isc3_vec_step(s->vec, a, k, info, uo, go);
    if (st == ISC3_ERR_STATE) st = isc3_vec_reset(s->vec, 1, uo);
    if (st == ISC3_OK) ++s->ok_calls;
    else if (st == ISC3_ERR_STALE_HANDLE) {
      ++s->stale_calls;
      return NULL;
    } else {
      ++s->other;
      fprintf(stderr, "vec stepper: %d %s\n", (int)st, isc3_last_error());
      return NULL;
    }
    __atomic_store_n(&s->started, 1, __ATOMIC_RELEASE);
  }
}

static void destroy_vec_while_stepping(long rounds) {
  long r, ok = 0;
  isc3_env_def def = isc3_default_env_def();
  def.config_toml = kSmall;
  for (r = 0; r < rounds; ++r) {
    Stepper s;
    pthread_t t;
    memset(&s, 0, sizeof s);
    if (isc3_vec_create(&def, 2, 2, &s.vec) != ISC3_OK) {
      FAIL("vec create failed: %s", isc3_last_error());
      return;
    }
    pthread_create(&t, NULL, step_vec_until_stale, &s);
    if (r % 2)
      while (!__atomic_load_n(&s.started, __ATOMIC_ACQUIRE)) sched_yield();
    if (isc3_vec_destroy(s.vec) != ISC3_OK) FAIL("round %ld: vec destroy failed: %s", r, isc3_last_error());
    pthread_join(t, NULL);
    if (s.stale_calls != 1 || s.other) FAIL("round %ld: vec stepper ended with %ld other statuses", r, s.other);
    ok += s.ok_calls;
  }
  printf("destroy vector env while stepping: %ld rounds, %ld OK calls before the destroy\n", rounds, ok);
}

/* ------------------------------------------------------------ two threads, one env */
typedef struct {
  isc3_env_id env;
  long iterations, ok, state, other;
  unsigned seed;
} Racer;

static void* race(void* arg) {
  Racer* r = (Racer*)arg;
  float uo[3], go[5];
  isc3_step_info info;
  long i;
  info.struct_size = sizeof info;
  for (i = 0; i < r->iterations; ++i) {
    isc3_status st;
    switch ((i + r->seed) % 5) {
      case 0: st = isc3_env_reset(r->env, (uint64_t)(i % 7), uo); break;
      case 1: st = isc3_env_step_update(r->env, (int32_t)(i & 1), go); break;
      case 2: st = isc3_env_step_gain(r->env, 0.25f, &info, uo); break;
      default: st = isc3_env_step(r->env, 1, -0.5f, &info, uo, go); break;
    }
    sched_yield(); /* let the other thread in between calls (a mutex is not fair) */
    if (st == ISC3_OK) ++r->ok;
    else if (st == ISC3_ERR_STATE) ++r->state;
    else {
      ++r->other;
      fprintf(stderr, "racer: status %d: %s\n", (int)st, isc3_last_error());
    }
  }
  return NULL;
}

/* An episode of seed summed into one number; *ok = 0 when a call failed. Touches nothing shared, so
 * threads may call it. */
static double play(isc3_env_id env, uint64_t seed, int* ok) {
  float uo[3], go[5];
  isc3_step_info info;
  double sum = 0;
  info.struct_size = sizeof info;
  if (isc3_env_reset(env, seed, uo) != ISC3_OK) {
    *ok = 0;
    return 0;
  }
  do {
    if (isc3_env_step(env, 1, 0.1f, &info, uo, go) != ISC3_OK) {
      *ok = 0;
      break;
    }
    sum = sum * 1.0000001 + info.e_mm + info.x_bar[0] + 1e-3 * uo[0];
  } while (!info.terminated && !info.truncated);
  return sum;
}

static double episode_checksum(isc3_env_id env, uint64_t seed) {
  int ok = 1;
  const double sum = play(env, seed, &ok);
  if (!ok) FAIL("episode: %s", isc3_last_error());
  return sum;
}

static void two_threads_one_env(long iterations) {
  isc3_env_id env, fresh;
  pthread_t t1, t2;
  Racer a, b;
  double want, got;
  memset(&a, 0, sizeof a);
  memset(&b, 0, sizeof b);
  if (isc3_env_create_toml(kSmall, &env) != ISC3_OK || isc3_env_create_toml(kSmall, &fresh) != ISC3_OK) {
    FAIL("create failed: %s", isc3_last_error());
    return;
  }
  a.env = b.env = env;
  a.iterations = b.iterations = iterations;
  a.seed = 0;
  b.seed = 3;
  pthread_create(&t1, NULL, race, &a);
  pthread_create(&t2, NULL, race, &b);
  pthread_join(t1, NULL);
  pthread_join(t2, NULL);
  if (a.other || b.other) FAIL("two threads: %ld unexpected statuses", a.other + b.other);
  if (a.ok + b.ok < iterations / 2) FAIL("two threads: only %ld OK calls", a.ok + b.ok);
  if (a.state + b.state == 0) FAIL("two threads: the calls never interleaved (no STATE): the test tested nothing");
  want = episode_checksum(fresh, 11);
  got = episode_checksum(env, 11);
  if (want != got) FAIL("two threads: the env plays differently afterwards (%.17g vs %.17g)", got, want);
  printf("two threads on one env: %ld calls each, %ld OK, %ld STATE; afterwards equal to a fresh env\n",
         iterations, a.ok + b.ok, a.state + b.state);
  isc3_env_destroy(env);
  isc3_env_destroy(fresh);
}

/* ------------------------------------------------------------ many threads, one model */
typedef struct {
  isc3_model_id model;
  int envs;       /* envs to make, play and destroy one after the other */
  double want;    /* an episode of an env made by isc3_env_create */
  int* ready;     /* threads holding an env and a vector env of the model (atomic) */
  int* destroyed; /* set once the model is destroyed (atomic) */
  long made, differs, other;
} Maker;

static void* make_from_model(void* arg) {
  Maker* m = (Maker*)arg;
  isc3_env_id env = {0, 0}, late;
  isc3_vec_id vec = {0, 0};
  int32_t a[2] = {1, 0};
  float k[2] = {0.1f, -0.2f};
  isc3_step_info info[2];
  int i, ok = 1, have_env, have_vec;
  info[0].struct_size = sizeof info[0];
  /* 1. while the other threads do the same */
  for (i = 0; i < m->envs; ++i) {
    if (isc3_env_create_from_model(m->model, &env) != ISC3_OK) {
      ++m->other;
      continue;
    }
    ++m->made;
    if (play(env, 11, &ok) != m->want || !ok) ++m->differs;
    if (isc3_env_destroy(env) != ISC3_OK) ++m->other;
  }
  /* 2. held across the model's destroy */
  have_env = isc3_env_create_from_model(m->model, &env) == ISC3_OK;
  have_vec = isc3_vec_create_from_model(m->model, 2, 1, &vec) == ISC3_OK;
  if (!have_env || !have_vec) ++m->other;
  __atomic_add_fetch(m->ready, 1, __ATOMIC_ACQ_REL);
  while (!__atomic_load_n(m->destroyed, __ATOMIC_ACQUIRE)) sched_yield();
  if (have_env) {
    if (play(env, 11, &ok) != m->want || !ok) ++m->differs;
    if (isc3_env_destroy(env) != ISC3_OK) ++m->other;
  }
  if (have_vec) {
    if (isc3_vec_reset(vec, 11, NULL) != ISC3_OK) ++m->other;
    for (i = 0; i < 50; ++i) /* across an auto-reset */
      if (isc3_vec_step(vec, a, k, info, NULL, NULL) != ISC3_OK) ++m->other;
    if (isc3_vec_destroy(vec) != ISC3_OK) ++m->other;
  }
  if (isc3_env_create_from_model(m->model, &late) != ISC3_ERR_STALE_HANDLE) ++m->other;
  return NULL;
}

static void many_threads_one_model(long rounds) {
  enum { THREADS = 8 };
  isc3_env_def def = isc3_default_env_def();
  isc3_model_id model;
  isc3_env_id ref;
  pthread_t t[THREADS];
  Maker m[THREADS];
  int i, ok = 1, ready = 0, destroyed = 0;
  long made = 0;
  double want;
  def.config_toml = kLearned;
  if (isc3_env_create(&def, &ref) != ISC3_OK) {
    FAIL("learned env: %s", isc3_last_error());
    return;
  }
  want = play(ref, 11, &ok);
  isc3_env_destroy(ref);
  if (!ok || isc3_model_create(&def, &model) != ISC3_OK) {
    FAIL("learned model: %s", isc3_last_error());
    return;
  }
  for (i = 0; i < THREADS; ++i) {
    memset(&m[i], 0, sizeof m[i]);
    m[i].model = model;
    m[i].envs = rounds / 800 > 0 ? (int)(rounds / 800) : 1;
    m[i].want = want;
    m[i].ready = &ready;
    m[i].destroyed = &destroyed;
    pthread_create(&t[i], NULL, make_from_model, &m[i]);
  }
  while (__atomic_load_n(&ready, __ATOMIC_ACQUIRE) < THREADS) sched_yield();
  if (isc3_model_destroy(model) != ISC3_OK) FAIL("model destroy: %s", isc3_last_error());
  __atomic_store_n(&destroyed, 1, __ATOMIC_RELEASE);
  for (i = 0; i < THREADS; ++i) {
    pthread_join(t[i], NULL);
    made += m[i].made;
    if (m[i].differs) FAIL("one model, thread %d: %ld envs played unlike an env of isc3_env_create", i, m[i].differs);
    if (m[i].other) FAIL("one model, thread %d: %ld unexpected statuses", i, m[i].other);
  }
  if (isc3_model_is_valid(model)) FAIL("one model: the handle is valid after destroy");
  printf("one learned model, %d threads: %ld envs made at once, each equal to an env of isc3_env_create; "
         "an env and a vector env per thread kept working after the model's destroy\n",
         THREADS, made);
}

int main(int argc, char** argv) {
  const long rounds = argc > 1 ? atol(argv[1]) : 10000;
  destroy_env_while_stepping(rounds);
  destroy_vec_while_stepping(rounds / 10 > 0 ? rounds / 10 : 1);
  two_threads_one_env(rounds);
  many_threads_one_model(rounds);
  if (failures) {
    fprintf(stderr, "c_threads: %d failures\n", failures);
    return 1;
  }
  printf("c_threads: all checks passed\n");
  return 0;
}
