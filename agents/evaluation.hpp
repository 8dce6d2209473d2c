#pragma once
// The evaluation harness (docs/spec.md §4): every (scheme, PSNR, seed, trajectory) is one episode; one row
// each. A row depends only on its own four keys (and the config): the env seed is derived from the
// seed and the trajectory's name, so any split of the grid over threads, processes or MPI ranks gives
// the same rows. Schemes share the noise of a (seed, trajectory): a paired comparison.
//
//   EvalRequest req;  req.cfg = cfg;  req.schemes = {"case1", "kalman"};  req.psnr_db = {10, 30, 50};
//   req.trajectory_paths = expand_csv_paths({"data/test"});  req.seeds = 2;
//   auto res = run_evaluation(req);                   // rows in task order, unavailable schemes listed
//   write_results_csv("results.csv", res.rows);       // atomic
//   write_summary_csv("results.summary.csv", summarize(res.rows));
//
// The energy view (docs/env.md "The energy view"): with power (or cfg.channel.power_model) = "average" every
// episode runs with the average power model and commits to a duty cycle d before it starts. A Tx whose
// schedule depends on the slot alone (always, every S) commits to the DC of its schedule. Any other,
// with commit = "previous": for each (scheme, PSNR, trajectory) the seeds run in order, each episode
// committing to the DC of the one before it, the first to the DC of a preliminary episode (not a row:
// its own env seed, so its own segment and noise) that commits to cfg.channel.committed_dc; with
// commit = "fixed" every episode commits to cfg.channel.committed_dc. A row still depends only on the
// request and its own keys: the task that computes it runs the episodes before it (a process running
// several seeds of a chain runs the chain once).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/signal.hpp"
#include "core/trajectory.hpp"

namespace isc3 {

struct EvalRequest {
  Config cfg;
  std::vector<std::string> schemes;           // names for build_scheme (agents/schemes.hpp)
  std::vector<double> psnr_db;
  std::vector<std::string> trajectory_paths;  // CSV files (expand_csv_paths for directories)
  int seeds = 1;                              // seeds cfg.seed, cfg.seed + 1, ...
  int64_t slots = -1;                         // slots per episode: <0 [episode] length_slots, 0 whole file
  std::string models_dir;                     // empty: assets/models
  // Optional, empty or one entry per scheme: the scheme's own models directory (an empty entry:
  // models_dir) and its name in the rows and traces (an empty entry: the scheme as given). The sweep
  // evaluates each trained run this way ("hr-madrl" from its run directory as "hr-madrl/seed2").
  std::vector<std::string> scheme_models_dirs, scheme_labels;
  int threads = 1;
  bool skip_unavailable = true;               // learned schemes without files: listed, not run
  std::string trace_dir;                      // if set: per-slot traces of seed 0, trajectory 0 at trace_psnr_db
  double trace_psnr_db = 20;
  std::string power;                          // channel.power_model for every scheme; empty: cfg's
  std::string commit = "previous";            // the energy view's commitment: previous | fixed (above)
};

struct EvalRow {
  std::string scheme;
  double psnr_db = 0;
  uint64_t seed = 0;
  std::string trajectory;      // file stem
  int64_t slots = 0;
  double dc = 0;               // warm-up included
  double se_mm = 0, p95_mm = 0, max_mm = 0;   // after warm-up
  double dc_after_warmup = 0;
  bool fault = false;          // the physics faulted: the episode was cut
  double return_update = 0;    // Σ r_i, the update agent's hybrid reward over the episode (mm²)
  // The energy view only (energy = true; the last three columns of results.csv then):
  bool energy = false;
  double committed_dc = 0;     // d the episode's packets were powered for
  double snr_gain_db = 0;      // 10 lg(1 / max(d, floor)): a packet's SNR over the per-packet view
  double budget_excess = 0;    // max(0, dc / max(d, floor) - 1): energy spent beyond the budget, per budget
};

struct EvalTask {
  size_t scheme = 0, psnr = 0, seed = 0, trajectory = 0;
};

struct EvalResult {
  std::vector<EvalRow> rows;
  std::vector<std::string> unavailable;  // "scheme: reason"
  std::vector<std::string> schemes_run;
  double seconds = 0;
};

// (done, total) after each finished task; called from worker threads one at a time.
using EvalProgress = std::function<void(int64_t done, int64_t total)>;

// The tasks of a request in the canonical order (scheme, PSNR, seed, trajectory), each index fastest last.
std::vector<EvalTask> make_tasks(const EvalRequest& req, size_t num_schemes);
// Runs the tasks whose index i satisfies i % stride == offset (offset 0, stride 1: all) and returns
// their rows in task order. The MPI sweep gives each rank its own offset.
EvalResult run_evaluation(const EvalRequest& req, const EvalProgress& progress = {}, size_t offset = 0, size_t stride = 1);

// results.csv: scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm,dc_after_warmup,fault,return_update
// (a file without the last three columns reads with them 0), and in the energy view (rows with energy)
// committed_dc,snr_gain_db,budget_excess after them.
std::string results_csv_header(bool energy = false);
std::string format_row(const EvalRow& r);
std::string results_csv(const std::vector<EvalRow>& rows);
void write_results_csv(const std::string& path, const std::vector<EvalRow>& rows);
std::vector<EvalRow> read_results_csv(const std::string& path);
// The same from text; `origin` names it in messages (origin:line).
std::vector<EvalRow> parse_results_csv(const std::string& text, const std::string& origin);

// Mean and 95 % confidence interval (Student t, over the rows of a group).
struct MeanCi {
  double mean = 0, ci95 = 0;
  int64_t n = 0;
};
MeanCi mean_ci(const std::vector<double>& x);

struct SummaryRow {
  std::string scheme;
  double psnr_db = 0;
  int64_t episodes = 0;
  MeanCi dc, dc_after_warmup, se_mm, p95_mm, max_mm;
  bool energy = false;         // the rows are of the energy view: then also
  MeanCi committed_dc, budget_excess;
};
// Grouped by (scheme, PSNR), in the rows' first-appearance order.
std::vector<SummaryRow> summarize(const std::vector<EvalRow>& rows);
std::string summary_csv(const std::vector<SummaryRow>& s);
void write_summary_csv(const std::string& path, const std::vector<SummaryRow>& s);
std::string summary_table(const std::vector<SummaryRow>& s);  // fixed-width text for the terminal

// Tuning: the error-versus-DC curve of one baseline over a parameter, e.g. ("deadband_hold", "k",
// {0.005, 0.01, 0.02}) evaluates "deadband_hold:k=0.005", ... Each point averages over the request's
// PSNRs, seeds and trajectories (and per PSNR in per_psnr).
struct TunePoint {
  std::string scheme;
  double value = 0;
  double psnr_db = 0;    // NaN for the average over PSNRs
  MeanCi dc, se_mm;
};
std::vector<std::string> tuning_schemes(const std::string& base_spec, const std::string& param, const std::vector<double>& values);
std::vector<TunePoint> tuning_curve(const std::vector<EvalRow>& rows, const std::string& base_spec,
                                    const std::string& param, const std::vector<double>& values);
std::string tuning_csv(const std::vector<TunePoint>& pts, const std::string& param);

}  // namespace isc3
