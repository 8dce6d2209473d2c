#include "agents/hr_madrl_trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <thread>

#include "agents/curve_bands.hpp"
#include "agents/env_builder.hpp"
#include "agents/gain_hold.hpp"
#include "agents/resumable_run.hpp"
#include "agents/rl_loop.hpp"
#include "agents/semantic_models.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/progress.hpp"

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

namespace {

constexpr int kCurveCols = 14;  // the fields of an EpisodeRecord, in curve_csv's column order
constexpr int kOldCurveCols = 13;  // curves written before the send_cost column (read as cost 0)
void record_to(const EpisodeRecord& r, double* v) {
  const double x[kCurveCols] = {double(r.episode), r.psnr_db, r.return_r, r.mean_v, r.dc, r.se_mm, r.eps,
                                r.noise_var, r.loss_update, r.loss_gain, double(r.slots), double(r.updates), r.wall_s,
                                r.send_cost};
  std::copy(x, x + kCurveCols, v);
}
EpisodeRecord record_from(const double* v) {
  EpisodeRecord r;
  r.episode = int64_t(v[0]); r.psnr_db = v[1]; r.return_r = v[2]; r.mean_v = v[3]; r.dc = v[4]; r.se_mm = v[5];
  r.eps = v[6]; r.noise_var = v[7]; r.loss_update = v[8]; r.loss_gain = v[9]; r.slots = int64_t(v[10]);
  r.updates = int64_t(v[11]); r.wall_s = v[12]; r.send_cost = v[13];
  return r;
}

}  // namespace


std::string curve_csv(const std::vector<EpisodeRecord>& rows) {
  std::ostringstream o;
  o << "episode,psnr_db,return_r,mean_v_mm2,dc,se_mm,eps,noise_var,loss_update,loss_gain,slots,updates,wall_s,send_cost\n";
  char line[512];
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%lld,%.4f,%.6g,%.6g,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%lld,%lld,%.3f,%.6g\n",
                  (long long)r.episode, r.psnr_db, r.return_r, r.mean_v, r.dc, r.se_mm, r.eps, r.noise_var,
                  r.loss_update, r.loss_gain, (long long)r.slots, (long long)r.updates, r.wall_s, r.send_cost);
    o << line;
  }
  return o.str();
}

std::vector<EpisodeRecord> read_curve_csv(const std::string& path) {
  std::istringstream in(read_file(path, size_t(1) << 30));
  std::string line;
  if (!std::getline(in, line) || line.rfind("episode,psnr_db,return_r", 0) != 0)
    throw Error(path + ":1: not a training curve (expected the header of curve_csv)");
  std::vector<EpisodeRecord> rows;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty()) continue;
    double v[kCurveCols] = {};
    std::istringstream ls(line);
    std::string f;
    int n = 0;
    for (; n < kCurveCols && std::getline(ls, f, ','); ++n) {
      char* end = nullptr;
      v[n] = std::strtod(f.c_str(), &end);
      if (f.empty() || *end) throw Error(path + ":" + std::to_string(lineno) + ": field " + std::to_string(n + 1) + " \"" + f + "\" is not a number");
    }
    if (n != kCurveCols && n != kOldCurveCols)
      throw Error(path + ":" + std::to_string(lineno) + ": " + std::to_string(n) + " fields, expected " + std::to_string(kCurveCols));
    rows.push_back(record_from(v));
  }
  return rows;
}

std::unique_ptr<TeleopEnv> make_rl_env(const Config& cfg) {
  if (update_features_of(cfg) == UpdateFeatures::Paper) return EnvBuilder::for_training(cfg).make();
  Config c = cfg;  // the mirror feature reads the Tx's copy of the Rx
  c.env.tx_mirror = true;
  return EnvBuilder::for_training(c).make();
}

// ---------------------------------------------------------------- shared by the loops

uint64_t training_episode_seed(uint64_t seed, int64_t episode) {
  return Rng::stream(seed, "rl-episode", uint64_t(episode)).next_u64();
}

