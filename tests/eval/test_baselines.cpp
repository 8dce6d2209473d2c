// The defining behaviour of each baseline (docs/baselines.md): Case 2 sends exactly every S, the
// deadband and send-on-delta send only above their threshold, the Kalman filter beats raw samples
// at low PSNR, predictors extrapolate what they should, SCPC and SemCCC learn what they claim.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "agents/baselines_classic.hpp"
#include "agents/evaluation.hpp"
#include "agents/schemes.hpp"
#include "agents/scpc.hpp"
#include "agents/semccc.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"
#include "core/synth_operator.hpp"
#include "envs/teleop_env.hpp"
#include "tests/support/circle.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;

namespace {

using test_support::circle;

// A models directory with the committed Case 3 gain policy alone: the bare network, without the
// recipe (case3.scheme.toml) that the shipped scheme runs with.
std::string bare_case3_models() {
  const std::string dir = test_support::fresh_temp_dir("isc3_bare", "case3");
  std::filesystem::copy_file(default_models_dir() + "/case3_gain.isc3nn", dir + "/case3_gain.isc3nn");
  return dir;
}

Config small_config() {
  Config c;
  c.episode.length_slots = 600;
  c.episode.warmup_slots = 20;
  c.env.psnr_mode = "fixed";
  return c;
}

// Runs a scheme for one episode; returns the per-slot infos.
std::vector<SlotInfo> run(const std::string& scheme, const Config& cfg, const Trajectory& traj, double psnr_db,
                          uint64_t seed = 7, const std::string& models = "/nonexistent") {
  const EnvBuilder b = EnvBuilder::for_scheme(scheme, cfg, models);
  const auto envp = b.make();
  TeleopEnv& env = *envp;
  env.reset(seed, b.episode_psnr_db(psnr_db), traj);
  std::vector<SlotInfo> out;
  SlotInfo s;
  do {
    s = env.step_auto();
    out.push_back(s);
  } while (!s.terminated && !s.truncated);
  return out;
}

double mean_error_after(const std::vector<SlotInfo>& v, long warmup) {
  double sum = 0;
  long n = 0;
  for (const auto& s : v)
    if (s.slot >= warmup) sum += s.e_mm, ++n;
  return sum / double(n);
}

TxView view(long slot, const Vec3mm& x, const Vec3mm& last_sent) {
  TxView t;
  t.slot = slot;
  t.x_hat_b_mm = x;
  t.last_sent_mm = last_sent;
  t.sigma2_mm2 = 1.0;
  return t;
}

}  // namespace

TEST(Case2, SendsExactlyEverySAfterWarmup) {
  const Config cfg = small_config();
  for (long S : {2, 3, 4}) {
    const auto v = run("case2:s=" + std::to_string(S), cfg, circle(200), 30);
    ASSERT_EQ(v.size(), 200u);
    for (const auto& s : v) {
      if (s.slot < cfg.episode.warmup_slots) EXPECT_EQ(s.a, 1);
      else EXPECT_EQ(s.a, s.slot % S == 0 ? 1 : 0) << "S=" << S << " slot " << s.slot;
    }
  }
}

TEST(Case1AndBound, NoiseFreeBoundBeatsCase1AtLowPsnr) {
  const Config cfg = small_config();
  const auto c1 = run("case1", cfg, circle(300), 20);
  const auto nf = run("noise_free", cfg, circle(300), 20);
  for (const auto& s : c1) EXPECT_EQ(s.a, 1);
  const double e1 = mean_error_after(c1, 20), e0 = mean_error_after(nf, 20);
  // At 20 dB σ ≈ 69 mm per axis: the bound is only the P controller's lag (v/K ≈ 8 mm at 120 mm/s).
  EXPECT_LT(e0, 15.0);
  EXPECT_GT(e1, 2 * e0);
}

