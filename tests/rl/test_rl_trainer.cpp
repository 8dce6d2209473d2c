// Replay buffer, policy files, and the trainer's checkpoint/resume determinism on a small configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>

#include "agents/d3qn.hpp"
#include "agents/hr_madrl_trainer.hpp"
#include "agents/policy_models.hpp"
#include "agents/resumable_run.hpp"
#include "agents/td3.hpp"
#include "core/error.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"
#include "core/signal.hpp"
#include "tests/support/rl_fixtures.hpp"

using namespace isc3;
using isc3::test_support::small_rl_config;
namespace fs = std::filesystem;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

Transition numbered(int i) {
  Transition t;
  t.su = Eigen::Vector3f(float(i), 1.f, 2.f);
  t.sg.setConstant(float(-i));
  t.a = i % 2;
  t.k = 0.01f * float(i);
  t.r_update = float(i) * 0.5f;
  t.r_gain = -float(i);
  t.su_next = t.su * 2.f;
  t.sg_next = t.sg * 2.f;
  t.done = i % 3 == 0;
  return t;
}

// The training result without wall times.
std::string curve_without_wall(const std::vector<EpisodeRecord>& rows) {
  std::vector<EpisodeRecord> r = rows;
  for (auto& e : r) e.wall_s = 0;
  return curve_csv(r);
}
}  // namespace

TEST(ReplayBuffer, StoresJointTransitionsAndWrapsAround) {
  ReplayBuffer rb(5);
  for (int i = 0; i < 7; ++i) rb.add(numbered(i));
  EXPECT_EQ(rb.size(), 5);
  EXPECT_EQ(rb.total_added(), 7);
  // Slots 0 and 1 were overwritten by transitions 5 and 6.
  EXPECT_FLOAT_EQ(rb.at(0).su[0], 5.f);
  EXPECT_FLOAT_EQ(rb.at(1).su[0], 6.f);
  EXPECT_FLOAT_EQ(rb.at(2).su[0], 2.f);
  const Transition t = rb.at(1);
  EXPECT_EQ(t.a, 0);
  EXPECT_FLOAT_EQ(t.k, 0.06f);
  EXPECT_FLOAT_EQ(t.r_update, 3.f);
  EXPECT_FLOAT_EQ(t.r_gain, -6.f);
  EXPECT_FLOAT_EQ(t.sg_next[4], -12.f);
  EXPECT_TRUE(t.done);

  // Same seed, same batch; the batch columns are stored transitions.
  Batch b1, b2;
  Rng r1(9), r2(9);
  rb.sample(16, r1, b1);
  rb.sample(16, r2, b2);
  EXPECT_EQ(b1.su, b2.su);
  for (int j = 0; j < 16; ++j) {
    const float id = b1.su(0, j);
    EXPECT_FLOAT_EQ(b1.r_update[j], 0.5f * id);
    EXPECT_FLOAT_EQ(b1.not_done[j], int(id) % 3 == 0 ? 0.f : 1.f);
    EXPECT_FLOAT_EQ(b1.su_next(0, j), 2.f * id);
  }

  // Round trip through a checkpoint and its replay log.
  const fs::path dir = fs::temp_directory_path() / "isc3_test_replay_roundtrip";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string log = (dir / "replay.log").string();
  nn::TensorFileWriter w("replay");
  rb.save_into(w, log);
  nn::TensorFileReader in(w.bytes(), "mem");
  ReplayBuffer back(5);
  back.load_from(in, log);
  EXPECT_EQ(back.size(), 5);
  EXPECT_EQ(back.total_added(), 7);
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(back.at(i).su[0], rb.at(i).su[0]);
  back.add(numbered(7));  // continues at the same write position
  EXPECT_FLOAT_EQ(back.at(2).su[0], 7.f);
  ReplayBuffer wrong(6);
  EXPECT_THROW(wrong.load_from(in, log), Error);
  fs::remove_all(dir);
}

