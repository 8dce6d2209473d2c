#include "agents/policy_models.hpp"

#include <optional>
#include <algorithm>
#include <cmath>

#include "agents/d3qn.hpp"
#include "agents/gain_hold.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

namespace {
constexpr const char* kPrefix = "isc3-policy ";

std::vector<int> sizes_for(PolicyKind k, int update_dim = kUpdateObsDim) {
  switch (k) {
    case PolicyKind::D3qnUpdate: return {update_dim, 64, 128, 128, 64, 3};
    case PolicyKind::PpoUpdate: return {kUpdateObsDim, 64, 128, 128, 64, 2};
    case PolicyKind::Td3Gain: return {5, 64, 128, 128, 64, 1};
    case PolicyKind::SacGain: return {5, 64, 128, 128, 64, 2};
    case PolicyKind::PpoGain: return {5, 64, 128, 128, 64, 1};
  }
  return {};
}
nn::Activation output_for(PolicyKind k) { return k == PolicyKind::Td3Gain ? nn::Activation::Tanh : nn::Activation::Identity; }
bool is_update(PolicyKind k) { return k == PolicyKind::D3qnUpdate || k == PolicyKind::PpoUpdate; }

struct Loaded {
  PolicyKind kind;
  nn::Mlp<float> net;
  ObsScale scale;
  double send_temperature = 0;
  int gain_hold = 1;
};

Loaded load_any(const std::string& path) {
  nn::TensorFileReader in(path);
  const std::string& d = in.description();
  if (d.rfind(kPrefix, 0) != 0)
    throw Error(path + ": not an isc3 policy file (description \"" + d.substr(0, 80) +
                "\"; expected it to start with \"isc3-policy \")");
  const std::string rest = d.substr(std::string(kPrefix).size());
  std::optional<PolicyKind> kind;
  for (PolicyKind k : {PolicyKind::D3qnUpdate, PolicyKind::PpoUpdate, PolicyKind::Td3Gain, PolicyKind::SacGain,
                       PolicyKind::PpoGain})
    if (rest.rfind(policy_kind_name(k), 0) == 0) kind = k;
  if (!kind) throw Error(path + ": unknown policy kind in \"" + d.substr(0, 80) + "\"");
  int update_dim = kUpdateObsDim;
  if (*kind == PolicyKind::D3qnUpdate && in.has("update_features")) {
    double dim = 0;
    in.read("update_features", 1, 1, &dim);
    if (dim != double(kMaxUpdateFeatures))
      throw Error(path + ": update_features must be " + std::to_string(kMaxUpdateFeatures) + " (the mirror feature), got " +
                  std::to_string(dim));
    update_dim = kMaxUpdateFeatures;
  }
  Rng init(0);
  nn::Mlp<float> net(sizes_for(*kind, update_dim), nn::Activation::Relu, output_for(*kind), init);
  net.params().load_from(in, "net.");
  double sc[2];
  in.read("obs_scale", 2, 1, sc);
  if (!(sc[0] > 0) || !(sc[1] > 0)) throw Error(path + ": obs_scale must be positive");
  double temperature = 0;
  if (in.has("send_temperature")) {
    if (*kind != PolicyKind::D3qnUpdate)
      throw Error(path + ": send_temperature is for a D3QN update policy, not " + policy_kind_name(*kind));
    in.read("send_temperature", 1, 1, &temperature);
    if (!(temperature > 0) || !std::isfinite(temperature))
      throw Error(path + ": send_temperature must be a finite number > 0, got " + std::to_string(temperature));
  }
  double hold = 1;
  if (in.has("gain_hold")) {
    if (is_update(*kind)) throw Error(path + ": gain_hold is for a gain policy, not " + policy_kind_name(*kind));
    in.read("gain_hold", 1, 1, &hold);
    check_gain_hold(hold, path);
  }
  return {*kind, std::move(net), ObsScale{sc[0], sc[1]}, temperature, int(hold)};
}
}  // namespace

std::string policy_kind_name(PolicyKind k) {
  switch (k) {
    case PolicyKind::D3qnUpdate: return "update d3qn";
    case PolicyKind::PpoUpdate: return "update ppo";
    case PolicyKind::Td3Gain: return "gain td3";
    case PolicyKind::SacGain: return "gain sac";
    case PolicyKind::PpoGain: return "gain ppo";
  }
  return "?";
}

