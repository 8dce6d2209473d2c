// The feedback link and the classical frontier (docs/env.md "The feedback link", docs/classic.md): with
// no delay the Tx's copy of the Rx is the Rx, noise included; with a delay it restarts from the state
// that came back and replays the Tx's sends since; losses follow loss_p; the periodic sender keeps its
// rate; the recipes of the classic-* schemes are read, refused with the file and line, and run.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "agents/baselines_classic.hpp"
#include "agents/classic_frontier.hpp"
#include "agents/schemes.hpp"
#include "core/error.hpp"
#include "envs/teleop_env.hpp"
#include "tests/support/circle.hpp"
#include "tests/support/eval_fixtures.hpp"

using namespace isc3;

namespace {

using test_support::circle;

Config feedback_config(int64_t delay, double loss, long every_s) {
  Config c;
  c.episode.length_slots = 600;
  c.episode.warmup_slots = 20;
  c.env.psnr_mode = "fixed";
  c.env.tx_mirror = true;
  c.env.update_policy = "every_s";
  c.env.every_s = every_s;
  c.env.gain_policy = "fixed";
  c.feedback.enabled = true;
  c.feedback.delay_slots = delay;
  c.feedback.loss_p = loss;
  return c;
}

struct Slot {
  TxView tx;
  SlotInfo info;
};

std::vector<Slot> episode(const Config& cfg, double psnr_db, uint64_t seed = 11) {
  TeleopEnv env(cfg);
  env.set_receiver(std::make_unique<PredictorReceiver>(std::make_unique<KalmanPredictor>(0.1)));
  env.reset(seed, psnr_db, circle(300));
  std::vector<Slot> out;
  SlotInfo s;
  do {
    const TxView tx = env.tx_view();
    s = env.step_auto();
    out.push_back({tx, s});
  } while (!s.terminated && !s.truncated);
  return out;
}

std::string write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << text;
  return p;
}

// text with its first `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string read_error(const std::string& path) {
  try {
    read_classic_recipe(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

const char* kOneWay =
    "base = \"classic\"\ntarget_dc = 0.3\npsnr_db = [20, 40]\ntx = [\"periodic\", \"periodic\"]\n"
    "rate = [0.25, 0.5]\nthr_mm = [0, 0]\nreceiver = [\"kalman\", \"kalman\"]\naccel = [0.1, 0.3]\nschedule = true\n";

}  // namespace

TEST(Feedback, WithNoDelayTheTxKnowsTheRxExactly) {
  const auto slots = episode(feedback_config(0, 0.0, 3), 20.0);
  ASSERT_EQ(slots.size(), 300u);
  long skipped = 0;
  for (size_t i = 1; i < slots.size(); ++i) {
    EXPECT_EQ(slots[i].tx.feedback_age_slots, 1) << "slot " << i;
    if (slots[i].info.a == 0) {
      // What the Rx shows when the Tx skips: the Tx's copy says it, noise included.
      EXPECT_LT((slots[i].tx.rx_skip_mm - slots[i].info.x_tilde).norm(), 1e-9) << "slot " << i;
      ++skipped;
    }
  }
  EXPECT_GT(skipped, 150);
  EXPECT_EQ(slots[0].tx.feedback_age_slots, -1);  // nothing has come back before the first slot
}

TEST(Feedback, ADelayedStateIsReplayedWithTheTxsSends) {
  // Every 20th slot sent, the state of slot t - 6 back before the decision of slot t: a skip 6 or more
  // slots after the last send restarts from a state that holds that (noisy) packet, so the copy is
  // exact; a skip within 5 slots of a send replays the noise-free value and misses what the packet's
  // noise moved the filter by.
  const auto slots = episode(feedback_config(5, 0.0, 20), 20.0);
  double near_gap = 0;
  long near = 0, far = 0;
  for (size_t i = 40; i < slots.size(); ++i) {
    EXPECT_EQ(slots[i].tx.feedback_age_slots, 6) << "slot " << i;
    if (slots[i].info.a == 1) continue;
    const long since_send = long(i % 20);
    const double gap = (slots[i].tx.rx_skip_mm - slots[i].info.x_tilde).norm();
    if (since_send >= 6) {
      EXPECT_LT(gap, 1e-9) << "slot " << i;
      ++far;
    } else {
      near_gap += gap;
      ++near;
    }
  }
  EXPECT_GT(far, 100);
  EXPECT_GT(near_gap / double(near), 1.0);
}

TEST(Feedback, LossesFollowLossPAndRepeatWithTheSeed) {
  const Config cfg = feedback_config(0, 0.5, 3);
  const auto a = episode(cfg, 30.0, 5), b = episode(cfg, 30.0, 5);
  long fresh = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].tx.feedback_age_slots, b[i].tx.feedback_age_slots) << "slot " << i;
    EXPECT_EQ(a[i].tx.rx_skip_mm, b[i].tx.rx_skip_mm) << "slot " << i;
    if (a[i].tx.feedback_age_slots == 1) ++fresh;
  }
  // Each slot's state arrives with probability 0.5: 299 draws, 3 standard deviations = 26 slots.
  EXPECT_NEAR(double(fresh), 149.5, 26.0);
}

TEST(PeriodicSend, ARateOfOneOverSIsEveryS) {
  PeriodicSend third(1.0 / 3.0), fractional(0.0892857);
  EverySSend every3(3);
  TxView tx;
  long sent = 0;
  for (long t = 0; t < 1200; ++t) {
    tx.slot = t;
    EXPECT_EQ(third.act(UpdateObs::Zero(), tx), every3.act(UpdateObs::Zero(), tx)) << "slot " << t;
    sent += fractional.act(UpdateObs::Zero(), tx);
  }
  // floor(1199 r) + 1 sends: 108, evenly spread.
  EXPECT_EQ(sent, 108);
}

