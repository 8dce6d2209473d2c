// Every shipped learned model behaves as its card says: a short evaluation of each one, on a dataset
// this test generates, against the figures stored beside the model (assets/models/<name>.check.csv,
// written by scripts/ship_models.sh (step 5) from the same evaluation): DC within ±0.03, S_e within 10 %.
// A retrain that changes what a model does, or a change of the env that moves it, fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "agents/env_builder.hpp"
#include "agents/evaluation.hpp"
#include "agents/schemes.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "envs/teleop_env.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;
namespace fs = std::filesystem;

namespace {

// The shipped learned schemes and the classical designs chosen on val/ (docs/classic.md): each must have
// its check file.
const std::vector<std::string> kShipped = {
    "hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50", "hr-madrl",        "case3",           "case5",
    "case6",         "case7",         "scpc",          "semccc",          "classic-dc15",    "classic-dc30",
    "classic-dc50",  "classic-dc100", "classic-fb-dc15", "classic-fb-dc30", "classic-fb-dc50"};

struct Check {
  double psnr_db = 0, dc = 0, se_mm = 0;
};

// scheme,psnr_db,dc,se_mm with a header line.
std::vector<Check> read_check(const std::string& path, const std::string& scheme) {
  std::ifstream f(path);
  EXPECT_TRUE(f) << path;
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "scheme,psnr_db,dc,se_mm") << path;
  std::vector<Check> out;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string name, p, dc, se;
    std::getline(ss, name, ',');
    std::getline(ss, p, ',');
    std::getline(ss, dc, ',');
    std::getline(ss, se, ',');
    EXPECT_EQ(name, scheme) << path;
    out.push_back({std::stod(p), std::stod(dc), std::stod(se)});
  }
  return out;
}

}  // namespace

TEST(ShippedModels, MatchTheirStoredChecks) {
  // The check's data: `isc3 data generate --seed 5 --samples 14400 --test-fraction 0.5 --val-fraction 0`.
  const std::string dir = test_support::fresh_temp_dir("isc3_shipped", "check");
  Config gen;
  gen.seed = 5;
  DatasetRequest req = DatasetRequest::from_config(gen);
  req.train_samples = 7200;
  req.val_samples = 0;
  req.test_samples = 7200;
  const DatasetSummary ds = generate_dataset(gen, req, dir + "/data");
  ASSERT_EQ(ds.test.size(), 1u);

  const std::string models = default_models_dir();
  for (const std::string& scheme : kShipped) {
    SCOPED_TRACE(scheme);
    const std::string path = models + "/" + scheme + ".check.csv";
    ASSERT_TRUE(fs::is_regular_file(path)) << path << " missing: scripts/ship_models.sh (step 5) writes it";
    const std::vector<Check> want = read_check(path, scheme);
    ASSERT_FALSE(want.empty());
    EvalRequest r;
    r.schemes = {scheme};
    for (const Check& c : want) r.psnr_db.push_back(c.psnr_db);
    r.trajectory_paths = {dir + "/data/" + ds.test.front().file};
    r.seeds = 2;
    r.slots = 1200;
    r.models_dir = models;
    r.threads = 2;
    r.skip_unavailable = false;
    const std::vector<SummaryRow> got = summarize(run_evaluation(r).rows);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i) {
      EXPECT_DOUBLE_EQ(got[i].psnr_db, want[i].psnr_db);
      EXPECT_NEAR(got[i].dc.mean, want[i].dc, 0.03) << want[i].psnr_db << " dB";
      EXPECT_NEAR(got[i].se_mm.mean, want[i].se_mm, 0.1 * want[i].se_mm) << want[i].psnr_db << " dB";
    }
  }
}