void save_policy(const std::string& path, PolicyKind kind, const nn::Mlp<float>& net, const ObsScale& scale,
                 const std::string& note, double send_temperature, int gain_hold) {
  if (send_temperature != 0 && (kind != PolicyKind::D3qnUpdate || !(send_temperature > 0) || !std::isfinite(send_temperature)))
    throw Error("save_policy: send_temperature " + std::to_string(send_temperature) +
                " needs a D3QN update policy and a finite value > 0");
  if (gain_hold != 1 && is_update(kind))
    throw Error("save_policy: gain_hold " + std::to_string(gain_hold) + " needs a gain policy, not " + policy_kind_name(kind));
  check_gain_hold(gain_hold, "save_policy");
  const int in = net.sizes().empty() ? 0 : net.sizes().front();
  const int update_dim = kind == PolicyKind::D3qnUpdate && in == kMaxUpdateFeatures ? in : kUpdateObsDim;
  if (net.sizes() != sizes_for(kind, update_dim))
    throw Error("save_policy: network " + net.description() + " does not fit " + policy_kind_name(kind));
  nn::TensorFileWriter out(kPrefix + policy_kind_name(kind) + "; " + net.description() + (note.empty() ? "" : "; " + note));
  net.params().save_into(out, "net.");
  const double sc[2] = {scale.tau_slots, scale.dx_mm};
  out.add("obs_scale", sc, 2, 1);
  if (update_dim != kUpdateObsDim) {
    const double dim = update_dim;
    out.add("update_features", &dim, 1, 1);
  }
  if (send_temperature > 0) out.add("send_temperature", &send_temperature, 1, 1);
  if (gain_hold > 1) {
    const double hold = gain_hold;
    out.add("gain_hold", &hold, 1, 1);
  }
  out.write(path);
}

NetUpdatePolicy::NetUpdatePolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale,
                                 double send_temperature)
    : kind_(kind),
      features_(update_features_of_dim(net ? net->sizes().front() : 0, "update policy")),
      net_(std::move(net)),
      buffers_(net_->make_buffers()),
      scale_(scale),
      soft_send_(send_temperature) {
  if (send_temperature > 0 && kind != PolicyKind::D3qnUpdate)
    throw Error("update policy: the soft send (send_temperature) is for a D3QN policy, not " + policy_kind_name(kind));
}

double NetUpdatePolicy::preference(const UpdateObs& obs, const TxView& tx) {
  const auto& h = net_->infer(normalise_update_obs(obs, tx, scale_, features_), buffers_);
  // D3QN head is [V, A0, A1]: Q(s, 1) − Q(s, 0) = A1 − A0. PPO head is [logit0, logit1].
  return kind_ == PolicyKind::D3qnUpdate ? double(h[2]) - double(h[1]) : double(h[1]) - double(h[0]);
}

int NetUpdatePolicy::act(const UpdateObs& obs, const TxView& tx) {
  if (tx.warmup) return 1;
  return soft_send_.decide(preference(obs, tx));
}

std::string NetUpdatePolicy::name() const { return kind_ == PolicyKind::D3qnUpdate ? "d3qn" : "ppo"; }

NetGainPolicy::NetGainPolicy(PolicyKind kind, std::shared_ptr<const nn::Mlp<float>> net, ObsScale scale, int gain_hold)
    : kind_(kind), net_(std::move(net)), buffers_(net_->make_buffers()), scale_(scale), hold_(gain_hold) {
  check_gain_hold(gain_hold, "gain policy");
}

double NetGainPolicy::act(const GainObs& obs) {
  const bool due = slot_ == 0;
  slot_ = (slot_ + 1) % hold_;
  if (!due) return held_;
  const auto& y = net_->infer(normalise_gain_obs(obs, scale_), buffers_);
  switch (kind_) {
    case PolicyKind::Td3Gain: held_ = double(y[0]); break;
    case PolicyKind::SacGain: held_ = std::tanh(double(y[0])); break;
    default: held_ = std::clamp(double(y[0]), -1.0, 1.0);
  }
  return held_;
}

std::string NetGainPolicy::name() const {
  return kind_ == PolicyKind::Td3Gain ? "td3" : kind_ == PolicyKind::SacGain ? "sac" : "ppo";
}

std::unique_ptr<UpdatePolicy> load_update_policy(const std::string& path, const Config&) {
  Loaded l = load_any(path);
  if (!is_update(l.kind))
    throw Error(path + ": holds a " + policy_kind_name(l.kind) + " policy, not an update policy (env.update_model)");
  return std::make_unique<NetUpdatePolicy>(l.kind, std::make_shared<const nn::Mlp<float>>(std::move(l.net)), l.scale,
                                           l.send_temperature);
}

std::unique_ptr<GainPolicy> load_gain_policy(const std::string& path, const Config&) {
  Loaded l = load_any(path);
  if (is_update(l.kind))
    throw Error(path + ": holds a " + policy_kind_name(l.kind) + " policy, not a gain policy (env.gain_model)");
  return std::make_unique<NetGainPolicy>(l.kind, std::make_shared<const nn::Mlp<float>>(std::move(l.net)), l.scale,
                                         l.gain_hold);
}

}  // namespace isc3
