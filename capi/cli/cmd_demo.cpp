// `isc3 demo`: the main job on built-in defaults, end to end:
//   1. generate the operator dataset (train/, val/ and test/, the project's default) and print its
//      statistics, plot a trajectory;
//   2. load the trained models shipped in assets/models (learned schemes without files are listed);
//   3. evaluate every scheme over a PSNR grid on the test trajectories (results.csv, summary), and the
//      every-s-th schedule with the gain schedule over s (results.tuning.csv, the frontier's curve);
//   4. write the report (figures + report.md);
//   5. the operating points: the shipped rate point hr-madrl-dc15 at 20 dB and the rate point with the
//      lowest error at 40 dB, each beside Case 1 and Case 1 with the gain schedule, on one test
//      trajectory, as a video of six panels (docs/render.md), a path figure and a note with the numbers.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "agents/evaluation.hpp"
#include "agents/schemes.hpp"
#include "capi/cli/cmd_render.hpp"
#include "capi/cli/commands.hpp"
#include "capi/cli/python_script.hpp"
#include "capi/cli/simulate.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/progress.hpp"

namespace isc3::cli {
namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

// The pen's extent: over the whole run (x and y) and the median over 1 s windows of the larger side
// (about the size of what is written in a second: a letter or two).
void pen_extent(const SlotSeries& s, double slot_hz, Eigen::Vector2d& whole, double& per_second) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const auto& p : s.pen_mm) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  whole = hi - lo;
  std::vector<double> sides;
  const size_t w = std::max<size_t>(2, size_t(std::lround(slot_hz)));
  for (size_t i = 0; i + w <= s.size(); i += w / 2) {
    Eigen::Vector2d l = Eigen::Vector2d::Constant(1e300), h = -l;
    for (size_t j = i; j < i + w; ++j) l = l.cwiseMin(s.pen_mm[j].head<2>()), h = h.cwiseMax(s.pen_mm[j].head<2>());
    sides.push_back((h - l).maxCoeff());
  }
  std::sort(sides.begin(), sides.end());
  per_second = sides.empty() ? whole.maxCoeff() : sides[sides.size() / 2];
}

// The evaluation's row of a scheme at a PSNR, or null.
const SummaryRow* summary_row(const std::vector<SummaryRow>& summary, const std::string& scheme, double db) {
  for (const SummaryRow& r : summary)
    if (r.scheme == scheme && std::abs(r.psnr_db - db) < 1e-9) return &r;
  return nullptr;
}

