#include "agents/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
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

namespace {

// Typed reads of one table of the sweep file; messages name file:line and the key (prefix.key).
struct TableReader {
  const std::string& path;
  const toml::table& t;
  std::string prefix;  // "" or "train."

  std::string line_of(const toml::node* node) const { return path + ":" + std::to_string(node ? node->source().begin.line : 0); }
  std::string where(const char* key) const { return line_of(t.get(key)) + ": " + prefix + key; }
  void reject_unknown(const std::vector<std::string>& known, const std::string& listed) const {
    for (const auto& [k, v] : t)
      if (std::find(known.begin(), known.end(), std::string(k.str())) == known.end())
        throw Error(line_of(&v) + ": unknown key \"" + prefix + std::string(k.str()) + "\" (known: " + listed + ")");
  }
  std::vector<std::string> strings(const char* key) const {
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
  }
  std::string string(const char* key) const {
    if (!t.contains(key)) return {};
    const auto v = t[key].value<std::string>();
    if (!v) throw Error(where(key) + " must be a string");
    return *v;
  }
  // A string from a fixed set; "" when the key is absent.
  std::string one_of(const char* key, const std::vector<std::string>& allowed) const {
    const std::string v = string(key);
    if (v.empty() && !t.contains(key)) return v;
    if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw Error(where(key) + " = \"" + v + "\" is not one of: " + list);
  }
  int64_t integer(const char* key, int64_t def, int64_t lo, int64_t hi) const {
    if (!t.contains(key)) return def;
    const auto v = t[key].value<int64_t>();
    if (!v || *v < lo || *v > hi)
      throw Error(where(key) + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *v;
  }
};

// A name that is one directory level: letters, digits, '-', '_', '.', not starting with '.'.
bool plain_name(const std::string& s) {
  if (s.empty() || s[0] == '.') return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') return false;
  return true;
}

// "agents.eps_decay" = 0.001 (a quoted dotted key) and agents.eps_decay = 0.001 (TOML's nested
// form) both give the setting agents.eps_decay.
void flatten_settings(const std::string& path, const toml::table& t, const std::string& prefix, const std::string& variant,
                      std::vector<ConfigSetting>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) {
      flatten_settings(path, *sub, key, variant, out);
      continue;
    }
    std::ostringstream value;
    v.visit([&](const auto& x) { value << x; });
    out.push_back({key, value.str(), path + ":" + std::to_string(v.source().begin.line) + ": [train.variants." + variant + "]"});
  }
}

