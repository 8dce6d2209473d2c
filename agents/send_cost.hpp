#pragma once
// The rate knob (docs/rl.md "The rate knob"): a cost λ per packet sent that the off-policy trainer
// adapts so that the update agent's duty cycle meets a target D at every PSNR of the training range.
// Constrained RL by Lagrangian relaxation: maximise E[Σ r_i] subject to DC ≤ D becomes maximise
// E[Σ (r_i − λ a_i)] over the policy, with λ ≥ 0 moved by dual ascent after each episode,
// λ ← clamp(λ + η (DC − D), 0, λ_max). That is a cap: where the reward alone sends less than D, λ stays
// at 0 and the duty cycle stays below D. As a set point (DC = D, an equality constraint) λ takes
// either sign, clamp(·, −λ_max, λ_max): a negative cost is a bonus per send that raises the duty cycle
// where the reward alone would send less.
//
// The best duty cycle differs across the PSNR range, so there is one λ per knot of PSNR (knots evenly
// spaced over the training range, linear interpolation between them, constant beyond the ends): an
// episode's dual step goes to its two neighbouring knots in proportion to the interpolation weights.
// The PSNR of a state is read from its observation's σ² (the 3rd feature of the normalised update
// observation), so the cost a transition pays follows the noise its agent saw. λ is in the learners'
// scaled reward units. The cost is applied when a batch is sampled, so every transition in the replay
// buffer pays the current λ, not the one of the episode that stored it.
#include <vector>

namespace isc3 {

struct Batch;

class SendCost {
 public:
  static constexpr double kMaxCost = 10.0;  // λ_max (scaled reward units)
  enum class Kind { Cap, SetPoint };        // DC ≤ D with λ ≥ 0, or DC = D with λ of either sign
  // target_dc in (0, 1]; step η > 0; psnr_lo_db < psnr_hi_db; knots >= 2; range_sq_mm2: the PSNR's
  // signal range (panda_range_sq_mm2). Throws isc3::Error naming the bad argument.
  SendCost(double target_dc, double step, double psnr_lo_db, double psnr_hi_db, int knots, double range_sq_mm2,
           Kind kind = Kind::Cap);

  double target() const { return target_; }
  double min_cost() const { return kind_ == Kind::Cap ? 0.0 : -kMaxCost; }
  // The PSNR a normalised σ² feature stands for (the inverse of normalise_sigma2 and sigma2_from_psnr).
  double psnr_of_feature(double sigma2_feature) const;
  double at_psnr(double psnr_db) const;
  double at_feature(double sigma2_feature) const { return at_psnr(psnr_of_feature(sigma2_feature)); }
  // One dual step for an episode at this PSNR whose greedy duty cycle was dc.
  void observe(double psnr_db, double dc);
  // r_update −= λ(σ² of su) a for every column of the batch.
  void penalise(Batch& b) const;

  const std::vector<double>& costs() const { return lambda_; }  // λ per knot, lowest PSNR first
  const std::vector<double>& knots_db() const { return knots_db_; }
  // Restores the costs (a checkpoint); throws isc3::Error when the count or a value is wrong.
  void set_costs(const std::vector<double>& costs);

 private:
  // The two knots around psnr and the weight of the upper one.
  void bracket(double psnr_db, int* lo, double* w_hi) const;
  double target_, step_, range_sq_;
  Kind kind_;
  std::vector<double> knots_db_, lambda_;
};

// The duty cycle the greedy policy would have had in an episode of `slots` slots of which `warmup`
// were forced sends, from the `greedy` slots after the warm-up where the policy (not exploration)
// chose, `greedy_sends` of them sends: (warmup + (slots − warmup) · greedy_sends / greedy) / slots.
// Negative when nothing was chosen greedily (no estimate).
double greedy_duty_cycle(long slots, long warmup, long greedy, long greedy_sends);

}  // namespace isc3
