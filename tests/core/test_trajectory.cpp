// Trajectory CSV files (t,x,y,z), resampling to 120 Hz, spectra and statistics.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "core/trajectory.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("isc3_traj_test_" + std::to_string(getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream(file(name), std::ios::binary) << content;
    return file(name);
  }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

// Converting a bad file must fail with "file:line: what" and leave no output behind.
void expect_bad_csv(const std::string& content, int line, const std::string& what) {
  TempDir dir;
  const std::string in = dir.write("bad.csv", content), out = dir.file("out.csv");
  try {
    resample_trajectory_file(in, out, 120.0);
    FAIL() << "no error for: " << content.substr(0, 60);
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(in + ":" + std::to_string(line) + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one-line message: " << msg;
  }
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(fs::path(in).parent_path()))
    EXPECT_TRUE(e.path().filename() == "bad.csv") << "stray file " << e.path();
}

Trajectory sampled(double rate_hz, double duration_s, double jitter, double (*f)(double, int)) {
  Trajectory tr;
  const int n = static_cast<int>(duration_s * rate_hz) + 1;
  for (int k = 0; k < n; ++k) {
    // Deterministic jitter of up to +-jitter of a period (a recording with an uneven clock).
    const double t = (k + (k > 0 && k + 1 < n ? jitter * std::sin(1.7 * k) : 0.0)) / rate_hz;
    tr.push(t, {f(t, 0), f(t, 1), f(t, 2)});
  }
  return tr;
}

double smooth_motion(double t, int axis) {
  const double pi = std::numbers::pi;
  return 40 * std::sin(2 * pi * 0.7 * t + axis) + 5 * std::cos(2 * pi * 3.1 * t) + 0.5 * std::sin(2 * pi * 9.0 * t + 2 * axis);
}

}  // namespace

TEST(TrajectoryCsv, WriteReadRoundTripKeepsValuesToTheirPrecision) {
  Trajectory tr = sampled(120, 2.0, 0.0, smooth_motion);
  TempDir dir;
  write_trajectory_csv(dir.file("a.csv"), tr);
  const Trajectory back = read_trajectory_csv(dir.file("a.csv"));
  ASSERT_EQ(back.size(), tr.size());
  for (size_t i = 0; i < tr.size(); ++i) {
    EXPECT_NEAR(back.t_s[i], tr.t_s[i], 5e-7);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(back.pos_mm[i][a], tr.pos_mm[i][a], 5e-5);
  }
  // Same data, same bytes.
  EXPECT_EQ(format_trajectory_csv(back), format_trajectory_csv(tr));
  EXPECT_EQ(format_trajectory_csv(tr).substr(0, 8), "t,x,y,z\n");
}

TEST(TrajectoryCsv, AcceptsCrLfCommentsSpacesAndExtraNamedColumns) {
  const Trajectory tr = parse_trajectory_csv(
      "# recorded with a Touch X\r\n T , X , y , z , button\r\n0, 1.5, -2, 3e1, 0\r\n\r\n0.01,+2,-3,31,1\r\n", "mem");
  ASSERT_EQ(tr.size(), 2u);
  EXPECT_DOUBLE_EQ(tr.pos_mm[0][2], 30.0);
  EXPECT_DOUBLE_EQ(tr.pos_mm[1][0], 2.0);
  EXPECT_DOUBLE_EQ(tr.t_s[1], 0.01);
}

TEST(TrajectoryCsv, EmptyFile) {
  expect_bad_csv("", 1, "empty file");
  expect_bad_csv("\n\n  \n", 3, "empty file");
}

TEST(TrajectoryCsv, MissingHeader) { expect_bad_csv("0,1,2,3\n0.1,1,2,3\n", 1, "missing header"); }

TEST(TrajectoryCsv, WrongHeader) {
  expect_bad_csv("time,x,y,z\n0,1,2,3\n", 1, "wrong header");
  expect_bad_csv("t,x,y\n0,1,2\n", 1, "wrong header");
}

TEST(TrajectoryCsv, HeaderWithoutSamples) { expect_bad_csv("t,x,y,z\n", 2, "no samples"); }

TEST(TrajectoryCsv, NonNumericCell) {
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,1,abc,3\n", 3, "column y: not a number");
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,1,2,3mm\n", 3, "column z: not a number");
  expect_bad_csv("t,x,y,z\n0,,2,3\n", 2, "column x: not a number");
}

TEST(TrajectoryCsv, NanOrInfCell) {
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,nan,2,3\n", 3, "column x: not a finite number");
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,1,-inf,3\n", 3, "column y: not a finite number");
  expect_bad_csv("t,x,y,z\n0,1,2,1e999\n", 2, "column z: not a finite number");
  expect_bad_csv("t,x,y,z\ninf,1,2,3\n", 2, "column t: not a finite number");
}