ObsScale obs_scale_of(const Config& cfg) {
  ObsScale s;
  s.tau_slots = double(std::max<int64_t>(1, cfg.episode.warmup_slots));
  s.dx_mm = cfg.reward.delta_u_mm;
  return s;
}

double learning_reward_scale(const Config& cfg, const TeleopEnv& env) {
  if (cfg.agents.reward_norm == "none") return 0.01;
  const double dl = env.reward().delta_l;
  return 1.0 / (10.0 * dl * dl);
}

EpisodeRecord record_of(const EpisodeSummary& s, int64_t episode, long slots) {
  EpisodeRecord r;
  r.episode = episode;
  r.psnr_db = s.psnr_db;
  r.return_r = s.return_update;
  r.mean_v = s.slots ? -s.return_gain / double(s.slots) : 0;
  r.dc = s.dc;
  r.se_mm = s.error.mean;
  r.slots = slots;
  return r;
}

D3qnOptions d3qn_options(const Config& cfg, bool huber) {
  const AgentsConfig& a = cfg.agents;
  return {.gamma = a.gamma, .lr = a.lr, .polyak_rho = a.polyak_rho, .huber = huber,
          .obs_dim = update_feature_dim(update_features_of(cfg))};
}

double gain_discount(const Config& cfg) { return GainHold(int(cfg.agents.gain_hold), cfg.agents.gamma).discount(); }

Td3Options td3_options(const Config& cfg) {
  const AgentsConfig& a = cfg.agents;
  Td3Options o{.gamma = gain_discount(cfg), .lr = a.lr, .polyak_rho = a.polyak_rho, .policy_noise_var = a.td3_policy_noise_var,
               .noise_clip = a.td3_noise_clip, .policy_delay = int(a.td3_policy_delay), .prior_weight = a.td3_gain_prior,
               .prior_action = FixedGain::action_of(cfg.control.fixed_gain, cfg.control.k_max)};
  // With a gain schedule the prior is the schedule's action for each state's σ² (its 5th feature).
  FixedGain fixed = fixed_gain_of(cfg);
  if (fixed.scheduled())
    o.prior_of_state = [fixed](const Eigen::Ref<const Eigen::VectorXf>& s) mutable {  // a copy of its own
      GainObs obs = GainObs::Zero();
      obs[4] = denormalise_sigma2(double(s[4]));
      return float(fixed.act(obs));
    };
  return o;
}

SacOptions sac_options(const Config& cfg) {
  const AgentsConfig& a = cfg.agents;
  return {.gamma = gain_discount(cfg), .lr = a.lr, .polyak_rho = a.polyak_rho};
}

PpoOptions ppo_options(const Config& cfg) {
  const AgentsConfig& a = cfg.agents;
  return {.gamma = a.gamma, .gae_lambda = a.ppo_gae_lambda, .clip = a.ppo_clip, .lr = a.ppo_lr,
          .epochs = int(a.ppo_epochs), .minibatch = int(a.ppo_minibatch), .entropy_coef = a.ppo_entropy_coef,
          .max_grad_norm = a.ppo_max_grad_norm, .init_log_std = a.ppo_init_log_std};
}

// ---------------------------------------------------------------- the model card

namespace {

// A path as the card shows it: relative to the working directory when inside it, else its file name
// (a card carries no absolute path of the machine that trained the model).
std::string card_path(const std::string& p) {
  namespace fs = std::filesystem;
  if (p.empty() || !fs::path(p).is_absolute()) return p;
  std::error_code ec;
  const fs::path rel = fs::relative(fs::path(p), fs::current_path(ec), ec);
  if (!ec && !rel.empty() && *rel.begin() != "..") return rel.string();
  return fs::path(p).filename().string();
}

// The config keys that differ from the defaults, as "section.key = value" (paths as card_path).
std::vector<std::string> changed_keys(const Config& cfg) {
  auto lines = [](const std::string& toml) {
    std::vector<std::string> out;
    std::istringstream in(toml);
    std::string line, section;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (line[0] == '[') {
        section = line.substr(1, line.find(']') - 1);
        continue;
      }
      out.push_back(section.empty() ? line : section + "." + line);
    }
    return out;
  };
  const std::vector<std::string> defaults = lines(Config{}.to_toml(false));
  std::vector<std::string> changed;
  for (std::string l : lines(cfg.to_toml(false))) {
    if (std::find(defaults.begin(), defaults.end(), l) != defaults.end()) continue;
    const auto q = l.find("= \"/");
    if (q != std::string::npos && l.back() == '"')
      l = l.substr(0, q + 3) + card_path(l.substr(q + 3, l.size() - q - 4)) + "\"";
    changed.push_back(l);
  }
  return changed;
}

}  // namespace

