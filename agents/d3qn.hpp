#pragma once
// Dueling double DQN for the update agent T (docs/spec.md §5, paper §III.C):
//   network  FC 3-64-128-128-64 (ReLU; 4 inputs with [agents] update_features = "mirror") then a linear head 64 -> [V, A_0, A_1]
//   dueling  Q(s, a) = V(s) + A(s, a) − ½ Σ_a' A(s, a')
//   target   Y = r + γ (1 − d_o) Q'(s', argmax_a Q(s', a))        (double DQN: online picks, target rates)
//   loss     mean Huber(Y − Q(s, a)) (δ = 1) or mean (Y − Q(s, a))²  (the paper's loss line drops the square)
//   targets  θ' ← ρ θ + (1 − ρ) θ', ρ = 0.005, applied on the delayed schedule of Algorithm 3.
#include <string>

#include "agents/replay_buffer.hpp"
#include "agents/saved_parts.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/mlp.hpp"

namespace isc3 {

// Config keys [agents] gamma, lr, polyak_rho (hr_madrl_trainer.hpp: d3qn_options); the target
// schedule is the trainer's ([agents] d3qn_target_every).
struct D3qnOptions {
  double gamma = 0.99;         // discount per slot
  double lr = 1e-3;            // Adam learning rate
  double polyak_rho = 0.005;   // target update θ' ← ρθ + (1 − ρ)θ'
  bool huber = true;           // TD loss: Huber (true) or squared TD error (false)
  double huber_delta = 1.0;    // Huber δ, in scaled-reward units
  double max_grad_norm = 10.0; // global gradient-norm clip (0: none)
  std::vector<int> hidden = kAgentHidden;  // hidden layer widths of every network
  int obs_dim = kUpdateObsDim;             // input features (update_feature_dim: 3 paper, 4 mirror)
};

class D3qn {
 public:
  using Mat = Eigen::MatrixXf;
  D3qn(const D3qnOptions& options, Rng& init_rng);

  // [V, A0, A1] rows (3 x B) -> Q (2 x B) with the mean-advantage baseline.
  static Mat dueling_combine(const Mat& head);
  // dL/dQ (2 x B) -> dL/d[V, A0, A1] (3 x B): dV = Σ_a dQ_a, dA_j = dQ_j − ½ Σ_a dQ_a.
  static Mat dueling_backward(const Mat& dq);

  Mat q_values(const Mat& s);          // online network, 2 x B
  Mat target_q_values(const Mat& s);   // target network, 2 x B
  int greedy(const UpdateObsF& s) { return q_gap(s) > 0 ? 1 : 0; }
  // Q(s, 1) − Q(s, 0) of the online network (= A_1 − A_0: V and the baseline cancel).
  double q_gap(const UpdateObsF& s);
  // Double-DQN target Y (1 x B) for a batch.
  Eigen::RowVectorXf td_target(const Batch& b);
  // One gradient step on the TD loss; returns the loss.
  double update(const Batch& b);
  void update_target() { nn::polyak_update(target_.params(), online_.params(), options_.polyak_rho); }

  nn::Mlp<float>& online() { return online_; }
  const nn::Mlp<float>& online() const { return online_; }
  nn::Mlp<float>& target() { return target_; }
  const D3qnOptions& options() const { return options_; }

  // Every saved part (networks, Adam moments) by name: the one list that save and load both walk.
  template <class Self, class Visit>
  static void visit_parts(Self& self, Visit&& visit) {
    visit("online.", self.online_.params());
    visit("target.", self.target_.params());
    visit("adam.", self.adam_);
  }
  void save_into(nn::TensorFileWriter& out, const std::string& prefix) const { save_parts(*this, out, prefix); }
  void load_from(const nn::TensorFileReader& in, const std::string& prefix) { load_parts(*this, in, prefix); }

 private:
  D3qnOptions options_;
  nn::Mlp<float> online_, target_;
  nn::Adam<float> adam_;
};

}  // namespace isc3
