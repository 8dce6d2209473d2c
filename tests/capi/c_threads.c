/* Threads against the C ABI (run under ThreadSanitizer and AddressSanitizer by scripts/sanitize.sh):
 *   1. destroy while another thread steps: rounds of create, step on a second thread, destroy on the
 *      first; the stepping thread sees ISC3_OK until the handle is stale, then ISC3_ERR_STALE_HANDLE.
 *   2. the same for a vector env.
 *   3. two threads calling into one env: every call returns OK or STATE (the other thread moved the
 *      phase), and afterwards the env plays an episode bit for bit like a fresh one (nothing corrupt).
 * Usage: capi_c_threads [rounds] (default 10000). Exit 0 on success. */
#define _POSIX_C_SOURCE 200809L /* sched_yield */
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "isc3/isc3.h"

static const char* kSmall = "[episode]\nlength_slots = 40\nwarmup_slots = 4\n[env]\npsnr_mode = \"fixed\"\n";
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

static double episode_checksum(isc3_env_id env, uint64_t seed) {
  float uo[3], go[5];
  isc3_step_info info;
  double sum = 0;
  info.struct_size = sizeof info;
  if (isc3_env_reset(env, seed, uo) != ISC3_OK) FAIL("reset: %s", isc3_last_error());
  do {
    if (isc3_env_step(env, 1, 0.1f, &info, uo, go) != ISC3_OK) {
      FAIL("step: %s", isc3_last_error());
      break;
    }
    sum = sum * 1.0000001 + info.e_mm + info.x_bar[0] + 1e-3 * uo[0];
  } while (!info.terminated && !info.truncated);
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

int main(int argc, char** argv) {
  const long rounds = argc > 1 ? atol(argv[1]) : 10000;
  destroy_env_while_stepping(rounds);
  destroy_vec_while_stepping(rounds / 10 > 0 ? rounds / 10 : 1);
  two_threads_one_env(rounds);
  if (failures) {
    fprintf(stderr, "c_threads: %d failures\n", failures);
    return 1;
  }
  printf("c_threads: all checks passed\n");
  return 0;
}
