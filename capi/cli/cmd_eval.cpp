// `isc3 eval`, `isc3 report`, `isc3 sweep` (MPI) and `isc3 train scpc|semccc`, `isc3 baselines`:
// the evaluation harness of agents/evaluation.hpp on the command line (docs/baselines.md,
// docs/results.md, docs/cluster.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

#ifdef ISC3_HAVE_MPI
#include <mpi.h>
#endif

#include "agents/evaluation.hpp"
#include "agents/schemes.hpp"
#include "agents/scpc.hpp"
#include "agents/semccc.hpp"
#include "capi/cli/commands.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/progress.hpp"

namespace isc3::cli {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream ss(s);
  // Scheme parameters use commas too ("deadband_hold:k=0.1,thr=2"): a list item that is name=value
  // continues the previous scheme.
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    if (!out.empty() && item.find('=') != std::string::npos && item.find(':') == std::string::npos &&
        out.back().find(':') != std::string::npos)
      out.back() += "," + item;
    else
      out.push_back(item);
  }
  return out;
}

std::vector<double> parse_numbers(const std::string& s, const std::string& what) {
  std::vector<double> v;
  for (const auto& item : split_list(s)) {
    size_t used = 0;
    double d = 0;
    try {
      d = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(d)) throw Error(what + ": \"" + item + "\" is not a number");
    v.push_back(d);
  }
  if (v.empty()) throw Error(what + ": empty list");
  return v;
}

std::vector<std::string> expand_schemes(const std::vector<std::string>& names) {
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

std::string summary_path_for(const std::string& out) {
  fs::path p(out);
  return (p.parent_path() / (p.stem().string() + ".summary.csv")).string();
}

void ensure_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
}

void print_unavailable(const EvalResult& r) {
  for (const auto& u : r.unavailable) std::fprintf(stderr, "isc3: unavailable: %s\n", u.c_str());
}

// What eval and sweep share after the rows exist.
void finish(const EvalRequest& req, const EvalResult& res, const std::string& out, const std::string& tune,
            const std::string& tune_param, const std::vector<double>& tune_values) {
  ensure_parent(out);
  write_results_csv(out, res.rows);
  const auto sum = summarize(res.rows);
  write_summary_csv(summary_path_for(out), sum);
  std::printf("%s", summary_table(sum).c_str());
  std::printf("wrote %s (%zu rows) and %s; %zu schemes x %zu PSNR x %d seeds x %zu trajectories, %.1f s\n", out.c_str(),
              res.rows.size(), summary_path_for(out).c_str(), res.schemes_run.size(), req.psnr_db.size(), req.seeds,
              req.trajectory_paths.size(), res.seconds);
  if (!tune.empty()) {
    const auto pts = tuning_curve(res.rows, tune, tune_param, tune_values);
    fs::path p(out);
    const std::string cpath = (p.parent_path() / (p.stem().string() + ".tuning.csv")).string();
    write_file_atomic(cpath, tuning_csv(pts, tune_param));
    std::printf("error versus DC of %s over %s (all PSNRs):\n", tune.c_str(), tune_param.c_str());
    for (const auto& t : pts)
      if (std::isnan(t.psnr_db))
        std::printf("  %s = %-8g DC %.3f  S_e %.2f mm\n", tune_param.c_str(), t.value, t.dc.mean, t.se_mm.mean);
    std::printf("wrote %s\n", cpath.c_str());
  }
  print_unavailable(res);
}

EvalRequest request_from(const Global& g, const EvalArgs& a, std::vector<std::string> schemes) {
  EvalRequest req;
  req.cfg = g.load_config();
  if (a.seed) req.cfg.seed = *a.seed;
  req.schemes = std::move(schemes);
  req.psnr_db = parse_numbers(a.psnr, "--psnr");
  if (a.trajectories.empty()) throw Error("eval: give --trajectories FILES_OR_DIR (e.g. the test/ split of isc3 data generate)");
  req.trajectory_paths = expand_csv_paths(a.trajectories);
  if (req.trajectory_paths.empty()) throw Error("eval: no .csv trajectory files in the given --trajectories");
  req.seeds = a.seeds;
  req.slots = a.slots;
  req.models_dir = a.models_dir;
  req.threads = a.threads;
  req.skip_unavailable = !a.strict;
  req.trace_dir = a.traces_dir;
  req.trace_psnr_db = a.trace_psnr;
  return req;
}

}  // namespace

