#pragma once
// Trained policies as env policies (envs/policies.hpp), and their files.
//
// A policy file is an isc3 tensor file (core/nn/tensor_file.hpp) whose description starts with
//   "isc3-policy update d3qn" | "isc3-policy update ppo" | "isc3-policy gain td3" |
//   "isc3-policy gain sac"    | "isc3-policy gain ppo"
// and holds the network under "net." plus "obs_scale" (T and δ_u used to normalise observations, see
// agents/replay_buffer.hpp). An update network with the mirror feature (4 inputs) also holds
// "update_features" = [4]; without it the input is the paper's 3. A D3QN update policy trained with the
// soft send also holds "send_temperature" = [T] (agents/soft_send.hpp), a gain policy trained with a
// held decision "gain_hold" = [N] (agents/gain_hold.hpp: it acts in every N-th slot of an episode and
// holds its k in between). Evaluation is deterministic:
// D3QN argmax Q (or its soft send, drawn by error diffusion), PPO argmax logits, TD3 μ(s), SAC
// tanh(mean), PPO clip(mean, −1, 1).
#include <memory>
#include <string>

#include "agents/replay_buffer.hpp"
#include "agents/soft_send.hpp"
#include "core/config.hpp"
#include "core/nn/mlp.hpp"
#include "envs/policies.hpp"

namespace isc3 {

enum class PolicyKind { D3qnUpdate, PpoUpdate, Td3Gain, SacGain, PpoGain };
std::string policy_kind_name(PolicyKind k);  // "update d3qn", ...

// Writes a policy file atomically (the network is copied, not referenced).
// send_temperature > 0 only for a D3QN update policy, gain_hold > 1 only for a gain policy.
void save_policy(const std::string& path, PolicyKind kind, const nn::Mlp<float>& net, const ObsScale& scale,
                 const std::string& note = {}, double send_temperature = 0, int gain_hold = 1);

// The weights are immutable and shared by every clone (one copy for all the envs of a vector env);
// each clone owns its activations.
class NetUpdatePolicy final : public UpdatePolicy {
 public:
  NetUpdatePolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale, double send_temperature = 0);
  void reset() override { soft_send_.reset(); }
  // In a warm-up slot (the env sends anyway) 1, without moving the soft send's accumulator.
  int act(const UpdateObs& obs, const TxView& tx) override;
  // D3QN: Q(s, 1) − Q(s, 0); PPO: the logit difference. Its sign is the greedy decision.
  double preference(const UpdateObs& obs, const TxView& tx);
  double send_temperature() const { return soft_send_.temperature(); }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<NetUpdatePolicy>(*this); }
  std::string name() const override;
  bool needs_rx_mirror() const override { return features_ == UpdateFeatures::Mirror; }

 private:
  PolicyKind kind_;
  UpdateFeatures features_;  // from the network's input size
  std::shared_ptr<const nn::Mlp<float>> net_;
  nn::Mlp<float>::Buffers buffers_;
  ObsScale scale_;
  SoftSend soft_send_;
};

class NetGainPolicy final : public GainPolicy {
 public:
  NetGainPolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale, int gain_hold = 1);
  void reset() override { slot_ = 0; }
  // A new k in slots 0, N, 2N, ... after reset(), the held one in between (N = gain_hold).
  double act(const GainObs& obs) override;
  int gain_hold() const { return hold_; }
  std::unique_ptr<GainPolicy> clone() const override { return std::make_unique<NetGainPolicy>(*this); }
  std::string name() const override;

 private:
  PolicyKind kind_;
  std::shared_ptr<const nn::Mlp<float>> net_;
  nn::Mlp<float>::Buffers buffers_;
  ObsScale scale_;
  int hold_;
  int slot_ = 0;      // slots since reset, modulo hold_
  double held_ = 0;   // the k of the last decision
};

// Load a trained policy file. Throws isc3::Error naming the file when it is missing, damaged, of the
// wrong agent (a gain file given as update model) or of an unknown kind. The Config is accepted for
// symmetry with the other loaders (and future checks); the file carries its own normalisation.
std::unique_ptr<UpdatePolicy> load_update_policy(const std::string& path, const Config& cfg);
std::unique_ptr<GainPolicy> load_gain_policy(const std::string& path, const Config& cfg);

}  // namespace isc3
