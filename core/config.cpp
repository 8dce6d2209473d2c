#include "core/config.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {
namespace {

// One visitor walks every field: printing, parsing and listing share this single table.
// field(section, name, ref, lo, hi, doc): numeric ranges are inclusive.
template <class V>
void visit(Config& c, V& v) {
  v.field("", "seed", c.seed, 0.0, 1.8446744073709552e19, "master seed; every random stream derives from it");

  auto& t = c.time;
  v.field("time", "slot_hz", t.slot_hz, 1.0, 10000.0, "operator samples per second (one slot each)");
  v.field("time", "substeps", t.substeps, 1, 100, "physics steps per slot");

  auto& s = c.spaces;
  v.field("spaces", "touch_lo_mm", s.touch_lo_mm, -1e4, 1e4, "Touch box lower corner (mm)");
  v.field("spaces", "touch_hi_mm", s.touch_hi_mm, -1e4, 1e4, "Touch box upper corner (mm)");
  v.field("spaces", "panda_lo_mm", s.panda_lo_mm, -1e4, 1e4, "Panda box lower corner (mm, workspace frame)");
  v.field("spaces", "panda_hi_mm", s.panda_hi_mm, -1e4, 1e4, "Panda box upper corner (mm, workspace frame)");
  v.field("spaces", "workspace_origin_m", s.workspace_origin_m, -2.0, 2.0, "workspace origin in the robot base frame (m)");

  v.field("sensing", "sigma_s_mm", c.sensing.sigma_s_mm, 0.0, 100.0, "sensing noise std per axis (mm)");

  auto& ch = c.channel;
  v.field("channel", "psnr_db", ch.psnr_db, -20.0, 120.0, "PSNR of the link (dB); sigma^2 = 480000 mm^2 / 10^(PSNR/10)");
  v.field("channel", "train_psnr_lo_db", ch.train_psnr_lo_db, -20.0, 120.0, "training PSNR range, low end (dB)");
  v.field("channel", "train_psnr_hi_db", ch.train_psnr_hi_db, -20.0, 120.0, "training PSNR range, high end (dB)");
  v.choice("channel", "loss_model", ch.loss_model, {"none", "bernoulli", "gilbert_elliott"}, "packet loss model");
  v.field("channel", "loss_p", ch.loss_p, 0.0, 1.0, "Bernoulli loss probability per packet");
  v.field("channel", "ge_p_good_to_bad", ch.ge_p_good_to_bad, 0.0, 1.0, "Gilbert-Elliott P(good -> bad) per slot");
  v.field("channel", "ge_p_bad_to_good", ch.ge_p_bad_to_good, 0.0, 1.0, "Gilbert-Elliott P(bad -> good) per slot");
  v.field("channel", "ge_loss_good", ch.ge_loss_good, 0.0, 1.0, "loss probability in the good state");
  v.field("channel", "ge_loss_bad", ch.ge_loss_bad, 0.0, 1.0, "loss probability in the bad state");
  v.field("channel", "delay_slots", ch.delay_slots, 0, 1000, "constant delivery delay (slots)");
  v.field("channel", "disturbance", ch.disturbance, "random force on the hand, std scaled with sigma");
  v.field("channel", "disturbance_n_per_mm", ch.disturbance_n_per_mm, 0.0, 100.0, "force std (N) per mm of sigma");
  v.choice("channel", "power_model", ch.power_model, {"per_packet", "average"},
           "transmit power: per_packet (every packet at psnr_db) or average (the energy view: the average power of sending every slot, spent on the packets sent)");
  v.field("channel", "committed_dc", ch.committed_dc, 0.0, 1.0,
          "average power model: the duty cycle d committed to before an episode; a packet's channel noise variance is sigma_c^2 * max(d, 10^(-peak_to_average_db/10))");
  v.field("channel", "peak_to_average_db", ch.peak_to_average_db, 0.0, 30.0,
          "average power model: cap of a packet's power over the average power (dB)");
  v.field("channel", "budget_burst", ch.budget_burst, 0.0, 1e4,
          "average power model: 0 = off; >= 1 holds the sends to the committed duty cycle, saving up at most this many packets");

  v.field("reward", "delta_l_mm", c.reward.delta_l_mm, 1e-6, 1e4, "Huber threshold delta_l (mm)");
  v.field("reward", "delta_u_mm", c.reward.delta_u_mm, 1e-6, 1e4, "control-error bound delta_u (mm), > delta_l");
  v.field("reward", "delta_l_per_sigma", c.reward.delta_l_per_sigma, 0.0, 100.0, "delta_l grows by this times the noise's RMS norm sigma*sqrt(3) (mm/mm)");
  v.field("reward", "delta_u_per_sigma", c.reward.delta_u_per_sigma, 0.0, 100.0, "delta_u grows by this times the noise's RMS norm sigma*sqrt(3) (mm/mm)");

  auto& k = c.control;
  v.field("control", "k_max", k.k_max, 0.0, 1000.0, "maximum control gain K_max (1/s)");
  v.field("control", "fixed_gain", k.fixed_gain, 0.0, 1000.0, "gain of fixed-gain schemes (1/s)");
  v.field("control", "v_max_m_s", k.v_max_m_s, 0.0, 10.0, "Cartesian speed limit of the hand (m/s)");
  v.field("control", "a_max_m_s2", k.a_max_m_s2, 0.0, 100.0, "Cartesian acceleration limit of the hand (m/s^2)");
  v.field("control", "feedforward", k.feedforward, "add the receiver's velocity estimate to the P command");
  v.field("control", "gain_schedule_psnr_db", k.gain_schedule_psnr_db, -20.0, 120.0,
          "PSNRs of the gain schedule, increasing (empty: the fixed gain at every PSNR)");
  v.field("control", "gain_schedule", k.gain_schedule, 0.0, 1000.0,
          "gain K (1/s) of fixed-gain schemes at each gain_schedule_psnr_db, linear in PSNR between them");

  auto& e = c.episode;
  v.field("episode", "warmup_slots", e.warmup_slots, 0, 100000, "T: slots with a_i = 1 at the start of an episode");
  v.field("episode", "length_slots", e.length_slots, 1, 100000000, "slots per episode, warm-up included");
  v.field("episode", "max_steps", e.max_steps, 0, 100000000, "truncation limit in slots (0 = none)");

  auto& f = c.sfe;
  v.field("sfe", "velocity_scale_mm", f.velocity_scale_mm, 1e-6, 1e4, "velocities (mm/slot) are divided by this before MINE");
  v.field("sfe", "lr", f.lr, 1e-7, 1.0, "Adam learning rate");
  v.field("sfe", "batch", f.batch, 1, 1000000, "batch size");
  v.field("sfe", "steps", f.steps, 1, 100000000, "training steps");
  v.field("sfe", "ema_gamma", f.ema_gamma, 1e-6, 1.0, "moving-average weight for E[e^T]");
  v.field("sfe", "max_lag_slots", f.max_lag_slots, 1, 100000, "training pairs are tau in [1, max] slots apart (log-uniform)");

  auto& r = c.sfr;
  v.field("sfr", "history", r.history, 1, 10000, "T: input window (slots)");
  v.field("sfr", "horizon", r.horizon, 1, 10000, "M: predicted slots");
  v.field("sfr", "layers", r.layers, 1, 16, "LSTM layers in encoder and decoder");
  v.field("sfr", "hidden", r.hidden, 1, 4096, "LSTM hidden units");
  v.field("sfr", "velocity_scale_mm", r.velocity_scale_mm, 1e-6, 1e4, "predicted velocities (mm/slot) are divided by this");
  v.field("sfr", "input_scale_mm", r.input_scale_mm, 1e-6, 1e4, "received velocities enter as asinh(V / this) (mm/slot)");
  v.field("sfr", "lr", r.lr, 1e-7, 1.0, "Adam learning rate");
  v.field("sfr", "batch", r.batch, 1, 1000000, "batch size");
  v.field("sfr", "steps", r.steps, 1, 100000000, "training steps");
  v.choice("sfr", "receiver", r.receiver, {"streaming", "windowed"}, "per-slot SFR: stateful encoder, or re-encode the last T");
  v.field("sfr", "long_window_slots", r.long_window_slots, 0, 100000, "half the training batches read T..this slots (0: always T)");
  v.field("sfr", "closed_loop_fraction", r.closed_loop_fraction, 0.0, 1.0, "share of training windows whose unsent slots hold the receiver's own reconstructions (0-1)");
  v.field("sfr", "anchor_weight_mm", r.anchor_weight_mm, 1e-3, 1e4, "y_1's loss term (denoising the last received position) is weighted c^2/(c^2 + sigma_c^2)");

  auto& a = c.agents;
  v.field("agents", "gamma", a.gamma, 0.0, 1.0, "discount factor");
  v.field("agents", "lr", a.lr, 1e-7, 1.0, "Adam learning rate");
  v.field("agents", "polyak_rho", a.polyak_rho, 0.0, 1.0, "target update weight: theta' <- rho theta + (1-rho) theta'");
  v.field("agents", "batch", a.batch, 1, 1000000, "minibatch size");
  v.field("agents", "replay", a.replay, 1, 100000000, "replay buffer capacity (transitions)");
  v.field("agents", "updates_per_episode", a.updates_per_episode, 0, 100000, "N_u");
  v.field("agents", "eps_start", a.eps_start, 0.0, 1.0, "initial epsilon");
  v.field("agents", "eps_decay", a.eps_decay, 0.0, 1.0, "epsilon decrement per episode");
  v.field("agents", "eps_min", a.eps_min, 0.0, 1.0, "epsilon floor");
  v.field("agents", "p_a", a.p_a, 0.0, 1.0, "exploration draws a ~ B(p_a)");
  v.field("agents", "td3_policy_noise_var", a.td3_policy_noise_var, 0.0, 10.0, "target policy noise variance sigma_pi^2");
  v.field("agents", "td3_noise_clip", a.td3_noise_clip, 0.0, 10.0, "target policy noise clip");
  v.field("agents", "td3_policy_delay", a.td3_policy_delay, 1, 1000, "tau_d: critic updates per actor/target update");
  v.field("agents", "td3_expl_var", a.td3_expl_var, 0.0, 10.0, "exploration noise variance delta_a^2");
  v.field("agents", "td3_expl_decay", a.td3_expl_decay, 0.0, 1.0, "eta_a: exploration variance decay per episode");
  v.field("agents", "td3_gain_prior", a.td3_gain_prior, 0.0, 100.0,
          "w: weight of the TD3 actor's pull toward the fixed gain control.fixed_gain (0: off)");
  v.choice("agents", "reward_norm", a.reward_norm, {"sigma", "none"},
           "learners see r / (10 delta_l(sigma)^2) per episode (sigma) or r / 100 mm^2 (none)");
  v.choice("agents", "update_features", a.update_features, {"paper", "mirror"},
           "the update agent's network input: the paper's [m, tau, sigma^2] (paper), or those and the error the Tx "
           "expects if it skips, from its noise-free copy of the Rx (mirror; docs/rl.md \"What the Tx can know\")");
  v.field("agents", "target_dc", a.target_dc, 0.0, 1.0,
          "rate knob: the update agent's duty cycle target, met by a learned cost per send (0: off, the paper's reward)");
  v.choice("agents", "target_dc_mode", a.target_dc_mode, {"cap", "set"},
           "the rate knob's constraint: DC <= target_dc with a cost per send >= 0 (cap), or DC = target_dc with a cost "
           "of either sign, a bonus per send where the reward alone sends less (set)");
  v.field("agents", "target_dc_step", a.target_dc_step, 1e-6, 10.0, "dual step of the send cost per episode (scaled reward units)");
  v.field("agents", "target_dc_knots", a.target_dc_knots, 2, 100, "PSNR knots of the send cost over the training range");
  v.field("agents", "target_dc_greedy_every", a.target_dc_greedy_every, 0, 1000,
          "k > 0: every k-th episode the update agent plays greedily and the send cost steps on its duty cycle only; "
          "0: on the greedy choices of every episode");
  v.field("agents", "send_temperature", a.send_temperature, 0.0, 10.0,
          "T > 0: the D3QN update agent sends with probability sigmoid((Q(s,1) - Q(s,0)) / T), drawn by error diffusion, "
          "in training and in its policy file; 0: argmax Q (scaled reward units)");
  v.field("agents", "gain_hold", a.gain_hold, 1, 1200,
          "slots per gain decision: the learned gain agent chooses k every N slots and holds it, learning from one "
          "transition per decision discounted by gamma^N; 1: a decision per slot (the paper)");
  v.field("agents", "d3qn_target_every", a.d3qn_target_every, 1, 1000, "D3QN target update every this many updates after an episode");
  v.field("agents", "ppo_gae_lambda", a.ppo_gae_lambda, 0.0, 1.0, "Case 7 (PPO): GAE lambda");
  v.field("agents", "ppo_clip", a.ppo_clip, 0.0, 1.0, "PPO clipped-objective epsilon");
  v.field("agents", "ppo_lr", a.ppo_lr, 1e-7, 1.0, "PPO Adam learning rate (every PPO network)");
  v.field("agents", "ppo_epochs", a.ppo_epochs, 1, 1000, "PPO passes over each episode's rollout");
  v.field("agents", "ppo_minibatch", a.ppo_minibatch, 1, 1000000, "PPO minibatch (slots); a pass over a rollout of n slots takes floor(n / this)");
  v.field("agents", "ppo_entropy_coef", a.ppo_entropy_coef, 0.0, 10.0, "PPO entropy bonus c_H");
  v.field("agents", "ppo_max_grad_norm", a.ppo_max_grad_norm, 0.0, 1000.0, "PPO gradient-norm clip (0: none)");
  v.field("agents", "ppo_init_log_std", a.ppo_init_log_std, -10.0, 2.0, "PPO initial log sigma of the gain agent (k units)");
  v.field("agents", "episodes", a.episodes, 1, 100000000, "training episodes");

  auto& o = c.op;
  v.choice("operator", "kind", o.kind, {"text", "shapes", "gestures", "mixed"}, "what the synthetic operator draws");
  v.field("operator", "speed_lo_mm_s", o.speed_lo_mm_s, 0.1, 10000.0, "slowest stroke peak speed (mm/s)");
  v.field("operator", "speed_hi_mm_s", o.speed_hi_mm_s, 0.1, 10000.0, "fastest stroke peak speed (mm/s)");
  v.field("operator", "tremor_rms_mm", o.tremor_rms_mm, 0.0, 10.0, "physiological tremor RMS (mm)");
  v.field("operator", "tremor_lo_hz", o.tremor_lo_hz, 0.1, 59.0, "tremor band, low edge (Hz)");
  v.field("operator", "tremor_hi_hz", o.tremor_hi_hz, 0.1, 59.0, "tremor band, high edge (Hz)");
  v.field("operator", "drift_mm_s", o.drift_mm_s, 0.0, 100.0, "slow drift speed scale (mm/s)");
  v.field("operator", "pause_prob", o.pause_prob, 0.0, 1.0, "probability of a pause after a stroke");

  auto& dr = c.drive;
  v.field("drive", "joint_bandwidth_hz", dr.joint_bandwidth_hz, 0.1, 100.0, "natural frequency of the joint PD loops (Hz)");
  v.field("drive", "joint_damping_ratio", dr.joint_damping_ratio, 0.05, 10.0, "damping ratio of the joint PD loops");
  v.field("drive", "ik_damping", dr.ik_damping, 0.0, 1.0, "damped-least-squares lambda of the IK (m, rad)");
  v.field("drive", "orientation_gain_s", dr.orientation_gain_s, 0.0, 1000.0, "gain holding the hand axis (1/s)");
  v.field("drive", "hand_tilt_length_m", dr.hand_tilt_length_m, 0.0, 100.0,
          "the hand tilts outwards by atan(r / L), r its horizontal distance from the workspace origin (m; 0: straight down)");
  v.field("drive", "nullspace_gain_s", dr.nullspace_gain_s, 0.0, 1000.0, "null-space pull towards the home posture (1/s)");
  v.field("drive", "limit_margin_rad", dr.limit_margin_rad, 0.0, 0.5, "the IK keeps this far inside the joint limits (rad)");
  v.field("drive", "table", dr.table, "a table plane at the base height that the arm collides with");

  v.field("data", "train_samples", c.data.train_samples, 1, 100000000, "training samples (paper: 700000)");
  v.field("data", "val_samples", c.data.val_samples, 0, 100000000, "validation samples, where every choice is made (paper size: 60000)");
  v.field("data", "test_samples", c.data.test_samples, 1, 100000000, "test samples, reported once (paper: 120000)");
  v.field("data", "trajectory_samples", c.data.trajectory_samples, 2, 100000000, "samples per trajectory file; train/val/test split by trajectory");

  auto& en = c.env;
  v.text("env", "trajectories", en.trajectories, "\"synthetic\" or a trajectory CSV file / directory of CSV files");
  v.choice("env", "psnr_mode", en.psnr_mode, {"fixed", "train_range"}, "fixed: channel.psnr_db; train_range: uniform per episode");
  v.choice("env", "update_policy", en.update_policy, {"external", "always", "every_s", "model"}, "who plays the update agent");
  v.choice("env", "gain_policy", en.gain_policy, {"external", "fixed", "model"}, "who plays the gain agent");
  v.field("env", "every_s", en.every_s, 1, 1000, "S of the every-S update policy");
  v.text("env", "sfe_model", en.sfe_model, "SFE (MINE) model file; empty: distance fallback");
  v.text("env", "sfr_model", en.sfr_model, "SFR (LSTM) model file; empty: hold the last value");
  v.text("env", "update_model", en.update_model, "trained update policy file (update_policy = model)");
  v.text("env", "gain_model", en.gain_model, "trained gain policy file (gain_policy = model)");
  v.field("env", "start_at_target", en.start_at_target, "reset the arm with the hand at the first target");
  v.field("env", "tx_mirror", en.tx_mirror,
          "the Tx runs a noise-free copy of the Rx on what it sends, so it knows what the Rx shows if it skips "
          "(set by agents.update_features = \"mirror\")");

  auto& fb = c.feedback;
  v.field("feedback", "enabled", fb.enabled,
          "the Rx sends its state back every slot; the Tx's copy of the Rx restarts from what arrives (beyond the paper)");
  v.field("feedback", "delay_slots", fb.delay_slots, 0, 1000, "slots between the Rx's state and its arrival at the Tx (0: the Tx knows it exactly)");
  v.field("feedback", "loss_p", fb.loss_p, 0.0, 1.0, "probability that a slot's feedback is lost");
}

std::string fmt_double(double x) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, x);
  std::string s(buf, p);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a TOML float
  return s;
}

