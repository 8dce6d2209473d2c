#include "agents/sfr_lstm.hpp"

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "agents/resumable_run.hpp"
#include "core/error.hpp"
#include "core/nn/adam.hpp"
#include "core/nn/loss.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/progress.hpp"
#include "core/signal.hpp"

namespace isc3 {

namespace {
constexpr const char* kSfrKind = "isc3 sfr lstm";

// Element-wise: GCC 12 warns (falsely) about a packet load from a Vector3f assigned into a column.
void set_column(MatXf& m, Eigen::Index col, const Eigen::Vector3f& v) {
  m(0, col) = v[0];
  m(1, col) = v[1];
  m(2, col) = v[2];
}

nn::EncoderDecoderConfig net_config(const SfrShape& s) {
  return {.input_size = 3,
          .hidden_size = s.hidden,
          .num_layers = s.layers,
          .input_steps = s.history,
          .output_steps = s.horizon,
          .residual = false};
}
}  // namespace

SfrShape SfrShape::from_config(const Config& cfg) {
  return {int(cfg.sfr.history), int(cfg.sfr.horizon), int(cfg.sfr.layers), int(cfg.sfr.hidden), cfg.sfr.velocity_scale_mm,
          cfg.sfr.input_scale_mm};
}

// ------------------------------------------------------------------------------------------------
SfrModel::SfrModel(const SfrShape& shape, Rng& init_rng)
    : shape_(shape), scale_(shape.velocity_scale_mm), net_(net_config(shape), init_rng) {
  if (!(scale_ > 0) || !(shape.input_scale_mm > 0)) throw Error("sfr: velocity scale must be positive, got " + std::to_string(scale_));
}

Eigen::Vector3f SfrModel::input_feature(const Eigen::Vector3d& v_mm) const {
  const double s = shape_.input_scale_mm;
  return Eigen::Vector3f(float(std::asinh(v_mm[0] / s)), float(std::asinh(v_mm[1] / s)), float(std::asinh(v_mm[2] / s)));
}

void SfrModel::save(const std::string& path) const {
  nn::TensorFileWriter out(std::string(kSfrKind) + " " + net_.description() + " output_scale_mm=" + std::to_string(scale_) +
                           " input_scale_mm=" + std::to_string(shape_.input_scale_mm) +
                           " input=asinh(v/input_scale) output=v/output_scale");
  net_.params().save_into(out, "net.");
  put_values(out, "meta", {double(shape_.history), double(shape_.horizon), double(shape_.layers), double(shape_.hidden), scale_,
                            shape_.input_scale_mm});
  out.write(path);
}

SfrModel SfrModel::load(const std::string& path) {
  const nn::TensorFileReader in(path);
  if (in.description().rfind(kSfrKind, 0) != 0)
    throw Error(path + ": not an SFR (LSTM) model file (it holds: " + in.description() + ")");
  const auto m = get_values(in, "meta", 6);
  for (int k = 0; k < 4; ++k)
    if (!(m[size_t(k)] >= 1 && m[size_t(k)] <= 100000))
      throw Error(path + ": SFR model has a bad shape value " + std::to_string(m[size_t(k)]) + " in 'meta'");
  if (!(m[4] > 0) || !std::isfinite(m[4]) || !(m[5] > 0) || !std::isfinite(m[5]))
    throw Error(path + ": SFR model has a bad velocity scale");
  const SfrShape shape{int(m[0]), int(m[1]), int(m[2]), int(m[3]), m[4], m[5]};
  Rng unused(0);
  SfrModel model(shape, unused);
  model.net_.params().load_from(in, "net.");
  return model;
}

// ------------------------------------------------------------------------------------------------
SfrStepper::SfrStepper(std::shared_ptr<const SfrModel> model)
    : model_(std::move(model)), encoder_(model_->net().encoder()), decoder_(model_->net().decoder()) {
  const int H = model_->shape().hidden, L = model_->shape().layers;
  in_.setZero(3);
  head_out_.setZero(3);
  dec_state_.set_zero(H, L, 1);
  refresh_rest_state();
}

void SfrStepper::refresh_rest_state() {
  rest_.set_zero(model_->shape().hidden, model_->shape().layers, 1);
  const Eigen::Vector3f zero = Eigen::Vector3f::Zero();
  // T − 1 rest slots: with the first push the state has read what the windowed model reads at slot 0.
  for (int t = 0; t + 1 < model_->history(); ++t) encode(zero, rest_);
}

void SfrStepper::encode(const Eigen::Vector3f& u, nn::LstmState<float>& state) {
  in_ = u;
  encoder_.step(model_->net().params(), in_, state);
}

void SfrStepper::decode(const nn::LstmState<float>& encoder_state, const Eigen::Vector3f& last_u, int steps,
                        Eigen::Ref<MatXf> out) {
  const auto& p = model_->net().params();
  const auto W = p.value(model_->net().head().weight_index());
  const auto b = p.value(model_->net().head().bias_index());
  const int top = model_->shape().layers - 1;
  dec_state_.h = encoder_state.h;  // same sizes: no allocation
  dec_state_.c = encoder_state.c;
  in_ = last_u;
  for (int m = 0; m < steps; ++m) {
    decoder_.step(p, in_, dec_state_);
    head_out_.noalias() = W * dec_state_.h.col(top);
    head_out_ += b.col(0);
    out.col(m) = head_out_;
    in_ = head_out_;  // autoregressive: the decoder reads its own output
  }
}

// ------------------------------------------------------------------------------------------------
SfrStreamingReconstructor::SfrStreamingReconstructor(std::shared_ptr<const SfrModel> model)
    : step_(std::move(model)), y_(3, 1) {
  reset();
}

void SfrStreamingReconstructor::reset() {
  state_.h = step_.rest_state().h;
  state_.c = step_.rest_state().c;
  u_.setZero();
  decoded_ = true;
  y1_mm_.setZero();
}

void SfrStreamingReconstructor::push(const Eigen::Vector3d& v_mm) {
  u_ = step_.model().input_feature(v_mm);
  step_.encode(u_, state_);
  decoded_ = false;
}

Eigen::Vector3d SfrStreamingReconstructor::predict() {
  if (!decoded_) {
    step_.decode(state_, u_, 1, y_);
    y1_mm_ = step_.model().output_velocity_mm(y_.col(0));
    decoded_ = true;
  }
  return y1_mm_;
}

// A copy: the stepper's rest state and buffers come along, so a clone costs no encoder steps (the Tx's
// copy of the Rx clones it every slot with the feedback link).
std::unique_ptr<Reconstructor> SfrStreamingReconstructor::clone() const {
  return std::make_unique<SfrStreamingReconstructor>(*this);
}

SfrWindowedReconstructor::SfrWindowedReconstructor(std::shared_ptr<const SfrModel> model)
    : step_(std::move(model)), y_(3, 1) {
  ring_.assign(size_t(step_.model().history()), Eigen::Vector3f::Zero());
  state_.set_zero(step_.model().shape().hidden, step_.model().shape().layers, 1);
  reset();
}

void SfrWindowedReconstructor::reset() {
  std::fill(ring_.begin(), ring_.end(), Eigen::Vector3f::Zero());
  head_ = 0;
  y1_mm_.setZero();
}

void SfrWindowedReconstructor::push(const Eigen::Vector3d& v_mm) {
  ring_[head_] = step_.model().input_feature(v_mm);
  head_ = (head_ + 1) % ring_.size();
  state_.h.setZero();
  state_.c.setZero();
  for (size_t k = 0; k < ring_.size(); ++k) step_.encode(ring_[(head_ + k) % ring_.size()], state_);
  const Eigen::Vector3f& last = ring_[(head_ + ring_.size() - 1) % ring_.size()];
  step_.decode(state_, last, 1, y_);
  y1_mm_ = step_.model().output_velocity_mm(y_.col(0));
}

std::unique_ptr<Reconstructor> SfrWindowedReconstructor::clone() const {
  return std::make_unique<SfrWindowedReconstructor>(*this);
}

// ------------------------------------------------------------------------------------------------
SfrWindowSampler::SfrWindowSampler(const std::vector<std::vector<Eigen::Vector3d>>& paths, const SfrModel& model,
                                   const Config& cfg)
    : paths_(&paths),
      model_(&model),
      sigma_s_mm_(cfg.sensing.sigma_s_mm),
      range_sq_mm2_(panda_range_sq_mm2(cfg.spaces)),
      horizon_(model.horizon()),
      anchor_c2_(cfg.sfr.anchor_weight_mm * cfg.sfr.anchor_weight_mm),
      closed_loop_fraction_(cfg.sfr.closed_loop_fraction) {
  size_t longest = 0;
  double total = 0;
  for (const auto& p : paths) {
    longest = std::max(longest, p.size());
    total += double(p.size());
    cum_len_.push_back(total);
  }
  max_window_ = int(longest) - horizon_ - 1;
  if (paths.empty() || max_window_ < model.history())
    throw Error("sfr: no trajectory is long enough for a window of " + std::to_string(model.history()) + " + " +
                std::to_string(horizon_) + " slots");
}

void SfrWindowSampler::sample(int batch, int window, double psnr_lo, double psnr_hi, Rng& rng, MatXf& x,
                              MatXf& y, MatXf* weight) const {
  if (window > max_window_)
    throw Error("sfr: window of " + std::to_string(window) + " slots is longer than the data allows (" +
                std::to_string(max_window_) + ")");
  x.resize(3, Eigen::Index(window) * batch);
  y.resize(3, Eigen::Index(horizon_) * batch);
  if (weight) weight->setOnes(3, Eigen::Index(horizon_) * batch);
  const size_t need = size_t(window) + size_t(horizon_) + 1;  // positions: window + 1 inputs, horizon targets
  std::vector<Eigen::Vector3d> noisy(size_t(window) + 1);
  for (int b = 0; b < batch; ++b) {
    const std::vector<Eigen::Vector3d>* path = nullptr;
    while (!path) {  // a trajectory by its length, among those long enough
      const double u = rng.uniform() * cum_len_.back();
      const size_t k = std::min(size_t(std::upper_bound(cum_len_.begin(), cum_len_.end(), u) - cum_len_.begin()),
                                paths_->size() - 1);
      if ((*paths_)[k].size() >= need) path = &(*paths_)[k];
    }
    const size_t s = size_t(rng.below(uint64_t(path->size() - need + 1)));
    const double psnr = rng.uniform(psnr_lo, psnr_hi);
    const double sigma_c = std::sqrt(channel_sigma2(sigma2_from_psnr(psnr, range_sq_mm2_), sigma_s_mm_));
    for (int t = 0; t <= window; ++t)
      noisy[size_t(t)] = (*path)[s + size_t(t)] + sigma_c * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    if (closed_loop_fraction_ > 0 && rng.bernoulli(closed_loop_fraction_)) {
      // A closed-loop window: packets arrive with probability p per slot and the other slots hold what
      // the receiver reconstructs with the current model (x̃ = x̃_{i−1} + y_1), as in the env when DC < 1.
      const double p = rng.uniform(0.1, 0.6);
      if (!stepper_) stepper_ = std::make_unique<SfrStepper>(std::shared_ptr<const SfrModel>(model_, [](const SfrModel*) {}));
      else stepper_->refresh_rest_state();
      nn::LstmState<float> st;
      st.h = stepper_->rest_state().h;
      st.c = stepper_->rest_state().c;
      MatXf y1(3, 1);
      Eigen::Vector3f u = Eigen::Vector3f::Zero();
      for (int t = 1; t <= window; ++t) {
        if (!rng.bernoulli(p)) {
          stepper_->decode(st, u, 1, y1);
          noisy[size_t(t)] = noisy[size_t(t) - 1] + model_->output_velocity_mm(y1.col(0));
        }
        u = model_->input_feature(noisy[size_t(t)] - noisy[size_t(t) - 1]);
        stepper_->encode(u, st);
      }
    }
    for (int t = 0; t < window; ++t)
      set_column(x, Eigen::Index(t) * batch + b, model_->input_feature(noisy[size_t(t) + 1] - noisy[size_t(t)]));
    const size_t last = s + size_t(window);
    // y_1 runs from the last received (noisy) or reconstructed position to the next noise-free one: it
    // removes the anchor's error as well as predicting the motion. The later outputs are noise-free velocities.
    y.col(b) = (((*path)[last + 1] - noisy[size_t(window)]) / model_->velocity_scale_mm()).cast<float>();
    for (int m = 1; m < horizon_; ++m)
      y.col(Eigen::Index(m) * batch + b) =
          (((*path)[last + size_t(m) + 1] - (*path)[last + size_t(m)]) / model_->velocity_scale_mm()).cast<float>();
    // Most of y_1's target is the anchor's noise, which no window can fully explain: its loss term is
    // weighted c²/(c² + σ_c²) so that the noisiest windows do not drown the rest.
    if (weight) weight->col(b).setConstant(float(anchor_c2_ / (anchor_c2_ + sigma_c * sigma_c)));
  }
}

// ------------------------------------------------------------------------------------------------
namespace {

// Constant-velocity Kalman filter on one axis, time step one slot.
struct Kalman1d {
  double p = 0, v = 0, P00 = 0, P01 = 0, P11 = 0;
  void init(double z, double R) {
    p = z;
    v = 0;
    P00 = R;
    P01 = 0;
    P11 = 100.0;  // (mm/slot)²: no idea of the velocity yet
  }
  void predict(double q) {
    p += v;
    // P ← F P Fᵀ + Q, F = [[1, 1], [0, 1]], Q = q [[1/4, 1/2], [1/2, 1]] (piecewise-constant acceleration)
    const double n00 = P00 + 2 * P01 + P11 + q * 0.25, n01 = P01 + P11 + q * 0.5, n11 = P11 + q;
    P00 = n00;
    P01 = n01;
    P11 = n11;
  }
  void update(double z, double R) {
    const double S = P00 + R, k0 = P00 / S, k1 = P01 / S, r = z - p;
    p += k0 * r;
    v += k1 * r;
    const double n00 = (1 - k0) * P00, n01 = (1 - k0) * P01, n11 = P11 - k1 * P01;
    P00 = n00;
    P01 = n01;
    P11 = n11;
  }
};

// Kalman estimate (position, velocity) after filtering received[i0..i].
void kalman_track(const std::vector<Eigen::Vector3d>& rx, size_t i0, size_t i, double R, double q,
                  Eigen::Vector3d& pos, Eigen::Vector3d& vel) {
  for (int a = 0; a < 3; ++a) {
    Kalman1d kf;
    kf.init(rx[i0][a], R);
    for (size_t j = i0 + 1; j <= i; ++j) {
      kf.predict(q);
      kf.update(rx[j][a], R);
    }
    pos[a] = kf.p;
    vel[a] = kf.v;
  }
}

std::vector<size_t> anchor_slots(size_t n, int T, int max_h, int count) {
  std::vector<size_t> a;
  if (n < size_t(T + max_h + 2)) return a;
  const size_t lo = size_t(T), hi = n - 1 - size_t(max_h);
  for (int k = 0; k < count; ++k) {
    const size_t i = lo + (hi - lo) * size_t(k) / size_t(std::max(1, count - 1));
    if (a.empty() || a.back() != i) a.push_back(i);
  }
  return a;
}

std::vector<Eigen::Vector3d> received_path(const std::vector<Eigen::Vector3d>& path, double sigma_c, Rng& rng) {
  std::vector<Eigen::Vector3d> rx(path.size());
  for (size_t j = 0; j < path.size(); ++j) rx[j] = path[j] + sigma_c * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  return rx;
}

// Mean Kalman position error over horizons on the tuning paths, for choosing q.
double kalman_tune_error(const std::vector<std::vector<Eigen::Vector3d>>& paths, const std::vector<int>& horizons,
                         int T, double sigma_c, double R, double q, uint64_t seed) {
  const int max_h = *std::max_element(horizons.begin(), horizons.end());
  double sum = 0;
  int64_t n = 0;
  for (size_t k = 0; k < paths.size() && k < 8; ++k) {
    Rng rng = Rng::stream(seed, "sfr-eval-tune", k);
    const auto rx = received_path(paths[k], sigma_c, rng);
    for (size_t i : anchor_slots(paths[k].size(), T, max_h, 40)) {
      Eigen::Vector3d pos, vel;
      kalman_track(rx, i - size_t(T), i, R, q, pos, vel);
      for (int h : horizons) {
        sum += (pos + double(h) * vel - paths[k][i + size_t(h)]).norm();
        ++n;
      }
    }
  }
  return n ? sum / double(n) : 0;
}

}  // namespace

double SfrEvalTable::err(const std::string& method, double psnr, int h, bool displacement) const {
  const auto mi = std::find(methods.begin(), methods.end(), method) - methods.begin();
  const auto pi = std::find(psnr_db.begin(), psnr_db.end(), psnr) - psnr_db.begin();
  const auto hi = std::find(horizons.begin(), horizons.end(), h) - horizons.begin();
  if (size_t(mi) >= methods.size() || size_t(pi) >= psnr_db.size() || size_t(hi) >= horizons.size())
    throw Error("sfr eval: no entry for " + method + " at " + std::to_string(psnr) + " dB, horizon " + std::to_string(h));
  return (displacement ? disp_err_mm : pos_err_mm)[size_t(mi)][size_t(pi)][size_t(hi)];
}

std::string SfrEvalTable::markdown() const {
  std::ostringstream o;
  char buf[64];
  o << "Position error ‖x_pred(i+h) − x̂_b(i+h)‖ (mm, mean over " << anchors << " anchors per PSNR)\n\n| PSNR | method |";
  for (int h : horizons) o << " h=" << h << " |";
  o << "\n|---|---|";
  for (size_t k = 0; k < horizons.size(); ++k) o << "---|";
  o << "\n";
  for (size_t p = 0; p < psnr_db.size(); ++p)
    for (size_t m = 0; m < methods.size(); ++m) {
      o << "| " << psnr_db[p] << " dB | " << methods[m];
      if (methods[m] == "kalman-cv") {
        std::snprintf(buf, sizeof buf, " (q=%g)", kalman_q[p]);
        o << buf;
      }
      o << " |";
      for (size_t h = 0; h < horizons.size(); ++h) {
        std::snprintf(buf, sizeof buf, " %.2f |", pos_err_mm[m][p][h]);
        o << buf;
      }
      o << "\n";
    }
  o << "\nDisplacement error ‖Σ_{k≤h} y_k − (x̂_b(i+h) − x̂_b(i))‖ (mm; the anchor's own channel noise excluded)\n\n"
       "| PSNR | method |";
  for (int h : horizons) o << " h=" << h << " |";
  o << "\n|---|---|";
  for (size_t k = 0; k < horizons.size(); ++k) o << "---|";
  o << "\n";
  for (size_t p = 0; p < psnr_db.size(); ++p)
    for (size_t m = 0; m < methods.size(); ++m) {
      if (methods[m] == "kalman-cv") continue;
      o << "| " << psnr_db[p] << " dB | " << methods[m] << " |";
      for (size_t h = 0; h < horizons.size(); ++h) {
        std::snprintf(buf, sizeof buf, " %.2f |", disp_err_mm[m][p][h]);
        o << buf;
      }
      o << "\n";
    }
  o << "\nStreaming vs windowed y_1: mean ‖y1_stream − y1_win‖ (mm/slot) against mean ‖y1_win‖\n\n"
       "| PSNR | ‖Δy1‖ | ‖y1_win‖ |\n|---|---|---|\n";
  for (size_t p = 0; p < psnr_db.size(); ++p) {
    std::snprintf(buf, sizeof buf, "| %g dB | %.4f | %.4f |\n", psnr_db[p], stream_vs_win_y1_mm[p], win_y1_norm_mm[p]);
    o << buf;
  }
  return o.str();
}

SfrEvalTable evaluate_sfr(const std::shared_ptr<const SfrModel>& model,
                          const std::vector<std::vector<Eigen::Vector3d>>& test_paths,
                          const std::vector<std::vector<Eigen::Vector3d>>& tune_paths, const Config& cfg,
                          const SfrEvalOptions& opt) {
  SfrEvalTable t;
  t.methods = {"hold", "const-vel", "kalman-cv", "sfr-win", "sfr-stream"};
  t.psnr_db = opt.psnr_db;
  t.horizons = opt.horizons;
  const int T = model->history(), M = model->horizon();
  const int max_h = *std::max_element(opt.horizons.begin(), opt.horizons.end());
  if (max_h > M) throw Error("sfr eval: horizon " + std::to_string(max_h) + " is beyond the model's M = " + std::to_string(M));
  const size_t NM = t.methods.size(), NP = t.psnr_db.size(), NH = t.horizons.size();
  t.pos_err_mm.assign(NM, std::vector<std::vector<double>>(NP, std::vector<double>(NH, 0)));
  t.disp_err_mm = t.pos_err_mm;
  t.stream_vs_win_y1_mm.assign(NP, 0);
  t.win_y1_norm_mm.assign(NP, 0);
  SfrModel windowed = *model;  // batched forward needs its own caches
  SfrStepper stepper(model);
  const double range = panda_range_sq_mm2(cfg.spaces);
  MatXf dec(3, M);

  for (size_t p = 0; p < NP; ++p) {
    const double sigma2 = sigma2_from_psnr(t.psnr_db[p], range);
    const double sigma_c = std::sqrt(channel_sigma2(sigma2, cfg.sensing.sigma_s_mm));
    double best_q = opt.kalman_q_grid.front(), best = 1e300;
    for (double q : opt.kalman_q_grid) {
      const double e = kalman_tune_error(tune_paths, opt.horizons, T, sigma_c, sigma2, q, opt.seed);
      if (e < best) best = e, best_q = q;
    }
    t.kalman_q.push_back(best_q);
    int64_t count = 0;
    for (size_t k = 0; k < test_paths.size(); ++k) {
      const auto& path = test_paths[k];
      Rng rng = Rng::stream(opt.seed, "sfr-eval-" + std::to_string(int(t.psnr_db[p])), k);
      const auto rx = received_path(path, sigma_c, rng);
      const auto anchors = anchor_slots(path.size(), T, max_h, opt.anchors_per_path);
      if (anchors.empty()) continue;
      // Streaming predictions at the anchors: one pass over the path.
      std::vector<MatXf> stream_y(anchors.size(), MatXf(3, M));
      {
        nn::LstmState<float> st;
        st.h = stepper.rest_state().h;
        st.c = stepper.rest_state().c;
        size_t a = 0;
        for (size_t j = 1; j < path.size() && a < anchors.size(); ++j) {
          const Eigen::Vector3f u = model->input_feature(rx[j] - rx[j - 1]);
          stepper.encode(u, st);
          if (j == anchors[a]) {
            stepper.decode(st, u, M, dec);
            stream_y[a++] = dec;
          }
        }
      }
      // Windowed predictions, batched.
      std::vector<MatXf> win_y(anchors.size(), MatXf(3, M));
      const size_t chunk = 128;
      for (size_t a0 = 0; a0 < anchors.size(); a0 += chunk) {
        const int B = int(std::min(chunk, anchors.size() - a0));
        MatXf x(3, Eigen::Index(T) * B);
        for (int b = 0; b < B; ++b) {
          const size_t i = anchors[a0 + size_t(b)];
          for (int s = 0; s < T; ++s) {
            const size_t j = i - size_t(T) + 1 + size_t(s);
            set_column(x, Eigen::Index(s) * B + b, model->input_feature(rx[j] - rx[j - 1]));
          }
        }
        const MatXf& y = windowed.net().forward(x, B);
        for (int b = 0; b < B; ++b)
          for (int m = 0; m < M; ++m) win_y[a0 + size_t(b)].col(m) = y.col(Eigen::Index(m) * B + b);
      }
      for (size_t a = 0; a < anchors.size(); ++a) {
        const size_t i = anchors[a];
        Eigen::Vector3d kpos, kvel;
        kalman_track(rx, i - size_t(T), i, sigma2, best_q, kpos, kvel);
        const Eigen::Vector3d v_cv = rx[i] - rx[i - 1];
        t.stream_vs_win_y1_mm[p] +=
            (model->output_velocity_mm(stream_y[a].col(0)) - model->output_velocity_mm(win_y[a].col(0))).norm();
        t.win_y1_norm_mm[p] += model->output_velocity_mm(win_y[a].col(0)).norm();
        for (size_t hk = 0; hk < NH; ++hk) {
          const int h = t.horizons[hk];
          const Eigen::Vector3d truth = path[i + size_t(h)], true_disp = path[i + size_t(h)] - path[i];
          Eigen::Vector3d d_win = Eigen::Vector3d::Zero(), d_str = Eigen::Vector3d::Zero();
          for (int m = 0; m < h; ++m) {
            d_win += model->output_velocity_mm(win_y[a].col(m));
            d_str += model->output_velocity_mm(stream_y[a].col(m));
          }
          const Eigen::Vector3d disp[5] = {Eigen::Vector3d::Zero(), double(h) * v_cv, Eigen::Vector3d::Zero(), d_win, d_str};
          for (size_t m = 0; m < NM; ++m) {
            const Eigen::Vector3d pred = m == 2 ? Eigen::Vector3d(kpos + double(h) * kvel) : Eigen::Vector3d(rx[i] + disp[m]);
            t.pos_err_mm[m][p][hk] += (pred - truth).norm();
            t.disp_err_mm[m][p][hk] += m >= 2 ? 0.0 : (disp[m] - true_disp).norm();
          }
        }
        ++count;
      }
    }
    if (count == 0) throw Error("sfr eval: no test path is longer than " + std::to_string(T + max_h + 2) + " slots");
    for (size_t m = 0; m < NM; ++m)
      for (size_t hk = 0; hk < NH; ++hk) {
        t.pos_err_mm[m][p][hk] /= double(count);
        t.disp_err_mm[m][p][hk] = m >= 2 ? std::nan("") : t.disp_err_mm[m][p][hk] / double(count);
      }
    t.stream_vs_win_y1_mm[p] /= double(count);
    t.win_y1_norm_mm[p] /= double(count);
    t.anchors = count;
  }
  return t;
}

// ------------------------------------------------------------------------------------------------
namespace {
// mean w ⊙ (p − t)²; grad (if not null) = 2 w (p − t) / N.
float weighted_mse(const MatXf& p, const MatXf& t, const MatXf& w, MatXf* grad) {
  const MatXf d = p - t;
  const float n = float(d.size());
  if (grad) *grad = (2.0f / n) * w.cwiseProduct(d);
  return w.cwiseProduct(d.cwiseProduct(d)).sum() / n;
}
}  // namespace

SfrTrainResult train_sfr(const Config& cfg, const SfrTrainOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  const SfrConfig& c = cfg.sfr;
  const int64_t total_steps = opt.steps > 0 ? opt.steps : c.steps;
  const int batch = int(c.batch);
  if (opt.model_path.empty()) throw Error("train sfr: no output model path");
  const int64_t log_every = std::max<int64_t>(1, opt.log_every);
  // Checkpoints fall on log rows, so a resumed run writes the same curve as an uninterrupted one.
  const int64_t ckpt_every = std::max<int64_t>(1, opt.checkpoint_every / log_every) * log_every;

  const auto train_paths = load_sensed_paths(opt.data_dir, "train", cfg, opt.seed);
  const auto test_paths = load_sensed_paths(opt.data_dir, "test", cfg, opt.seed);
  if (test_paths.empty()) throw Error("train sfr: " + opt.data_dir + " has no test split (needed for the metrics)");

  const SfrShape shape = SfrShape::from_config(cfg);
  Rng init_rng = Rng::stream(opt.seed, "sfr-init");
  Rng data_rng = Rng::stream(opt.seed, "sfr-data");
  SfrModel model(shape, init_rng);
  if (!opt.init_model.empty()) {
    SfrModel init = SfrModel::load(opt.init_model);
    const SfrShape& is = init.shape();
    // The weights do not depend on T: a model may be fine-tuned for another window length.
    if (is.horizon != shape.horizon || is.layers != shape.layers || is.hidden != shape.hidden ||
        is.input_scale_mm != shape.input_scale_mm || init.velocity_scale_mm() != model.velocity_scale_mm())
      throw Error("train sfr: --init " + opt.init_model + " has another shape or scaling than the [sfr] config (M " +
                  std::to_string(is.horizon) + ", " + std::to_string(is.layers) + " x " + std::to_string(is.hidden) +
                  ", input scale " + std::to_string(is.input_scale_mm) + " mm)");
    model.net().params().copy_from(init.net().params());
  }
  nn::Adam<float> adam(model.net().params(), {.lr = c.lr, .max_grad_norm = 1.0});
  const SfrWindowSampler train_windows(train_paths, model, cfg);
  const SfrWindowSampler test_windows(test_paths, model, cfg);
  const double lo = cfg.channel.train_psnr_lo_db, hi = cfg.channel.train_psnr_hi_db;
  const int long_window = int(std::min<int64_t>(c.long_window_slots, 100000));

  // A fixed validation batch from the test split.
  MatXf val_x, val_y, val_w, x, y, w, grad;
  {
    Rng val_rng = Rng::stream(opt.seed, "sfr-val");
    test_windows.sample(128, shape.history, lo, hi, val_rng, val_x, val_y, &val_w);
  }
  auto val_mse = [&] { return double(weighted_mse(model.net().forward(val_x, 128), val_y, val_w, nullptr)); };

  LossLog log{{"step", "train_mse", "val_mse"}, {}};
  const ResumableRun run(
      checkpoint_path(opt.model_path), "isc3 sfr checkpoint",
      {{"seed", double(opt.seed)}, {"sfr.batch", double(batch)}, {"sfr.lr", c.lr}, {"sfr.velocity_scale_mm", c.velocity_scale_mm},
       {"sfr.history", double(shape.history)}, {"sfr.horizon", double(shape.horizon)}, {"sfr.layers", double(shape.layers)},
       {"sfr.hidden", double(shape.hidden)}, {"sfr.input_scale_mm", shape.input_scale_mm},
       {"sfr.long_window_slots", double(long_window)}, {"channel.train_psnr_lo_db", lo}, {"channel.train_psnr_hi_db", hi},
       {"steps", double(total_steps)}, {"sfr.anchor_weight_mm", c.anchor_weight_mm},
       {"sfr.closed_loop_fraction", c.closed_loop_fraction},
       {"init model (name hash)", double(std::hash<std::string>{}(opt.init_model) % 1000003)}});
  int64_t step = 0;
  double acc_sum = 0, acc_n = 0;
  SfrTrainResult res;
  if (const auto in = run.open(opt.resume)) {
    model.net().params().load_from(*in, "net.");
    adam.load_from(*in, "adam.");
    const auto counters = get_values(*in, "counters", 3);
    step = int64_t(counters[0]);
    acc_sum = counters[1];
    acc_n = counters[2];
    get_rng(*in, "data_rng", data_rng);
    log.load_from(*in);
    res.resumed_from = step;
    std::fprintf(stderr, "train sfr: resumed from %s at step %lld\n", run.path().c_str(), (long long)step);
  }
  auto write_checkpoint = [&] {
    run.write([&](nn::TensorFileWriter& out) {
      model.net().params().save_into(out, "net.");
      adam.save_into(out, "adam.");
      put_values(out, "counters", {double(step), acc_sum, acc_n});
      put_rng(out, "data_rng", data_rng);
      log.save_into(out);
    });
    log.write_csv(loss_csv_path(opt.model_path));
  };

  Progress progress("train sfr", total_steps, "steps");
  int64_t run_steps = 0, run_sequences = 0;
  double last_val = log.rows.empty() ? 0 : log.rows.back()[2];
  const auto t_loop = std::chrono::steady_clock::now();
  while (step < total_steps) {
    int window = shape.history;
    if (long_window > shape.history && data_rng.bernoulli(0.5))
      window = shape.history + int(data_rng.below(uint64_t(long_window - shape.history + 1)));
    train_windows.sample(batch, window, lo, hi, data_rng, x, y, &w);
    const float loss = weighted_mse(model.net().forward(x, batch), y, w, &grad);
    model.net().params().zero_grad();
    model.net().backward(grad);
    adam.step(model.net().params());
    acc_sum += double(loss);
    acc_n += 1;
    ++step;
    ++run_steps;
    run_sequences += batch;
    if (step % log_every == 0 || step == total_steps) {
      last_val = val_mse();
      log.rows.push_back({double(step), acc_sum / acc_n, last_val});
      acc_sum = acc_n = 0;
    }
    char extra[80];
    std::snprintf(extra, sizeof extra, "mse %.4f val %.4f", log.rows.empty() ? double(loss) : log.rows.back()[1], last_val);
    progress.update(step, extra);
    if (step % ckpt_every == 0 && step < total_steps) write_checkpoint();
    if (opt.stop_after > 0 && run_steps >= opt.stop_after && step < total_steps) {
      if (step % ckpt_every != 0) write_checkpoint();
      res.steps_done = step;
      res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      return res;
    }
  }
  res.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
  progress.finish();
  model.save(opt.model_path);
  log.write_csv(loss_csv_path(opt.model_path));
  run.remove();
  res.finished = true;
  res.steps_done = step;
  res.sequences_per_s = res.train_seconds > 0 ? double(run_sequences) / res.train_seconds : 0;
  if (!log.rows.empty()) {
    res.final_train_mse = log.rows.back()[1];
    res.final_val_mse = log.rows.back()[2];
  }
  if (opt.evaluate) {
    SfrEvalOptions eo;
    eo.anchors_per_path = opt.eval_anchors_per_path;
    res.table = evaluate_sfr(std::make_shared<const SfrModel>(model), test_paths, train_paths, cfg, eo);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace isc3