std::string rl_model_card(const Config& cfg, const TrainerOptions& opt, const std::vector<EpisodeRecord>& curve,
                          const std::string& evaluation) {
  const std::string name = scheme_name(opt.scheme);
  std::ostringstream o;
  double wall = 0;
  for (const auto& r : curve) wall += r.wall_s;
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%MZ", std::gmtime(&now));
  o << "# Model card: " << name << "\n\n";
  o << "- Trained by: `isc3 train " << name << "` (paper Algorithm 3, agents/hr_madrl_trainer.hpp), seed " << cfg.seed
    << ", " << curve.size() << " episodes, " << (curve.empty() ? 0 : curve.back().updates) << " gradient updates\n";
  o << "- Trajectories: `" << card_path(cfg.env.trajectories) << "`; training PSNR uniform in [" << cfg.channel.train_psnr_lo_db
    << ", " << cfg.channel.train_psnr_hi_db << "] dB\n";
  const auto module = [&](const std::string& path) {
    if (path.empty()) return std::string("the env's fallback");
    std::string q = "`";
    q += card_path(path);
    q += '`';
    return q;
  };
  o << "- SFE: " << module(cfg.env.sfe_model) << "; SFR: " << module(cfg.env.sfr_model) << "\n";
  o << "- Configuration: the defaults (`isc3 config --defaults`)";
  const std::vector<std::string> changed = changed_keys(cfg);
  if (changed.empty()) o << "\n";
  else {
    o << " with\n";
    for (const auto& c : changed) o << "  - `" << c << "`\n";
  }
  o << "- Wall time: " << std::lround(wall) << " s of episodes and updates on " << std::thread::hardware_concurrency()
    << " hardware threads; card written " << when << "\n";
  o << "- Files:";
  if (opt.scheme != Scheme::Case3) o << " " << name << "_update.isc3nn";
  if (opt.scheme != Scheme::Case5) o << " " << name << "_gain.isc3nn";
  o << "; the training curve curve.csv (copied to assets/models as " << name << ".curve.csv, drawn per PSNR band in "
    << name << ".curve.png by scripts/plot_rl.py)\n";
  if (!curve.empty()) {
    const size_t n = std::max<size_t>(1, curve.size() / 10);
    double dc = 0, se = 0;
    for (size_t i = curve.size() - n; i < curve.size(); ++i) dc += curve[i].dc / double(n), se += curve[i].se_mm / double(n);
    char b[200];
    std::snprintf(b, sizeof b, "- Last %zu training episodes: DC %.3f, S_e %.2f mm (exploring; eps %.3f)\n", n, dc, se,
                  curve.back().eps);
    o << b;
    o << "\nTraining per PSNR band (the first and the last 20 % of the episodes, exploring; docs/rl.md):\n\n"
      << band_progress_table(band_progress(curve)) << "\n";
  }
  if (!evaluation.empty())
    o << "\nEvaluation (`isc3 eval` harness, deterministic policies, held-out trajectories; DC includes the warm-up):\n\n```\n"
      << evaluation << "```\n";
  return o.str();
}

// ---------------------------------------------------------------- the run


