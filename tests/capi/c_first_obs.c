/* The first N update and gain observations of an episode as float32 bit patterns: the reference the
 * Node.js example (capi/node/episode.js --obs N) must equal bit for bit. Usage: capi_c_first_obs N */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "isc3/isc3.h"

static void print_row(const char* what, long slot, const float* v, int n) {
  int i;
  printf("%s %ld", what, slot);
  for (i = 0; i < n; ++i) {
    unsigned int u;
    memcpy(&u, v + i, sizeof u);
    printf(" %08x", u);
  }
  printf("\n");
}

int main(int argc, char** argv) {
  const long rows = argc > 1 ? atol(argv[1]) : 10;
  isc3_env_def def = isc3_default_env_def();
  isc3_env_id env;
  float uo[ISC3_UPDATE_OBS_DIM], go[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  long slot;
  info.struct_size = sizeof info;
  def.config_toml = "[episode]\nlength_slots = 120\nwarmup_slots = 10\n[env]\npsnr_mode = \"fixed\"\n";
  if (isc3_env_create(&def, &env) != ISC3_OK || isc3_env_reset(env, 7, uo) != ISC3_OK) {
    fprintf(stderr, "c_first_obs: %s\n", isc3_last_error());
    return 1;
  }
  for (slot = 0; slot < rows; ++slot) {
    print_row("update", slot, uo, ISC3_UPDATE_OBS_DIM);
    if (isc3_env_step_update(env, slot % 3 == 0, go) != ISC3_OK) return 1;
    print_row("gain", slot, go, ISC3_GAIN_OBS_DIM);
    if (isc3_env_step_gain(env, 0.25f, &info, uo) != ISC3_OK) return 1;
    if (info.terminated || info.truncated) break;
  }
  isc3_env_destroy(env);
  return 0;
}
