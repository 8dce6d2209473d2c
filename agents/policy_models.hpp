#pragma once
// Trained policies as env policies (envs/policies.hpp), and their files.
//
// A policy file is an isc3 tensor file (core/nn/tensor_file.hpp) whose description starts with
//   "isc3-policy update d3qn" | "isc3-policy update ppo" | "isc3-policy gain td3" |
//   "isc3-policy gain sac"    | "isc3-policy gain ppo"
// and holds the network under "net." plus "obs_scale" (T and δ_u used to normalise observations, see
// agents/replay_buffer.hpp). An update network with the mirror feature (4 inputs) also holds
// "update_features" = [4]; without it the input is the paper's 3. Evaluation is deterministic: D3QN argmax Q, PPO argmax logits, TD3 μ(s),
// SAC tanh(mean), PPO clip(mean, −1, 1).
#include <memory>
#include <string>

#include "agents/replay_buffer.hpp"
#include "core/config.hpp"
#include "core/nn/mlp.hpp"
#include "envs/policies.hpp"

namespace isc3 {

enum class PolicyKind { D3qnUpdate, PpoUpdate, Td3Gain, SacGain, PpoGain };
std::string policy_kind_name(PolicyKind k);  // "update d3qn", ...

// Writes a policy file atomically (the network is copied, not referenced).
void save_policy(const std::string& path, PolicyKind kind, const nn::Mlp<float>& net, const ObsScale& scale,
                 const std::string& note = {});

// The weights are immutable and shared by every clone (one copy for all the envs of a vector env);
// each clone owns its activations.
class NetUpdatePolicy final : public UpdatePolicy {
 public:
  NetUpdatePolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale);
  int act(const UpdateObs& obs, const TxView& tx) override;
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<NetUpdatePolicy>(*this); }
  std::string name() const override;
  bool needs_rx_mirror() const override { return features_ == UpdateFeatures::Mirror; }

 private:
  PolicyKind kind_;
  UpdateFeatures features_;  // from the network's input size
  std::shared_ptr<const nn::Mlp<float>> net_;
  nn::Mlp<float>::Buffers buffers_;
  ObsScale scale_;
};

class NetGainPolicy final : public GainPolicy {
 public:
  NetGainPolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale);
  double act(const GainObs& obs) override;
  std::unique_ptr<GainPolicy> clone() const override { return std::make_unique<NetGainPolicy>(*this); }
  std::string name() const override;

 private:
  PolicyKind kind_;
  std::shared_ptr<const nn::Mlp<float>> net_;
  nn::Mlp<float>::Buffers buffers_;
  ObsScale scale_;
};

// Load a trained policy file. Throws isc3::Error naming the file when it is missing, damaged, of the
// wrong agent (a gain file given as update model) or of an unknown kind. The Config is accepted for
// symmetry with the other loaders (and future checks); the file carries its own normalisation.
std::unique_ptr<UpdatePolicy> load_update_policy(const std::string& path, const Config& cfg);
std::unique_ptr<GainPolicy> load_gain_policy(const std::string& path, const Config& cfg);

}  // namespace isc3
