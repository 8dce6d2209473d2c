// The synthetic operator (docs/spec.md §6), Hershey fonts and datasets.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <thread>

#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/hershey.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

constexpr OperatorKind kKinds[] = {OperatorKind::text, OperatorKind::shapes, OperatorKind::gestures, OperatorKind::mixed};
constexpr int64_t kSamples = 3600;  // 30 s per trajectory keeps the whole file fast

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("isc3_op_test_" + std::to_string(getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string str() const { return path_.string(); }
  std::string sub(const std::string& name) const { return (path_ / name).string(); }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(Hershey, ParsesARecordWithPenUpsAndWrappedLines) {
  // '!' of the Roman simplex font, split over two lines as in the classic distribution.
  const HersheyFont f = parse_hershey_jhf("12345  1JZ\n12345  9MWRFRT RRYQZ\nR[SZRY\n", "mem", "test");
  ASSERT_EQ(f.glyphs.size(), 2u);
  const HersheyGlyph* bang = f.glyph('!');
  ASSERT_NE(bang, nullptr);
  EXPECT_EQ(bang->left, -5);
  EXPECT_EQ(bang->right, 5);
  ASSERT_EQ(bang->strokes.size(), 2u);
  EXPECT_EQ(bang->strokes[0], (std::vector<std::array<int, 2>>{{0, -12}, {0, 2}}));
  EXPECT_EQ(bang->strokes[1].size(), 5u);
  EXPECT_EQ(bang->strokes[1][0], (std::array<int, 2>{0, 7}));
  EXPECT_EQ(f.glyph(' ')->strokes.size(), 0u);
  EXPECT_EQ(f.glyph(' ')->advance(), 16);
}

TEST(Hershey, BadRecordsAreErrorsWithLine) {
  EXPECT_THROW(parse_hershey_jhf("12345  xJZ\n", "mem"), Error);
  try {
    parse_hershey_jhf("12345  1JZ\n12345  9MWRFRT\n", "f.jhf");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f.jhf:2: record ends after 3 of 9 vertex pairs"), std::string::npos) << e.what();
  }
}

TEST(Hershey, DebianFuturalCapitalA) {
  const HersheyFont& f = hershey_font("futural");
  EXPECT_EQ(f.glyphs.size(), 96u);  // ASCII 32 .. 127
  const HersheyGlyph* a = f.glyph('A');
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->left, -9);
  EXPECT_EQ(a->right, 9);
  // Three strokes in the font's (the writer's) order: left leg, right leg, bar.
  ASSERT_EQ(a->strokes.size(), 3u);
  EXPECT_EQ(a->strokes[0], (std::vector<std::array<int, 2>>{{0, -12}, {-8, 9}}));
  EXPECT_EQ(a->strokes[1], (std::vector<std::array<int, 2>>{{0, -12}, {8, 9}}));
  EXPECT_EQ(a->strokes[2], (std::vector<std::array<int, 2>>{{-5, 2}, {5, 2}}));
  EXPECT_EQ(f.glyph('O')->strokes.size(), 1u);  // one closed loop
}

TEST(SyntheticOperator, StaysInsideTheTouchBox) {
  const Config cfg;
  for (OperatorKind kind : kKinds)
    for (uint64_t index = 0; index < 3; ++index) {
      const SynthTrajectory st = synthesize_trajectory(cfg, kind, kSamples, 7, index);
      ASSERT_EQ(st.recorded.size(), static_cast<size_t>(kSamples));
      EXPECT_EQ(st.clamped_samples, 0) << operator_kind_name(kind) << " " << index;  // the planner alone keeps inside
      for (const auto& p : st.recorded.pos_mm)
        for (int a = 0; a < 3; ++a) {
          ASSERT_GE(p[a], cfg.spaces.touch_lo_mm[a]);
          ASSERT_LE(p[a], cfg.spaces.touch_hi_mm[a]);
        }
      for (size_t i = 0; i < st.recorded.size(); ++i) ASSERT_NEAR(st.recorded.t_s[i], i / 120.0, 1e-9);
    }
}

TEST(SyntheticOperator, ATooSmallBoxIsAClearError) {
  Config cfg;
  cfg.spaces.touch_lo_mm = {0, 0, 0};
  cfg.spaces.touch_hi_mm = {100, 15, 100};
  try {
    synthesize_trajectory(cfg, OperatorKind::mixed, 100, 1, 0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("15.0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("axis y"), std::string::npos) << e.what();
  }
  // A small but workable box: everything stays inside.
  cfg.spaces.touch_hi_mm = {60, 60, 60};
  const SynthTrajectory st = synthesize_trajectory(cfg, OperatorKind::mixed, kSamples, 1, 0);
  EXPECT_EQ(st.clamped_samples, 0);
}

TEST(SyntheticOperator, MedianPenSpeedIsHumanLike) {
  const Config cfg;
  for (OperatorKind kind : kKinds)
    for (uint64_t index = 0; index < 3; ++index) {
      const SynthTrajectory st = synthesize_trajectory(cfg, kind, kSamples, 11, index);
      const TrajectoryStats s = trajectory_stats(st.recorded);
      EXPECT_GE(s.speed_pct_mm_s[2], 20.0) << operator_kind_name(kind);
      EXPECT_LE(s.speed_pct_mm_s[2], 200.0) << operator_kind_name(kind);
      EXPECT_LE(s.speed_pct_mm_s[4], 400.0) << operator_kind_name(kind);  // p95: no jumps
    }
}

TEST(SyntheticOperator, TremorHasItsSpectralPeakIn8To12Hz) {
  const Config cfg;
  for (OperatorKind kind : kKinds) {
    const SynthTrajectory st = synthesize_trajectory(cfg, kind, kSamples, 3, 0);
    // The recorded signal with the planned motion removed: tremor and drift (Welch detrends the drift).
    Psd sum;
    double rms2 = 0;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> r(st.recorded.size());
      for (size_t i = 0; i < r.size(); ++i) r[i] = st.recorded.pos_mm[i][a] - st.planned.pos_mm[i][a];
      const Psd p = welch_psd(r, 120.0);
      if (a == 0) sum = p;
      else
        for (size_t k = 0; k < p.power.size(); ++k) sum.power[k] += p.power[k];
      for (const auto& tr : st.tremor_mm) rms2 += tr[a] * tr[a] / static_cast<double>(st.tremor_mm.size()) / 3;
    }
    const double peak = sum.peak_hz(5.0, 60.0);
    EXPECT_GE(peak, 8.0) << operator_kind_name(kind);
    EXPECT_LE(peak, 12.0) << operator_kind_name(kind);
    // Most of the power above 5 Hz lies in the band, and the RMS is physiological (0.05-0.2 mm per axis).
    EXPECT_GT(sum.band_power(8, 12), 0.8 * sum.band_power(5, 60));
    EXPECT_GE(std::sqrt(rms2), 0.05 - 1e-9);
    EXPECT_LE(std::sqrt(rms2), 0.2 + 1e-9);
  }
  // Without planned motion, the statistics of the recording itself show the tremor band.
  Config still;
  still.op.speed_lo_mm_s = still.op.speed_hi_mm_s = 0.1;  // an operator who barely moves
  const SynthTrajectory st = synthesize_trajectory(still, OperatorKind::gestures, kSamples, 3, 1);
  Psd sum;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> r(st.recorded.size());
    for (size_t i = 0; i < r.size(); ++i) r[i] = st.recorded.pos_mm[i][a];
    const Psd p = welch_psd(r, 120.0);
    if (a == 0) sum = p;
    else
      for (size_t k = 0; k < p.power.size(); ++k) sum.power[k] += p.power[k];
  }
  EXPECT_GE(sum.peak_hz(5.0, 60.0), 8.0);
  EXPECT_LE(sum.peak_hz(5.0, 60.0), 12.0);
}

TEST(SyntheticOperator, StrokeDurationsAreBetween100And500Ms) {
  const Config cfg;
  for (OperatorKind kind : kKinds) {
    const SynthTrajectory st = synthesize_trajectory(cfg, kind, kSamples, 5, 0);
    ASSERT_GT(st.submovements.size(), 50u);
    for (const auto& s : st.submovements) {
      ASSERT_GE(s.duration_s, 0.1 - 1e-12);
      ASSERT_LE(s.duration_s, 0.5 + 1e-12);
    }
    // The same from the data: intervals between speed minima of the planned motion.
    const auto v = speeds_mm_s(st.planned);
    std::vector<double> minima_t;
    for (size_t i = 1; i + 1 < v.size(); ++i)
      if (v[i] < v[i - 1] && v[i] <= v[i + 1] && v[i] > 1e-3) minima_t.push_back(st.planned.t_s[i]);
    std::vector<double> gaps;
    for (size_t i = 1; i < minima_t.size(); ++i) gaps.push_back(minima_t[i] - minima_t[i - 1]);
    ASSERT_GT(gaps.size(), 20u);
    const double m = median(gaps);
    EXPECT_GE(m, 0.1) << operator_kind_name(kind);
    EXPECT_LE(m, 0.5) << operator_kind_name(kind);
  }
}

TEST(SyntheticOperator, SlowsDownInCurvesAfterThePowerLaw) {
  // An ellipse (a = 40, b = 10 mm, three times round): the radius of curvature runs from 2.5 to 160 mm.
  std::vector<Vec3d> ellipse;
  for (int i = 0; i <= 3 * 360; ++i) {
    const double th = i * std::numbers::pi / 180;
    ellipse.push_back({40 * std::cos(th), 10 * std::sin(th), 0});
  }
  const Trajectory tr = draw_path(ellipse, 80.0, 1 / 120.0);
  const auto& p = tr.pos_mm;
  const double dt = 1 / 120.0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 1; i + 1 < p.size(); ++i) {
    Vec3d vel, acc;
    for (int a = 0; a < 3; ++a) {
      vel[a] = (p[i + 1][a] - p[i - 1][a]) / (2 * dt);
      acc[a] = (p[i + 1][a] - 2 * p[i][a] + p[i - 1][a]) / (dt * dt);
    }
    const double speed = std::hypot(vel[0], vel[1]);
    if (speed < 5) continue;  // the start and the end at rest
    const double kappa = std::abs(vel[0] * acc[1] - vel[1] * acc[0]) / (speed * speed * speed);
    const double x = std::log(1 / kappa), y = std::log(speed);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  ASSERT_GT(n, 200);
  // log v against log R: 1/3 for the pure law (v ~ R^(1/3)); the saturation above R = 25 mm and
  // the bell-shaped submovements bring it down. A constant-speed tracer would give 0.
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_GT(slope, 0.1);
  EXPECT_LT(slope, 0.34);
  std::printf("power-law slope %.3f\n", slope);
}

TEST(SyntheticOperator, PenLiftsAndPausesAppear) {
  const Config cfg;
  const SynthTrajectory st = synthesize_trajectory(cfg, OperatorKind::text, kSamples, 2, 0);
  size_t up = 0, down = 0;
  for (const auto& s : st.submovements) (s.pen_down ? down : up) += 1;
  EXPECT_GT(up, 20u);
  EXPECT_GT(down, 20u);
  // A pause: 0.15 s or more without planned motion.
  const auto v = speeds_mm_s(st.planned);
  int still = 0, longest = 0;
  for (double s : v) longest = std::max(longest, still = s < 1e-6 ? still + 1 : 0);
  EXPECT_GE(longest, 18);
}

TEST(Dataset, SplitByTrajectoryWithTheRequestedSizes) {
  const Config cfg;
  DatasetRequest req = DatasetRequest::from_config(cfg);
  req.train_samples = 5000;
  req.val_samples = 2500;
  req.test_samples = 1300;
  req.trajectory_samples = 1200;
  TempDir dir;
  const DatasetSummary sum = generate_dataset(cfg, req, dir.str());
  ASSERT_EQ(sum.train.size(), 5u);  // ceil(5000 / 1200), lengths 1000 each
  ASSERT_EQ(sum.val.size(), 3u);    // 834 + 833 + 833
  ASSERT_EQ(sum.test.size(), 2u);   // 650 + 650
  int64_t train = 0, test = 0;
  for (const auto& f : sum.train) {
    train += f.samples;
    EXPECT_LE(f.samples, 1200);
  }
  for (const auto& f : sum.test) test += f.samples;
  EXPECT_EQ(train, 5000);
  EXPECT_EQ(test, 1300);
  EXPECT_EQ(sum.train_stats.samples, 5000);
  EXPECT_EQ(sum.clamped_samples, 0);
  int64_t val = 0;
  for (const auto& f : sum.val) val += f.samples;
  EXPECT_EQ(val, 2500);
  // No trajectory is in two splits: the streams differ, and so do the files' bytes.
  for (const auto* x : {&sum.train, &sum.val, &sum.test})
    for (const auto* y : {&sum.train, &sum.val, &sum.test})
      if (x != y)
        for (const auto& a : *x)
          for (const auto& b : *y) {
            EXPECT_NE(a.stream_index, b.stream_index);
            EXPECT_NE(a.fnv1a64, b.fnv1a64);
          }
  const DatasetManifest m = read_dataset_manifest(dir.str());
  EXPECT_EQ(m.train.size(), 5u);
  EXPECT_EQ(m.val.size(), 3u);
  EXPECT_EQ(m.val[2].file, "val/traj_0002.csv");
  EXPECT_EQ(m.test[1].file, "test/traj_0001.csv");
  EXPECT_EQ(load_dataset_split(dir.str(), "val").size(), 3u);
  EXPECT_THROW(load_dataset_split(dir.str(), "validation"), Error);
  const auto trajs = load_dataset_split(dir.str(), "test");
  ASSERT_EQ(trajs.size(), 2u);
  EXPECT_EQ(trajs[0].size(), 650u);
  // The paper's size is one call away.
  const DatasetRequest paper = DatasetRequest::paper_size(cfg);
  EXPECT_EQ(paper.train_samples, 700000);
  EXPECT_EQ(paper.test_samples, 120000);
  EXPECT_EQ(paper.val_samples, 60000);
  // Regenerating smaller in the same place removes the files of the larger dataset.
  req.train_samples = 1200;
  generate_dataset(cfg, req, dir.str());
  EXPECT_FALSE(fs::exists(dir.sub("train/traj_0001.csv")));
  EXPECT_TRUE(fs::exists(dir.sub("train/traj_0000.csv")));
}

TEST(Dataset, SameSeedSameBytesOtherSeedDiffers) {
  const Config cfg;
  DatasetRequest req = DatasetRequest::from_config(cfg);
  req.train_samples = 2400;
  req.test_samples = 1200;
  req.trajectory_samples = 1200;
  TempDir a, b, c;
  generate_dataset(cfg, req, a.str());
  generate_dataset(cfg, req, b.str());
  req.seed += 1;
  generate_dataset(cfg, req, c.str());
  for (const char* f : {"train/traj_0000.csv", "train/traj_0001.csv", "test/traj_0000.csv", "manifest.json"}) {
    const std::string fa = read_file(a.sub(f)), fb = read_file(b.sub(f)), fc = read_file(c.sub(f));
    EXPECT_EQ(fa, fb) << f;
    EXPECT_NE(fa, fc) << f;
  }
}

TEST(Dataset, KillDuringGenerationLeavesNoHalfWrittenCsv) {
  const Config cfg;
  DatasetRequest req = DatasetRequest::from_config(cfg);
  req.train_samples = 400000;  // far more than the child can write before it is killed
  req.test_samples = 1000;
  req.trajectory_samples = 2000;
  TempDir dir;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      generate_dataset(cfg, req, dir.str());
    } catch (...) {
    }
    _exit(0);
  }
  // Wait until a few files exist, then kill -9 in the middle of the work.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    if (fs::exists(dir.sub("train/traj_0003.csv"), ec)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child finished before the kill";
  EXPECT_FALSE(fs::exists(dir.sub("manifest.json")));
  int complete = 0;
  for (const auto& e : fs::directory_iterator(dir.sub("train"))) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp.") != std::string::npos) continue;  // an unfinished temporary, never a .csv
    const Trajectory tr = read_trajectory_csv(e.path().string());
    EXPECT_EQ(tr.size(), 2000u) << name;
    ++complete;
  }
  EXPECT_GE(complete, 4);
  // The next run cleans up and completes.
  req.train_samples = 4000;
  generate_dataset(cfg, req, dir.str());
  EXPECT_EQ(read_dataset_manifest(dir.str()).train.size(), 2u);
  for (const auto& e : fs::directory_iterator(dir.sub("train")))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos);
}
