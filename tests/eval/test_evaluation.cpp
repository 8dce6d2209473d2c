// The evaluation harness: rows do not depend on who runs them (threads, task splits, MPI ranks),
// CSV round trips, confidence intervals, tuning curves, and `mpirun -np 2 isc3 sweep`.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "agents/evaluation.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/signal.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) { return test_support::fresh_temp_dir("isc3_eval", name); }

using test_support::write_trajectories;

// A number as the results file writes it (%.6g).
std::string g6(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

EvalRequest small_request(const std::vector<std::string>& trajs) {
  EvalRequest r;
  r.cfg.episode.warmup_slots = 20;
  r.schemes = {"case1", "case2:s=3", "kalman", "deadband_hold"};
  r.psnr_db = {15, 35};
  r.trajectory_paths = trajs;
  r.seeds = 2;
  r.slots = 150;
  r.models_dir = "/nonexistent";
  return r;
}

}  // namespace

TEST(Evaluation, RowsDoNotDependOnThreadsOrTaskSplit) {
  const std::string dir = temp_dir("split");
  const auto trajs = write_trajectories(dir, 2, 400);
  EvalRequest req = small_request(trajs);
  const EvalResult full = run_evaluation(req);
  ASSERT_EQ(full.rows.size(), 4u * 2 * 2 * 2);
  // Two "ranks" of a split, interleaved back, equal the full run byte for byte.
  const EvalResult r0 = run_evaluation(req, {}, 0, 2), r1 = run_evaluation(req, {}, 1, 2);
  std::vector<EvalRow> merged;
  for (size_t i = 0; i < full.rows.size(); ++i) merged.push_back(i % 2 == 0 ? r0.rows[i / 2] : r1.rows[i / 2]);
  EXPECT_EQ(results_csv(merged), results_csv(full.rows));
  req.threads = 2;
  EXPECT_EQ(results_csv(run_evaluation(req).rows), results_csv(full.rows));
  // A row does not depend on which other schemes are in the grid.
  EvalRequest one = small_request(trajs);
  one.schemes = {"kalman"};
  const EvalResult k = run_evaluation(one);
  for (const auto& row : k.rows) {
    bool found = false;
    for (const auto& f : full.rows)
      if (format_row(f) == format_row(row)) found = true;
    EXPECT_TRUE(found) << format_row(row);
  }
  // Sanity of the numbers: Case 1 sends everything, Case 2 a third after warm-up.
  for (const auto& r : full.rows) {
    if (r.scheme == "case1") {
      EXPECT_DOUBLE_EQ(r.dc, 1.0);
    }
    if (r.scheme == "case2:s=3") {
      EXPECT_NEAR(r.dc_after_warmup, 1.0 / 3.0, 0.01);
    }
    EXPECT_EQ(r.slots, 150);
    EXPECT_GT(r.se_mm, 0);
    EXPECT_GE(r.p95_mm, r.se_mm * 0.5);
    EXPECT_GE(r.max_mm, r.p95_mm);
  }
  fs::remove_all(dir);
}

TEST(Evaluation, RowsCarryTheUpdateAgentsReturn) {
  const std::string dir = temp_dir("return");
  const auto trajs = write_trajectories(dir, 1, 400);
  EvalRequest req = small_request(trajs);
  req.schemes = {"case1", "case2:s=3"};
  req.psnr_db = {25};
  req.seeds = 1;
  req.trace_dir = dir + "/traces";
  req.trace_psnr_db = 25;
  const EvalResult res = run_evaluation(req);
  ASSERT_EQ(res.rows.size(), 2u);
  // The row's return is the sum of the trace's per-slot rewards; Case 1 pays -v_i every slot, so its
  // return is minus the sum of Huber costs of the trace's errors at the episode's threshold.
  const double sigma2 = sigma2_from_psnr(25, panda_range_sq_mm2(req.cfg.spaces));
  const double delta_l = req.cfg.reward.delta_l_mm + req.cfg.reward.delta_l_per_sigma * std::sqrt(3 * sigma2);
  for (const auto& row : res.rows) {
    std::istringstream in(read_file(dir + "/traces/" + (row.scheme == "case1" ? "case1" : "case2_s_3") + "_25dB.csv"));
    std::string line;
    std::getline(in, line);
    double sum = 0, huber_sum = 0;
    while (std::getline(in, line)) {
      std::vector<double> v;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
      ASSERT_EQ(v.size(), 15u);
      sum += v[14];
      huber_sum += huber(v[12], delta_l);
    }
    EXPECT_NEAR(row.return_update, sum, 1e-4 * std::abs(sum)) << row.scheme;
    if (row.scheme == "case1") {
      EXPECT_NEAR(row.return_update, -huber_sum, 1e-3 * huber_sum);
    }
    EXPECT_LT(row.return_update, 0);
  }
  // Round trip, and a file without the column reads with 0.
  write_results_csv(dir + "/r.csv", res.rows);
  EXPECT_DOUBLE_EQ(read_results_csv(dir + "/r.csv")[0].return_update, std::stod(g6(res.rows[0].return_update)));
  write_file_atomic(dir + "/old.csv", "scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm\ncase1,20,1,t,10,1,1,1,1\n");
  EXPECT_EQ(read_results_csv(dir + "/old.csv")[0].return_update, 0.0);
  fs::remove_all(dir);
}

