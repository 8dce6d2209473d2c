#pragma once
// The semantic modules the environment hosts (paper §II.C): the SFE at the Tx computes m_i, the
// SFR at the Rx predicts the next velocity when nothing arrives. agents/ implements the learned
// ones (MINE, LSTM encoder-decoder); the env does not depend on agents. Velocities are Panda-space
// mm per slot. Each env instance owns its modules (clone() for vector envs).
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

namespace isc3 {

class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  // m_i = I(V̂_i, V_t): the statistic on (current velocity, velocity at the last transmitted slot).
  virtual double statistic(const Eigen::Vector3d& v_now_mm, const Eigen::Vector3d& v_sent_mm) = 0;
  virtual std::unique_ptr<FeatureExtractor> clone() const = 0;
  virtual std::string name() const = 0;
};

class Reconstructor {
 public:
  virtual ~Reconstructor() = default;
  virtual void reset() = 0;
  // The reconstructed velocity x̃_i - x̃_{i-1} of the slot just finished.
  virtual void push(const Eigen::Vector3d& v_mm) = 0;
  // y_1: the predicted velocity of the next slot from what was pushed so far.
  virtual Eigen::Vector3d predict() = 0;
  virtual std::unique_ptr<Reconstructor> clone() const = 0;
  virtual std::string name() const = 0;
};

// Fallback SFE: m = -||V̂_i - V_t|| / scale (a larger change, a lower statistic), scale in mm/slot.
class DistanceExtractor final : public FeatureExtractor {
 public:
  explicit DistanceExtractor(double scale_mm = 5.0) : scale_(scale_mm) {}
  double statistic(const Eigen::Vector3d& v, const Eigen::Vector3d& vt) override { return -(v - vt).norm() / scale_; }
  std::unique_ptr<FeatureExtractor> clone() const override { return std::make_unique<DistanceExtractor>(*this); }
  std::string name() const override { return "distance"; }

 private:
  double scale_;
};

// Fallback SFR: hold the last value (y_1 = 0).
class HoldReconstructor final : public Reconstructor {
 public:
  void reset() override {}
  void push(const Eigen::Vector3d&) override {}
  Eigen::Vector3d predict() override { return Eigen::Vector3d::Zero(); }
  std::unique_ptr<Reconstructor> clone() const override { return std::make_unique<HoldReconstructor>(); }
  std::string name() const override { return "hold"; }
};

// The receiver side of a slot: turns what arrived (or nothing) into the reconstruction x̃_i.
// The paper's selector (SelectorReceiver) uses a Reconstructor; baselines (a Kalman filter at the
// Rx, ...) implement Receiver directly.
class Receiver {
 public:
  virtual ~Receiver() = default;
  // New episode; x0_mm is the reconstruction before any packet (the hand's start).
  virtual void reset(const Eigen::Vector3d& x0_mm) = 0;
  // One slot: received_mm is the packet that arrived in this slot, if any; returns x̃_i (mm).
  virtual Eigen::Vector3d step(const std::optional<Eigen::Vector3d>& received_mm, double sigma2_mm2) = 0;
  // The current velocity estimate (mm per slot), for the feed-forward controller variant.
  // velocity_mm and peek may compute and cache what they return (SelectorReceiver): like step, they are
  // for one thread at a time on one receiver (each env owns its receivers).
  virtual Eigen::Vector3d velocity_mm() const = 0;
  // The x̃ that step(nullopt, ·) would return next, without advancing (the Tx's mirror reads it).
  virtual Eigen::Vector3d peek() const = 0;
  virtual std::unique_ptr<Receiver> clone() const = 0;
  virtual std::string name() const = 0;
};

// Paper eq. (decoder): x̃_i = x_r if a packet arrived, else x̃_{i-1} + y_1 from the reconstructor,
// which sees every reconstructed velocity x̃_i - x̃_{i-1}. y_1 is asked for only where it is used (a
// slot without a packet, velocity_mm, peek): a reconstructor may compute it then (the streaming SFR's
// decoder step), with the same result as right after the push.
class SelectorReceiver final : public Receiver {
 public:
  explicit SelectorReceiver(std::unique_ptr<Reconstructor> r) : r_(std::move(r)) {}
  void reset(const Eigen::Vector3d& x0) override {
    r_->reset();
    x_ = x0;
  }
  Eigen::Vector3d step(const std::optional<Eigen::Vector3d>& rx, double) override {
    const Eigen::Vector3d prev = x_;
    x_ = rx ? *rx : Eigen::Vector3d(x_ + r_->predict());
    r_->push(x_ - prev);
    return x_;
  }
  // The reconstructor's prediction after the last push, which step(nullopt) adds next.
  Eigen::Vector3d velocity_mm() const override { return r_->predict(); }
  Eigen::Vector3d peek() const override { return x_ + r_->predict(); }
  std::unique_ptr<Receiver> clone() const override {
    auto c = std::make_unique<SelectorReceiver>(r_->clone());
    c->x_ = x_;
    return c;
  }
  std::string name() const override { return "selector(" + r_->name() + ")"; }
  Reconstructor& reconstructor() { return *r_; }

 private:
  std::unique_ptr<Reconstructor> r_;  // its predict() caches: velocity_mm and peek are const to callers
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
};

}  // namespace isc3