TrainGrid read_train_table(const std::string& path, const toml::table& t, const std::function<std::string(const std::string&)>& rel) {
  const TableReader r{path, t, "train."};
  r.reject_unknown({"schemes", "seeds", "seeds_of", "trajectories", "out", "episodes", "checkpoint_every", "variants"},
                   "schemes, seeds, [train.seeds_of], trajectories, out, episodes, checkpoint_every, [train.variants.NAME]");
  TrainGrid g;
  for (const auto& name : r.strings("schemes")) {
    try {
      g.schemes.push_back(parse_scheme(name));
    } catch (const Error& e) {
      throw Error(r.where("schemes") + ": " + e.what());
    }
  }
  if (g.schemes.empty()) throw Error(path + ": [train] needs schemes = [...] (hr-madrl, case3, case5, case6, case7)");
  const auto seed_list = [&](const toml::node* node, const std::string& where) {
    std::vector<uint64_t> seeds;
    const auto* a = node ? node->as_array() : nullptr;
    if (node && !a) throw Error(where + " must be a list of integers, e.g. [1, 2, 3]");
    if (a)
      for (const auto& e : *a) {
        const auto v = e.is_integer() ? e.value<int64_t>() : std::nullopt;
        if (!v || *v < 0) throw Error(where + " must be a list of integers >= 0");
        if (std::find(seeds.begin(), seeds.end(), uint64_t(*v)) != seeds.end())
          throw Error(where + ": seed " + std::to_string(*v) + " is given twice");
        seeds.push_back(uint64_t(*v));
      }
    return seeds;
  };
  g.seeds = seed_list(t.get("seeds"), r.where("seeds"));
  if (g.seeds.empty()) throw Error(path + ": [train] needs seeds = [...] (training seeds)");
  if (t.contains("seeds_of")) {
    const auto* tab = t["seeds_of"].as_table();
    if (!tab) throw Error(r.where("seeds_of") + " must be a table [train.seeds_of] of scheme = [seeds]");
    for (const auto& [k, v] : *tab) {
      const std::string where = r.line_of(&v) + ": train.seeds_of." + std::string(k.str());
      Scheme sc;
      try {
        sc = parse_scheme(std::string(k.str()));
      } catch (const Error& e) {
        throw Error(where + ": " + e.what());
      }
      if (std::find(g.schemes.begin(), g.schemes.end(), sc) == g.schemes.end())
        throw Error(where + ": the scheme is not in [train] schemes");
      std::vector<uint64_t> seeds = seed_list(&v, where);
      if (seeds.empty()) throw Error(where + ": no seeds");
      g.seeds_of.emplace_back(sc, std::move(seeds));
    }
  }
  g.trajectories = r.string("trajectories");
  if (g.trajectories.empty()) throw Error(path + ": [train] needs trajectories = \"DIR\" (training trajectories, or \"synthetic\")");
  if (g.trajectories != "synthetic") g.trajectories = rel(g.trajectories);
  g.out = rel(r.string("out"));
  if (g.out.empty()) throw Error(path + ": [train] needs out = \"DIR\" (the runs directory)");
  g.episodes = r.integer("episodes", -1, 1, 1000000000);
  g.checkpoint_every = r.integer("checkpoint_every", 10, 1, 1000000);
  if (t.contains("variants")) {
    const auto* vars = t["variants"].as_table();
    if (!vars) throw Error(r.where("variants") + " must be tables [train.variants.NAME]");
    std::vector<std::pair<std::string, const toml::node*>> in_file_order;  // a TOML table iterates by name
    for (const auto& [k, v] : *vars) in_file_order.emplace_back(std::string(k.str()), &v);
    std::stable_sort(in_file_order.begin(), in_file_order.end(),
                     [](const auto& a, const auto& b) { return a.second->source().begin.line < b.second->source().begin.line; });
    for (const auto& [name, node] : in_file_order) {
      const toml::node& v = *node;
      const auto* tab = v.as_table();
      if (!tab) throw Error(r.line_of(&v) + ": train.variants." + name + " must be a table [train.variants." + name + "]");
      if (!plain_name(name))
        throw Error(r.line_of(&v) + ": variant name \"" + name + "\" must be letters, digits, '-', '_' or '.' (a directory name)");
      TrainVariant tv{name, {}};
      flatten_settings(path, *tab, "", name, tv.settings);
      Config probe;  // names, types and ranges now, with the line; cross-field checks per run
      for (const auto& st : tv.settings) probe.set(st.key, st.value, st.where);
      g.variants.push_back(std::move(tv));
    }
    if (g.variants.empty()) throw Error(r.where("variants") + ": no [train.variants.NAME] table");
  }
  return g;
}

}  // namespace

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
  const TableReader top{path, t, ""};
  top.reject_unknown({"config", "schemes", "psnr_db", "trajectories", "seeds", "slots", "models", "out", "threads", "seed",
                      "traces", "trace_psnr", "power", "commit", "tune", "train"},
                     "config, schemes, psnr_db, trajectories, seeds, slots, models, out, threads, seed, traces, trace_psnr, "
                     "power, commit, [tune], [train]");
  SweepSpec s;
  EvalRequest& r = s.request;
  const fs::path base = fs::path(path).parent_path();
  const std::function<std::string(const std::string&)> rel = [&](const std::string& p) {
    return (p.empty() || fs::path(p).is_absolute()) ? p : (base / p).string();
  };
  auto where = [&](const char* key) { return top.where(key); };
  s.config_path = rel(t["config"].value_or(std::string()));
  r.schemes = expand_scheme_names(top.strings("schemes"));
  if (auto* a = t["psnr_db"].as_array()) {
    for (auto& e : *a) {
      const auto d = e.value<double>();
      if (!d || !std::isfinite(*d)) throw Error(where("psnr_db") + " must be a list of numbers");
      r.psnr_db.push_back(*d);
    }
  }
  if (r.psnr_db.empty()) throw Error(path + ": psnr_db = [...] is required");
  std::vector<std::string> trajs;
  for (const auto& tr : top.strings("trajectories")) trajs.push_back(rel(tr));
  if (trajs.empty()) throw Error(path + ": trajectories = [...] is required (CSV files or directories)");
  r.trajectory_paths = expand_csv_paths(trajs);
  if (r.trajectory_paths.empty()) throw Error(where("trajectories") + ": no .csv trajectory files there");
  r.seeds = int(top.integer("seeds", 1, 1, 100000));
  r.slots = top.integer("slots", -1, -1, 100000000);
  r.models_dir = rel(t["models"].value_or(std::string()));
  s.out = rel(t["out"].value_or(std::string("results.csv")));
  r.threads = int(top.integer("threads", 1, 1, 64));
  if (t.contains("seed")) {
    s.has_seed = true;
    s.seed = uint64_t(top.integer("seed", 0, 0, INT64_MAX));
  }
  r.trace_dir = rel(t["traces"].value_or(std::string()));
  r.trace_psnr_db = t["trace_psnr"].value_or(20.0);
  r.power = top.one_of("power", {"per_packet", "average"});
  if (const std::string c = top.one_of("commit", {"previous", "fixed"}); !c.empty()) r.commit = c;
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
  if (t.contains("train")) {
    const auto* train = t["train"].as_table();
    if (!train) throw Error(where("train") + " must be a table [train]");
    s.has_train = true;
    s.train = read_train_table(path, *train, rel);
    // The trained runs join the evaluation after the file's schemes, each from its own directory.
    r.scheme_models_dirs.assign(r.schemes.size(), "");
    r.scheme_labels.assign(r.schemes.size(), "");
    for (const TrainRun& run : s.train.runs()) {
      r.schemes.push_back(scheme_name(run.scheme));
      r.scheme_models_dirs.push_back(run.dir);
      r.scheme_labels.push_back(run.label());
    }
  }
  if (r.schemes.empty()) throw Error(path + ": schemes = [...] (or a [tune] or [train] table) is required");
  return s;
}

