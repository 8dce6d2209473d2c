#pragma once
// Policies that can play either agent inside the environment (so a caller can train one agent
// against another). Built-ins here; trained ones (D3QN, TD3, ...) come from agents/.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/signal.hpp"

namespace isc3 {

// Observation of the update agent (Tx): [m_i, τ̂_i (slots since the last transmission), σ² (mm²)].
using UpdateObs = Eigen::Vector3d;
// Observation of the gain agent (Rx): [Δx_i = x̃_i - x̄_i (3, mm), a_i as seen by the Rx, σ² (mm²)].
using GainObs = Eigen::Matrix<double, 5, 1>;

// What the transmitter knows in a slot beyond the observation (for classic triggers: deadband,
// send-on-delta, a Tx mirroring the Rx's predictor). Panda-space mm.
struct TxView {
  long slot = 0;                    // index in the episode
  bool warmup = false;              // the env forces a = 1 in warm-up slots
  Eigen::Vector3d x_hat_b_mm = Eigen::Vector3d::Zero();   // sensed target now
  Eigen::Vector3d v_now_mm = Eigen::Vector3d::Zero();     // V̂_i (mm per slot)
  Eigen::Vector3d last_sent_mm = Eigen::Vector3d::Zero(); // x̂_b at the last transmission
  Eigen::Vector3d v_sent_mm = Eigen::Vector3d::Zero();    // V̂ at the last transmission
  double sigma2_mm2 = 0;
  // With env.tx_mirror: what the Rx shows in this slot if the Tx skips, from a copy of the Rx that the
  // Tx feeds with what it sent (it knows everything but the channel noise; docs/env.md "The Tx's
  // mirror of the Rx"). Without it, has_rx_mirror is false and rx_skip_mm is zero.
  bool has_rx_mirror = false;
  Eigen::Vector3d rx_skip_mm = Eigen::Vector3d::Zero();
  // With [feedback] enabled (docs/env.md "The feedback link"): the copy restarts from the newest Rx
  // state that came back and replays the Tx's sends since, so rx_skip_mm carries the channel noise up
  // to that state. feedback_age_slots is this slot minus the slot of that state (1 with no delay);
  // -1 while nothing has come back (rx_skip_mm is then the noise-free copy's).
  long feedback_age_slots = -1;
};

class UpdatePolicy {
 public:
  virtual ~UpdatePolicy() = default;
  virtual void reset() {}
  // Called once per slot, in order (warm-up slots too; the env applies a = 1 there regardless).
  // Stateful policies may learn from the decision via observe_sent().
  virtual int act(const UpdateObs& obs, const TxView& tx) = 0;
  // The decision the env applied in this slot (after the warm-up override).
  virtual void observe_sent(int /*a*/, const TxView& /*tx*/) {}
  virtual std::unique_ptr<UpdatePolicy> clone() const = 0;
  virtual std::string name() const = 0;
  // True when act() reads TxView::rx_skip_mm: an env with this policy runs the Tx's mirror of the Rx.
  virtual bool needs_rx_mirror() const { return false; }
};

class GainPolicy {
 public:
  virtual ~GainPolicy() = default;
  virtual void reset() {}
  virtual double act(const GainObs& obs) = 0;  // k in [-1, 1]; K = K_max (1 + k) / 2
  virtual std::unique_ptr<GainPolicy> clone() const = 0;
  virtual std::string name() const = 0;
};

class AlwaysSend final : public UpdatePolicy {
 public:
  int act(const UpdateObs&, const TxView&) override { return 1; }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<AlwaysSend>(); }
  std::string name() const override { return "always"; }
};

// Case 2: send every S-th slot (slots 0, S, 2S, ...).
class EverySSend final : public UpdatePolicy {
 public:
  explicit EverySSend(long s) : s_(s < 1 ? 1 : s) {}
  int act(const UpdateObs&, const TxView& tx) override { return tx.slot % s_ == 0 ? 1 : 0; }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<EverySSend>(s_); }
  std::string name() const override { return "every_" + std::to_string(s_); }

 private:
  long s_;
};

