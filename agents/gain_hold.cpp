#include "agents/gain_hold.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace isc3 {

void check_gain_hold(double slots, const std::string& who) {
  if (!(slots >= 1 && slots <= kMaxGainHold) || slots != std::floor(slots))
    throw Error(who + ": gain_hold must be a whole number of slots in [1, " + std::to_string(kMaxGainHold) + "], got " +
                std::to_string(slots));
}

GainHold::GainHold(int slots, double gamma) : n_(slots), gamma_(gamma) {
  check_gain_hold(slots, "gain hold");
  if (!(gamma >= 0 && gamma <= 1)) throw Error("gain hold: gamma must be in [0, 1], got " + std::to_string(gamma));
}

double GainHold::discount() const { return std::pow(gamma_, n_); }

void GainHold::reset() {
  pos_ = 0;
  has_open_ = false;
  sum_ = 0;
  weight_ = 1;
}

std::optional<Transition> GainHold::decide(const GainObsF& sg, float k) {
  std::optional<Transition> closed;
  if (has_open_) {
    closed = open_;
    closed->r_gain = float(sum_);
    closed->sg_next = sg;
    closed->done = false;
  }
  open_ = Transition{};
  open_.sg = sg;
  open_.k = k;
  has_open_ = true;
  sum_ = 0;
  weight_ = 1;
  return closed;
}

void GainHold::add(double r_gain) {
  sum_ += weight_ * r_gain;
  weight_ *= gamma_;
  pos_ = (pos_ + 1) % n_;
}

std::optional<Transition> GainHold::terminal() {
  if (!has_open_) return std::nullopt;
  Transition t = open_;
  t.r_gain = float(sum_);
  t.sg_next = open_.sg;  // not bootstrapped
  t.done = true;
  has_open_ = false;
  return t;
}

}  // namespace isc3