TEST(Evaluation, CsvRoundTripSummaryAndErrors) {
  const std::string dir = temp_dir("csv");
  const auto trajs = write_trajectories(dir, 1, 300);
  EvalRequest req = small_request(trajs);
  req.schemes = {"case1", "hr-madrl"};
  const EvalResult res = run_evaluation(req);
  ASSERT_EQ(res.unavailable.size(), 1u);
  EXPECT_NE(res.unavailable[0].find("hr-madrl"), std::string::npos);
  write_results_csv(dir + "/r.csv", res.rows);
  const auto back = read_results_csv(dir + "/r.csv");
  EXPECT_EQ(results_csv(back), results_csv(res.rows));
  const auto sum = summarize(back);
  ASSERT_EQ(sum.size(), 2u);  // case1 at two PSNRs
  EXPECT_EQ(sum[0].episodes, 2);
  // Bad files name the line.
  write_file_atomic(dir + "/bad.csv", results_csv_header() + "\ncase1,x,1,t,10,1,1,1,1,1,0\n");
  try {
    read_results_csv(dir + "/bad.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2"), std::string::npos) << e.what();
  }
  // Scheme names with commas and a quote survive the round trip (RFC 4180 quoting); an unterminated
  // quote names the line.
  std::vector<EvalRow> odd(back.begin(), back.begin() + 1);
  odd[0].scheme = "every_s_sfr:s=7,gain=8";
  odd[0].trajectory = "dir/a \"b\",c.csv";
  write_results_csv(dir + "/q.csv", odd);
  EXPECT_NE(read_file(dir + "/q.csv").find("\"every_s_sfr:s=7,gain=8\""), std::string::npos);
  const auto odd_back = read_results_csv(dir + "/q.csv");
  ASSERT_EQ(odd_back.size(), 1u);
  EXPECT_EQ(odd_back[0].scheme, odd[0].scheme);
  EXPECT_EQ(odd_back[0].trajectory, odd[0].trajectory);
  EXPECT_DOUBLE_EQ(odd_back[0].se_mm, odd[0].se_mm);
  write_file_atomic(dir + "/unterminated.csv", results_csv_header() + "\n\"case1,20,1,t,10,1,1,1,1,1,0\n");
  try {
    read_results_csv(dir + "/unterminated.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unterminated.csv:2: unterminated quoted field"), std::string::npos) << e.what();
  }
  req.skip_unavailable = false;
  EXPECT_THROW(run_evaluation(req), Error);
  EvalRequest bad = small_request(trajs);
  bad.psnr_db = {};
  EXPECT_THROW(run_evaluation(bad), Error);
  fs::remove_all(dir);
}