namespace {
// The ring's contents (transition ids in storage order) and counters.
std::vector<float> ring_of(const ReplayBuffer& rb) {
  std::vector<float> ids{float(rb.size()), float(rb.total_added())};
  for (int64_t i = 0; i < rb.size(); ++i) ids.push_back(rb.at(i).su[0]);
  return ids;
}
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

// The log grows by the transitions since the last save: one segment per save, all of them while they
// fit the ring, else the last `capacity` (the ring wrapped between two saves). Each checkpoint
// restores its own ring from the first bytes of the log, whatever was appended after it.
TEST(ReplayLog, EachCheckpointRestoresItsRingFromTheLog) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_replay_log";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string log = (dir / "replay.log").string();
  ReplayBuffer rb(5);
  const int64_t kRow = rb.cols() * 4;
  std::vector<std::string> checkpoints;
  std::vector<std::vector<float>> rings;
  std::vector<int64_t> appended;
  int id = 0;
  for (int n : {3, 1, 2, 9, 0, 4}) {  // 3 + 1 + 2 = 6 wraps; the 9 overwrite themselves
    for (int i = 0; i < n; ++i) rb.add(numbered(id++));
    nn::TensorFileWriter w("replay");
    appended.push_back(rb.save_into(w, log));
    checkpoints.push_back(w.bytes());
    rings.push_back(ring_of(rb));
  }
  // Header 16 bytes, then per save a 16-byte segment header and its transitions (none: no segment).
  EXPECT_EQ(appended, (std::vector<int64_t>{16 + 16 + 3 * kRow, 16 + kRow, 16 + 2 * kRow, 16 + 5 * kRow, 0, 16 + 4 * kRow}));
  int64_t total = 0;
  for (int64_t a : appended) total += a;
  EXPECT_EQ(int64_t(fs::file_size(log)), total);
  for (size_t c = 0; c < checkpoints.size(); ++c) {
    ReplayBuffer back(5);
    back.load_from(nn::TensorFileReader(checkpoints[c], "checkpoint " + std::to_string(c)), log);
    EXPECT_EQ(ring_of(back), rings[c]) << "checkpoint " << c;
  }
  // Resumed from checkpoint 2 (the later appends are a tail past its length, as after a crash
  // between an append and its checkpoint), the next save cuts that tail and goes on from there.
  ReplayBuffer resumed(5);
  resumed.load_from(nn::TensorFileReader(checkpoints[2], "checkpoint 2"), log);
  ReplayBuffer straight(5);
  for (int i = 0; i < 6; ++i) straight.add(numbered(i));
  for (int i = 100; i < 103; ++i) resumed.add(numbered(i)), straight.add(numbered(i));
  nn::TensorFileWriter w("replay");
  EXPECT_EQ(resumed.save_into(w, log), 16 + 3 * kRow);
  EXPECT_EQ(int64_t(fs::file_size(log)), appended[0] + appended[1] + appended[2] + 16 + 3 * kRow);
  ReplayBuffer again(5);
  again.load_from(nn::TensorFileReader(w.bytes(), "checkpoint 2b"), log);
  EXPECT_EQ(ring_of(again), ring_of(straight));
  fs::remove_all(dir);
}

// A missing, short or other log is refused naming the log, the checkpoint and what it expects.
TEST(ReplayLog, RefusesAMissingShortOrOtherLog) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_replay_log_bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string log = (dir / "replay.log").string(), other = (dir / "other.log").string();
  ReplayBuffer rb(8), rb_other(8);
  for (int i = 0; i < 6; ++i) rb.add(numbered(i)), rb_other.add(numbered(i + (i == 4)));  // one transition differs
  nn::TensorFileWriter w("replay"), w_other("replay");
  rb.save_into(w, log);
  rb_other.save_into(w_other, other);
  const nn::TensorFileReader ckpt(w.bytes(), "ckpt.isc3nn");
  const int64_t length = int64_t(fs::file_size(log));
  const std::string expects = "ckpt.isc3nn expects " + std::to_string(length) + " bytes holding 6 transitions";
  ReplayBuffer back(8);

  fs::copy_file(log, dir / "saved.log");
  fs::resize_file(log, uintmax_t(length - 1));  // torn
  std::string e = error_of([&] { back.load_from(ckpt, log); });
  EXPECT_NE(e.find(log + ": replay log of " + std::to_string(length - 1) + " bytes, too short: " + expects), std::string::npos) << e;

  fs::remove(log);
  e = error_of([&] { back.load_from(ckpt, log); });
  EXPECT_NE(e.find(log + ": cannot read the replay log"), std::string::npos) << e;
  EXPECT_NE(e.find(expects), std::string::npos) << e;

  fs::copy_file(other, log);  // same length, another transition
  e = error_of([&] { back.load_from(ckpt, log); });
  EXPECT_NE(e.find(log + ": does not match ckpt.isc3nn: FNV-1a 64 of its first " + std::to_string(length) + " bytes"),
            std::string::npos) << e;

  fs::remove(log);
  fs::copy_file(dir / "saved.log", log);
  {
    std::ofstream f(log, std::ios::binary | std::ios::app);
    f << "torn tail";
  }
  back.load_from(ckpt, log);  // a tail past the checkpoint's length is not part of it
  EXPECT_EQ(ring_of(back), ring_of(rb));
  EXPECT_EQ(back.size(), 6);
  fs::remove_all(dir);
}

