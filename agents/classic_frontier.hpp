#pragma once
// The classical frontier (docs/classic.md): fixed designs named by their duty cycle, classic-dc15 ...
// classic-dc100 over the paper's one-way link and classic-fb-dc15 ... with the feedback link. Per PSNR a
// recipe names the Tx (a periodic sender at a rate, or an event trigger on the Tx's copy of the Rx), the
// receiver (the SFR or a constant-velocity Kalman filter) and runs the gain schedule. The rows were
// chosen on val/ (scripts/classic_frontier.sh); the recipe is assets/models/<name>.scheme.toml.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/policies.hpp"
#include "envs/semantic.hpp"

namespace isc3 {

struct ClassicRow {
  double psnr_db = 0;
  bool event = false;   // Tx: false = periodic at `rate`, true = send when |x̂_b − the Rx's x̃ if it skips| > thr_mm
  double rate = 1;      // periodic rows: the fraction of slots sent (warm-up included)
  double thr_mm = 0;    // event rows
  bool sfr = false;     // Rx: the SFR selector, or a Kalman filter with process noise `accel`
  double accel = 0.1;   // mm/slot^2
};

struct ClassicRecipe {
  double target_dc = 1;
  std::vector<ClassicRow> rows;  // increasing PSNR
  bool feedback = false;         // the feedback link is on, with this delay and loss
  int64_t feedback_delay_slots = 0;
  double feedback_loss_p = 0;
  bool schedule = true;          // the shipped gain schedule
};

// Reads and checks a recipe (base = "classic"); errors name the file, the line and the key.
ClassicRecipe read_classic_recipe(const std::string& path);

// The row whose PSNR is nearest to the PSNR of a per-axis noise variance σ².
class PsnrRows {
 public:
  PsnrRows(std::vector<double> psnr_db, double range_sq_mm2) : psnr_(std::move(psnr_db)), range_sq_(range_sq_mm2) {}
  size_t at_sigma2(double sigma2_mm2) const;

 private:
  std::vector<double> psnr_;
  double range_sq_;
};

// The Tx of a recipe: each slot the row of the episode's σ².
class ClassicTx final : public UpdatePolicy {
 public:
  ClassicTx(std::vector<ClassicRow> rows, PsnrRows at) : rows_(std::move(rows)), at_(std::move(at)) {}
  int act(const UpdateObs& obs, const TxView& tx) override;
  std::unique_ptr<UpdatePolicy> clone() const override { return std::make_unique<ClassicTx>(*this); }
  std::string name() const override { return "classic"; }
  bool needs_rx_mirror() const override;

 private:
  std::vector<ClassicRow> rows_;
  PsnrRows at_;
};

// One receiver per row's kind (the same kind shared between rows), the row of each slot's σ² active.
// The episode's σ² is fixed, so only the active one is stepped; one that becomes active restarts at
// the x̃ the last one gave.
class PsnrSwitchReceiver final : public Receiver {
 public:
  PsnrSwitchReceiver(std::vector<std::unique_ptr<Receiver>> kinds, std::vector<size_t> kind_of_row, PsnrRows at);
  void reset(const Eigen::Vector3d& x0_mm) override;
  Eigen::Vector3d step(const std::optional<Eigen::Vector3d>& received_mm, double sigma2_mm2) override;
  Eigen::Vector3d velocity_mm() const override { return kinds_[active_]->velocity_mm(); }
  Eigen::Vector3d peek() const override { return kinds_[active_]->peek(); }
  std::unique_ptr<Receiver> clone() const override;
  std::string name() const override { return "psnr_switch"; }

 private:
  std::vector<std::unique_ptr<Receiver>> kinds_;
  std::vector<size_t> kind_of_row_;
  PsnrRows at_;
  size_t active_ = 0;
  Eigen::Vector3d last_ = Eigen::Vector3d::Zero();
};

}  // namespace isc3
