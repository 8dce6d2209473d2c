#pragma once
// Classic baselines of docs/spec.md §7 (docs/baselines.md): what the receiver shows between packets (a
// predictor), the triggers that decide at the transmitter, and a constant-velocity Kalman filter.
//
// One building block serves several schemes: an RxPredictor says what the Rx shows when nothing
// arrives (hold, linear extrapolation, Kalman, Koopman in agents/semccc.hpp). The Rx runs it
// (PredictorReceiver); a triggered Tx (MirrorTrigger) runs an identical copy fed with what it sent,
// so it knows what the Rx will show, and sends only when the sensed value leaves that by a threshold:
//
//   deadband_hold  hold predictor,   Weber rule  (perceptual deadband, Hinterseer et al. 2008)
//   deadband_pred  linear predictor, Weber rule  (deadband with prediction, as in haptic codecs)
//   send_on_delta  hold predictor,   absolute threshold (Miskowicz 2006)
//   mirror         linear predictor, absolute threshold
//   kalman         Kalman predictor at the Rx, every sample sent
//
// Positions are Panda-space mm; velocities mm per slot.
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "envs/policies.hpp"
#include "envs/semantic.hpp"

namespace isc3 {

using Vec3mm = Eigen::Vector3d;

// What the receiver shows between packets. advance() commits one slot (a packet or none) and returns
// x̃_i; peek() is the x̃_i it would return if nothing arrived in the current slot (no side effects).
class RxPredictor {
 public:
  virtual ~RxPredictor() = default;
  virtual void reset(const Vec3mm& x0_mm) = 0;
  virtual Vec3mm peek() const = 0;
  virtual Vec3mm advance(const std::optional<Vec3mm>& received_mm, double sigma2_mm2) = 0;
  virtual Vec3mm velocity_mm() const = 0;  // current velocity estimate (mm per slot)
  virtual std::unique_ptr<RxPredictor> clone() const = 0;
  virtual std::string name() const = 0;
};

// Zero-order hold: x̃_i = the last received value.
class HoldPredictor final : public RxPredictor {
 public:
  void reset(const Vec3mm& x0) override { x_ = x0; }
  Vec3mm peek() const override { return x_; }
  Vec3mm advance(const std::optional<Vec3mm>& rx, double) override {
    if (rx) x_ = *rx;
    return x_;
  }
  Vec3mm velocity_mm() const override { return Vec3mm::Zero(); }
  std::unique_ptr<RxPredictor> clone() const override { return std::make_unique<HoldPredictor>(*this); }
  std::string name() const override { return "hold"; }

 private:
  Vec3mm x_ = Vec3mm::Zero();
};

// First-order hold on the packets: the velocity is the slope between the last two received values
// (over the slots between them); between packets x̃ = x_last + v · min(slots since, horizon).
// The horizon caps how far a (noisy) slope is extrapolated; after it the value is held.
class LinearPredictor final : public RxPredictor {
 public:
  explicit LinearPredictor(long horizon_slots = 20) : horizon_(horizon_slots < 0 ? 0 : horizon_slots) {}
  void reset(const Vec3mm& x0) override;
  Vec3mm peek() const override;
  Vec3mm advance(const std::optional<Vec3mm>& rx, double) override;
  Vec3mm velocity_mm() const override { return since_ < horizon_ ? v_ : Vec3mm::Zero(); }
  std::unique_ptr<RxPredictor> clone() const override { return std::make_unique<LinearPredictor>(*this); }
  std::string name() const override { return "linear(h=" + std::to_string(horizon_) + ")"; }