TEST(Observations, NormalisationMapsTheRawScalesToOrderOne) {
  ObsScale s;
  const Eigen::Vector3f u = normalise_update_obs(UpdateObs(-0.4, 40, 480000.0 / 1e5), s);  // 50 dB: σ² = 4.8
  EXPECT_FLOAT_EQ(u[0], -0.4f);
  EXPECT_FLOAT_EQ(u[1], 0.5f);
  EXPECT_NEAR(u[2], (std::log10(4.8) - 2.68) / 2, 1e-6);
  EXPECT_NEAR(u[2], -1.0, 0.01);
  GainObs g;
  g << 10, -40, 1000, 1, 48000;  // 10 dB
  const auto n = normalise_gain_obs(g, s);
  EXPECT_FLOAT_EQ(n[0], 0.5f);
  EXPECT_FLOAT_EQ(n[1], -2.f);
  EXPECT_FLOAT_EQ(n[2], 10.f);  // clipped
  EXPECT_FLOAT_EQ(n[3], 1.f);
  EXPECT_NEAR(n[4], 1.0, 0.01);
}

TEST(PolicyFiles, RoundTripAndWrongAgentIsRefused) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_rl_policy";
  fs::create_directories(dir);
  Rng rng(3);
  D3qn q({}, rng);
  Td3 td3({}, rng);
  const std::string up = (dir / "u.isc3nn").string(), gp = (dir / "g.isc3nn").string();
  save_policy(up, PolicyKind::D3qnUpdate, q.online(), ObsScale{});
  save_policy(gp, PolicyKind::Td3Gain, td3.actor(), ObsScale{});
  Config cfg;
  auto u = load_update_policy(up, cfg);
  auto g = load_gain_policy(gp, cfg);
  EXPECT_EQ(u->name(), "d3qn");
  EXPECT_EQ(g->name(), "td3");
  Rng obs(5);
  for (int i = 0; i < 50; ++i) {
    const UpdateObs o(obs.uniform(-2, 0), double(obs.below(200)), obs.uniform(5, 50000));
    EXPECT_EQ(u->act(o, TxView{}), q.greedy(normalise_update_obs(o, ObsScale{})));
    GainObs go;
    go << obs.uniform(-30, 30), obs.uniform(-30, 30), obs.uniform(-30, 30), double(obs.below(2)), obs.uniform(5, 50000);
    EXPECT_FLOAT_EQ(float(g->act(go)), td3.act(normalise_gain_obs(go, ObsScale{})));
  }
  try {
    load_update_policy(gp, cfg);
    FAIL() << "a gain policy loaded as update policy";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not an update policy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_gain_policy(up, cfg), Error);
  EXPECT_THROW(load_gain_policy((dir / "missing.isc3nn").string(), cfg), Error);
  fs::remove_all(dir);
}

