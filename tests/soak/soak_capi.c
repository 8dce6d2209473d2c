/* Soak test of the C ABI: N slots (default 10^6) of one environment driven as a foreign caller
 * would, with an episode reset every --episode slots and the environment destroyed and re-created
 * every --recreate slots. Every call must succeed and every value it returns must be finite.
 *
 * Every --sample slots (default 10^4) the resident set size (VmRSS from /proc/self/status) is
 * printed as "rss <slot> <kB>"; the summary line compares the RSS after warm-up (the first 10 % of
 * the run) with the end, so a leak shows as growth. Exit status 0 only when every call succeeded and
 * the RSS growth after warm-up stays under --max-growth-kb (default 2048).
 *
 * Physics faults (the env reports NaN/Inf in the ODE state and cuts the episode) are counted and each
 * is printed with its episode seed; they fail the run only with --fail-on-fault 1.
 *
 * Usage: soak_capi [--slots N] [--sample N] [--episode N] [--recreate N] [--max-growth-kb N]
 *                  [--fail-on-fault 0|1] */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "isc3/isc3.h"

static long rss_kb(void) {
  FILE* f = fopen("/proc/self/status", "r");
  char line[256];
  long kb = -1;
  if (!f) return -1;
  while (fgets(line, sizeof line, f))
    if (strncmp(line, "VmRSS:", 6) == 0) {
      kb = strtol(line + 6, NULL, 10);
      break;
    }
  fclose(f);
  return kb;
}

static int fail(const char* what, isc3_status st, int64_t slot) {
  fprintf(stderr, "soak: %s failed at slot %lld (status %d): %s\n", what, (long long)slot, (int)st, isc3_last_error());
  return 1;
}

static int finite_all(const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static int64_t arg(int argc, char** argv, const char* name, int64_t def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (strcmp(argv[i], name) == 0) return strtoll(argv[i + 1], NULL, 10);
  return def;
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static isc3_status create(int64_t episode_slots, isc3_env_id* env) {
  isc3_env_def def = isc3_default_env_def();
  def.episode_slots = episode_slots;
  def.psnr_db = 20.0;
  return isc3_env_create(&def, env);
}

int main(int argc, char** argv) {
  const int64_t slots = arg(argc, argv, "--slots", 1000000);
  const int64_t sample = arg(argc, argv, "--sample", 10000);
  const int64_t episode = arg(argc, argv, "--episode", 1000);
  const int64_t recreate = arg(argc, argv, "--recreate", 100000);
  const int64_t max_growth_kb = arg(argc, argv, "--max-growth-kb", 2048);
  const int64_t warmup = slots / 10;

  isc3_env_id env;
  isc3_status st = create(episode, &env);
  if (st != ISC3_OK) return fail("isc3_env_create", st, 0);
  float uobs[ISC3_UPDATE_OBS_DIM], gobs[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  uint64_t lcg = 12345, seed = 1;
  info.struct_size = sizeof info;
  int64_t resets = 0, creations = 1, faults = 0, in_episode = 0;
  long rss_warm = -1, rss_max = 0, rss_min = 1L << 40;
  const double t0 = now_s();
  int need_reset = 1;

  for (int64_t slot = 0; slot < slots; ++slot) {
    if (slot > 0 && slot % recreate == 0) {
      if ((st = isc3_env_destroy(env)) != ISC3_OK) return fail("isc3_env_destroy", st, slot);
      if ((st = create(episode, &env)) != ISC3_OK) return fail("isc3_env_create", st, slot);
      ++creations;
      need_reset = 1;
    }
    if (need_reset) {
      if ((st = isc3_env_reset(env, seed++, uobs)) != ISC3_OK) return fail("isc3_env_reset", st, slot);
      if (!finite_all(uobs, ISC3_UPDATE_OBS_DIM)) return fail("reset observation finite", ISC3_OK, slot);
      ++resets;
      need_reset = 0;
      in_episode = 0;
    }
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const int32_t a = (int32_t)((lcg >> 33) % 4 == 0); /* send in about a quarter of the slots */
    const float k = (float)((double)((lcg >> 11) & 0xFFFFF) / (double)0xFFFFF * 2.0 - 1.0);
    if ((st = isc3_env_step(env, a, k, &info, uobs, gobs)) != ISC3_OK) return fail("isc3_env_step", st, slot);
    if (!finite_all(uobs, ISC3_UPDATE_OBS_DIM) || !finite_all(gobs, ISC3_GAIN_OBS_DIM) || !isfinite(info.e_mm) ||
        !isfinite(info.reward_update) || !isfinite(info.x_bar[0]))
      return fail("step outputs finite", ISC3_OK, slot);
    if (info.fault) {  /* the env cut the episode (nothing non-finite was handed out): say where */
      ++faults;
      fprintf(stderr, "soak: physics fault at slot %lld: episode seed %llu, slot %lld of the episode, a %d, k %.6f\n",
              (long long)slot, (unsigned long long)(seed - 1), (long long)info.slot, (int)a, (double)k);
    }
    ++in_episode;
    if (info.terminated || info.truncated) need_reset = 1;

    if ((slot + 1) % sample == 0) {
      const long kb = rss_kb();
      printf("rss %lld %ld\n", (long long)(slot + 1), kb);
      fflush(stdout);
      if (slot + 1 >= warmup) {
        if (rss_warm < 0) rss_warm = kb;
        if (kb > rss_max) rss_max = kb;
        if (kb < rss_min) rss_min = kb;
      }
    }
  }
  const double secs = now_s() - t0;
  const long rss_end = rss_kb();
  if ((st = isc3_env_destroy(env)) != ISC3_OK) return fail("isc3_env_destroy", st, slots);
  if (rss_warm < 0) rss_warm = rss_end, rss_min = rss_max = rss_end;
  printf("soak: %lld slots, %lld resets, %lld creations, %lld faults in %.1f s (%.1f us/slot); "
         "RSS after warm-up %ld kB, min %ld, max %ld, end %ld kB: growth %ld kB\n",
         (long long)slots, (long long)resets, (long long)creations, (long long)faults, secs, 1e6 * secs / (double)slots,
         rss_warm, rss_min, rss_max, rss_end, rss_max - rss_warm);
  /* A fault is handled (detected, episode truncated, nothing non-finite returned) but it is a physics
   * problem in ordinary driving: reported on stderr; --fail-on-fault 1 makes it fail the run. */
  if (faults != 0) {
    fprintf(stderr, "soak: WARNING: %lld physics faults in ordinary driving (see the lines above)\n", (long long)faults);
    if (arg(argc, argv, "--fail-on-fault", 0)) return 1;
  }
  if (rss_max - rss_warm > max_growth_kb) {
    fprintf(stderr, "soak: resident memory grew by %ld kB after warm-up (limit %lld kB)\n", rss_max - rss_warm,
            (long long)max_growth_kb);
    return 1;
  }
  return 0;
}
