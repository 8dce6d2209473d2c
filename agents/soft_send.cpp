#include "agents/soft_send.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace isc3 {

SoftSend::SoftSend(double temperature) : temperature_(temperature) {
  if (!(temperature >= 0) || !std::isfinite(temperature))
    throw Error("soft send: temperature must be a finite number >= 0 (scaled reward units), got " +
                std::to_string(temperature));
}

double SoftSend::probability(double q_gap) const {
  if (temperature_ == 0) return q_gap > 0 ? 1.0 : q_gap < 0 ? 0.0 : 0.5;
  return 1.0 / (1.0 + std::exp(-q_gap / temperature_));
}

int SoftSend::decide(double q_gap) {
  if (temperature_ == 0) return q_gap > 0 ? 1 : 0;  // the greedy decision, as D3qn::greedy
  acc_ += probability(q_gap);
  if (acc_ < 0.5) return 0;
  acc_ -= 1;
  return 1;
}

}  // namespace isc3