// A run interrupted after its last checkpoint (the episodes after it are lost, as with kill -9) and
// resumed ends bit-identical to a run that was never interrupted.
// Each family of loops, and the off-policy loop with the rate knob (its send cost is in the checkpoint);
// the set-point case with the soft send, whose policy file carries its temperature.
TEST(Trainer, ResumeFromCheckpointEqualsUninterruptedRun) {
  struct Case {
    Scheme scheme;
    double target_dc;
    int greedy_every;  // [agents] target_dc_greedy_every
    bool mirror = false;  // [agents] update_features = "mirror"
    bool set_point = false;  // [agents] target_dc_mode = "set", with [agents] send_temperature = 0.02
    int gain_hold = 1;       // [agents] gain_hold
  };
  for (const Case& c : {Case{Scheme::HrMadrl, 0.0, 0}, Case{Scheme::Case6, 0.0, 0}, Case{Scheme::Case7, 0.0, 0},
                        Case{Scheme::HrMadrl, 0.2, 0}, Case{Scheme::Case5, 0.2, 2}, Case{Scheme::HrMadrl, 0.0, 0, true},
                        Case{Scheme::HrMadrl, 0.95, 2, false, true}, Case{Scheme::HrMadrl, 0.0, 0, false, false, 5},
                        Case{Scheme::Case6, 0.0, 0, false, false, 5}, Case{Scheme::Case3, 0.0, 0, false, false, 5}}) {
    const Scheme scheme = c.scheme;
    const double target_dc = c.target_dc;
    Config cfg = small_rl_config();
    cfg.agents.target_dc = target_dc;
    cfg.agents.target_dc_greedy_every = c.greedy_every;
    if (c.mirror) cfg.agents.update_features = "mirror";
    if (c.set_point) {
      cfg.agents.target_dc_mode = "set";
      cfg.agents.send_temperature = 0.02;
    }
    cfg.agents.gain_hold = c.gain_hold;
    if (target_dc > 0) cfg.agents.eps_start = 0.3;  // greedy choices from the first episode on
    const fs::path base = fs::temp_directory_path() /
                          ("isc3_test_rl_resume_" + scheme_name(scheme) + (target_dc > 0 ? "_dc" + std::to_string(c.greedy_every) : "") +
                           (c.mirror ? "_mirror" : "") + (c.set_point ? "_set" : "") +
                           (c.gain_hold > 1 ? "_hold" + std::to_string(c.gain_hold) : ""));
    fs::remove_all(base);
    TrainerOptions o;
    o.scheme = scheme;
    o.checkpoint_every = 2;
    o.progress = false;

    o.out_dir = (base / "straight").string();
    const TrainResult straight = HrMadrlTrainer(cfg, o).run();
    ASSERT_TRUE(straight.finished);
    ASSERT_EQ(straight.curve.size(), 6u);

    o.out_dir = (base / "interrupted").string();
    o.stop_after_episodes = 3;  // checkpoint at episode 2, episode 3 is lost
    const TrainResult first = HrMadrlTrainer(cfg, o).run();
    EXPECT_FALSE(first.finished);
    o.stop_after_episodes = -1;
    const TrainResult resumed = HrMadrlTrainer(cfg, o).run();
    ASSERT_TRUE(resumed.finished);
    EXPECT_EQ(resumed.collected_slots, 4 * 140) << "resumed at episode 2: 4 episodes of 140 slots";

    EXPECT_EQ(curve_without_wall(straight.curve), curve_without_wall(resumed.curve)) << scheme_name(scheme);
    for (const std::string& f : {straight.update_policy_path, straight.gain_policy_path}) {
      if (f.empty()) continue;
      const std::string name = fs::path(f).filename().string();
      EXPECT_EQ(slurp((base / "straight" / name).string()), slurp((base / "interrupted" / name).string()))
          << scheme_name(scheme) << " " << name;
    }
    // The learning did something: the policy files differ from a fresh network's.
    EXPECT_GT(straight.gradient_updates, 0);
    double max_cost = 0, min_cost = 0;
    for (const EpisodeRecord& r : straight.curve) {
      max_cost = std::max(max_cost, r.send_cost);
      min_cost = std::min(min_cost, r.send_cost);
    }
    if (c.set_point) {  // a duty cycle below the set point turns the cost into a bonus, restored on resume
      EXPECT_LT(min_cost, 0) << "the send cost went below 0";
    } else if (target_dc > 0) {
      EXPECT_GT(max_cost, 0) << "the send cost moved";
      EXPECT_EQ(min_cost, 0) << "a cap's cost is never negative";
    } else {
      EXPECT_EQ(max_cost, 0);
    }
    for (const EpisodeRecord& r : straight.curve) {  // every k-th episode T plays without exploring
      if (c.greedy_every > 0) {
        EXPECT_EQ(r.eps == 0, r.episode % c.greedy_every == c.greedy_every - 1) << r.episode;
      }
    }
    if (c.mirror) {  // the trained update policy takes the fourth feature and asks the env for the copy
      const auto u = load_update_policy(straight.update_policy_path, cfg);
      EXPECT_TRUE(u->needs_rx_mirror());
    }
    if (c.set_point) {  // the soft send is in the policy file
      const auto u = load_update_policy(straight.update_policy_path, cfg);
      EXPECT_DOUBLE_EQ(dynamic_cast<const NetUpdatePolicy&>(*u).send_temperature(), 0.02);
    }
    if (c.gain_hold > 1) {  // the held decision is in the gain policy file, its macro steps in a log of their own
      const auto g = load_gain_policy(straight.gain_policy_path, cfg);
      EXPECT_EQ(dynamic_cast<const NetGainPolicy&>(*g).gain_hold(), c.gain_hold);
      EXPECT_EQ(slurp((base / "straight" / "gain_replay.log").string()), slurp((base / "interrupted" / "gain_replay.log").string()));
      // Case 3 has no D3QN: nothing learns from the joint buffer, so it keeps none, and its updates
      // begin once the macro steps fill a batch (27 per episode of 140 slots, batch 64: episode 2).
      // With D3QN the joint buffer is there and its updates begin in episode 0.
      const bool joint = scheme != Scheme::Case3;
      EXPECT_EQ(fs::exists(base / "straight" / "replay.log"), joint) << scheme_name(scheme);
      EXPECT_EQ(straight.curve[0].updates > 0, joint) << scheme_name(scheme);
      EXPECT_EQ(straight.curve[1].updates > 0, joint) << scheme_name(scheme);
      EXPECT_GT(straight.curve[2].updates, 0) << scheme_name(scheme);
    }
    fs::remove_all(base);
  }
}

