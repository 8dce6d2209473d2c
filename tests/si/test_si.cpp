// The semantic modules (agents/sfe_mine, agents/sfr_lstm): MINE on Gaussians with known mutual
// information, the SFE statistic on operator data, the SFR against classic predictors, the streaming
// receiver against the windowed one, model files, and resumable training.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>

#include <unistd.h>

#include "agents/semantic_models.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/synth_operator.hpp"
#include "tests/support/small_si.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

std::string models_dir() { return std::string(ISC3_SOURCE_DIR) + "/assets/models"; }

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("isc3_test_si_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// Held-out operator paths: seeds the committed models never saw (they were trained on seed 1's data).
std::vector<std::vector<Eigen::Vector3d>> heldout_paths(const Config& cfg, int count, int64_t samples) {
  std::vector<Trajectory> trajs;
  for (int k = 0; k < count; ++k)
    trajs.push_back(synthesize_trajectory(cfg, OperatorKind::mixed, samples, 90210, uint64_t(k)).recorded);
  return sensed_paths(trajs, cfg, 90210, "heldout");
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// x ~ N(0, I_d), z = ρ x + sqrt(1 − ρ²) n: I(X; Z) = −(d/2) ln(1 − ρ²).
void gaussian_pairs(int d, double rho, int B, Rng& rng, MatXf& x, MatXf& z) {
  x.resize(d, B);
  z.resize(d, B);
  const double s = std::sqrt(1 - rho * rho);
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < d; ++i) {
      const double a = rng.normal();
      x(i, j) = float(a);
      z(i, j) = float(rho * a + s * rng.normal());
    }
}

double mine_on_gaussians(double rho, int steps) {
  Rng init = Rng::stream(3, "mine-test-init");
  Rng data = Rng::stream(3, "mine-test-data", uint64_t(rho * 100));
  Mine mine(3, init, {.lr = 1e-3}, 0.01);
  MatXf x, z;
  for (int s = 0; s < steps; ++s) {
    gaussian_pairs(3, rho, 256, data, x, z);
    mine.train_step(x, z, data);
  }
  gaussian_pairs(3, rho, 40000, data, x, z);  // held-out samples
  return mine.dv_bound(x, z, data, 4);
}

}  // namespace

TEST(SiMine, CorrelatedGaussiansWithinTenPercent) {
  for (double rho : {0.5, 0.9}) {
    const double truth = -1.5 * std::log(1 - rho * rho);
    const double est = mine_on_gaussians(rho, 1500);
    std::printf("rho %.1f: I = %.4f nats, MINE %.4f (%.1f %%)\n", rho, truth, est, 100 * (est - truth) / truth);
    EXPECT_NEAR(est, truth, 0.10 * truth) << "rho " << rho;
  }
}

TEST(SiMine, IndependentVariablesGiveNearZero) {
  Rng init = Rng::stream(4, "mine-test-init");
  Rng data = Rng::stream(4, "mine-test-data");
  Mine mine(3, init, {.lr = 1e-3}, 0.01);
  MatXf x, z;
  for (int s = 0; s < 300; ++s) {
    gaussian_pairs(3, 0.0, 256, data, x, z);
    mine.train_step(x, z, data);
  }
  gaussian_pairs(3, 0.0, 40000, data, x, z);
  const double est = mine.dv_bound(x, z, data, 4);
  EXPECT_LT(std::abs(est), 0.03);
}

TEST(SiMine, BadBatchesAreRefused) {
  Rng init(1);
  Mine mine(3, init);
  MatXf x = MatXf::Zero(3, 8), z = MatXf::Zero(2, 8);
  EXPECT_THROW(mine.train_step(x, z, init), Error);
}