std::string key_of(std::string_view section, std::string_view name) {
  return section.empty() ? std::string(name) : std::string(section) + "." + std::string(name);
}

struct Printer {
  std::ostringstream out;
  bool comments;
  std::string current = "";
  void header(std::string_view section, std::string_view doc) {
    if (section != current) {
      out << "\n[" << section << "]\n";
      current = section;
    }
    if (comments) out << "# " << doc << "\n";
  }
  void field(std::string_view sec, std::string_view name, double& x, double lo, double hi, std::string_view doc) {
    std::ostringstream d;
    d << doc << "; range [" << lo << ", " << hi << "]";
    header(sec, d.str());
    out << name << " = " << fmt_double(x) << "\n";
  }
  void field(std::string_view sec, std::string_view name, int64_t& x, int64_t lo, int64_t hi, std::string_view doc) {
    std::ostringstream d;
    d << doc << "; integer in [" << lo << ", " << hi << "]";
    header(sec, d.str());
    out << name << " = " << x << "\n";
  }
  void field(std::string_view sec, std::string_view name, uint64_t& x, double, double, std::string_view doc) {
    header(sec, std::string(doc) + "; integer >= 0");
    out << name << " = " << x << "\n";
  }
  void field(std::string_view sec, std::string_view name, bool& x, std::string_view doc) {
    header(sec, std::string(doc) + "; true or false");
    out << name << " = " << (x ? "true" : "false") << "\n";
  }
  void field(std::string_view sec, std::string_view name, Vec3d& x, double lo, double hi, std::string_view doc) {
    std::ostringstream d;
    d << doc << "; 3 numbers in [" << lo << ", " << hi << "]";
    header(sec, d.str());
    out << name << " = [" << fmt_double(x[0]) << ", " << fmt_double(x[1]) << ", " << fmt_double(x[2]) << "]\n";
  }
  void field(std::string_view sec, std::string_view name, std::vector<double>& x, double lo, double hi,
             std::string_view doc) {
    std::ostringstream d;
    d << doc << "; numbers in [" << lo << ", " << hi << "]";
    header(sec, d.str());
    out << name << " = [";
    for (size_t i = 0; i < x.size(); ++i) out << (i ? ", " : "") << fmt_double(x[i]);
    out << "]\n";
  }
  void text(std::string_view sec, std::string_view name, std::string& x, std::string_view doc) {
    header(sec, doc);
    out << name << " = \"" << x << "\"\n";
  }
  void choice(std::string_view sec, std::string_view name, std::string& x, std::initializer_list<const char*> ch,
              std::string_view doc) {
    std::string d = std::string(doc) + "; one of";
    for (auto* c : ch) d += std::string(" ") + c;
    header(sec, d);
    out << name << " = \"" << x << "\"\n";
  }
};

