#pragma once
// Small SI training set-ups shared by tests (test_si, test_reliability): a one-layer, 8-unit SFR with
// T = 12, a small MINE batch, and a dataset of 1200 + 600 samples that trains them in well under a second.
#include <string>

#include "core/config.hpp"
#include "core/dataset.hpp"

namespace isc3::test_support {

inline Config small_si_config() {
  Config cfg;
  cfg.sfr.history = 12;
  cfg.sfr.horizon = 4;
  cfg.sfr.layers = 1;
  cfg.sfr.hidden = 8;
  cfg.sfr.batch = 8;
  cfg.sfr.long_window_slots = 20;
  cfg.sfe.batch = 32;
  cfg.sfe.max_lag_slots = 20;
  return cfg;
}

// 1200 train + 600 test samples in 600-sample trajectories, seed 3, written to dir.
inline void generate_small_si_dataset(const std::string& dir) {
  DatasetRequest req;
  req.train_samples = 1200;
  req.test_samples = 600;
  req.trajectory_samples = 600;
  req.seed = 3;
  generate_dataset(small_si_config(), req, dir);
}

}  // namespace isc3::test_support
