// `isc3 demo`: the main job on built-in defaults, end to end:
//   1. generate an operator dataset (train/ and test/) and print its statistics, plot a trajectory;
//   2. load the trained models shipped in assets/models (learned schemes without files are listed);
//   3. evaluate every scheme over a PSNR grid on held-out test trajectories (results.csv, summary);
//   4. write the report (figures + report.md);
//   5. render a video of the proposed scheme (or Case 1 when its models are missing) at 20 dB.
#include <chrono>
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

}  // namespace

int demo(const Global& g, const DemoArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  const std::string out = a.out_dir;
  make_dirs(out);
  std::printf("isc3 demo: output in %s (seed %llu%s)\n", out.c_str(), static_cast<unsigned long long>(cfg.seed),
              a.quick ? ", quick" : "");

  // 1. Data.
  DatasetRequest req = DatasetRequest::from_config(cfg);
  req.seed = cfg.seed;
  if (a.quick) {
    req.train_samples = 2400;
    req.test_samples = 1200;
    req.trajectory_samples = 1200;
  } else {
    req.train_samples = 14400;
    req.test_samples = 7200;
    req.trajectory_samples = 2400;
  }
  const std::string data_dir = out + "/data";
  const DatasetSummary ds = generate_dataset(cfg, req, data_dir);
  std::printf("\n[1/5] data: %zu train + %zu test trajectories (%lld + %lld samples) in %.1f s -> %s\n", ds.train.size(),
              ds.test.size(), static_cast<long long>(req.train_samples), static_cast<long long>(req.test_samples),
              ds.seconds, data_dir.c_str());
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
  std::vector<std::string> schemes = a.quick ? std::vector<std::string>{"case1", "case2:s=3", "deadband_hold", "kalman", "hr-madrl"}
                                             : all_scheme_names();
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
  er.seeds = 1;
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

  // 4. Report.
  ReportArgs rr;
  rr.results = results;
  rr.out_dir = out + "/report";
  rr.models_dir = models;
  rr.traces_dir = er.trace_dir;
  try {
    const std::string md = make_report(rr);
    std::printf("\n[4/5] report -> %s\n", md.c_str());
  } catch (const Error& e) {
    std::printf("\n[4/5] report failed: %s\n", e.what());
  }

  // 5. Video of the proposed scheme at 20 dB on the first test trajectory.
  std::string scheme = "hr-madrl";
  bool have = false;
  for (const auto& s : runnable) have |= (s == scheme);
  if (!have) scheme = "case1";
  Trajectory traj = read_trajectory_csv(er.trajectory_paths.front());
  const size_t keep = a.quick ? 240 : 1200;  // 2 s or 10 s of motion
  if (traj.size() > keep) {
    traj.t_s.resize(keep);
    traj.pos_mm.resize(keep);
  }
  const SimulatedRun run = simulate_scheme(cfg, scheme, 20.0, traj, cfg.seed, models);
  RenderArgs ra;
  ra.out = out + "/demo.mp4";
  ra.scheme = scheme;
  if (a.quick) {
    ra.width = 320;
    ra.height = 240;
    ra.fps = 15;
  }
  std::printf("\n[5/5] video of %s at 20 dB (DC %.3f, S_e %.2f mm):\n", scheme.c_str(), run.summary.dc,
              run.summary.error.mean);
  render_slots(g, ra, run.series);
  RenderArgs still = ra;
  still.out = out + "/demo_last_frame.png";
  render_slots(g, still, run.series);

  std::printf("\nisc3 demo: done in %.1f s. Look at %s/report/report.md, %s/demo.mp4, %s/trajectory.png\n", since(t0),
              out.c_str(), out.c_str(), out.c_str());
  return 0;
}

}  // namespace isc3::cli
