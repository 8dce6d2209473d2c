#pragma once
// SFR: the LSTM encoder-decoder of paper §III.B and Algorithm 2, docs/spec.md §5, and the receivers built on it.
//
// The network (core/nn LstmEncoderDecoder, 3 layers x 64 units in the encoder and in the decoder) reads
// T = 80 received velocities and predicts the next M = 20; the receiver uses y_1. Features:
//   input  u = asinh(V / s_in) per axis, V the received velocity (mm per slot), s_in = [sfr] input_scale_mm
//   output y = V / s_out       (linear), the predicted noise-free velocity, s_out = [sfr] velocity_scale_mm
// The inputs are received positions' differences, so at 10-50 dB they carry channel noise of
// √2·σ = 3-300 mm per slot against a motion of about 0.2-2 mm per slot. With s_in = 100 mm/slot the map
// is nearly linear up to the noise of 20 dB (so sums of inputs still telescope to displacements, which
// is how a window of noisy differences tells the velocity and the anchor's noise) and logarithmic
// beyond, keeping the 10 dB inputs inside the LSTM's working range without clipping (after 2000 steps
// s_in = 20 mm/slot, linear only up to 30 dB, was 1 mm worse at 20-30 dB and 0.3 mm better at 40 dB).
// The decoder is not residual:
// holding the last (noisy) input would be the wrong zero.
//
// Training (Algorithm 2): windows of sensed Panda-space paths; per window a PSNR uniform in the
// training range ([channel] train_psnr_lo/hi_db) gives σ² and channel noise N(0, σ_c²) is added to the
// window's positions (status noise). Targets: y_1 = x̂_b(i+1) − x_r,i, from the last received (noisy)
// position to the next noise-free one, so the network removes the anchor's channel noise (as a Kalman
// filter does) besides predicting the motion; y_2..y_M are the next noise-free velocities. Weighted MSE:
// y_1's term is weighted c²/(c² + σ_c²), c = [sfr] anchor_weight_mm, because most of it is noise that no
// window can explain and the 10-20 dB windows would otherwise drown the rest. The receiver's
// x̃ = x̃_{i-1} + y_1 is then a denoised estimate, not a held noisy sample.
// Half the batches read a longer window (T..[sfr] long_window_slots) so that the streaming receiver,
// whose encoder has seen the whole episode, stays within what the network was trained on.
//
// Receivers (per slot: push(V) then predict() = y_1, in mm per slot):
//   SfrWindowedReconstructor   re-encodes the last T inputs from a zero state every slot (the paper's
//                              model as written; T encoder steps + 1 decoder step per slot)
//   SfrStreamingReconstructor  keeps the encoder state across slots: one encoder step per slot, and
//                              the decoder step when y_1 is asked for (a receiver that gets a packet
//                              in the next slot does not need it; the decoder starts from a copy of
//                              the encoder state, so when it runs changes nothing).
//                              Both start as if the slots before the episode were at
//                              rest (zero velocity): they agree at the first slot; afterwards the
//                              streaming encoder remembers more rest and, later, more of the path than
//                              the window holds (y_1 within 1-2 %, position errors within 0.3 %: test_si).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agents/semantic_models.hpp"
#include "core/nn/encoder_decoder.hpp"

namespace isc3 {

using MatXf = nn::MatX<float>;
using VecXf = nn::VecX<float>;

struct SfrShape {
  int history = 80;   // T
  int horizon = 20;   // M
  int layers = 3;
  int hidden = 64;
  double velocity_scale_mm = 1.0;  // outputs y = V / this
  double input_scale_mm = 100.0;   // inputs u = asinh(V / this)
  static SfrShape from_config(const Config& cfg);
};

class SfrModel {
 public:
  SfrModel(const SfrShape& shape, Rng& init_rng);
  static SfrModel load(const std::string& path);  // throws isc3::Error naming the file
  void save(const std::string& path) const;

  // Feature maps (see the header comment).
  Eigen::Vector3f input_feature(const Eigen::Vector3d& v_mm) const;
  Eigen::Vector3d output_velocity_mm(const Eigen::Ref<const VecXf>& y) const { return y.cast<double>() * scale_; }

