#pragma once
// PPO for both agents in Case 7 (Schulman et al. 2017), on-policy: one episode is one rollout.
//   update agent  categorical head: logits FC 3-64-128-128-64-2, value FC 3-64-128-128-64-1
//   gain agent    Gaussian head: mean FC 5-64-128-128-64-1 (identity), a state-independent log σ,
//                 value FC 5-64-128-128-64-1; the env applies clip(k, −1, 1), log π is of the raw k
//   GAE           δ_t = r_t + γ (1 − d_t) V(s_{t+1}) − V(s_t),  Â_t = δ_t + γ λ (1 − d_t) Â_{t+1}
//   policy loss   −mean min(ρ Â, clip(ρ, 1 − ε, 1 + ε) Â) − c_H · entropy,  ρ = π(a|s) / π_old(a|s)
//   value loss    ½ mean (V(s) − (Â + V_old))²
// Each agent learns from its own reward (r_i for T, −v_i for F), as in the paper's hybrid reward.
#include <string>
#include <vector>

#include "agents/replay_buffer.hpp"
#include "agents/saved_parts.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/mlp.hpp"

namespace isc3 {

// Config keys [agents] gamma and ppo_* (hr_madrl_trainer.hpp: ppo_options).
struct PpoOptions {
  double gamma = 0.99;         // discount per slot
  double gae_lambda = 0.95;    // GAE λ (0: one-step TD advantages, 1: Monte Carlo)
  double clip = 0.2;           // ε of the clipped ratio ρ ∈ [1 − ε, 1 + ε]
  double lr = 3e-4;            // Adam learning rate of all four networks and log σ
  int epochs = 4;              // passes over each episode's rollout
  int minibatch = 300;         // slots per gradient step; a pass takes floor(n / minibatch) of them
  double entropy_coef = 0.0;   // c_H, weight of the entropy bonus in the policy loss
  double max_grad_norm = 0.5;  // global gradient-norm clip per network (0: none)
  double init_log_std = -0.5;  // initial log σ of the gain agent's Gaussian, σ in k units (k ∈ [−1, 1])
  std::vector<int> hidden = kAgentHidden;  // hidden layer widths of every network
};

// One episode of both agents' experience (index t = slot).
struct PpoRollout {
  std::vector<Eigen::Vector3f> su;
  std::vector<int> a;
  std::vector<float> logp_a, value_u, r_update;
  std::vector<Eigen::Matrix<float, 5, 1>> sg;
  std::vector<float> k, logp_k, value_g, r_gain;
  std::vector<float> done;            // d_t: terminal after slot t
  float last_value_u = 0, last_value_g = 0;  // V(s_T) when the rollout was cut (time limit), else 0
  void clear();
  size_t size() const { return a.size(); }
};

struct PpoStats {
  double update_policy_loss = 0, update_value_loss = 0, gain_policy_loss = 0, gain_value_loss = 0;
  double approx_kl_update = 0, approx_kl_gain = 0, gain_log_std = 0;
  int gradient_steps = 0;
};

class Ppo {
 public:
  using Mat = Eigen::MatrixXf;
  Ppo(const PpoOptions& options, Rng& init_rng);

  // Generalised advantage estimation over one sequence; returns advantages, and returns = Â + V.
  static void gae(const std::vector<float>& rewards, const std::vector<float>& values, const std::vector<float>& done,
                  float last_value, double gamma, double lambda, std::vector<float>& advantages,
                  std::vector<float>& returns);
  // −mean min(ρ Â, clip(ρ) Â) and dL/dρ per element.
  static double clipped_surrogate(const Mat& ratio, const Mat& adv, double clip, Mat* dloss_dratio);

  int act_update(const Eigen::Vector3f& s, Rng& rng, float* logp, float* value);
  float act_gain(const Eigen::Matrix<float, 5, 1>& s, Rng& rng, float* logp, float* value);
  // The deterministic policies (argmax of the logits, the Gaussian's mean) and the value heads.
  int greedy_update(const Eigen::Vector3f& s) {
    const auto& l = pi_u_.infer(s);
    return l[1] > l[0] ? 1 : 0;
  }
  float mean_gain(const Eigen::Matrix<float, 5, 1>& s) { return mu_g_.infer(s)[0]; }
  float value_update(const Eigen::Vector3f& s) { return value_u_.infer(s)[0]; }
  float value_gain(const Eigen::Matrix<float, 5, 1>& s) { return value_g_.infer(s)[0]; }
  double log_std() const { return log_std_.values()[0]; }

  PpoStats update(const PpoRollout& r, Rng& rng);

  const nn::Mlp<float>& update_logits() const { return pi_u_; }
  const nn::Mlp<float>& gain_mean() const { return mu_g_; }
  // Every saved part (networks, log σ, Adam moments) by name: the one list that save and load walk.
  // log σ is stored under the prefix itself (its tensor carries its own name).
  template <class Self, class Visit>
  static void visit_parts(Self& self, Visit&& visit) {
    visit("update_logits.", self.pi_u_.params());
    visit("update_value.", self.value_u_.params());
    visit("gain_mean.", self.mu_g_.params());
    visit("gain_value.", self.value_g_.params());
    visit("", self.log_std_);
    visit("update_logits_adam.", self.pi_u_adam_);
    visit("update_value_adam.", self.value_u_adam_);
    visit("gain_mean_adam.", self.mu_g_adam_);
    visit("gain_value_adam.", self.value_g_adam_);
    visit("gain_log_std_adam.", self.log_std_adam_);
  }
  void save_into(nn::TensorFileWriter& out, const std::string& prefix) const { save_parts(*this, out, prefix); }
  void load_from(const nn::TensorFileReader& in, const std::string& prefix) { load_parts(*this, in, prefix); }

 private:
  PpoOptions options_;
  nn::Mlp<float> pi_u_, value_u_, mu_g_, value_g_;
  nn::Parameters<float> log_std_;
  nn::Adam<float> pi_u_adam_, value_u_adam_, mu_g_adam_, value_g_adam_, log_std_adam_;
};

}  // namespace isc3