TEST(SiSfe, StatisticFallsWithTimeSinceTransmission) {
  const Config cfg;
  const auto sfe = load_sfe(models_dir() + "/sfe_mine.isc3nn", cfg);
  const auto paths = heldout_paths(cfg, 3, 6000);
  std::vector<std::vector<Eigen::Vector3d>> vel;
  for (const auto& p : paths) vel.push_back(velocities_mm(p));
  const VelocityPairSampler pairs(vel, cfg.sfe.velocity_scale_mm, 120);
  const std::vector<int> lags{1, 3, 10, 30, 100};
  std::vector<double> mean_m;
  for (int lag : lags) {
    Rng rng = Rng::stream(11, "sfe-lag-test", uint64_t(lag));
    MatXf x, z;
    pairs.sample(8000, rng, x, z, lag);
    double s = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j)  // through the online interface, in mm per slot
      s += sfe->statistic(x.col(j).cast<double>() * cfg.sfe.velocity_scale_mm,
                          z.col(j).cast<double>() * cfg.sfe.velocity_scale_mm);
    mean_m.push_back(s / double(x.cols()));
    std::printf("tau = %3d slots: mean m_i = %.4f\n", lag, mean_m.back());
  }
  for (size_t k = 1; k < lags.size(); ++k) EXPECT_LT(mean_m[k], mean_m[k - 1] - 0.02) << "tau " << lags[k];
  EXPECT_GT(mean_m.front() - mean_m.back(), 0.5);
}

TEST(SiSfe, ModelFileChecks) {
  const Config cfg;
  const std::string sfe = models_dir() + "/sfe_mine.isc3nn", sfr = models_dir() + "/sfr_lstm.isc3nn";
  // The other kind of file.
  try {
    load_sfe(sfr, cfg);
    FAIL() << "an SFR file loaded as SFE";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not an SFE"), std::string::npos) << e.what();
  }
  try {
    load_sfr(sfe, cfg);
    FAIL() << "an SFE file loaded as SFR";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not an SFR"), std::string::npos) << e.what();
  }
  // A config that disagrees with what the network was trained on.
  Config other;
  other.sfe.velocity_scale_mm = 2.5;
  EXPECT_THROW(load_sfe(sfe, other), Error);
  other = Config{};
  other.sfr.history = 40;
  EXPECT_THROW(load_sfr(sfr, other), Error);
  // A truncated file.
  const std::string dir = temp_dir("files");
  const std::string bytes = read_bytes(sfe);
  write_file_atomic(dir + "/cut.isc3nn", bytes.substr(0, bytes.size() / 2));
  try {
    load_sfe(dir + "/cut.isc3nn", cfg);
    FAIL() << "a truncated file loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.isc3nn"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SiSfr, StreamingEqualsWindowedForTheFirstTSlotsAndClonesCarryState) {
  Config cfg;
  const auto model = std::make_shared<const SfrModel>(SfrModel::load(models_dir() + "/sfr_lstm.isc3nn"));
  SfrStreamingReconstructor stream(model);
  SfrWindowedReconstructor window(model);
  Rng rng(5);
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 120; ++i) v.push_back(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 3.0);
  // Slot 0: both have read T − 1 rest slots and v_0 (equal up to float rounding). Later the streaming
  // encoder has read more rest slots than the window holds, and the trained SFR, which averages over
  // its whole memory to remove the channel noise, still weighs them: on these white-noise inputs y_1
  // differs by up to 9 % (measured). On real paths the two predict within 0.3 % (next test).
  double worst = 0;
  for (int i = 0; i < model->history(); ++i) {
    stream.push(v[size_t(i)]);
    window.push(v[size_t(i)]);
    const double d = (stream.predict() - window.predict()).norm(), scale = 0.05 + window.predict().norm();
    if (i == 0) {
      ASSERT_LT(d, 1e-4 * scale);
    }
    worst = std::max(worst, d / scale);
  }
  std::printf("streaming vs windowed over the first T slots: worst |dy1| / (0.05 + |y1|) = %.4f\n", worst);
  EXPECT_LT(worst, 0.3);
  // Clones continue identically; reset returns to the start.
  auto s2 = stream.clone();
  auto w2 = window.clone();
  for (int i = model->history(); i < 120; ++i) {
    stream.push(v[size_t(i)]);
    s2->push(v[size_t(i)]);
    window.push(v[size_t(i)]);
    w2->push(v[size_t(i)]);
    EXPECT_EQ(stream.predict(), s2->predict());
    EXPECT_EQ(window.predict(), w2->predict());
  }
  SfrStreamingReconstructor fresh(model);
  fresh.push(v[0]);
  stream.reset();
  stream.push(v[0]);
  EXPECT_EQ(stream.predict(), fresh.predict());
  // load_sfr follows sfr.receiver.
  EXPECT_EQ(load_sfr(models_dir() + "/sfr_lstm.isc3nn", cfg)->name(), "sfr-lstm-streaming");
  cfg.sfr.receiver = "windowed";
  EXPECT_EQ(load_sfr(models_dir() + "/sfr_lstm.isc3nn", cfg)->name(), "sfr-lstm-windowed");
}

