// The sweep's merge of rank outputs (the MPI transport itself is tested by
// Sweep.MpiTwoRanksWriteTheSameFileAsOneProcess) and the sweep file's errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "agents/sweep.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

using namespace isc3;

namespace {
EvalRow row(const std::string& scheme, double psnr, double se) {
  EvalRow r;
  r.scheme = scheme;
  r.psnr_db = psnr;
  r.seed = 1;
  r.trajectory = "t0";
  r.slots = 100;
  r.dc = 0.5;
  r.se_mm = se;
  return r;
}
}  // namespace

TEST(Sweep, RankRowsInterleaveBackIntoTaskOrder) {
  // Tasks 0..4 over 2 ranks: rank 0 ran 0, 2, 4 and rank 1 ran 1, 3.
  std::vector<EvalRow> tasks;
  for (int i = 0; i < 5; ++i) tasks.push_back(row("every_s_sfr:s=7,gain=8", 10.0 * i, i + 0.25));
  const std::string p0 = rank_payload({tasks[0], tasks[2], tasks[4]}, "");
  const std::string p1 = rank_payload({tasks[1], tasks[3]}, "");
  const auto merged = merge_rank_payloads({p0, p1});
  ASSERT_EQ(merged.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(merged[size_t(i)].scheme, "every_s_sfr:s=7,gain=8");
    EXPECT_DOUBLE_EQ(merged[size_t(i)].psnr_db, 10.0 * i);
    EXPECT_DOUBLE_EQ(merged[size_t(i)].se_mm, i + 0.25);
  }
}

TEST(Sweep, AFailedOrShortRankIsReportedByNumber) {
  const std::string ok = rank_payload({row("case1", 10, 1), row("case1", 30, 2)}, "");
  try {
    merge_rank_payloads({ok, rank_payload({}, "eval: PSNR 300 dB outside [-20, 120]\nsecond line")});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 1: eval: PSNR 300 dB"), std::string::npos) << e.what();
  }
  // Rank 0 has two rows, rank 1 none: task 1 is missing.
  EXPECT_THROW(merge_rank_payloads({ok, ""}), Error);
}

TEST(Sweep, BadSweepFilesNameTheFileLineAndKey) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("isc3_sweep_" + std::to_string(::getpid()))).string();
  make_dirs(dir);
  write_file_atomic(dir + "/x.csv", "t,x,y,z\n");
  auto message = [&](const std::string& text) {
    write_file_atomic(dir + "/s.toml", text);
    try {
      read_sweep_file(dir + "/s.toml");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("schemes = [\"case1\"]\nbogus = 1\n").find("s.toml:2: unknown key \"bogus\""), std::string::npos);
  EXPECT_NE(message("schemes = [\"case1\"]\n").find("psnr_db = [...] is required"), std::string::npos);
  EXPECT_NE(message("schemes = [\"case1\"]\npsnr_db = [10]\ntrajectories = \"x.csv\"\nseeds = 0\n").find("seeds must be"),
            std::string::npos);
  EXPECT_NE(message("schemes = [1]\npsnr_db = [10]\n").find("schemes must be a list of strings"), std::string::npos);
  std::filesystem::remove_all(dir);
}
