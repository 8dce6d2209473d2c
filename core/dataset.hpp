#pragma once
// Operator datasets: trajectories split BY TRAJECTORY into train/, val/ and test/ (no recording is
// shared between two splits), one CSV file per trajectory (core/trajectory.hpp), and manifest.json.
// train/ trains, val/ chooses (configurations, parameters, the shipped seed), test/ reports.
//
//   DIR/manifest.json         written last; its absence means the dataset is incomplete
//   DIR/train/traj_0000.csv   t,x,y,z (s, Touch mm) at [time] slot_hz
//   DIR/val/traj_0000.csv
//   DIR/test/traj_0000.csv
//
// Each file is written atomically (temp + rename); the old manifest is removed before the first
// file is written, so a kill at any moment leaves either a complete dataset or no manifest, never a
// half-written CSV. Layout and fields: docs/data.md.
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/synth_operator.hpp"
#include "core/trajectory.hpp"

namespace isc3 {

struct DatasetRequest {
  int64_t train_samples = 60000;
  int64_t val_samples = 36000;         // 0: no validation split
  int64_t test_samples = 72000;        // 0: no test split
  int64_t trajectory_samples = 7200;   // samples per trajectory file (the last ones share the rest evenly)
  uint64_t seed = 1;
  OperatorKind kind = OperatorKind::mixed;

  // Defaults from the config: [data] train/test/trajectory samples, [operator] kind, the master seed.
  static DatasetRequest from_config(const Config& cfg);
  // The paper's size: 700 000 train and 120 000 test samples (and 60 000 for validation).
  static DatasetRequest paper_size(const Config& cfg);
};

struct DatasetFile {
  std::string file;       // path relative to the dataset directory, e.g. "train/traj_0003.csv"
  int64_t samples = 0;
  double duration_s = 0;
  uint64_t stream_index = 0;  // Rng::stream(seed, "operator", stream_index) drew it
  uint64_t fnv1a64 = 0;       // hash of the file's bytes
};

struct DatasetSummary {
  std::string dir;
  std::string manifest_path;
  DatasetRequest request;
  std::vector<DatasetFile> train, val, test;
  TrajectoryStats train_stats, val_stats, test_stats;
  int64_t clamped_samples = 0;  // samples the Touch box limits moved (expected 0)
  double seconds = 0;           // wall time of the generation
};

// Generate the dataset into out_dir (created if needed; earlier traj_*.csv files there that are not
// part of the new dataset are removed). Shows a Progress line ("data generate").
DatasetSummary generate_dataset(const Config& cfg, const DatasetRequest& req, const std::string& out_dir);

// The files of a finished dataset, from its manifest (throws when the manifest is missing or bad).
struct DatasetManifest {
  std::string dir;
  uint64_t seed = 0;
  std::string kind;
  double rate_hz = 0;
  std::vector<DatasetFile> train, val, test;
  // The files of "train", "val" or "test".
  std::vector<DatasetFile>& split(const std::string& name) { return name == "train" ? train : name == "val" ? val : test; }
};
DatasetManifest read_dataset_manifest(const std::string& dir);
// Read every trajectory of one split ("train", "val" or "test"), in manifest order.
std::vector<Trajectory> load_dataset_split(const std::string& dir, const std::string& split);

// Expand files and directories (every *.csv below a directory, sorted) into a list of CSV paths.
std::vector<std::string> expand_csv_paths(const std::vector<std::string>& paths);

// TrajectoryStats as a JSON object (text), and as a fixed-width table row with its header.
std::string stats_json(const TrajectoryStats& st, int indent = 2);
std::string stats_table_header();
std::string stats_table_row(const std::string& name, const TrajectoryStats& st);

}  // namespace isc3