int eval(const Global& g, const EvalArgs& a) {
  std::vector<std::string> schemes;
  std::vector<double> tune_values;
  if (!a.tune.empty()) {
    tune_values = parse_numbers(a.tune_values, "--values");
    schemes = tuning_schemes(a.tune, a.tune_param, tune_values);
  } else {
    schemes = expand_schemes(split_list(a.schemes));
  }
  EvalRequest req = request_from(g, a, schemes);
  std::unique_ptr<Progress> prog;
  const EvalResult res = run_evaluation(req, [&](int64_t done, int64_t total) {
    if (!prog) prog = std::make_unique<Progress>("eval", total, "episodes");
    prog->update(done);
  });
  if (prog) prog->finish();
  finish(req, res, a.out, a.tune, a.tune_param, tune_values);
  return res.rows.empty() ? 1 : 0;
}

int report(const Global&, const ReportArgs& a) {
  ReportRequest r;
  r.results_csv = a.results;
  r.out_dir = a.out_dir;
  r.models_dir = a.models_dir;
  r.traces_dir = a.traces_dir;
  r.tuning_csv = a.tuning;
  const std::string md = write_report(r);
  std::printf("wrote %s\n", md.c_str());
  return 0;
}

int baselines_list() {
  std::printf("%-14s %-10s %-8s %-22s %s\n", "scheme", "family", "learned", "parameters", "description");
  for (const auto& s : scheme_catalog())
    std::printf("%-14s %-10s %-8s %-22s %s\n", s.name.c_str(), s.family.c_str(), s.learned ? "yes" : "no", s.params.c_str(),
                s.description.c_str());
  return 0;
}

int train_baseline(const Global& g, const TrainBaselineArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  const auto train = load_dataset_split(a.data_dir, "train");
  if (train.empty()) throw Error("train " + a.scheme + ": " + a.data_dir + " has no training trajectories");
  ensure_parent(a.out);
  fs::path card = fs::path(a.out);
  card.replace_extension(".md");
  std::ostringstream md;
  if (a.scheme == "scpc") {
    ScpcTrainOptions opt;
    opt.seed = cfg.seed;
    Progress prog("train scpc", int64_t(opt.psnr_db.size()), "bins");
    const ScpcModel m = train_scpc(cfg, train, opt, [&](int d, int) { prog.update(d); });
    prog.finish();
    m.save(a.out);
    md << "# SCPC model (" << fs::path(a.out).filename().string() << ")\n\n"
       << "After Meng et al., JSAC 2023 (sampling, communication and prediction co-design); see docs/baselines.md.\n\n"
       << "- Data: " << a.data_dir << " (train split, " << train.size() << " trajectories)\n"
       << "- Command: `isc3 train scpc --data " << a.data_dir << " --out " << a.out << " --seed " << cfg.seed << "`\n"
       << "- " << m.note << "\n- Objective: the largest sampling interval S whose reconstruction error (mm, Rx value vs sensed"
       << " target, no robot) is within " << int(opt.slack * 100) << " % of the best (S, H) of the PSNR bin.\n\n"
       << "| PSNR dB | S (slots) | H (slots) | AR coefficients | reconstruction error mm |\n|---|---|---|---|---|\n";
    for (const auto& b : m.bins) {
      md << "| " << b.psnr_db << " | " << b.interval_slots << " | " << b.horizon_slots << " | ";
      for (size_t i = 0; i < b.ar.size(); ++i) md << (i ? ", " : "") << std::round(b.ar[i] * 1000) / 1000;
      md << " | " << std::round(b.recon_error_mm * 100) / 100 << " |\n";
      std::printf("PSNR %4g dB: S = %2ld, H = %3ld, reconstruction error %.2f mm\n", b.psnr_db, b.interval_slots, b.horizon_slots,
                  b.recon_error_mm);
    }
  } else if (a.scheme == "semccc") {
    SemcccTrainOptions opt;
    opt.seed = cfg.seed;
    if (a.steps) opt.steps = int(*a.steps);
    Progress prog("train semccc", opt.steps, "steps");
    SemcccTrainResult r = train_semccc(cfg, train, opt, [&](int s, int, double loss) {
      prog.update(s, "loss " + std::to_string(loss));
    });
    prog.finish();
    r.model.save(a.out);
    md << "# SemCCC Koopman autoencoder (" << fs::path(a.out).filename().string() << ")\n\n"
       << "After Girgis et al., 2024 (semantic communication and control co-design); see docs/baselines.md.\n\n"
       << "- Data: " << a.data_dir << " (train split, " << train.size() << " trajectories)\n"
       << "- Command: `isc3 train semccc --data " << a.data_dir << " --out " << a.out << " --seed " << cfg.seed << "`\n"
       << "- Architecture: window " << opt.window << " velocities -> tanh " << opt.hidden << " -> latent " << opt.latent
       << " (linear), Koopman K " << opt.latent << "x" << opt.latent << ", linear decoder to 3 velocities; rollout "
       << opt.rollout << " slots\n- Training: Adam lr " << opt.lr << ", " << opt.steps << " steps of " << opt.batch
       << " windows, status noise PSNR uniform " << opt.psnr_lo_db << "-" << opt.psnr_hi_db << " dB on "
       << int((1 - opt.clean_fraction) * 100) << " % of windows\n"
       << "- Result: " << r.model.note << "\n- Loss every 100 steps: ";
    for (size_t i = 0; i < r.loss_curve.size(); i += std::max<size_t>(1, r.loss_curve.size() / 10)) md << r.loss_curve[i] << " ";
    md << "\n";
    std::printf("semccc: %s\n", r.model.note.c_str());
  } else {
    throw Error("train: unknown baseline \"" + a.scheme + "\" (scpc or semccc)");
  }
  write_file_atomic(card.string(), md.str());
  std::printf("wrote %s and %s\n", a.out.c_str(), card.string().c_str());
  return 0;
}

