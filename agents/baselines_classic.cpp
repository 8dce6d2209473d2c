#include "agents/baselines_classic.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace isc3 {

// ---------------------------------------------------------------- linear extrapolation

void LinearPredictor::reset(const Vec3mm& x0) {
  last_ = x0;
  v_.setZero();
  since_ = 0;
  have_one_ = false;
}

Vec3mm LinearPredictor::peek() const {
  // The slot being decided is since_ + 1 slots after the last packet.
  const long ahead = std::min(since_ + 1, horizon_);
  return last_ + v_ * double(ahead);
}

Vec3mm LinearPredictor::advance(const std::optional<Vec3mm>& rx, double) {
  if (rx) {
    if (have_one_) v_ = (*rx - last_) / double(since_ + 1);
    last_ = *rx;
    have_one_ = true;
    since_ = 0;
    return last_;
  }
  const Vec3mm x = peek();
  ++since_;
  return x;
}

// ---------------------------------------------------------------- Kalman filter

void KalmanPredictor::reset(const Vec3mm& x0) {
  p_ = x0;
  v_.setZero();
  // Unknown start: wide priors (a 100 mm position std, a 1 mm/slot = 120 mm/s velocity std).
  P00_ = 1e4;
  P01_ = 0;
  P11_ = 1.0;
}

Vec3mm KalmanPredictor::advance(const std::optional<Vec3mm>& rx, double sigma2_mm2) {
  // Predict: x ← F x, P ← F P Fᵀ + Q with F = [1 1; 0 1].
  p_ += v_;
  const double P00 = P00_ + 2 * P01_ + P11_ + q_ / 4;
  const double P01 = P01_ + P11_ + q_ / 2;
  const double P11 = P11_ + q_;
  P00_ = P00, P01_ = P01, P11_ = P11;
  if (rx) {
    // Update with z = position, H = [1 0], R = σ² (floored: a noise-free link still has the pen's noise).
    const double R = std::max(sigma2_mm2, 1e-6);
    const double S = P00_ + R;
    const double K0 = P00_ / S, K1 = P01_ / S;
    const Vec3mm innovation = *rx - p_;
    p_ += K0 * innovation;
    v_ += K1 * innovation;
    const double n00 = (1 - K0) * P00_, n01 = (1 - K0) * P01_, n11 = P11_ - K1 * P01_;
    P00_ = n00, P01_ = n01, P11_ = n11;
  }
  return p_;
}

// ---------------------------------------------------------------- triggers

double TriggerRule::threshold(const Vec3mm& last_sent_mm) const {
  return std::max(weber_k * last_sent_mm.norm(), threshold_mm);
}

MirrorTrigger::MirrorTrigger(std::unique_ptr<RxPredictor> mirror, TriggerRule rule, std::string label)
    : mirror_(std::move(mirror)), rule_(rule), label_(std::move(label)) {}

int MirrorTrigger::act(const UpdateObs&, const TxView& tx) {
  if (!started_) {
    // The Tx does not see the hand's start; warm-up sends every slot, which synchronises the mirror.
    mirror_->reset(tx.x_hat_b_mm);
    started_ = true;
  }
  last_dev_ = (tx.x_hat_b_mm - mirror_->peek()).norm();
  return last_dev_ > rule_.threshold(tx.last_sent_mm) ? 1 : 0;
}

void MirrorTrigger::observe_sent(int a, const TxView& tx) {
  if (!started_) {
    mirror_->reset(tx.x_hat_b_mm);
    started_ = true;
  }
  mirror_->advance(a ? std::optional<Vec3mm>(tx.x_hat_b_mm) : std::nullopt, tx.sigma2_mm2);
}

int SkipErrorTrigger::act(const UpdateObs&, const TxView& tx) {
  if (!tx.has_rx_mirror) throw Error("skip_error: the Tx needs its copy of the Rx (env.tx_mirror)");
  return (tx.x_hat_b_mm - tx.rx_skip_mm).norm() > threshold_mm_ ? 1 : 0;
}

}  // namespace isc3