// ---------------------------------------------------------------- training grid

std::string TrainRun::group() const { return (variant.empty() ? "" : variant + "/") + scheme_name(scheme); }
std::string TrainRun::label() const { return group() + "/seed" + std::to_string(seed); }

const std::vector<uint64_t>& TrainGrid::seeds_for(Scheme s) const {
  for (const auto& [sc, list] : seeds_of)
    if (sc == s) return list;
  return seeds;
}

std::vector<TrainRun> TrainGrid::runs() const {
  std::vector<TrainRun> list;
  const std::vector<TrainVariant> none{TrainVariant{}};
  for (const TrainVariant& v : variants.empty() ? none : variants)
    for (Scheme sc : schemes)
      for (uint64_t seed : seeds_for(sc)) {
        TrainRun r;
        r.variant = v.name;
        r.scheme = sc;
        r.seed = seed;
        fs::path d(out);
        if (!v.name.empty()) d /= v.name;
        r.dir = (d / scheme_name(sc) / ("seed" + std::to_string(seed))).string();
        list.push_back(std::move(r));
      }
  return list;
}

Config train_run_config(const Config& base, const TrainGrid& grid, const TrainRun& run) {
  Config c = base;
  for (const TrainVariant& v : grid.variants)
    if (v.name == run.variant)
      for (const ConfigSetting& st : v.settings) c.set(st.key, st.value, st.where);
  c.seed = run.seed;
  c.env.trajectories = grid.trajectories;
  c.env.psnr_mode = "train_range";
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error("train " + run.label() + ": " + e.what());
  }
  return c;
}

TrainerOptions train_run_options(const TrainGrid& grid, const TrainRun& run) {
  TrainerOptions o;
  o.scheme = run.scheme;
  o.out_dir = run.dir;
  o.episodes = grid.episodes;
  o.checkpoint_every = grid.checkpoint_every;
  o.progress = false;  // one line per run start and finish instead (many ranks share a terminal)
  return o;
}

namespace {

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return b;
}

}  // namespace

TrainShare train_share(const Config& base, const TrainGrid& grid, size_t offset, size_t stride, const std::string& who) {
  if (stride < 1 || offset >= stride) throw Error("sweep: bad run split");
  const std::vector<TrainRun> runs = grid.runs();
  TrainShare share;
  for (size_t i = offset; i < runs.size(); i += stride) {
    const TrainRun& run = runs[i];
    const TrainerOptions o = train_run_options(grid, run);
    const std::string tag = who + ": run " + std::to_string(i + 1) + "/" + std::to_string(runs.size()) + " " + run.label();
    if (run_finished(o)) {
      std::fprintf(stderr, "%s: finished before (%s), skipped at %s\n", tag.c_str(), card_path_of(o).c_str(), utc_now().c_str());
      ++share.skipped;
      continue;
    }
    const Config cfg = train_run_config(base, grid, run);
    std::fprintf(stderr, "%s: start in %s at %s\n", tag.c_str(), run.dir.c_str(), utc_now().c_str());
    const auto t0 = std::chrono::steady_clock::now();
    const TrainResult res = HrMadrlTrainer(cfg, o).run();
    if (!res.finished) throw Error("sweep: " + run.label() + " stopped before its last episode");
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "%s: finished, %zu episodes (%lld slots collected here), %.1f s, at %s\n", tag.c_str(), res.curve.size(),
                 (long long)res.collected_slots, s, utc_now().c_str());
    ++share.trained;
  }
  return share;
}

// ---------------------------------------------------------------- results over training seeds