// Several checkpoints and two interruptions with the replay ring wrapping: 139 transitions per
// episode into a ring of 300 with a checkpoint every episode, and into a ring of 200 with a
// checkpoint every 3 episodes (more transitions between two checkpoints than the ring holds). The
// first interruption leaves a torn append past its last checkpoint (a crash between the append and
// the checkpoint). The resumed run ends bit-identical, its replay log byte-identical.
TEST(Trainer, ResumeAfterSeveralCompactCheckpointsEqualsUninterruptedRun) {
  struct Case {
    int64_t replay, every;
  };
  for (const Case c : {Case{300, 1}, Case{200, 3}}) {
    Config cfg = small_rl_config();
    cfg.agents.replay = c.replay;
    cfg.agents.episodes = 9;
    const std::string what = "replay " + std::to_string(c.replay) + ", checkpoint every " + std::to_string(c.every);
    const fs::path base = fs::temp_directory_path() / "isc3_test_rl_resume_compact";
    fs::remove_all(base);
    TrainerOptions o;
    o.checkpoint_every = c.every;
    o.progress = false;

    o.out_dir = (base / "straight").string();
    const TrainResult straight = HrMadrlTrainer(cfg, o).run();
    ASSERT_TRUE(straight.finished) << what;
    EXPECT_EQ(straight.checkpoints, 9 / c.every) << what;
    EXPECT_GT(straight.checkpoint_bytes, int64_t(fs::file_size(base / "straight" / "replay.log") +
                                                 fs::file_size(base / "straight" / "checkpoint.isc3nn")));

    o.out_dir = (base / "interrupted").string();
    o.stop_after_episodes = 5;  // checkpoint at 5 (every 1) or 3 (every 3)
    EXPECT_FALSE(HrMadrlTrainer(cfg, o).run().finished);
    {
      std::ofstream f(base / "interrupted" / "replay.log", std::ios::binary | std::ios::app);
      f << std::string(1000, 'x');
    }
    o.stop_after_episodes = 3;  // to 8 (every 1) or 6 (every 3)
    EXPECT_FALSE(HrMadrlTrainer(cfg, o).run().finished);
    o.stop_after_episodes = -1;
    const TrainResult resumed = HrMadrlTrainer(cfg, o).run();
    ASSERT_TRUE(resumed.finished) << what;
    EXPECT_EQ(resumed.collected_slots, (c.every == 1 ? 1 : 3) * 140) << what;

    EXPECT_EQ(curve_without_wall(straight.curve), curve_without_wall(resumed.curve)) << what;
    for (const std::string name : {"hr-madrl_update.isc3nn", "hr-madrl_gain.isc3nn", "replay.log"})
      EXPECT_TRUE(slurp((base / "straight" / name).string()) == slurp((base / "interrupted" / name).string()))
          << what << ": " << name << " differs";
    fs::remove_all(base);
  }
}

