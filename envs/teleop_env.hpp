#pragma once
// The ISC3 teleoperation environment (docs/spec.md §3): one episode follows one operator trajectory
// segment; each slot the update agent (Tx) decides whether to send, then the gain agent (Rx)
// sets the control gain, then the Panda moves for one slot.
//
// A slot has two phases, because the gain agent observes the outcome of the update decision:
//   reset()            -> update observation of slot 0
//   act_update(a)      -> gain observation of this slot   (channel, SFR selector)
//   act_gain(k)        -> SlotResult (rewards, flags, info) and the next update observation
// step(a, k) does both phases. The first warmup_slots slots force a_i = 1 (docs/spec.md §3.3).
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"
#include "core/trajectory.hpp"
#include "envs/plant.hpp"
#include "envs/policies.hpp"
#include "envs/semantic.hpp"

namespace isc3 {

// What happened in one slot. Positions in Panda-space mm.
struct SlotInfo {
  long slot = 0;              // index in the episode
  int a = 0;                  // the Tx's applied decision (forced to 1 in warm-up)
  bool delivered = false;     // a packet reached the Rx in this slot
  bool warmup = false;
  double e_mm = 0;            // ||x̄ - x̂_b|| after the slot's motion
  double v = 0;               // Huber(e)
  double reward_update = 0;   // r_i
  double reward_gain = 0;     // -v_i
  double gain_K = 0;          // s^-1
  double sigma2_mm2 = 0, psnr_db = 0;
  double dc = 0;              // duty cycle so far (warm-up included)
  Vec3 x_b = Vec3::Zero();        // noise-free target x_b,i (mapped pen position)
  Vec3 x_hat_b = Vec3::Zero();    // sensed target x̂_b,i
  Vec3 x_tilde = Vec3::Zero();    // the Rx's reconstruction x̃_i
  Vec3 x_bar = Vec3::Zero();      // the hand after the slot
  bool terminated = false;    // end of the trajectory segment
  bool truncated = false;     // step limit or physics fault
  bool fault = false;         // the physics produced NaN/Inf; the episode was cut
};

struct EpisodeSummary {
  long slots = 0;
  double dc = 0, dc_after_warmup = 0;
  ErrorStats error;          // over slots after warm-up
  ErrorStats error_all;      // over all slots
  double return_update = 0, return_gain = 0;
  double psnr_db = 0;
};

// [control] gain_schedule over the PSNRs of the config's Panda box (empty when none is set).
GainSchedule gain_schedule_of(const Config& cfg);
// The gain of the fixed-gain schemes: control.fixed_gain, or the schedule when one is set.
inline FixedGain fixed_gain_of(const Config& cfg) {
  return FixedGain(cfg.control.fixed_gain, cfg.control.k_max, gain_schedule_of(cfg));
}

// Where episodes come from: operator trajectories in Touch mm at the slot rate.
class TrajectorySource {
 public:
  // "synthetic": each episode synthesizes a fresh trajectory (operator kind from [operator]).
  // Otherwise a CSV file or a directory of CSV files, resampled to the slot rate at load.
  TrajectorySource(const Config& cfg, const std::string& spec);
  // A segment of n slots (the whole trajectory if shorter) drawn with rng.
  Trajectory segment(Rng& rng, long n) const;
  bool synthetic() const { return synthetic_; }
  size_t num_files() const { return files_.size(); }

 private:
  Config cfg_;
  bool synthetic_ = true;
  std::vector<Trajectory> files_;
};

class TeleopEnv {
 public:
  explicit TeleopEnv(const Config& cfg, std::shared_ptr<const TrajectorySource> source = nullptr,
                     std::unique_ptr<Plant> plant = nullptr);
  ~TeleopEnv();

  void set_extractor(std::unique_ptr<FeatureExtractor> f) { sfe_ = std::move(f); }
  // The paper's selector with this reconstructor (SFR) at the Rx.
  void set_reconstructor(std::unique_ptr<Reconstructor> r) { rx_ = std::make_unique<SelectorReceiver>(std::move(r)); }
  void set_receiver(std::unique_ptr<Receiver> rx) { rx_ = std::move(rx); }
  void set_update_policy(std::unique_ptr<UpdatePolicy> p) { update_policy_ = std::move(p); }  // null: external
  void set_gain_policy(std::unique_ptr<GainPolicy> p) { gain_policy_ = std::move(p); }        // null: external
  UpdatePolicy* update_policy() const { return update_policy_.get(); }
  GainPolicy* gain_policy() const { return gain_policy_.get(); }

