// The energy view in the evaluation harness (docs/env.md "The energy view"): fixed schedules commit
// exactly, d = 1 is the per-packet view, a sparse schedule gains from its power, the commitment is
// causal and rows stay independent of how the grid is split.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "agents/evaluation.hpp"
#include "agents/sweep.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) { return test_support::fresh_temp_dir("isc3_energy", name); }

using test_support::write_trajectories;

EvalRequest request(const std::vector<std::string>& trajs, std::vector<std::string> schemes, std::vector<double> psnr) {
  EvalRequest r;
  r.cfg.episode.warmup_slots = 20;
  r.schemes = std::move(schemes);
  r.psnr_db = std::move(psnr);
  r.trajectory_paths = trajs;
  r.seeds = 2;
  r.slots = 240;
  r.models_dir = "/nonexistent";
  return r;
}

// The row without the energy view's columns.
std::string base_fields(EvalRow r) {
  r.energy = false;
  return format_row(r);
}

}  // namespace

TEST(EnergyView, PerPacketRowsKeepTheirColumns) {
  EXPECT_EQ(results_csv_header(), "scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm,dc_after_warmup,fault,return_update");
  EXPECT_EQ(results_csv_header(true), results_csv_header() + ",committed_dc,snr_gain_db,budget_excess");
  const std::string dir = temp_dir("columns");
  const auto trajs = write_trajectories(dir, 1, 300);
  const EvalResult res = run_evaluation(request(trajs, {"case1"}, {30}));
  for (const auto& r : res.rows) EXPECT_FALSE(r.energy);
  EXPECT_EQ(results_csv(res.rows).substr(0, results_csv_header().size() + 1), results_csv_header() + "\n");
  EXPECT_EQ(summary_csv(summarize(res.rows)).find("committed_dc"), std::string::npos);
}

TEST(EnergyView, FixedSchedulesCommitExactlyAndDOneIsThePerPacketView) {
  const std::string dir = temp_dir("fixed");
  const auto trajs = write_trajectories(dir, 2, 300);
  EvalRequest per = request(trajs, {"case1", "kalman", "case2:s=4"}, {20, 40});
  EvalRequest avg = per;
  avg.power = "average";
  const EvalResult a = run_evaluation(avg), p = run_evaluation(per);
  ASSERT_EQ(a.rows.size(), p.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    const EvalRow& r = a.rows[i];
    ASSERT_TRUE(r.energy);
    // A schedule's commitment is its DC: no excess. 240 slots, 20 of warm-up, then every 4th of slots 20..239.
    const double expect_dc = r.scheme == "case2:s=4" ? (20.0 + 55.0) / 240.0 : 1.0;
    EXPECT_DOUBLE_EQ(r.committed_dc, expect_dc) << r.scheme;
    EXPECT_DOUBLE_EQ(r.dc, expect_dc) << r.scheme;
    EXPECT_EQ(r.budget_excess, 0.0) << r.scheme;
    if (r.scheme == "case2:s=4") {
      EXPECT_NEAR(r.snr_gain_db, 10.0 * std::log10(240.0 / 75.0), 1e-9);  // 5.05 dB
    } else {
      // d = 1: the per-packet view, bit for bit.
      EXPECT_EQ(r.snr_gain_db, 0.0);
      EXPECT_EQ(base_fields(r), format_row(p.rows[i])) << r.scheme;
    }
  }
}

TEST(EnergyView, EveryFourthSampleAt20dBGainsFromTheAveragePower) {
  const std::string dir = temp_dir("gain");
  const auto trajs = write_trajectories(dir, 2, 1300);
  EvalRequest per = request(trajs, {"case2:s=4"}, {20});
  per.seeds = 3;
  per.slots = 1200;
  per.cfg.episode.warmup_slots = 80;
  EvalRequest avg = per;
  avg.power = "average";
  const auto sp = summarize(run_evaluation(per).rows), sa = summarize(run_evaluation(avg).rows);
  ASSERT_EQ(sp.size(), 1u);
  ASSERT_EQ(sa.size(), 1u);
  // DC = (80 + 280) / 1200 = 0.3: every packet at 5.2 dB more SNR (noise std x 0.55). On the test split
  // (docs/baselines.md) S_e fell from 78.5 to 57.5 mm (0.73x); the bound here is 0.85x.
  EXPECT_NEAR(sa[0].committed_dc.mean, 0.3, 1e-12);
  EXPECT_LT(sa[0].se_mm.mean, 0.85 * sp[0].se_mm.mean) << sa[0].se_mm.mean << " vs " << sp[0].se_mm.mean;
}

