#pragma once
// SFE: the Mutual Information Neural Estimator (MINE, Belghazi et al. 2018) of paper §III.A, docs/spec.md §5.
//
// A statistics network T_θ(x, z) (FC 2d-64-128-128-64-1, ReLU; d = 3 velocities, so 6 inputs) is
// trained to maximise the Donsker-Varadhan bound
//     I(X; Z) ≥ V(θ) = E_P(x,z)[T] − log E_P(x)P(z)[e^T]
// with samples of the joint (pairs as they occur) and of the product of marginals (the same batch with
// the z column shuffled). The gradient of the log term, E[∇T e^T] / E[e^T], is biased on a batch; the
// bias correction (paper Algorithm 1) divides by a moving average ē₀ of the batch mean ē of e^T:
//     ē₀ ← (1 − w) ē₀ + w ē,   ∇θ ← mean_joint ∇T − mean_marg (e^T ∇T) / ē₀
// w = [sfe] ema_gamma (the weight of the new batch: the paper's γ is 1 − w). ē₀ starts at 1.
//
// Online (MineExtractor), the pointwise statistic is m_i = T(V̂_i/s, V_t/s) − log Z, with
// log Z = log E_marg[e^T] measured on the training data after training, so that the mean of m_i over
// joint pairs is the DV estimate of I and m_i ≈ log p(V̂_i, V_t) / (p(V̂_i) p(V_t)) pointwise: high when
// the last transmitted velocity still predicts the current one, falling as the two decorrelate.
// s = [sfe] velocity_scale_mm (mm per slot).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agents/semantic_models.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/mlp.hpp"

namespace isc3 {

using MatXf = nn::MatX<float>;

// The statistics network and its training state (Algorithm 1).
class Mine {
 public:
  // dim: size of x and of z (3 for velocities); the network is 2·dim-64-128-128-64-1.
  Mine(int dim, Rng& init_rng, nn::AdamOptions adam = {}, double ema_weight = 0.01);

  // One update on a joint batch: x and z are (dim x B) with column j a pair drawn together; the
  // marginal batch pairs x with z's columns permuted by `rng`. Returns the DV bound on this batch.
  double train_step(const MatXf& x, const MatXf& z, Rng& rng);
  // The DV bound of the current network on (x, z) (no update): mean T over the pairs minus log of the
  // mean e^T over `shuffles` random re-pairings.
  double dv_bound(const MatXf& x, const MatXf& z, Rng& rng, int shuffles = 4);
  // log E_marg[e^T] on (x, z) re-paired `shuffles` times (the normaliser log Z of the statistic).
  double log_mean_exp_marginal(const MatXf& x, const MatXf& z, Rng& rng, int shuffles = 4);
  // T(x, z) for a batch: (1 x B).
  MatXf statistic(const MatXf& x, const MatXf& z);

  int dim() const { return dim_; }
  nn::Mlp<float>& net() { return net_; }
  const nn::Mlp<float>& net() const { return net_; }
  nn::Adam<float>& adam() { return adam_; }
  double ema() const { return ema_; }
  void set_ema(double e) { ema_ = e; }
  double ema_weight() const { return ema_weight_; }

 private:
  int dim_;
  nn::Mlp<float> net_;
  nn::Adam<float> adam_;
  double ema_weight_;
  double ema_ = 1.0;  // ē₀
  MatXf xz_, dy_;
  std::vector<Eigen::Index> perm_;
};

// Pairs (V̂_i, V̂_{i−τ}) from operator velocities: the current velocity and the one at a last
// transmission τ slots earlier, τ log-uniform in [1, max_lag] (integer), i uniform where it fits.
class VelocityPairSampler {
 public:
  VelocityPairSampler(const std::vector<std::vector<Eigen::Vector3d>>& velocities_mm, double scale_mm,
                      int max_lag_slots);
  // Fills x, z (3 x B), scaled by 1/scale. lag_slots > 0 fixes τ; 0 draws it.
  void sample(int batch, Rng& rng, MatXf& x, MatXf& z, int lag_slots = 0) const;
  int max_lag() const { return max_lag_; }

 private:
  const std::vector<std::vector<Eigen::Vector3d>>* v_;
  double scale_;
  int max_lag_;
  std::vector<double> cum_len_;  // sampling a trajectory by its length
};

// The online SFE: m_i = T(V̂_i/s, V_t/s) − log Z (see above). Allocation-free per call. The weights are
// immutable and shared by every clone; each clone owns its activations.
class MineExtractor final : public FeatureExtractor {
 public:
  MineExtractor(nn::Mlp<float> net, double velocity_scale_mm, double log_norm);
  double statistic(const Eigen::Vector3d& v_now_mm, const Eigen::Vector3d& v_sent_mm) override;
  std::unique_ptr<FeatureExtractor> clone() const override { return std::make_unique<MineExtractor>(*this); }
  std::string name() const override { return "mine"; }
  double velocity_scale_mm() const { return scale_; }
  double log_norm() const { return log_norm_; }

 private:
  std::shared_ptr<const nn::Mlp<float>> net_;
  nn::Mlp<float>::Buffers buffers_;
  double scale_, log_norm_;
  nn::VecX<float> in_;
};

// SFE model file: network "net.*", meta tensor [dim, velocity_scale_mm, log_norm, max_lag_slots].
struct SfeModel {
  int dim = 3;
  double velocity_scale_mm = 1.0;
  double log_norm = 0.0;
  int max_lag_slots = 120;
};
void save_sfe_model(const std::string& path, const Mine& mine, const SfeModel& meta);
// Throws isc3::Error naming the file when it is not an SFE model or its shapes differ.
std::unique_ptr<MineExtractor> load_mine_extractor(const std::string& path);

// ---- Training (`isc3 train sfe`) ----
struct SfeTrainOptions {
  std::string data_dir;       // dataset with train/ and test/ (core/dataset.hpp)
  std::string model_path;     // output; checkpoint at model_path + ".ckpt", curve at *.loss.csv
  uint64_t seed = 1;
  int64_t steps = 0;          // 0: [sfe] steps
  int64_t checkpoint_every = 200;
  int64_t stop_after = 0;     // stop (as if interrupted) after this many steps in this run; 0: never
  bool resume = true;         // continue from a matching checkpoint
  bool quiet = false;
};
struct SfeTrainResult {
  bool finished = false;      // false when stopped by stop_after
  int64_t steps_done = 0, resumed_from = 0;
  double seconds = 0, pairs_per_s = 0;
  double train_mi = 0, test_mi = 0;  // DV estimates (nats) with the drawn lag mix
  std::vector<int> lags;             // per-lag evaluation on the test split
  std::vector<double> lag_mi, lag_mean_m;
  double log_norm = 0;
};
SfeTrainResult train_sfe(const Config& cfg, const SfeTrainOptions& opt);

}  // namespace isc3
