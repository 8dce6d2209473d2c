#include "agents/evaluation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <tuple>

#include "agents/schemes.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/rng.hpp"
#include "core/thread_pool.hpp"
#include "envs/teleop_env.hpp"

namespace isc3 {

namespace fs = std::filesystem;

namespace {

std::string stem_of(const std::string& path) { return fs::path(path).stem().string(); }


// The env seed of a row: from the seed and the trajectory's name only (not the scheme, the PSNR or
// who runs it), so schemes are compared on the same noise and any split of the grid agrees.
uint64_t episode_seed(uint64_t seed, const std::string& trajectory) {
  uint64_t x = seed * 0x9E3779B97F4A7C15ull ^ hash_name(trajectory);
  return splitmix64(x);
}

Trajectory segment_of(const Trajectory& t, int64_t slots, uint64_t env_seed) {
  const int64_t len = int64_t(t.size());
  if (slots <= 0 || len <= slots) return t;
  Rng r = Rng::stream(env_seed, "eval-segment");
  const int64_t start = int64_t(r.below(uint64_t(len - slots + 1)));
  Trajectory s;
  s.reserve(size_t(slots));
  for (int64_t i = start; i < start + slots; ++i) s.push(t.t_s[size_t(i)], t.pos_mm[size_t(i)]);
  return s;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string psnr_text(double p) { return fmt("%g", p); }

// Two-sided 97.5 % Student t quantiles for 1..30 degrees of freedom.
double t975(int64_t dof) {
  static const double t[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                             2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                             2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return 0;
  if (dof <= 30) return t[dof - 1];
  return 1.96 + 2.4 / double(dof);  // close to the t quantile above 30
}

void write_trace(const std::string& path, const std::vector<SlotInfo>& slots) {
  std::ostringstream o;
  o << "slot,a,delivered,xhat_x,xhat_y,xhat_z,xtilde_x,xtilde_y,xtilde_z,xbar_x,xbar_y,xbar_z,e_mm,gain_K,reward_update\n";
  for (const auto& s : slots) {
    o << s.slot << ',' << s.a << ',' << int(s.delivered);
    for (const Vec3* v : {&s.x_hat_b, &s.x_tilde, &s.x_bar})
      for (int k = 0; k < 3; ++k) o << ',' << fmt("%.4f", (*v)[k]);
    o << ',' << fmt("%.4f", s.e_mm) << ',' << fmt("%.3f", s.gain_K) << ',' << fmt("%.6g", s.reward_update) << '\n';
  }
  write_file_atomic(path, o.str());
}

// The DC of a Tx whose decisions depend on the slot alone (always, every S), over an episode of n
// slots with its warm-up: known before the episode. nullopt for any other Tx.
std::optional<double> schedule_dc(const TeleopEnv& env, int64_t n) {
  const UpdatePolicy* p = env.update_policy();
  if (!p || !(dynamic_cast<const AlwaysSend*>(p) || dynamic_cast<const EverySSend*>(p) || dynamic_cast<const PeriodicSend*>(p)))
    return std::nullopt;
  const int64_t max_steps = env.config().episode.max_steps;
  if (max_steps > 0) n = std::min(n, max_steps);
  const std::unique_ptr<UpdatePolicy> q = p->clone();
  int64_t sent = 0;
  TxView tx;
  for (int64_t i = 0; i < n; ++i) {
    tx.slot = long(i);
    tx.warmup = i < env.config().episode.warmup_slots;
    sent += tx.warmup ? 1 : q->act(UpdateObs::Zero(), tx);
  }
  return n > 0 ? double(sent) / double(n) : 0.0;
}

std::string safe_name(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  return s;
}

}  // namespace

std::vector<EvalTask> make_tasks(const EvalRequest& req, size_t num_schemes) {
  std::vector<EvalTask> t;
  for (size_t s = 0; s < num_schemes; ++s)
    for (size_t p = 0; p < req.psnr_db.size(); ++p)
      for (size_t k = 0; k < size_t(std::max(req.seeds, 0)); ++k)
        for (size_t j = 0; j < req.trajectory_paths.size(); ++j) t.push_back({s, p, k, j});
  return t;
}

EvalResult run_evaluation(const EvalRequest& req, const EvalProgress& progress, size_t offset, size_t stride) {
  const auto t0 = std::chrono::steady_clock::now();
  if (req.schemes.empty()) throw Error("eval: no schemes given");
  if (req.psnr_db.empty()) throw Error("eval: no PSNR values given");
  if (req.trajectory_paths.empty()) throw Error("eval: no trajectory files given");
  if (req.seeds < 1) throw Error("eval: seeds must be >= 1");
  if (stride < 1 || offset >= stride) throw Error("eval: bad task split");
  for (double p : req.psnr_db)
    if (!std::isfinite(p) || p < -20 || p > 120) throw Error("eval: PSNR " + psnr_text(p) + " dB outside [-20, 120]");
  for (const auto* per : {&req.scheme_models_dirs, &req.scheme_labels})
    if (!per->empty() && per->size() != req.schemes.size())
      throw Error("eval: " + std::to_string(per->size()) + " per-scheme models dirs or labels for " +
                  std::to_string(req.schemes.size()) + " schemes");
  Config cfg = req.cfg;
  if (!req.power.empty()) {
    if (req.power != "per_packet" && req.power != "average")
      throw Error("eval: power = \"" + req.power + "\" is not one of: per_packet, average");
    cfg.channel.power_model = req.power;
  }
  cfg.validate();
  if (req.commit != "previous" && req.commit != "fixed")
    throw Error("eval: commit = \"" + req.commit + "\" is not one of: previous, fixed");

  EvalResult res;
  // Build every scheme once; each episode's env shares its loaded modules.
  std::vector<std::shared_ptr<const EnvBuilder>> builds;
  std::vector<std::string> labels;  // per build: the rows' scheme column
  for (size_t i = 0; i < req.schemes.size(); ++i) {
    const std::string& name = req.schemes[i];
    auto given = [&](const std::vector<std::string>& v) { return v.empty() || v[i].empty() ? std::string() : v[i]; };
    const std::string dir = given(req.scheme_models_dirs), label = given(req.scheme_labels);
    try {
      builds.push_back(std::make_shared<const EnvBuilder>(EnvBuilder::for_scheme(name, cfg, dir.empty() ? req.models_dir : dir)));
      labels.push_back(label.empty() ? builds.back()->name() : label);
      res.schemes_run.push_back(label.empty() ? name : label);
    } catch (const SchemeUnavailable& e) {
      if (!req.skip_unavailable) throw;
      res.unavailable.push_back(label.empty() ? std::string(e.what()) : label + ": " + e.what());
    }
  }
  std::vector<Trajectory> trajs;
  std::vector<std::string> names;
  for (const auto& p : req.trajectory_paths) {
    trajs.push_back(read_trajectory_at_rate(p, cfg.time.slot_hz));
    names.push_back(stem_of(p));
  }
  const int64_t slots = req.slots < 0 ? cfg.episode.length_slots : req.slots;
  if (!req.trace_dir.empty()) make_dirs(req.trace_dir);

  const std::vector<EvalTask> all = make_tasks(req, builds.size());
  std::vector<size_t> mine;
  for (size_t i = offset; i < all.size(); i += stride) mine.push_back(i);
  std::vector<EvalRow> rows(mine.size());
  std::vector<std::string> errors(mine.size());
  std::atomic<int64_t> done{0};
  std::mutex progress_mutex;
  const bool energy = cfg.channel.power_model == "average";
  const bool chained = energy && req.commit == "previous";

  // One episode of a scheme: seed index k (-1: the chain's preliminary episode), committed to d in the
  // energy view (nullopt: the schedule's DC for a fixed schedule, else channel.committed_dc).
  auto run_episode = [&](const EvalTask& t, int64_t k, std::optional<double> d) {
    const EnvBuilder& b = *builds[t.scheme];
    const std::string& label = labels[t.scheme];
    const uint64_t seed = cfg.seed + uint64_t(k);
    uint64_t preliminary = episode_seed(cfg.seed, names[t.trajectory]) ^ hash_name("preliminary");
    const uint64_t env_seed = k < 0 ? splitmix64(preliminary) : episode_seed(seed, names[t.trajectory]);
    const double psnr = req.psnr_db[t.psnr];
    const std::unique_ptr<TeleopEnv> envp = b.make();
    TeleopEnv& env = *envp;
    Trajectory seg = segment_of(trajs[t.trajectory], slots, env_seed);
    EvalRow row;
    if (energy) {
      const auto sched = schedule_dc(env, int64_t(seg.size()));
      row.energy = true;
      row.committed_dc = sched ? *sched : d ? *d : cfg.channel.committed_dc;
      env.set_committed_dc(row.committed_dc);
    }
    env.reset(env_seed, b.episode_psnr_db(psnr), std::move(seg));
    const bool trace = !req.trace_dir.empty() && k == 0 && t.trajectory == 0 && std::abs(psnr - req.trace_psnr_db) < 1e-9;
    std::vector<SlotInfo> trace_slots;
    SlotInfo info;
    do {
      info = env.step_auto();
      if (trace) trace_slots.push_back(info);
    } while (!info.terminated && !info.truncated);
    const EpisodeSummary s = env.summary();
    row.scheme = label;
    row.psnr_db = psnr;
    row.seed = seed;
    row.trajectory = names[t.trajectory];
    row.slots = s.slots;
    row.dc = s.dc;
    row.dc_after_warmup = s.dc_after_warmup;
    row.se_mm = s.error.mean;
    row.p95_mm = s.error.p95;
    row.max_mm = s.error.max;
    row.fault = info.fault;
    row.return_update = s.return_update;
    if (energy) {
      const ChannelConfig& ch = env.config().channel;
      row.snr_gain_db = snr_gain_db(packet_noise_factor(ch, row.committed_dc));
      row.budget_excess = budget_excess(ch, row.committed_dc, row.dc);
    }
    if (trace) write_trace(req.trace_dir + "/" + safe_name(label) + "_" + psnr_text(psnr) + "dB.csv", trace_slots);
    return row;
  };

  // Work items: one task each; in a chained energy view, the tasks of one (scheme, PSNR, trajectory)
  // of a scheme without a fixed schedule, whose episodes run in seed order from the preliminary one up
  // to the last seed needed here.
  std::vector<bool> chain_scheme(builds.size(), false);
  if (chained)
    for (size_t i = 0; i < builds.size(); ++i) chain_scheme[i] = !schedule_dc(*builds[i]->make(), 1);
  std::vector<std::vector<size_t>> items;
  {
    std::map<std::tuple<size_t, size_t, size_t>, size_t> chain_of;
    for (size_t k = 0; k < mine.size(); ++k) {
      const EvalTask& t = all[mine[k]];
      if (!chain_scheme[t.scheme]) {
        items.push_back({k});
        continue;
      }
      const auto key = std::make_tuple(t.scheme, t.psnr, t.trajectory);
      const auto [it, fresh] = chain_of.emplace(key, items.size());
      if (fresh) items.emplace_back();
      items[it->second].push_back(k);  // mine is in task order: seeds ascend
    }
  }

  // One item; errors are kept per task (the pool's items must not throw).
  auto run_item = [&](size_t i) {
    const std::vector<size_t>& ks = items[i];
    size_t next = 0;  // the first of ks not yet run
    try {
      if (!chain_scheme[all[mine[ks[0]]].scheme]) {
        rows[ks[0]] = run_episode(all[mine[ks[0]]], int64_t(all[mine[ks[0]]].seed), std::nullopt);
        next = 1;
      } else {
        const EvalTask& first = all[mine[ks[0]]];
        double d = run_episode(first, -1, std::nullopt).dc;
        for (size_t seed = 0; next < ks.size(); ++seed) {
          const bool wanted = all[mine[ks[next]]].seed == seed;
          EvalTask t = first;
          t.seed = seed;
          const EvalRow row = run_episode(t, int64_t(seed), d);
          d = row.dc;
          if (wanted) rows[ks[next++]] = row;
        }
      }
    } catch (const std::exception& e) {
      const EvalTask& t = all[mine[ks[next]]];
      errors[ks[next]] = labels[t.scheme] + " at " + psnr_text(req.psnr_db[t.psnr]) + " dB on " + names[t.trajectory] + ": " + e.what();
    }
    for (size_t j = 0; j < ks.size(); ++j) {
      const int64_t n = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(n, int64_t(mine.size()));
      }
    }
  };
  ThreadPool pool(std::clamp(req.threads, 1, 64));
  constexpr size_t kChunk = 65536;  // the pool runs up to 131071 items per job
  for (size_t first = 0; first < items.size(); first += kChunk) {
    auto item = [&](int i) { run_item(first + size_t(i)); };
    pool.run(int(std::min(kChunk, items.size() - first)), item);
  }
  for (const auto& e : errors)
    if (!e.empty()) throw Error("eval: " + e);
  res.rows = std::move(rows);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// ---------------------------------------------------------------- CSV

namespace {

// RFC 4180: a field with a comma, quote or line break is quoted, quotes doubled. Scheme names carry
// commas ("every_s_sfr:s=7,gain=8").
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Splits one line into fields, undoing csv_field; an unterminated quote is an error at file:line.
std::vector<std::string> csv_split(const std::string& line, const std::string& where) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') f.back() += c;
      else if (i + 1 < line.size() && line[i + 1] == '"') f.back() += '"', ++i;
      else quoted = false;
    } else if (c == '"' && f.back().empty()) {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else {
      f.back() += c;
    }
  }
  if (quoted) throw Error(where + ": unterminated quoted field");
  return f;
}

}  // namespace

std::string results_csv_header(bool energy) {
  return std::string("scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm,dc_after_warmup,fault,return_update") +
         (energy ? ",committed_dc,snr_gain_db,budget_excess" : "");
}

std::string format_row(const EvalRow& r) {
  std::ostringstream o;
  o << csv_field(r.scheme) << ',' << psnr_text(r.psnr_db) << ',' << r.seed << ',' << csv_field(r.trajectory) << ',' << r.slots << ','
    << fmt("%.6f", r.dc) << ',' << fmt("%.6f", r.se_mm) << ',' << fmt("%.6f", r.p95_mm) << ',' << fmt("%.6f", r.max_mm)
    << ',' << fmt("%.6f", r.dc_after_warmup) << ',' << int(r.fault) << ',' << fmt("%.6g", r.return_update);
  if (r.energy) o << ',' << fmt("%.6f", r.committed_dc) << ',' << fmt("%.4f", r.snr_gain_db) << ',' << fmt("%.6f", r.budget_excess);
  return o.str();
}

std::string results_csv(const std::vector<EvalRow>& rows) {
  const bool energy = std::any_of(rows.begin(), rows.end(), [](const EvalRow& r) { return r.energy; });
  std::string s = results_csv_header(energy) + "\n";
  for (const auto& r : rows) s += format_row(r) + "\n";
  return s;
}

void write_results_csv(const std::string& path, const std::vector<EvalRow>& rows) {
  write_file_atomic(path, results_csv(rows));
}

std::vector<EvalRow> read_results_csv(const std::string& path) {
  return parse_results_csv(read_file(path, size_t(1) << 30), path);
}

std::vector<EvalRow> parse_results_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty file (expected the header " + results_csv_header() + ")");
  std::map<std::string, int> col;
  {
    std::stringstream ss(line);
    std::string c;
    int i = 0;
    while (std::getline(ss, c, ',')) col[c] = i++;
  }
  for (const char* need : {"scheme", "psnr_db", "seed", "trajectory", "slots", "dc", "se_mm", "p95_mm", "max_mm"})
    if (!col.count(need)) throw Error(path + ":1: missing column \"" + std::string(need) + "\"");
  std::vector<EvalRow> rows;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const std::vector<std::string> f = csv_split(line, path + ":" + std::to_string(lineno));
    if (f.size() < col.size()) throw Error(path + ":" + std::to_string(lineno) + ": " + std::to_string(f.size()) + " fields, expected " + std::to_string(col.size()));
    auto num = [&](const char* name) {
      const std::string& v = f[size_t(col.at(name))];
      size_t used = 0;
      double d = 0;
      try {
        d = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size()) throw Error(path + ":" + std::to_string(lineno) + ": " + name + " = \"" + v + "\" is not a number");
      return d;
    };
    EvalRow r;
    r.scheme = f[size_t(col["scheme"])];
    r.psnr_db = num("psnr_db");
    r.seed = uint64_t(num("seed"));
    r.trajectory = f[size_t(col["trajectory"])];
    r.slots = int64_t(num("slots"));
    r.dc = num("dc");
    r.se_mm = num("se_mm");
    r.p95_mm = num("p95_mm");
    r.max_mm = num("max_mm");
    if (col.count("dc_after_warmup")) r.dc_after_warmup = num("dc_after_warmup");
    if (col.count("fault")) r.fault = num("fault") != 0;
    if (col.count("return_update")) r.return_update = num("return_update");
    if (col.count("committed_dc")) {
      r.energy = true;
      r.committed_dc = num("committed_dc");
      if (col.count("snr_gain_db")) r.snr_gain_db = num("snr_gain_db");
      if (col.count("budget_excess")) r.budget_excess = num("budget_excess");
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

// ---------------------------------------------------------------- summaries

MeanCi mean_ci(const std::vector<double>& x) {
  MeanCi m;
  m.n = int64_t(x.size());
  if (x.empty()) return m;
  double s = 0;
  for (double v : x) s += v;
  m.mean = s / double(x.size());
  if (x.size() < 2) return m;
  double ss = 0;
  for (double v : x) ss += (v - m.mean) * (v - m.mean);
  const double sd = std::sqrt(ss / double(x.size() - 1));
  m.ci95 = t975(m.n - 1) * sd / std::sqrt(double(x.size()));
  return m;
}

std::vector<SummaryRow> summarize(const std::vector<EvalRow>& rows) {
  std::vector<std::pair<std::string, double>> order;
  std::map<std::pair<std::string, double>, std::vector<const EvalRow*>> groups;
  for (const auto& r : rows) {
    auto key = std::make_pair(r.scheme, r.psnr_db);
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&r);
  }
  std::vector<SummaryRow> out;
  for (const auto& key : order) {
    const auto& g = groups[key];
    auto col = [&](double EvalRow::*f) {
      std::vector<double> v;
      for (const auto* r : g) v.push_back(r->*f);
      return mean_ci(v);
    };
    SummaryRow s;
    s.scheme = key.first;
    s.psnr_db = key.second;
    s.episodes = int64_t(g.size());
    s.dc = col(&EvalRow::dc);
    s.dc_after_warmup = col(&EvalRow::dc_after_warmup);
    s.se_mm = col(&EvalRow::se_mm);
    s.p95_mm = col(&EvalRow::p95_mm);
    s.max_mm = col(&EvalRow::max_mm);
    s.energy = std::any_of(g.begin(), g.end(), [](const EvalRow* r) { return r->energy; });
    if (s.energy) {
      s.committed_dc = col(&EvalRow::committed_dc);
      s.budget_excess = col(&EvalRow::budget_excess);
    }
    out.push_back(s);
  }
  return out;
}

std::string summary_csv(const std::vector<SummaryRow>& s) {
  std::ostringstream o;
  const bool energy = std::any_of(s.begin(), s.end(), [](const SummaryRow& r) { return r.energy; });
  o << "scheme,psnr_db,episodes,dc,dc_ci95,dc_after_warmup,dc_after_warmup_ci95,se_mm,se_ci95,p95_mm,p95_ci95,max_mm,max_ci95"
    << (energy ? ",committed_dc,committed_dc_ci95,budget_excess,budget_excess_ci95" : "") << "\n";
  for (const auto& r : s) {
    o << csv_field(r.scheme) << ',' << psnr_text(r.psnr_db) << ',' << r.episodes;
    for (const MeanCi* m : {&r.dc, &r.dc_after_warmup, &r.se_mm, &r.p95_mm, &r.max_mm})
      o << ',' << fmt("%.6f", m->mean) << ',' << fmt("%.6f", m->ci95);
    if (energy)
      for (const MeanCi* m : {&r.committed_dc, &r.budget_excess}) o << ',' << fmt("%.6f", m->mean) << ',' << fmt("%.6f", m->ci95);
    o << '\n';
  }
  return o.str();
}

void write_summary_csv(const std::string& path, const std::vector<SummaryRow>& s) { write_file_atomic(path, summary_csv(s)); }

std::string summary_table(const std::vector<SummaryRow>& s) {
  std::ostringstream o;
  char b[256];
  const bool energy = std::any_of(s.begin(), s.end(), [](const SummaryRow& r) { return r.energy; });
  if (energy) o << "energy view (average transmit power): d = the committed DC, excess = energy beyond the budget\n";
  std::snprintf(b, sizeof b, "%-24s %6s %4s %16s %16s %18s %10s", "scheme", "PSNR", "n", "DC (95% CI)", "DC no warm-up",
                "S_e mm (95% CI)", "p95 mm");
  o << b << (energy ? "        d   excess" : "") << "\n";
  for (const auto& r : s) {
    std::snprintf(b, sizeof b, "%-24s %6g %4lld %8.3f ± %-5.3f %8.3f ± %-5.3f %9.2f ± %-6.2f %10.2f", r.scheme.c_str(),
                  r.psnr_db, static_cast<long long>(r.episodes), r.dc.mean, r.dc.ci95, r.dc_after_warmup.mean,
                  r.dc_after_warmup.ci95, r.se_mm.mean, r.se_mm.ci95, r.p95_mm.mean);
    o << b;
    if (energy) {
      std::snprintf(b, sizeof b, " %8.3f %8.3f", r.committed_dc.mean, r.budget_excess.mean);
      o << b;
    }
    o << "\n";
  }
  return o.str();
}

// ---------------------------------------------------------------- tuning

std::vector<std::string> tuning_schemes(const std::string& base_spec, const std::string& param, const std::vector<double>& values) {
  if (param.empty()) throw Error("tune: give the parameter to sweep (e.g. k for deadband_hold)");
  if (values.empty()) throw Error("tune: give the values to sweep");
  std::vector<std::string> out;
  const char sep = base_spec.find(':') == std::string::npos ? ':' : ',';
  for (double v : values) out.push_back(base_spec + sep + param + "=" + fmt("%g", v));
  return out;
}

std::vector<TunePoint> tuning_curve(const std::vector<EvalRow>& rows, const std::string& base_spec, const std::string& param,
                                    const std::vector<double>& values) {
  const auto names = tuning_schemes(base_spec, param, values);
  std::vector<TunePoint> pts;
  for (size_t i = 0; i < names.size(); ++i) {
    std::vector<double> dc, se;
    std::map<double, std::pair<std::vector<double>, std::vector<double>>> per;
    for (const auto& r : rows)
      if (r.scheme == names[i]) {
        dc.push_back(r.dc);
        se.push_back(r.se_mm);
        per[r.psnr_db].first.push_back(r.dc);
        per[r.psnr_db].second.push_back(r.se_mm);
      }
    if (dc.empty()) continue;
    pts.push_back({names[i], values[i], std::nan(""), mean_ci(dc), mean_ci(se)});
    for (const auto& [p, v] : per) pts.push_back({names[i], values[i], p, mean_ci(v.first), mean_ci(v.second)});
  }
  return pts;
}

std::string tuning_csv(const std::vector<TunePoint>& pts, const std::string& param) {
  std::ostringstream o;
  o << "scheme,param,value,psnr_db,dc,dc_ci95,se_mm,se_ci95\n";
  for (const auto& p : pts)
    o << csv_field(p.scheme) << ',' << csv_field(param) << ',' << fmt("%g", p.value) << ',' << (std::isnan(p.psnr_db) ? "all" : psnr_text(p.psnr_db))
      << ',' << fmt("%.6f", p.dc.mean) << ',' << fmt("%.6f", p.dc.ci95) << ',' << fmt("%.6f", p.se_mm.mean) << ','
      << fmt("%.6f", p.se_mm.ci95) << '\n';
  return o.str();
}

}  // namespace isc3