  nn::LstmEncoderDecoder<float>& net() { return net_; }
  const nn::LstmEncoderDecoder<float>& net() const { return net_; }
  const SfrShape& shape() const { return shape_; }
  int history() const { return shape_.history; }
  int horizon() const { return shape_.horizon; }
  double velocity_scale_mm() const { return scale_; }
  double input_scale_mm() const { return shape_.input_scale_mm; }

 private:
  SfrShape shape_;
  double scale_;
  nn::LstmEncoderDecoder<float> net_;
};

// Batch-1 stepping on a model's weights (the model is shared, read-only): the per-slot work of both
// receivers and of the evaluation. Allocation-free after construction.
class SfrStepper {
 public:
  explicit SfrStepper(std::shared_ptr<const SfrModel> model);
  // The encoder state after T zero inputs from a zero state (an arm at rest before the episode).
  const nn::LstmState<float>& rest_state() const { return rest_; }
  void refresh_rest_state();  // after the model's weights changed (training)
  void encode(const Eigen::Vector3f& u, nn::LstmState<float>& state);
  // Decoder from an encoder state and the last input: writes the first `steps` outputs (3 x steps), y/s.
  void decode(const nn::LstmState<float>& encoder_state, const Eigen::Vector3f& last_u, int steps,
              Eigen::Ref<MatXf> out);
  const SfrModel& model() const { return *model_; }
  const std::shared_ptr<const SfrModel>& model_ptr() const { return model_; }

 private:
  std::shared_ptr<const SfrModel> model_;
  nn::LstmStack<float> encoder_, decoder_;
  nn::LstmState<float> rest_, dec_state_;
  VecXf in_, head_out_;
};

class SfrStreamingReconstructor final : public Reconstructor {
 public:
  explicit SfrStreamingReconstructor(std::shared_ptr<const SfrModel> model);
  void reset() override;
  void push(const Eigen::Vector3d& v_mm) override;  // the encoder step
  Eigen::Vector3d predict() override;               // the decoder step, once per push, when asked
  std::unique_ptr<Reconstructor> clone() const override;
  std::string name() const override { return "sfr-lstm-streaming"; }

 private:
  SfrStepper step_;
  nn::LstmState<float> state_;
  MatXf y_;
  Eigen::Vector3f u_ = Eigen::Vector3f::Zero();  // the last input feature, the decoder's first input
  bool decoded_ = true;                          // y1_mm_ is the decoder's output for state_ and u_
  Eigen::Vector3d y1_mm_ = Eigen::Vector3d::Zero();
};

class SfrWindowedReconstructor final : public Reconstructor {
 public:
  explicit SfrWindowedReconstructor(std::shared_ptr<const SfrModel> model);
  void reset() override;
  void push(const Eigen::Vector3d& v_mm) override;
  Eigen::Vector3d predict() override { return y1_mm_; }
  std::unique_ptr<Reconstructor> clone() const override;
  std::string name() const override { return "sfr-lstm-windowed"; }

 private:
  SfrStepper step_;
  std::vector<Eigen::Vector3f> ring_;  // the last T input features, oldest at head_
  size_t head_ = 0;
  nn::LstmState<float> state_;
  MatXf y_;
  Eigen::Vector3d y1_mm_ = Eigen::Vector3d::Zero();
};

// ---- Training data (Algorithm 2) ----
class SfrWindowSampler {
 public:
  // paths: sensed Panda-space positions (mm) per trajectory.
  SfrWindowSampler(const std::vector<std::vector<Eigen::Vector3d>>& paths, const SfrModel& model,
                   const Config& cfg);
  // B windows of `window` inputs (time-major, 3 x window·B) and their M targets (3 x M·B), each window
  // with its own PSNR drawn uniformly from [psnr_lo, psnr_hi].
  // weight (if not null, 3 x M·B): the per-element loss weights (y_1 of a window: c²/(c² + σ_c²); else 1).
  void sample(int batch, int window, double psnr_lo_db, double psnr_hi_db, Rng& rng, MatXf& x, MatXf& y,
              MatXf* weight = nullptr) const;