// The streaming SFR decodes only when y_1 is asked for. Against the receiver written out with the
// stepper (encoder and decoder step in every slot), one that asks for y_1 in every slot (velocity_mm, as
// the feed-forward controller does) and one that asks only in slots without a packet give the same x̃
// bit for bit, and so does a clone taken while a decoder step is pending.
TEST(SiSfr, TheDecoderStepOnDemandChangesNoReconstruction) {
  const auto model = std::make_shared<const SfrModel>(SfrModel::load(models_dir() + "/sfr_lstm.isc3nn"));
  SelectorReceiver asks(std::make_unique<SfrStreamingReconstructor>(model));
  SelectorReceiver lazy(std::make_unique<SfrStreamingReconstructor>(model));
  const Eigen::Vector3d x0(10, -20, 150);
  asks.reset(x0);
  lazy.reset(x0);
  SfrStepper stepper(model);  // the reference
  nn::LstmState<float> state = stepper.rest_state();
  MatXf y(3, 1);
  Eigen::Vector3d x_ref = x0, y1 = Eigen::Vector3d::Zero();
  Rng rng(11);
  std::unique_ptr<Receiver> copy;
  Eigen::Vector3d x(10, -20, 150);
  int skipped = 0;
  for (int i = 0; i < 300; ++i) {
    x += Eigen::Vector3d(std::sin(0.05 * i), std::cos(0.05 * i), 0.2);  // a smooth path
    std::optional<Eigen::Vector3d> rx;
    if (rng.bernoulli(0.6)) rx = x + 2.0 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    skipped += !rx;
    const Eigen::Vector3d prev = x_ref;
    x_ref = rx ? *rx : Eigen::Vector3d(x_ref + y1);
    const Eigen::Vector3f u = model->input_feature(x_ref - prev);
    stepper.encode(u, state);
    stepper.decode(state, u, 1, y);
    y1 = model->output_velocity_mm(y.col(0));

    const Eigen::Vector3d a = asks.step(rx, 4.0);
    const Eigen::Vector3d v = asks.velocity_mm();  // the decoder step in every slot
    const Eigen::Vector3d b = lazy.step(rx, 4.0);
    ASSERT_EQ(a, x_ref) << "slot " << i;
    ASSERT_EQ(v, y1) << "slot " << i;
    ASSERT_EQ(b, x_ref) << "slot " << i;
    if (i == 150) copy = lazy.clone();  // pending: nothing asked for y_1 since the last push
    if (i > 150) {
      ASSERT_EQ(copy->step(rx, 4.0), b) << "clone, slot " << i;
    }
    EXPECT_EQ(asks.peek(), a + v);
  }
  EXPECT_GT(skipped, 60);
  EXPECT_EQ(lazy.peek(), asks.peek());
  EXPECT_EQ(copy->velocity_mm(), asks.velocity_mm());
}

// The SFR beats holding the last value and constant-velocity extrapolation at horizons >= 5 on
// held-out paths. Its y_1 also removes the anchor's channel noise, which is where most of the gain over
// holding comes from at 20-30 dB (docs/si.md has the whole table, with the Kalman filter).
TEST(SiSfr, BeatsHoldAndConstantVelocityOnHeldOutPaths) {
  const Config cfg;
  const auto model = std::make_shared<const SfrModel>(SfrModel::load(models_dir() + "/sfr_lstm.isc3nn"));
  const auto test = heldout_paths(cfg, 4, 4000);
  SfrEvalOptions opt;
  opt.anchors_per_path = 150;
  opt.kalman_q_grid = {1e-2};
  const SfrEvalTable t = evaluate_sfr(model, test, test, cfg, opt);
  std::printf("%s", t.markdown().c_str());
  for (double psnr : {20.0, 30.0, 40.0})
    for (int h : {5, 10, 20})
      for (const char* sfr : {"sfr-win", "sfr-stream"}) {
        EXPECT_LT(t.err(sfr, psnr, h), 0.5 * t.err("const-vel", psnr, h)) << sfr << " " << psnr << " dB h=" << h;
        EXPECT_LT(t.err(sfr, psnr, h), 0.9 * t.err("hold", psnr, h)) << sfr << " " << psnr << " dB h=" << h;
      }
  // The streaming receiver (which has read the whole path) predicts as well as the windowed model: y_1
  // within 3 % (measured 1.3-1.8 %), position errors within 1 % (measured < 0.3 %).
  for (size_t p = 0; p < t.psnr_db.size(); ++p) {
    EXPECT_LT(t.stream_vs_win_y1_mm[p], 0.03 * t.win_y1_norm_mm[p]) << t.psnr_db[p] << " dB";
    for (int h : {1, 5, 10, 20})
      EXPECT_NEAR(t.err("sfr-stream", t.psnr_db[p], h), t.err("sfr-win", t.psnr_db[p], h), 0.01 * t.err("sfr-win", t.psnr_db[p], h));
  }
}

