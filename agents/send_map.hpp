#pragma once
// A trained update policy read as a map (docs/rl.md "What the Tx can know" and "The rate knob"): its
// greedy send decision over a grid of its observation at a fixed PSNR, the paper's [m_i, τ̂, σ²] and,
// for a policy that takes the Tx's copy of the Rx, the error the Tx expects if it skips, ê_skip. The
// policy sees exactly these features, so the map is the whole policy at that PSNR.
#include <cstdint>
#include <string>
#include <vector>

#include "envs/policies.hpp"

namespace isc3 {

struct SendMap {
  double psnr_db = 0;
  bool mirror = false;         // the policy reads ê_skip (UpdatePolicy::needs_rx_mirror)
  std::vector<double> m;       // rows: the SFE's m_i
  std::vector<int> tau;        // columns: τ̂, slots since the last send
  std::vector<double> e_skip_mm;  // the third axis with the mirror feature; {0} without
  std::vector<uint8_t> sends;  // 1 = send, at ((i_m * tau.size()) + i_tau) * e_skip_mm.size() + i_e
  // With the soft send (a policy file with send_temperature, agents/soft_send.hpp): the send probability
  // σ(ΔQ / T) per cell, in the order of `sends` (which then holds p ≥ ½: the first decision from reset).
  // Empty for a greedy policy.
  std::vector<double> probability;

  bool send(size_t i_m, size_t i_tau, size_t i_e = 0) const {
    return sends[(i_m * tau.size() + i_tau) * e_skip_mm.size() + i_e] != 0;
  }
  // The smallest ê_skip of the grid from which on the policy sends at (m, τ̂) (every larger grid value
  // sends too): the trigger threshold it has learned. −1 when it never sends on the grid; NaN when its
  // decision is not monotone in ê_skip (it sends at some value and skips at a larger one).
  double threshold_mm(size_t i_m, size_t i_tau) const;
};

// The greedy decisions of `policy` at PSNR `psnr_db` (σ² from `range_sq_mm2`, the PSNR's signal range).
// ê_skip is given to the policy as a Tx view whose sensed target is ê_skip mm from the copy's skip value
// (along x); `e_skip_mm` is used only when the policy needs the copy. The policy is reset before each
// decision, so a stateful policy answers from its initial state. Throws isc3::Error on an empty grid.
SendMap send_map(UpdatePolicy& policy, double psnr_db, double range_sq_mm2, const std::vector<double>& m,
                 const std::vector<int>& tau, const std::vector<double>& e_skip_mm);

// As Markdown: without the mirror feature one table of S (send) and . (skip), m by τ̂ (with the soft send,
// of the send probabilities); with it one table of the thresholds on ê_skip in mm ("never" / "not
// monotone"), m by τ̂.
std::string send_map_table(const SendMap& map);

}  // namespace isc3