  // The duty cycle d the Tx commits to for the episodes that follow (channel.power_model = average,
  // docs/env.md "The energy view"); until called, channel.committed_dc. Throws outside [0, 1].
  void set_committed_dc(double d);
  double committed_dc() const { return committed_dc_; }
  // New episode. psnr_db overrides the config's PSNR mode; trajectory overrides the source.
  UpdateObs reset(uint64_t seed, std::optional<double> psnr_db = std::nullopt,
                  std::optional<Trajectory> trajectory = std::nullopt);
  GainObs act_update(int a);
  SlotInfo act_gain(double k);
  SlotInfo step(int a, double k);
  // Plays the built-in policies for the agents that have one; the other actions come from a / k.
  SlotInfo step_auto(std::optional<int> a = std::nullopt, std::optional<double> k = std::nullopt);

  const UpdateObs& update_obs() const { return update_obs_; }
  const GainObs& gain_obs() const { return gain_obs_; }
  // The gain agent's view of the Rx after the slot's motion, before the next slot's packet:
  // [x̃_i − x̄_i (3, mm), whether a packet arrived in slot i, σ² (mm²)]; after reset() [0, 0, 0, 0, σ²].
  // What a caller that steps both agents at once (a parallel-agents view) gives the gain agent.
  GainObs next_gain_obs() const;
  const TxView& tx_view() const { return tx_; }
  // The update action the built-in policy (if any) takes now; external: nullopt.
  std::optional<int> builtin_update_action();
  bool needs_reset() const { return phase_ == Phase::Done || phase_ == Phase::Fresh; }
  bool started() const { return phase_ != Phase::Fresh; }  // reset() was called at least once
  bool awaiting_gain() const { return phase_ == Phase::Gain; }
  long slot() const { return slot_; }
  long episode_slots() const { return static_cast<long>(traj_.size()); }
  EpisodeSummary summary() const;
  const Config& config() const { return cfg_; }
  const Plant& plant() const { return *plant_; }
  const Trajectory& trajectory() const { return traj_; }
  // The episode's σ² (mm² per axis): the noise of a delivered packet, sensing included. Under the
  // per-packet power model the PSNR's; under the average model the lower one the committed duty cycle
  // buys. The agents' observations, the Rx and the reward's thresholds all read this one.
  double sigma2_mm2() const { return sigma2_; }
  const UpdateReward& reward() const { return reward_; }  // this episode's thresholds (after reset)

 private:
  enum class Phase { Fresh, Update, Gain, Done };
  void prepare_update_obs();
  void update_from_feedback();

  Config cfg_;
  std::shared_ptr<const TrajectorySource> source_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<FeatureExtractor> sfe_;
  std::unique_ptr<Receiver> rx_;
  std::unique_ptr<Receiver> mirror_;  // env.tx_mirror: the Tx's noise-free copy of rx_
  // [feedback] with a mirror: the Rx's states on their way back (its slot, the state, lost or not),
  // the newest that arrived and its slot, and what the Tx sent in each slot of the episode.
  struct FedBack {
    long slot;
    std::unique_ptr<Receiver> rx;
    bool lost;
  };
  std::deque<FedBack> fb_pending_;
  std::unique_ptr<Receiver> fb_latest_;
  long fb_latest_slot_ = -1;
  std::vector<std::optional<Vec3>> tx_sent_;
  Rng fb_rng_;
  std::unique_ptr<UpdatePolicy> update_policy_;
  std::unique_ptr<GainPolicy> gain_policy_;
  TouchToPanda map_;
  UpdateReward reward_;
  std::optional<Channel> channel_;
  Rng sense_rng_, disturb_rng_;

  Phase phase_ = Phase::Fresh;
  Trajectory traj_;
  long slot_ = 0;
  double psnr_db_ = 0, sigma2_ = 0;
  double committed_dc_ = 1.0;
  // The budget guard (channel.budget_burst, energy view): tokens per slot after the warm-up (< 0: off)
  // and the tokens saved up.
  double guard_rate_ = -1, guard_tokens_ = 0;
  Vec3 x_hat_b_prev_ = Vec3::Zero(), x_hat_b_ = Vec3::Zero(), x_b_ = Vec3::Zero();
  Vec3 v_sent_ = Vec3::Zero(), x_tilde_ = Vec3::Zero();
  Vec3 v_rx_ = Vec3::Zero(), last_sent_ = Vec3::Zero();
  TxView tx_;
  long tau_slots_ = 0;
  int a_ = 0;
  bool delivered_ = false;
  UpdateObs update_obs_ = UpdateObs::Zero();
  GainObs gain_obs_ = GainObs::Zero();
  DutyCycle dc_;
  std::vector<double> errors_, errors_all_;
  double ret_update_ = 0, ret_gain_ = 0;
};

}  // namespace isc3
