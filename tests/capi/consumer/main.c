/* Creates an environment through an installed libisc3 and steps it once. */
#include <stdio.h>

#include <isc3/isc3.h>

int main(void) {
  isc3_env_id env;
  float uo[ISC3_UPDATE_OBS_DIM], go[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  info.struct_size = sizeof info;
  if (isc3_env_create_toml(NULL, &env) != ISC3_OK || isc3_env_reset(env, 1, uo) != ISC3_OK ||
      isc3_env_step(env, 1, 0.0f, &info, uo, go) != ISC3_OK) {
    fprintf(stderr, "consumer: %s\n", isc3_last_error());
    return 1;
  }
  printf("consumer: isc3 %d.%d.%d, slot %lld, e = %.3f mm\n", isc3_version().major, isc3_version().minor,
         isc3_version().patch, (long long)info.slot, info.e_mm);
  return isc3_env_destroy(env) == ISC3_OK ? 0 : 1;
}
