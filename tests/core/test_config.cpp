#include <gtest/gtest.h>

#include <set>

#include "core/config.hpp"
#include "core/error.hpp"

using namespace isc3;

static std::string error_of(const std::string& toml) {
  try {
    Config::from_toml(toml, "test.toml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsRoundTripThroughToml) {
  const Config d;
  const Config back = Config::from_toml(d.to_toml(true), "defaults.toml");
  EXPECT_EQ(back.to_toml(false), d.to_toml(false));
  EXPECT_DOUBLE_EQ(back.channel.psnr_db, 30.0);
  EXPECT_EQ(back.episode.warmup_slots, 80);
}

TEST(Config, DefaultsFollowSpec) {
  const Config c;
  EXPECT_DOUBLE_EQ(c.time.slot_hz, 120.0);
  EXPECT_EQ(c.time.substeps, 10);
  EXPECT_DOUBLE_EQ(c.spaces.touch_lo_mm[2], -220.0);
  EXPECT_DOUBLE_EQ(c.spaces.panda_hi_mm[2], 400.0);
  EXPECT_DOUBLE_EQ(c.control.k_max, 30.0);
  EXPECT_DOUBLE_EQ(c.control.fixed_gain, 15.0);
  EXPECT_DOUBLE_EQ(c.agents.p_a, 0.4);
  EXPECT_DOUBLE_EQ(c.agents.eps_decay, 7e-4);
  EXPECT_EQ(c.agents.td3_policy_delay, 3);
  EXPECT_DOUBLE_EQ(c.agents.polyak_rho, 0.005);
  EXPECT_EQ(c.agents.batch, 1024);
  EXPECT_DOUBLE_EQ(c.sensing.sigma_s_mm, 0.025);
}

TEST(Config, OverridesApply) {
  const Config c = Config::from_toml("seed = 7\n[channel]\npsnr_db = 20\nloss_model = \"bernoulli\"\nloss_p = 0.1\n");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_DOUBLE_EQ(c.channel.psnr_db, 20.0);
  EXPECT_EQ(c.channel.loss_model, "bernoulli");
}

TEST(Config, UnknownKeyNamesKeyAndLine) {
  const std::string e = error_of("[channel]\npsnr_db = 20\npsnr = 3\n");
  EXPECT_NE(e.find("test.toml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("channel.psnr"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown"), std::string::npos) << e;
  EXPECT_NE(error_of("[nosuch]\nx = 1\n").find("nosuch.x"), std::string::npos);
  EXPECT_NE(error_of("bogus = 1\n").find("bogus"), std::string::npos);
}

TEST(Config, OutOfRangeNamesKeyValueAndRange) {
  const std::string e = error_of("[channel]\nloss_p = 1.5\n");
  EXPECT_NE(e.find("channel.loss_p"), std::string::npos) << e;
  EXPECT_NE(e.find("1.5"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 1]"), std::string::npos) << e;
  EXPECT_NE(e.find("test.toml:2"), std::string::npos) << e;
  EXPECT_NE(error_of("[episode]\nwarmup_slots = -1\n").find("episode.warmup_slots"), std::string::npos);
  EXPECT_NE(error_of("[channel]\npsnr_db = nan\n").find("out of range"), std::string::npos);
}

TEST(Config, WrongTypesAndChoices) {
  EXPECT_NE(error_of("[episode]\nwarmup_slots = 1.5\n").find("integer"), std::string::npos);
  EXPECT_NE(error_of("[channel]\nloss_model = \"burst\"\n").find("not one of"), std::string::npos);
  EXPECT_NE(error_of("[spaces]\ntouch_lo_mm = [1, 2]\n").find("3 numbers"), std::string::npos);
  EXPECT_NE(error_of("channel = 3\n").find("must be a table"), std::string::npos);
  EXPECT_NE(error_of("[channel\n").find("syntax"), std::string::npos);
}

TEST(Config, CrossFieldChecks) {
  EXPECT_NE(error_of("[reward]\ndelta_l_mm = 30\n").find("delta_u_mm"), std::string::npos);
  EXPECT_NE(error_of("[spaces]\ntouch_lo_mm = [300, 0, 0]\n").find("touch_lo_mm"), std::string::npos);
}

TEST(Config, KeysAreUniqueAndComplete) {
  const auto keys = config_keys();
  std::set<std::string> s(keys.begin(), keys.end());
  EXPECT_EQ(s.size(), keys.size());
  EXPECT_GT(keys.size(), 60u);
  // Every key appears in the printed defaults.
  std::string text = "\n";
  text += Config{}.to_toml(false);
  for (const auto& k : keys) {
    const auto name = k.substr(k.find('.') == std::string::npos ? 0 : k.find('.') + 1);
    EXPECT_NE(text.find("\n" + name + " = "), std::string::npos) << k;
  }
}

TEST(Config, SetByDottedKeyChecksLikeAFile) {
  Config c;
  c.agents.gamma = 0.5;
  c.set("agents.eps_decay", "0.0012345678901234567");
  c.set("seed", "7");
  c.set("env.trajectories", "\"data/train\"");
  c.set("channel.disturbance", "true");
  c.set("spaces.touch_lo_mm", "[-1, -2, -3]");
  EXPECT_EQ(c.agents.eps_decay, 0.0012345678901234567);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.env.trajectories, "data/train");
  EXPECT_TRUE(c.channel.disturbance);
  EXPECT_EQ(c.spaces.touch_lo_mm[2], -3.0);
  EXPECT_EQ(c.agents.gamma, 0.5);  // the other keys keep their values
  auto message = [&](const char* key, const char* value) {
    try {
      Config d;
      d.set(key, value, "sweep.toml:9");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("agents.bogus", "1"), "sweep.toml:9: unknown key 'agents.bogus'");
  EXPECT_EQ(message("agents", "1"), "sweep.toml:9: unknown key 'agents'");
  EXPECT_EQ(message("agents.eps_decay.x", "1"), "sweep.toml:9: unknown key 'agents.eps_decay.x'");
  EXPECT_EQ(message("agents.batch", "0"), "sweep.toml:9: agents.batch = 0 is out of range [1, 1000000]");
  EXPECT_EQ(message("agents.batch", "\"many\""), "sweep.toml:9: agents.batch must be an integer");
  EXPECT_NE(message("agents.batch", "1 2").find("sweep.toml:9: agents.batch = 1 2 is not a TOML value"), std::string::npos);
}

TEST(Config, PowerModelKeysAreChecked) {
  const Config c = Config::from_toml("[channel]\npower_model = \"average\"\ncommitted_dc = 0.25\npeak_to_average_db = 6\n");
  EXPECT_EQ(c.channel.power_model, "average");
  EXPECT_DOUBLE_EQ(c.channel.committed_dc, 0.25);
  EXPECT_DOUBLE_EQ(c.channel.peak_to_average_db, 6.0);
  EXPECT_EQ(Config{}.channel.power_model, "per_packet");  // the paper's view is the default
  EXPECT_EQ(error_of("[channel]\npsnr_db = 20\npower_model = \"peak\"\n"),
            "test.toml:3: channel.power_model = \"peak\" is not one of: per_packet, average");
  EXPECT_EQ(error_of("[channel]\ncommitted_dc = 1.5\n"), "test.toml:2: channel.committed_dc = 1.5 is out of range [0, 1]");
  EXPECT_EQ(error_of("[channel]\n\ncommitted_dc = -0.1\n"), "test.toml:3: channel.committed_dc = -0.1 is out of range [0, 1]");
  EXPECT_EQ(error_of("[channel]\npeak_to_average_db = 40\n"),
            "test.toml:2: channel.peak_to_average_db = 40 is out of range [0, 30]");
  EXPECT_EQ(error_of("[channel]\npower_model = 1\n"), "test.toml:2: channel.power_model must be a string");
}
