// The gain schedule ([control] gain_schedule, docs/env.md "Gain schedule"): the fixed-gain schemes'
// K per noise level, linear in PSNR between the points, from the σ² the Rx sees.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/signal.hpp"
#include "envs/teleop_env.hpp"

using namespace isc3;

namespace {
Config scheduled() {
  Config c;
  c.episode.length_slots = 60;
  c.episode.warmup_slots = 10;
  c.env.update_policy = "always";
  c.env.gain_policy = "fixed";
  c.control.gain_schedule_psnr_db = {10, 30, 50};
  c.control.gain_schedule = {4, 8, 20};
  return c;
}
}  // namespace

TEST(GainSchedule, InterpolatesInPsnrAndHoldsTheEnds) {
  const Config c = scheduled();
  const GainSchedule s = gain_schedule_of(c);
  ASSERT_FALSE(s.empty());
  EXPECT_DOUBLE_EQ(s.gain_at_psnr(10), 4);
  EXPECT_DOUBLE_EQ(s.gain_at_psnr(20), 6);
  EXPECT_DOUBLE_EQ(s.gain_at_psnr(45), 17);
  EXPECT_DOUBLE_EQ(s.gain_at_psnr(-5), 4);
  EXPECT_DOUBLE_EQ(s.gain_at_psnr(90), 20);
  const double range = panda_range_sq_mm2(c.spaces);
  EXPECT_NEAR(s.gain_for_sigma2(sigma2_from_psnr(20, range)), 6, 1e-9);
  EXPECT_NEAR(s.gain_for_sigma2(sigma2_from_psnr(40, range)), 14, 1e-9);
  EXPECT_TRUE(gain_schedule_of(Config{}).empty());
}

TEST(GainSchedule, TheEnvsFixedGainFollowsTheEpisodesPsnr) {
  TeleopEnv env(scheduled());
  for (const auto& [psnr, k] : {std::pair{20.0, 6.0}, std::pair{30.0, 8.0}, std::pair{45.0, 17.0}}) {
    env.reset(3, psnr);
    const SlotInfo s = env.step_auto();
    EXPECT_NEAR(s.gain_K, k, 1e-9) << psnr << " dB";
  }
  // Without a schedule: control.fixed_gain at every PSNR.
  Config c = scheduled();
  c.control.gain_schedule_psnr_db.clear();
  c.control.gain_schedule.clear();
  TeleopEnv plain(c);
  plain.reset(3, 20.0);
  EXPECT_DOUBLE_EQ(plain.step_auto().gain_K, c.control.fixed_gain);
}

TEST(GainSchedule, BadSchedulesAreRefusedWithTheKey) {
  auto message = [](const std::string& toml) {
    try {
      Config::from_toml(toml, "s.toml").validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("[control]\ngain_schedule_psnr_db = [10, 20]\ngain_schedule = [5]\n").find("control.gain_schedule has 1 gains for 2 PSNRs"),
            std::string::npos);
  EXPECT_NE(message("[control]\ngain_schedule_psnr_db = [20, 10]\ngain_schedule = [5, 6]\n").find("must be increasing"),
            std::string::npos);
  EXPECT_NE(message("[control]\ngain_schedule_psnr_db = [10, 20]\ngain_schedule = [5, 40]\n").find("must be <= control.k_max"),
            std::string::npos);
  EXPECT_NE(message("[control]\ngain_schedule = [5, \"x\"]\n").find("s.toml:2: control.gain_schedule must be a number"),
            std::string::npos);
  EXPECT_NE(message("[control]\ngain_schedule = 5\n").find("must be an array"), std::string::npos);
  // The lists survive printing and reading back.
  const Config c = Config::from_toml("[control]\ngain_schedule_psnr_db = [10, 50]\ngain_schedule = [3.75, 22.5]\n");
  const Config back = Config::from_toml(c.to_toml(false));
  EXPECT_EQ(back.control.gain_schedule, (std::vector<double>{3.75, 22.5}));
  EXPECT_EQ(back.control.gain_schedule_psnr_db, (std::vector<double>{10, 50}));
}
