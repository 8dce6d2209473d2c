#pragma once
// Policies that can play either agent inside the environment (so a caller can train one agent
// against another). Built-ins here; trained ones (D3QN, TD3, ...) come from agents/.
#include <memory>
#include <string>

#include <Eigen/Core>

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

class FixedGain final : public GainPolicy {
 public:
  FixedGain(double gain_per_s, double k_max) : k_((k_max > 0) ? 2.0 * gain_per_s / k_max - 1.0 : 0.0) {}
  double act(const GainObs&) override { return k_; }
  std::unique_ptr<GainPolicy> clone() const override { return std::make_unique<FixedGain>(*this); }
  std::string name() const override { return "fixed"; }

 private:
  double k_;
};

}  // namespace isc3