// operating_points.md: the demo's runs, and from the evaluation the rows they are compared on.
std::string operating_points_note(const std::vector<SimulatedRun>& runs, const std::vector<std::string>& names,
                                  const std::vector<double>& run_db, const std::vector<SummaryRow>& summary,
                                  double slot_hz, size_t trajectories, int seeds) {
  Eigen::Vector2d whole;
  double per_second = 0;
  pen_extent(runs.front().series, slot_hz, whole, per_second);
  const double sigma20 = runs.front().series.noise_sigma_mm.front();
  std::string md = "# Operating points of the demo\n\n";
  md += fmt("One test trajectory, the first %.1f s, one seed; the video `demo.mp4` and the figure `paths.png` show "
            "these runs.\n\n", double(runs.front().series.size()) / slot_hz);
  md += "| scheme | PSNR (dB) | channel noise σ per axis (mm) | DC | S_e (mm) | p95 (mm) |\n|---|---|---|---|---|---|\n";
  for (size_t k = 0; k < runs.size(); ++k)
    md += "| " + names[k] + fmt(" | %.0f | %.1f | %.3f | %.1f", run_db[k], runs[k].series.noise_sigma_mm.front(),
                                runs[k].summary.dc, runs[k].summary.error.mean) +
          fmt(" | %.1f |\n", runs[k].summary.error.p95);
  md += fmt("\nThe pen's path spans %.0f x %.0f mm (x by y) in these seconds; what it writes in one second spans "
            "%.0f mm (median over 1 s windows).", whole.x(), whole.y(), per_second);
  md += fmt(" At %.0f dB every received sample carries noise of σ = %.1f mm per axis, %.0f mm from the pen on average "
            "(√3 σ in 3-D): ", run_db.front(), sigma20, std::sqrt(3.0) * sigma20);
  md += sigma20 > per_second ? "**the noise is larger than the letters**, so no receiver can draw them from a few samples, and "
                               "the hand's path is not the pen's at any duty cycle: it wanders around the pen by about S_e.\n"
                             : "the noise is smaller than the letters.\n";
  md += "\nFrom the evaluation (`results.csv`: " + std::to_string(trajectories) + " test trajectories x " +
        std::to_string(seeds) + " seeds per row; S_e ± its 95 % interval, and the interval as a share of the mean), "
        "the runs' schemes beside the paper's configuration (`hr-madrl`), the Kalman receiver with the schedule, and "
        "what a scheme gets when every sample arrives without noise (`noise_free`):\n\n";
  md += "| scheme | PSNR (dB) | DC | S_e (mm) | interval / mean |\n|---|---|---|---|---|\n";
  std::vector<std::pair<std::string, double>> rows;
  for (size_t k = 0; k < runs.size(); ++k) rows.emplace_back(names[k], run_db[k]);
  for (const double db : {run_db.front(), run_db.back()})
    for (const char* s : {"hr-madrl", "kalman:sched=1", "noise_free"}) rows.emplace_back(s, db);
  for (const auto& [want, db] : rows)
    if (const SummaryRow* r = summary_row(summary, want, db))
      md += "| " + r->scheme + fmt(" | %.0f | %.3f | %.1f ± %.1f", db, r->dc.mean, r->se_mm.mean, r->se_mm.ci95) +
            fmt(" | %.0f %% |\n", r->se_mm.mean > 0 ? 100 * r->se_mm.ci95 / r->se_mm.mean : 0.0);
  md += "\nThe shipped models, how they were chosen on val/ and their figures on test/: docs/shipped.md.\n";
  return md;
}

}  // namespace

