#pragma once
// The learned semantic modules of docs/spec.md §5 behind the env's interfaces (envs/semantic.hpp), and what
// their trainers share: operator data in Panda space, training checkpoints. Docs: docs/si.md.
//
//   auto sfe = isc3::load_sfe("assets/models/sfe_mine.isc3nn", cfg);   // FeatureExtractor: m_i
//   auto sfr = isc3::load_sfr("assets/models/sfr_lstm.isc3nn", cfg);   // Reconstructor: y_1
//
// Model files are isc3 tensor files (core/nn/tensor_file.hpp); their description names the kind
// ("isc3 sfe mine ..." / "isc3 sfr lstm ..."), so a swapped or foreign file is refused with a message.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/config.hpp"
#include "core/rng.hpp"
#include "core/trajectory.hpp"
#include "envs/semantic.hpp"

namespace isc3 {

namespace nn {
class TensorFileWriter;
class TensorFileReader;
}  // namespace nn

// The MINE statistic network behind FeatureExtractor (agents/sfe_mine.hpp).
std::unique_ptr<FeatureExtractor> load_sfe(const std::string& path, const Config& cfg);
// The LSTM encoder-decoder behind Reconstructor. cfg.sfr.receiver picks the per-slot evaluation:
// "streaming" (stateful encoder, one step per slot, default) or "windowed" (re-encode the last T).
std::unique_ptr<Reconstructor> load_sfr(const std::string& path, const Config& cfg);

// ---- Data shared by the trainers, the tests and the benchmark ----

// A trajectory as the Tx sees it: sensed (x̂ = x + ε_s, σ_s from [sensing]) and mapped to Panda
// space (mm). Sensing noise from `rng`.
std::vector<Eigen::Vector3d> sensed_panda_path(const Trajectory& traj, const Config& cfg, Rng& rng);
// Velocities V̂_i = x̂_b,i − x̂_b,i−1 (mm per slot), one fewer than positions.
std::vector<Eigen::Vector3d> velocities_mm(const std::vector<Eigen::Vector3d>& path_mm);

// Every trajectory of a dataset split as sensed Panda paths. Each trajectory's sensing noise is drawn
// from Rng::stream(seed, "si-sensing-<split>", index): same data, same seed, same paths.
std::vector<std::vector<Eigen::Vector3d>> load_sensed_paths(const std::string& data_dir, const std::string& split,
                                                            const Config& cfg, uint64_t seed);
std::vector<std::vector<Eigen::Vector3d>> sensed_paths(const std::vector<Trajectory>& trajs, const Config& cfg,
                                                       uint64_t seed, const std::string& split);

// ---- Training bookkeeping shared by `isc3 train sfe` and `isc3 train sfr` ----

// One row of a loss curve: step and named values (the CSV header comes from the names).
struct LossLog {
  std::vector<std::string> columns;      // "step" first
  std::vector<std::vector<double>> rows;
  std::string csv() const;
  void write_csv(const std::string& path) const;  // atomic
  void save_into(nn::TensorFileWriter& out) const;
  void load_from(const nn::TensorFileReader& in);
};

// The path that holds the checkpoint of a training run writing `model_path`.
inline std::string checkpoint_path(const std::string& model_path) { return model_path + ".ckpt"; }
// "<model path without .isc3nn>.loss.csv"
std::string loss_csv_path(const std::string& model_path);

}  // namespace isc3
