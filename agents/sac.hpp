#pragma once
// Soft actor-critic for the gain agent F in Case 6 (Haarnoja et al. 2018, with learned temperature):
//   actor    FC 5-64-128-128-64-2 -> [μ, raw]; log σ = LMIN + ½ (LMAX − LMIN)(tanh(raw) + 1)
//            u = μ + σ ε, k = tanh(u); log π(k|s) = −½ ε² − log σ − ½ log 2π − log(1 − k² + 1e−6)
//   critics  Q1, Q2: FC 6-64-128-128-64-1
//   target   y = r + γ (1 − d_o) (min_m Q_m'(s', k') − α log π(k'|s')),  k' ~ π(·|s')
//   critic   mean (y − Q_m(s, k))²
//   actor    mean (α log π(k̃|s) − min_m Q_m(s, k̃)),  k̃ reparameterised
//   α        L(log α) = −mean(log α (log π + H̄)) with H̄ = −dim(k) = −1; gradient −mean(log π + H̄)
//   targets  Polyak every critic update (ρ = 0.005); evaluation plays k = tanh(μ).
#include <cmath>
#include <string>

#include "agents/replay_buffer.hpp"
#include "agents/saved_parts.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/mlp.hpp"

namespace isc3 {

// Config keys [agents] gamma, lr, polyak_rho (hr_madrl_trainer.hpp: sac_options); the rest fixed.
struct SacOptions {
  double gamma = 0.99;           // discount per slot
  double lr = 1e-3;              // Adam learning rate of actor, critics and log α
  double polyak_rho = 0.005;     // target update θ' ← ρθ + (1 − ρ)θ' after every critic step
  double target_entropy = -1.0;  // H̄ in nats (−dim k)
  double init_alpha = 0.2;       // initial temperature α
  double log_std_min = -5.0, log_std_max = 2.0;  // range of log σ of the pre-squash Gaussian
  double max_grad_norm = 10.0;   // global gradient-norm clip per network (0: none)
  std::vector<int> hidden = kAgentHidden;  // hidden layer widths of every network
};

struct SacStats {
  double critic_loss = 0, actor_loss = 0, alpha_loss = 0, alpha = 0, mean_log_pi = 0;
};

// A batch of sampled actions with what the gradients need.
struct SacSample {
  Eigen::MatrixXf k, log_pi, eps, sigma, mu;  // 1 x B each
};

class Sac {
 public:
  using Mat = Eigen::MatrixXf;
  Sac(const SacOptions& options, Rng& init_rng);

  float act_sample(const Eigen::Matrix<float, 5, 1>& s, Rng& rng);
  float act_deterministic(const Eigen::Matrix<float, 5, 1>& s) { return std::tanh(actor_.infer(s)[0]); }  // tanh(mean)
  // Squashed-Gaussian sample and log-probability from actor outputs (2 x B) and noise ε (1 x B).
  SacSample squash(const Mat& actor_out, const Mat& eps) const;
  Eigen::RowVectorXf td_target(const Batch& b, Rng& rng);
  // Temperature loss and its gradient with respect to log α for a batch of log π values.
  static double alpha_loss(double log_alpha, const Mat& log_pi, double target_entropy, double* grad_log_alpha);
  SacStats update(const Batch& b, Rng& rng);
  double alpha() const;
  double log_alpha() const { return log_alpha_.values()[0]; }

  nn::Mlp<float>& actor() { return actor_; }
  const nn::Mlp<float>& actor() const { return actor_; }
  // Every saved part (networks, targets, log α, Adam moments) by name: the one list that save and
  // load walk. log α is stored under the prefix itself (its tensor carries its own name).
  template <class Self, class Visit>
  static void visit_parts(Self& self, Visit&& visit) {
    visit("actor.", self.actor_.params());
    visit("q1.", self.q1_.params());
    visit("q2.", self.q2_.params());
    visit("q1_target.", self.q1_t_.params());
    visit("q2_target.", self.q2_t_.params());
    visit("", self.log_alpha_);
    visit("actor_adam.", self.actor_adam_);
    visit("q1_adam.", self.q1_adam_);
    visit("q2_adam.", self.q2_adam_);
    visit("alpha_adam.", self.alpha_adam_);
  }
  void save_into(nn::TensorFileWriter& out, const std::string& prefix) const { save_parts(*this, out, prefix); }
  void load_from(const nn::TensorFileReader& in, const std::string& prefix) { load_parts(*this, in, prefix); }

 private:
  SacOptions options_;
  nn::Mlp<float> actor_, q1_, q2_, q1_t_, q2_t_;
  nn::Parameters<float> log_alpha_;
  nn::Adam<float> actor_adam_, q1_adam_, q2_adam_;
  nn::Adam<float> alpha_adam_;
};

}  // namespace isc3
