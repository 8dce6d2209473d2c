#pragma once
// The two agents' observation and action spaces (docs/env.md): their layout, sizes and bounds are
// written here once, and the replay buffer, the vector env, the C ABI and the bindings read them
// from here.
//
//   update agent (Tx): observation [m_i, τ̂_i (slots), σ² (mm²)]        action a_i ∈ {0, 1}
//   gain agent (Rx):   observation [Δx_i (3, mm), a_i seen by the Rx, σ² (mm²)]   action k_i ∈ [-1, 1]
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "envs/policies.hpp"

namespace isc3 {

inline constexpr int kUpdateObsDim = int(UpdateObs::RowsAtCompileTime);  // 3
inline constexpr int kGainObsDim = int(GainObs::RowsAtCompileTime);      // 5

enum class AgentId { Update = 0, Gain = 1 };

// A one-dimensional space. Discrete spaces hold the integers 0 .. n - 1 (one element); boxes hold
// float values within [low, high] per element, ±infinity where nothing bounds them.
struct Space {
  std::string name;           // "update.observation", "update.action", "gain.observation", "gain.action"
  bool discrete = false;
  int64_t n = 0;              // discrete: number of values
  std::vector<double> low, high;
  int dim() const { return int(low.size()); }
};

struct AgentSpaces {
  Space observation, action;
};

// The spaces of an agent for a configuration. Bounds that follow from the config: τ̂ ≤ the episode's
// length in slots, σ² ≤ its value at the lowest PSNR the config accepts (−20 dB), the Rx's a_i ∈ [0, 1].
// m_i and Δx_i are unbounded (a learned statistic; the channel's Gaussian noise).
AgentSpaces agent_spaces(const Config& cfg, AgentId agent);

}  // namespace isc3