 private:
  const std::vector<std::vector<Eigen::Vector3d>>* paths_;
  const SfrModel* model_;
  double sigma_s_mm_, range_sq_mm2_;
  int horizon_;
  double anchor_c2_, closed_loop_fraction_;
  mutable std::unique_ptr<SfrStepper> stepper_;  // closed-loop windows: the receiver on the current weights
  std::vector<double> cum_len_;
  int max_window_;
};

// ---- Evaluation: prediction error at horizons, against classic predictors ----
// At anchor slots i of held-out paths (i ≥ T, i + max horizon < n) the Rx has received every position up
// to i with channel noise at the given PSNR. Each method predicts x(i + h):
//   hold        x_r,i
//   const-vel   x_r,i + h (x_r,i − x_r,i−1)
//   kalman-cv   a constant-velocity Kalman filter per axis over x_r,i−T..i (R = σ², white-acceleration
//               process noise q tuned per PSNR on the training paths), predicted h slots ahead
//   sfr-win     x_r,i + Σ_{k≤h} y_k from the windowed model (the last T received velocities; y_1 also
//               removes x_r,i's noise)
//   sfr-stream  the same from the streaming encoder that has read the whole path up to i
// Errors are ‖x_pred − x̂_b(i + h)‖ in mm (mean over anchors); disp_err excludes the anchor's own noise
// (‖Σ y_k − (x̂_b(i+h) − x̂_b(i))‖) for hold and constant velocity; it is not defined (NaN) for the Kalman
// filter and the SFR, whose first step also moves the anchor to their estimate.
struct SfrEvalOptions {
  std::vector<double> psnr_db{20, 30, 40};
  std::vector<int> horizons{1, 5, 10, 20};
  int anchors_per_path = 200;
  uint64_t seed = 7;
  std::vector<double> kalman_q_grid{1e-4, 1e-3, 1e-2, 1e-1, 1.0};  // mm² / slot⁴ (acceleration variance)
};
struct SfrEvalTable {
  std::vector<std::string> methods;          // hold, const-vel, kalman-cv, sfr-win, sfr-stream
  std::vector<double> psnr_db;
  std::vector<int> horizons;
  std::vector<double> kalman_q;              // chosen q per PSNR
  // [method][psnr][horizon]
  std::vector<std::vector<std::vector<double>>> pos_err_mm, disp_err_mm;
  // Streaming vs windowed: mean ‖y1_stream − y1_win‖ (mm/slot) and the mean ‖y1_win‖ per PSNR.
  std::vector<double> stream_vs_win_y1_mm, win_y1_norm_mm;
  int64_t anchors = 0;
  double err(const std::string& method, double psnr, int h, bool displacement = false) const;
  std::string markdown() const;
};
SfrEvalTable evaluate_sfr(const std::shared_ptr<const SfrModel>& model,
                          const std::vector<std::vector<Eigen::Vector3d>>& test_paths,
                          const std::vector<std::vector<Eigen::Vector3d>>& tune_paths, const Config& cfg,
                          const SfrEvalOptions& opt);

// ---- Training (`isc3 train sfr`) ----
struct SfrTrainOptions {
  std::string data_dir;
  std::string model_path;     // checkpoint at model_path + ".ckpt", curve at *.loss.csv
  uint64_t seed = 1;
  int64_t steps = 0;          // 0: [sfr] steps
  int64_t checkpoint_every = 100;
  int64_t log_every = 25;
  int64_t stop_after = 0;     // stop (as if interrupted) after this many steps in this run; 0: never
  bool resume = true;
  bool evaluate = true;       // the horizon table on the test split at the end
  std::string init_model;     // start from this model's weights (fine-tuning) instead of a random init
  int eval_anchors_per_path = 200;
};
struct SfrTrainResult {
  bool finished = false;
  int64_t steps_done = 0, resumed_from = 0;
  double seconds = 0, train_seconds = 0, sequences_per_s = 0;
  double final_train_mse = 0, final_val_mse = 0;
  SfrEvalTable table;
};
SfrTrainResult train_sfr(const Config& cfg, const SfrTrainOptions& opt);

}  // namespace isc3
