// `isc3 data generate` and `isc3 data stats`: synthetic operator datasets and trajectory statistics.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capi/cli/commands.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/trajectory.hpp"

namespace isc3::cli {

int data_generate(const Global& g, const DataGenerateArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  if (a.kind) cfg.op.kind = *a.kind;
  DatasetRequest req = a.paper_size ? DatasetRequest::paper_size(cfg) : DatasetRequest::from_config(cfg);
  if (a.samples && a.paper_size) throw Error("data generate: give either --samples or --paper-size, not both");
  // The val and test shares: from --val-fraction / --test-fraction, else the config's ratios.
  const double all = static_cast<double>(req.train_samples + req.val_samples + req.test_samples);
  const double test_share = a.test_fraction >= 0 ? a.test_fraction : static_cast<double>(req.test_samples) / all;
  const double val_share = a.val_fraction >= 0 ? a.val_fraction : static_cast<double>(req.val_samples) / all;
  if (a.samples || a.test_fraction >= 0 || a.val_fraction >= 0) {
    const int64_t total = a.samples ? *a.samples : req.train_samples + req.val_samples + req.test_samples;
    req.test_samples = static_cast<int64_t>(std::llround(static_cast<double>(total) * test_share));
    req.val_samples = static_cast<int64_t>(std::llround(static_cast<double>(total) * val_share));
    req.train_samples = total - req.test_samples - req.val_samples;
    if (req.train_samples < 1)
      throw Error("data generate: --samples " + std::to_string(total) + " with val share " + std::to_string(val_share) +
                  " and test share " + std::to_string(test_share) + " leaves no training samples");
  }
  const DatasetSummary s = generate_dataset(cfg, req, a.out_dir);
  std::printf("wrote %s: %zu train files (%lld samples), %zu val files (%lld samples), %zu test files (%lld samples), "
              "kind %s, seed %llu, %.1f s\n",
              s.manifest_path.c_str(), s.train.size(), static_cast<long long>(req.train_samples), s.val.size(),
              static_cast<long long>(req.val_samples), s.test.size(), static_cast<long long>(req.test_samples),
              operator_kind_name(req.kind), static_cast<unsigned long long>(req.seed), s.seconds);
  std::printf("%s\n%s\n", stats_table_header().c_str(), stats_table_row("train", s.train_stats).c_str());
  if (!s.val.empty()) std::printf("%s\n", stats_table_row("val", s.val_stats).c_str());
  if (!s.test.empty()) std::printf("%s\n", stats_table_row("test", s.test_stats).c_str());
  if (s.clamped_samples > 0)
    std::fprintf(stderr, "isc3: note: %lld samples touched the Touch box limits\n", static_cast<long long>(s.clamped_samples));
  return 0;
}

int data_stats(const Global& g, const std::vector<std::string>& paths, bool json) {
  const Config cfg = g.load_config();
  const double lo = cfg.op.tremor_lo_hz, hi = cfg.op.tremor_hi_hz;
  const std::vector<std::string> files = expand_csv_paths(paths);
  std::vector<Trajectory> trajs;
  std::vector<TrajectoryStats> per_file;
  for (const auto& f : files) {
    trajs.push_back(read_trajectory_csv(f));  // a bad file stops here with file:line
    per_file.push_back(trajectory_stats(trajs.back(), lo, hi));
  }
  if (json) {
    std::string out = "{\n  \"files\": [\n";
    for (size_t i = 0; i < files.size(); ++i) {
      std::string body = stats_json(per_file[i], -1);
      std::string name = files[i];
      std::string escaped;
      for (char c : name) {
        if (c == '"' || c == '\\') escaped += '\\';
        escaped += c;
      }
      out += "    {\"file\": \"" + escaped + "\", \"stats\": " + body + "}" + (i + 1 < files.size() ? ",\n" : "\n");
    }
    out += "  ],\n  \"total\": " + stats_json(pooled_stats(trajs, lo, hi), -1) + "\n}\n";
    std::fputs(out.c_str(), stdout);
    return 0;
  }
  std::printf("%s\n", stats_table_header().c_str());
  for (size_t i = 0; i < files.size(); ++i) std::printf("%s\n", stats_table_row(files[i], per_file[i]).c_str());
  if (files.size() > 1) std::printf("%s\n", stats_table_row("total", pooled_stats(trajs, lo, hi)).c_str());
  std::printf("speeds: pen speed percentiles p5/p50/p95 and max (mm/s); trem_mm: RMS of the position in %.4g-%.4g Hz "
              "(all axes); trem_pk_hz: spectral peak in that band\n",
              lo, hi);
  return 0;
}

// `isc3 data resample IN OUT [--rate HZ]`: a recording at any rate onto the 120 Hz slot clock.
// (Declared here until the CLI wires it: add it to commands.hpp and main.cpp.)
int data_resample(const Global& g, const std::string& in_path, const std::string& out_path, double rate_hz);
int data_resample(const Global& g, const std::string& in_path, const std::string& out_path, double rate_hz) {
  const Config cfg = g.load_config();
  const double rate = rate_hz > 0 ? rate_hz : cfg.time.slot_hz;
  const Trajectory in = read_trajectory_csv(in_path);  // a bad file stops here; nothing is written
  const Trajectory out = resample(in, rate);
  write_trajectory_csv(out_path, out);
  const TrajectoryStats before = trajectory_stats(in, cfg.op.tremor_lo_hz, cfg.op.tremor_hi_hz);
  std::printf("wrote %s: %zu samples at %.6g Hz (from %zu samples at about %.6g Hz)\n", out_path.c_str(), out.size(),
              rate, in.size(), before.rate_hz);
  return 0;
}

}  // namespace isc3::cli