TEST(Deadband, SendsOnlyAboveTheWeberThreshold) {
  TriggerRule rule;
  rule.weber_k = 0.05;
  rule.threshold_mm = 0.5;
  MirrorTrigger tx(std::make_unique<HoldPredictor>(), rule, "deadband_hold");
  Vec3mm last(100, 0, 200);  // |last| = 223.6 mm: threshold 11.18 mm
  tx.observe_sent(1, view(0, last, last));
  Rng rng(3);
  int sends = 0;
  for (long i = 1; i < 400; ++i) {
    const Vec3mm x = last + Vec3mm(rng.uniform(-15, 15), rng.uniform(-15, 15), 0);
    const int a = tx.act(Vec3mm::Zero(), view(i, x, last));
    const double dev = (x - last).norm(), thr = 0.05 * last.norm();
    EXPECT_EQ(a, dev > thr ? 1 : 0) << "deviation " << dev << " threshold " << thr;
    tx.observe_sent(a, view(i, x, last));
    if (a) last = x, ++sends;
  }
  EXPECT_GT(sends, 10);
  // The Weber rule scales with the magnitude: near the origin the floor threshold_mm rules.
  EXPECT_DOUBLE_EQ(rule.threshold(Vec3mm(1, 0, 0)), 0.5);
  EXPECT_DOUBLE_EQ(rule.threshold(Vec3mm(0, 300, 400)), 25.0);
}

TEST(Deadband, InTheEnvEverySendAfterWarmupExceedsTheThreshold) {
  const Config cfg = small_config();
  const EnvBuilder b = EnvBuilder::for_scheme("deadband_hold:k=0.02,thr=1", cfg, "");
  const auto envp = b.make();
  TeleopEnv& env = *envp;
  env.reset(5, 40.0, circle(300));
  auto* tx = dynamic_cast<MirrorTrigger*>(env.update_policy());
  ASSERT_NE(tx, nullptr);
  long sent = 0, n = 0;
  SlotInfo s;
  do {
    const TxView before = env.tx_view();
    s = env.step_auto();
    if (s.slot >= cfg.episode.warmup_slots) {
      ++n;
      const double thr = std::max(0.02 * before.last_sent_mm.norm(), 1.0);
      EXPECT_EQ(s.a, tx->last_deviation_mm() > thr ? 1 : 0);
      sent += s.a;
    }
  } while (!s.terminated);
  // A 100 mm/s circle moves ~1 mm per slot: the deadband sends a fraction of the slots.
  EXPECT_GT(sent, 0);
  EXPECT_LT(double(sent) / double(n), 0.5);
}

TEST(SendOnDelta, StillTargetNeverSendsAndARampSendsEveryCeilDeltaOverSpeed) {
  TriggerRule rule;
  rule.threshold_mm = 3.0;
  MirrorTrigger tx(std::make_unique<HoldPredictor>(), rule, "send_on_delta");
  const Vec3mm x0(0, 0, 100);
  tx.observe_sent(1, view(0, x0, x0));
  for (long i = 1; i < 50; ++i) EXPECT_EQ(tx.act(Vec3mm::Zero(), view(i, x0, x0)), 0);
  // Ramp at 0.7 mm per slot: 3 / 0.7 = 4.3, so a send every 5 slots (strictly above 3 mm).
  MirrorTrigger ramp(std::make_unique<HoldPredictor>(), rule, "send_on_delta");
  ramp.observe_sent(1, view(0, x0, x0));
  std::vector<long> send_slots;
  Vec3mm last = x0;
  for (long i = 1; i <= 60; ++i) {
    const Vec3mm x = x0 + Vec3mm(0.7 * double(i), 0, 0);
    const int a = ramp.act(Vec3mm::Zero(), view(i, x, last));
    ramp.observe_sent(a, view(i, x, last));
    if (a) send_slots.push_back(i), last = x;
  }
  ASSERT_GE(send_slots.size(), 10u);
  for (size_t k = 0; k < send_slots.size(); ++k) EXPECT_EQ(send_slots[k], long(5 * (k + 1)));
}