// The run's fingerprint: the seed and a hash of every config key that shapes training, i.e. all but
// the episode count (a run may be extended) and the file paths (the same files are named differently
// from another working directory or a sweep file), as two exact 32-bit halves.
ResumableRun::Fingerprint fingerprint_of(const Config& c) {
  Config k = c;
  k.agents.episodes = 1;
  k.env.trajectories.clear();
  k.env.sfe_model.clear();
  k.env.sfr_model.clear();
  const uint64_t h = hash_name(k.to_toml(false));
  return {{"seed", double(c.seed)},
          {"config keys (hash, high half)", double(h >> 32)},
          {"config keys (hash, low half)", double(h & 0xffffffffu)}};
}

struct HrMadrlTrainer::Impl {
  Config cfg;
  TrainerOptions opt;
  std::unique_ptr<RlLoop> loop;
  ResumableRun run_file;
  int64_t episode = 0;
  std::vector<EpisodeRecord> curve;
  TrainResult result;

  Impl(const Config& c, TrainerOptions o)
      : cfg(c),
        opt(std::move(o)),
        run_file(opt.out_dir + "/checkpoint.isc3nn", "isc3 rl checkpoint v2 " + scheme_name(opt.scheme),
                 fingerprint_of(c)) {
    if (opt.out_dir.empty()) throw Error("train " + scheme_name(opt.scheme) + ": no output directory");
    if (opt.episodes < 0) opt.episodes = c.agents.episodes;
    // The rate knob prices the sends of a D3QN update agent in the off-policy loop (agents/send_cost.hpp),
    // and the mirror feature is one of its inputs (agents/replay_buffer.hpp UpdateFeatures): Case 3 always
    // sends, Case 7's update agent is PPO's.
    const bool d3qn_update_agent = opt.scheme == Scheme::HrMadrl || opt.scheme == Scheme::Case5 || opt.scheme == Scheme::Case6;
    if (c.agents.target_dc > 0 && !d3qn_update_agent)
      throw Error("[agents] target_dc: the send cost needs the D3QN update agent of hr-madrl, case5 or case6, not " +
                  scheme_name(opt.scheme));
    if (c.agents.send_temperature > 0 && !d3qn_update_agent)
      throw Error("[agents] send_temperature: the soft send is for the D3QN update agent of hr-madrl, case5 or case6, not " +
                  scheme_name(opt.scheme));
    const bool learned_off_policy_gain = opt.scheme == Scheme::HrMadrl || opt.scheme == Scheme::Case3 || opt.scheme == Scheme::Case6;
    if (c.agents.gain_hold > 1 && !learned_off_policy_gain)
      throw Error("[agents] gain_hold: a held gain decision is for the TD3 or SAC gain agent of hr-madrl, case3 or case6, not " +
                  scheme_name(opt.scheme));
    if (update_features_of(c) == UpdateFeatures::Mirror && !d3qn_update_agent)
      throw Error("[agents] update_features = \"mirror\": the feature is for the D3QN update agent of hr-madrl, case5 or "
                  "case6, not " + scheme_name(opt.scheme));
    loop = opt.scheme == Scheme::Case7 ? make_on_policy_loop(c, opt) : make_off_policy_loop(c, opt);
  }

  std::string policy_path(const std::string& role) const {
    return opt.out_dir + "/" + scheme_name(opt.scheme) + "_" + role + ".isc3nn";
  }

  // Returns the bytes written.
  int64_t save_policies() const {
    const std::string note = "trained by isc3 train " + scheme_name(opt.scheme) + ", seed " + std::to_string(cfg.seed) +
                             ", episodes " + std::to_string(episode);
    int64_t bytes = 0;
    for (const PolicyOut& p : loop->policies()) {
      save_policy(policy_path(p.role), p.kind, *p.net, obs_scale_of(cfg), note, p.send_temperature, p.gain_hold);
      bytes += int64_t(std::filesystem::file_size(policy_path(p.role)));
    }
    return bytes;
  }

