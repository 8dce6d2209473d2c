// The sweep's merge of rank outputs (the MPI transport itself is tested by
// Sweep.MpiTwoRanksWriteTheSameFileAsOneProcess and Sweep.MpiTrainingGridOnTwoRanks), the sweep
// file's errors, and the training grid: layout, skip and resume, rank splits, results over seeds.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "agents/sweep.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {
std::string temp_dir(const std::string& name) { return test_support::fresh_temp_dir("isc3_sweep", name); }

using test_support::write_trajectories;

// The training configuration of tests/rl (seconds per run), with the committed SFE and SFR so that
// the trained runs evaluate as schemes.
const char* kSmallTrainingToml =
    "seed = 42\n[episode]\nlength_slots = 140\nwarmup_slots = 20\n"
    "[agents]\nbatch = 64\nreplay = 500\nupdates_per_episode = 4\nepisodes = 6\n"
    "[env]\nsfe_model = \"" ISC3_SOURCE_DIR "/assets/models/sfe_mine.isc3nn\"\n"
    "sfr_model = \"" ISC3_SOURCE_DIR "/assets/models/sfr_lstm.isc3nn\"\n";

// A sweep file: case1 and the training grid hr-madrl, case3 x seeds 1, 2, 4 episodes each.
std::string training_sweep(const std::string& data, const std::string& out) {
  return "schemes = [\"case1\"]\npsnr_db = [20, 40]\ntrajectories = [\"" + data + "\"]\nseeds = 1\nslots = 120\n"
         "out = \"" + out + "/results.csv\"\n"
         "[train]\nschemes = [\"hr-madrl\", \"case3\"]\nseeds = [1, 2]\ntrajectories = \"synthetic\"\n"
         "out = \"" + out + "/runs\"\nepisodes = 4\ncheckpoint_every = 2\n";
}

// curve.csv without its wall_s column (the one column that is not part of the result).
std::string curve_without_wall(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line, out;
  int wall = -1;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    if (wall < 0) wall = int(std::find(f.begin(), f.end(), "wall_s") - f.begin());
    for (size_t i = 0; i < f.size(); ++i)
      if (int(i) != wall) out += f[i] + ",";
    out += "\n";
  }
  EXPECT_GE(wall, 0) << path;
  return out;
}

// Every file a run leaves, but the curve by its result columns.
std::map<std::string, std::string> run_files(const std::string& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == "curve.csv") m[name] = curve_without_wall(e.path().string());
    else if (name.size() > 7 && name.substr(name.size() - 7) == ".isc3nn" && name != "checkpoint.isc3nn") m[name] = read_file(e.path().string());
  }
  return m;
}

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
  // The [train] table: lines and keys.
  const std::string eval = "psnr_db = [10]\ntrajectories = \"x.csv\"\n";
  const std::string grid = "schemes = [\"case3\"]\nseeds = [1, 2]\ntrajectories = \"synthetic\"\nout = \"runs\"\n";
  EXPECT_NE(message(eval + "[train]\n" + grid + "bogus = 1\n").find("s.toml:8: unknown key \"train.bogus\""), std::string::npos)
      << message(eval + "[train]\n" + grid + "bogus = 1\n");
  EXPECT_NE(message(eval + "[train]\nschemes = [\"case1\"]\n").find("s.toml:4: train.schemes: "), std::string::npos);
  EXPECT_NE(message(eval + "[train]\nschemes = [\"case3\"]\nseeds = [1, 1]\n").find("s.toml:5: train.seeds: seed 1 is given twice"),
            std::string::npos);
  EXPECT_NE(message(eval + "[train]\nschemes = [\"case3\"]\nseeds = 3\n").find("s.toml:5: train.seeds must be a list of integers"),
            std::string::npos);
  EXPECT_NE(message(eval + "[train]\nschemes = [\"case3\"]\nseeds = [1]\n").find("[train] needs trajectories"), std::string::npos);
  EXPECT_NE(message(eval + "[train]\n" + grid + "episodes = 0\n").find("s.toml:8: train.episodes must be an integer in [1, "),
            std::string::npos);
  const std::string bad_key = message(eval + "[train]\n" + grid + "[train.variants.fast]\n\"agents.eps_decay\" = 0.01\n\"agents.bogus\" = 1\n");
  EXPECT_NE(bad_key.find("s.toml:10: [train.variants.fast]: unknown key 'agents.bogus'"), std::string::npos) << bad_key;
  const std::string bad_range = message(eval + "[train]\n" + grid + "[train.variants.fast]\n\"agents.batch\" = 0\n");
  EXPECT_NE(bad_range.find("s.toml:9: [train.variants.fast]: agents.batch = 0 is out of range [1, 1000000]"), std::string::npos)
      << bad_range;
  EXPECT_NE(message(eval + "[train]\n" + grid + "[train.variants.\"a/b\"]\n").find("variant name \"a/b\" must be"), std::string::npos);
  // With [train], the file's own schemes may be empty.
  EXPECT_EQ(message(eval + "[train]\n" + grid), "no error");
  std::filesystem::remove_all(dir);
}