TEST(LinearPredictor, ExtrapolatesARampUpToItsHorizonThenHolds) {
  LinearPredictor p(5);
  p.reset(Vec3mm::Zero());
  p.advance(Vec3mm(0, 0, 0), 0);
  p.advance(std::nullopt, 0);
  p.advance(Vec3mm(2, 0, 0), 0);  // two slots later: slope 1 mm/slot
  for (int i = 1; i <= 8; ++i) {
    const Vec3mm x = p.advance(std::nullopt, 0);
    EXPECT_NEAR(x.x(), 2.0 + std::min(i, 5), 1e-12);
  }
}

TEST(Kalman, ErrorBelowRawSamplesAtLowPsnr) {
  // Filter alone: a smooth path plus channel noise at 20 dB (σ ≈ 69 mm per axis).
  const double sigma2 = sigma2_from_psnr(20.0);
  Rng rng(11);
  KalmanPredictor kf(0.1);
  kf.reset(Vec3mm::Zero());
  double raw = 0, filt = 0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / 120.0;
    const Vec3mm truth(100 * std::sin(0.8 * t), 80 * std::cos(0.5 * t), 200 + 50 * std::sin(0.3 * t));
    const Vec3mm z = truth + std::sqrt(sigma2) * Vec3mm(rng.normal(), rng.normal(), rng.normal());
    const Vec3mm x = kf.advance(z, sigma2);
    if (i >= 200) raw += (z - truth).norm(), filt += (x - truth).norm();
  }
  EXPECT_LT(filt, 0.35 * raw) << "raw " << raw / (n - 200) << " mm, filtered " << filt / (n - 200) << " mm";
  // And in closed loop on the Panda: kalman (every sample, filtered) beats Case 1 (every sample, raw).
  const Config cfg = small_config();
  const double e1 = mean_error_after(run("case1", cfg, circle(600), 15), 200);
  const double ek = mean_error_after(run("kalman", cfg, circle(600), 15), 200);
  EXPECT_LT(ek, 0.85 * e1) << "case1 " << e1 << " mm, kalman " << ek << " mm";
}

TEST(Mirror, TxMirrorsTheRxPredictorExactlyWithoutNoise) {
  // Noise-free: what the Tx's mirror predicts is what the Rx shows, so the Rx never strays from the
  // sensed value by more than the threshold (plus one slot of motion).
  Config cfg = small_config();
  const auto v = run("mirror:thr=2,h=20", cfg, circle(300), 300);
  long sends = 0;
  for (const auto& s : v)
    if (s.slot >= 20) {
      EXPECT_LT((s.x_tilde - s.x_hat_b).norm(), 2.0 + 1e-6) << "slot " << s.slot;
      sends += s.a;
    }
  // A circle is nearly linear over a few slots: the linear predictor needs few packets.
  EXPECT_LT(double(sends) / 280.0, 0.3);
}

// env.tx_mirror: the Tx's copy of the Rx is fed with what it sent, so it shows what the Rx shows but
// for the channel noise. Noise-free, its rx_skip is the Rx's x̃ in every slot the Tx skips; at 20 dB the
// copy is the same as noise-free (it never sees the noise) while the Rx's x̃ carries the noise.
TEST(TxMirror, TheCopyOfTheRxIsTheRxWithoutTheChannelNoise) {
  Config cfg = small_config();
  cfg.env.tx_mirror = true;
  cfg.env.update_policy = "every_s";
  cfg.env.every_s = 3;
  cfg.env.gain_policy = "fixed";
  auto episode = [&](double psnr_db, std::vector<Vec3mm>* skip, std::vector<SlotInfo>* infos) {
    TeleopEnv env(cfg);
    env.set_receiver(std::make_unique<PredictorReceiver>(std::make_unique<LinearPredictor>(20)));
    env.reset(11, psnr_db, circle(300));
    SlotInfo s;
    do {
      EXPECT_TRUE(env.tx_view().has_rx_mirror);
      skip->push_back(env.tx_view().rx_skip_mm);
      s = env.step_auto();
      infos->push_back(s);
    } while (!s.terminated && !s.truncated);
  };
  std::vector<Vec3mm> skip_clean, skip_noisy;
  std::vector<SlotInfo> clean, noisy;
  episode(300.0, &skip_clean, &clean);
  episode(20.0, &skip_noisy, &noisy);
  ASSERT_EQ(clean.size(), 300u);
  ASSERT_EQ(noisy.size(), 300u);
  long skipped = 0;
  double noisy_gap = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    if (clean[i].a == 0) {
      EXPECT_LT((skip_clean[i] - clean[i].x_tilde).norm(), 1e-6) << "slot " << i;
      noisy_gap += (skip_noisy[i] - noisy[i].x_tilde).norm();
      ++skipped;
    }
    EXPECT_EQ(skip_clean[i], skip_noisy[i]) << "slot " << i;  // the copy never sees the noise
  }
  EXPECT_GT(skipped, 150);
  // At 20 dB the Rx's x̃ is off the copy by the noise it received: about √3 σ = 120 mm per packet.
  EXPECT_GT(noisy_gap / double(skipped), 30.0);
  // Without the option nothing is computed.
  cfg.env.tx_mirror = false;
  TeleopEnv plain(cfg);
  plain.reset(11, 20.0, circle(300));
  EXPECT_FALSE(plain.tx_view().has_rx_mirror);
}

