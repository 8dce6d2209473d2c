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

class UpdatePolicy {
 public:
  virtual ~UpdatePolicy() = default;
  virtual void reset() {}
  // slot: index in the episode (warm-up slots are forced to 1 by the env regardless).
  virtual int act(const UpdateObs& obs, long slot) = 0;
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
  int act(const UpdateObs&, long) override { return 1; }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<AlwaysSend>(); }
  std::string name() const override { return "always"; }
};

// Case 2: send every S-th slot (slots 0, S, 2S, ...).
class EverySSend final : public UpdatePolicy {
 public:
  explicit EverySSend(long s) : s_(s < 1 ? 1 : s) {}
  int act(const UpdateObs&, long slot) override { return slot % s_ == 0 ? 1 : 0; }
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