// A replay log that is short (torn) or of another run, and a checkpoint of the earlier format (the
// whole replay buffer inside), are refused naming the file and what was expected; nothing is touched.
TEST(Trainer, RefusesATornOrOtherReplayLogAndAnOldCheckpoint) {
  Config cfg = small_rl_config();
  cfg.agents.episodes = 3;
  const fs::path base = fs::temp_directory_path() / "isc3_test_rl_bad_log";
  fs::remove_all(base);
  TrainerOptions o;
  o.progress = false;
  o.checkpoint_every = 1;
  o.stop_after_episodes = 2;
  o.out_dir = (base / "other").string();
  Config other = cfg;
  other.agents.reward_norm = "none";  // the same transitions but their rewards
  HrMadrlTrainer(other, o).run();
  o.out_dir = (base / "run").string();
  HrMadrlTrainer(cfg, o).run();
  const fs::path log = base / "run" / "replay.log", ckpt = base / "run" / "checkpoint.isc3nn";
  const std::string good = slurp(log.string());
  ASSERT_EQ(fs::file_size(log), fs::file_size(base / "other" / "replay.log"));
  const std::string expects = ckpt.string() + " expects " + std::to_string(good.size()) + " bytes holding " +
                              std::to_string(2 * 139) + " transitions";
  o.stop_after_episodes = -1;

  fs::resize_file(log, good.size() / 2);
  std::string e = error_of([&] { HrMadrlTrainer(cfg, o).run(); });
  EXPECT_NE(e.find(log.string() + ": replay log of " + std::to_string(good.size() / 2) + " bytes, too short: " + expects),
            std::string::npos) << e;
  EXPECT_EQ(fs::file_size(log), good.size() / 2) << "the refused log is left as it is";

  fs::copy_file(base / "other" / "replay.log", log, fs::copy_options::overwrite_existing);
  e = error_of([&] { HrMadrlTrainer(cfg, o).run(); });
  EXPECT_NE(e.find(log.string() + ": does not match " + ckpt.string() + ": FNV-1a 64"), std::string::npos) << e;
  EXPECT_NE(e.find(expects), std::string::npos) << e;

  nn::TensorFileWriter old("isc3 rl checkpoint hr-madrl");
  put_values(old, "fingerprint", {double(cfg.seed)});
  old.write(ckpt.string());
  e = error_of([&] { HrMadrlTrainer(cfg, o).run(); });
  EXPECT_NE(e.find(ckpt.string() + ": \"isc3 rl checkpoint hr-madrl\", expected \"isc3 rl checkpoint v2 hr-madrl\""),
            std::string::npos) << e;
  EXPECT_NE(e.find("a checkpoint format this version does not resume"), std::string::npos) << e;
  fs::remove_all(base);
}

TEST(Trainer, RefusesACheckpointOfAnotherRun) {
  Config cfg = small_rl_config();
  cfg.agents.episodes = 2;
  const fs::path base = fs::temp_directory_path() / "isc3_test_rl_other";
  fs::remove_all(base);
  TrainerOptions o;
  o.out_dir = base.string();
  o.progress = false;
  o.checkpoint_every = 1;
  HrMadrlTrainer(cfg, o).run();
  cfg.seed = 43;
  try {
    HrMadrlTrainer(cfg, o).run();
    FAIL() << "resumed a checkpoint of another seed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seed 42"), std::string::npos) << e.what();
  }
  // Another config key that shapes training is refused; more episodes are not.
  cfg.seed = 42;
  Config other = cfg;
  other.agents.lr = 5e-4;
  try {
    HrMadrlTrainer(other, o).run();
    FAIL() << "resumed a checkpoint of another learning rate";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("config keys (hash"), std::string::npos) << e.what();
  }
  Config longer = cfg;
  longer.agents.episodes = 3;
  o.episodes = 3;
  EXPECT_EQ(HrMadrlTrainer(longer, o).run().collected_slots, 140) << "resumed at episode 2 of 3";
  fs::remove_all(base);
}

// The D3QN target schedule is its own key: it changes T's updates and leaves F's (TD3) alone within
// the first episode's updates; TD3's policy delay does the reverse. Hard target copies (ρ = 1) and
// the squared TD loss, so that a target update shows in the online network after the next Adam steps
// (with ρ = 0.005 the difference after 4 updates is below float resolution, and the Huber gradient
// of the first episode's large TD errors is their sign, whatever the target).
TEST(Trainer, D3qnTargetScheduleHasItsOwnKey) {
  const fs::path base = fs::temp_directory_path() / "isc3_test_rl_target_key";
  fs::remove_all(base);
  auto train = [&](const std::string& name, int64_t d3qn_every, int64_t td3_delay) {
    Config cfg = small_rl_config();
    cfg.agents.episodes = 1;
    cfg.agents.polyak_rho = 1.0;
    cfg.agents.d3qn_target_every = d3qn_every;
    cfg.agents.td3_policy_delay = td3_delay;
    TrainerOptions o;
    o.out_dir = (base / name).string();
    o.progress = false;
    o.huber_td = false;
    const TrainResult r = HrMadrlTrainer(cfg, o).run();
    EXPECT_EQ(r.gradient_updates, 4);
    return std::make_pair(slurp(r.update_policy_path), slurp(r.gain_policy_path));
  };
  const auto ref = train("ref", 3, 3);
  const auto d3qn_1 = train("d3qn1", 1, 3);
  const auto td3_1 = train("td3_1", 3, 1);
  // Compared as booleans: a failure prints no policy file.
  EXPECT_TRUE(ref.first != d3qn_1.first);
  EXPECT_TRUE(ref.second == d3qn_1.second);
  EXPECT_TRUE(ref.first == td3_1.first);
  EXPECT_TRUE(ref.second != td3_1.second);
  fs::remove_all(base);
}

