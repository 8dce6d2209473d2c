// Physics faults in ordinary use: the teleoperation env on the ODE Panda driven by random actions
// (update ~ Bernoulli(0.5), gain ~ U[-1, 1], so K ~ U[0, K_max]) across the default PSNR range and at
// the bottom of the configurable range (-20 dB, where the received targets are noise metres wide and
// the hand is slammed at the Cartesian limits into the table and the edges of the workspace).
// Zero faults must occur. CI runs 10^5 + 10^5 slots; scripts/fault_soak.sh runs 10^6 + 10^5 slots
// (ISC3_FAULT_SLOTS, ISC3_FAULT_SLOTS_LOW_PSNR).
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "core/config.hpp"
#include "core/rng.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {
namespace {

long slots_from_env(const char* name, long fallback) {
  const char* s = std::getenv(name);
  if (!s || !*s) return fallback;
  const long n = std::strtol(s, nullptr, 10);
  if (n <= 0) throw std::runtime_error(std::string(name) + " must be a positive slot count, got '" + s + "'");
  return n;
}

struct FaultRun {
  long slots = 0, episodes = 0, faults = 0;
};

// Random actions for `slots` slots; psnr_db empty: the env's own per-episode draw (train_range).
FaultRun random_actions(long slots, std::optional<double> psnr_db, uint64_t seed) {
  Config cfg;
  TeleopEnv env(cfg);
  Rng rng = Rng::stream(seed, "fault-actions");
  FaultRun run;
  uint64_t episode_seed = seed * 1000003;
  bool need_reset = true;
  for (long s = 0; s < slots; ++s) {
    if (need_reset) {
      env.reset(++episode_seed, psnr_db);
      ++run.episodes;
      need_reset = false;
    }
    const int a = rng.bernoulli(0.5) ? 1 : 0;
    const double k = rng.uniform(-1, 1);
    const SlotInfo info = env.step(a, k);
    if (info.fault) {
      ++run.faults;
      std::printf("  fault: episode seed %llu, slot %ld, PSNR %.2f dB, K %.2f 1/s, x_tilde (%.0f, %.0f, %.0f) mm\n",
                  static_cast<unsigned long long>(episode_seed), info.slot, info.psnr_db, info.gain_K,
                  info.x_tilde.x(), info.x_tilde.y(), info.x_tilde.z());
    }
    if (info.terminated || info.truncated) need_reset = true;
    ++run.slots;
  }
  return run;
}

TEST(PandaFaults, RandomActionsOverTheDefaultPsnrRangeNeverFault) {
  const long slots = slots_from_env("ISC3_FAULT_SLOTS", 100000);
  const FaultRun r = random_actions(slots, std::nullopt, 1);
  std::printf("random actions, PSNR drawn per episode in the default range: %ld slots, %ld episodes, %ld faults\n",
              r.slots, r.episodes, r.faults);
  EXPECT_EQ(r.faults, 0);
}

TEST(PandaFaults, RandomActionsAtMinus20DbNeverFault) {
  const long slots = slots_from_env("ISC3_FAULT_SLOTS_LOW_PSNR", 100000);
  const FaultRun r = random_actions(slots, -20.0, 2);
  std::printf("random actions at -20 dB: %ld slots, %ld episodes, %ld faults\n", r.slots, r.episodes, r.faults);
  EXPECT_EQ(r.faults, 0);
}

}  // namespace
}  // namespace isc3
