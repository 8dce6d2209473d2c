#pragma once
// SCPC: sampling, communication and prediction co-design, after Meng et al., "Sampling, communication,
// and prediction co-design for synchronizing the real-world device and digital model in metaverse",
// IEEE JSAC 41(1), 2023. The Tx samples periodically with a learned interval S; the Rx predicts the
// state between samples with a learned predictor, up to a learned prediction horizon H (then holds).
// S and H are co-designed per channel quality: for each PSNR bin, training picks the (S, H) with the
// lowest communication load whose reconstruction error stays within (1 + slack) of the best error any
// (S, H) reaches there (Meng et al. minimise the load under a tracking-error requirement; the relative
// requirement is our guess, docs/baselines.md). The predictor is an autoregressive model of the
// received-sample velocity, fitted by ridge least squares on noisy training data of that bin.
//
// Model file: JSON (assets/models/scpc.json) with a model card next to it (scpc.md).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/baselines_classic.hpp"
#include "core/config.hpp"
#include "core/trajectory.hpp"

namespace isc3 {

struct ScpcBin {
  double psnr_db = 30;
  long interval_slots = 1;         // S: the Tx sends at slots 0, S, 2S, ...
  long horizon_slots = 0;          // H: the Rx extrapolates at most H slots past a sample
  std::vector<double> ar;          // velocity AR coefficients, lag 1 first (per-sample velocities)
  double recon_error_mm = 0;       // training reconstruction error at (S, H)
};

struct ScpcModel {
  std::vector<ScpcBin> bins;       // sorted by PSNR
  std::string note;                // training data, seed, options
  // The bin nearest to the PSNR that σ² (mm², per axis) corresponds to.
  const ScpcBin& bin_for_sigma2(double sigma2_mm2) const;
  const ScpcBin& bin_for_psnr(double psnr_db) const;
  std::string to_json() const;
  static ScpcModel from_json(const std::string& text, const std::string& source);
  void save(const std::string& path) const;         // atomic
  static ScpcModel load(const std::string& path);   // throws isc3::Error naming the file and the field
};

struct ScpcTrainOptions {
  std::vector<double> psnr_db{10, 15, 20, 25, 30, 35, 40, 45, 50};
  std::vector<long> intervals{1, 2, 3, 4, 5, 6, 8, 10, 12, 16};
  std::vector<double> horizon_factors{0, 0.5, 1, 2, 4};  // H = round(factor · S)
  int lags = 2;
  double ridge = 1e-3;
  double slack = 0.10;     // allowed relative excess of the reconstruction error over the bin's best
  int noise_draws = 2;     // channel-noise realisations per trajectory and bin
  uint64_t seed = 1;
};

// Learns S, H and the predictor per PSNR bin from training trajectories (Touch mm at the slot rate).
ScpcModel train_scpc(const Config& cfg, const std::vector<Trajectory>& train, const ScpcTrainOptions& opt,
                     const std::function<void(int done, int total)>& progress = {});
// The model card (Markdown) of a trained model: data, seed, command, the chosen (S, H) per PSNR.
// data_dir and model_file are written as given (pass repository-relative paths).
std::string scpc_model_card(const ScpcModel& m, const ScpcTrainOptions& opt, const std::string& data_dir,
                            size_t train_trajectories, const std::string& model_file, uint64_t seed);

// The Tx: sends every S slots, S from the bin of the current σ².
class ScpcUpdate final : public UpdatePolicy {
 public:
  explicit ScpcUpdate(std::shared_ptr<const ScpcModel> m) : m_(std::move(m)) {}
  void reset() override { last_sent_slot_ = -1; }
  int act(const UpdateObs& obs, const TxView& tx) override;
  void observe_sent(int a, const TxView& tx) override { if (a) last_sent_slot_ = tx.slot; }
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<ScpcUpdate>(*this); }
  std::string name() const override { return "scpc_tx"; }

 private:
  std::shared_ptr<const ScpcModel> m_;
  long last_sent_slot_ = -1;
};

// The Rx: AR prediction of the sample velocity, extrapolated up to H slots after the last sample.
class ScpcPredictor final : public RxPredictor {
 public:
  explicit ScpcPredictor(std::shared_ptr<const ScpcModel> m) : m_(std::move(m)) {}
  void reset(const Vec3mm& x0) override;
  Vec3mm peek() const override;
  Vec3mm advance(const std::optional<Vec3mm>& rx, double sigma2_mm2) override;
  Vec3mm velocity_mm() const override;
  std::unique_ptr<RxPredictor> clone() const override { return std::make_unique<ScpcPredictor>(*this); }
  std::string name() const override { return "scpc_rx"; }

 private:
  Vec3mm predicted_velocity() const;
  std::shared_ptr<const ScpcModel> m_;
  const ScpcBin* bin_ = nullptr;
  Vec3mm last_ = Vec3mm::Zero();
  std::vector<Vec3mm> vel_;   // recent sample velocities (mm/slot), newest first
  long since_ = 0;
  bool have_one_ = false;
};

}  // namespace isc3