TEST(Evaluation, MeanCiUsesStudentT) {
  const MeanCi m = mean_ci({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // sd = 1.2910, t(3) = 3.182: 3.182 * 1.2910 / 2 = 2.054
  EXPECT_NEAR(m.ci95, 2.054, 1e-3);
  EXPECT_EQ(mean_ci({5}).ci95, 0.0);
}

TEST(Evaluation, TuningTracesTheErrorVersusDcCurve) {
  const std::string dir = temp_dir("tune");
  const auto trajs = write_trajectories(dir, 1, 400);
  EvalRequest req = small_request(trajs);
  req.psnr_db = {40};
  req.seeds = 1;
  req.slots = 250;
  const std::vector<double> deltas{0.5, 2, 8};
  req.schemes = tuning_schemes("send_on_delta", "delta", deltas);
  EXPECT_EQ(req.schemes[1], "send_on_delta:delta=2");
  const auto res = run_evaluation(req);
  const auto pts = tuning_curve(res.rows, "send_on_delta", "delta", deltas);
  std::vector<const TunePoint*> all;
  for (const auto& p : pts)
    if (std::isnan(p.psnr_db)) all.push_back(&p);
  ASSERT_EQ(all.size(), 3u);
  // A larger delta sends less and errs more.
  EXPECT_GT(all[0]->dc.mean, all[1]->dc.mean);
  EXPECT_GT(all[1]->dc.mean, all[2]->dc.mean);
  EXPECT_LT(all[0]->se_mm.mean, all[2]->se_mm.mean);
  fs::remove_all(dir);
}

TEST(Sweep, MpiTwoRanksWriteTheSameFileAsOneProcess) {
  const test_support::MpiSweep mpi = test_support::mpi_sweep(ISC3_BIN_DIR);
  if (!mpi.skip.empty()) GTEST_SKIP() << mpi.skip;
  const std::string& bin = mpi.bin;
  const std::string dir = temp_dir("mpi");
  write_trajectories(dir, 2, 300);
  for (const char* name : {"one", "two"}) {
    std::string toml = "schemes = [\"case1\", \"send_on_delta:delta=2\", \"kalman\"]\npsnr_db = [20, 40]\n"
                       "trajectories = [\"" + dir + "\"]\nseeds = 2\nslots = 120\nmodels = \"/nonexistent\"\n"
                       "out = \"" + dir + "/" + name + ".csv\"\n";
    write_file_atomic(dir + "/" + name + ".toml", toml);
  }
  // The trajectories directory holds the .toml files too: only *.csv are read, and the output CSVs
  // are written after the inputs were listed... keep them apart to be safe.
  const std::string data = dir + "/data";
  fs::create_directories(data);
  for (int i = 0; i < 2; ++i) fs::rename(dir + "/traj_" + std::to_string(i) + ".csv", data + "/traj_" + std::to_string(i) + ".csv");
  for (const char* name : {"one", "two"}) {
    std::string t = read_file(dir + "/" + name + ".toml");
    t.replace(t.find(dir + "\"]"), dir.size(), data);
    write_file_atomic(dir + "/" + name + ".toml", t);
  }
  const std::string one = bin + " sweep " + dir + "/one.toml > " + dir + "/one.log 2>&1";
  const std::string two = mpi.two_ranks + bin + " sweep " + dir + "/two.toml > " + dir + "/two.log 2>&1";
  ASSERT_EQ(std::system(one.c_str()), 0) << read_file(dir + "/one.log");
  ASSERT_EQ(std::system(two.c_str()), 0) << read_file(dir + "/two.log");
  const std::string a = read_file(dir + "/one.csv"), b = read_file(dir + "/two.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 1 + 3 * 2 * 2 * 2);
  EXPECT_EQ(a, b);
  EXPECT_NE(read_file(dir + "/two.log").find("from 2 ranks"), std::string::npos) << read_file(dir + "/two.log");
  fs::remove_all(dir);
}

// The committed policies (assets/models: the seed-1 runs, docs/rl.md "Results over training seeds") on
// operator paths none of them was trained on (synthetic operator, other seeds): at 20 dB Case 5 and
// Case 6 skip most samples and still beat Case 1 (every sample, fixed gain) in S_e. The committed
// HR-MADRL seed does not (86 mm against Case 1's 51 on the test split), so it is not asserted here.
TEST(Evaluation, CommittedPoliciesSkipAndBeatCase1At20dB) {
  const std::string dir = temp_dir("committed");
  Config cfg;
  std::vector<std::string> trajs;
  for (int i = 0; i < 2; ++i) {
    const std::string p = dir + "/traj_" + std::to_string(i) + ".csv";
    write_trajectory_csv(p, synthesize_trajectory(cfg, OperatorKind::mixed, 4000, 3, uint64_t(101 + i)).recorded);
    trajs.push_back(p);
  }
  EvalRequest req;
  req.schemes = {"case1", "case5", "case6"};
  req.psnr_db = {20};
  req.trajectory_paths = trajs;
  req.seeds = 2;
  req.slots = 1200;
  req.threads = 2;
  const EvalResult res = run_evaluation(req);
  ASSERT_TRUE(res.unavailable.empty()) << res.unavailable[0];
  std::map<std::string, SummaryRow> by;
  for (const auto& s : summarize(res.rows)) by[s.scheme] = s;
  ASSERT_EQ(by.size(), 3u);
  for (const char* name : {"case5", "case6"}) {
    const SummaryRow& s = by[name];
    std::printf("%-9s 20 dB: DC %.3f, S_e %.2f mm (Case 1: %.2f mm), %lld episodes\n", name, s.dc.mean, s.se_mm.mean,
                by["case1"].se_mm.mean, static_cast<long long>(s.episodes));
    EXPECT_LT(s.dc.mean, 0.35) << name;
    EXPECT_LT(s.se_mm.mean, 0.85 * by["case1"].se_mm.mean) << name;
  }
  fs::remove_all(dir);
}
