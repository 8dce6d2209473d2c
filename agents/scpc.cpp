#include "agents/scpc.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"

namespace isc3 {

// ---------------------------------------------------------------- model

const ScpcBin& ScpcModel::bin_for_psnr(double psnr_db) const {
  if (bins.empty()) throw Error("scpc: the model has no PSNR bins");
  const ScpcBin* best = &bins.front();
  for (const auto& b : bins)
    if (std::abs(b.psnr_db - psnr_db) < std::abs(best->psnr_db - psnr_db)) best = &b;
  return *best;
}

const ScpcBin& ScpcModel::bin_for_sigma2(double sigma2_mm2) const {
  return bin_for_psnr(psnr_from_sigma2(std::max(sigma2_mm2, 1e-12)));
}

std::string ScpcModel::to_json() const {
  nlohmann::json j;
  j["format"] = "isc3-scpc 1";
  j["note"] = note;
  for (const auto& b : bins)
    j["bins"].push_back({{"psnr_db", b.psnr_db}, {"interval_slots", b.interval_slots}, {"horizon_slots", b.horizon_slots},
                         {"ar", b.ar}, {"recon_error_mm", b.recon_error_mm}});
  return j.dump(1) + "\n";
}

ScpcModel ScpcModel::from_json(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw Error(source + ": not JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "isc3-scpc 1")
    throw Error(source + ": not an SCPC model (expected \"format\": \"isc3-scpc 1\")");
  ScpcModel m;
  m.note = j.value("note", "");
  if (!j.contains("bins") || !j["bins"].is_array() || j["bins"].empty()) throw Error(source + ": \"bins\" must be a non-empty array");
  int i = 0;
  for (const auto& jb : j["bins"]) {
    const std::string where = source + ": bins[" + std::to_string(i++) + "]";
    try {
      ScpcBin b;
      b.psnr_db = jb.at("psnr_db").get<double>();
      b.interval_slots = jb.at("interval_slots").get<long>();
      b.horizon_slots = jb.at("horizon_slots").get<long>();
      b.ar = jb.at("ar").get<std::vector<double>>();
      b.recon_error_mm = jb.value("recon_error_mm", 0.0);
      if (b.interval_slots < 1 || b.interval_slots > 1000) throw Error("interval_slots must be in [1, 1000]");
      if (b.horizon_slots < 0 || b.horizon_slots > 10000) throw Error("horizon_slots must be in [0, 10000]");
      if (b.ar.size() > 16) throw Error("at most 16 AR coefficients");
      for (double c : b.ar)
        if (!std::isfinite(c) || std::abs(c) > 10) throw Error("AR coefficients must be finite and within [-10, 10]");
      m.bins.push_back(std::move(b));
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    } catch (const std::exception& e) {
      throw Error(where + ": " + e.what());
    }
  }
  std::sort(m.bins.begin(), m.bins.end(), [](const ScpcBin& a, const ScpcBin& b) { return a.psnr_db < b.psnr_db; });
  return m;
}

void ScpcModel::save(const std::string& path) const { write_file_atomic(path, to_json()); }
ScpcModel ScpcModel::load(const std::string& path) { return from_json(read_file(path, size_t(1) << 24), path); }

// ---------------------------------------------------------------- training

namespace {

// The sample velocities u_k = (r_k − r_{k−1}) / S of a received sequence (u_0 = 0).
std::vector<Vec3> sample_velocities(const std::vector<Vec3>& r, long S) {
  std::vector<Vec3> u(r.size(), Vec3::Zero());
  for (size_t k = 1; k < r.size(); ++k) u[k] = (r[k] - r[k - 1]) / double(S);
  return u;
}

Vec3 ar_predict(const std::vector<Vec3>& u, size_t k, const std::vector<double>& w) {
  // Prediction of u_{k+1} from u_k, u_{k-1}, ...
  Vec3 p = Vec3::Zero();
  for (size_t l = 0; l < w.size() && l <= k; ++l) p += w[l] * u[k - l];
  return p;
}

}  // namespace

ScpcModel train_scpc(const Config& cfg, const std::vector<Trajectory>& train, const ScpcTrainOptions& opt,
                     const std::function<void(int, int)>& progress) {
  if (train.empty()) throw Error("train scpc: no training trajectories");
  if (opt.lags < 0 || opt.lags > 16) throw Error("train scpc: lags must be in [0, 16]");
  const TouchToPanda map(cfg.spaces);
  const double range2 = panda_range_sq_mm2(cfg.spaces);
  ScpcModel model;
  const int total = int(opt.psnr_db.size());
  int done = 0;
  for (double psnr : opt.psnr_db) {
    const double sigma_c = std::sqrt(channel_sigma2(sigma2_from_psnr(psnr, range2), cfg.sensing.sigma_s_mm));
    // Sensed and received (every slot) paths; subsampling picks the received values at 0, S, 2S, ...
    std::vector<std::vector<Vec3>> sensed, received;
    for (size_t t = 0; t < train.size(); ++t)
      for (int d = 0; d < opt.noise_draws; ++d) {
        Rng rng = Rng::stream(opt.seed, "scpc-train", (uint64_t(t) << 8) + uint64_t(d) + (uint64_t(std::lround(psnr * 10)) << 32));
        std::vector<Vec3> s, r;
        s.reserve(train[t].size());
        r.reserve(train[t].size());
        for (const auto& p : train[t].pos_mm) {
          s.push_back(map.map(sense(to_vec(p), cfg.sensing.sigma_s_mm, rng)));
          r.push_back(s.back() + sigma_c * Vec3(rng.normal(), rng.normal(), rng.normal()));
        }
        sensed.push_back(std::move(s));
        received.push_back(std::move(r));
      }

    struct Candidate { long S, H; double err; std::vector<double> ar; };
    std::vector<Candidate> cands;
    for (long S : opt.intervals) {
      // Fit the AR predictor of the sample velocity for this S (ridge least squares, axes pooled).
      const int p = opt.lags;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(p, p);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(p);
      std::vector<std::vector<Vec3>> us;
      for (size_t n = 0; n < received.size(); ++n) {
        std::vector<Vec3> rs;
        for (size_t i = 0; i < received[n].size(); i += size_t(S)) rs.push_back(received[n][i]);
        us.push_back(sample_velocities(rs, S));
        const auto& u = us.back();
        for (size_t k = size_t(p); k + 1 < u.size(); ++k)
          for (int ax = 0; ax < 3; ++ax) {
            Eigen::VectorXd x(p);
            for (int l = 0; l < p; ++l) x[l] = u[k - size_t(l)][ax];
            A += x * x.transpose();
            b += x * u[k + 1][ax];
          }
      }
      std::vector<double> w(size_t(p), 0.0);
      if (p > 0 && A.trace() > 0) {
        const Eigen::MatrixXd reg = A + opt.ridge * (A.trace() / p) * Eigen::MatrixXd::Identity(p, p);
        const Eigen::VectorXd sol = reg.ldlt().solve(b);
        for (int l = 0; l < p; ++l) w[size_t(l)] = std::clamp(sol[l], -10.0, 10.0);
      }
      // Reconstruction error of each horizon.
      for (double f : opt.horizon_factors) {
        const long H = std::lround(f * double(S));
        if (std::any_of(cands.begin(), cands.end(), [&](const Candidate& c) { return c.S == S && c.H == H; })) continue;
        double sum = 0;
        long count = 0;
        for (size_t n = 0; n < received.size(); ++n) {
          const auto& u = us[n];
          const auto& s = sensed[n];
          for (size_t i = 0; i < s.size(); ++i) {
            const size_t k = i / size_t(S);
            const long since = long(i - k * size_t(S));
            const Vec3 v = ar_predict(u, k, w);
            const Vec3 x = received[n][k * size_t(S)] + v * double(std::min(since, H));
            sum += (x - s[i]).norm();
            ++count;
          }
        }
        cands.push_back({S, H, count ? sum / double(count) : 0.0, w});
      }
    }
    double best = 1e300;
    for (const auto& c : cands) best = std::min(best, c.err);
    // Lowest load (largest S) within the error requirement; ties to the lower error.
    const Candidate* pick = nullptr;
    for (const auto& c : cands) {
      if (c.err > (1 + opt.slack) * best) continue;
      if (!pick || c.S > pick->S || (c.S == pick->S && c.err < pick->err)) pick = &c;
    }
    model.bins.push_back({psnr, pick->S, pick->H, pick->ar, pick->err});
    if (progress) progress(++done, total);
  }
  std::ostringstream note;
  note << "trained on " << train.size() << " trajectories, seed " << opt.seed << ", lags " << opt.lags << ", slack "
       << opt.slack << ", " << opt.noise_draws << " noise draws per bin";
  model.note = note.str();
  return model;
}

// ---------------------------------------------------------------- Tx and Rx

int ScpcUpdate::act(const UpdateObs&, const TxView& tx) {
  const long S = m_->bin_for_sigma2(tx.sigma2_mm2).interval_slots;
  return (last_sent_slot_ < 0 || tx.slot - last_sent_slot_ >= S) ? 1 : 0;
}

void ScpcPredictor::reset(const Vec3mm& x0) {
  last_ = x0;
  vel_.clear();
  since_ = 0;
  have_one_ = false;
  bin_ = nullptr;
}

Vec3mm ScpcPredictor::predicted_velocity() const {
  if (!bin_) return Vec3mm::Zero();
  Vec3mm v = Vec3mm::Zero();
  for (size_t l = 0; l < bin_->ar.size() && l < vel_.size(); ++l) v += bin_->ar[l] * vel_[l];
  return v;
}

Vec3mm ScpcPredictor::peek() const {
  if (!bin_) return last_;
  const long ahead = std::min(since_ + 1, bin_->horizon_slots);
  return last_ + predicted_velocity() * double(ahead);
}

Vec3mm ScpcPredictor::advance(const std::optional<Vec3mm>& rx, double sigma2_mm2) {
  bin_ = &m_->bin_for_sigma2(sigma2_mm2);
  if (rx) {
    if (have_one_) {
      vel_.insert(vel_.begin(), (*rx - last_) / double(since_ + 1));
      if (vel_.size() > 16) vel_.pop_back();
    }
    last_ = *rx;
    have_one_ = true;
    since_ = 0;
    return last_;
  }
  const Vec3mm x = peek();
  ++since_;
  return x;
}

Vec3mm ScpcPredictor::velocity_mm() const {
  return (bin_ && since_ < bin_->horizon_slots) ? predicted_velocity() : Vec3mm::Zero();
}

}  // namespace isc3

namespace isc3 {

std::string scpc_model_card(const ScpcModel& m, const ScpcTrainOptions& opt, const std::string& data_dir,
                            size_t train_trajectories, const std::string& model_file, uint64_t seed) {
  std::ostringstream md;
  md << "# SCPC model (" << std::filesystem::path(model_file).filename().string() << ")\n\n"
     << "After Meng et al., JSAC 2023 (sampling, communication and prediction co-design); see docs/baselines.md.\n\n"
     << "- Data: " << data_dir << " (train split, " << train_trajectories << " trajectories)\n"
     << "- Command: `isc3 train scpc --data " << data_dir << " --out " << model_file << " --seed " << seed << "`\n"
     << "- " << m.note << "\n- Objective: the largest sampling interval S whose reconstruction error (mm, Rx value vs sensed"
     << " target, no robot) is within " << int(opt.slack * 100) << " % of the best (S, H) of the PSNR bin.\n\n"
     << "| PSNR dB | S (slots) | H (slots) | AR coefficients | reconstruction error mm |\n|---|---|---|---|---|\n";
  for (const auto& b : m.bins) {
    md << "| " << b.psnr_db << " | " << b.interval_slots << " | " << b.horizon_slots << " | ";
    for (size_t i = 0; i < b.ar.size(); ++i) md << (i ? ", " : "") << std::round(b.ar[i] * 1000) / 1000;
    md << " | " << std::round(b.recon_error_mm * 100) / 100 << " |\n";
  }
  return md.str();
}

}  // namespace isc3