struct Lister {
  std::vector<std::string> keys;
  template <class T, class... R>
  void field(std::string_view sec, std::string_view name, T&, R&&...) { keys.push_back(key_of(sec, name)); }
  void choice(std::string_view sec, std::string_view name, std::string&, std::initializer_list<const char*>,
              std::string_view) {
    keys.push_back(key_of(sec, name));
  }
  void text(std::string_view sec, std::string_view name, std::string&, std::string_view) { keys.push_back(key_of(sec, name)); }
};

struct Parser {
  const toml::table& root;
  std::string source;
  std::set<std::string> known;
  bool with_lines = true;  // messages name source:line (a file) or the source alone (Config::set)

  std::string where(const toml::node& n) const {
    if (!with_lines) return source;
    const auto& src = n.source();
    return source + ":" + std::to_string(src.begin.line);
  }
  const toml::node* find(std::string_view sec, std::string_view name) {
    known.insert(key_of(sec, name));
    if (sec.empty()) return root.get(name);
    const toml::node* s = root.get(sec);
    if (!s || !s->is_table()) return nullptr;
    return s->as_table()->get(name);
  }
  [[noreturn]] void fail(const toml::node& n, std::string_view sec, std::string_view name, const std::string& msg) {
    throw Error(where(n) + ": " + key_of(sec, name) + " " + msg);
  }
  double number(const toml::node& n, std::string_view sec, std::string_view name) {
    if (auto v = n.as_floating_point()) return v->get();
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(n, sec, name, "must be a number");
  }
  static std::string num_str(double x) {
    std::ostringstream o;
    o << x;
    return o.str();
  }
  void check_range(const toml::node& n, std::string_view sec, std::string_view name, double x, double lo, double hi) {
    if (!std::isfinite(x) || x < lo || x > hi)
      fail(n, sec, name, "= " + num_str(x) + " is out of range [" + num_str(lo) + ", " + num_str(hi) + "]");
  }
  void field(std::string_view sec, std::string_view name, double& x, double lo, double hi, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    double v = number(*n, sec, name);
    check_range(*n, sec, name, v, lo, hi);
    x = v;
  }
  void field(std::string_view sec, std::string_view name, int64_t& x, int64_t lo, int64_t hi, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto v = n->as_integer();
    if (!v) fail(*n, sec, name, "must be an integer");
    if (v->get() < lo || v->get() > hi)
      fail(*n, sec, name,
           "= " + std::to_string(v->get()) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    x = v->get();
  }
  void field(std::string_view sec, std::string_view name, uint64_t& x, double, double, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto v = n->as_integer();
    if (!v) fail(*n, sec, name, "must be an integer");
    if (v->get() < 0) fail(*n, sec, name, "= " + std::to_string(v->get()) + " must be >= 0");
    x = static_cast<uint64_t>(v->get());
  }
  void field(std::string_view sec, std::string_view name, bool& x, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto v = n->as_boolean();
    if (!v) fail(*n, sec, name, "must be true or false");
    x = v->get();
  }
  void field(std::string_view sec, std::string_view name, Vec3d& x, double lo, double hi, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto arr = n->as_array();
    if (!arr || arr->size() != 3) fail(*n, sec, name, "must be an array of 3 numbers");
    Vec3d out{};
    for (size_t i = 0; i < 3; ++i) {
      out[i] = number(*arr->get(i), sec, name);
      check_range(*n, sec, name, out[i], lo, hi);
    }
    x = out;
  }
  void field(std::string_view sec, std::string_view name, std::vector<double>& x, double lo, double hi, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto arr = n->as_array();
    if (!arr || arr->size() > 64) fail(*n, sec, name, "must be an array of at most 64 numbers");
    std::vector<double> out;
    for (size_t i = 0; i < arr->size(); ++i) {
      out.push_back(number(*arr->get(i), sec, name));
      check_range(*n, sec, name, out.back(), lo, hi);
    }
    x = out;
  }
  void text(std::string_view sec, std::string_view name, std::string& x, std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto v = n->as_string();
    if (!v) fail(*n, sec, name, "must be a string");
    if (v->get().size() > 4096) fail(*n, sec, name, "is longer than 4096 characters");
    x = v->get();
  }
  void choice(std::string_view sec, std::string_view name, std::string& x, std::initializer_list<const char*> ch,
              std::string_view) {
    const toml::node* n = find(sec, name);
    if (!n) return;
    auto v = n->as_string();
    if (!v) fail(*n, sec, name, "must be a string");
    std::string allowed;
    for (auto* c : ch) {
      if (v->get() == c) {
        x = v->get();
        return;
      }
      allowed += std::string(allowed.empty() ? "" : ", ") + c;
    }
    fail(*n, sec, name, "= \"" + v->get() + "\" is not one of: " + allowed);
  }

  void reject_unknown() {
    for (const auto& [k, node] : root) {
      std::string key(k.str());
      if (node.is_table()) {
        for (const auto& [k2, node2] : *node.as_table()) {
          std::string full = key + "." + std::string(k2.str());
          if (!known.count(full)) throw Error(where(node2) + ": unknown key '" + full + "'");
        }
      } else if (!known.count(key)) {
        throw Error(where(node) + ": unknown key '" + key + "'");
      }
    }
  }
};

}  // namespace

