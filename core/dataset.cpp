#include "core/dataset.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/progress.hpp"
#include "core/rng.hpp"

namespace isc3 {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Validation and test trajectories draw from stream indices far above any train index (and apart
// from each other), so resizing one split never changes another.
constexpr uint64_t kTestStreamBase = uint64_t{1} << 32;
constexpr uint64_t kValStreamBase = uint64_t{2} << 32;
constexpr int kManifestVersion = 2;
constexpr const char* kSplits[] = {"train", "val", "test"};

// n files sharing `total` samples as evenly as possible, none above `per_file`.
std::vector<int64_t> split_lengths(int64_t total, int64_t per_file) {
  std::vector<int64_t> out;
  if (total <= 0) return out;
  const int64_t files = (total + per_file - 1) / per_file;
  for (int64_t i = 0; i < files; ++i) out.push_back(total / files + (i < total % files ? 1 : 0));
  return out;
}

std::string traj_name(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "traj_%04zu.csv", i);
  return buf;
}

std::string hex64(uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

json stats_to_json(const TrajectoryStats& st) {
  json j;
  j["samples"] = st.samples;
  j["duration_s"] = st.duration_s;
  j["rate_hz"] = st.rate_hz;
  j["path_length_mm"] = st.path_length_mm;
  json pct = json::object();
  static constexpr const char* kNames[] = {"p5", "p25", "p50", "p75", "p95"};  // kSpeedPercentiles
  static_assert(std::size(kNames) == kSpeedPercentiles.size());
  for (size_t i = 0; i < kSpeedPercentiles.size(); ++i) pct[kNames[i]] = st.speed_pct_mm_s[i];
  pct["max"] = st.speed_max_mm_s;
  j["speed_mm_s"] = pct;
  j["tremor_band_hz"] = {st.tremor_lo_hz, st.tremor_hi_hz};
  j["tremor_band_power_mm2"] = st.tremor_band_power_mm2;
  j["tremor_band_rms_mm"] = st.tremor_band_rms_mm;
  j["tremor_peak_hz"] = st.tremor_peak_hz;
  j["bbox_lo_mm"] = st.bbox_lo_mm;
  j["bbox_hi_mm"] = st.bbox_hi_mm;
  return j;
}

json files_to_json(const std::vector<DatasetFile>& files) {
  json arr = json::array();
  for (const auto& f : files)
    arr.push_back({{"file", f.file},
                   {"samples", f.samples},
                   {"duration_s", f.duration_s},
                   {"stream_index", f.stream_index},
                   {"fnv1a64", hex64(f.fnv1a64)}});
  return arr;
}

// Leftovers of an interrupted run: temporaries of atomic writes.
void remove_temporaries(const std::string& dir) {
  if (!fs::exists(dir)) return;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string().find(".tmp.") != std::string::npos) fs::remove(e.path());
}

}  // namespace

DatasetRequest DatasetRequest::from_config(const Config& cfg) {
  DatasetRequest r;
  r.train_samples = cfg.data.train_samples;
  r.val_samples = cfg.data.val_samples;
  r.test_samples = cfg.data.test_samples;
  r.trajectory_samples = cfg.data.trajectory_samples;
  r.seed = cfg.seed;
  r.kind = parse_operator_kind(cfg.op.kind);
  return r;
}

DatasetRequest DatasetRequest::paper_size(const Config& cfg) {
  DatasetRequest r = from_config(cfg);
  r.train_samples = 700000;
  r.val_samples = 60000;
  r.test_samples = 120000;
  return r;
}