TEST(TrajectoryCsv, TooFewColumns) {
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,1,2\n", 3, "too few columns: 3");
  expect_bad_csv("t,x,y,z\n0,1,2,3,4\n", 2, "too many columns: 5");
}

TEST(TrajectoryCsv, TimeNotIncreasing) {
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.1,1,2,3\n0.1,1,2,3\n", 4, "does not increase");
  expect_bad_csv("t,x,y,z\n0,1,2,3\n0.2,1,2,3\n0.1,1,2,3\n", 4, "does not increase (previous sample: 0.2 s at line 3)");
}

TEST(TrajectoryCsv, HugeLine) {
  expect_bad_csv("t,x,y,z\n0,1,2," + std::string(10000, '3') + "\n", 2, "line longer than 4096 bytes");
  // A file without any newline: the reader stops at the bound instead of reading it all into a line.
  expect_bad_csv(std::string(3 << 20, '7'), 1, "line longer than 4096 bytes");
}

TEST(Resample, From240HzReproducesAKnownFunction) {
  const Trajectory in = sampled(240, 3.0, 0.0, smooth_motion);
  const Trajectory out = resample(in, 120);
  ASSERT_EQ(out.size(), 361u);  // 0 .. 3 s inclusive
  double worst = 0;
  for (size_t k = 0; k < out.size(); ++k) {
    EXPECT_NEAR(out.t_s[k], k / 120.0, 1e-12);
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(out.pos_mm[k][a] - smooth_motion(out.t_s[k], a)));
  }
  EXPECT_LT(worst, 1e-9);  // every output time is an input time: exact
}

TEST(Resample, FromJittered100HzReproducesAKnownFunction) {
  const Trajectory in = sampled(100, 3.0, 0.2, smooth_motion);  // sample times off by up to 20 %
  const Trajectory out = resample(in, 120);
  ASSERT_EQ(out.size(), 361u);
  double worst = 0;
  for (size_t k = 0; k < out.size(); ++k)
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(out.pos_mm[k][a] - smooth_motion(out.t_s[k], a)));
  // Cubic interpolation error ~ (omega h)^4 / 24 * amplitude: about 2e-3 mm for the 9 Hz, 0.5 mm part.
  EXPECT_LT(worst, 5e-3);
  EXPECT_GT(worst, 1e-6);  // and not exact: the output times fall between input samples
}

TEST(Resample, FileConversionWritesA120HzFile) {
  TempDir dir;
  write_trajectory_csv(dir.file("in.csv"), sampled(240, 1.0, 0.0, smooth_motion));
  resample_trajectory_file(dir.file("in.csv"), dir.file("out.csv"), 120);
  const Trajectory out = read_trajectory_csv(dir.file("out.csv"));
  EXPECT_EQ(out.size(), 121u);
  EXPECT_NEAR(trajectory_stats(out).rate_hz, 120.0, 1e-6);
}

TEST(WelchPsd, SineGivesItsPowerAndFrequency) {
  const double fs = 120, f0 = 10.3125, amp = 0.2;  // f0 on a bin of a 256-point segment
  std::vector<double> x(6000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = 3.0 + 0.01 * i + amp * std::sin(2 * std::numbers::pi * f0 * i / fs);
  const Psd p = welch_psd(x, fs);
  EXPECT_NEAR(p.df_hz, fs / 256, 1e-12);
  EXPECT_NEAR(p.peak_hz(5, 60), f0, 1e-9);
  EXPECT_NEAR(p.band_power(8, 12), amp * amp / 2, 0.02 * amp * amp / 2);  // offset and trend removed
}

TEST(TrajectoryStats, ConstantSpeedLine) {
  Trajectory tr;
  for (int k = 0; k <= 1200; ++k) tr.push(k / 120.0, {-50 + 30.0 * k / 120.0, 40.0 * k / 120.0, 7});  // 50 mm/s
  const TrajectoryStats st = trajectory_stats(tr);
  EXPECT_EQ(st.samples, 1201);
  EXPECT_NEAR(st.duration_s, 10.0, 1e-12);
  EXPECT_NEAR(st.rate_hz, 120.0, 1e-9);
  for (double v : st.speed_pct_mm_s) EXPECT_NEAR(v, 50.0, 1e-9);
  EXPECT_NEAR(st.path_length_mm, 500.0, 1e-9);
  EXPECT_NEAR(st.bbox_lo_mm[0], -50, 1e-12);
  EXPECT_NEAR(st.bbox_hi_mm[0], 250, 1e-12);
  EXPECT_NEAR(st.bbox_hi_mm[1], 400, 1e-12);
  EXPECT_LT(st.tremor_band_power_mm2, 1e-12);  // a straight line has no tremor
}