Config Config::from_toml(std::string_view text, std::string_view source) {
  toml::table tbl;
  try {
    tbl = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw Error(std::string(source) + ":" + std::to_string(e.source().begin.line) + ": TOML syntax error: " +
                std::string(e.description()));
  }
  Config c;
  Parser p{tbl, std::string(source), {}};
  // Sections must be tables.
  visit(c, p);
  std::set<std::string> sections;
  for (auto& k : p.known)
    if (auto dot = k.find('.'); dot != std::string::npos) sections.insert(k.substr(0, dot));
  for (const auto& [k, node] : tbl) {
    std::string key(k.str());
    if (sections.count(key) && !node.is_table())
      throw Error(p.where(node) + ": '" + key + "' must be a table ([" + key + "])");
  }
  p.reject_unknown();
  c.validate();
  return c;
}

void Config::set(std::string_view dotted_key, std::string_view toml_value, std::string_view where) {
  const std::string w(where), key(dotted_key);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + std::string(toml_value), w);
  } catch (const toml::parse_error& e) {
    throw Error(w + ": " + key + " = " + std::string(toml_value) + " is not a TOML value (" + std::string(e.description()) + ")");
  }
  const toml::node& value = *parsed.get("v");
  toml::table root;
  const size_t dot = key.find('.');
  if (dot == std::string::npos) {
    value.visit([&](const auto& v) { root.insert(key, v); });
  } else {
    toml::table section;
    value.visit([&](const auto& v) { section.insert(key.substr(dot + 1), v); });
    root.insert(key.substr(0, dot), std::move(section));
  }
  Parser p{root, w, {}, false};
  visit(*this, p);
  p.reject_unknown();
}

