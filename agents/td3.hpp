#pragma once
// TD3 for the gain agent F (docs/spec.md §5, paper §III.C, Fujimoto et al. 2018):
//   actor    μ: FC 5-64-128-128-64-1, tanh output (k ∈ [−1, 1])
//   critics  Q1, Q2: FC 6-64-128-128-64-1 on [s; k]
//   target   k̂' = clip(μ'(s') + clip(N(0, σ_π²), −c, c), −1, 1),  σ_π² = 0.2, c = 0.1
//            y = r + γ (1 − d_o) min(Q1'(s', k̂'), Q2'(s', k̂'))
//   critic   mean (y − Q_m(s, k))², m = 1, 2
//   actor    −mean Q1(s, μ(s)), every τ_d = 3 critic updates, together with the targets:
//            θ' ← ρ θ + (1 − ρ) θ', ρ = 0.005
//   prior    (option, docs/rl.md "The learned gain") with weight w > 0 the actor loss is
//            −mean Q1(s, μ(s)) / mean|Q1| + w mean (μ(s) − k₀)², mean|Q1| over the batch and held
//            constant: the actor leaves the prior action k₀ (a constant, or one per state) only
//            where the critic's slope is larger than w times the distance, on the values' own scale.
#include <functional>
#include <string>

#include "agents/replay_buffer.hpp"
#include "agents/saved_parts.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/mlp.hpp"

namespace isc3 {

// Config keys [agents] gamma, lr, polyak_rho, td3_* (hr_madrl_trainer.hpp: td3_options).
struct Td3Options {
  double gamma = 0.99;            // discount per slot
  double lr = 1e-3;               // Adam learning rate of actor and critics
  double polyak_rho = 0.005;      // target update θ' ← ρθ + (1 − ρ)θ'
  double policy_noise_var = 0.2;  // σ_π², variance of the target smoothing noise (k units²)
  double noise_clip = 0.1;        // ĉ, the smoothing noise is clipped to [−ĉ, ĉ] (k units)
  int policy_delay = 3;           // τ_d, critic updates per actor and target update
  double max_grad_norm = 10.0;    // global gradient-norm clip per network (0: none)
  double prior_weight = 0.0;      // w of the prior term (0: the paper's actor loss)
  double prior_action = 0.0;      // k₀ in [−1, 1], the action the prior pulls toward
  // When set, k₀ per state instead (the gain schedule's action for the state's σ², hr_madrl_trainer).
  std::function<float(const Eigen::Ref<const Eigen::VectorXf>& s)> prior_of_state = {};
  std::vector<int> hidden = kAgentHidden;  // hidden layer widths of every network
};

struct Td3Stats {
  double critic_loss = 0;
  double actor_loss = 0;  // only when the actor was updated
  bool actor_updated = false;
};

class Td3 {
 public:
  using Mat = Eigen::MatrixXf;
  Td3(const Td3Options& options, Rng& init_rng);

  // Paper Algorithm 3, lines 22-24: the actor and all targets update when j mod τ_d = 0, where
  // j = 1..N_u counts the updates after an episode.
  static bool delayed_update_due(int j, int policy_delay) { return policy_delay > 0 && j % policy_delay == 0; }

  float act(const Eigen::Matrix<float, 5, 1>& s);  // deterministic μ(s)
  // The clipped, smoothed target action k̂' (1 x B) and the TD target y (1 x B).
  Mat smoothed_target_action(const Mat& s_next, Rng& noise_rng);
  Eigen::RowVectorXf td_target(const Batch& b, const Mat& k_next);
  // One critic step; when j mod τ_d = 0 also the actor step and the Polyak updates of every target.
  Td3Stats update(const Batch& b, int j, Rng& noise_rng);
  void update_targets();

  nn::Mlp<float>& actor() { return actor_; }
  const nn::Mlp<float>& actor() const { return actor_; }
  nn::Mlp<float>& critic1() { return q1_; }
  nn::Mlp<float>& critic2() { return q2_; }
  nn::Mlp<float>& target_actor() { return actor_t_; }
  nn::Mlp<float>& target_critic1() { return q1_t_; }
  nn::Mlp<float>& target_critic2() { return q2_t_; }
  const Td3Options& options() const { return options_; }

  // Every saved part (networks, targets, Adam moments) by name: the one list that save and load walk.
  template <class Self, class Visit>
  static void visit_parts(Self& self, Visit&& visit) {
    visit("actor.", self.actor_.params());
    visit("q1.", self.q1_.params());
    visit("q2.", self.q2_.params());
    visit("actor_target.", self.actor_t_.params());
    visit("q1_target.", self.q1_t_.params());
    visit("q2_target.", self.q2_t_.params());
    visit("actor_adam.", self.actor_adam_);
    visit("q1_adam.", self.q1_adam_);
    visit("q2_adam.", self.q2_adam_);
  }
  void save_into(nn::TensorFileWriter& out, const std::string& prefix) const { save_parts(*this, out, prefix); }
  void load_from(const nn::TensorFileReader& in, const std::string& prefix) { load_parts(*this, in, prefix); }

 private:
  double actor_step(const Batch& b);
  Td3Options options_;
  nn::Mlp<float> actor_, q1_, q2_, actor_t_, q1_t_, q2_t_;
  nn::Adam<float> actor_adam_, q1_adam_, q2_adam_;
};

// [s; k] for a critic: (5 + 1) x B.
Eigen::MatrixXf critic_input(const Eigen::MatrixXf& s, const Eigen::MatrixXf& k);

}  // namespace isc3
