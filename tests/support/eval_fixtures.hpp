#pragma once
// Fixtures shared by the evaluation tests (test_evaluation, test_energy_view, test_sweep): a fresh
// temporary directory per test and process, and synthetic operator trajectories written as CSV files.
#include <unistd.h>

#include <cstdint>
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

}  // namespace isc3::test_support