DatasetSummary generate_dataset(const Config& cfg, const DatasetRequest& req, const std::string& out_dir) {
  if (req.train_samples < 1) throw Error("dataset: train samples must be >= 1, got " + std::to_string(req.train_samples));
  if (req.val_samples < 0) throw Error("dataset: validation samples must be >= 0, got " + std::to_string(req.val_samples));
  if (req.test_samples < 0) throw Error("dataset: test samples must be >= 0, got " + std::to_string(req.test_samples));
  if (req.trajectory_samples < 2)
    throw Error("dataset: samples per trajectory must be >= 2, got " + std::to_string(req.trajectory_samples));
  const auto start = std::chrono::steady_clock::now();
  DatasetSummary sum;
  sum.dir = out_dir;
  sum.request = req;
  sum.manifest_path = (fs::path(out_dir) / "manifest.json").string();
  for (const char* split : kSplits) make_dirs((fs::path(out_dir) / split).string());
  // From here until the new manifest is in place the directory is not a dataset.
  std::error_code ec;
  fs::remove(sum.manifest_path, ec);
  if (ec) throw Error(sum.manifest_path + ": cannot remove the old manifest (" + ec.message() + ")");
  for (const char* split : kSplits) remove_temporaries((fs::path(out_dir) / split).string());

  Progress progress("data generate", req.train_samples + req.val_samples + req.test_samples, "samples");
  int64_t done = 0;
  std::vector<Trajectory> train_trajs, val_trajs, test_trajs;
  auto make_split = [&](const std::vector<int64_t>& lengths, const std::string& split, uint64_t stream_base,
                        std::vector<DatasetFile>& files, std::vector<Trajectory>& trajs) {
    std::set<std::string> keep;
    for (size_t i = 0; i < lengths.size(); ++i) {
      const uint64_t index = stream_base + i;
      SynthTrajectory st = synthesize_trajectory(cfg, req.kind, lengths[i], req.seed, index);
      const std::string text = format_trajectory_csv(st.recorded);
      const std::string rel = split + "/" + traj_name(i);
      write_file_atomic((fs::path(out_dir) / rel).string(), text);
      keep.insert(traj_name(i));
      files.push_back({rel, lengths[i], st.recorded.duration_s(), index, hash_name(text)});
      sum.clamped_samples += st.clamped_samples;
      trajs.push_back(std::move(st.recorded));
      done += lengths[i];
      progress.update(done, split);
    }
    // Files of an earlier, larger dataset in the same place would be mistaken for part of this one.
    for (const auto& e : fs::directory_iterator(fs::path(out_dir) / split)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && name.rfind("traj_", 0) == 0 && e.path().extension() == ".csv" && !keep.count(name))
        fs::remove(e.path());
    }
  };
  make_split(split_lengths(req.train_samples, req.trajectory_samples), "train", 0, sum.train, train_trajs);
  make_split(split_lengths(req.val_samples, req.trajectory_samples), "val", kValStreamBase, sum.val, val_trajs);
  make_split(split_lengths(req.test_samples, req.trajectory_samples), "test", kTestStreamBase, sum.test, test_trajs);
  const double lo = cfg.op.tremor_lo_hz, hi = cfg.op.tremor_hi_hz;
  sum.train_stats = pooled_stats(train_trajs, lo, hi);
  sum.val_stats = pooled_stats(val_trajs, lo, hi);
  sum.test_stats = pooled_stats(test_trajs, lo, hi);

  json m;
  m["format"] = "isc3-operator-dataset";
  m["version"] = kManifestVersion;
  m["generator"] = "isc3 synthetic operator";
  m["seed"] = req.seed;
  m["kind"] = operator_kind_name(req.kind);
  m["rate_hz"] = cfg.time.slot_hz;
  m["columns"] = {"t_s", "x_mm", "y_mm", "z_mm"};
  m["space"] = "touch";
  m["touch_lo_mm"] = cfg.spaces.touch_lo_mm;
  m["touch_hi_mm"] = cfg.spaces.touch_hi_mm;
  m["trajectory_samples"] = req.trajectory_samples;
  m["operator"] = {{"speed_lo_mm_s", cfg.op.speed_lo_mm_s}, {"speed_hi_mm_s", cfg.op.speed_hi_mm_s},
                   {"tremor_rms_mm", cfg.op.tremor_rms_mm}, {"tremor_lo_hz", cfg.op.tremor_lo_hz},
                   {"tremor_hi_hz", cfg.op.tremor_hi_hz},   {"drift_mm_s", cfg.op.drift_mm_s},
                   {"pause_prob", cfg.op.pause_prob}};
  m["split"] = "by trajectory";
  m["train"] = {{"samples", req.train_samples}, {"files", files_to_json(sum.train)}, {"stats", stats_to_json(sum.train_stats)}};
  m["val"] = {{"samples", req.val_samples}, {"files", files_to_json(sum.val)}, {"stats", stats_to_json(sum.val_stats)}};
  m["test"] = {{"samples", req.test_samples}, {"files", files_to_json(sum.test)}, {"stats", stats_to_json(sum.test_stats)}};
  m["clamped_samples"] = sum.clamped_samples;
  write_file_atomic(sum.manifest_path, m.dump(2) + "\n");
  progress.finish();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sum;
}

