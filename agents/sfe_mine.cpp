#include "agents/sfe_mine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include "agents/resumable_run.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/progress.hpp"

namespace isc3 {

namespace {

constexpr const char* kSfeKind = "isc3 sfe mine";
constexpr double kMaxExponent = 60.0;  // e^T is evaluated with T clamped here (float range safety)

double log_mean_exp(const float* t, Eigen::Index n) {
  double mx = -1e300;
  for (Eigen::Index k = 0; k < n; ++k) mx = std::max(mx, double(t[k]));
  double s = 0;
  for (Eigen::Index k = 0; k < n; ++k) s += std::exp(double(t[k]) - mx);
  return mx + std::log(s / double(n));
}

std::vector<int> mine_sizes(int dim) { return {2 * dim, 64, 128, 128, 64, 1}; }

}  // namespace

// ------------------------------------------------------------------------------------------------
Mine::Mine(int dim, Rng& init_rng, nn::AdamOptions adam, double ema_weight)
    : dim_(dim),
      net_(mine_sizes(dim), nn::Activation::Relu, nn::Activation::Identity, init_rng),
      adam_(net_.params(), adam),
      ema_weight_(ema_weight) {
  if (dim <= 0) throw Error("mine: dimension must be positive, got " + std::to_string(dim));
  if (!(ema_weight > 0 && ema_weight <= 1)) throw Error("mine: ema weight must be in (0, 1], got " + std::to_string(ema_weight));
}

double Mine::train_step(const MatXf& x, const MatXf& z, Rng& rng) {
  const Eigen::Index B = x.cols();
  if (x.rows() != dim_ || z.rows() != dim_ || z.cols() != B || B < 2)
    throw Error("mine: batches must be (" + std::to_string(dim_) + " x B), B >= 2, got x " + std::to_string(x.rows()) +
                "x" + std::to_string(x.cols()) + ", z " + std::to_string(z.rows()) + "x" + std::to_string(z.cols()));
  // One forward over [joint | marginal]: columns 0..B-1 are the pairs, B..2B-1 the shuffled pairing.
  perm_.resize(size_t(B));
  std::iota(perm_.begin(), perm_.end(), Eigen::Index{0});
  std::shuffle(perm_.begin(), perm_.end(), rng);
  xz_.resize(2 * dim_, 2 * B);
  xz_.topLeftCorner(dim_, B) = x;
  xz_.bottomLeftCorner(dim_, B) = z;
  xz_.topRightCorner(dim_, B) = x;
  for (Eigen::Index j = 0; j < B; ++j) xz_.block(dim_, B + j, dim_, 1) = z.col(perm_[size_t(j)]);
  const MatXf& t = net_.forward(xz_);

  double joint_mean = 0;
  for (Eigen::Index j = 0; j < B; ++j) joint_mean += t(0, j);
  joint_mean /= double(B);
  double e_bar = 0;
  for (Eigen::Index j = 0; j < B; ++j) e_bar += std::exp(std::min(double(t(0, B + j)), kMaxExponent));
  e_bar /= double(B);
  ema_ = (1.0 - ema_weight_) * ema_ + ema_weight_ * e_bar;

  // Loss L = −(mean_joint T − mean_marg e^T / ē₀): its gradient is the bias-corrected DV gradient.
  dy_.resize(1, 2 * B);
  for (Eigen::Index j = 0; j < B; ++j) {
    dy_(0, j) = float(-1.0 / double(B));
    dy_(0, B + j) = float(std::exp(std::min(double(t(0, B + j)), kMaxExponent)) / (double(B) * ema_));
  }
  const double bound = joint_mean - std::log(e_bar);
  net_.params().zero_grad();
  net_.backward(dy_);
  adam_.step(net_.params());
  return bound;
}

MatXf Mine::statistic(const MatXf& x, const MatXf& z) {
  MatXf xz(2 * dim_, x.cols());
  xz.topRows(dim_) = x;
  xz.bottomRows(dim_) = z;
  return net_.forward(xz);
}

double Mine::log_mean_exp_marginal(const MatXf& x, const MatXf& z, Rng& rng, int shuffles) {
  const Eigen::Index B = x.cols();
  std::vector<Eigen::Index> perm{};
  perm.resize(size_t(B));
  std::vector<float> all;
  all.reserve(size_t(B) * size_t(shuffles));
  MatXf zs(dim_, B);
  for (int s = 0; s < shuffles; ++s) {
    std::iota(perm.begin(), perm.end(), Eigen::Index{0});
    std::shuffle(perm.begin(), perm.end(), rng);
    for (Eigen::Index j = 0; j < B; ++j) zs.col(j) = z.col(perm[size_t(j)]);
    const MatXf t = statistic(x, zs);
    all.insert(all.end(), t.data(), t.data() + B);
  }
  return log_mean_exp(all.data(), Eigen::Index(all.size()));
}

double Mine::dv_bound(const MatXf& x, const MatXf& z, Rng& rng, int shuffles) {
  const MatXf t = statistic(x, z);
  return double(t.mean()) - log_mean_exp_marginal(x, z, rng, shuffles);
}

// ------------------------------------------------------------------------------------------------
VelocityPairSampler::VelocityPairSampler(const std::vector<std::vector<Eigen::Vector3d>>& v, double scale_mm,
                                         int max_lag_slots)
    : v_(&v), scale_(scale_mm), max_lag_(max_lag_slots) {
  if (max_lag_slots < 1) throw Error("sfe: max_lag_slots must be >= 1, got " + std::to_string(max_lag_slots));
  double total = 0;
  for (const auto& traj : v) {
    total += double(std::max<long>(0, long(traj.size()) - max_lag_slots));
    cum_len_.push_back(total);
  }
  if (total <= 0)
    throw Error("sfe: the trajectories are too short for pairs " + std::to_string(max_lag_slots) +
                " slots apart (need more than " + std::to_string(max_lag_slots + 1) + " samples)");
}

void VelocityPairSampler::sample(int batch, Rng& rng, MatXf& x, MatXf& z, int lag_slots) const {
  x.resize(3, batch);
  z.resize(3, batch);
  const double log_max = std::log(double(max_lag_) + 1.0);
  for (int j = 0; j < batch; ++j) {
    const double u = rng.uniform() * cum_len_.back();
    const size_t k = size_t(std::upper_bound(cum_len_.begin(), cum_len_.end(), u) - cum_len_.begin());
    const auto& traj = (*v_)[std::min(k, v_->size() - 1)];
    // τ log-uniform: floor(exp(U(0, log(max+1)))) in [1, max].
    const int lag = lag_slots > 0 ? lag_slots : std::clamp(int(std::exp(rng.uniform() * log_max)), 1, max_lag_);
    // i in [max_lag, n): the same range for every lag, so lags differ only in what they pair.
    const size_t i = size_t(max_lag_) + size_t(rng.below(uint64_t(traj.size() - size_t(max_lag_))));
    x.col(j) = (traj[i] / scale_).cast<float>();
    z.col(j) = (traj[i - size_t(lag)] / scale_).cast<float>();
  }
}

// ------------------------------------------------------------------------------------------------
MineExtractor::MineExtractor(nn::Mlp<float> net, double velocity_scale_mm, double log_norm)
    : net_(std::make_shared<const nn::Mlp<float>>(std::move(net))),
      buffers_(net_->make_buffers()),
      scale_(velocity_scale_mm),
      log_norm_(log_norm),
      in_(net_->in_size()) {
  if (net_->in_size() != 6 || net_->out_size() != 1)
    throw Error("sfe: the MINE network must have 6 inputs and 1 output, got " + net_->description());
}

double MineExtractor::statistic(const Eigen::Vector3d& v_now_mm, const Eigen::Vector3d& v_sent_mm) {
  in_.head(3) = (v_now_mm / scale_).cast<float>();
  in_.tail(3) = (v_sent_mm / scale_).cast<float>();
  return double(net_->infer(in_, buffers_)(0)) - log_norm_;
}

void save_sfe_model(const std::string& path, const Mine& mine, const SfeModel& meta) {
  nn::TensorFileWriter out(std::string(kSfeKind) + " " + mine.net().description() +
                           " scale_mm=" + std::to_string(meta.velocity_scale_mm));
  mine.net().params().save_into(out, "net.");
  put_values(out, "meta", {double(meta.dim), meta.velocity_scale_mm, meta.log_norm, double(meta.max_lag_slots)});
  out.write(path);
}

std::unique_ptr<MineExtractor> load_mine_extractor(const std::string& path) {
  const nn::TensorFileReader in(path);
  if (in.description().rfind(kSfeKind, 0) != 0)
    throw Error(path + ": not an SFE (MINE) model file (it holds: " + in.description() + ")");
  const std::vector<double> meta = get_values(in, "meta", 4);
  if (meta[0] != 3) throw Error(path + ": SFE model for " + std::to_string(meta[0]) + "-d features, expected 3");
  if (!(meta[1] > 0) || !std::isfinite(meta[2])) throw Error(path + ": SFE model has a bad scale or normaliser");
  Rng unused(0);
  nn::Mlp<float> net(mine_sizes(3), nn::Activation::Relu, nn::Activation::Identity, unused);
  net.params().load_from(in, "net.");
  return std::make_unique<MineExtractor>(std::move(net), meta[1], meta[2]);
}

// ------------------------------------------------------------------------------------------------
SfeTrainResult train_sfe(const Config& cfg, const SfeTrainOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  const SfeConfig& c = cfg.sfe;
  const int64_t total_steps = opt.steps > 0 ? opt.steps : c.steps;
  const int batch = int(c.batch);
  const int max_lag = int(c.max_lag_slots);
  if (opt.model_path.empty()) throw Error("train sfe: no output model path");

  const auto train_paths = load_sensed_paths(opt.data_dir, "train", cfg, opt.seed);
  const auto test_paths = load_sensed_paths(opt.data_dir, "test", cfg, opt.seed);
  std::vector<std::vector<Eigen::Vector3d>> train_v, test_v;
  for (const auto& p : train_paths) train_v.push_back(velocities_mm(p));
  for (const auto& p : test_paths) test_v.push_back(velocities_mm(p));
  if (test_v.empty()) throw Error("train sfe: " + opt.data_dir + " has no test split (needed for the metrics)");
  const VelocityPairSampler train_pairs(train_v, c.velocity_scale_mm, max_lag);
  const VelocityPairSampler test_pairs(test_v, c.velocity_scale_mm, max_lag);

  Rng init_rng = Rng::stream(opt.seed, "sfe-init");
  Rng data_rng = Rng::stream(opt.seed, "sfe-data");
  Mine mine(3, init_rng, {.lr = c.lr}, c.ema_gamma);
  LossLog log{{"step", "dv_bound_nats", "ema_e"}, {}};

  // A checkpoint fits this run when the settings that shape the result are the same.
  const ResumableRun run(checkpoint_path(opt.model_path), "isc3 sfe checkpoint",
                         {{"seed", double(opt.seed)}, {"sfe.batch", double(batch)}, {"sfe.lr", c.lr},
                          {"sfe.ema_gamma", c.ema_gamma}, {"sfe.velocity_scale_mm", c.velocity_scale_mm},
                          {"sfe.max_lag_slots", double(max_lag)}, {"steps", double(total_steps)}});
  int64_t step = 0;
  SfeTrainResult res;
  if (const auto in = run.open(opt.resume)) {
    mine.net().params().load_from(*in, "net.");
    mine.adam().load_from(*in, "adam.");
    const auto counters = get_values(*in, "counters", 2);
    step = int64_t(counters[0]);
    mine.set_ema(counters[1]);
    get_rng(*in, "data_rng", data_rng);
    log.load_from(*in);
    res.resumed_from = step;
    if (!opt.quiet) std::fprintf(stderr, "train sfe: resumed from %s at step %lld\n", run.path().c_str(), (long long)step);
  }
  auto write_checkpoint = [&] {
    run.write([&](nn::TensorFileWriter& out) {
      mine.net().params().save_into(out, "net.");
      mine.adam().save_into(out, "adam.");
      put_values(out, "counters", {double(step), mine.ema()});
      put_rng(out, "data_rng", data_rng);
      log.save_into(out);
    });
    log.write_csv(loss_csv_path(opt.model_path));
  };

  Progress progress("train sfe", total_steps, "steps");
  MatXf x, z;
  double smooth = 0;
  int64_t run_steps = 0;
  const auto t_loop = std::chrono::steady_clock::now();
  while (step < total_steps) {
    train_pairs.sample(batch, data_rng, x, z);
    const double bound = mine.train_step(x, z, data_rng);
    smooth = run_steps == 0 && step == 0 ? bound : 0.98 * smooth + 0.02 * bound;
    ++step;
    ++run_steps;
    if (step % 10 == 0 || step == total_steps) log.rows.push_back({double(step), bound, mine.ema()});
    char extra[64];
    std::snprintf(extra, sizeof extra, "DV %.3f nats", smooth);
    progress.update(step, extra);
    if (step % opt.checkpoint_every == 0 || step == total_steps) write_checkpoint();
    if (opt.stop_after > 0 && run_steps >= opt.stop_after && step < total_steps) {
      if (step % opt.checkpoint_every != 0) write_checkpoint();
      res.steps_done = step;
      res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      return res;
    }
  }
  const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
  progress.finish();

  // Metrics and the normaliser, on fixed evaluation streams (independent of the training draws).
  Rng eval_rng = Rng::stream(opt.seed, "sfe-eval");
  const int n_eval = 20000;
  train_pairs.sample(n_eval, eval_rng, x, z);
  res.log_norm = mine.log_mean_exp_marginal(x, z, eval_rng, 4);
  res.train_mi = double(mine.statistic(x, z).mean()) - res.log_norm;
  test_pairs.sample(n_eval, eval_rng, x, z);
  res.test_mi = mine.dv_bound(x, z, eval_rng, 4);
  for (int lag : {1, 2, 5, 10, 20, 40, 80, 120}) {
    if (lag > max_lag) break;
    test_pairs.sample(n_eval / 4, eval_rng, x, z, lag);
    res.lags.push_back(lag);
    res.lag_mi.push_back(mine.dv_bound(x, z, eval_rng, 4));
    res.lag_mean_m.push_back(double(mine.statistic(x, z).mean()) - res.log_norm);
  }
  save_sfe_model(opt.model_path, mine, {3, c.velocity_scale_mm, res.log_norm, max_lag});
  log.write_csv(loss_csv_path(opt.model_path));
  run.remove();
  res.finished = true;
  res.steps_done = step;
  res.pairs_per_s = run_steps > 0 ? double(run_steps) * batch / loop_s : 0;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace isc3
