#include "agents/hr_madrl_trainer.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include "agents/d3qn.hpp"
#include "agents/env_builder.hpp"
#include "agents/policy_models.hpp"
#include "agents/ppo.hpp"
#include "agents/sac.hpp"
#include "agents/semantic_models.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/progress.hpp"
#include "core/rng.hpp"

namespace isc3 {

Scheme parse_scheme(const std::string& n) {
  if (n == "hr-madrl" || n == "proposed") return Scheme::HrMadrl;
  if (n == "case3") return Scheme::Case3;
  if (n == "case5") return Scheme::Case5;
  if (n == "case6") return Scheme::Case6;
  if (n == "case7") return Scheme::Case7;
  throw Error("scheme \"" + n + "\": expected hr-madrl, case3, case5, case6 or case7");
}

std::string scheme_name(Scheme s) {
  switch (s) {
    case Scheme::HrMadrl: return "hr-madrl";
    case Scheme::Case3: return "case3";
    case Scheme::Case5: return "case5";
    case Scheme::Case6: return "case6";
    case Scheme::Case7: return "case7";
  }
  return "?";
}

std::string curve_csv(const std::vector<EpisodeRecord>& rows) {
  std::ostringstream o;
  o << "episode,psnr_db,return_r,mean_v_mm2,dc,se_mm,eps,noise_var,loss_update,loss_gain,slots,updates,wall_s\n";
  char line[512];
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%lld,%.4f,%.6g,%.6g,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%lld,%lld,%.3f\n",
                  (long long)r.episode, r.psnr_db, r.return_r, r.mean_v, r.dc, r.se_mm, r.eps, r.noise_var,
                  r.loss_update, r.loss_gain, (long long)r.slots, (long long)r.updates, r.wall_s);
    o << line;
  }
  return o.str();
}

std::unique_ptr<TeleopEnv> make_rl_env(const Config& cfg) { return EnvBuilder::for_training(cfg).make(); }

