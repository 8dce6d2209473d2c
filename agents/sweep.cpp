#include "agents/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <toml++/toml.h>

#include "agents/schemes.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {

namespace fs = std::filesystem;

std::vector<std::string> expand_scheme_names(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const auto& n : names) {
    if (n == "all") {
      for (const auto& a : all_scheme_names()) out.push_back(a);
    } else {
      out.push_back(n);
    }
  }
  return out;
}

SweepSpec read_sweep_file(const std::string& path) {
  if (!fs::is_regular_file(path)) throw Error(path + ": no such sweep file");
  toml::table t;
  try {
    t = toml::parse(read_file(path, size_t(1) << 20), path);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << path << ":" << e.source().begin.line << ": " << e.description();
    throw Error(o.str());
  }
  static const std::vector<std::string> known = {"config", "schemes", "psnr_db", "trajectories", "seeds", "slots",
                                                 "models", "out", "threads", "seed", "traces", "trace_psnr", "tune"};
  for (const auto& [k, v] : t)
    if (std::find(known.begin(), known.end(), std::string(k.str())) == known.end())
      throw Error(path + ":" + std::to_string(v.source().begin.line) + ": unknown key \"" + std::string(k.str()) +
                  "\" (known: config, schemes, psnr_db, trajectories, seeds, slots, models, out, threads, seed, traces, "
                  "trace_psnr, [tune])");
  SweepSpec s;
  EvalRequest& r = s.request;
  const fs::path base = fs::path(path).parent_path();
  auto rel = [&](const std::string& p) { return (p.empty() || fs::path(p).is_absolute()) ? p : (base / p).string(); };
  auto where = [&](const char* key) {
    const auto* node = t.get(key);
    return path + ":" + std::to_string(node ? node->source().begin.line : 0) + ": " + key;
  };
  auto strings = [&](const char* key) {
    std::vector<std::string> v;
    if (auto* a = t[key].as_array()) {
      for (auto& e : *a) {
        if (!e.is_string()) throw Error(where(key) + " must be a list of strings");
        v.push_back(*e.value<std::string>());
      }
    } else if (auto str = t[key].value<std::string>()) {
      v.push_back(*str);
    } else if (t.contains(key)) {
      throw Error(where(key) + " must be a string or a list of strings");
    }
    return v;
  };
  auto integer = [&](const char* key, int64_t def, int64_t lo, int64_t hi) {
    if (!t.contains(key)) return def;
    const auto v = t[key].value<int64_t>();
    if (!v || *v < lo || *v > hi)
      throw Error(where(key) + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *v;
  };
  s.config_path = rel(t["config"].value_or(std::string()));
  r.schemes = expand_scheme_names(strings("schemes"));
  if (auto* a = t["psnr_db"].as_array()) {
    for (auto& e : *a) {
      const auto d = e.value<double>();
      if (!d || !std::isfinite(*d)) throw Error(where("psnr_db") + " must be a list of numbers");
      r.psnr_db.push_back(*d);
    }
  }
  if (r.psnr_db.empty()) throw Error(path + ": psnr_db = [...] is required");
  std::vector<std::string> trajs;
  for (const auto& tr : strings("trajectories")) trajs.push_back(rel(tr));
  if (trajs.empty()) throw Error(path + ": trajectories = [...] is required (CSV files or directories)");
  r.trajectory_paths = expand_csv_paths(trajs);
  if (r.trajectory_paths.empty()) throw Error(where("trajectories") + ": no .csv trajectory files there");
  r.seeds = int(integer("seeds", 1, 1, 100000));
  r.slots = integer("slots", -1, -1, 100000000);
  r.models_dir = rel(t["models"].value_or(std::string()));
  s.out = rel(t["out"].value_or(std::string("results.csv")));
  r.threads = int(integer("threads", 1, 1, 64));
  if (t.contains("seed")) {
    s.has_seed = true;
    s.seed = uint64_t(integer("seed", 0, 0, INT64_MAX));
  }
  r.trace_dir = rel(t["traces"].value_or(std::string()));
  r.trace_psnr_db = t["trace_psnr"].value_or(20.0);
  if (auto* tune = t["tune"].as_table()) {
    s.tune = (*tune)["scheme"].value_or(std::string());
    s.tune_param = (*tune)["param"].value_or(std::string());
    if (auto* vals = (*tune)["values"].as_array())
      for (auto& e : *vals)
        if (auto d = e.value<double>()) s.tune_values.push_back(*d);
    if (s.tune.empty() || s.tune_param.empty() || s.tune_values.empty())
      throw Error(where("tune") + ": [tune] needs scheme, param and values");
    for (const auto& n : tuning_schemes(s.tune, s.tune_param, s.tune_values)) r.schemes.push_back(n);
  }
  if (r.schemes.empty()) throw Error(path + ": schemes = [...] (or a [tune] table) is required");
  return s;
}

std::string rank_payload(const std::vector<EvalRow>& rows, const std::string& error) {
  if (!error.empty()) {
    std::string e = error;
    std::replace(e.begin(), e.end(), '\n', ' ');
    return "!" + e + "\n";
  }
  std::string out;
  for (const auto& r : rows) out += format_row(r) + "\n";
  return out;
}

std::vector<EvalRow> merge_rank_payloads(const std::vector<std::string>& payloads) {
  const size_t n_ranks = payloads.size();
  if (n_ranks == 0) throw Error("sweep: no ranks");
  std::vector<std::vector<std::string>> per(n_ranks);
  for (size_t i = 0; i < n_ranks; ++i) {
    std::istringstream in(payloads[i]);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line[0] == '!') throw Error("sweep: rank " + std::to_string(i) + ": " + line.substr(1));
      per[i].push_back(line);
    }
  }
  // Rank r ran tasks r, r + n, ...: interleave back into task order.
  size_t total = 0;
  for (const auto& p : per) total += p.size();
  std::string csv = results_csv_header() + "\n";
  for (size_t i = 0; i < total; ++i) {
    const size_t r = i % n_ranks, k = i / n_ranks;
    if (k >= per[r].size()) throw Error("sweep: rank " + std::to_string(r) + " returned too few rows");
    csv += per[r][k] + "\n";
  }
  return parse_results_csv(csv, "sweep rows");
}

EvalOutputs write_eval_outputs(const std::string& out, const std::vector<EvalRow>& rows, const std::string& tune,
                               const std::string& tune_param, const std::vector<double>& tune_values) {
  EvalOutputs o;
  const fs::path p(out);
  if (!p.parent_path().empty()) make_dirs(p.parent_path().string());
  o.results = out;
  o.summary = (p.parent_path() / (p.stem().string() + ".summary.csv")).string();
  write_results_csv(o.results, rows);
  o.summary_rows = summarize(rows);
  write_summary_csv(o.summary, o.summary_rows);
  if (!tune.empty()) {
    o.tuning = (p.parent_path() / (p.stem().string() + ".tuning.csv")).string();
    o.tune_points = tuning_curve(rows, tune, tune_param, tune_values);
    write_file_atomic(o.tuning, tuning_csv(o.tune_points, tune_param));
  }
  return o;
}

}  // namespace isc3
