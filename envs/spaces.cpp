#include "envs/spaces.hpp"

#include <limits>

#include "core/signal.hpp"

namespace isc3 {

AgentSpaces agent_spaces(const Config& cfg, AgentId agent) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double sigma2_max = sigma2_from_psnr(-20.0, panda_range_sq_mm2(cfg.spaces));
  // τ̂ counts the slots since the last packet; an episode has at most length_slots (or max_steps) slots.
  const int64_t slots = cfg.episode.max_steps > 0 ? std::min(cfg.episode.length_slots, cfg.episode.max_steps)
                                                  : cfg.episode.length_slots;
  AgentSpaces s;
  if (agent == AgentId::Update) {
    s.observation = {"update.observation", false, 0, {-inf, 0.0, 0.0}, {inf, double(slots), sigma2_max}};
    s.action = {"update.action", true, 2, {0.0}, {1.0}};
  } else {
    s.observation = {"gain.observation", false, 0, {-inf, -inf, -inf, 0.0, 0.0}, {inf, inf, inf, 1.0, sigma2_max}};
    s.action = {"gain.action", false, 0, {-1.0}, {1.0}};
  }
  return s;
}

}  // namespace isc3
