#include "envs/teleop_env.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "core/synth_operator.hpp"

namespace isc3 {

// ---------------------------------------------------------------- trajectory source

TrajectorySource::TrajectorySource(const Config& cfg, const std::string& spec) : cfg_(cfg) {
  if (spec.empty() || spec == "synthetic") {
    synthetic_ = true;
    return;
  }
  synthetic_ = false;
  namespace fs = std::filesystem;
  std::vector<std::string> paths;
  if (fs::is_directory(spec)) {
    for (const auto& e : fs::recursive_directory_iterator(spec))
      if (e.is_regular_file() && e.path().extension() == ".csv") paths.push_back(e.path().string());
    std::sort(paths.begin(), paths.end());
    if (paths.empty()) throw Error(spec + ": no .csv trajectory files in this directory");
  } else if (fs::is_regular_file(spec)) {
    paths.push_back(spec);
  } else {
    throw IoError("env.trajectories = \"" + spec + "\": not \"synthetic\", a CSV file or a directory");
  }
  for (const auto& p : paths) {
    files_.push_back(read_trajectory_at_rate(p, cfg.time.slot_hz));
  }
}

Trajectory TrajectorySource::segment(Rng& rng, long n) const {
  if (synthetic_) {
    const OperatorKind kind = parse_operator_kind(cfg_.op.kind);
    return synthesize_trajectory(cfg_, kind, n, rng.next_u64(), 0).recorded;
  }
  const Trajectory& t = files_[rng.below(files_.size())];
  const long len = static_cast<long>(t.size());
  if (len <= n) return t;
  const long start = static_cast<long>(rng.below(static_cast<uint64_t>(len - n + 1)));
  Trajectory s;
  s.reserve(static_cast<size_t>(n));
  for (long i = start; i < start + n; ++i) s.push(t.t_s[size_t(i)], t.pos_mm[size_t(i)]);
  return s;
}

// ---------------------------------------------------------------- environment

TeleopEnv::TeleopEnv(const Config& cfg, std::shared_ptr<const TrajectorySource> source, std::unique_ptr<Plant> plant)
    : cfg_(cfg),
      source_(source ? std::move(source) : std::make_shared<TrajectorySource>(cfg, cfg.env.trajectories)),
      plant_(plant ? std::move(plant) : make_panda_plant(cfg)),
      sfe_(std::make_unique<DistanceExtractor>(cfg.sfe.velocity_scale_mm)),
      rx_(std::make_unique<SelectorReceiver>(std::make_unique<HoldReconstructor>())),
      map_(cfg.spaces),
      reward_(cfg.reward),
      committed_dc_(cfg.channel.committed_dc) {
  cfg_.validate();
  if (cfg.env.update_policy == "always") update_policy_ = std::make_unique<AlwaysSend>();
  else if (cfg.env.update_policy == "every_s") update_policy_ = std::make_unique<EverySSend>(cfg.env.every_s);
  if (cfg.env.gain_policy == "fixed") gain_policy_ = std::make_unique<FixedGain>(fixed_gain_of(cfg));
  // "model" policies and model-backed SFE/SFR are loaded by the factory in capi/ (agents/ implements them).
}

TeleopEnv::~TeleopEnv() = default;

GainSchedule gain_schedule_of(const Config& cfg) {
  if (cfg.control.gain_schedule.empty()) return {};
  return GainSchedule(cfg.control.gain_schedule_psnr_db, cfg.control.gain_schedule, panda_range_sq_mm2(cfg.spaces));
}

void TeleopEnv::set_committed_dc(double d) {
  if (!(d >= 0.0 && d <= 1.0)) throw Error("set_committed_dc: the duty cycle " + std::to_string(d) + " is outside [0, 1]");
  committed_dc_ = d;
}

UpdateObs TeleopEnv::reset(uint64_t seed, std::optional<double> psnr_db, std::optional<Trajectory> trajectory) {
  Rng ep = Rng::stream(seed, "episode");
  sense_rng_ = Rng::stream(seed, "sensing");
  disturb_rng_ = Rng::stream(seed, "disturbance");

  if (psnr_db) psnr_db_ = *psnr_db;
  else if (cfg_.env.psnr_mode == "fixed") psnr_db_ = cfg_.channel.psnr_db;
  else psnr_db_ = ep.uniform(cfg_.channel.train_psnr_lo_db, cfg_.channel.train_psnr_hi_db);
  if (!std::isfinite(psnr_db_)) throw Error("reset: psnr_db must be finite");
  // The PSNR's noise, and what a delivered packet carries under the power model (docs/env.md "The energy view").
  const double psnr_sigma2 = sigma2_from_psnr(psnr_db_, panda_range_sq_mm2(cfg_.spaces));
  sigma2_ = delivered_sigma2(psnr_sigma2, cfg_.sensing.sigma_s_mm, packet_noise_factor(cfg_.channel, committed_dc_));
  // The reward's thresholds, optionally in units of the channel noise (docs/rl.md "Reward calibration").
  const double noise_rms_mm = std::sqrt(3.0 * sigma2_);
  const double delta_l = cfg_.reward.delta_l_mm + cfg_.reward.delta_l_per_sigma * noise_rms_mm;
  const double delta_u = cfg_.reward.delta_u_mm + cfg_.reward.delta_u_per_sigma * noise_rms_mm;  // > delta_l (validate())
  reward_ = UpdateReward(delta_l, delta_u);
  const double sigma_c = std::sqrt(channel_sigma2(psnr_sigma2, cfg_.sensing.sigma_s_mm));
  channel_.emplace(cfg_.channel, sigma_c, Rng::stream(seed, "channel"), committed_dc_);

  traj_ = trajectory ? std::move(*trajectory) : source_->segment(ep, cfg_.episode.length_slots);
  if (static_cast<long>(traj_.size()) <= cfg_.episode.warmup_slots)
    throw Error("reset: the trajectory has " + std::to_string(traj_.size()) + " slots, not more than the warm-up (" +
                std::to_string(cfg_.episode.warmup_slots) + ")");

  // The budget guard: the sends after the warm-up may spend d L - W packets in all (L slots, W of them
  // warm-up, which always sends), at a steady rate.
  if (cfg_.channel.power_model == "average" && cfg_.channel.budget_burst > 0) {
    const double slots = double(traj_.size()), warmup = double(cfg_.episode.warmup_slots);
    guard_rate_ = std::max(0.0, (committed_dc_ * slots - warmup) / (slots - warmup));
  } else {
    guard_rate_ = -1;
  }
  guard_tokens_ = 0;
  if (update_policy_) update_policy_->reset();
  if (gain_policy_) gain_policy_->reset();
  dc_ = DutyCycle{};
  errors_.clear();
  errors_all_.clear();
  errors_.reserve(traj_.size());
  errors_all_.reserve(traj_.size());
  ret_update_ = ret_gain_ = 0;
  slot_ = 0;
  tau_slots_ = 0;
  v_sent_.setZero();
  v_rx_.setZero();

  x_b_ = map_.map(to_vec(traj_.pos_mm[0]));
  x_hat_b_ = map_.map(sense(to_vec(traj_.pos_mm[0]), cfg_.sensing.sigma_s_mm, sense_rng_));
  x_hat_b_prev_ = x_hat_b_;
  Vec3 start = cfg_.env.start_at_target ? x_b_ : Vec3::Zero();
  start = start.cwiseMax(map_.panda_lo()).cwiseMin(map_.panda_hi());
  plant_->reset(start);
  x_tilde_ = plant_->hand_mm();
  rx_->reset(x_tilde_);
  if (cfg_.env.tx_mirror || (update_policy_ && update_policy_->needs_rx_mirror())) {
    // A fresh copy each episode: the Rx may have been replaced since the last one (set_receiver).
    mirror_ = rx_->clone();
    mirror_->reset(x_tilde_);
  } else {
    mirror_.reset();
  }
  fb_pending_.clear();
  fb_latest_.reset();
  fb_latest_slot_ = -1;
  tx_sent_.clear();
  if (mirror_ && cfg_.feedback.enabled) tx_sent_.reserve(traj_.size());
  fb_rng_ = Rng::stream(seed, "feedback");
  last_sent_ = x_hat_b_;
  prepare_update_obs();
  return update_obs_;
}

void TeleopEnv::prepare_update_obs() {
  const Vec3 v_now = x_hat_b_ - x_hat_b_prev_;
  const double m = sfe_->statistic(v_now, v_sent_);
  update_obs_ << m, double(tau_slots_), sigma2_;
  tx_.slot = slot_;
  tx_.warmup = slot_ < cfg_.episode.warmup_slots;
  tx_.x_hat_b_mm = x_hat_b_;
  tx_.v_now_mm = v_now;
  tx_.last_sent_mm = last_sent_;
  tx_.v_sent_mm = v_sent_;
  tx_.sigma2_mm2 = sigma2_;
  tx_.has_rx_mirror = mirror_ != nullptr;
  tx_.feedback_age_slots = -1;
  if (mirror_) tx_.rx_skip_mm = mirror_->peek();
  if (mirror_ && cfg_.feedback.enabled) update_from_feedback();
  phase_ = Phase::Update;
}

// The feedback link (docs/env.md "The feedback link"): the Rx's state after slot j reaches the Tx
// before its decision in slot j + 1 + delay_slots unless it is lost. The Tx restarts its copy of the Rx
// from the newest state that arrived and steps it with what it sent since, so the copy knows the
// channel noise up to that state and nothing after it.
void TeleopEnv::update_from_feedback() {
  const long arrived_by = slot_ - 1 - long(cfg_.feedback.delay_slots);
  while (!fb_pending_.empty() && fb_pending_.front().slot <= arrived_by) {
    FedBack& f = fb_pending_.front();
    if (!f.lost) {
      fb_latest_ = std::move(f.rx);
      fb_latest_slot_ = f.slot;
    }
    fb_pending_.pop_front();
  }
  if (!fb_latest_) return;
  std::unique_ptr<Receiver> copy = fb_latest_->clone();
  for (long j = fb_latest_slot_ + 1; j < slot_; ++j) copy->step(tx_sent_[size_t(j)], sigma2_);
  tx_.rx_skip_mm = copy->peek();
  tx_.feedback_age_slots = slot_ - fb_latest_slot_;
}

GainObs TeleopEnv::act_update(int a) {
  if (phase_ != Phase::Update)
    throw Error(phase_ == Phase::Gain ? "act_update: the gain action of this slot is due first (act_gain)"
                                      : "act_update: call reset() first");
  if (a != 0 && a != 1) throw Error("act_update: update action must be 0 or 1, got " + std::to_string(a));
  const bool warmup = slot_ < cfg_.episode.warmup_slots;
  a_ = warmup ? 1 : a;
  if (!warmup && guard_rate_ >= 0) {  // the budget guard: a send needs a token
    guard_tokens_ = std::min(cfg_.channel.budget_burst, guard_tokens_ + guard_rate_);
    if (a_ == 1 && guard_tokens_ < 1) a_ = 0;
    if (a_ == 1) guard_tokens_ -= 1;
  }
  const auto packet = channel_->step(a_ == 1, x_hat_b_);
  if (update_policy_) update_policy_->observe_sent(a_, tx_);
  if (a_) {
    v_sent_ = x_hat_b_ - x_hat_b_prev_;
    last_sent_ = x_hat_b_;
  }
  delivered_ = packet.has_value();
  x_tilde_ = rx_->step(packet ? std::optional<Vec3>(packet->value_mm) : std::nullopt, sigma2_);
  // The Tx cannot know the noise nor a loss: its copy gets the sensed value whenever it sends.
  if (mirror_) mirror_->step(a_ ? std::optional<Vec3>(x_hat_b_) : std::nullopt, sigma2_);
  if (mirror_ && cfg_.feedback.enabled) {
    tx_sent_.push_back(a_ ? std::optional<Vec3>(x_hat_b_) : std::nullopt);
    fb_pending_.push_back({slot_, rx_->clone(), fb_rng_.bernoulli(cfg_.feedback.loss_p)});
  }
  if (cfg_.control.feedforward) v_rx_ = rx_->velocity_mm();  // y_1 is computed only where it is used
  gain_obs_ << x_tilde_ - plant_->hand_mm(), delivered_ ? 1.0 : 0.0, sigma2_;
  phase_ = Phase::Gain;
  return gain_obs_;
}

SlotInfo TeleopEnv::act_gain(double k) {
  if (phase_ != Phase::Gain)
    throw Error(phase_ == Phase::Update ? "act_gain: the update action of this slot is due first (act_update)"
                                        : "act_gain: call reset() first");
  if (!std::isfinite(k)) throw Error("act_gain: gain action must be finite");
  k = std::clamp(k, -1.0, 1.0);
  const double K = cfg_.control.k_max * (1.0 + k) / 2.0;
  const double dt = cfg_.dt();

  // Controller (docs/spec.md §3.7): v = K (x̃ - x̄) [+ V̂_rx / dt]. The drive system limits it to the
  // Panda's Cartesian limits (1.7 m/s, 13 m/s^2).
  Vec3 v_mm_s = K * (x_tilde_ - plant_->hand_mm());
  if (cfg_.control.feedforward) v_mm_s += v_rx_ / dt;
  const Vec3 v = v_mm_s / 1000.0;

  Vec3 force = Vec3::Zero();
  if (cfg_.channel.disturbance) {
    const double sd = cfg_.channel.disturbance_n_per_mm * std::sqrt(sigma2_);
    force = sd * Vec3(disturb_rng_.normal(), disturb_rng_.normal(), disturb_rng_.normal());
  }
  plant_->step_slot(v, force);

  SlotInfo info;
  info.slot = slot_;
  info.a = a_;
  info.delivered = delivered_;
  info.warmup = slot_ < cfg_.episode.warmup_slots;
  info.gain_K = K;
  info.sigma2_mm2 = sigma2_;
  info.psnr_db = psnr_db_;
  info.x_b = x_b_;
  info.x_hat_b = x_hat_b_;
  info.x_tilde = x_tilde_;

  if (!plant_->healthy()) {
    // A numeric fault in the physics: never hand NaN to the caller; end the episode.
    info.fault = true;
    info.truncated = true;
    info.x_bar = x_tilde_;
    info.dc = dc_.dc();
    phase_ = Phase::Done;
    return info;
  }
  info.x_bar = plant_->hand_mm();
  info.e_mm = (info.x_bar - x_hat_b_).norm();
  info.v = huber(info.e_mm, reward_.delta_l);
  info.reward_update = reward_(a_, info.e_mm);
  info.reward_gain = -info.v;
  dc_.add(a_, info.warmup);
  info.dc = dc_.dc();
  errors_all_.push_back(info.e_mm);
  if (!info.warmup) errors_.push_back(info.e_mm);
  ret_update_ += info.reward_update;
  ret_gain_ += info.reward_gain;

  tau_slots_ = a_ ? 0 : tau_slots_ + 1;
  ++slot_;
  if (slot_ >= static_cast<long>(traj_.size())) info.terminated = true;
  else if (cfg_.episode.max_steps > 0 && slot_ >= cfg_.episode.max_steps) info.truncated = true;
  if (info.terminated || info.truncated) {
    phase_ = Phase::Done;
    return info;
  }
  x_hat_b_prev_ = x_hat_b_;
  x_b_ = map_.map(to_vec(traj_.pos_mm[size_t(slot_)]));
  x_hat_b_ = map_.map(sense(to_vec(traj_.pos_mm[size_t(slot_)]), cfg_.sensing.sigma_s_mm, sense_rng_));
  prepare_update_obs();
  return info;
}

SlotInfo TeleopEnv::step(int a, double k) {
  act_update(a);
  return act_gain(k);
}

SlotInfo TeleopEnv::step_auto(std::optional<int> a, std::optional<double> k) {
  int ua;
  if (update_policy_) ua = update_policy_->act(update_obs_, tx_);
  else if (a) ua = *a;
  else throw Error("step: the update agent is external and no update action was given");
  const GainObs g = act_update(ua);
  double gk;
  if (gain_policy_) gk = gain_policy_->act(g);
  else if (k) gk = *k;
  else throw Error("step: the gain agent is external and no gain action was given");
  return act_gain(gk);
}

std::optional<int> TeleopEnv::builtin_update_action() {
  if (!update_policy_) return std::nullopt;
  return update_policy_->act(update_obs_, tx_);
}

EpisodeSummary TeleopEnv::summary() const {
  EpisodeSummary s;
  s.slots = dc_.slots;
  s.dc = dc_.dc();
  s.dc_after_warmup = dc_.dc_after_warmup();
  s.error = error_stats(errors_);
  s.error_all = error_stats(errors_all_);
  s.return_update = ret_update_;
  s.return_gain = ret_gain_;
  s.psnr_db = psnr_db_;
  return s;
}

GainObs TeleopEnv::next_gain_obs() const {
  GainObs g;
  if (slot_ == 0 && phase_ == Phase::Update) g << 0.0, 0.0, 0.0, 0.0, sigma2_;
  else g << x_tilde_ - plant_->hand_mm(), delivered_ ? 1.0 : 0.0, sigma2_;
  return g;
}

}  // namespace isc3