// PPO's settings come from [agents] ppo_*: 120 rollout slots (140 minus 20 of warm-up) in minibatches
// of 40 over 2 epochs are 6 gradient steps per episode.
TEST(Trainer, PpoSettingsComeFromTheConfig) {
  Config cfg = small_rl_config();
  cfg.agents.episodes = 2;
  cfg.agents.ppo_minibatch = 40;
  cfg.agents.ppo_epochs = 2;
  const fs::path base = fs::temp_directory_path() / "isc3_test_rl_ppo_keys";
  fs::remove_all(base);
  TrainerOptions o;
  o.scheme = Scheme::Case7;
  o.out_dir = base.string();
  o.progress = false;
  const TrainResult r = HrMadrlTrainer(cfg, o).run();
  EXPECT_EQ(r.gradient_updates, 2 * 6);
  EXPECT_EQ(r.curve.back().updates, 12);
  fs::remove_all(base);
}

TEST(ResumableRun, RefusesAnotherKindOrOtherSettings) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_resumable_run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "run.ckpt").string();
  Rng rng(5);
  rng.normal();  // a cached spare rides along
  const ResumableRun run(path, "test run", {{"seed", 5}, {"lr", 1e-3}});
  EXPECT_EQ(run.open(true), nullptr) << "no checkpoint yet";
  run.write([&](nn::TensorFileWriter& out) {
    put_values(out, "counters", {7, 0.25});
    put_rng(out, "rng", rng);
  });
  EXPECT_EQ(run.open(false), nullptr) << "resume off";
  const auto in = run.open(true);
  ASSERT_NE(in, nullptr);
  EXPECT_EQ(get_values(*in, "counters", 2), (std::vector<double>{7, 0.25}));
  Rng back(0);
  get_rng(*in, "rng", back);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(back.normal(), rng.normal());
  try {
    ResumableRun(path, "test run", {{"seed", 5}, {"lr", 2e-3}}).open(true);
    FAIL() << "a checkpoint of other settings was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lr 0.001 (this run: 0.002)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ResumableRun(path, "other run", {{"seed", 5}, {"lr", 1e-3}}).open(true), Error);
  run.remove();
  EXPECT_FALSE(fs::exists(path));
  fs::remove_all(dir);
}

// A model card names the changed config keys and carries no absolute path of the machine.
TEST(Trainer, ModelCardHasNoAbsolutePaths) {
  Config cfg = small_rl_config();
  cfg.env.sfe_model = "/nonexistent/models/sfe_mine.isc3nn";
  cfg.env.trajectories = (fs::current_path() / "data" / "train").string();
  TrainerOptions o;
  o.scheme = Scheme::Case5;
  EpisodeRecord last;
  last.updates = 40;
  const std::string card = rl_model_card(cfg, o, {last}, "scheme PSNR\ncase5 20\n");
  EXPECT_EQ(card.find("/nonexistent"), std::string::npos) << card;
  EXPECT_EQ(card.find(fs::current_path().string()), std::string::npos) << card;
  EXPECT_NE(card.find("`sfe_mine.isc3nn`"), std::string::npos) << card;
  EXPECT_NE(card.find("`data/train`"), std::string::npos) << card;
  EXPECT_NE(card.find("`agents.batch = 64`"), std::string::npos) << card;
  EXPECT_NE(card.find("`seed = 42`"), std::string::npos) << card;
  EXPECT_NE(card.find("case5_update.isc3nn"), std::string::npos) << card;
  EXPECT_EQ(card.find("case5_gain.isc3nn"), std::string::npos) << "Case 5 has no learned gain";
  EXPECT_NE(card.find("1 episodes, 40 gradient updates"), std::string::npos) << card;
  EXPECT_NE(card.find("case5 20\n```"), std::string::npos) << card;
}

// The rate knob and the mirror feature need the D3QN update agent of the off-policy loop; Case 3 (always
// sending) and Case 7 (PPO) refuse each by its key.
TEST(Trainer, RefusesTheRateKnobAndTheMirrorFeatureWithoutAD3qnUpdateAgent) {
  struct Option {
    std::string key;
    void (*set)(Config&);
  };
  const Option options[] = {{"target_dc", [](Config& c) { c.agents.target_dc = 0.2; }},
                            {"update_features", [](Config& c) { c.agents.update_features = "mirror"; }}};
  for (const Option& option : options) {
    for (Scheme scheme : {Scheme::Case3, Scheme::Case7}) {
      Config cfg = small_rl_config();
      option.set(cfg);
      TrainerOptions o;
      o.scheme = scheme;
      o.progress = false;
      o.out_dir = (fs::temp_directory_path() / ("isc3_test_rl_refuses_" + scheme_name(scheme))).string();
      try {
        HrMadrlTrainer(cfg, o).run();
        ADD_FAILURE() << scheme_name(scheme) << " trained with " << option.key;
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(option.key), std::string::npos) << e.what();
      }
      fs::remove_all(o.out_dir);
    }
  }
}

