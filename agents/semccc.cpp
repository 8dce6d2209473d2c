#include "agents/semccc.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

namespace isc3 {

namespace {
constexpr double kInputClip = 5.0;  // normalised inputs are clipped: noise at 10 dB is 300× the motion

Eigen::MatrixXd randn(int r, int c, double sd, Rng& rng) {
  Eigen::MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = sd * rng.normal();
  return m;
}

nlohmann::json mat_json(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    std::vector<double> row(size_t(m.cols()));
    for (int k = 0; k < m.cols(); ++k) row[size_t(k)] = m(i, k);
    j.push_back(row);
  }
  return j;
}

Eigen::MatrixXd json_mat(const nlohmann::json& j, int rows, int cols, const std::string& where) {
  if (!j.is_array() || int(j.size()) != rows) throw Error(where + ": expected " + std::to_string(rows) + " rows");
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    const auto& r = j[size_t(i)];
    if (!r.is_array() || int(r.size()) != cols) throw Error(where + ": row " + std::to_string(i) + " must have " + std::to_string(cols) + " values");
    for (int k = 0; k < cols; ++k) {
      const double v = r[size_t(k)].get<double>();
      if (!std::isfinite(v)) throw Error(where + ": non-finite value");
      m(i, k) = v;
    }
  }
  return m;
}
}  // namespace

// ---------------------------------------------------------------- model

void KoopmanAE::init(uint64_t seed) {
  Rng rng = Rng::stream(seed, "semccc-init");
  const int in = 3 * window;
  W1 = randn(hidden, in, 1.0 / std::sqrt(double(in)), rng);
  b1 = Eigen::VectorXd::Zero(hidden);
  W2 = randn(latent, hidden, 1.0 / std::sqrt(double(hidden)), rng);
  b2 = Eigen::VectorXd::Zero(latent);
  K = 0.9 * Eigen::MatrixXd::Identity(latent, latent) + randn(latent, latent, 0.01, rng);
  C = randn(3, latent, 1.0 / std::sqrt(double(latent)), rng);
}

Eigen::VectorXd KoopmanAE::encode(const Eigen::VectorXd& w) const {
  const Eigen::VectorXd h = (W1 * w + b1).array().tanh().matrix();
  return W2 * h + b2;
}

double KoopmanAE::loss_and_grad(const Eigen::MatrixXd& X, const std::vector<Eigen::MatrixXd>& Y, Grad* g) const {
  const int J = int(Y.size()) - 1;
  const double B = double(X.cols());
  const Eigen::MatrixXd H = ((W1 * X).colwise() + b1).array().tanh().matrix();
  std::vector<Eigen::MatrixXd> Z(size_t(J + 1));
  Z[0] = (W2 * H).colwise() + b2;
  for (int j = 1; j <= J; ++j) Z[size_t(j)] = K * Z[size_t(j - 1)];
  double loss = 0;
  std::vector<Eigen::MatrixXd> dY(size_t(J + 1));
  const double norm = 1.0 / (double(J + 1) * B);
  for (int j = 0; j <= J; ++j) {
    const Eigen::MatrixXd r = C * Z[size_t(j)] - Y[size_t(j)];
    loss += r.squaredNorm() * norm;
    dY[size_t(j)] = 2.0 * norm * r;
  }
  if (!g) return loss;
  // Back through the rollout z_j = K z_{j-1}, y_j = C z_j.
  g->C = dY[size_t(J)] * Z[size_t(J)].transpose();
  g->K = Eigen::MatrixXd::Zero(latent, latent);
  Eigen::MatrixXd gZ = C.transpose() * dY[size_t(J)];
  for (int j = J; j >= 1; --j) {
    g->K += gZ * Z[size_t(j - 1)].transpose();
    gZ = K.transpose() * gZ + C.transpose() * dY[size_t(j - 1)];
    g->C += dY[size_t(j - 1)] * Z[size_t(j - 1)].transpose();
  }
  g->W2 = gZ * H.transpose();
  g->b2 = gZ.rowwise().sum();
  const Eigen::MatrixXd gPre = ((W2.transpose() * gZ).array() * (1.0 - H.array().square())).matrix();
  g->W1 = gPre * X.transpose();
  g->b1 = gPre.rowwise().sum();
  return loss;
}