// ---------------------------------------------------------------- sweep

namespace {

struct SweepFile {
  EvalArgs args;
  std::string config_path;
  std::vector<std::string> schemes;
  std::string tune, tune_param;
  std::vector<double> tune_values;
};

SweepFile read_sweep(const std::string& path) {
  toml::table t;
  try {
    t = toml::parse_file(path);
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
                  "\" (known: config, schemes, psnr_db, trajectories, seeds, slots, models, out, threads, seed, traces, trace_psnr, [tune])");
  SweepFile s;
  const fs::path base = fs::path(path).parent_path();
  auto rel = [&](const std::string& p) { return (p.empty() || fs::path(p).is_absolute()) ? p : (base / p).string(); };
  auto strings = [&](const char* key) {
    std::vector<std::string> v;
    if (auto* a = t[key].as_array()) {
      for (auto& e : *a) {
        if (!e.is_string()) throw Error(path + ": " + key + " must be a list of strings");
        v.push_back(*e.value<std::string>());
      }
    } else if (auto str = t[key].value<std::string>()) {
      v.push_back(*str);
    }
    return v;
  };
  s.config_path = rel(t["config"].value_or(std::string()));
  s.schemes = expand_schemes(strings("schemes"));
  std::string psnr;
  if (auto* a = t["psnr_db"].as_array()) {
    for (auto& e : *a) {
      auto d = e.value<double>();
      if (!d) throw Error(path + ": psnr_db must be a list of numbers");
      psnr += (psnr.empty() ? "" : ",") + std::to_string(*d);
    }
  }
  if (psnr.empty()) throw Error(path + ": psnr_db = [...] is required");
  s.args.psnr = psnr;
  for (const auto& tr : strings("trajectories")) s.args.trajectories.push_back(rel(tr));
  const int64_t seeds = t["seeds"].value_or(int64_t{1});
  if (seeds < 1 || seeds > 100000) throw Error(path + ": seeds must be in [1, 100000]");
  s.args.seeds = int(seeds);
  s.args.slots = t["slots"].value_or(int64_t{-1});
  s.args.models_dir = rel(t["models"].value_or(std::string()));
  s.args.out = rel(t["out"].value_or(std::string("results.csv")));
  s.args.threads = int(t["threads"].value_or(int64_t{1}));
  if (auto sd = t["seed"].value<int64_t>()) s.args.seed = uint64_t(*sd);
  s.args.traces_dir = rel(t["traces"].value_or(std::string()));
  s.args.trace_psnr = t["trace_psnr"].value_or(20.0);
  if (auto* tune = t["tune"].as_table()) {
    s.tune = (*tune)["scheme"].value_or(std::string());
    s.tune_param = (*tune)["param"].value_or(std::string());
    if (auto* vals = (*tune)["values"].as_array())
      for (auto& e : *vals)
        if (auto d = e.value<double>()) s.tune_values.push_back(*d);
    if (s.tune.empty() || s.tune_param.empty() || s.tune_values.empty())
      throw Error(path + ": [tune] needs scheme, param and values");
    for (const auto& n : tuning_schemes(s.tune, s.tune_param, s.tune_values)) s.schemes.push_back(n);
  }
  if (s.schemes.empty()) throw Error(path + ": schemes = [...] (or a [tune] table) is required");
  return s;
}

}  // namespace