// skip_error reads the env's copy of the Rx; with the linear predictor at the Rx it decides as the
// mirror trigger that keeps its own linear predictor, slot by slot, at any noise.
TEST(SkipError, WithALinearRxItDecidesAsTheMirrorTriggerAndNeedsTheCopy) {
  Config cfg = small_config();
  cfg.env.gain_policy = "fixed";
  auto decisions = [&](std::unique_ptr<UpdatePolicy> tx, double psnr_db) {
    TeleopEnv env(cfg);
    env.set_receiver(std::make_unique<PredictorReceiver>(std::make_unique<LinearPredictor>(20)));
    env.set_update_policy(std::move(tx));
    env.reset(5, psnr_db, circle(400));
    std::vector<int> a;
    SlotInfo s;
    do {
      s = env.step_auto();
      a.push_back(s.a);
      if (psnr_db > 200 && s.slot >= 20) {
        EXPECT_LT((s.x_tilde - s.x_hat_b).norm(), 2.0 + 1e-6) << "slot " << s.slot;
      }
    } while (!s.terminated && !s.truncated);
    return a;
  };
  for (double psnr : {300.0, 20.0}) {
    const auto skip = decisions(std::make_unique<SkipErrorTrigger>(2.0), psnr);
    const auto mirror = decisions(
        std::make_unique<MirrorTrigger>(std::make_unique<LinearPredictor>(20), TriggerRule{0.0, 2.0}, "mirror"), psnr);
    EXPECT_EQ(skip, mirror) << psnr << " dB";
    long sends = 0;
    for (size_t i = 20; i < skip.size(); ++i) sends += skip[i];
    EXPECT_GT(sends, 0);
    EXPECT_LT(double(sends) / double(skip.size() - 20), 0.3);
  }
  // The policy asks for the copy, so the env runs it without env.tx_mirror; a bare TxView has none.
  EXPECT_TRUE(SkipErrorTrigger(2.0).needs_rx_mirror());
  SkipErrorTrigger t(2.0);
  EXPECT_THROW(t.act(UpdateObs::Zero(), TxView{}), Error);
}