std::string KoopmanAE::to_json() const {
  nlohmann::json j;
  j["format"] = "isc3-semccc 1";
  j["note"] = note;
  j["window"] = window;
  j["hidden"] = hidden;
  j["latent"] = latent;
  j["velocity_scale_mm"] = velocity_scale_mm;
  j["W1"] = mat_json(W1);
  j["b1"] = mat_json(b1);
  j["W2"] = mat_json(W2);
  j["b2"] = mat_json(b2);
  j["K"] = mat_json(K);
  j["C"] = mat_json(C);
  return j.dump() + "\n";
}

KoopmanAE KoopmanAE::from_json(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw Error(source + ": not JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "isc3-semccc 1")
    throw Error(source + ": not a SemCCC model (expected \"format\": \"isc3-semccc 1\")");
  KoopmanAE m;
  try {
    m.window = j.at("window").get<int>();
    m.hidden = j.at("hidden").get<int>();
    m.latent = j.at("latent").get<int>();
    m.velocity_scale_mm = j.at("velocity_scale_mm").get<double>();
    m.note = j.value("note", "");
    if (m.window < 1 || m.window > 64 || m.hidden < 1 || m.hidden > 1024 || m.latent < 1 || m.latent > 256)
      throw Error("window in [1, 64], hidden in [1, 1024], latent in [1, 256] expected");
    if (!(m.velocity_scale_mm > 0)) throw Error("velocity_scale_mm must be > 0");
    m.W1 = json_mat(j.at("W1"), m.hidden, 3 * m.window, "W1");
    m.b1 = json_mat(j.at("b1"), m.hidden, 1, "b1");
    m.W2 = json_mat(j.at("W2"), m.latent, m.hidden, "W2");
    m.b2 = json_mat(j.at("b2"), m.latent, 1, "b2");
    m.K = json_mat(j.at("K"), m.latent, m.latent, "K");
    m.C = json_mat(j.at("C"), 3, m.latent, "C");
  } catch (const std::exception& e) {
    throw Error(source + ": " + e.what());
  }
  return m;
}

void KoopmanAE::save(const std::string& path) const { write_file_atomic(path, to_json()); }
KoopmanAE KoopmanAE::load(const std::string& path) { return from_json(read_file(path, size_t(1) << 26), path); }

// ---------------------------------------------------------------- training

SemcccTrainResult train_semccc(const Config& cfg, const std::vector<Trajectory>& train, const SemcccTrainOptions& opt,
                               const std::function<void(int, int, double)>& progress) {
  if (train.empty()) throw Error("train semccc: no training trajectories");
  const int W = opt.window, J = opt.rollout;
  const TouchToPanda map(cfg.spaces);
  Rng rng = Rng::stream(opt.seed, "semccc-train");
  // Sensed Panda-space paths.
  std::vector<std::vector<Vec3>> paths;
  for (const auto& t : train) {
    if (long(t.size()) < W + J + 2) continue;
    std::vector<Vec3> p;
    p.reserve(t.size());
    for (const auto& x : t.pos_mm) p.push_back(map.map(sense(to_vec(x), cfg.sensing.sigma_s_mm, rng)));
    paths.push_back(std::move(p));
  }
  if (paths.empty()) throw Error("train semccc: every trajectory is shorter than window + rollout");

  SemcccTrainResult res;
  KoopmanAE& m = res.model;
  m.window = W;
  m.hidden = opt.hidden;
  m.latent = opt.latent;
  m.velocity_scale_mm = 1.0;
  m.init(opt.seed);
  const double range2 = panda_range_sq_mm2(cfg.spaces);

  auto batch = [&](Rng& r, Eigen::MatrixXd& X, std::vector<Eigen::MatrixXd>& Y) {
    const int B = opt.batch;
    X.resize(3 * W, B);
    Y.assign(size_t(J + 1), Eigen::MatrixXd(3, B));
    for (int b = 0; b < B; ++b) {
      const auto& p = paths[r.below(paths.size())];
      // Window velocities at t-W+1..t need positions t-W..t; targets v_t..v_{t+J}.
      const size_t t = size_t(W) + r.below(p.size() - size_t(W) - size_t(J));
      double sigma_c = 0;
      if (r.uniform() >= opt.clean_fraction)
        sigma_c = std::sqrt(channel_sigma2(sigma2_from_psnr(r.uniform(opt.psnr_lo_db, opt.psnr_hi_db), range2), cfg.sensing.sigma_s_mm));
      Vec3 prev = p[t - size_t(W)] + sigma_c * Vec3(r.normal(), r.normal(), r.normal());
      for (int k = 0; k < W; ++k) {
        const Vec3 cur = p[t - size_t(W) + size_t(k) + 1] + sigma_c * Vec3(r.normal(), r.normal(), r.normal());
        X.block(3 * k, b, 3, 1) = ((cur - prev) / m.velocity_scale_mm).cwiseMax(-kInputClip).cwiseMin(kInputClip);
        prev = cur;
      }
      for (int j = 0; j <= J; ++j) Y[size_t(j)].col(b) = (p[t + size_t(j)] - p[t + size_t(j) - 1]) / m.velocity_scale_mm;
    }
  };

  // Adam over the six parameter blocks.
  struct Slot { Eigen::MatrixXd* p; Eigen::MatrixXd m, v; };
  Eigen::MatrixXd b1 = m.b1, b2 = m.b2;
  std::vector<Slot> slots;
  for (Eigen::MatrixXd* p : {&m.W1, &b1, &m.W2, &b2, &m.K, &m.C})
    slots.push_back({p, Eigen::MatrixXd::Zero(p->rows(), p->cols()), Eigen::MatrixXd::Zero(p->rows(), p->cols())});
  const double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  Eigen::MatrixXd X;
  std::vector<Eigen::MatrixXd> Y;
  double running = 0;
  for (int step = 1; step <= opt.steps; ++step) {
    m.b1 = b1.col(0);
    m.b2 = b2.col(0);
    batch(rng, X, Y);
    KoopmanAE::Grad g;
    const double loss = m.loss_and_grad(X, Y, &g);
    running = step == 1 ? loss : 0.98 * running + 0.02 * loss;
    const Eigen::MatrixXd gb1 = g.b1, gb2 = g.b2;
    const Eigen::MatrixXd* grads[] = {&g.W1, &gb1, &g.W2, &gb2, &g.K, &g.C};
    const double lr = opt.lr * (step > opt.steps * 3 / 4 ? 0.3 : 1.0);
    for (size_t s = 0; s < slots.size(); ++s) {
      auto& sl = slots[s];
      sl.m = beta1 * sl.m + (1 - beta1) * *grads[s];
      sl.v = beta2 * sl.v + (1 - beta2) * grads[s]->cwiseAbs2();
      const double c1 = 1 - std::pow(beta1, step), c2 = 1 - std::pow(beta2, step);
      *sl.p -= (lr * (sl.m / c1).array() / ((sl.v / c2).array().sqrt() + eps)).matrix();
    }
    if (step % 100 == 0) res.loss_curve.push_back(running);
    if (progress && (step % 100 == 0 || step == opt.steps)) progress(step, opt.steps, running);
  }
  m.b1 = b1.col(0);
  m.b2 = b2.col(0);
  // Reference: the zero (hold) predictor's loss on a fresh batch.
  Rng eval_rng = Rng::stream(opt.seed, "semccc-eval");
  batch(eval_rng, X, Y);
  double hold = 0;
  for (const auto& y : Y) hold += y.squaredNorm() / (double(J + 1) * double(X.cols()));
  res.hold_loss = hold;
  std::ostringstream note;
  note << "trained on " << paths.size() << " trajectories, seed " << opt.seed << ", " << opt.steps << " steps of "
       << opt.batch << ", window " << W << ", rollout " << J << ", final loss " << running << " (hold " << hold << ")";
  m.note = note.str();
  return res;
}

// ---------------------------------------------------------------- Rx predictor

KoopmanPredictor::KoopmanPredictor(std::shared_ptr<const KoopmanAE> m, long horizon_slots)
    : m_(std::move(m)), horizon_(horizon_slots) {}

void KoopmanPredictor::reset(const Vec3mm& x0) {
  x_ = x0;
  v_.setZero();
  window_ = Eigen::VectorXd::Zero(3 * m_->window);
  z_ = m_->K * m_->encode(window_);
  since_ = 0;
}

void KoopmanPredictor::push_velocity(const Vec3mm& v) {
  const int n = 3 * m_->window;
  window_.head(n - 3) = window_.tail(n - 3).eval();
  window_.tail(3) = (v / m_->velocity_scale_mm).cwiseMax(-kInputClip).cwiseMin(kInputClip);
}

Vec3mm KoopmanPredictor::peek() const {
  if (since_ >= horizon_) return x_;
  return x_ + m_->velocity_scale_mm * (m_->C * z_);
}

Vec3mm KoopmanPredictor::advance(const std::optional<Vec3mm>& rx, double) {
  if (rx) {
    push_velocity(*rx - x_);
    x_ = *rx;
    z_ = m_->K * m_->encode(window_);  // latent of the next slot
    since_ = 0;
    v_ = m_->velocity_scale_mm * (m_->C * z_);
    return x_;
  }
  if (since_ < horizon_) {
    const Vec3mm v = m_->velocity_scale_mm * (m_->C * z_);
    x_ += v;
    z_ = m_->K * z_;
    v_ = m_->velocity_scale_mm * (m_->C * z_);
  } else {
    v_.setZero();
  }
  ++since_;
  return x_;
}

}  // namespace isc3

