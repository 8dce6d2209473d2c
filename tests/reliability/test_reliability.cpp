// Faults (docs/reliability.md): kill -9 during training and during `isc3 data generate`, then resume;
// a full disk (RLIMIT_FSIZE) and an unwritable output; a NaN forced into the physics; a model file
// whose tensor shape overflows 64 bits (found while writing the fuzz targets).
//
// Every fault runs in a child process (fork, or fork + exec of the CLI) so the test process itself
// survives it; the checks are on what the child leaves on disk and on what a rerun makes of it.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "agents/hr_madrl_trainer.hpp"
#include "agents/semantic_models.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/config.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/trajectory.hpp"
#include "envs/plant.hpp"
#include "envs/teleop_env.hpp"
#include "tests/support/rl_fixtures.hpp"
#include "tests/support/small_si.hpp"

using namespace isc3;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("isc3_reliability_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string bytes_of(const std::string& path) { return read_file(path); }

// Files under dir whose name holds ".tmp." (what write_file_atomic leaves when killed mid-write).
std::vector<std::string> temp_files(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// Runs body() in a forked child that exits 0 when body returns; returns the child's pid.
pid_t spawn(const std::function<void()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    try {
      body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
      _exit(3);
    }
    _exit(0);
  }
  return pid;
}

// Waits until ready() holds (polling), then sleeps `extra` and sends SIGKILL. Returns false when the
// child ended before it could be killed (then the test can't say anything about a kill).
bool kill_when(pid_t pid, const std::function<bool()>& ready, std::chrono::microseconds extra) {
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!ready()) {
    int st;
    if (waitpid(pid, &st, WNOHANG) == pid) return false;
    if (std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(200us);
  }
  std::this_thread::sleep_for(extra);
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL;
}

int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// Every model file or checkpoint in dir either verifies or is absent: none is half-written.
void expect_tensor_files_whole(const std::string& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string p = e.path().string();
    if (p.find(".tmp.") != std::string::npos) continue;
    if (e.path().extension() == ".isc3nn" || e.path().extension() == ".ckpt") {
      EXPECT_NO_THROW(nn::TensorFileReader r(p)) << p << " is damaged after the kill";
    }
  }
}

const std::string& si_dataset() {  // one small dataset shared by the SI tests of this process
  static const std::string dir = [] {
    const std::string d = temp_dir("si_data");
    test_support::generate_small_si_dataset(d);
    return d;
  }();
  return dir;
}

// Kill delays after the first checkpoint appears: right away, and a little later (mid-run).
const std::vector<std::chrono::microseconds> kKillDelays{0us, 3000us, 15000us};

struct KillRun {
  std::string checkpoint;  // the kill waits for this file
  std::string files_dir;   // every tensor file under it must be whole after the kill
};

