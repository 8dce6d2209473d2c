// `isc3 data generate` and `isc3 data stats` end to end: exit codes (0 ok, 1 failure, 2 usage),
// one-line errors, the files written and the statistics printed; `isc3 sendmap` on a committed policy.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/dataset.hpp"
#include "core/fsutil.hpp"
#include "core/nn/tensor_file.hpp"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int code = -1;
  std::string out, err;
};

// Run the CLI with a shell command line (arguments are test constants, no user input).
CliRun run_isc3(const std::string& args) {
  static int counter = 0;
  const std::string base = (fs::temp_directory_path() / ("isc3_cli_" + std::to_string(getpid()) + "_" +
                                                          std::to_string(counter++))).string();
  const std::string cmd = std::string(ISC3_BIN_DIR) + "/isc3 " + args + " >" + base + ".out 2>" + base + ".err";
  CliRun r;
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = isc3::read_file(base + ".out");
  r.err = isc3::read_file(base + ".err");
  fs::remove(base + ".out");
  fs::remove(base + ".err");
  return r;
}

class CliData : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("isc3_cli_data_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

}  // namespace

TEST_F(CliData, GenerateWritesTheSplitAndStatsReadsIt) {
  const CliRun g = run_isc3("data generate --out " + path("ds") + " --samples 6000 --test-fraction 0.2 --val-fraction 0.1 --seed 4 --kind shapes");
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_NE(g.out.find("4200 samples"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("600 samples"), std::string::npos) << g.out;
  EXPECT_NE(g.out.find("1200 samples"), std::string::npos) << g.out;
  const isc3::DatasetManifest m = isc3::read_dataset_manifest(path("ds"));
  EXPECT_EQ(m.kind, "shapes");
  EXPECT_EQ(m.seed, 4u);
  int64_t train = 0;
  for (const auto& f : m.train) train += f.samples;
  EXPECT_EQ(train, 4200);
  ASSERT_EQ(m.val.size(), 1u);
  EXPECT_EQ(m.val[0].samples, 600);

  const CliRun s = run_isc3("data stats " + path("ds/test"));
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("traj_0000.csv"), std::string::npos) << s.out;
  const CliRun j = run_isc3("data stats --json " + path("ds/test/traj_0000.csv"));
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_NE(j.out.find("\"samples\":1200"), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"tremor_band_rms_mm\""), std::string::npos) << j.out;
}

TEST_F(CliData, BadCsvIsAOneLineErrorWithFileAndLine) {
  std::ofstream(path("bad.csv")) << "t,x,y,z\n0,1,2,3\n0.1,1,nan,3\n";
  const CliRun r = run_isc3("data stats " + path("bad.csv"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(path("bad.csv") + ":3: column y: not a finite number"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(CliData, BadUsageExitsWith2) {
  EXPECT_EQ(run_isc3("data generate --out " + path("x") + " --kind scribbles").code, 2);
  EXPECT_EQ(run_isc3("data generate").code, 2);  // --out is required
  EXPECT_EQ(run_isc3("data stats").code, 2);
  EXPECT_EQ(run_isc3("data generate --help").code, 0);
  EXPECT_FALSE(fs::exists(path("x")));
}

TEST(CliSendMap, PrintsOneRowPerMAndRefusesABadTau) {
  const std::string policy = std::string(ISC3_SOURCE_DIR) + "/assets/models/hr-madrl_update.isc3nn";
  const CliRun r = run_isc3("sendmap " + policy + " --psnr 20,40 --m -1,0,1 --tau 0,1,5,40");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* h : {"send (S) or skip (.) at 20.0 dB", "send (S) or skip (.) at 40.0 dB", "| m \\ tau | 0 | 1 | 5 | 40 |"})
    EXPECT_NE(r.out.find(h), std::string::npos) << h << "\n" << r.out;
  int rows = 0;
  for (size_t at = r.out.find("\n| "); at != std::string::npos; at = r.out.find("\n| ", at + 1)) {
    const size_t end = r.out.find('\n', at + 1);
    const std::string line = r.out.substr(at + 1, end - at - 1);
    if (line.rfind("| m", 0) == 0) continue;
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), '|'), 6) << line;  // m and 4 decisions
    EXPECT_EQ(std::count(line.begin(), line.end(), 'S') + std::count(line.begin(), line.end(), '.') - 1, 4) << line;
  }
  EXPECT_EQ(rows, 6) << "3 values of m at 2 PSNRs\n" << r.out;
  const CliRun bad = run_isc3("sendmap " + policy + " --tau 0,1.5");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--tau"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
}

// `isc3 train case3 --gain-hold 5`: the gain policy file carries the hold; a hold out of range is bad
// usage (exit 2), and a scheme without a learned gain refuses it (exit 1, the key named).
TEST_F(CliData, TrainTakesTheGainHold) {
  {
    std::ofstream cfg(path("small.toml"));
    cfg << "[episode]\nlength_slots = 140\nwarmup_slots = 20\n[agents]\nbatch = 32\nreplay = 500\nupdates_per_episode = 2\n";
  }
  const std::string common = "--config " + path("small.toml") + " train %s --episodes 3 --trajectories synthetic --eval-episodes 0 --out ";
  auto args = [&](const std::string& scheme, const std::string& out) {
    std::string a = common;
    a.replace(a.find("%s"), 2, scheme);
    return a + path(out);
  };
  const CliRun t = run_isc3(args("case3", "held") + " --gain-hold 5");
  ASSERT_EQ(t.code, 0) << t.err;
  const isc3::nn::TensorFileReader gain(path("held/case3_gain.isc3nn"));
  ASSERT_TRUE(gain.has("gain_hold"));
  double hold = 0;
  gain.read("gain_hold", 1, 1, &hold);
  EXPECT_EQ(hold, 5);
  const CliRun bad = run_isc3(args("case3", "bad") + " --gain-hold 0");
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--gain-hold"), std::string::npos) << bad.err;
  const CliRun fixed = run_isc3(args("case5", "fixed") + " --gain-hold 5");
  EXPECT_EQ(fixed.code, 1) << fixed.err;
  EXPECT_NE(fixed.err.find("gain_hold"), std::string::npos) << fixed.err;
}
