#pragma once
// The one configuration of isc3: every default of docs/spec.md in one place (config.cpp, visit()).
// TOML file format; unknown keys and out-of-range values are errors that name the key, the value,
// the allowed range and the line. `isc3 config --defaults` prints the full default file.
//
// Units: SI inside the code, except where a field name says otherwise (`_mm`, `_db`, `_slots`).
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace isc3 {

using Vec3d = std::array<double, 3>;

struct TimeConfig {
  double slot_hz = 120.0;  // operator sample rate = one slot
  int64_t substeps = 10;   // physics steps per slot (1200 Hz)
};

struct SpacesConfig {
  Vec3d touch_lo_mm{-105, -100, -220};
  Vec3d touch_hi_mm{263, 150, 100};
  Vec3d panda_lo_mm{-200, -200, 0};
  Vec3d panda_hi_mm{200, 200, 400};
  Vec3d workspace_origin_m{0.45, 0.0, 0.10};  // Panda-space mm origin in the robot base frame
};

struct SensingConfig {
  double sigma_s_mm = 0.025;  // pen resolution, per axis
};

struct ChannelConfig {
  double psnr_db = 30.0;           // evaluation default; training draws from [train_psnr_lo, hi]
  double train_psnr_lo_db = 10.0;
  double train_psnr_hi_db = 50.0;
  std::string loss_model = "none";  // none | bernoulli | gilbert_elliott
  double loss_p = 0.0;              // Bernoulli loss probability
  double ge_p_good_to_bad = 0.01;   // Gilbert-Elliott transition probabilities per slot
  double ge_p_bad_to_good = 0.25;
  double ge_loss_good = 0.0;        // loss probability in each state
  double ge_loss_bad = 0.8;
  int64_t delay_slots = 0;          // constant delivery delay d
  bool disturbance = false;         // random force on the hand scaled with sigma
  double disturbance_n_per_mm = 0.05;  // force std (N) per mm of channel sigma
  // Transmit power (docs/env.md "The energy view"). per_packet: every packet gets the PSNR's noise (the
  // paper). average: the Tx has the average power of sending every slot and spends it on the packets it
  // sends; with a committed duty cycle d a packet's channel noise variance is sigma_c^2 * max(d, floor),
  // floor = 10^(-peak_to_average_db / 10).
  std::string power_model = "per_packet";  // per_packet | average
  double committed_dc = 1.0;               // d: the duty cycle committed to before the episode (average)
  double peak_to_average_db = 10.0;        // a packet's power is at most this much above the average
  // average: 0 = off; >= 1 holds the Tx to its committed budget (docs/env.md "The budget guard"): after
  // the warm-up a send needs a token, tokens accrue at the rate that spends d x the episode's slots in
  // all, and at most budget_burst of them are saved up.
  double budget_burst = 0;
};

struct RewardConfig {
  double delta_l_mm = 5.0;
  double delta_u_mm = 20.0;
  // Beyond the paper: both thresholds may grow with the channel noise, δ(σ) = delta_mm + per_sigma · σ√3
  // (σ² per axis, so σ√3 is the noise's RMS norm). When e > δ_l the reward pays at most δ_l²/2 for a
  // skipped slot, so at 20-30 dB, where the noise alone keeps e far above 5 mm, a constant δ_l makes
  // sending the better choice whatever δ_u is. Calibrated defaults (docs/rl.md "Reward calibration"):
  // δ_l = 5 + 0.2 σ√3 and δ_u = 20 + 0.5 σ√3 (at 20 / 30 / 40 dB: δ_l 29 / 12.6 / 7.4 mm, δ_u 80 / 39 / 26 mm);
  // 0 and 0 give the paper's constant thresholds.
  double delta_l_per_sigma = 0.2;
  double delta_u_per_sigma = 0.5;
};

struct ControlConfig {
  double k_max = 30.0;          // s^-1
  double fixed_gain = 15.0;     // s^-1, for fixed-gain schemes
  double v_max_m_s = 1.7;       // Panda Cartesian translation limits
  double a_max_m_s2 = 13.0;
  bool feedforward = false;     // v = V_rx/dt + K (x~ - x̄)
  // A gain per noise level for the fixed-gain schemes (docs/env.md "Gain schedule"): K at each PSNR,
  // linear in PSNR between the points; empty: fixed_gain everywhere.
  std::vector<double> gain_schedule_psnr_db;
  std::vector<double> gain_schedule;  // s^-1, one per gain_schedule_psnr_db
};

struct EpisodeConfig {
  int64_t warmup_slots = 80;    // T: a_i = 1 during warm-up
  int64_t length_slots = 1200;  // slots per episode (trajectory segment), warm-up included
  int64_t max_steps = 0;        // truncation limit, 0 = none
};

struct SfeConfig {
  double velocity_scale_mm = 1.0;  // V / scale enters the MINE network (docs/si.md)
  double lr = 1e-3;
  int64_t batch = 512;
  int64_t steps = 3000;
  double ema_gamma = 0.01;         // moving-average weight of E[e^T] for the bias correction
  int64_t max_lag_slots = 120;     // training pairs (V_i, V_i-tau), tau log-uniform in [1, max]
};

struct SfrConfig {
  int64_t history = 80;    // T
  int64_t horizon = 20;    // M
  int64_t layers = 3;
  int64_t hidden = 64;
  double velocity_scale_mm = 1.0;     // outputs: y = V / scale
  double input_scale_mm = 100.0;      // inputs: asinh(V_received / scale) (docs/si.md)
  double lr = 1e-3;
  int64_t batch = 64;
  int64_t steps = 2000;
  std::string receiver = "streaming";  // streaming (stateful encoder) | windowed (re-encode T per slot)
  int64_t long_window_slots = 240;     // half the batches read a window of T..this (0: always T)
  double closed_loop_fraction = 0.0;   // share of training windows run through the receiver with DC < 1
  double anchor_weight_mm = 5.0;       // c: y_1's loss term is weighted c²/(c² + σ_c²) (docs/si.md)
};

struct AgentsConfig {
  double gamma = 0.99;
  double lr = 1e-3;
  double polyak_rho = 0.005;
  int64_t batch = 1024;
  int64_t replay = 1000000;
  int64_t updates_per_episode = 20;  // N_u
  double eps_start = 1.0;
  double eps_decay = 7e-4;
  double eps_min = 0.05;
  double p_a = 0.4;                  // exploration a ~ B(p_a)
  double td3_policy_noise_var = 0.2;
  double td3_noise_clip = 0.1;
  int64_t td3_policy_delay = 3;
  double td3_expl_var = 0.2;
  double td3_expl_decay = 0.999;
  double td3_gain_prior = 0.0;  // w of TD3's prior toward the fixed gain (docs/rl.md "The learned gain"); 0: off
  int64_t d3qn_target_every = 3;     // D3QN target update when j mod this = 0, j = 1..N_u
  double target_dc = 0.0;            // the rate knob: duty cycle the send cost aims at (docs/rl.md "The rate knob"); 0: off
  std::string target_dc_mode = "cap";  // the knob's constraint: cap (DC ≤ D, λ ≥ 0) | set (DC = D, λ of either sign)
  double target_dc_step = 0.05;      // η: dual step of the send cost per episode
  int64_t target_dc_knots = 5;       // PSNR knots of the send cost over the training range
  int64_t target_dc_greedy_every = 0;  // k > 0: every k-th episode T plays greedily and only those steer the cost
  int64_t gain_hold = 1;             // N > 1: the gain agent decides every N slots and holds k (docs/rl.md "A gain decision that lasts")
  double send_temperature = 0.0;     // T > 0: D3QN's update agent sends with p = σ(ΔQ / T) by error diffusion (docs/rl.md "The soft send"); 0: argmax
  std::string update_features = "paper";  // the update network's input: paper [m, τ̂, σ²] | mirror (+ ê_skip)
  std::string reward_norm = "sigma"; // rewards enter the learners over 10 δ_l(σ)² (sigma) or over 100 mm² (none)
  double ppo_gae_lambda = 0.95;      // Case 7 (PPO): GAE λ
  double ppo_clip = 0.2;             // clipped-objective ε
  double ppo_lr = 3e-4;              // Adam learning rate of every PPO network
  int64_t ppo_epochs = 4;            // passes over each rollout
  int64_t ppo_minibatch = 300;       // slots per minibatch step
  double ppo_entropy_coef = 0.0;     // c_H
  double ppo_max_grad_norm = 0.5;    // gradient-norm clip
  double ppo_init_log_std = -0.5;    // initial log σ of the gain agent's Gaussian
  int64_t episodes = 1400;  // ε reaches ε_min = 0.05 at episode 1357 with the paper's ε_d = 7e-4
};

struct OperatorConfig {
  std::string kind = "mixed";        // text | shapes | gestures | mixed
  double speed_lo_mm_s = 20.0;
  double speed_hi_mm_s = 200.0;
  double tremor_rms_mm = 0.1;
  double tremor_lo_hz = 8.0;
  double tremor_hi_hz = 12.0;
  double drift_mm_s = 0.5;           // slow drift speed scale
  double pause_prob = 0.15;          // chance of a pause after a stroke
};

struct DriveConfig {            // the Panda's drive system G (docs/panda.md)
  double joint_bandwidth_hz = 10.0;   // natural frequency of the joint PD loops
  double joint_damping_ratio = 1.0;
  double ik_damping = 0.02;           // damped-least-squares lambda
  double orientation_gain_s = 10.0;   // 1/s, holds the hand axis
  double hand_tilt_length_m = 0.4;    // the hand axis tilts outwards by atan(r / L) at horizontal distance r
                                      // from the workspace origin (0: straight down everywhere)
  double nullspace_gain_s = 1.0;      // 1/s, pull of the redundancy towards the home posture
  double limit_margin_rad = 0.05;     // the IK stays this far inside the joint limits
  bool table = true;                  // a table plane at the base that the arm can touch
};

struct DataConfig {
  int64_t train_samples = 60000;     // paper size: 700000 (use --samples)
  int64_t val_samples = 36000;       // validation: every choice is made here (paper size: 60000)
  int64_t test_samples = 72000;      // paper size: 120000
  int64_t trajectory_samples = 7200; // samples per trajectory file (60 s at 120 Hz)
};

struct EnvConfig {
  std::string trajectories = "synthetic";  // "synthetic" or a CSV file / directory of CSV files
  std::string psnr_mode = "train_range";   // fixed (channel.psnr_db) | train_range (uniform per episode)
  std::string update_policy = "external";  // external | always | every_s | model
  std::string gain_policy = "external";    // external | fixed | model
  int64_t every_s = 2;                     // S of the every-S update policy
  std::string sfe_model;                   // model files; empty = documented fallback
  std::string sfr_model;
  std::string update_model;
  std::string gain_model;
  bool start_at_target = true;             // reset the arm with the hand at the first target
  bool tx_mirror = false;                  // the Tx runs a noise-free copy of the Rx (TxView::rx_skip_mm)
};

// The return link (beyond the paper; docs/env.md "The feedback link"): every slot the Rx sends its
// state back to the Tx, which gets it delay_slots later unless it is lost.
struct FeedbackConfig {
  bool enabled = false;
  int64_t delay_slots = 5;  // slots between the Rx's state and its arrival at the Tx (0: the oracle)
  double loss_p = 0.0;      // probability that a slot's feedback is lost
};

struct Config {
  uint64_t seed = 1;
  TimeConfig time;
  SpacesConfig spaces;
  SensingConfig sensing;
  ChannelConfig channel;
  RewardConfig reward;
  ControlConfig control;
  EpisodeConfig episode;
  SfeConfig sfe;
  SfrConfig sfr;
  AgentsConfig agents;
  OperatorConfig op;
  DataConfig data;
  DriveConfig drive;
  EnvConfig env;
  FeedbackConfig feedback;

  double dt() const { return 1.0 / time.slot_hz; }

  // Parse TOML text (keys not given keep their defaults). `source` names the file in messages.
  static Config from_toml(std::string_view text, std::string_view source = "<string>");
  // Throws IoError when the file is missing, not a regular file, unreadable or larger than
  // kMaxConfigBytes; Error for its content.
  static Config from_file(const std::string& path);
  static constexpr size_t kMaxConfigBytes = size_t(1) << 20;
  // Sets one key by its dotted name ("agents.eps_decay", "seed") from a TOML value ("0.001", "true",
  // "\"text\"", "[1, 2, 3]"), with the checks of a file (unknown key, type, range); `where` starts the
  // messages (e.g. "sweep.toml:12"). Cross-field checks are left to validate().
  void set(std::string_view dotted_key, std::string_view toml_value, std::string_view where = "config");
  // The whole configuration as TOML, with a comment per key (units, range).
  std::string to_toml(bool with_comments = true) const;
  // Cross-field checks (lo < hi, ...). Throws isc3::Error.
  void validate() const;
};

// Every key as "section.name" (for docs and tests).
std::vector<std::string> config_keys();

}  // namespace isc3