// An update network of four inputs reads ê_skip = ‖x̂_b − rx_skip‖ / δ_u from the TxView: its file
// says so, it acts as the D3QN on those four features, and without the Tx's copy it is a clear error.
TEST(PolicyFiles, TheMirrorFeatureRoundTripsAndNeedsTheCopy) {
  const fs::path dir = fs::temp_directory_path() / "isc3_test_rl_policy_mirror";
  fs::create_directories(dir);
  Rng rng(4);
  D3qnOptions opt;
  opt.obs_dim = update_feature_dim(UpdateFeatures::Mirror);
  D3qn q(opt, rng);
  const std::string up = (dir / "u.isc3nn").string();
  save_policy(up, PolicyKind::D3qnUpdate, q.online(), ObsScale{});
  const auto u = load_update_policy(up, Config{});
  EXPECT_TRUE(u->needs_rx_mirror());
  Rng obs(6);
  int differs = 0;
  for (int i = 0; i < 200; ++i) {
    const UpdateObs o(obs.uniform(-2, 0), double(obs.below(200)), obs.uniform(5, 50000));
    TxView tx;
    tx.has_rx_mirror = true;
    tx.x_hat_b_mm = Eigen::Vector3d(obs.uniform(-50, 50), obs.uniform(-50, 50), 0);
    const UpdateObsF f = normalise_update_obs(o, tx, ObsScale{}, UpdateFeatures::Mirror);
    ASSERT_EQ(f.size(), 4);
    EXPECT_NEAR(f[3], std::min(tx.x_hat_b_mm.norm() / 20.0, 10.0), 1e-5);
    EXPECT_EQ(u->act(o, tx), q.greedy(f));
    tx.rx_skip_mm = tx.x_hat_b_mm;  // nothing to lose by skipping
    differs += u->act(o, tx) != q.greedy(f);
  }
  EXPECT_GT(differs, 0) << "the fourth input changes some decisions of a random network";
  EXPECT_THROW(u->act(UpdateObs::Zero(), TxView{}), Error);
  // A paper-size policy file needs no copy; a buffer of four features refuses a three-feature transition.
  D3qn paper({}, rng);
  save_policy(up, PolicyKind::D3qnUpdate, paper.online(), ObsScale{});
  EXPECT_FALSE(load_update_policy(up, Config{})->needs_rx_mirror());
  ReplayBuffer rb(10, 4);
  EXPECT_EQ(rb.cols(), 2 * (4 + kGainObsDim) + 5);
  EXPECT_THROW(rb.add(Transition{}), Error);
  fs::remove_all(dir);
}

// With [control] gain_schedule the TD3 prior is the schedule's action for each state's σ² (the 5th,
// normalised feature); without one it is control.fixed_gain's action for every state.
TEST(Td3Options, ThePriorFollowsTheGainSchedule) {
  Config cfg;
  cfg.control.gain_schedule_psnr_db = {10, 30, 50};
  cfg.control.gain_schedule = {3, 9, 24};
  cfg.agents.td3_gain_prior = 0.1;
  const Td3Options o = td3_options(cfg);
  ASSERT_TRUE(bool(o.prior_of_state));
  EXPECT_DOUBLE_EQ(o.prior_weight, 0.1);
  const double range = panda_range_sq_mm2(cfg.spaces);
  for (const auto& [psnr, gain] : {std::pair{10.0, 3.0}, std::pair{20.0, 6.0}, std::pair{40.0, 16.5}}) {
    Eigen::VectorXf s = Eigen::VectorXf::Zero(5);
    s[4] = float(normalise_sigma2(sigma2_from_psnr(psnr, range)));
    EXPECT_NEAR(o.prior_of_state(s), 2.0 * gain / cfg.control.k_max - 1.0, 1e-5) << psnr << " dB";
  }
  const Td3Options plain = td3_options(Config{});
  EXPECT_FALSE(bool(plain.prior_of_state));
  EXPECT_DOUBLE_EQ(plain.prior_action, 0.0);  // K = 15 of k_max = 30
}
