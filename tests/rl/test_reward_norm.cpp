// The learners' reward normalisation ([agents] reward_norm, docs/rl.md "Reward normalisation") and
// the per-band reading of a training curve (agents/curve_bands.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "agents/curve_bands.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/rl_loop.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

using namespace isc3;

namespace {

Config small_config(const std::string& norm) {
  Config cfg;
  cfg.seed = 3;
  cfg.episode.length_slots = 400;
  cfg.episode.warmup_slots = 20;
  cfg.env.trajectories = "synthetic";
  cfg.agents.reward_norm = norm;
  return cfg;
}

// Mean |scaled r_update| over an episode that skips every other slot, at a fixed gain.
double mean_scaled_reward(const Config& cfg, double psnr_db, double* scale) {
  auto env = make_rl_env(cfg);
  env->reset(11, psnr_db);
  *scale = learning_reward_scale(cfg, *env);
  double sum = 0;
  long n = 0;
  for (int i = 0;; ++i) {
    env->act_update(i % 2);
    const SlotInfo info = env->act_gain(0.0);
    sum += std::abs(*scale * info.reward_update);
    ++n;
    if (info.terminated || info.truncated || info.fault) break;
  }
  return sum / double(n);
}

}  // namespace

TEST(RewardNorm, SigmaDividesByTenTimesTheEpisodesDeltaLSquared) {
  const Config cfg = small_config("sigma");
  for (double psnr : {10.0, 30.0, 50.0}) {
    auto env = make_rl_env(cfg);
    env->reset(1, psnr);
    const double noise_rms = std::sqrt(3.0 * env->sigma2_mm2());
    const double delta_l = cfg.reward.delta_l_mm + cfg.reward.delta_l_per_sigma * noise_rms;
    EXPECT_NEAR(env->reward().delta_l, delta_l, 1e-9);
    EXPECT_NEAR(learning_reward_scale(cfg, *env), 1.0 / (10.0 * delta_l * delta_l), 1e-15) << psnr;
  }
  const Config none = small_config("none");
  auto env = make_rl_env(none);
  env->reset(1, 20.0);
  EXPECT_EQ(learning_reward_scale(none, *env), 0.01);
}

TEST(RewardNorm, SigmaBringsThePsnrBandsToOneScale) {
  double s10 = 0, s50 = 0;
  const double sigma10 = mean_scaled_reward(small_config("sigma"), 10, &s10);
  const double sigma50 = mean_scaled_reward(small_config("sigma"), 50, &s50);
  const double none10 = mean_scaled_reward(small_config("none"), 10, &s10);
  const double none50 = mean_scaled_reward(small_config("none"), 50, &s50);
  // Unnormalised, the 10 dB rewards are hundreds of times the 50 dB ones; normalised, within 10x.
  std::printf("mean scaled reward per slot: sigma %.4g (10 dB) %.4g (50 dB); none %.4g %.4g\n", sigma10, sigma50, none10, none50);
  EXPECT_GT(none10 / none50, 100.0) << none10 << " " << none50;
  EXPECT_LT(sigma10 / sigma50, 10.0) << sigma10 << " " << sigma50;
  EXPECT_GT(sigma10 / sigma50, 0.1) << sigma10 << " " << sigma50;
}

TEST(RewardNorm, ConfigRefusesAnUnknownMode) {
  EXPECT_EQ(Config::from_toml("[agents]\nreward_norm = \"none\"\n").agents.reward_norm, "none");
  try {
    Config::from_toml("[agents]\nreward_norm = \"popart\"\n", "t.toml");
    FAIL() << "an unknown reward_norm was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("reward_norm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t.toml"), std::string::npos) << e.what();
  }
}

TEST(CurveBands, MeansOfTheFirstAndLastShareByBand) {
  // 10 episodes: PSNR 15 (band 10-20) on even episodes, 45 (band 40-50) on odd; return = −(10 − i).
  std::vector<EpisodeRecord> curve;
  for (int i = 0; i < 10; ++i) {
    EpisodeRecord r;
    r.episode = i;
    r.psnr_db = i % 2 ? 45.0 : 15.0;
    r.return_r = -(10.0 - i);
    r.dc = 0.1 * i;
    r.se_mm = 100.0 - i;
    curve.push_back(r);
  }
  curve.back().psnr_db = 50.0;  // the last band includes its upper edge
  const auto b = band_progress(curve, 0.2);  // first 2 episodes (0, 1), last 2 (8, 9)
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(b[0].n_first, 1);
  EXPECT_EQ(b[0].n_last, 1);
  EXPECT_DOUBLE_EQ(b[0].return_first, -10.0);
  EXPECT_DOUBLE_EQ(b[0].return_last, -2.0);
  EXPECT_DOUBLE_EQ(b[0].dc_last, 0.8);
  EXPECT_DOUBLE_EQ(b[0].se_last_mm, 92.0);
  EXPECT_TRUE(b[0].improved());
  EXPECT_EQ(b[3].n_first, 1);
  EXPECT_EQ(b[3].n_last, 1);
  EXPECT_DOUBLE_EQ(b[3].return_first, -9.0);
  EXPECT_DOUBLE_EQ(b[3].return_last, -1.0);
  EXPECT_EQ(b[1].n_first, 0);
  EXPECT_FALSE(b[1].improved()) << "a band without episodes is not called improved";
  curve[9].return_r = -20.0;
  EXPECT_FALSE(band_progress(curve, 0.2)[3].improved());
  const std::string table = band_progress_table(band_progress(curve, 0.2));
  EXPECT_NE(table.find("| 40-50 dB | 1 / 1 | -9 → -20 | -122.2 % (worse) |"), std::string::npos) << table;
  EXPECT_THROW(band_progress(curve, 0.0), Error);
  // A curve.csv reads back as written (`isc3 curve` reads it), and a damaged one names the line.
  const std::string dir = (std::filesystem::temp_directory_path() / "isc3_test_curve_bands").string();
  std::filesystem::create_directories(dir);
  write_file_atomic(dir + "/curve.csv", curve_csv(curve));
  EXPECT_EQ(curve_csv(read_curve_csv(dir + "/curve.csv")), curve_csv(curve));
  write_file_atomic(dir + "/bad.csv", curve_csv(curve) + "10,15,x,0,0,0,0,0,0,0,0,0,0,0\n");
  try {
    read_curve_csv(dir + "/bad.csv");
    FAIL() << "a damaged curve was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:12: field 3"), std::string::npos) << e.what();
  }
  // A curve written before the send_cost column (13 fields) reads with cost 0; 12 fields is an error.
  write_file_atomic(dir + "/old.csv", "episode,psnr_db,return_r,mean_v_mm2,dc,se_mm,eps,noise_var,loss_update,loss_gain,"
                                      "slots,updates,wall_s\n0,15,-10,1,0.5,20,1,0.2,0,0,1200,0,0.4\n");
  const std::vector<EpisodeRecord> old = read_curve_csv(dir + "/old.csv");
  ASSERT_EQ(old.size(), 1u);
  EXPECT_DOUBLE_EQ(old[0].return_r, -10);
  EXPECT_DOUBLE_EQ(old[0].wall_s, 0.4);
  EXPECT_DOUBLE_EQ(old[0].send_cost, 0);
  write_file_atomic(dir + "/short.csv", curve_csv(curve) + "10,15,-1,0,0,0,0,0,0,0,0,0\n");
  EXPECT_THROW(read_curve_csv(dir + "/short.csv"), Error);
  std::filesystem::remove_all(dir);
}