TEST(Sweep, TrainingGridLayoutAndVariantsOverTheConfig) {
  const std::string dir = temp_dir("layout");
  write_file_atomic(dir + "/x.csv", "t,x,y,z\n");
  write_file_atomic(dir + "/s.toml",
                    "schemes = [\"case1\"]\npsnr_db = [10]\ntrajectories = \"x.csv\"\n"
                    "[train]\nschemes = [\"case5\", \"hr-madrl\"]\nseeds = [3, 1]\ntrajectories = \"data/train\"\nout = \"runs\"\n"
                    "[train.variants.slow]\n\"agents.eps_decay\" = 0.0012345678901234567\nagents.batch = 32\n"
                    "\"env.sfe_model\" = \"a b.isc3nn\"\n[train.variants.plain]\n");
  const SweepSpec s = read_sweep_file(dir + "/s.toml");
  ASSERT_TRUE(s.has_train);
  EXPECT_EQ(s.train.trajectories, dir + "/data/train");
  EXPECT_EQ(s.train.episodes, -1);
  EXPECT_EQ(s.train.checkpoint_every, 10);
  const std::vector<TrainRun> runs = s.train.runs();
  ASSERT_EQ(runs.size(), 8u);  // 2 variants x 2 schemes x 2 seeds, the seed fastest
  EXPECT_EQ(runs[0].dir, dir + "/runs/slow/case5/seed3");
  EXPECT_EQ(runs[1].label(), "slow/case5/seed1");
  EXPECT_EQ(runs[2].dir, dir + "/runs/slow/hr-madrl/seed3");
  EXPECT_EQ(runs[7].label(), "plain/hr-madrl/seed1");
  EXPECT_EQ(runs[7].group(), "plain/hr-madrl");
  // The evaluation: the file's schemes, then every run from its directory under its label.
  const EvalRequest& r = s.request;
  ASSERT_EQ(r.schemes.size(), 9u);
  EXPECT_EQ(r.schemes[0], "case1");
  EXPECT_EQ(r.scheme_models_dirs[0], "");
  EXPECT_EQ(r.schemes[3], "hr-madrl");
  EXPECT_EQ(r.scheme_models_dirs[3], dir + "/runs/slow/hr-madrl/seed3");
  EXPECT_EQ(r.scheme_labels[3], "slow/hr-madrl/seed3");
  // A run's config: the variant over the base, exactly; the run's seed and trajectories.
  Config base;
  base.agents.gamma = 0.5;
  const Config c = train_run_config(base, s.train, runs[1]);
  EXPECT_EQ(c.agents.eps_decay, 0.0012345678901234567);
  EXPECT_EQ(c.agents.batch, 32);
  EXPECT_EQ(c.env.sfe_model, "a b.isc3nn");
  EXPECT_EQ(c.agents.gamma, 0.5);
  EXPECT_EQ(c.seed, 1u);
  EXPECT_EQ(c.env.trajectories, dir + "/data/train");
  EXPECT_EQ(c.env.psnr_mode, "train_range");
  const Config plain = train_run_config(base, s.train, runs[7]);
  EXPECT_EQ(plain.agents.eps_decay, Config().agents.eps_decay);
  EXPECT_EQ(plain.agents.batch, Config().agents.batch);
  // The default layout without variants: <out>/<scheme>/seed<S>, as scripts/train_rl_seeds.sh.
  write_file_atomic(dir + "/t.toml", "psnr_db = [10]\ntrajectories = \"x.csv\"\n[train]\nschemes = [\"case7\"]\nseeds = [5]\n"
                                     "trajectories = \"synthetic\"\nout = \"/abs/seeds\"\n");
  const SweepSpec t = read_sweep_file(dir + "/t.toml");
  ASSERT_EQ(t.train.runs().size(), 1u);
  EXPECT_EQ(t.train.runs()[0].dir, "/abs/seeds/case7/seed5");
  EXPECT_EQ(t.train.trajectories, "synthetic");
  EXPECT_EQ(t.request.schemes, std::vector<std::string>{"case7"});
  // [train.seeds_of]: a scheme's own seeds, the others the grid's.
  write_file_atomic(dir + "/u.toml", "psnr_db = [10]\ntrajectories = \"x.csv\"\n[train]\nschemes = [\"hr-madrl\", \"case5\"]\n"
                                     "seeds = [1, 2]\ntrajectories = \"synthetic\"\nout = \"r\"\n[train.seeds_of]\nhr-madrl = [1, 2, 3]\n");
  std::vector<std::string> labels;
  for (const TrainRun& run : read_sweep_file(dir + "/u.toml").train.runs()) labels.push_back(run.label());
  EXPECT_EQ(labels, (std::vector<std::string>{"hr-madrl/seed1", "hr-madrl/seed2", "hr-madrl/seed3", "case5/seed1", "case5/seed2"}));
  const auto seeds_of_error = [&](const std::string& table) {
    write_file_atomic(dir + "/v.toml", "psnr_db = [10]\ntrajectories = \"x.csv\"\n[train]\nschemes = [\"case5\"]\nseeds = [1]\n"
                                       "trajectories = \"synthetic\"\nout = \"r\"\n[train.seeds_of]\n" + table);
    try {
      read_sweep_file(dir + "/v.toml");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(seeds_of_error("case3 = [1]\n").find("v.toml:9: train.seeds_of.case3: the scheme is not in [train] schemes"),
            std::string::npos) << seeds_of_error("case3 = [1]\n");
  EXPECT_NE(seeds_of_error("case5 = [2, 2]\n").find("seed 2 is given twice"), std::string::npos);
  EXPECT_NE(seeds_of_error("case5 = 2\n").find("v.toml:9: train.seeds_of.case5 must be a list"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Sweep, ResultsOverTrainingSeedsAreMeansOfEachSeedsMean) {
  TrainGrid g;
  g.schemes = {Scheme::HrMadrl};
  g.seeds = {1, 2, 3};
  g.out = "runs";
  const std::vector<TrainRun> runs = g.runs();
  std::vector<EvalRow> rows;
  auto add = [&](const std::string& scheme, double psnr, double dc, double se) {
    EvalRow r = row(scheme, psnr, se);
    r.dc = dc;
    rows.push_back(r);
  };
  // Seed 1: two rows (means 0.3, 2.0), seed 2: one (0.5, 4.0), seed 3: two (0.8, 3.0); case1 is not a run.
  add("hr-madrl/seed1", 20, 0.2, 1.0);
  add("case1", 20, 1.0, 9.0);
  add("hr-madrl/seed1", 20, 0.4, 3.0);
  add("hr-madrl/seed2", 20, 0.5, 4.0);
  add("hr-madrl/seed3", 20, 0.7, 2.0);
  add("hr-madrl/seed3", 20, 0.9, 4.0);
  add("hr-madrl/seed2", 40, 0.25, 1.5);
  const auto s = summarize_over_seeds(rows, runs);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].group, "hr-madrl");
  EXPECT_EQ(s[0].psnr_db, 20);
  EXPECT_EQ(s[0].dc.n, 3);
  const double dc_mean = (0.3 + 0.5 + 0.8) / 3, se_mean = 3.0;
  const double dc_sd = std::sqrt((std::pow(0.3 - dc_mean, 2) + std::pow(0.5 - dc_mean, 2) + std::pow(0.8 - dc_mean, 2)) / 2);
  EXPECT_NEAR(s[0].dc.mean, dc_mean, 1e-12);
  EXPECT_NEAR(s[0].dc.ci95, 4.303 * dc_sd / std::sqrt(3.0), 1e-9);  // t(0.975, 2 dof) = 4.303
  EXPECT_NEAR(s[0].se_mm.mean, se_mean, 1e-12);
  EXPECT_NEAR(s[0].se_mm.ci95, 4.303 * 1.0 / std::sqrt(3.0), 1e-9);  // seeds' means 2, 4, 3: sd 1
  EXPECT_NEAR(s[0].dc_min, 0.3, 1e-12);
  EXPECT_NEAR(s[0].dc_max, 0.8, 1e-12);
  EXPECT_NEAR(s[0].se_min, 2.0, 1e-12);
  EXPECT_NEAR(s[0].se_max, 4.0, 1e-12);
  EXPECT_EQ(s[1].psnr_db, 40);  // one seed: no interval
  EXPECT_EQ(s[1].dc.n, 1);
  EXPECT_EQ(s[1].dc.ci95, 0);
  const std::string csv = seeds_csv(s);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "scheme,psnr_db,training_seeds,dc_mean,dc_ci95,dc_min,dc_max,se_mm_mean,se_mm_ci95,se_mm_min,se_mm_max");
  EXPECT_NE(csv.find("\nhr-madrl,40,1,0.250000,0.000000,0.250000,0.250000,1.500000,0.000000,1.500000,1.500000\n"), std::string::npos)
      << csv;
}

// The training grid end to end at the rank-level functions: train, train again (nothing to do),
// split over two "ranks" with one run interrupted, evaluate, and compare every file.
TEST(Sweep, TrainingGridResumesSkipsAndSplitsLikeOneRank) {
  const std::string dir = temp_dir("train");
  write_trajectories(dir + "/data", 2, 300);
  const Config cfg = Config::from_toml(kSmallTrainingToml, "small");
  for (const char* name : {"one", "two"}) write_file_atomic(dir + "/" + name + ".toml", training_sweep("data", name));
  SweepSpec one = read_sweep_file(dir + "/one.toml"), two = read_sweep_file(dir + "/two.toml");
  one.request.cfg = two.request.cfg = cfg;
  const std::vector<TrainRun> runs = one.train.runs();
  ASSERT_EQ(runs.size(), 4u);

  // One rank: every run trained.
  const TrainShare first = train_share(cfg, one.train, 0, 1, "test rank 0/1");
  EXPECT_EQ(first.trained, 4);
  EXPECT_EQ(first.skipped, 0);
  std::map<std::string, std::string> curves;
  std::map<std::string, fs::file_time_type> stamps;
  for (const TrainRun& r : runs) {
    ASSERT_TRUE(run_finished(train_run_options(one.train, r))) << r.dir;
    curves[r.dir] = read_file(r.dir + "/curve.csv");
    stamps[r.dir] = fs::last_write_time(r.dir + "/checkpoint.isc3nn");
    EXPECT_EQ(std::count(curves[r.dir].begin(), curves[r.dir].end(), '\n'), 1 + 4) << r.dir;
  }
  // The same command again: nothing trained, nothing rewritten.
  const TrainShare again = train_share(cfg, one.train, 0, 1, "test rank 0/1");
  EXPECT_EQ(again.trained, 0);
  EXPECT_EQ(again.skipped, 4);
  for (const TrainRun& r : runs) {
    EXPECT_EQ(read_file(r.dir + "/curve.csv"), curves[r.dir]) << r.dir;
    EXPECT_EQ(fs::last_write_time(r.dir + "/checkpoint.isc3nn"), stamps[r.dir]) << r.dir;
  }

  // Two ranks, the first run interrupted after 3 episodes (checkpoint at 2, the third lost) first.
  {
    TrainerOptions o = train_run_options(two.train, runs[0]);
    o.out_dir = two.train.runs()[0].dir;
    o.stop_after_episodes = 3;
    const TrainResult part = HrMadrlTrainer(train_run_config(cfg, two.train, two.train.runs()[0]), o).run();
    ASSERT_FALSE(part.finished);
    ASSERT_FALSE(run_finished(o));
  }
  const TrainShare r0 = train_share(cfg, two.train, 0, 2, "test rank 0/2");
  const TrainShare r1 = train_share(cfg, two.train, 1, 2, "test rank 1/2");
  EXPECT_EQ(r0.trained + r1.trained, 4);
  const std::vector<TrainRun> runs2 = two.train.runs();
  for (size_t i = 0; i < runs.size(); ++i) {
    const auto a = run_files(runs[i].dir), b = run_files(runs2[i].dir);
    EXPECT_GE(a.size(), 2u) << runs[i].dir;  // curve and at least one policy
    EXPECT_EQ(a, b) << runs[i].label();
  }

  // Evaluation: one rank, and two ranks, each through the rows' text as the sweep's rank 0 has them,
  // give the same files.
  const EvalResult full = run_evaluation(one.request);
  ASSERT_TRUE(full.unavailable.empty()) << full.unavailable[0];
  ASSERT_EQ(full.rows.size(), 5u * 2 * 1 * 2);
  const EvalOutputs o1 = write_eval_outputs(one.out, merge_rank_payloads({rank_payload(full.rows, "")}), "", "", {}, runs);
  const EvalResult e0 = run_evaluation(two.request, {}, 0, 2), e1 = run_evaluation(two.request, {}, 1, 2);
  const EvalOutputs o2 = write_eval_outputs(two.out, merge_rank_payloads({rank_payload(e0.rows, ""), rank_payload(e1.rows, "")}),
                                            "", "", {}, two.train.runs());
  EXPECT_EQ(o1.seeds, dir + "/one/results.seeds.csv");
  for (const auto& [a, b] : {std::pair{o1.results, o2.results}, std::pair{o1.summary, o2.summary}, std::pair{o1.seeds, o2.seeds}})
    EXPECT_EQ(read_file(a), read_file(b)) << a;
  std::vector<std::string> labels;
  for (const auto& row : full.rows)
    if (std::find(labels.begin(), labels.end(), row.scheme) == labels.end()) labels.push_back(row.scheme);
  EXPECT_EQ(labels, (std::vector<std::string>{"case1", "hr-madrl/seed1", "hr-madrl/seed2", "case3/seed1", "case3/seed2"}));

  // The seeds file by hand from the results rows (as the sweep's rank 0 has them, from the rows'
  // text): 2 seeds, t(0.975, 1 dof) = 12.706.
  const std::vector<EvalRow> rows = read_results_csv(o2.results);
  ASSERT_EQ(o2.seed_rows.size(), 4u);  // (hr-madrl, case3) x (20, 40 dB)
  const std::string seeds_file = read_file(o2.seeds);
  for (const SeedSummaryRow& s : o2.seed_rows) {
    double dc[2] = {0, 0}, se[2] = {0, 0};
    int n[2] = {0, 0};
    for (const auto& row : rows)
      for (int k = 0; k < 2; ++k)
        if (row.scheme == s.group + "/seed" + std::to_string(k + 1) && row.psnr_db == s.psnr_db)
          dc[k] += row.dc, se[k] += row.se_mm, ++n[k];
    ASSERT_EQ(n[0], 2);
    ASSERT_EQ(n[1], 2);
    for (int k = 0; k < 2; ++k) dc[k] /= n[k], se[k] /= n[k];
    EXPECT_EQ(s.dc.n, 2);
    EXPECT_NEAR(s.dc.mean, (dc[0] + dc[1]) / 2, 1e-12) << s.group;
    EXPECT_NEAR(s.dc.ci95, 12.706 * std::abs(dc[0] - dc[1]) / 2, 1e-9) << s.group;
    EXPECT_NEAR(s.se_mm.mean, (se[0] + se[1]) / 2, 1e-12) << s.group;
    EXPECT_NEAR(s.se_mm.ci95, 12.706 * std::abs(se[0] - se[1]) / 2, 1e-9) << s.group;
    EXPECT_NEAR(s.dc_min, std::min(dc[0], dc[1]), 1e-12);
    EXPECT_NEAR(s.se_max, std::max(se[0], se[1]), 1e-12);
    char line[200];
    std::snprintf(line, sizeof line, "\n%s,%g,2,%.6f,%.6f,", s.group.c_str(), s.psnr_db, (dc[0] + dc[1]) / 2,
                  12.706 * std::abs(dc[0] - dc[1]) / 2);
    EXPECT_NE(seeds_file.find(line), std::string::npos) << line << seeds_file;
    std::printf("%-9s %2g dB: DC %.3f +- %.3f, S_e %.2f +- %.2f mm over 2 seeds\n", s.group.c_str(), s.psnr_db, s.dc.mean,
                s.dc.ci95, s.se_mm.mean, s.se_mm.ci95);
  }
  // The two seeds trained different policies.
  EXPECT_NE(read_file(runs[0].dir + "/hr-madrl_gain.isc3nn"), read_file(runs[1].dir + "/hr-madrl_gain.isc3nn"));
  fs::remove_all(dir);
}

// `isc3 sweep` with a training grid under mpirun -np 2 writes the same results as one process, each
// rank trains its own runs, and the same command again trains nothing.
TEST(Sweep, MpiTrainingGridOnTwoRanks) {
  const test_support::MpiSweep launch = test_support::mpi_sweep(ISC3_BIN_DIR);
  if (!launch.skip.empty()) GTEST_SKIP() << launch.skip;
  const std::string& bin = launch.bin;
  const std::string dir = temp_dir("mpitrain");
  write_trajectories(dir + "/data", 2, 300);
  write_file_atomic(dir + "/small.toml", kSmallTrainingToml);
  for (const char* name : {"one", "two"})
    write_file_atomic(dir + "/" + name + ".toml", "config = \"small.toml\"\n" + training_sweep("data", name));
  auto run = [&](const std::string& launcher, const std::string& name, const std::string& log) {
    const std::string cmd = launcher + bin + " sweep " + dir + "/" + name + ".toml > " + dir + "/" + log + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << read_file(dir + "/" + log);
    return read_file(dir + "/" + log);
  };
  const std::string& mpi = launch.two_ranks;
  run("", "one", "one.log");
  const std::string log = run(mpi, "two", "two.log");
  for (const char* f : {"results.csv", "results.summary.csv", "results.seeds.csv"})
    EXPECT_EQ(read_file(dir + "/one/" + f), read_file(dir + "/two/" + f)) << f;
  const std::string results = read_file(dir + "/two/results.csv");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 1 + 5 * 2 * 2);
  // Run i on rank i % 2.
  for (const char* line : {"sweep rank 0/2: run 1/4 hr-madrl/seed1: start", "sweep rank 1/2: run 2/4 hr-madrl/seed2: start",
                           "sweep rank 0/2: run 3/4 case3/seed1: finished", "sweep rank 1/2: run 4/4 case3/seed2: finished",
                           "from 2 ranks", "results.seeds.csv"})
    EXPECT_NE(log.find(line), std::string::npos) << line << "\n" << log;
  const std::string curve = read_file(dir + "/two/runs/case3/seed2/curve.csv");
  const std::string again = run(mpi, "two", "again.log");
  EXPECT_NE(again.find("sweep rank 0/2: 0 runs trained, 2 finished before"), std::string::npos) << again;
  EXPECT_NE(again.find("sweep rank 1/2: 0 runs trained, 2 finished before"), std::string::npos) << again;
  EXPECT_EQ(read_file(dir + "/two/runs/case3/seed2/curve.csv"), curve);
  EXPECT_EQ(read_file(dir + "/one/results.csv"), read_file(dir + "/two/results.csv"));
  fs::remove_all(dir);
}

