// Memory of a vector env of learned envs: the shared models of the env builder against one builder
// per env (each env reading and holding its own copy of every model, as a per-env factory does).
// Each mode runs in its own process (RSS is per process), so the program runs itself for each:
//   build/bin/bench_vec_memory [--envs 8] [--slots 200]
// prints the peak and current RSS of each mode, the model files read, and the ratio.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "agents/env_builder.hpp"
#include "agents/schemes.hpp"
#include "core/nn/tensor_file.hpp"
#include "envs/vector_env.hpp"
#include "tests/support/bench_stats.hpp"

using namespace isc3;

using isc3::test_support::status_kb;

namespace {

Config learned_config() {
  const std::string m = default_models_dir();
  Config c;
  c.env.sfe_model = m + "/sfe_mine.isc3nn";
  c.env.sfr_model = m + "/sfr_lstm.isc3nn";
  c.env.update_policy = "model";
  c.env.update_model = m + "/hr-madrl_update.isc3nn";
  c.env.gain_policy = "model";
  c.env.gain_model = m + "/hr-madrl_gain.isc3nn";
  c.env.psnr_mode = "fixed";
  return c;
}

int run_mode(const std::string& mode, int n, int slots) {
  const long before_kb = status_kb("VmRSS:");
  const Config cfg = learned_config();
  std::vector<EnvBuilder> builders;
  if (mode == "shared") builders.push_back(EnvBuilder::from_config(cfg));
  else for (int i = 0; i < n; ++i) builders.push_back(EnvBuilder::from_config(cfg));
  VectorEnv v(n, 2, [&](int i) { return builders[mode == "shared" ? 0 : size_t(i)].make(); });
  v.reset(1, nullptr);
  std::vector<SlotInfo> info(static_cast<size_t>(n));
  for (int s = 0; s < slots; ++s) v.step(nullptr, nullptr, info.data(), nullptr, nullptr);
  std::printf("%-10s envs %d  files read %lld  RSS %6.1f MB (%.1f MB above the empty process)  peak %6.1f MB\n",
              mode.c_str(), n, (long long)nn::TensorFileReader::files_read(), status_kb("VmRSS:") / 1024.0,
              (status_kb("VmRSS:") - before_kb) / 1024.0, status_kb("VmHWM:") / 1024.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 8, slots = 200;
  std::string mode;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--envs") n = std::atoi(argv[i + 1]);
    else if (k == "--slots") slots = std::atoi(argv[i + 1]);
    else if (k == "--mode") mode = argv[i + 1];
  }
  if (n < 1 || n > 256 || slots < 0) {
    std::fprintf(stderr, "bench_vec_memory: --envs in [1, 256], --slots >= 0\n");
    return 2;
  }
  if (!mode.empty()) return run_mode(mode, n, slots);
  std::printf("vector env of %d learned envs (SFE, streaming SFR, D3QN T, TD3 F), %d slots\n", n, slots);
  for (const char* m : {"per-env", "shared"}) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string envs = std::to_string(n), sl = std::to_string(slots);
      execl("/proc/self/exe", argv[0], "--envs", envs.c_str(), "--slots", sl.c_str(), "--mode", m, (char*)nullptr);
      _exit(127);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) return 1;
  }
  return 0;
}
