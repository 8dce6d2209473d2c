#pragma once
// `isc3 sweep`: an evaluation grid from a TOML file, dealt across processes (MPI ranks) so that rank
// r of n runs the tasks r, r + n, ... of the grid (agents/evaluation.hpp: any split gives the same
// rows). Ranks exchange plain text; the transport (MPI) is the CLI's, the merge is here. Docs:
// docs/cluster.md.
//
//   config = "eval.toml"          # optional: the run's configuration
//   schemes = ["case1", "kalman", "all"]
//   psnr_db = [10, 20, 30]
//   trajectories = ["data/test"]
//   seeds = 2   slots = 1200   models = "assets/models"   out = "results.csv"   threads = 1
//   seed = 1    traces = "traces"   trace_psnr = 20
//   [tune]  scheme = "deadband_hold"  param = "k"  values = [0.01, 0.02]
// Relative paths are relative to the sweep file.
#include <string>
#include <vector>

#include "agents/evaluation.hpp"

namespace isc3 {

struct SweepSpec {
  std::string config_path;   // empty: the caller's configuration
  EvalRequest request;       // everything but request.cfg, which the caller loads (config_path)
  bool has_seed = false;     // the file sets `seed` (then request.cfg.seed = seed after loading)
  uint64_t seed = 0;
  std::string out = "results.csv";
  std::string tune, tune_param;
  std::vector<double> tune_values;
};
// Throws isc3::Error naming the file, the line and the key.
SweepSpec read_sweep_file(const std::string& path);

// "all" expands to every scheme of the catalogue (agents/schemes.hpp).
std::vector<std::string> expand_scheme_names(const std::vector<std::string>& names);

// One rank's rows as text for rank 0 (a CSV line per row; a failed rank sends "!" and its message).
std::string rank_payload(const std::vector<EvalRow>& rows, const std::string& error);
// Rank 0: every rank's payload, in rank order, back into the grid's task order. Throws with the first
// failed rank's message, or if a rank returned too few rows.
std::vector<EvalRow> merge_rank_payloads(const std::vector<std::string>& payloads);

// What eval and sweep write once the rows exist: <out>, <stem>.summary.csv and, when tuning,
// <stem>.tuning.csv (each atomic).
struct EvalOutputs {
  std::string results, summary, tuning;  // paths (tuning empty unless tuned)
  std::vector<SummaryRow> summary_rows;
  std::vector<TunePoint> tune_points;
};
EvalOutputs write_eval_outputs(const std::string& out, const std::vector<EvalRow>& rows, const std::string& tune = "",
                               const std::string& tune_param = "", const std::vector<double>& tune_values = {});

}  // namespace isc3