namespace {

// Rng state as 10 doubles holding 32-bit halves (exact).
void put_rng(nn::TensorFileWriter& out, const std::string& name, const Rng& r) {
  const Rng::State s = r.state();
  double v[10];
  for (int i = 0; i < 5; ++i) {
    v[2 * i] = double(s[size_t(i)] >> 32);
    v[2 * i + 1] = double(s[size_t(i)] & 0xffffffffull);
  }
  out.add(name, v, 10, 1);
}
void get_rng(const nn::TensorFileReader& in, const std::string& name, Rng& r) {
  double v[10];
  in.read(name, 10, 1, v);
  Rng::State s;
  for (int i = 0; i < 5; ++i) s[size_t(i)] = (uint64_t(v[2 * i]) << 32) | uint64_t(v[2 * i + 1]);
  r.set_state(s);
}

constexpr int kCurveCols = 13;
void record_to(const EpisodeRecord& r, double* v) {
  const double x[kCurveCols] = {double(r.episode), r.psnr_db, r.return_r, r.mean_v, r.dc, r.se_mm, r.eps,
                                r.noise_var, r.loss_update, r.loss_gain, double(r.slots), double(r.updates), r.wall_s};
  std::copy(x, x + kCurveCols, v);
}
EpisodeRecord record_from(const double* v) {
  EpisodeRecord r;
  r.episode = int64_t(v[0]); r.psnr_db = v[1]; r.return_r = v[2]; r.mean_v = v[3]; r.dc = v[4]; r.se_mm = v[5];
  r.eps = v[6]; r.noise_var = v[7]; r.loss_update = v[8]; r.loss_gain = v[9]; r.slots = int64_t(v[10]);
  r.updates = int64_t(v[11]); r.wall_s = v[12];
  return r;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

struct HrMadrlTrainer::Impl {
  Config cfg;
  TrainerOptions opt;
  ObsScale scale;
  std::unique_ptr<TeleopEnv> env;
  ReplayBuffer replay;
  Rng init_rng, explore_rng, sample_rng, update_rng;
  std::optional<D3qn> d3qn;
  std::optional<Td3> td3;
  std::optional<Sac> sac;
  std::optional<Ppo> ppo;
  double eps = 1.0, noise_var = 0.2;
  int64_t episode = 0, updates = 0;
  std::vector<EpisodeRecord> curve;
  Batch batch;
  PpoRollout rollout;
  TrainResult result;

  Impl(const Config& c, TrainerOptions o)
      : cfg(c),
        opt(std::move(o)),
        replay(c.agents.replay),
        init_rng(Rng::stream(c.seed, "rl-init")),
        explore_rng(Rng::stream(c.seed, "rl-explore")),
        sample_rng(Rng::stream(c.seed, "rl-replay")),
        update_rng(Rng::stream(c.seed, "rl-update")) {
    if (opt.out_dir.empty()) throw Error("train " + scheme_name(opt.scheme) + ": no output directory");
    if (opt.episodes < 0) opt.episodes = c.agents.episodes;
    scale.tau_slots = double(std::max<int64_t>(1, c.episode.warmup_slots));
    scale.dx_mm = c.reward.delta_u_mm;
    env = make_rl_env(c);
    eps = c.agents.eps_start;
    noise_var = c.agents.td3_expl_var;
    const auto& a = c.agents;
    const bool learned_update = opt.scheme != Scheme::Case3 && opt.scheme != Scheme::Case7;
    if (learned_update)
      d3qn.emplace(D3qnOptions{.gamma = a.gamma, .lr = a.lr, .polyak_rho = a.polyak_rho, .huber = opt.huber_td}, init_rng);
    if (opt.scheme == Scheme::HrMadrl || opt.scheme == Scheme::Case3)
      td3.emplace(Td3Options{.gamma = a.gamma, .lr = a.lr, .polyak_rho = a.polyak_rho,
                             .policy_noise_var = a.td3_policy_noise_var, .noise_clip = a.td3_noise_clip,
                             .policy_delay = int(a.td3_policy_delay)},
                  init_rng);
    if (opt.scheme == Scheme::Case6) sac.emplace(SacOptions{.gamma = a.gamma, .lr = a.lr, .polyak_rho = a.polyak_rho}, init_rng);
    if (opt.scheme == Scheme::Case7) ppo.emplace(PpoOptions{.gamma = a.gamma}, init_rng);
  }

  std::string ckpt_path() const { return opt.out_dir + "/checkpoint.isc3nn"; }
  std::string update_path() const { return opt.out_dir + "/" + scheme_name(opt.scheme) + "_update.isc3nn"; }
  std::string gain_path() const { return opt.out_dir + "/" + scheme_name(opt.scheme) + "_gain.isc3nn"; }

  // ---------------------------------------------------------------- acting

  int choose_update(const Eigen::Vector3f& su, bool warmup, float* logp, float* value) {
    if (warmup || opt.scheme == Scheme::Case3) return 1;
    if (ppo) return ppo->act_update(su, explore_rng, logp, value);
    // ε-greedy, exploring with a ~ B(p_a) (Algorithm 3, lines 5-7).
    if (explore_rng.bernoulli(eps)) return explore_rng.bernoulli(cfg.agents.p_a) ? 1 : 0;
    return d3qn->greedy(su);
  }

  // Returns the k applied (in [-1, 1]); raw_k is what the policy sampled (PPO's log π is of it).
  double choose_gain(const Eigen::Matrix<float, 5, 1>& sg, float* raw_k, float* logp, float* value) {
    if (td3) {
      const double k = double(td3->act(sg)) + std::sqrt(noise_var) * explore_rng.normal();
      return std::clamp(k, -1.0, 1.0);
    }
    if (sac) return sac->act_sample(sg, explore_rng);
    if (ppo) {
      *raw_k = ppo->act_gain(sg, explore_rng, logp, value);
      return std::clamp(double(*raw_k), -1.0, 1.0);
    }
    // Case 5: fixed gain K = fixed_gain.
    return 2.0 * cfg.control.fixed_gain / cfg.control.k_max - 1.0;
  }

  // ---------------------------------------------------------------- one episode

  EpisodeRecord run_episode() {
    const auto t0 = Clock::now();
    const uint64_t seed = Rng::stream(cfg.seed, "rl-episode", uint64_t(episode)).next_u64();
    noise_var *= cfg.agents.td3_expl_decay;  // Algorithm 3, line 2: δ_a² ← η_a δ_a² at each episode start
    EpisodeRecord rec;
    rec.episode = episode;
    rec.eps = ppo ? 0.0 : eps;
    rec.noise_var = td3 ? noise_var : 0.0;

    Eigen::Vector3f su = normalise_update_obs(env->reset(seed), scale);
    std::optional<Transition> pending;
    rollout.clear();
    long slots = 0;
    while (true) {
      const bool warmup = env->tx_view().warmup;
      float logp_a = 0, value_u = 0, raw_k = 0, logp_k = 0, value_g = 0;
      const int a = choose_update(su, warmup, &logp_a, &value_u);
      const Eigen::Matrix<float, 5, 1> sg = normalise_gain_obs(env->act_update(a), scale);
      if (pending) {  // S' of the previous slot is complete now: ŝ_{i+1} and s_{i+1}
        pending->sg_next = sg;
        replay.add(*pending);
        pending.reset();
      }
      const double k = choose_gain(sg, &raw_k, &logp_k, &value_g);
      const SlotInfo info = env->act_gain(k);
      ++slots;
      if (info.fault) break;  // no valid S'; drop the slot
      Transition t;
      t.su = su;
      t.sg = sg;
      t.a = info.a;
      t.k = float(k);
      t.r_update = float(opt.reward_scale * info.reward_update);
      t.r_gain = float(opt.reward_scale * info.reward_gain);
      const bool end = info.terminated || info.truncated;
      const bool terminal = info.terminated && opt.segment_end_is_terminal;
      if (ppo && !warmup) {
        rollout.su.push_back(su); rollout.a.push_back(info.a); rollout.logp_a.push_back(logp_a);
        rollout.value_u.push_back(value_u); rollout.r_update.push_back(t.r_update);
        rollout.sg.push_back(sg); rollout.k.push_back(raw_k); rollout.logp_k.push_back(logp_k);
        rollout.value_g.push_back(value_g); rollout.r_gain.push_back(t.r_gain);
        rollout.done.push_back(terminal ? 1.f : 0.f);
      }
      if (end) {
        if (terminal && !ppo) {
          t.done = true;
          replay.add(t);
        }
        if (ppo && !terminal && rollout.size() > 0) {
          // Time limit: bootstrap the last slot with the value of its own state (no S' observed).
          rollout.last_value_u = rollout.value_u.back();
          rollout.last_value_g = rollout.value_g.back();
        }
        break;
      }
      su = normalise_update_obs(env->update_obs(), scale);
      t.su_next = su;
      if (!ppo) pending = t;
    }
    const double collect_s = seconds_since(t0);
    result.collect_s += collect_s;
    result.collected_slots += slots;

    // Updates after the episode (Algorithm 3, lines 18-25).
    const auto t1 = Clock::now();
    double loss_u = 0, loss_g = 0;
    int n_u = 0;
    if (ppo) {
      const PpoStats st = ppo->update(rollout, update_rng);
      loss_u = st.update_policy_loss;
      loss_g = st.gain_policy_loss;
      n_u = st.gradient_steps;
    } else if (replay.size() >= cfg.agents.batch) {  // learning starts with one full batch in the buffer
      const int B = int(cfg.agents.batch);
      for (int j = 1; j <= int(cfg.agents.updates_per_episode); ++j) {
        replay.sample(B, sample_rng, batch);
        if (d3qn) {
          loss_u += d3qn->update(batch);
          if (Td3::delayed_update_due(j, int(cfg.agents.td3_policy_delay))) d3qn->update_target();
        }
        if (td3) loss_g += td3->update(batch, j, update_rng).critic_loss;
        if (sac) loss_g += sac->update(batch, update_rng).critic_loss;
        ++n_u;
      }
      if (n_u) {
        loss_u /= n_u;
        loss_g /= n_u;
      }
    }
    updates += n_u;
    result.gradient_updates += n_u;
    result.update_s += seconds_since(t1);
    if (!ppo) eps = std::max(eps - cfg.agents.eps_decay, cfg.agents.eps_min);  // line 26

    const EpisodeSummary s = env->summary();
    rec.psnr_db = s.psnr_db;
    rec.return_r = s.return_update;
    rec.mean_v = s.slots ? -s.return_gain / double(s.slots) : 0;
    rec.dc = s.dc;
    rec.se_mm = s.error.mean;
    rec.loss_update = loss_u;
    rec.loss_gain = loss_g;
    rec.slots = slots;
    rec.updates = updates;
    rec.wall_s = seconds_since(t0);
    return rec;
  }

  // ---------------------------------------------------------------- files

  void save_policies() {
    const std::string note = "trained by isc3 train " + scheme_name(opt.scheme) + ", seed " + std::to_string(cfg.seed) +
                             ", episodes " + std::to_string(episode);
    if (d3qn) save_policy(update_path(), PolicyKind::D3qnUpdate, d3qn->online(), scale, note);
    if (ppo) save_policy(update_path(), PolicyKind::PpoUpdate, ppo->update_logits(), scale, note);
    if (td3) save_policy(gain_path(), PolicyKind::Td3Gain, td3->actor(), scale, note);
    if (sac) save_policy(gain_path(), PolicyKind::SacGain, sac->actor(), scale, note);
    if (ppo) save_policy(gain_path(), PolicyKind::PpoGain, ppo->gain_mean(), scale, note);
  }

  void save_checkpoint() {
    nn::TensorFileWriter out("isc3 rl checkpoint " + scheme_name(opt.scheme));
    const double meta[6] = {double(episode), eps, noise_var, double(updates), double(cfg.seed), double(int(opt.scheme))};
    out.add("meta", meta, 6, 1);
    put_rng(out, "rng.init", init_rng);
    put_rng(out, "rng.explore", explore_rng);
    put_rng(out, "rng.replay", sample_rng);
    put_rng(out, "rng.update", update_rng);
    if (d3qn) d3qn->save_into(out, "d3qn.");
    if (td3) td3->save_into(out, "td3.");
    if (sac) sac->save_into(out, "sac.");
    if (ppo) ppo->save_into(out, "ppo.");
    replay.save_into(out, "replay.");
    std::vector<double> c(curve.size() * kCurveCols);
    for (size_t i = 0; i < curve.size(); ++i) record_to(curve[i], c.data() + i * kCurveCols);
    if (!curve.empty()) out.add("curve", c.data(), kCurveCols, int(curve.size()));
    // Policies and curve first, checkpoint last: the checkpoint never points past files that exist.
    save_policies();
    write_file_atomic(opt.out_dir + "/curve.csv", curve_csv(curve));
    out.write(ckpt_path());
  }

  bool load_checkpoint() {
    if (!std::filesystem::exists(ckpt_path())) return false;
    nn::TensorFileReader in(ckpt_path());
    double meta[6];
    in.read("meta", 6, 1, meta);
    if (uint64_t(meta[4]) != cfg.seed || int(meta[5]) != int(opt.scheme))
      throw Error(ckpt_path() + ": checkpoint of scheme " + scheme_name(Scheme(int(meta[5]))) + " seed " +
                  std::to_string(uint64_t(meta[4])) + ", this run is " + scheme_name(opt.scheme) + " seed " +
                  std::to_string(cfg.seed) + " (use another --out or delete the checkpoint)");
    episode = int64_t(meta[0]);
    eps = meta[1];
    noise_var = meta[2];
    updates = int64_t(meta[3]);
    get_rng(in, "rng.init", init_rng);
    get_rng(in, "rng.explore", explore_rng);
    get_rng(in, "rng.replay", sample_rng);
    get_rng(in, "rng.update", update_rng);
    if (d3qn) d3qn->load_from(in, "d3qn.");
    if (td3) td3->load_from(in, "td3.");
    if (sac) sac->load_from(in, "sac.");
    if (ppo) ppo->load_from(in, "ppo.");
    replay.load_from(in, "replay.");
    curve.clear();
    if (episode > 0) {
      std::vector<double> c(size_t(episode) * kCurveCols);
      in.read("curve", kCurveCols, int(episode), c.data());
      for (int64_t i = 0; i < episode; ++i) curve.push_back(record_from(c.data() + i * kCurveCols));
    }
    return true;
  }

  TrainResult run() {
    make_dirs(opt.out_dir);
    if (opt.resume && load_checkpoint() && opt.progress)
      std::fprintf(stderr, "train %s: resumed from %s at episode %lld\n", scheme_name(opt.scheme).c_str(),
                   ckpt_path().c_str(), (long long)episode);
    Progress progress("train " + scheme_name(opt.scheme), opt.episodes);
    int64_t done_here = 0;
    while (episode < opt.episodes) {
      if (opt.stop_after_episodes >= 0 && done_here >= opt.stop_after_episodes) break;
      const EpisodeRecord rec = run_episode();
      curve.push_back(rec);
      ++episode;
      ++done_here;
      if (episode % std::max<int64_t>(1, opt.checkpoint_every) == 0 || episode == opt.episodes) save_checkpoint();
      if (opt.progress) {
        char msg[200];
        std::snprintf(msg, sizeof msg, "ep %lld psnr %.1f dB  r %.0f  v %.1f  DC %.3f  S_e %.2f mm  eps %.3f",
                      (long long)rec.episode, rec.psnr_db, rec.return_r, rec.mean_v, rec.dc, rec.se_mm, rec.eps);
        progress.update(episode, msg);
      }
    }
    progress.finish();
    result.curve = curve;
    result.finished = episode >= opt.episodes;
    if (d3qn || ppo) result.update_policy_path = update_path();
    if (td3 || sac || ppo) result.gain_policy_path = gain_path();
    return result;
  }
};

HrMadrlTrainer::HrMadrlTrainer(const Config& cfg, TrainerOptions options)
    : impl_(std::make_unique<Impl>(cfg, std::move(options))) {}
HrMadrlTrainer::~HrMadrlTrainer() = default;
TrainResult HrMadrlTrainer::run() { return impl_->run(); }

EvalResult evaluate_policies(const Config& cfg, const UpdatePolicy& update, const GainPolicy& gain, double psnr_db,
                             int episodes, uint64_t seed) {
  auto env = make_rl_env(cfg);
  env->set_update_policy(update.clone());
  env->set_gain_policy(gain.clone());
  EvalResult r;
  std::vector<double> se;
  double p95 = 0;
  for (int e = 0; e < episodes; ++e) {
    env->reset(Rng::stream(seed, "rl-eval", uint64_t(e)).next_u64(), psnr_db);
    while (true) {
      const SlotInfo info = env->step_auto();
      if (info.terminated || info.truncated) break;
    }
    const EpisodeSummary s = env->summary();
    r.dc += s.dc / episodes;
    r.dc_after_warmup += s.dc_after_warmup / episodes;
    se.push_back(s.error.mean);
    p95 += s.error.p95 / episodes;
  }
  r.episodes = episodes;
  double mean = 0, var = 0;
  for (double x : se) mean += x / double(se.size());
  for (double x : se) var += (x - mean) * (x - mean) / std::max<double>(1, double(se.size()) - 1);
  r.se_mm = mean;
  r.se_p95_mm = p95;
  r.se_ci95_mm = 1.96 * std::sqrt(var / std::max<double>(1, double(se.size())));
  return r;
}

}  // namespace isc3
