#pragma once
// Fixtures shared by the evaluation tests (test_evaluation, test_energy_view, test_sweep): a fresh
// temporary directory per test and process, synthetic operator trajectories written as CSV files, and
// the isc3 binary with the mpirun launcher for the MPI sweep tests.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/fsutil.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"

namespace isc3::test_support {

// <tmp>/<prefix>_<name>_<pid>, emptied and created.
inline std::string fresh_temp_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / (prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

// n mixed-kind trajectories of `samples` samples (seed 3, indices 0..n-1) as dir/traj_<i>.csv.
inline std::vector<std::string> write_trajectories(const std::string& dir, int n, long samples) {
  Config cfg;
  make_dirs(dir);
  std::vector<std::string> paths;
  for (int i = 0; i < n; ++i) {
    const std::string p = dir + "/traj_" + std::to_string(i) + ".csv";
    write_trajectory_csv(p, synthesize_trajectory(cfg, OperatorKind::mixed, samples, 3, uint64_t(i)).recorded);
    paths.push_back(p);
  }
  return paths;
}

// The built isc3 binary and the launcher prefix of two MPI ranks; `skip` says why the MPI tests cannot
// run here (no binary, no mpirun), empty when they can.
struct MpiSweep {
  std::string bin, two_ranks, skip;
};
inline MpiSweep mpi_sweep(const std::string& bin_dir) {
  MpiSweep m{bin_dir + "/isc3", "mpirun --allow-run-as-root --oversubscribe -np 2 ", ""};
  if (!std::filesystem::exists(m.bin)) m.skip = m.bin + " not built (build the isc3_cli target)";
  else if (std::system("command -v mpirun >/dev/null 2>&1") != 0) m.skip = "mpirun not installed";
  return m;
}

}  // namespace isc3::test_support