Config Config::from_file(const std::string& path) {
  return from_toml(read_file(path, kMaxConfigBytes), path);
}

std::string Config::to_toml(bool with_comments) const {
  Config copy = *this;
  Printer p;
  p.comments = with_comments;
  if (with_comments)
    p.out << "# isc3 configuration. Every key is optional; missing keys keep these defaults.\n"
             "# Units: mm, s, dB unless a name says otherwise.\n";
  visit(copy, p);
  return p.out.str();
}

void Config::validate() const {
  auto need = [](bool ok, const std::string& msg) {
    if (!ok) throw Error("config: " + msg);
  };
  for (int i = 0; i < 3; ++i) {
    need(spaces.touch_lo_mm[i] < spaces.touch_hi_mm[i], "spaces.touch_lo_mm must be below spaces.touch_hi_mm on every axis");
    need(spaces.panda_lo_mm[i] < spaces.panda_hi_mm[i], "spaces.panda_lo_mm must be below spaces.panda_hi_mm on every axis");
  }
  need(channel.train_psnr_lo_db <= channel.train_psnr_hi_db, "channel.train_psnr_lo_db must be <= channel.train_psnr_hi_db");
  need(channel.budget_burst == 0 || channel.budget_burst >= 1,
       "channel.budget_burst = " + std::to_string(channel.budget_burst) + " must be 0 (off) or at least 1 packet");
  need(reward.delta_l_per_sigma <= reward.delta_u_per_sigma,
       "reward.delta_l_per_sigma = " + std::to_string(reward.delta_l_per_sigma) + " must not exceed reward.delta_u_per_sigma = " +
           std::to_string(reward.delta_u_per_sigma) + " (delta_u must stay above delta_l at every noise level)");
  need(reward.delta_l_mm < reward.delta_u_mm,
       "reward.delta_l_mm = " + std::to_string(reward.delta_l_mm) + " must be below reward.delta_u_mm = " +
           std::to_string(reward.delta_u_mm));
  need(control.fixed_gain <= control.k_max, "control.fixed_gain must be <= control.k_max");
  need(control.gain_schedule.size() == control.gain_schedule_psnr_db.size(),
       "control.gain_schedule has " + std::to_string(control.gain_schedule.size()) + " gains for " +
           std::to_string(control.gain_schedule_psnr_db.size()) + " PSNRs in control.gain_schedule_psnr_db (one each)");
  for (size_t i = 0; i < control.gain_schedule.size(); ++i) {
    need(control.gain_schedule[i] <= control.k_max, "control.gain_schedule[" + std::to_string(i) + "] = " +
                                                         std::to_string(control.gain_schedule[i]) + " must be <= control.k_max");
    need(i == 0 || control.gain_schedule_psnr_db[i] > control.gain_schedule_psnr_db[i - 1],
         "control.gain_schedule_psnr_db must be increasing (entry " + std::to_string(i) + ")");
  }
  need(op.speed_lo_mm_s <= op.speed_hi_mm_s, "operator.speed_lo_mm_s must be <= operator.speed_hi_mm_s");
  need(op.tremor_lo_hz < op.tremor_hi_hz, "operator.tremor_lo_hz must be below operator.tremor_hi_hz");
  need(op.tremor_hi_hz < time.slot_hz / 2, "operator.tremor_hi_hz must be below the Nyquist rate time.slot_hz/2");
  need(agents.eps_min <= agents.eps_start, "agents.eps_min must be <= agents.eps_start");
  need(episode.warmup_slots < episode.length_slots, "episode.warmup_slots must be below episode.length_slots");
}

std::vector<std::string> config_keys() {
  Config c;
  Lister l;
  visit(c, l);
  return l.keys;
}

}  // namespace isc3