  // Policies and curve first, checkpoint last: the checkpoint never points past files that exist.
  void save_checkpoint() {
    const auto t0 = std::chrono::steady_clock::now();
    int64_t bytes = save_policies();
    const std::string csv = curve_csv(curve);
    write_file_atomic(opt.out_dir + "/curve.csv", csv);
    bytes += int64_t(csv.size());
    run_file.write([&](nn::TensorFileWriter& out) {
      put_values(out, "episode", {double(episode)});
      bytes += loop->save_into(out);
      std::vector<double> c(curve.size() * kCurveCols);
      for (size_t i = 0; i < curve.size(); ++i) record_to(curve[i], c.data() + i * kCurveCols);
      if (!curve.empty()) out.add("curve", c.data(), kCurveCols, int(curve.size()));
    });
    bytes += int64_t(std::filesystem::file_size(run_file.path()));
    ++result.checkpoints;
    result.checkpoint_bytes += bytes;
    result.checkpoint_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  bool load_checkpoint() {
    const auto in = run_file.open(opt.resume);
    if (!in) return false;
    episode = int64_t(get_values(*in, "episode", 1)[0]);
    loop->load_from(*in);
    curve.clear();
    if (episode > 0) {
      std::vector<double> c(size_t(episode) * kCurveCols);
      in->read("curve", kCurveCols, int(episode), c.data());
      for (int64_t i = 0; i < episode; ++i) curve.push_back(record_from(c.data() + i * kCurveCols));
    }
    return true;
  }

  // The SI models the env runs with, under the names of a models directory (agents/schemes.hpp), so
  // the output directory evaluates as a scheme (`isc3 eval --models OUT`).
  void copy_si_models() const {
    for (const auto& [from, to] : {std::pair{cfg.env.sfe_model, "sfe_mine.isc3nn"}, std::pair{cfg.env.sfr_model, "sfr_lstm.isc3nn"}})
      if (!from.empty()) write_file_atomic(opt.out_dir + "/" + to, read_file(from));
  }

  TrainResult run() {
    make_dirs(opt.out_dir);
    copy_si_models();
    const auto t0 = std::chrono::steady_clock::now();
    if (load_checkpoint() && opt.progress)
      std::fprintf(stderr, "train %s: resumed from %s at episode %lld (read in %.2f s)\n", scheme_name(opt.scheme).c_str(),
                   run_file.path().c_str(), (long long)episode,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    Progress progress("train " + scheme_name(opt.scheme), opt.episodes);
    int64_t done_here = 0;
    while (episode < opt.episodes) {
      if (opt.stop_after_episodes >= 0 && done_here >= opt.stop_after_episodes) break;
      const EpisodeOutcome out = loop->run_episode(episode);
      const EpisodeRecord& rec = out.record;
      curve.push_back(rec);
      result.collect_s += out.collect_s;
      result.update_s += out.update_s;
      result.collected_slots += rec.slots;
      result.gradient_updates += out.gradient_updates;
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
    if (result.finished) write_file_atomic(card_path_of(opt), rl_model_card(cfg, opt, curve, ""));
    for (const PolicyOut& p : loop->policies())
      (p.role == "update" ? result.update_policy_path : result.gain_policy_path) = policy_path(p.role);
    return result;
  }
};

HrMadrlTrainer::HrMadrlTrainer(const Config& cfg, TrainerOptions options)
    : impl_(std::make_unique<Impl>(cfg, std::move(options))) {}
HrMadrlTrainer::~HrMadrlTrainer() = default;
TrainResult HrMadrlTrainer::run() { return impl_->run(); }

std::string card_path_of(const TrainerOptions& opt) { return opt.out_dir + "/" + scheme_name(opt.scheme) + ".md"; }
std::string replay_log_path(const TrainerOptions& opt) { return opt.out_dir + "/replay.log"; }
std::string gain_replay_log_path(const TrainerOptions& opt) { return opt.out_dir + "/gain_replay.log"; }

bool run_finished(const TrainerOptions& opt) { return std::filesystem::is_regular_file(card_path_of(opt)); }

}  // namespace isc3