int sweep(const Global& g0, const std::string& sweep_path) {
  const SweepFile sf = read_sweep(sweep_path);
  Global g = g0;
  if (!sf.config_path.empty()) g.config_path = sf.config_path;
  int rank = 0, size = 1;
#ifdef ISC3_HAVE_MPI
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#endif
  std::string error;
  EvalRequest req;
  EvalResult res;
  try {
    req = request_from(g, sf.args, sf.schemes);
    if (rank != 0) req.trace_dir.clear();  // traces: rank 0 would need all tasks; only its own are written
    std::unique_ptr<Progress> prog;
    res = run_evaluation(req, [&](int64_t done, int64_t total) {
      if (rank != 0) return;
      if (!prog) prog = std::make_unique<Progress>("sweep rank 0/" + std::to_string(size), total, "episodes");
      prog->update(done);
    }, size_t(rank), size_t(size));
    if (prog) prog->finish();
  } catch (const std::exception& e) {
    error = e.what();
  }
#ifdef ISC3_HAVE_MPI
  // Gather every rank's rows (CSV lines; a leading '!' carries a rank's error) on rank 0.
  std::string mine;
  if (!error.empty()) mine = "!" + error + "\n";
  else
    for (const auto& r : res.rows) mine += format_row(r) + "\n";
  int len = int(mine.size());
  std::vector<int> lens(static_cast<size_t>(size)), offs(static_cast<size_t>(size));
  MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank == 0) {
    int total = 0;
    for (int i = 0; i < size; ++i) offs[size_t(i)] = total, total += lens[size_t(i)];
    all.resize(size_t(total));
  }
  MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(), offs.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  int rc = 0;
  if (rank == 0) {
    // Rank r ran tasks r, r + size, ...: interleave back into task order.
    std::vector<std::vector<std::string>> per(static_cast<size_t>(size));
    for (int i = 0; i < size; ++i) {
      std::istringstream in(all.substr(size_t(offs[size_t(i)]), size_t(lens[size_t(i)])));
      std::string line;
      while (std::getline(in, line))
        if (!line.empty()) {
          if (line[0] == '!') {
            if (error.empty()) error = "rank " + std::to_string(i) + ": " + line.substr(1);
          } else {
            per[size_t(i)].push_back(line);
          }
        }
    }
    if (error.empty()) {
      std::string csv = results_csv_header() + "\n";
      size_t n = 0;
      for (const auto& p : per) n += p.size();
      std::vector<size_t> next(size_t(size), 0);
      for (size_t i = 0; i < n; ++i) {
        const size_t r = i % size_t(size), k = i / size_t(size);
        if (k >= per[r].size()) {
          error = "sweep: rank " + std::to_string(r) + " returned too few rows";
          break;
        }
        csv += per[r][k] + "\n";
      }
      if (error.empty()) {
        ensure_parent(sf.args.out);
        write_file_atomic(sf.args.out, csv);
        const auto rows = read_results_csv(sf.args.out);
        const auto sum = summarize(rows);
        write_summary_csv(summary_path_for(sf.args.out), sum);
        std::printf("%s", summary_table(sum).c_str());
        std::printf("wrote %s (%zu rows from %d ranks) and %s\n", sf.args.out.c_str(), rows.size(), size,
                    summary_path_for(sf.args.out).c_str());
        if (!sf.tune.empty()) {
          fs::path p(sf.args.out);
          const std::string cpath = (p.parent_path() / (p.stem().string() + ".tuning.csv")).string();
          write_file_atomic(cpath, tuning_csv(tuning_curve(rows, sf.tune, sf.tune_param, sf.tune_values), sf.tune_param));
          std::printf("wrote %s\n", cpath.c_str());
        }
        print_unavailable(res);
      }
    }
    if (!error.empty()) {
      std::fprintf(stderr, "isc3: %s\n", error.c_str());
      rc = 1;
    }
  }
  MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
#else
  if (!error.empty()) throw Error(error);
  finish(req, res, sf.args.out, sf.tune, sf.tune_param, sf.tune_values);
  return 0;
#endif
}

}  // namespace isc3::cli