int demo(const Global& g, const DemoArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  const std::string out = a.out_dir;
  make_dirs(out);
  std::printf("isc3 demo: output in %s (seed %llu%s)\n", out.c_str(), static_cast<unsigned long long>(cfg.seed),
              a.quick ? ", quick" : "");

  // 1. Data: the project's default dataset (its test/ split is the one the model cards report on).
  DatasetRequest req = DatasetRequest::from_config(cfg);
  req.seed = cfg.seed;
  if (a.quick) {
    req.train_samples = 2400;
    req.val_samples = 0;
    req.test_samples = 1200;
    req.trajectory_samples = 1200;
  }
  const std::string data_dir = out + "/data";
  const DatasetSummary ds = generate_dataset(cfg, req, data_dir);
  std::printf("\n[1/5] data: %zu train + %zu val + %zu test trajectories (%lld + %lld + %lld samples) in %.1f s -> %s\n",
              ds.train.size(), ds.val.size(), ds.test.size(), static_cast<long long>(req.train_samples),
              static_cast<long long>(req.val_samples), static_cast<long long>(req.test_samples), ds.seconds, data_dir.c_str());
  std::printf("%s\n%s\n%s\n", stats_table_header().c_str(), stats_table_row("train", ds.train_stats).c_str(),
              stats_table_row("test", ds.test_stats).c_str());
  if (!ds.test.empty()) {
    const std::string png = out + "/trajectory.png";
    try {
      const ScriptRun r = run_python_script("plot_trajectory.py", {data_dir + "/" + ds.test.front().file, "--out", png, "--seconds", "10"});
      if (r.status != 0) throw Error(r.output);
      std::printf("      trajectory plot -> %s\n", png.c_str());
    } catch (const Error& e) {
      std::printf("      trajectory plot failed: %s\n", e.what());
    }
  }

  // 2. Models.
  const std::string models = default_models_dir();
  std::vector<std::string> schemes =
      a.quick ? std::vector<std::string>{"case1", "case1:sched=1", "kalman:sched=1", "noise_free", "hr-madrl", "hr-madrl-dc15"}
              : all_scheme_names();
  if (!a.quick)
    for (const char* s : {"case1:sched=1", "kalman:sched=1"}) schemes.push_back(s);
  std::printf("\n[2/5] models from %s:\n", models.c_str());
  std::vector<std::string> runnable;
  for (const auto& s : schemes) {
    try {
      const SchemeBuild b = build_scheme(s, cfg, models);
      runnable.push_back(s);
      std::printf("      %-24s %s\n", s.c_str(), b.description.c_str());
    } catch (const SchemeUnavailable& e) {
      std::printf("      %-24s unavailable: %s\n", s.c_str(), e.what());
    }
  }

  // 3. Evaluation.
  EvalRequest er;
  er.cfg = cfg;
  er.schemes = runnable;
  er.psnr_db = a.quick ? std::vector<double>{20, 40} : std::vector<double>{10, 20, 30, 40, 50};
  for (const auto& f : ds.test) er.trajectory_paths.push_back(data_dir + "/" + f.file);
  if (a.quick && er.trajectory_paths.size() > 1) er.trajectory_paths.resize(1);
  er.seeds = a.quick ? 1 : 2;
  er.slots = a.quick ? 300 : 1200;
  er.models_dir = models;
  er.threads = 2;
  er.trace_dir = out + "/traces";
  er.trace_psnr_db = 20;
  const int64_t total = int64_t(er.schemes.size() * er.psnr_db.size() * er.trajectory_paths.size()) * er.seeds;
  std::printf("\n[3/5] evaluation: %zu schemes x %zu PSNRs x %zu trajectories x %d seed(s) = %lld episodes of %lld slots\n",
              er.schemes.size(), er.psnr_db.size(), er.trajectory_paths.size(), er.seeds, static_cast<long long>(total),
              static_cast<long long>(er.slots));
  Progress prog("      eval", total, "episodes");
  const EvalResult res = run_evaluation(er, [&](int64_t d, int64_t) { prog.update(d); });
  prog.finish();
  const std::string results = out + "/results.csv";
  write_results_csv(results, res.rows);
  const auto summary = summarize(res.rows);
  write_summary_csv(out + "/summary.csv", summary);
  std::printf("%s      -> %s, %s/summary.csv (%.1f s)\n", summary_table(summary).c_str(), results.c_str(), out.c_str(),
              res.seconds);
  // The frontier's curve: every s-th sample with the SFR and the gain schedule, over s (one seed).
  std::string tuning;
  if (!a.quick) {
    const std::string base = "every_s_sfr:sched=1";
    const std::vector<double> s_values = {1, 2, 3, 4, 6, 8, 10, 14};
    EvalRequest tr = er;
    tr.schemes = tuning_schemes(base, "s", s_values);
    tr.seeds = 1;
    tr.trace_dir.clear();
    Progress tprog("      tuning", int64_t(tr.schemes.size() * tr.psnr_db.size() * tr.trajectory_paths.size()), "episodes");
    const EvalResult tres = run_evaluation(tr, [&](int64_t d, int64_t) { tprog.update(d); });
    tprog.finish();
    tuning = out + "/results.tuning.csv";
    write_file_atomic(tuning, tuning_csv(tuning_curve(tres.rows, base, "s", s_values), "s"));
    std::printf("      %s over s -> %s (%.1f s)\n", base.c_str(), tuning.c_str(), tres.seconds);
  }

  // 4. Report.
  ReportArgs rr;
  rr.results = results;
  rr.out_dir = out + "/report";
  rr.models_dir = models;
  rr.traces_dir = er.trace_dir;
  rr.tuning = tuning;
  try {
    const std::string md = make_report(rr);
    std::printf("\n[4/5] report -> %s\n", md.c_str());
  } catch (const Error& e) {
    std::printf("\n[4/5] report failed: %s\n", e.what());
  }

  // 5. The operating points: at 20 dB the shipped rate point hr-madrl-dc15, at 40 dB the rate point with
  //    the lowest S_e there, each beside Case 1 and Case 1 with the schedule (the paper's hr-madrl and
  //    Case 1 when the shipped models are missing), on the first test trajectory: a video of the runs (arm
  //    views and top views of the writing), their path figure and a note.
  const auto runnable_has = [&](const std::string& s) { return std::find(runnable.begin(), runnable.end(), s) != runnable.end(); };
  const auto se_at = [&](const std::string& s, double db) {
    const SummaryRow* r = summary_row(summary, s, db);
    return r ? r->se_mm.mean : 1e300;
  };
  std::string at40 = "hr-madrl-dc15";
  for (const char* s : {"hr-madrl-dc30", "hr-madrl-dc50"})
    if (runnable_has(s) && se_at(s, 40) < se_at(at40, 40)) at40 = s;
  std::vector<std::pair<std::string, double>> shown;  // (scheme, PSNR), three per row
  for (const auto& [lead, db] : {std::pair{std::string("hr-madrl-dc15"), 20.0}, std::pair{at40, 40.0}}) {
    const std::string first = runnable_has(lead) ? lead : runnable_has("hr-madrl") ? "hr-madrl" : "";
    if (!first.empty()) shown.emplace_back(first, db);
    shown.emplace_back("case1", db);
    if (runnable_has("case1:sched=1")) shown.emplace_back("case1:sched=1", db);
  }
  const int per_row = int(shown.size() / 2);
  Trajectory traj = read_trajectory_csv(er.trajectory_paths.front());
  const size_t keep = a.quick ? 360 : 1200;  // 3 s or 10 s of motion
  if (traj.size() > keep) {
    traj.t_s.resize(keep);
    traj.pos_mm.resize(keep);
  }
  std::vector<SimulatedRun> runs;
  std::vector<std::string> names;
  std::vector<double> run_db;
  make_dirs(out + "/runs");
  std::vector<std::string> plot_args = {"--runs"};
  for (const auto& [s, db] : shown) {
    runs.push_back(simulate_scheme(cfg, s, db, traj, cfg.seed, models));
    names.push_back(s);
    run_db.push_back(db);
    char file[160];
    std::snprintf(file, sizeof file, "%s/runs/%s_%gdB.csv", out.c_str(), s.c_str(), db);
    write_run_csv(file, runs.back().series, cfg.time.slot_hz);
    plot_args.push_back(file);
  }
  std::vector<PanelRun> panels;
  for (size_t k = 0; k < runs.size(); ++k) panels.push_back({&runs[k].series, names[k]});
  std::printf("\n[5/5] operating points on %s, first %.1f s:\n", er.trajectory_paths.front().c_str(),
              double(runs.front().series.size()) / cfg.time.slot_hz);
  for (size_t k = 0; k < runs.size(); ++k)
    std::printf("      %-14s %4.0f dB  noise sigma %5.1f mm  DC %.3f  S_e %6.2f mm\n", names[k].c_str(), run_db[k],
                runs[k].series.noise_sigma_mm.front(), runs[k].summary.dc, runs[k].summary.error.mean);
  const std::string note = out + "/operating_points.md";
  write_file_atomic(note, operating_points_note(runs, names, run_db, summary, cfg.time.slot_hz, er.trajectory_paths.size(),
                                                er.seeds));
  std::printf("      note -> %s\n", note.c_str());
  try {
    plot_args.insert(plot_args.end(), {"--out", out + "/paths.png"});
    const ScriptRun r = run_python_script("plot_trajectory.py", plot_args);
    if (r.status != 0) throw Error(r.output);
    std::printf("      path figure -> %s/paths.png\n", out.c_str());
  } catch (const Error& e) {
    std::printf("      path figure failed: %s\n", e.what());
  }
  RenderArgs ra;
  ra.out = out + "/demo.mp4";
  ra.width = ra.height = a.quick ? 240 : 320;  // per panel: an arm view and a top view, each square
  ra.fps = a.quick ? 15 : 30;
  render_panels(g, ra, panels, per_row);
  RenderArgs still = ra;
  still.out = out + "/demo_last_frame.png";
  render_panels(g, still, panels, per_row);

  std::printf("\nisc3 demo: done in %.1f s. Look at %s/report/report.md, %s/demo.mp4, %s/paths.png, %s/operating_points.md\n",
              since(t0), out.c_str(), out.c_str(), out.c_str(), out.c_str());
  return 0;
}

}  // namespace isc3::cli