 private:
  long horizon_;
  Vec3mm last_ = Vec3mm::Zero(), v_ = Vec3mm::Zero();
  long since_ = 0;       // slots since the last packet (0 = it arrived in the last committed slot)
  bool have_one_ = false;  // a first packet arrived (the slope needs two)
};

// Constant-velocity Kalman filter per axis, state (position mm, velocity mm/slot), one slot per step.
// Process noise: piecewise-constant white acceleration with std accel_sd (mm/slot²): Q = q [¼ ½; ½ 1].
// Measurement noise: the channel's σ² (the Rx knows the PSNR, as the paper's gain agent does).
class KalmanPredictor final : public RxPredictor {
 public:
  explicit KalmanPredictor(double accel_sd_mm_per_slot2 = 0.1) : q_(accel_sd_mm_per_slot2 * accel_sd_mm_per_slot2) {}
  void reset(const Vec3mm& x0) override;
  Vec3mm peek() const override { return p_ + v_; }
  Vec3mm advance(const std::optional<Vec3mm>& rx, double sigma2_mm2) override;
  Vec3mm velocity_mm() const override { return v_; }
  std::unique_ptr<RxPredictor> clone() const override { return std::make_unique<KalmanPredictor>(*this); }
  std::string name() const override { return "kalman_cv"; }
  // The covariance of one axis (all axes share it: same noise, same measurements times).
  double var_position() const { return P00_; }

 private:
  double q_;
  Vec3mm p_ = Vec3mm::Zero(), v_ = Vec3mm::Zero();
  double P00_ = 0, P01_ = 0, P11_ = 0;
};

// The Rx side of a scheme with a predictor.
class PredictorReceiver final : public Receiver {
 public:
  explicit PredictorReceiver(std::unique_ptr<RxPredictor> p) : p_(std::move(p)) {}
  void reset(const Eigen::Vector3d& x0) override { p_->reset(x0); }
  Eigen::Vector3d step(const std::optional<Eigen::Vector3d>& rx, double sigma2) override { return p_->advance(rx, sigma2); }
  Eigen::Vector3d velocity_mm() const override { return p_->velocity_mm(); }
  Eigen::Vector3d peek() const override { return p_->peek(); }
  std::unique_ptr<Receiver> clone() const override { return std::make_unique<PredictorReceiver>(p_->clone()); }
  std::string name() const override { return "rx(" + p_->name() + ")"; }

 private:
  std::unique_ptr<RxPredictor> p_;
};

// When a triggered Tx sends: the deviation must exceed max(weber_k · ‖last sent value‖, threshold_mm).
// weber_k = 0 gives send-on-delta; threshold_mm = 0 the pure Weber rule.
struct TriggerRule {
  double weber_k = 0.0;
  double threshold_mm = 0.0;
  double threshold(const Vec3mm& last_sent_mm) const;
};

// A Tx that mirrors the Rx's predictor. Each slot: deviation = ‖x̂_b,i − mirror.peek()‖; send when it
// exceeds the rule's threshold. The mirror is advanced with the sensed value when the Tx sends (the
// Tx cannot know the channel noise nor a loss, so the Rx's copy differs by the noise: documented).
class MirrorTrigger final : public UpdatePolicy {
 public:
  MirrorTrigger(std::unique_ptr<RxPredictor> mirror, TriggerRule rule, std::string label);
  MirrorTrigger(const MirrorTrigger& o) : mirror_(o.mirror_->clone()), rule_(o.rule_), label_(o.label_), started_(o.started_) {}
  void reset() override { started_ = false; }
  int act(const UpdateObs& obs, const TxView& tx) override;
  void observe_sent(int a, const TxView& tx) override;
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<MirrorTrigger>(*this); }
  std::string name() const override { return label_; }
  double last_deviation_mm() const { return last_dev_; }

 private:
  std::unique_ptr<RxPredictor> mirror_;
  TriggerRule rule_;
  std::string label_;
  bool started_ = false;
  double last_dev_ = 0;
};

// A Tx that reads the env's mirror of whatever Rx the scheme has (env.tx_mirror, TxView::rx_skip_mm):
// it sends when the error it expects if it skips, ‖x̂_b,i − rx_skip‖, exceeds threshold_mm. Unlike
// MirrorTrigger it keeps no predictor of its own, so with the SFR at the Rx it knows what the SFR
// shows (all but the channel noise). docs/baselines.md "skip_error".
class SkipErrorTrigger final : public UpdatePolicy {
 public:
  explicit SkipErrorTrigger(double threshold_mm) : threshold_mm_(threshold_mm) {}
  int act(const UpdateObs& obs, const TxView& tx) override;
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<SkipErrorTrigger>(*this); }
  std::string name() const override { return "skip_error"; }
  bool needs_rx_mirror() const override { return true; }

 private:
  double threshold_mm_;
};

}  // namespace isc3
