// Making many learned envs through the C ABI: one by one with isc3_env_create (each call parses the config
// and reads every model file again) against one isc3_model_create and isc3_env_create_from_model for each
// env (the files read once, the weights shared). Learned: the MINE SFE, the streaming LSTM SFR and the
// D3QN update and TD3 gain policies of hr-madrl from assets/models.
//
// RSS is per process, so each way runs in a fresh process of its own (this program runs itself with
// --way), --repeat times, the two ways alternating; the table gives the medians side by side, with the
// ratios. Time: making the envs (the model included). Peak RSS: VmHWM of the process after the envs were
// made and each stepped --slots slots (so every env's state has been touched), and VmRSS above the process
// at its start (the library loaded, nothing made).
//   build/bin/bench_model_share [--envs 64] [--slots 20] [--repeat 3] [--models DIR] [--trajectories PATH]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "isc3/isc3.h"
#include "tests/support/bench_stats.hpp"

using isc3::test_support::median;
using isc3::test_support::status_kb;

namespace {

struct Options {
  int envs = 64;
  int slots = 20;
  int repeat = 3;
  std::string models = std::string(ISC3_SOURCE_DIR) + "/assets/models";
  std::string trajectories;  // empty: the config's (synthetic)
  std::string way;           // set in the child processes: "create" or "model"
};

// What one process measured.
struct Figures {
  double make_ms = 0, peak_mb = 0, above_start_mb = 0;
};

std::string learned_config(const Options& o) {
  auto file = [&](const char* name) { return "'" + o.models + "/" + name + "'"; };
  std::string c = "[env]\npsnr_mode = \"fixed\"\n";
  c += "sfe_model = " + file("sfe_mine.isc3nn") + "\n";
  c += "sfr_model = " + file("sfr_lstm.isc3nn") + "\n";
  c += "update_policy = \"model\"\nupdate_model = " + file("hr-madrl_update.isc3nn") + "\n";
  c += "gain_policy = \"model\"\ngain_model = " + file("hr-madrl_gain.isc3nn") + "\n";
  if (!o.trajectories.empty()) c += "trajectories = '" + o.trajectories + "'\n";
  return c;
}

bool ok(isc3_status st, const char* call) {
  if (st == ISC3_OK) return true;
  std::fprintf(stderr, "bench_model_share: %s failed (%d): %s\n", call, int(st), isc3_last_error());
  return false;
}

// One way, in this process: prints "make_ms peak_kb above_start_kb" on one line.
int run_way(const Options& o) {
  const long start_kb = status_kb("VmRSS:");
  const std::string toml = learned_config(o);
  isc3_env_def def = isc3_default_env_def();
  def.config_toml = toml.c_str();
  std::vector<isc3_env_id> envs(size_t(o.envs));
  const auto t0 = std::chrono::steady_clock::now();
  if (o.way == "create") {
    for (auto& e : envs)
      if (!ok(isc3_env_create(&def, &e), "isc3_env_create")) return 1;
  } else {
    isc3_model_id model;
    if (!ok(isc3_model_create(&def, &model), "isc3_model_create")) return 1;
    for (auto& e : envs)
      if (!ok(isc3_env_create_from_model(model, &e), "isc3_env_create_from_model")) return 1;
    if (!ok(isc3_model_destroy(model), "isc3_model_destroy")) return 1;  // the envs keep what they share
  }
  const double make_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  float uo[ISC3_UPDATE_OBS_DIM], go[ISC3_GAIN_OBS_DIM];
  isc3_step_info info{};
  info.struct_size = sizeof info;
  for (size_t i = 0; i < envs.size(); ++i) {
    if (!ok(isc3_env_reset(envs[i], i + 1, uo), "isc3_env_reset")) return 1;
    for (int s = 0; s < o.slots && !info.terminated && !info.truncated; ++s)
      if (!ok(isc3_env_step(envs[i], 1, 0.0f, &info, uo, go), "isc3_env_step")) return 1;
    info.terminated = info.truncated = 0;
  }
  std::printf("%.3f %ld %ld\n", make_ms, status_kb("VmHWM:"), status_kb("VmRSS:") - start_kb);
  for (const auto& e : envs) isc3_env_destroy(e);
  return 0;
}

// Runs this program with --way in a fresh process and reads its line.
bool measure(const std::string& self, const Options& o, const char* way, Figures& out) {
  int fd[2];
  if (pipe(fd) != 0) return false;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], STDOUT_FILENO);
    close(fd[0]);
    close(fd[1]);
    const std::string envs = std::to_string(o.envs), slots = std::to_string(o.slots);
    std::vector<const char*> argv = {self.c_str(), "--way", way, "--envs", envs.c_str(), "--slots", slots.c_str(),
                                     "--models", o.models.c_str()};
    if (!o.trajectories.empty()) argv.insert(argv.end(), {"--trajectories", o.trajectories.c_str()});
    argv.push_back(nullptr);
    execv(self.c_str(), const_cast<char* const*>(argv.data()));
    _exit(127);
  }
  close(fd[1]);
  std::string text;
  char buf[256];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, size_t(n));
  close(fd[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  long peak_kb = 0, above_kb = 0;
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0 ||
      std::sscanf(text.c_str(), "%lf %ld %ld", &out.make_ms, &peak_kb, &above_kb) != 3) {
    std::fprintf(stderr, "bench_model_share: the %s process failed (status %d), output: '%s'\n", way, st,
                 text.c_str());
    return false;
  }
  out.peak_mb = peak_kb / 1024.0;
  out.above_start_mb = above_kb / 1024.0;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "bench_model_share: %s needs a value\n", k.c_str());
      return 2;
    }
    const char* v = argv[++i];
    if (k == "--envs") o.envs = std::atoi(v);
    else if (k == "--slots") o.slots = std::atoi(v);
    else if (k == "--repeat") o.repeat = std::atoi(v);
    else if (k == "--models") o.models = v;
    else if (k == "--trajectories") o.trajectories = v;
    else if (k == "--way") o.way = v;
    else {
      std::fprintf(stderr, "bench_model_share: unknown option %s (--envs, --slots, --repeat, --models, --trajectories)\n",
                   k.c_str());
      return 2;
    }
  }
  if (o.envs < 1 || o.envs > 4096 || o.slots < 0 || o.repeat < 1 || o.repeat > 99) {
    std::fprintf(stderr, "bench_model_share: --envs in [1, 4096], --slots >= 0, --repeat in [1, 99]\n");
    return 2;
  }
  if (o.way == "create" || o.way == "model") return run_way(o);
  if (!o.way.empty()) {
    std::fprintf(stderr, "bench_model_share: --way is create or model, not %s\n", o.way.c_str());
    return 2;
  }

  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  if (len <= 0) {
    std::perror("bench_model_share: readlink /proc/self/exe");
    return 1;
  }
  self[len] = '\0';
  const char* ways[2] = {"create", "model"};
  std::vector<double> ms[2], peak[2], above[2];
  for (int r = 0; r < o.repeat; ++r)
    for (int w = 0; w < 2; ++w) {
      Figures f;
      if (!measure(self, o, ways[w], f)) return 1;
      ms[w].push_back(f.make_ms);
      peak[w].push_back(f.peak_mb);
      above[w].push_back(f.above_start_mb);
    }

  std::printf("%d learned envs (MINE SFE, streaming LSTM SFR, hr-madrl's D3QN update and TD3 gain policies, %s),\n"
              "trajectories %s, each env stepped %d slots; each way in a fresh process, median of %d runs\n\n",
              o.envs, o.models.c_str(), o.trajectories.empty() ? "synthetic" : o.trajectories.c_str(), o.slots,
              o.repeat);
  const std::string create = std::to_string(o.envs) + " x isc3_env_create";
  const std::string model = "isc3_model_create + " + std::to_string(o.envs) + " x isc3_env_create_from_model";
  std::printf("%-30s %24s %52s   %s\n", "", create.c_str(), model.c_str(), "ratio");
  const double t0 = median(ms[0]), t1 = median(ms[1]), p0 = median(peak[0]), p1 = median(peak[1]);
  const double a0 = median(above[0]), a1 = median(above[1]);
  std::printf("%-30s %24.1f %52.1f   %.1fx faster\n", "time to make the envs (ms)", t0, t1, t0 / t1);
  std::printf("%-30s %24.1f %52.1f   %.1fx less\n", "peak RSS (MB)", p0, p1, p0 / p1);
  std::printf("%-30s %24.1f %52.1f   %.1fx less\n", "RSS above the start (MB)", a0, a1, a0 / a1);
  std::printf("\ntarget: >= 5x faster (%s), >= 3x less peak RSS (%s)\n", t0 / t1 >= 5 ? "met" : "NOT met",
              p0 / p1 >= 3 ? "met" : "NOT met");
  return 0;
}