namespace isc3 {

std::string semccc_model_card(const SemcccTrainResult& r, const SemcccTrainOptions& opt, const std::string& data_dir,
                              size_t train_trajectories, const std::string& model_file, uint64_t seed) {
  std::ostringstream md;
  md << "# SemCCC Koopman autoencoder (" << std::filesystem::path(model_file).filename().string() << ")\n\n"
     << "After Girgis et al., 2024 (semantic communication and control co-design); see docs/baselines.md.\n\n"
     << "- Data: " << data_dir << " (train split, " << train_trajectories << " trajectories)\n"
     << "- Command: `isc3 train semccc --data " << data_dir << " --out " << model_file << " --seed " << seed << "`\n"
     << "- Architecture: window " << opt.window << " velocities -> tanh " << opt.hidden << " -> latent " << opt.latent
     << " (linear), Koopman K " << opt.latent << "x" << opt.latent << ", linear decoder to 3 velocities; rollout "
     << opt.rollout << " slots\n- Training: Adam lr " << opt.lr << ", " << opt.steps << " steps of " << opt.batch
     << " windows, status noise PSNR uniform " << opt.psnr_lo_db << "-" << opt.psnr_hi_db << " dB on "
     << int((1 - opt.clean_fraction) * 100) << " % of windows\n"
     << "- Result: " << r.model.note << "\n- Loss every 100 steps: ";
  for (size_t i = 0; i < r.loss_curve.size(); i += std::max<size_t>(1, r.loss_curve.size() / 10)) md << r.loss_curve[i] << " ";
  md << "\n";
  return md.str();
}

}  // namespace isc3
