#include "agents/semantic_models.hpp"

#include <cmath>
#include <cstdio>

#include "agents/resumable_run.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/signal.hpp"

namespace isc3 {

std::unique_ptr<FeatureExtractor> load_sfe(const std::string& path, const Config& cfg) {
  auto sfe = load_mine_extractor(path);
  // The scale is part of what the network learned: a config that says otherwise is a mistake to report.
  if (std::abs(sfe->velocity_scale_mm() - cfg.sfe.velocity_scale_mm) > 1e-9 * cfg.sfe.velocity_scale_mm)
    throw Error(path + ": SFE model was trained with sfe.velocity_scale_mm = " + std::to_string(sfe->velocity_scale_mm()) +
                ", the config says " + std::to_string(cfg.sfe.velocity_scale_mm));
  return sfe;
}

std::unique_ptr<Reconstructor> load_sfr(const std::string& path, const Config& cfg) {
  auto model = std::make_shared<const SfrModel>(SfrModel::load(path));
  if (std::abs(model->velocity_scale_mm() - cfg.sfr.velocity_scale_mm) > 1e-9 * cfg.sfr.velocity_scale_mm)
    throw Error(path + ": SFR model was trained with sfr.velocity_scale_mm = " + std::to_string(model->velocity_scale_mm()) +
                ", the config says " + std::to_string(cfg.sfr.velocity_scale_mm));
  if (std::abs(model->input_scale_mm() - cfg.sfr.input_scale_mm) > 1e-9 * cfg.sfr.input_scale_mm)
    throw Error(path + ": SFR model was trained with sfr.input_scale_mm = " + std::to_string(model->input_scale_mm()) +
                ", the config says " + std::to_string(cfg.sfr.input_scale_mm));
  if (model->history() != cfg.sfr.history)
    throw Error(path + ": SFR model reads T = " + std::to_string(model->history()) + " slots, the config says sfr.history = " +
                std::to_string(cfg.sfr.history));
  if (cfg.sfr.receiver == "streaming") return std::make_unique<SfrStreamingReconstructor>(model);
  if (cfg.sfr.receiver == "windowed") return std::make_unique<SfrWindowedReconstructor>(model);
  throw Error("sfr.receiver = \"" + cfg.sfr.receiver + "\": expected \"streaming\" or \"windowed\"");
}

std::vector<Eigen::Vector3d> sensed_panda_path(const Trajectory& traj, const Config& cfg, Rng& rng) {
  const TouchToPanda map(cfg.spaces);
  std::vector<Eigen::Vector3d> out;
  out.reserve(traj.size());
  for (const auto& p : traj.pos_mm) out.push_back(map.map(sense(to_vec(p), cfg.sensing.sigma_s_mm, rng)));
  return out;
}

std::vector<Eigen::Vector3d> velocities_mm(const std::vector<Eigen::Vector3d>& path) {
  std::vector<Eigen::Vector3d> v;
  if (path.size() < 2) return v;
  v.reserve(path.size() - 1);
  for (size_t i = 1; i < path.size(); ++i) v.push_back(path[i] - path[i - 1]);
  return v;
}

std::vector<std::vector<Eigen::Vector3d>> sensed_paths(const std::vector<Trajectory>& trajs, const Config& cfg,
                                                       uint64_t seed, const std::string& split) {
  std::vector<std::vector<Eigen::Vector3d>> out;
  for (size_t k = 0; k < trajs.size(); ++k) {
    Rng rng = Rng::stream(seed, "si-sensing-" + split, k);
    out.push_back(sensed_panda_path(trajs[k], cfg, rng));
  }
  return out;
}

std::vector<std::vector<Eigen::Vector3d>> load_sensed_paths(const std::string& data_dir, const std::string& split,
                                                            const Config& cfg, uint64_t seed) {
  return sensed_paths(load_dataset_split(data_dir, split), cfg, seed, split);
}

// ------------------------------------------------------------------------------------------------
std::string LossLog::csv() const {
  std::string s;
  for (size_t k = 0; k < columns.size(); ++k) s += (k ? "," : "") + columns[k];
  s += "\n";
  char buf[64];
  for (const auto& row : rows) {
    for (size_t k = 0; k < row.size(); ++k) {
      std::snprintf(buf, sizeof buf, k == 0 ? "%.0f" : "%.7g", row[k]);
      if (k) s += ',';
      s += buf;
    }
    s += "\n";
  }
  return s;
}

void LossLog::write_csv(const std::string& path) const { write_file_atomic(path, csv()); }

void LossLog::save_into(nn::TensorFileWriter& out) const {
  const int cols = int(columns.size());
  std::vector<double> flat;
  flat.reserve(rows.size() * size_t(cols));
  for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  // Column-major (cols x rows): one row of the log per column of the tensor.
  if (!rows.empty()) out.add("log.rows", flat.data(), cols, int(rows.size()));
  put_values(out, "log.count", {double(rows.size())});
}

void LossLog::load_from(const nn::TensorFileReader& in) {
  const int cols = int(columns.size());
  const int n = int(get_values(in, "log.count", 1)[0]);
  rows.assign(size_t(n), std::vector<double>(size_t(cols)));
  if (n == 0) return;
  std::vector<double> flat(size_t(n) * size_t(cols));
  in.read("log.rows", cols, n, flat.data());
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < cols; ++c) rows[size_t(r)][size_t(c)] = flat[size_t(r) * size_t(cols) + size_t(c)];
}

std::string loss_csv_path(const std::string& model_path) {
  const std::string ext = ".isc3nn";
  std::string base = model_path;
  if (base.size() > ext.size() && base.compare(base.size() - ext.size(), ext.size(), ext) == 0)
    base.resize(base.size() - ext.size());
  return base + ".loss.csv";
}

}  // namespace isc3