TEST(Schemes, LearnedSchemesWithoutFilesAreUnavailableWithTheFileNamed) {
  const Config cfg = small_config();
  for (const char* s : {"hr-madrl", "case3", "case4", "case5", "case6", "case7", "hr-madrl_ff", "scpc", "semccc"}) {
    try {
      build_scheme(s, cfg, "/nonexistent/models");
      FAIL() << s << " built without model files";
    } catch (const SchemeUnavailable& e) {
      EXPECT_NE(std::string(e.what()).find("/nonexistent/models/"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(build_scheme("nope", cfg, ""), Error);
  EXPECT_THROW(build_scheme("deadband_hold:q=1", cfg, ""), Error);
  EXPECT_THROW(build_scheme("case2:s=x", cfg, ""), Error);
  EXPECT_THROW(build_scheme("case2:s=0", cfg, ""), Error);
  for (const auto& n : all_scheme_names()) {
    try {
      build_scheme(n, cfg, "/nonexistent/models");
    } catch (const SchemeUnavailable&) {
    }
  }
}

TEST(Scpc, LearnsLongerIntervalsAtLowPsnrAndSendsEveryS) {
  Config cfg;
  std::vector<Trajectory> train;
  for (int i = 0; i < 3; ++i) train.push_back(synthesize_trajectory(cfg, OperatorKind::mixed, 1500, 5, uint64_t(i)).recorded);
  ScpcTrainOptions opt;
  opt.psnr_db = {10, 30, 50};
  opt.noise_draws = 1;
  const ScpcModel m = train_scpc(cfg, train, opt);
  ASSERT_EQ(m.bins.size(), 3u);
  // Noise dominates at 10 dB (holding a noisy sample longer costs little); at 50 dB lag dominates.
  EXPECT_GT(m.bins[0].interval_slots, m.bins[2].interval_slots);
  EXPECT_LE(m.bins[2].interval_slots, 4);
  // Round trip and bad files.
  const ScpcModel r = ScpcModel::from_json(m.to_json(), "mem");
  ASSERT_EQ(r.bins.size(), 3u);
  EXPECT_EQ(r.bins[1].interval_slots, m.bins[1].interval_slots);
  EXPECT_THROW(ScpcModel::from_json("{}", "bad.json"), Error);
  EXPECT_THROW(ScpcModel::from_json("{\"format\":\"isc3-scpc 1\",\"bins\":[{\"psnr_db\":1,\"interval_slots\":0,"
                                    "\"horizon_slots\":0,\"ar\":[]}]}", "bad.json"), Error);
  // The Tx sends every S of the PSNR's bin.
  auto model = std::make_shared<const ScpcModel>(m);
  ScpcUpdate tx(model);
  const long S = m.bin_for_psnr(10).interval_slots;
  TxView t;
  t.sigma2_mm2 = sigma2_from_psnr(10);
  long prev = -1;
  for (long i = 0; i < 100; ++i) {
    t.slot = i;
    const int a = tx.act(Vec3mm::Zero(), t);
    tx.observe_sent(a, t);
    if (a) {
      if (prev >= 0) {
        EXPECT_EQ(i - prev, S);
      }
      prev = i;
    }
  }
}

TEST(Semccc, GradientMatchesFiniteDifferences) {
  KoopmanAE m;
  m.window = 2, m.hidden = 5, m.latent = 3;
  m.init(9);
  Rng rng(4);
  Eigen::MatrixXd X(6, 4);
  for (int i = 0; i < X.size(); ++i) X.data()[i] = rng.normal();
  std::vector<Eigen::MatrixXd> Y(4, Eigen::MatrixXd(3, 4));
  for (auto& y : Y)
    for (int i = 0; i < y.size(); ++i) y.data()[i] = rng.normal();
  KoopmanAE::Grad g;
  m.loss_and_grad(X, Y, &g);
  auto check = [&](Eigen::MatrixXd& p, const Eigen::MatrixXd& gp, const char* name) {
    for (int i = 0; i < p.size(); ++i) {
      const double h = 1e-6, keep = p.data()[i];
      p.data()[i] = keep + h;
      const double lp = m.loss_and_grad(X, Y, nullptr);
      p.data()[i] = keep - h;
      const double lm = m.loss_and_grad(X, Y, nullptr);
      p.data()[i] = keep;
      EXPECT_NEAR(gp.data()[i], (lp - lm) / (2 * h), 1e-6 * (1 + std::abs(gp.data()[i]))) << name << "[" << i << "]";
    }
  };
  check(m.W1, g.W1, "W1");
  check(m.W2, g.W2, "W2");
  check(m.K, g.K, "K");
  check(m.C, g.C, "C");
  Eigen::MatrixXd b1 = m.b1, b2 = m.b2;
  for (int i = 0; i < b1.size(); ++i) {
    const double h = 1e-6;
    m.b1[i] += h;
    const double lp = m.loss_and_grad(X, Y, nullptr);
    m.b1[i] -= 2 * h;
    const double lm = m.loss_and_grad(X, Y, nullptr);
    m.b1[i] += h;
    EXPECT_NEAR(g.b1[i], (lp - lm) / (2 * h), 1e-6);
  }
}

TEST(Semccc, TrainingBeatsHoldAndTheModelRoundTrips) {
  Config cfg;
  std::vector<Trajectory> train;
  for (int i = 0; i < 3; ++i) train.push_back(synthesize_trajectory(cfg, OperatorKind::shapes, 1500, 6, uint64_t(i)).recorded);
  SemcccTrainOptions opt;
  opt.steps = 600;
  opt.batch = 128;
  opt.clean_fraction = 1.0;  // noise-free windows: the predictor must beat holding
  const SemcccTrainResult r = train_semccc(cfg, train, opt);
  ASSERT_FALSE(r.loss_curve.empty());
  EXPECT_LT(r.loss_curve.back(), 0.3 * r.hold_loss) << "loss " << r.loss_curve.back() << " hold " << r.hold_loss;
  const KoopmanAE back = KoopmanAE::from_json(r.model.to_json(), "mem");
  EXPECT_LT((back.K - r.model.K).norm(), 1e-9 * (1 + r.model.K.norm()));
  EXPECT_THROW(KoopmanAE::from_json("{\"format\":\"isc3-semccc 1\",\"window\":2}", "bad.json"), Error);
  // The predictor continues a straight line roughly at its speed.
  auto model = std::make_shared<const KoopmanAE>(r.model);
  KoopmanPredictor p(model, 40);
  p.reset(Vec3mm::Zero());
  for (int i = 0; i < 10; ++i) p.advance(Vec3mm(0.8 * i, 0, 0), 0);
  const Vec3mm x5 = [&] { Vec3mm x; for (int i = 0; i < 5; ++i) x = p.advance(std::nullopt, 0); return x; }();
  EXPECT_GT(x5.x(), 7.2 + 1.0);  // moved on (holding would stay at 7.2)
}

// [control] gain_schedule (docs/env.md "Gain schedule") reaches every fixed-gain scheme; gain=K stays a constant.
TEST(GainSchedule, SchemesUseItUnlessTheSpecNamesAGain) {
  Config c;
  c.episode.length_slots = 60;
  c.episode.warmup_slots = 10;
  c.control.gain_schedule_psnr_db = {10, 30, 50};
  c.control.gain_schedule = {4, 8, 20};
  c.env.trajectories = "synthetic";
  for (const auto& [spec, k] : {std::pair{std::string("case1"), 6.0}, std::pair{std::string("case1:gain=12"), 12.0},
                                std::pair{std::string("every_s_sfr:s=2"), 6.0}}) {
    const EnvBuilder b = EnvBuilder::for_scheme(spec, c, "");
    auto env = b.make();
    env->reset(5, 20.0);
    EXPECT_NEAR(env->step_auto().gain_K, k, 1e-9) << spec;
  }
}

// trust=delta keeps a learned gain within ±delta of the fixed gain's action (docs/rl.md "The learned
// gain"); schemes without a learned gain do not take the parameter.
TEST(GainSchedule, TrustRegionClampsALearnedGainAroundThePrior) {
  Config c;
  c.episode.length_slots = 200;
  c.episode.warmup_slots = 10;
  c.env.trajectories = "synthetic";
  c.control.gain_schedule_psnr_db = {10, 50};
  c.control.gain_schedule = {6, 24};
  const std::string models = bare_case3_models();  // the committed Case 3's network
  const EnvBuilder free_gain = EnvBuilder::for_scheme("case3", c, models);
  const EnvBuilder clamped = EnvBuilder::for_scheme("case3:trust=0.1", c, models);
  EXPECT_NE(clamped.modules().find("trust=0.1"), std::string::npos) << clamped.modules();
  auto a = free_gain.make(), b = clamped.make();
  double max_free = 0;
  for (double psnr : {20.0, 40.0}) {
    const double k0_gain = 6 + 18 * (psnr - 10) / 40;  // the schedule's K
    a->reset(9, psnr);
    b->reset(9, psnr);
    for (int i = 0; i < 200; ++i) {
      const SlotInfo sa = a->step_auto(), sb = b->step_auto();
      max_free = std::max(max_free, std::abs(sa.gain_K - k0_gain));
      EXPECT_LE(std::abs(sb.gain_K - k0_gain), 0.1 * c.control.k_max / 2 + 1e-9) << psnr << " dB, slot " << i;
      if (sa.terminated || sa.truncated) break;
    }
  }
  EXPECT_GT(max_free, 1.5);  // the committed TD3 gain does leave the band, so the clamp is exercised
  EXPECT_THROW(EnvBuilder::for_scheme("case1:trust=0.1", c, models), Error);
  EXPECT_THROW(EnvBuilder::for_scheme("case3:trust=3", c, models), Error);
}

// trust_above=delta bounds a learned gain from above only: k <= k0 + delta, k0 the prior's action, and
// a gain below that passes unchanged; trust=delta bounds both sides.
TEST(GainSchedule, TrustAboveBoundsALearnedGainFromAboveOnly) {
  struct Constant final : GainPolicy {  // stands in for the network: a given action
    double k = 0;
    double act(const GainObs&) override { return k; }
    std::unique_ptr<GainPolicy> clone() const override { return std::make_unique<Constant>(*this); }
    std::string name() const override { return "constant"; }
  };
  const FixedGain prior(15.0, 30.0);  // action 0
  const GainObs obs = GainObs::Zero();
  for (double k : {-1.0, -0.5, 0.0, 0.05, 0.1, 0.3, 1.0}) {
    auto inner = std::make_unique<Constant>();
    inner->k = k;
    TrustRegionGain above(inner->clone(), prior, 2.0, 0.1), both(inner->clone(), prior, 0.1, 0.1);
    EXPECT_DOUBLE_EQ(above.act(obs), std::min(k, 0.1)) << k;
    EXPECT_DOUBLE_EQ(both.act(obs), std::clamp(k, -0.1, 0.1)) << k;
  }

  // On the committed Case 3's network: K never above K0 + delta K_max / 2, and the free gain does go above it.
  Config c;
  c.episode.length_slots = 200;
  c.episode.warmup_slots = 10;
  c.env.trajectories = "synthetic";
  const std::string models = bare_case3_models();
  const EnvBuilder free_gain = EnvBuilder::for_scheme("case3", c, models);
  const EnvBuilder capped = EnvBuilder::for_scheme("case3:trust_above=0.1", c, models);
  EXPECT_NE(capped.modules().find("trust_above=0.1"), std::string::npos) << capped.modules();
  const double cap = c.control.fixed_gain + 0.1 * c.control.k_max / 2;
  double max_free = 0, min_capped = 1e9;
  for (double psnr : {10.0, 50.0}) {
    auto a = free_gain.make(), b = capped.make();
    a->reset(9, psnr);
    b->reset(9, psnr);
    for (int i = 0; i < 200; ++i) {
      const SlotInfo sa = a->step_auto(), sb = b->step_auto();
      max_free = std::max(max_free, sa.gain_K);
      min_capped = std::min(min_capped, sb.gain_K);
      EXPECT_LE(sb.gain_K, cap + 1e-9) << psnr << " dB, slot " << i;
      if (sa.terminated || sa.truncated) break;
    }
  }
  EXPECT_GT(max_free, cap + 1) << "the committed gain never goes above the cap: the bound is not exercised";
  EXPECT_LT(min_capped, c.control.fixed_gain - 0.1 * c.control.k_max / 2 - 1) << "a gain below the prior was cut";
  EXPECT_THROW(EnvBuilder::for_scheme("case3:trust=0.1,trust_above=0.1", c, models), Error);
  EXPECT_THROW(EnvBuilder::for_scheme("case3:trust_above=-1", c, models), Error);
  EXPECT_THROW(EnvBuilder::for_scheme("case1:trust_above=0.1", c, models), Error);
}