// A periodic sender at any rate: `rate` of the slots, evenly spread (slot 0 sends; a rate of 1/S sends
// the slots of every S-th). The rate counts the slots the policy decides, the warm-up's included.
class PeriodicSend final : public UpdatePolicy {
 public:
  explicit PeriodicSend(double rate) : rate_(std::clamp(rate, 0.0, 1.0)) {}
  // Slot t sends when floor(t r) steps up (1e-9 absorbs the rounding of r = 1/S).
  int act(const UpdateObs&, const TxView& tx) override {
    if (tx.slot <= 0) return 1;
    return std::floor(double(tx.slot) * rate_ + 1e-9) > std::floor(double(tx.slot - 1) * rate_ + 1e-9) ? 1 : 0;
  }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<PeriodicSend>(rate_); }
  std::string name() const override { return "periodic"; }

 private:
  double rate_;
};

// A gain per noise level ([control] gain_schedule, docs/env.md "Gain schedule"): K at the PSNR that a
// per-axis noise variance σ² corresponds to, linear in PSNR between the points, the end points' K
// beyond them. Empty: no schedule. The points come validated from the Config (increasing PSNRs).
class GainSchedule {
 public:
  GainSchedule() = default;
  GainSchedule(std::vector<double> psnr_db, std::vector<double> gain_per_s, double range_sq_mm2)
      : psnr_(std::move(psnr_db)), gain_(std::move(gain_per_s)), range_sq_(range_sq_mm2) {}
  bool empty() const { return psnr_.empty() || psnr_.size() != gain_.size(); }
  double gain_at_psnr(double psnr_db) const {
    if (psnr_db <= psnr_.front()) return gain_.front();
    if (psnr_db >= psnr_.back()) return gain_.back();
    const size_t i = size_t(std::upper_bound(psnr_.begin(), psnr_.end(), psnr_db) - psnr_.begin());
    const double t = (psnr_db - psnr_[i - 1]) / (psnr_[i] - psnr_[i - 1]);
    return gain_[i - 1] + t * (gain_[i] - gain_[i - 1]);
  }
  double gain_for_sigma2(double sigma2_mm2) const { return gain_at_psnr(psnr_from_sigma2(sigma2_mm2, range_sq_)); }

 private:
  std::vector<double> psnr_, gain_;
  double range_sq_ = 480000.0;
};

// The gain of the fixed-gain schemes: a constant, or with a schedule the scheduled K for the σ² in the
// observation (the noise of the packets the Rx receives).
class FixedGain final : public GainPolicy {
 public:
  FixedGain(double gain_per_s, double k_max, GainSchedule schedule = {})
      : k_max_(k_max), k_(action_of(gain_per_s, k_max)), schedule_(std::move(schedule)) {}
  double act(const GainObs& obs) override {
    return schedule_.empty() ? k_ : action_of(schedule_.gain_for_sigma2(obs[4]), k_max_);
  }
  std::unique_ptr<GainPolicy> clone() const override { return std::make_unique<FixedGain>(*this); }
  std::string name() const override { return scheduled() ? "scheduled" : "fixed"; }
  bool scheduled() const { return !schedule_.empty(); }
  // The action k in [−1, 1] of a gain K: the inverse of K = K_max (1 + k) / 2.
  static double action_of(double gain_per_s, double k_max) { return k_max > 0 ? 2.0 * gain_per_s / k_max - 1.0 : 0.0; }

 private:
  double k_max_;
  double k_;
  GainSchedule schedule_;
};

// A learned gain kept within [k0 − below, k0 + above] (action units, k in [−1, 1]), k0 the fixed gain's
// or the gain schedule's action for the observed σ²: a run-time trust region around the prior, for
// states the learned policy never saw (docs/rl.md "The learned gain"). Scheme parameters trust=delta
// (both sides) and trust_above=delta (above only: below = 2 leaves a lower gain free).
class TrustRegionGain final : public GainPolicy {
 public:
  TrustRegionGain(std::unique_ptr<GainPolicy> inner, FixedGain prior, double below, double above)
      : inner_(std::move(inner)), prior_(std::move(prior)), below_(below), above_(above) {}
  void reset() override { inner_->reset(); }
  double act(const GainObs& obs) override {
    const double k0 = prior_.act(obs);
    return std::clamp(inner_->act(obs), k0 - below_, k0 + above_);
  }
  std::unique_ptr<GainPolicy> clone() const override {
    return std::make_unique<TrustRegionGain>(inner_->clone(), prior_, below_, above_);
  }
  std::string name() const override { return inner_->name() + "+trust"; }

 private:
  std::unique_ptr<GainPolicy> inner_;
  FixedGain prior_;
  double below_, above_;
};

}  // namespace isc3