// Every sweep file the project ships (scripts/sweeps/*.toml) reads, its configuration loads, and each
// training variant's keys make a valid configuration; the configuration files beside them (those
// without a top-level `schemes`) load. A misspelt key or a value out of range in a shipped sweep fails
// here rather than after hours of the sweep before it. The files are read from a copy of the folder
// beside stand-ins for what the project's scripts generate under out/ (the data splits, one CSV each,
// and out/rl/train.toml, empty: the defaults), so the test does not depend on a trained tree.
TEST(Sweep, TheShippedSweepFilesAndTheirVariantsAreValid) {
  namespace fs = std::filesystem;
  const fs::path root = temp_dir("shipped");
  fs::create_directories(root / "scripts/sweeps");
  for (const char* split : {"out/rl/data/test", "out/rl/data/train", "out/unseen/fast-text/test"}) {
    fs::create_directories(root / split);
    write_file_atomic((root / split / "traj_0000.csv").string(), "t,x,y,z\n0,0,0,0\n");
  }
  write_file_atomic((root / "out/rl/train.toml").string(), "");
  int files = 0, configs = 0, runs = 0;
  for (const auto& e : fs::directory_iterator(ISC3_SOURCE_DIR "/scripts/sweeps")) {
    if (e.path().extension() != ".toml") continue;
    const std::string text = read_file(e.path().string());
    const std::string path = (root / "scripts/sweeps" / e.path().filename()).string();
    write_file_atomic(path, text);
  }
  for (const auto& e : fs::directory_iterator(root / "scripts/sweeps")) {
    const std::string path = e.path().string();
    SCOPED_TRACE(path);
    const std::string text = read_file(path);
    if (text.find("\nschemes = ") == std::string::npos && text.rfind("schemes = ", 0) != 0) {
      EXPECT_NO_THROW(Config::from_file(path));
      ++configs;
      continue;
    }
    const SweepSpec s = read_sweep_file(path);
    ++files;
    const Config base = s.config_path.empty() ? Config{} : Config::from_file(s.config_path);
    if (!s.has_train) continue;
    for (const TrainRun& run : s.train.runs()) {
      EXPECT_NO_THROW(train_run_config(base, s.train, run)) << run.label();
      ++runs;
    }
  }
  EXPECT_GE(files, 15);
  EXPECT_GE(configs, 3);
  EXPECT_GE(runs, 100);
  fs::remove_all(root);
}
