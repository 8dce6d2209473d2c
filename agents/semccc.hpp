#pragma once
// SemCCC: semantic communication and control co-design with a Koopman autoencoder, after Girgis et
// al., 2024 (the paper's [girgis2024semantic]). The receiver predicts the operator's motion in a
// latent space where the dynamics are linear:
//
//   z_0 = φ(w_t)               encoder: the last W velocities (normalised) → latent (tanh hidden layer)
//   z_{j+1} = K z_j            Koopman operator, linear (n × n)
//   v̂_{t+j} = scale · C z_j    linear decoder → velocity (mm per slot)
//
// Trained on rollouts: L = Σ_{j=0..J} ‖C K^j φ(w_t) − v_{t+j}/scale‖² / (J+1) (j = 0 reconstructs the
// newest velocity, j ≥ 1 predicts), with status noise on the input window as the SFR gets (docs/spec.md §5).
// Its trigger: the Tx mirrors the Rx's Koopman predictor and sends when the sensed position leaves the
// prediction by more than a threshold (MirrorTrigger). Gradients by hand (small, checked in tests).
//
// Model file: JSON (assets/models/semccc.json) with a model card (semccc.md).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agents/baselines_classic.hpp"
#include "core/config.hpp"
#include "core/trajectory.hpp"

namespace isc3 {

struct KoopmanAE {
  int window = 4;      // W velocities in
  int hidden = 32;
  int latent = 12;
  double velocity_scale_mm = 1.0;  // velocities are divided by this before the encoder
  Eigen::MatrixXd W1, W2, K, C;    // (hidden × 3W), (latent × hidden), (latent × latent), (3 × latent)
  Eigen::VectorXd b1, b2;          // (hidden), (latent)
  std::string note;

  void init(uint64_t seed);
  // Encoder of a window (3W, normalised, oldest first).
  Eigen::VectorXd encode(const Eigen::VectorXd& w) const;
  // Batch loss and its gradient (same layout as the members) for windows X (3W × B) and targets
  // Y[j] (3 × B), j = 0..J. Returns the mean loss.
  struct Grad { Eigen::MatrixXd W1, W2, K, C; Eigen::VectorXd b1, b2; };
  double loss_and_grad(const Eigen::MatrixXd& X, const std::vector<Eigen::MatrixXd>& Y, Grad* g) const;
  std::string to_json() const;
  static KoopmanAE from_json(const std::string& text, const std::string& source);
  void save(const std::string& path) const;
  static KoopmanAE load(const std::string& path);
};

struct SemcccTrainOptions {
  int window = 4, hidden = 32, latent = 12, rollout = 10;
  int steps = 3000, batch = 256;
  double lr = 2e-3;
  double psnr_lo_db = 35, psnr_hi_db = 50;   // status noise on the inputs, PSNR uniform per window (below
                                             // 35 dB a 4-slot window holds no usable velocity)
  double clean_fraction = 0.5;               // share of windows without channel noise
  uint64_t seed = 1;
};
struct SemcccTrainResult {
  KoopmanAE model;
  std::vector<double> loss_curve;   // every 100 steps
  double hold_loss = 0;             // the same loss for the zero predictor (reference)
};
SemcccTrainResult train_semccc(const Config& cfg, const std::vector<Trajectory>& train, const SemcccTrainOptions& opt,
                               const std::function<void(int step, int total, double loss)>& progress = {});
// The model card (Markdown): data, seed, command, architecture, training, result, loss curve.
std::string semccc_model_card(const SemcccTrainResult& r, const SemcccTrainOptions& opt, const std::string& data_dir,
                              size_t train_trajectories, const std::string& model_file, uint64_t seed);

// The Rx predictor: on a packet, re-encode the window of reconstructed velocities; between packets
// advance the latent with K and move by the decoded velocity (at most horizon slots, then hold).
class KoopmanPredictor final : public RxPredictor {
 public:
  explicit KoopmanPredictor(std::shared_ptr<const KoopmanAE> m, long horizon_slots = 40);
  void reset(const Vec3mm& x0) override;
  Vec3mm peek() const override;
  Vec3mm advance(const std::optional<Vec3mm>& rx, double sigma2_mm2) override;
  Vec3mm velocity_mm() const override { return v_; }
  std::unique_ptr<RxPredictor> clone() const override { return std::make_unique<KoopmanPredictor>(*this); }
  std::string name() const override { return "koopman"; }

 private:
  void push_velocity(const Vec3mm& v);
  std::shared_ptr<const KoopmanAE> m_;
  long horizon_;
  Vec3mm x_ = Vec3mm::Zero(), v_ = Vec3mm::Zero();
  Eigen::VectorXd window_;   // 3W, normalised, oldest first
  Eigen::VectorXd z_;        // latent of the next slot's prediction
  long since_ = 0;
};

}  // namespace isc3