std::vector<SeedSummaryRow> summarize_over_seeds(const std::vector<EvalRow>& rows, const std::vector<TrainRun>& runs) {
  std::map<std::string, const TrainRun*> by_label;
  for (const TrainRun& r : runs) by_label[r.label()] = &r;
  // (group, PSNR) in first-appearance order; inside, seeds in first-appearance order with their rows.
  struct PerSeed {
    uint64_t seed;
    std::vector<double> dc, se;
  };
  std::vector<std::pair<std::string, double>> keys;
  std::vector<std::vector<PerSeed>> groups;
  for (const EvalRow& row : rows) {
    const auto it = by_label.find(row.scheme);
    if (it == by_label.end()) continue;
    const std::pair<std::string, double> key{it->second->group(), row.psnr_db};
    size_t g = std::find(keys.begin(), keys.end(), key) - keys.begin();
    if (g == keys.size()) keys.push_back(key), groups.emplace_back();
    auto& seeds = groups[g];
    auto s = std::find_if(seeds.begin(), seeds.end(), [&](const PerSeed& p) { return p.seed == it->second->seed; });
    if (s == seeds.end()) s = seeds.insert(seeds.end(), PerSeed{it->second->seed, {}, {}});
    s->dc.push_back(row.dc);
    s->se.push_back(row.se_mm);
  }
  auto mean = [](const std::vector<double>& x) {
    double m = 0;
    for (double v : x) m += v;
    return m / double(x.size());
  };
  std::vector<SeedSummaryRow> out;
  for (size_t g = 0; g < keys.size(); ++g) {
    std::vector<double> dc, se;
    for (const PerSeed& p : groups[g]) dc.push_back(mean(p.dc)), se.push_back(mean(p.se));
    SeedSummaryRow r;
    r.group = keys[g].first;
    r.psnr_db = keys[g].second;
    r.dc = mean_ci(dc);
    r.se_mm = mean_ci(se);
    r.dc_min = *std::min_element(dc.begin(), dc.end());
    r.dc_max = *std::max_element(dc.begin(), dc.end());
    r.se_min = *std::min_element(se.begin(), se.end());
    r.se_max = *std::max_element(se.begin(), se.end());
    out.push_back(r);
  }
  return out;
}

std::string seeds_csv(const std::vector<SeedSummaryRow>& s) {
  std::ostringstream o;
  o << "scheme,psnr_db,training_seeds,dc_mean,dc_ci95,dc_min,dc_max,se_mm_mean,se_mm_ci95,se_mm_min,se_mm_max\n";
  char b[512];
  for (const auto& r : s) {
    std::snprintf(b, sizeof b, "%s,%g,%lld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", r.group.c_str(), r.psnr_db,
                  (long long)r.dc.n, r.dc.mean, r.dc.ci95, r.dc_min, r.dc_max, r.se_mm.mean, r.se_mm.ci95, r.se_min, r.se_max);
    o << b;
  }
  return o.str();
}

std::string rank_payload(const std::vector<EvalRow>& rows, const std::string& error) {
  if (!error.empty()) {
    std::string e = error;
    std::replace(e.begin(), e.end(), '\n', ' ');
    return "!" + e + "\n";
  }
  const bool energy = std::any_of(rows.begin(), rows.end(), [](const EvalRow& r) { return r.energy; });
  std::string out = results_csv_header(energy) + "\n";
  for (const auto& r : rows) out += format_row(r) + "\n";
  return out;
}

std::vector<EvalRow> merge_rank_payloads(const std::vector<std::string>& payloads) {
  const size_t n_ranks = payloads.size();
  if (n_ranks == 0) throw Error("sweep: no ranks");
  std::vector<std::vector<std::string>> per(n_ranks);
  bool energy = false;  // a rank's header names the energy view's columns
  for (size_t i = 0; i < n_ranks; ++i) {
    std::istringstream in(payloads[i]);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line[0] == '!') throw Error("sweep: rank " + std::to_string(i) + ": " + line.substr(1));
      if (line == results_csv_header(false)) continue;
      if (line == results_csv_header(true)) {
        energy = true;
        continue;
      }
      per[i].push_back(line);
    }
  }
  // Rank r ran tasks r, r + n, ...: interleave back into task order.
  size_t total = 0;
  for (const auto& p : per) total += p.size();
  std::string csv = results_csv_header(energy) + "\n";
  for (size_t i = 0; i < total; ++i) {
    const size_t r = i % n_ranks, k = i / n_ranks;
    if (k >= per[r].size()) throw Error("sweep: rank " + std::to_string(r) + " returned too few rows");
    csv += per[r][k] + "\n";
  }
  return parse_results_csv(csv, "sweep rows");
}

EvalOutputs write_eval_outputs(const std::string& out, const std::vector<EvalRow>& rows, const std::string& tune,
                               const std::string& tune_param, const std::vector<double>& tune_values,
                               const std::vector<TrainRun>& runs) {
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
  if (!runs.empty()) {
    o.seeds = (p.parent_path() / (p.stem().string() + ".seeds.csv")).string();
    o.seed_rows = summarize_over_seeds(rows, runs);
    write_file_atomic(o.seeds, seeds_csv(o.seed_rows));
  }
  return o;
}

}  // namespace isc3
