#pragma once
// The small training configuration of the RL trainer tests (test_rl_trainer, test_critic_probe) and
// the kill-during-training test (test_reliability): short synthetic episodes, a replay buffer that
// wraps within a run, a few updates per episode.
#include "core/config.hpp"

namespace isc3::test_support {

inline Config small_rl_config() {
  Config cfg;
  cfg.seed = 42;
  cfg.episode.length_slots = 140;
  cfg.episode.warmup_slots = 20;
  cfg.agents.batch = 64;
  cfg.agents.replay = 500;  // wraps around within the run
  cfg.agents.updates_per_episode = 4;
  cfg.agents.episodes = 6;
  cfg.env.trajectories = "synthetic";
  return cfg;
}

}  // namespace isc3::test_support