// Trains `stem`_whole in one run, then `stem`_parts stopped after `stop` steps and rerun: the rerun
// resumes from the checkpoint, removes it, and ends with the same model file.
template <class Options, class Train>
void expect_resumed_equals_whole(const Train& train, Options o, const std::string& dir, const std::string& stem,
                                 int64_t stop) {
  o.model_path = dir + "/" + stem + "_whole.isc3nn";
  ASSERT_TRUE(train(o).finished);
  o.model_path = dir + "/" + stem + "_parts.isc3nn";
  o.stop_after = stop;
  EXPECT_FALSE(train(o).finished);
  EXPECT_TRUE(fs::exists(checkpoint_path(o.model_path)));
  o.stop_after = 0;
  const auto resumed = train(o);
  EXPECT_TRUE(resumed.finished);
  EXPECT_EQ(resumed.resumed_from, stop);
  EXPECT_FALSE(fs::exists(checkpoint_path(o.model_path)));
  EXPECT_EQ(read_bytes(dir + "/" + stem + "_whole.isc3nn"), read_bytes(dir + "/" + stem + "_parts.isc3nn"));
}

TEST(SiTraining, ResumedRunsEqualUninterruptedRuns) {
  const std::string dir = temp_dir("resume");
  const Config cfg = test_support::small_si_config();
  test_support::generate_small_si_dataset(dir + "/data");

  SfrTrainOptions r;
  r.data_dir = dir + "/data";
  r.steps = 30;
  r.checkpoint_every = 10;
  r.log_every = 5;
  r.evaluate = false;
  // Step 13 falls between checkpoints (every 10): the stop writes its own.
  expect_resumed_equals_whole([&](const SfrTrainOptions& o) { return train_sfr(cfg, o); }, r, dir, "sfr", 13);
  EXPECT_EQ(read_bytes(dir + "/sfr_whole.loss.csv"), read_bytes(dir + "/sfr_parts.loss.csv"));

  // Fine-tuning from that model with closed-loop windows (the receiver's own reconstructions in unsent
  // slots, computed with the weights being trained) resumes just as exactly.
  Config cl = cfg;
  cl.sfr.closed_loop_fraction = 0.5;
  SfrTrainOptions f = r;
  f.init_model = dir + "/sfr_whole.isc3nn";
  f.steps = 20;
  expect_resumed_equals_whole([&](const SfrTrainOptions& o) { return train_sfr(cl, o); }, f, dir, "sfr_tuned", 7);
  // --init starts from the given weights: with a vanishing learning rate the result is that model.
  Config still = cl;
  still.sfr.lr = 1e-12;
  f.model_path = dir + "/ft_still.isc3nn";
  f.steps = 5;
  ASSERT_TRUE(train_sfr(still, f).finished);
  const SfrModel init_model = SfrModel::load(dir + "/sfr_whole.isc3nn"), tuned = SfrModel::load(dir + "/ft_still.isc3nn");
  EXPECT_LT((init_model.net().params().values() - tuned.net().params().values()).cwiseAbs().maxCoeff(), 1e-6);

  SfeTrainOptions e;
  e.data_dir = dir + "/data";
  e.steps = 24;
  e.checkpoint_every = 8;
  e.quiet = true;
  expect_resumed_equals_whole([&](const SfeTrainOptions& o) { return train_sfe(cfg, o); }, e, dir, "sfe", 11);

  // A checkpoint from other settings is refused, not silently mixed in.
  e.stop_after = 5;
  e.model_path = dir + "/sfe_other.isc3nn";
  train_sfe(cfg, e);
  Config changed = cfg;
  changed.sfe.lr = 5e-4;
  e.stop_after = 0;
  EXPECT_THROW(train_sfe(changed, e), Error);
  fs::remove_all(dir);
}
