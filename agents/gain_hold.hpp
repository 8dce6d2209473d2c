#pragma once
// A gain decision that lasts ([agents] gain_hold = N; docs/rl.md "A gain decision that lasts"). The gain
// agent chooses k in slots 0, N, 2N, ... of an episode and the action stays for the N slots that follow.
// Its learner sees one transition per decision, the macro step
//   (s at the decision, k, R = Σ_{j<N} γ^j r_j, s at the next decision, done),
// whose bootstrap is discounted by γ^N (the learner's discount: td3_options / sac_options). A decision
// that the episode cuts short before the next one is due (the time limit, a physics fault) has no next
// state and is dropped, as the per-slot loop drops its last slot; at a terminal slot
// (segment_end_is_terminal) it is kept with done = true. N = 1 is the paper's gain agent.
#include <optional>
#include <string>

#include "agents/replay_buffer.hpp"

namespace isc3 {

inline constexpr int kMaxGainHold = 1200;  // the range of [agents] gain_hold (core/config.cpp)
// Throws isc3::Error "<who>: gain_hold must be a whole number of slots in [1, 1200], got ..." unless
// slots is one; the one check of the trainer's GainHold, policy files and NetGainPolicy.
void check_gain_hold(double slots, const std::string& who);

class GainHold {
 public:
  // slots in [1, kMaxGainHold], gamma in [0, 1]; throws isc3::Error otherwise.
  GainHold(int slots, double gamma);
  int slots() const { return n_; }
  double discount() const;  // γ^N, the macro step's discount
  void reset();             // an episode starts: the decision in progress is dropped
  bool due() const { return pos_ == 0; }  // this slot takes a new decision
  // In a due slot: closes the decision in progress with s' = sg (its transition, when there is one)
  // and opens the next with (sg, k).
  std::optional<Transition> decide(const GainObsF& sg, float k);
  float action() const { return open_.k; }  // the k held since the last decision
  // After every slot: its (scaled) gain reward. The next decision is due after N of them.
  void add(double r_gain);
  // The slot just added was terminal: the decision in progress closes with done = true.
  std::optional<Transition> terminal();

 private:
  int n_;
  double gamma_;
  int pos_ = 0;           // slots added to the open decision (0: a decision is due)
  bool has_open_ = false;
  Transition open_;       // sg and k of the open decision; r_gain is summed in sum_
  double sum_ = 0, weight_ = 1;  // Σ γ^j r_j so far and γ^j of the next slot
};

}  // namespace isc3