DatasetManifest read_dataset_manifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.json").string();
  if (!fs::exists(path))
    throw Error(path + ": no manifest (not a dataset, or its generation did not finish; run `isc3 data generate`)");
  json m;
  try {
    m = json::parse(read_file(path, size_t(1) << 28));
  } catch (const json::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  DatasetManifest out;
  out.dir = dir;
  try {
    if (m.at("format") != "isc3-operator-dataset") throw Error(path + ": format is not isc3-operator-dataset");
    if (m.at("version").get<int>() != kManifestVersion)
      throw Error(path + ": manifest version " + m.at("version").dump() + " (this build reads " +
                  std::to_string(kManifestVersion) + ")");
    out.seed = m.at("seed").get<uint64_t>();
    out.kind = m.at("kind").get<std::string>();
    out.rate_hz = m.at("rate_hz").get<double>();
    for (const char* split : kSplits) {
      auto& files = out.split(split);
      for (const auto& f : m.at(split).at("files")) {
        DatasetFile df;
        df.file = f.at("file").get<std::string>();
        df.samples = f.at("samples").get<int64_t>();
        df.duration_s = f.at("duration_s").get<double>();
        df.stream_index = f.at("stream_index").get<uint64_t>();
        df.fnv1a64 = std::stoull(f.at("fnv1a64").get<std::string>(), nullptr, 16);
        files.push_back(df);
      }
    }
  } catch (const json::exception& e) {
    throw Error(path + ": missing or wrong field (" + e.what() + ")");
  }
  return out;
}

std::vector<Trajectory> load_dataset_split(const std::string& dir, const std::string& split) {
  if (split != "train" && split != "val" && split != "test")
    throw Error("dataset split '" + split + "' unknown (expected train, val or test)");
  DatasetManifest m = read_dataset_manifest(dir);
  std::vector<Trajectory> out;
  for (const auto& f : m.split(split)) {
    const std::string path = (fs::path(dir) / f.file).string();
    out.push_back(read_trajectory_csv(path));
    if (static_cast<int64_t>(out.back().size()) != f.samples)
      throw Error(path + ": " + std::to_string(out.back().size()) + " samples, the manifest says " +
                  std::to_string(f.samples));
  }
  return out;
}

std::vector<std::string> expand_csv_paths(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().extension() == ".csv") found.push_back(e.path().string());
      if (found.empty()) throw Error(p + ": no .csv files in this directory");
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else if (fs::exists(p, ec)) {
      out.push_back(p);
    } else {
      throw Error(p + ": no such file or directory");
    }
  }
  return out;
}

std::string stats_json(const TrajectoryStats& st, int indent) { return stats_to_json(st).dump(indent); }

std::string stats_table_header() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-28s %9s %9s %7s %7s %7s %7s %8s %10s %7s  %s", "file", "samples", "dur_s", "v_p5",
                "v_p50", "v_p95", "v_max", "trem_mm", "trem_pk_hz", "rate", "bbox_mm [lo..hi] x y z");
  return buf;
}

std::string stats_table_row(const std::string& name, const TrajectoryStats& st) {
  std::string shown = name.size() > 28 ? "..." + name.substr(name.size() - 25) : name;
  char buf[384];
  std::snprintf(buf, sizeof buf,
                "%-28s %9lld %9.2f %7.1f %7.1f %7.1f %7.1f %8.4f %10.2f %7.1f  [%.1f..%.1f] [%.1f..%.1f] [%.1f..%.1f]",
                shown.c_str(), static_cast<long long>(st.samples), st.duration_s, st.speed_pct_mm_s[0],
                st.speed_pct_mm_s[2], st.speed_pct_mm_s[4], st.speed_max_mm_s, st.tremor_band_rms_mm, st.tremor_peak_hz,
                st.rate_hz, st.bbox_lo_mm[0], st.bbox_hi_mm[0], st.bbox_lo_mm[1], st.bbox_hi_mm[1], st.bbox_lo_mm[2],
                st.bbox_hi_mm[2]);
  return buf;
}

}  // namespace isc3
