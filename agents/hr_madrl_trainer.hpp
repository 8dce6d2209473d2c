#pragma once
// The HR-MADRL trainer: paper Algorithm 3 for the proposed method and, with the same loops, the
// learned baselines (docs/rl.md):
//   hr-madrl  T by D3QN, F by TD3                case3  T always sends, F by TD3
//   case5     T by D3QN, F fixed gain (15 s^-1)  case6  T by D3QN, F by SAC
//   case7     T and F by PPO (on-policy: one episode is one rollout)
// Two loops, one per family: the off-policy loop (agents/off_policy_loop.cpp: D3QN, TD3, SAC with one
// joint replay buffer) and the on-policy loop (agents/on_policy_loop.cpp: PPO). This file drives
// either: the episode count, the curve, the policy files and the checkpoint.
//
// Termination versus truncation when bootstrapping: the env flags the end of the trajectory segment
// as `terminated`. The operator would go on moving, so by default that is a time limit (the last
// transition has no observed S' and is not stored; the others bootstrap). `segment_end_is_terminal`
// makes it a true terminal (d_o = 1: the paper's "end of an epoch"). Physics faults drop the slot.
//
// Checkpoints (out_dir/checkpoint.isc3nn, atomic, agents/resumable_run.hpp) hold every network,
// target, Adam moment, every RNG state, ε, the noise variance, the counters and the curve so far;
// the replay buffer's transitions are in an append-only log next to it (out_dir/replay.log, each
// checkpoint appends the new ones and records the log's length and checksum). A run killed at any
// moment resumes from the last checkpoint and ends exactly as an uninterrupted run (docs/rl.md
// "Checkpoints and resume").
#include <memory>
#include <string>
#include <vector>

#include "agents/d3qn.hpp"
#include "agents/ppo.hpp"
#include "agents/sac.hpp"
#include "agents/td3.hpp"
#include "core/config.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

enum class Scheme { HrMadrl, Case3, Case5, Case6, Case7 };
Scheme parse_scheme(const std::string& name);  // "hr-madrl" | "case3" | "case5" | "case6" | "case7"
std::string scheme_name(Scheme s);

struct TrainerOptions {
  Scheme scheme = Scheme::HrMadrl;
  std::string out_dir;               // checkpoint, curve CSV, policy files
  int64_t episodes = -1;             // episodes in all (a resumed run counts the earlier ones); <0: [agents] episodes
  int64_t checkpoint_every = 10;     // episodes between checkpoints (and one at the end)
  bool huber_td = true;              // D3QN TD loss: Huber (δ = 1, scaled-reward units) or squared
  bool segment_end_is_terminal = false;  // the segment's end: d_o = 1 (true) or a time limit (false)
  bool resume = true;                // continue from out_dir/checkpoint.isc3nn if it exists
  int64_t stop_after_episodes = -1;  // >= 0: return after this many episodes of this process (tests)
  bool progress = true;              // progress line on stderr
};

// The agents' options from the [agents] config keys (docs/rl.md).
D3qnOptions d3qn_options(const Config& cfg, bool huber);
// The gain learner's discount: γ per slot, or γ^N per decision with [agents] gain_hold = N (agents/gain_hold.hpp).
double gain_discount(const Config& cfg);
Td3Options td3_options(const Config& cfg);
SacOptions sac_options(const Config& cfg);
PpoOptions ppo_options(const Config& cfg);

// One row of the training curve (one episode).
struct EpisodeRecord {
  int64_t episode = 0;
  double psnr_db = 0;
  double return_r = 0;      // Σ r_i (the update agent's hybrid reward, mm² units)
  double mean_v = 0;        // mean Huber cost v_i (mm²) = −mean reward of F
  double dc = 0;            // duty cycle (warm-up included)
  double se_mm = 0;         // S_e after warm-up
  double eps = 0;           // ε used in this episode
  double noise_var = 0;     // δ_a² used in this episode (TD3)
  double loss_update = 0;   // mean TD loss of T's updates after the episode (PPO: policy loss)
  double loss_gain = 0;     // mean critic loss of F (PPO: policy loss)
  int64_t slots = 0;
  int64_t updates = 0;      // gradient updates so far
  double wall_s = 0;        // wall time of the episode with its updates (not part of the result)
  double send_cost = 0;     // the rate knob's cost per send at this episode's PSNR after its dual step (0: off)
};
std::string curve_csv(const std::vector<EpisodeRecord>& rows);
// A curve.csv back (numbers as printed); throws isc3::Error naming the file and line.
std::vector<EpisodeRecord> read_curve_csv(const std::string& path);

struct TrainResult {
  std::vector<EpisodeRecord> curve;
  std::string update_policy_path, gain_policy_path;  // empty when the scheme has no learned agent there
  double collect_s = 0, update_s = 0;                // wall time in this process
  int64_t collected_slots = 0, gradient_updates = 0; // in this process
  // Checkpoints written in this process: how many, the bytes of every file they wrote (policy files,
  // curve, checkpoint) and their wall time (the time outside episodes).
  int64_t checkpoints = 0, checkpoint_bytes = 0;
  double checkpoint_s = 0;
  bool finished = false;
};

class HrMadrlTrainer {
 public:
  HrMadrlTrainer(const Config& cfg, TrainerOptions options);
  ~HrMadrlTrainer();
  TrainResult run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The model card of a run (Markdown, no absolute paths): how it was trained, the config keys that
// differ from the defaults, the end of the curve, and `evaluation` (a summary table) if not empty.
// The trainer writes it to card_path_of(options) when the run finishes; the CLI rewrites it with the
// evaluation.
std::string rl_model_card(const Config& cfg, const TrainerOptions& opt, const std::vector<EpisodeRecord>& curve,
                          const std::string& evaluation);
std::string card_path_of(const TrainerOptions& opt);  // out_dir/<scheme>.md
// A run has finished when its model card exists (written atomically, only at the end): nothing to
// load, nothing to train.
bool run_finished(const TrainerOptions& opt);
// The off-policy loop's replay log next to the checkpoint (agents/replay_buffer.hpp): out_dir/replay.log.
std::string replay_log_path(const TrainerOptions& opt);
std::string gain_replay_log_path(const TrainerOptions& opt);  // the gain agent's macro steps, with gain_hold > 1

// The env for training and evaluation: the config's trajectory source, and learned SFE/SFR models
// when env.sfe_model / env.sfr_model name files (agents/semantic_models.hpp).
std::unique_ptr<TeleopEnv> make_rl_env(const Config& cfg);

}  // namespace isc3
