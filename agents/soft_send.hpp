#pragma once
// The soft send decision (docs/rl.md "The soft send"): instead of argmax Q, the update agent sends with
// the probability p = σ((Q(s, 1) − Q(s, 0)) / T) of a Boltzmann policy at temperature T (scaled reward
// units), and the sends are drawn from p by error diffusion instead of coin flips. An accumulator c
// (0 at the episode start) takes p each slot; the agent sends when c ≥ ½ and then takes 1 from it. Over
// any run of slots the number of sends differs from Σ p by less than one, a constant p gives an
// evenly spaced schedule (p = 1/s: every s-th slot), and no random stream is needed, so a policy file
// evaluates the same on every run. T = 0 is the greedy decision, Q(s, 1) > Q(s, 0).
//
// Why: a constrained MDP's optimum can be a randomised policy. With the set point, the greedy policy's
// duty cycle jumps from about 0.2 to 1 as the send cost falls (docs/experiments/set_point.md); a send
// probability that moves smoothly with the Q gap gives the dual step a duty cycle it can steer.
namespace isc3 {

class SoftSend {
 public:
  // temperature >= 0 and finite; throws isc3::Error otherwise.
  explicit SoftSend(double temperature = 0);
  double temperature() const { return temperature_; }
  // The Boltzmann probability of a send for this Q gap (0 or 1 at T = 0; ½ at a gap of exactly 0).
  double probability(double q_gap) const;
  // This slot's decision (1 = send) for the Q gap; moves the accumulator.
  int decide(double q_gap);
  void reset() { acc_ = 0; }
  double accumulator() const { return acc_; }

 private:
  double temperature_;
  double acc_ = 0;
};

}  // namespace isc3