// For each kill delay i: prepare(i) points the options at run i; train() runs in a child that is
// killed kKillDelays[i] after the run's first checkpoint appears; then train() reruns it here to the
// end and check(i, result) compares it with the uninterrupted run. At least one child must still have
// been running when killed, or the test did not test a kill.
template <class Prepare, class Train, class Check>
void expect_killed_runs_resume(const Prepare& prepare, const Train& train, const Check& check) {
  int killed = 0;
  for (size_t i = 0; i < kKillDelays.size(); ++i) {
    const KillRun run = prepare(i);
    const pid_t pid = spawn([&] { train(); });
    if (kill_when(pid, [&] { return fs::exists(run.checkpoint); }, kKillDelays[i])) ++killed;
    expect_tensor_files_whole(run.files_dir);
    const auto resumed = train();
    ASSERT_TRUE(resumed.finished) << "kill " << i;
    check(i, resumed);
  }
  EXPECT_GE(killed, 1) << "no run was still going when killed: the test did not test a kill";
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// kill -9 during training, then rerun: the resumed run ends byte-identical to an uninterrupted one.

TEST(KillDuringTraining, SfrResumesToTheSameModel) {
  const Config cfg = test_support::small_si_config();
  const std::string dir = temp_dir("kill_sfr");
  SfrTrainOptions o;
  o.data_dir = si_dataset();
  o.steps = 150;
  o.checkpoint_every = 5;
  o.log_every = 5;
  o.evaluate = false;
  o.model_path = dir + "/whole.isc3nn";
  ASSERT_TRUE(train_sfr(cfg, o).finished);
  const std::string whole = bytes_of(o.model_path), whole_loss = bytes_of(dir + "/whole.loss.csv");

  expect_killed_runs_resume(
      [&](size_t i) {
        o.model_path = dir + "/run" + std::to_string(i) + ".isc3nn";
        return KillRun{checkpoint_path(o.model_path), dir};
      },
      [&] { return train_sfr(cfg, o); },
      [&](size_t i, const SfrTrainResult& resumed) {
        EXPECT_EQ(bytes_of(o.model_path), whole) << "kill " << i << " (resumed from step " << resumed.resumed_from << ")";
        EXPECT_EQ(bytes_of(dir + "/run" + std::to_string(i) + ".loss.csv"), whole_loss) << "kill " << i;
        EXPECT_FALSE(fs::exists(checkpoint_path(o.model_path))) << "the finished run removes its checkpoint";
      });
  fs::remove_all(dir);
}

TEST(KillDuringTraining, SfeResumesToTheSameModel) {
  const Config cfg = test_support::small_si_config();
  const std::string dir = temp_dir("kill_sfe");
  SfeTrainOptions o;
  o.data_dir = si_dataset();
  o.steps = 60;
  o.checkpoint_every = 4;
  o.quiet = true;
  o.model_path = dir + "/whole.isc3nn";
  ASSERT_TRUE(train_sfe(cfg, o).finished);
  const std::string whole = bytes_of(o.model_path);

  expect_killed_runs_resume(
      [&](size_t i) {
        o.model_path = dir + "/run" + std::to_string(i) + ".isc3nn";
        return KillRun{checkpoint_path(o.model_path), dir};
      },
      [&] { return train_sfe(cfg, o); },
      [&](size_t i, const SfeTrainResult& resumed) {
        EXPECT_EQ(bytes_of(o.model_path), whole) << "kill " << i << " (resumed from step " << resumed.resumed_from << ")";
      });
  fs::remove_all(dir);
}

// The RL trainer (HR-MADRL: D3QN update agent + TD3 gain agent). tests/rl checks a clean stop between
// checkpoints; here the process is killed wherever it is, including inside a checkpoint write.
TEST(KillDuringTraining, RlTrainerResumesToTheSamePolicies) {
  Config cfg = test_support::small_rl_config();
  cfg.agents.episodes = 8;
  const std::string dir = temp_dir("kill_rl");
  TrainerOptions o;
  o.scheme = Scheme::HrMadrl;
  o.checkpoint_every = 1;
  o.progress = false;
  o.out_dir = dir + "/straight";
  const TrainResult straight = HrMadrlTrainer(cfg, o).run();
  ASSERT_TRUE(straight.finished);

  expect_killed_runs_resume(
      [&](size_t i) {
        o.out_dir = dir + "/run" + std::to_string(i);
        fs::create_directories(o.out_dir);
        return KillRun{o.out_dir + "/checkpoint.isc3nn", o.out_dir};
      },
      [&] { return HrMadrlTrainer(cfg, o).run(); },
      [&](size_t i, const TrainResult& resumed) {
        ASSERT_EQ(resumed.curve.size(), straight.curve.size());
        for (size_t e = 0; e < straight.curve.size(); ++e) {
          EXPECT_EQ(resumed.curve[e].return_r, straight.curve[e].return_r) << "kill " << i << " episode " << e;
          EXPECT_EQ(resumed.curve[e].loss_gain, straight.curve[e].loss_gain) << "kill " << i << " episode " << e;
        }
        for (const std::string& f : {straight.update_policy_path, straight.gain_policy_path}) {
          const std::string name = fs::path(f).filename().string();
          EXPECT_EQ(bytes_of(o.out_dir + "/" + name), bytes_of(f)) << "kill " << i << " " << name;
        }
        // The replay log too: a tail appended after the last checkpoint before the kill is cut.
        EXPECT_TRUE(bytes_of(o.out_dir + "/replay.log") == bytes_of(dir + "/straight/replay.log")) << "kill " << i;
      });
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------
// kill -9 during `isc3 data generate` (the CLI itself), then rerun.

TEST(KillDuringDataGenerate, LeavesNoManifestNoHalfFileAndTheRerunMatches) {
  const std::string dir = temp_dir("kill_data");
  const std::string isc3 = std::string(ISC3_BIN_DIR) + "/isc3";
  const auto generate = [&](const std::string& out) {
    return spawn([&, out] {
      const int devnull = ::open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      dup2(devnull, 2);
      execl(isc3.c_str(), isc3.c_str(), "data", "generate", "--out", out.c_str(), "--samples", "120000", "--seed", "5",
            "--kind", "shapes", static_cast<char*>(nullptr));
      _exit(127);
    });
  };
  ASSERT_EQ(wait_exit(generate(dir + "/straight")), 0);
  const DatasetManifest straight = read_dataset_manifest(dir + "/straight");

  const std::string out = dir + "/killed";
  const auto train_files = [&] {
    int n = 0;
    if (fs::exists(out + "/train"))
      for (const auto& e : fs::directory_iterator(out + "/train")) n += e.path().extension() == ".csv";
    return n;
  };
  const bool killed = kill_when(generate(out), [&] { return train_files() >= 2; }, 0us);
  ASSERT_TRUE(killed) << "the generation finished before the kill";
  // The dataset is recognisably incomplete, and every CSV that exists is complete.
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  EXPECT_THROW(read_dataset_manifest(out), Error);
  std::map<std::string, int64_t> want;  // file name -> samples, from the uninterrupted run
  for (const auto& f : straight.train) want[fs::path(f.file).filename().string()] = f.samples;
  int complete = 0;
  for (const auto& e : fs::directory_iterator(out + "/train")) {
    if (e.path().extension() != ".csv") continue;
    const Trajectory t = read_trajectory_csv(e.path().string());  // throws on a half-written file
    ASSERT_TRUE(want.count(e.path().filename().string())) << e.path();
    EXPECT_EQ(int64_t(t.size()), want[e.path().filename().string()]) << e.path();
    ++complete;
  }
  EXPECT_GE(complete, 2);
  // A rerun into the same directory gives the dataset an uninterrupted run gives (file hashes).
  ASSERT_EQ(wait_exit(generate(out)), 0);
  const DatasetManifest rerun = read_dataset_manifest(out);
  ASSERT_EQ(rerun.train.size(), straight.train.size());
  ASSERT_EQ(rerun.test.size(), straight.test.size());
  for (size_t i = 0; i < straight.train.size(); ++i) EXPECT_EQ(rerun.train[i].fnv1a64, straight.train[i].fnv1a64) << i;
  for (size_t i = 0; i < straight.test.size(); ++i) EXPECT_EQ(rerun.test[i].fnv1a64, straight.test[i].fnv1a64) << i;
  EXPECT_TRUE(temp_files(out).empty()) << "the rerun removes the temporaries the kill left";
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------
// Full disk and unwritable output. Root ignores file modes, so a full disk is a file size limit
// (RLIMIT_FSIZE, SIGXFSZ ignored: write() then fails with EFBIG) set in a child process.

namespace {
// Runs body in a child whose files may not grow past limit_bytes; returns the child's exit code.
int with_file_size_limit(rlim_t limit_bytes, const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    rlimit lim{limit_bytes, limit_bytes};
    if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(100);
    _exit(body());
  }
  return wait_exit(pid);
}
}  // namespace

TEST(FullDisk, AtomicWriteFailsClearlyAndKeepsTheEarlierFile) {
  const std::string dir = temp_dir("full_write");
  const std::string target = dir + "/model.isc3nn";
  write_file_atomic(target, "earlier content");
  const std::string msg_file = dir + "/message.txt";
  const int code = with_file_size_limit(4096, [&] {
    try {
      write_file_atomic(target, std::string(1 << 20, 'x'));
      return 0;
    } catch (const Error& e) {
      write_file_atomic(msg_file, e.what());  // small: fits under the limit
      return 1;
    }
  });
  ASSERT_EQ(code, 1) << "the write beyond the limit did not fail";
  const std::string msg = bytes_of(msg_file);
  EXPECT_NE(msg.find(target), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_EQ(bytes_of(target), "earlier content");
  EXPECT_TRUE(temp_files(dir).empty()) << "the failed write left its temporary file";
  fs::remove_all(dir);
}

TEST(FullDisk, ModelFileWriteKeepsTheEarlierModel) {
  const std::string dir = temp_dir("full_model");
  const std::string target = dir + "/policy.isc3nn";
  std::vector<float> small(16, 1.f), big(64 * 1024, 2.f);
  nn::TensorFileWriter a("earlier");
  a.add("w", small.data(), 4, 4);
  a.write(target);
  const std::string earlier = bytes_of(target);
  const int code = with_file_size_limit(8192, [&] {
    nn::TensorFileWriter b("new");
    b.add("w", big.data(), 256, 256);
    try {
      b.write(target);
      return 0;
    } catch (const Error&) {
      return 1;
    }
  });
  EXPECT_EQ(code, 1);
  EXPECT_EQ(bytes_of(target), earlier);
  EXPECT_EQ(nn::TensorFileReader(target).description(), "earlier");
  fs::remove_all(dir);
}

TEST(FullDisk, DataGenerateStopsWithAnErrorAndLeavesTheEarlierFilesWhole) {
  const std::string dir = temp_dir("full_data");
  const std::string out = dir + "/ds";
  const std::string isc3 = std::string(ISC3_BIN_DIR) + "/isc3";
  const std::string err_path = dir + "/stderr.txt";
  const auto generate = [&](const char* seed) {
    const int fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execl(isc3.c_str(), isc3.c_str(), "data", "generate", "--out", out.c_str(), "--samples", "20000", "--seed", seed,
          "--kind", "shapes", static_cast<char*>(nullptr));
    return 127;
  };
  // An earlier dataset in place (no limit), then a new one over it on a "full disk": each CSV of
  // 7200 samples is ~260 kB, more than the 100 kB a file may grow to.
  ASSERT_EQ(with_file_size_limit(RLIM_INFINITY, [&] { return generate("5"); }), 0);
  std::map<std::string, std::string> earlier;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.path().extension() == ".csv") earlier[e.path().string()] = bytes_of(e.path().string());
  ASSERT_GE(earlier.size(), 3u);

  const int code = with_file_size_limit(100 * 1024, [&] { return generate("6"); });
  EXPECT_EQ(code, 1) << "expected the CLI's failure exit code";
  const std::string err = bytes_of(err_path);
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  EXPECT_NE(err.find("traj_0000.csv"), std::string::npos) << "the message names the file: " << err;
  EXPECT_LE(std::count(err.begin(), err.end(), '\n'), 2) << "a short error, not a dump: " << err;
  // Not mistaken for a dataset; the earlier files byte for byte; no temporaries.
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  EXPECT_THROW(read_dataset_manifest(out), Error);
  for (const auto& [path, bytes] : earlier) EXPECT_EQ(bytes_of(path), bytes) << path;
  EXPECT_TRUE(temp_files(out).empty());
  fs::remove_all(dir);
}

TEST(UnwritableOutput, ClearErrorsNamingThePath) {
  const std::string dir = temp_dir("unwritable");
  write_file_atomic(dir + "/a_file", "x");
  // A directory that cannot exist (its parent is a regular file).
  try {
    write_file_atomic(dir + "/a_file/model.isc3nn", "data");
    FAIL() << "wrote below a regular file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/a_file/model.isc3nn"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Not a directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_dirs(dir + "/a_file/sub"), Error);
  // The CLI: exit code 1 and one line naming the path; the file in the way is untouched.
  const std::string isc3 = std::string(ISC3_BIN_DIR) + "/isc3";
  const std::string cmd = isc3 + " data generate --out " + dir + "/a_file/ds --samples 2000 >/dev/null 2>" + dir + "/err.txt";
  const int st = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(st), 1);
  const std::string err = bytes_of(dir + "/err.txt");
  EXPECT_NE(err.find(dir + "/a_file"), std::string::npos) << err;
  EXPECT_EQ(bytes_of(dir + "/a_file"), "x");
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------
// A NaN forced into the physics. The drive refuses non-finite inputs (a NaN command or force is an
// Error at the door), so the fault is made inside: the real ODE Panda gets a finite but absurd
// external force (1e30 N) on its hand for one slot, and its state leaves the finite, bounded range.

namespace {
class NanForcePlant final : public Plant {
 public:
  NanForcePlant(const Config& cfg, long nan_at_slot) : inner_(make_panda_plant(cfg)), nan_at_(nan_at_slot) {}
  void reset(const Eigen::Vector3d& hand_mm) override {
    slot_ = 0;
    inner_->reset(hand_mm);
  }
  Eigen::Vector3d hand_mm() const override { return inner_->hand_mm(); }
  void step_slot(const Eigen::Vector3d& v, const Eigen::Vector3d& f) override {
    const bool inject = slot_++ == nan_at_ && armed_;
    if (inject) armed_ = false;  // one fault, in the first episode only
    inner_->step_slot(v, inject ? Eigen::Vector3d(1e30, -1e30, 1e30) : f);
  }
  bool healthy() const override { return inner_->healthy(); }
  Eigen::VectorXd joint_positions() const override { return inner_->joint_positions(); }

 private:
  std::unique_ptr<Plant> inner_;
  long nan_at_, slot_ = 0;
  bool armed_ = true;
};

bool all_finite(const SlotInfo& s) {
  const double v[] = {s.e_mm, s.v, s.reward_update, s.reward_gain, s.gain_K, s.sigma2_mm2, s.dc};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return s.x_b.allFinite() && s.x_hat_b.allFinite() && s.x_tilde.allFinite() && s.x_bar.allFinite();
}
}  // namespace

TEST(NanInPhysics, IsDetectedReportedAndTheEnvResets) {
  Config cfg;
  cfg.episode.length_slots = 200;
  cfg.episode.warmup_slots = 10;
  {  // NaN at the door: refused with a message, not simulated.
    auto plant = make_panda_plant(cfg);
    plant->reset({0, 0, 200});
    EXPECT_THROW(plant->step_slot(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero()), Error);
    EXPECT_THROW(plant->step_slot(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, std::nan(""), 0)), Error);
    EXPECT_TRUE(plant->healthy());
  }
  const long nan_slot = 50;
  TeleopEnv env(cfg, nullptr, std::make_unique<NanForcePlant>(cfg, nan_slot));
  env.reset(7, 30.0);
  SlotInfo info;
  long slots = 0;
  do {
    info = env.step(1, 0.0);
    ++slots;
    ASSERT_TRUE(all_finite(info)) << "NaN handed to the caller at slot " << info.slot;
    ASSERT_TRUE(env.update_obs().allFinite());
    ASSERT_TRUE(env.gain_obs().allFinite());
  } while (!info.terminated && !info.truncated);
  EXPECT_TRUE(info.fault) << "the NaN was not detected";
  EXPECT_TRUE(info.truncated);
  EXPECT_EQ(info.slot, nan_slot) << "detected in the slot the NaN entered";
  EXPECT_TRUE(env.needs_reset());
  EXPECT_THROW(env.step(1, 0.0), Error) << "stepping a faulted episode is refused";
  EXPECT_FALSE(env.plant().healthy());

  // The next reset gives a healthy arm and a normal episode to its end.
  env.reset(8, 30.0);
  EXPECT_TRUE(env.plant().healthy());
  long n = 0;
  do {
    info = env.step(1, 0.0);
    ++n;
    ASSERT_TRUE(all_finite(info));
    EXPECT_FALSE(info.fault);
  } while (!info.terminated && !info.truncated);
  EXPECT_TRUE(info.terminated);
  EXPECT_EQ(n, env.episode_slots());
  EXPECT_LT(info.e_mm, 50.0) << "the arm follows again after the reset";
}

// ------------------------------------------------------------------------------------------------
// Regression from the fuzzing work (tests/fuzz/corpus/model_file/regression_shape_overflow.bin): a
// tensor of 1073807362 x 2147352580 float64 needs 2^64 + 64 bytes; the product wrapped to 64 and
// the reader accepted the record, claiming a tensor far larger than the file.
TEST(ModelFileRegression, ShapeWhoseByteCountWrapsIsRefused) {
  const std::string img = read_file(std::string(ISC3_SOURCE_DIR) + "/tests/fuzz/corpus/model_file/regression_shape_overflow.bin");
  ASSERT_GT(img.size(), 1u);
  try {
    nn::TensorFileReader r(img.substr(1), "overflow.isc3nn");  // the first byte is the fuzzer's flags
    FAIL() << "accepted a tensor larger than its file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'big'"), std::string::npos) << e.what();
  }
}

// Regression from fuzzing (tests/fuzz/corpus/trajectory_csv/regression_oom_long_span.csv): a time typed
// as 06016667 instead of 0.016667 made the resampling to 120 Hz allocate 7.2e8 samples (23 GB).
TEST(TrajectoryRegression, ATimeSpanOfYearsIsAnErrorNotAnAllocation) {
  const std::string path = std::string(ISC3_SOURCE_DIR) + "/tests/fuzz/corpus/trajectory_csv/regression_oom_long_span.csv";
  const Trajectory raw = read_trajectory_csv(path);  // the file itself is well-formed
  ASSERT_EQ(raw.size(), 3u);
  try {
    (void)read_trajectory_at_rate(path, 120.0);
    FAIL() << "resampled a 70-day span to 120 Hz";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spans"), std::string::npos) << e.what();
  }
  // A long but plausible recording still resamples.
  Trajectory hour;
  hour.push(0.0, {0, 0, 0});
  hour.push(3600.0, {1, 2, 3});
  EXPECT_EQ(resample(hour, 120.0).size(), size_t(3600 * 120 + 1));
}