TEST(EnergyView, CommitmentIsCausalAndRowsDoNotDependOnTheSplit) {
  const std::string dir = temp_dir("causal");
  const auto trajs = write_trajectories(dir, 2, 300);
  EvalRequest req = request(trajs, {"deadband_hold:k=0.05", "case1"}, {30});
  req.power = "average";
  req.seeds = 3;
  const EvalResult full = run_evaluation(req);
  ASSERT_EQ(full.rows.size(), 2u * 3 * 2);
  // The chain: seed k of (scheme, PSNR, trajectory) commits to the DC of seed k - 1.
  for (size_t i = 0; i < 6; ++i) {
    const EvalRow& r = full.rows[i];
    ASSERT_EQ(r.scheme, "deadband_hold:k=0.05");
    EXPECT_GT(r.committed_dc, 0.0);
    EXPECT_LT(r.committed_dc, 1.0);  // the preliminary episode's DC, not the default 1
    EXPECT_NEAR(r.budget_excess, std::max(0.0, r.dc / std::max(r.committed_dc, 0.1) - 1.0), 1e-12);
    if (i >= 2) {
      EXPECT_EQ(r.committed_dc, full.rows[i - 2].dc);  // task order: seed, then trajectory
    }
  }
  // A later episode changes no earlier row: 2 seeds give the first 2 seeds' rows of 3, byte for byte.
  EvalRequest shorter = req;
  shorter.seeds = 2;
  const EvalResult s2 = run_evaluation(shorter);
  for (const auto& r : s2.rows) {
    bool found = false;
    for (const auto& f : full.rows) found = found || format_row(f) == format_row(r);
    EXPECT_TRUE(found) << format_row(r);
  }
  // Threads and task splits (each "rank" runs the chain up to its own last seed) give the same rows.
  const EvalResult r0 = run_evaluation(req, {}, 0, 3), r1 = run_evaluation(req, {}, 1, 3), r2 = run_evaluation(req, {}, 2, 3);
  std::vector<EvalRow> merged;
  for (size_t i = 0; i < full.rows.size(); ++i) merged.push_back((i % 3 == 0 ? r0 : i % 3 == 1 ? r1 : r2).rows[i / 3]);
  EXPECT_EQ(results_csv(merged), results_csv(full.rows));
  EXPECT_EQ(merge_rank_payloads({rank_payload(r0.rows, ""), rank_payload(r1.rows, ""), rank_payload(r2.rows, "")}).size(),
            full.rows.size());
  EXPECT_EQ(results_csv(merge_rank_payloads({rank_payload(r0.rows, ""), rank_payload(r1.rows, ""), rank_payload(r2.rows, "")})),
            results_csv(full.rows));
  req.threads = 2;
  EXPECT_EQ(results_csv(run_evaluation(req).rows), results_csv(full.rows));
  // The energy columns survive a round trip through the file.
  const std::string path = dir + "/results.csv";
  write_results_csv(path, full.rows);
  EXPECT_EQ(results_csv(read_results_csv(path)), results_csv(full.rows));
  // A fixed commitment: every adaptive episode commits to channel.committed_dc.
  EvalRequest fixed = req;
  fixed.commit = "fixed";
  fixed.cfg.channel.committed_dc = 0.2;
  for (const auto& r : run_evaluation(fixed).rows)
    EXPECT_EQ(r.committed_dc, r.scheme == "case1" ? 1.0 : 0.2) << r.scheme;
}

TEST(EnergyView, BadOptionsAreRefused) {
  const std::string dir = temp_dir("bad");
  const auto trajs = write_trajectories(dir, 1, 300);
  EvalRequest req = request(trajs, {"case1"}, {30});
  req.power = "peak";
  EXPECT_THROW(run_evaluation(req), Error);
  req.power = "average";
  req.commit = "later";
  try {
    run_evaluation(req);
    FAIL() << "commit = later accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("previous, fixed"), std::string::npos) << e.what();
  }
  const std::string sweep = dir + "/sweep.toml";
  write_file_atomic(sweep, "schemes = [\"case1\"]\npsnr_db = [30]\ntrajectories = [\"traj_0.csv\"]\npower = \"peak\"\n");
  try {
    read_sweep_file(sweep);
    FAIL() << "power = peak accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sweep.toml:4: power = \"peak\" is not one of: per_packet, average"), std::string::npos)
        << e.what();
  }
  write_file_atomic(sweep, "schemes = [\"case1\"]\npsnr_db = [30]\ntrajectories = [\"traj_0.csv\"]\npower = \"average\"\ncommit = \"fixed\"\n");
  const SweepSpec s = read_sweep_file(sweep);
  EXPECT_EQ(s.request.power, "average");
  EXPECT_EQ(s.request.commit, "fixed");
}
