// libFuzzer target: the C ABI (capi/include/isc3/isc3.h) as a foreign caller drives it.
//
// Input: a TOML config text, a NUL byte, then a program of calls. Each call is an opcode byte and
// its operands taken from the following bytes:
//   0 reset(seed: 1 byte)     1 step(a: int8, k: float32 bits)     2 step_update(a: int8)
//   3 step_gain(k: float32)   4 spec(agent: int8)                  5 episode_slots
// k comes from raw float bits, so NaN, Inf, denormals and huge values all occur; a from a signed
// byte, so out-of-range decisions occur. Every call must return a status (never crash, never
// ISC3_ERR_INTERNAL, which the header calls a bug), and whatever an OK call writes must be finite:
// the C ABI promises never to hand NaN to the caller.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "isc3/isc3.h"

namespace {
void fail(const char* call, isc3_status st) {
  std::fprintf(stderr, "fuzz_capi: %s returned %d: %s\n", call, int(st), isc3_last_error());
  std::abort();
}
void check_status(const char* call, isc3_status st) {
  if (st == ISC3_ERR_INTERNAL) fail(call, st);
  if (st != ISC3_OK && isc3_last_error()[0] == '\0') {
    std::fprintf(stderr, "fuzz_capi: %s failed (%d) without a message\n", call, int(st));
    std::abort();
  }
}
void check_finite(const char* what, const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) {
      std::fprintf(stderr, "fuzz_capi: %s[%d] = %g is not finite\n", what, i, double(v[i]));
      std::abort();
    }
}
void check_info(const isc3_step_info& s) {
  const double vals[] = {s.reward_update, s.reward_gain, s.e_mm, s.gain_K, s.dc, s.sigma2_mm2,
                         s.x_hat_b[0], s.x_hat_b[1], s.x_hat_b[2], s.x_tilde[0], s.x_tilde[1], s.x_tilde[2],
                         s.x_bar[0], s.x_bar[1], s.x_bar[2]};
  for (double v : vals)
    if (!std::isfinite(v)) {
      std::fprintf(stderr, "fuzz_capi: step info holds a non-finite value (slot %lld, fault %d)\n",
                   static_cast<long long>(s.slot), s.fault);
      std::abort();
    }
}

struct Reader {
  const uint8_t* p;
  size_t n;
  bool take(void* out, size_t k) {
    if (n < k) return false;
    std::memcpy(out, p, k);
    p += k;
    n -= k;
    return true;
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto* nul = static_cast<const uint8_t*>(std::memchr(data, 0, size));
  const size_t toml_len = nul ? size_t(nul - data) : size;
  const std::string toml(reinterpret_cast<const char*>(data), toml_len);
  Reader prog{data + toml_len + (nul ? 1 : 0), nul ? size - toml_len - 1 : 0};

  isc3_env_id env{};
  const isc3_status created = isc3_env_create_toml(toml.c_str(), &env);
  check_status("isc3_env_create_toml", created);
  if (created != ISC3_OK) {
    if (isc3_env_is_valid(env)) fail("isc3_env_create_toml (failed but left a valid handle)", created);
    return 0;
  }
  float uobs[ISC3_UPDATE_OBS_DIM], gobs[ISC3_GAIN_OBS_DIM];
  isc3_step_info info;
  info.struct_size = sizeof info;
  for (int calls = 0; calls < 4000; ++calls) {
    uint8_t op;
    if (!prog.take(&op, 1)) break;
    int8_t a8 = 0;
    float k = 0;
    switch (op % 6) {
      case 0: {
        uint8_t seed = 0;
        prog.take(&seed, 1);
        const isc3_status st = isc3_env_reset(env, seed, uobs);
        check_status("isc3_env_reset", st);
        if (st == ISC3_OK) check_finite("reset update_obs", uobs, ISC3_UPDATE_OBS_DIM);
        break;
      }
      case 1: {
        prog.take(&a8, 1);
        prog.take(&k, 4);
        const isc3_status st = isc3_env_step(env, a8, k, &info, uobs, gobs);
        check_status("isc3_env_step", st);
        if (st == ISC3_OK) {
          check_info(info);
          check_finite("step update_obs", uobs, ISC3_UPDATE_OBS_DIM);
          check_finite("step gain_obs", gobs, ISC3_GAIN_OBS_DIM);
        }
        break;
      }
      case 2: {
        prog.take(&a8, 1);
        const isc3_status st = isc3_env_step_update(env, a8, gobs);
        check_status("isc3_env_step_update", st);
        if (st == ISC3_OK) check_finite("step_update gain_obs", gobs, ISC3_GAIN_OBS_DIM);
        break;
      }
      case 3: {
        prog.take(&k, 4);
        const isc3_status st = isc3_env_step_gain(env, k, &info, uobs);
        check_status("isc3_env_step_gain", st);
        if (st == ISC3_OK) {
          check_info(info);
          check_finite("step_gain update_obs", uobs, ISC3_UPDATE_OBS_DIM);
        }
        break;
      }
      case 4: {
        prog.take(&a8, 1);
        isc3_space_spec o, act;
        o.struct_size = act.struct_size = sizeof o;
        check_status("isc3_env_spec", isc3_env_spec(env, a8, &o, &act));
        break;
      }
      default: {
        int64_t slots = 0;
        check_status("isc3_env_episode_slots", isc3_env_episode_slots(env, &slots));
        break;
      }
    }
  }
  const isc3_status st = isc3_env_destroy(env);
  if (st != ISC3_OK) fail("isc3_env_destroy", st);
  if (isc3_env_is_valid(env)) fail("isc3_env_is_valid after destroy", st);
  return 0;
}