TEST(ClassicRecipe, ReadsItsRowsAndRefusesWithFileAndLine) {
  const std::string dir = test_support::fresh_temp_dir("isc3_classic", "recipe");
  const ClassicRecipe r = read_classic_recipe(write(dir, "ok.toml", kOneWay));
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(r.target_dc, 0.3);
  EXPECT_FALSE(r.feedback);
  EXPECT_DOUBLE_EQ(r.rows[1].rate, 0.5);
  EXPECT_DOUBLE_EQ(r.rows[1].accel, 0.3);
  EXPECT_FALSE(r.rows[0].sfr);

  std::string bad = replaced(kOneWay, "rate = [0.25, 0.5]", "rate = [0.25]");
  EXPECT_NE(read_error(write(dir, "short.toml", bad)).find("rate has 1 entries for 2 PSNRs"), std::string::npos);
  bad = replaced(kOneWay, "tx = [\"periodic\", \"periodic\"]", "tx = [\"periodic\", \"event\"]");
  EXPECT_NE(read_error(write(dir, "event.toml", bad)).find("an event trigger needs the feedback link"), std::string::npos);
  EXPECT_NE(read_error(write(dir, "key.toml", std::string(kOneWay) + "colour = 1\n")).find("key.toml:10: colour: unknown key"),
            std::string::npos);
  bad = replaced(kOneWay, "[\"kalman\", \"kalman\"]", "[\"kalman\", \"lstm\"]");
  EXPECT_NE(read_error(write(dir, "rx.toml", bad)).find("rx.toml:7: receiver must hold \"sfr\" or \"kalman\""), std::string::npos);
  EXPECT_NE(read_error(write(dir, "fb.toml", std::string(kOneWay) + "feedback_delay_slots = 5\n")).find("together"),
            std::string::npos);
}

TEST(ClassicScheme, RunsItsRowAtEachPsnrWithTheFeedbackOfItsRecipe) {
  const std::string dir = test_support::fresh_temp_dir("isc3_classic", "scheme");
  write(dir, "gain_schedule.toml", "[control]\ngain_schedule_psnr_db = [20, 40]\ngain_schedule = [4, 12]\n");
  write(dir, "classic-dc30.scheme.toml", kOneWay);
  Config cfg;
  cfg.episode.length_slots = 600;
  cfg.episode.warmup_slots = 20;
  const EnvBuilder b = EnvBuilder::for_scheme("classic-dc30", cfg, dir);
  EXPECT_FALSE(b.config().feedback.enabled);
  for (const auto& [psnr, rate] : {std::pair{20.0, 0.25}, std::pair{40.0, 0.5}}) {
    const auto env = b.make();
    env->reset(3, psnr, circle(600));
    SlotInfo s;
    long sent = 0;
    do {
      s = env->step_auto();
      if (!s.warmup) sent += s.a;
    } while (!s.terminated && !s.truncated);
    EXPECT_NEAR(double(sent) / 580.0, rate, 0.01) << psnr << " dB";
    EXPECT_NEAR(s.gain_K, psnr == 20.0 ? 4.0 : 12.0, 0.05);  // σ² holds the sensing noise too
  }
  // With the feedback link: the recipe's delay and loss reach the env, and the event row sends on
  // the fed-back error.
  std::string fb = replaced(kOneWay, "tx = [\"periodic\", \"periodic\"]", "tx = [\"event\", \"periodic\"]");
  fb = replaced(fb, "thr_mm = [0, 0]", "thr_mm = [20, 0]");
  write(dir, "classic-fb-dc30.scheme.toml", fb + "feedback_delay_slots = 3\nfeedback_loss_p = 0.1\n");
  const EnvBuilder f = EnvBuilder::for_scheme("classic-fb-dc30", cfg, dir);
  EXPECT_TRUE(f.config().feedback.enabled);
  EXPECT_EQ(f.config().feedback.delay_slots, 3);
  EXPECT_DOUBLE_EQ(f.config().feedback.loss_p, 0.1);
  const auto env = f.make();
  env->reset(3, 20.0, circle(600));
  EXPECT_TRUE(env->tx_view().has_rx_mirror);
  SlotInfo s;
  long sent = 0;
  do {
    const TxView tx = env->tx_view();
    const bool off = (tx.x_hat_b_mm - tx.rx_skip_mm).norm() > 20.0;
    s = env->step_auto();
    if (!s.warmup) {
      EXPECT_EQ(s.a, off ? 1 : 0) << "slot " << s.slot;
      sent += s.a;
    }
  } while (!s.terminated && !s.truncated);
  EXPECT_GT(sent, 0);
}

TEST(KalmanEvent, TheOracleIsTheFeedbackLinkWithoutDelayOrLoss) {
  Config cfg;
  const EnvBuilder o = EnvBuilder::for_scheme("kalman_event:thr=5,oracle=1", cfg, "/nonexistent");
  EXPECT_TRUE(o.config().feedback.enabled);
  EXPECT_EQ(o.config().feedback.delay_slots, 0);
  EXPECT_DOUBLE_EQ(o.config().feedback.loss_p, 0.0);
  const EnvBuilder m = EnvBuilder::for_scheme("kalman_event:thr=5", cfg, "/nonexistent");
  EXPECT_FALSE(m.config().feedback.enabled);
  try {
    EnvBuilder::for_scheme("kalman:s=2,rate=0.5", cfg, "/nonexistent");
    ADD_FAILURE() << "s and rate together were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not both"), std::string::npos) << e.what();
  }
}