namespace {

// A models directory with the committed Case 3 network, a gain schedule and a recipe of the given text.
std::string recipe_dir(const std::string& name, const std::string& recipe) {
  const std::string dir = test_support::fresh_temp_dir("isc3_recipe", name);
  fs::copy_file(default_models_dir() + "/case3_gain.isc3nn", dir + "/case3_gain.isc3nn");
  std::ofstream(dir + "/gain_schedule.toml") << "[control]\ngain_schedule_psnr_db = [10, 50]\ngain_schedule = [2, 10]\n";
  if (!recipe.empty()) std::ofstream(dir + "/case3.scheme.toml") << recipe;
  return dir;
}

Config short_config() {
  Config c;
  c.episode.length_slots = 200;
  c.episode.warmup_slots = 10;
  c.env.trajectories = "synthetic";
  return c;
}

}  // namespace

// sched=1 puts the models directory's schedule in place of the config's gain; a recipe gives a learned
// scheme its schedule and run-time bound, which the spec's own parameters override.
TEST(ShippedModels, RecipesAndTheShippedScheduleShapeTheScheme) {
  const Config c = short_config();
  const std::string dir = recipe_dir("good", "# a comment\nbase = \"case3\"\nparams = \"trust_above=0\"\nschedule = true\n");
  {
    auto env = EnvBuilder::for_scheme("case1:sched=1", c, dir).make();
    env->reset(5, 30.0);
    EXPECT_NEAR(env->step_auto().gain_K, 6.0, 1e-9);  // halfway between 2 at 10 dB and 10 at 50 dB
  }
  const EnvBuilder shipped = EnvBuilder::for_scheme("case3", c, dir);
  EXPECT_NE(shipped.modules().find("trust_above=0"), std::string::npos) << shipped.modules();
  EXPECT_NE(shipped.modules().find("gain_schedule.toml"), std::string::npos) << shipped.modules();
  const EnvBuilder own = EnvBuilder::for_scheme("case3:trust=0.05", c, dir);  // the spec's bound replaces the recipe's
  EXPECT_EQ(own.modules().find("trust_above"), std::string::npos) << own.modules();
  for (double psnr : {10.0, 30.0, 50.0}) {
    const double k0 = 2 + 8 * (psnr - 10) / 40;
    auto a = shipped.make(), b = own.make();
    a->reset(3, psnr);
    b->reset(3, psnr);
    for (int i = 0; i < 200; ++i) {
      const SlotInfo sa = a->step_auto(), sb = b->step_auto();
      EXPECT_LE(sa.gain_K, k0 + 1e-9) << psnr << " dB, slot " << i;
      EXPECT_LE(std::abs(sb.gain_K - k0), 0.05 * c.control.k_max / 2 + 1e-9) << psnr << " dB, slot " << i;
      if (sa.terminated || sa.truncated) break;
    }
  }
}

TEST(ShippedModels, ABadRecipeIsRefusedWithItsFileAndLine) {
  const Config c = short_config();
  const auto message = [&](const std::string& recipe) {
    try {
      EnvBuilder::for_scheme("case3", c, recipe_dir("bad", recipe));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("base = \"case9\"\n").find("case3.scheme.toml:1: base must be"), std::string::npos);
  EXPECT_NE(message("base = \"case3\"\nspeed = 2\n").find("case3.scheme.toml:2: speed: unknown key"), std::string::npos);
  EXPECT_NE(message("base = \"case3\"\nparams = \"trust_above\"\n").find("is not name=value"), std::string::npos);
  EXPECT_NE(message("schedule = true\n").find("no base"), std::string::npos);
  EXPECT_NE(message("base = \"case3\"\nschedule = 1\n").find(":2: schedule must be true or false"), std::string::npos);
  // The shipped rate points need their recipe; without one the message names the file.
  EXPECT_NE(std::string([&] {
              try {
                EnvBuilder::for_scheme("hr-madrl-dc15", c, recipe_dir("none", ""));
              } catch (const Error& e) {
                return std::string(e.what());
              }
              return std::string("no error");
            }()).find("hr-madrl-dc15.scheme.toml not found"),
            std::string::npos);
}
