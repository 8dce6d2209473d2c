#pragma once
// What a training loop of one family gives the trainer (agents/hr_madrl_trainer.cpp): the off-policy
// loop of D3QN/TD3/SAC (agents/off_policy_loop.*) and the on-policy loop of PPO
// (agents/on_policy_loop.*). The trainer owns the episode count, the curve, the policy files and the
// checkpoint file; a loop owns its env, agents, RNG streams and whatever else its next episode
// depends on, and puts all of that into the checkpoint.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/hr_madrl_trainer.hpp"
#include "agents/policy_models.hpp"
#include "core/config.hpp"
#include "core/nn/tensor_file.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

// One trained network to be written as a policy file <scheme>_<role>.isc3nn.
struct PolicyOut {
  std::string role;             // "update" (T) or "gain" (F)
  PolicyKind kind;
  const nn::Mlp<float>* net;    // owned by the loop
  double send_temperature = 0;  // a D3QN update policy's soft send (agents/soft_send.hpp); 0: argmax
  int gain_hold = 1;            // a gain policy's slots per decision (agents/gain_hold.hpp)
};

// One episode of a loop: its curve row and where the time went.
struct EpisodeOutcome {
  EpisodeRecord record;
  double collect_s = 0, update_s = 0;  // wall time of the env episode and of the updates after it
  int64_t gradient_updates = 0;        // in this episode's update phase
};

class RlLoop {
 public:
  virtual ~RlLoop() = default;
  // Training episode `episode` (0-based): one env episode, then the updates after it.
  virtual EpisodeOutcome run_episode(int64_t episode) = 0;
  virtual std::vector<PolicyOut> policies() const = 0;
  // Everything the next episodes depend on (networks, optimiser moments, buffers, RNG states,
  // schedules), under names of the loop's choosing, and in side files of its own in the output
  // directory that the checkpoint points to (the off-policy loop's replay log); returns the bytes
  // written to those side files. load_from restores it exactly.
  virtual int64_t save_into(nn::TensorFileWriter& out) = 0;
  virtual void load_from(const nn::TensorFileReader& in) = 0;
};

std::unique_ptr<RlLoop> make_off_policy_loop(const Config& cfg, const TrainerOptions& opt);  // D3QN/TD3/SAC
std::unique_ptr<RlLoop> make_on_policy_loop(const Config& cfg, const TrainerOptions& opt);   // PPO

// ---------------------------------------------------------------- shared by both loops

// The seed of training episode e: from the master seed and e only (a resumed run draws the same).
uint64_t training_episode_seed(uint64_t seed, int64_t episode);
// T and δ_u of the observation normalisation (agents/replay_buffer.hpp), from the config.
ObsScale obs_scale_of(const Config& cfg);
// What the learners multiply this episode's rewards (mm²) by ([agents] reward_norm, docs/rl.md
// "Reward normalisation"): 1 / (10 δ_l(σ)²) with the episode's threshold (the env after reset), or
// 1 / (100 mm²). σ is constant in an episode and part of both agents' observations, so the first
// rescales each PSNR's returns without changing which policy is best at that PSNR.
double learning_reward_scale(const Config& cfg, const TeleopEnv& env);
// The row of a finished env episode (the loop adds ε, δ_a², losses, counters).
EpisodeRecord record_of(const EpisodeSummary& s, int64_t episode, long slots);

}  // namespace isc3
