// `isc3 eval`: the evaluation harness of agents/evaluation.hpp on the command line (docs/baselines.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "agents/evaluation.hpp"
#include "agents/sweep.hpp"
#include "capi/cli/commands.hpp"
#include "core/dataset.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"

namespace isc3::cli {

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

void print_eval_outputs(const EvalOutputs& o, const EvalResult& res, const std::string& tune_param) {
  std::printf("%s", summary_table(o.summary_rows).c_str());
  std::printf("wrote %s (%zu rows) and %s; %zu schemes, %.1f s\n", o.results.c_str(), res.rows.size(), o.summary.c_str(),
              res.schemes_run.size(), res.seconds);
  if (!o.tuning.empty()) {
    std::printf("error versus DC over %s (all PSNRs):\n", tune_param.c_str());
    for (const auto& t : o.tune_points)
      if (std::isnan(t.psnr_db))
        std::printf("  %s = %-8g DC %.3f  S_e %.2f mm\n", tune_param.c_str(), t.value, t.dc.mean, t.se_mm.mean);
    std::printf("wrote %s\n", o.tuning.c_str());
  }
  if (!o.seeds.empty()) {
    std::printf("over training seeds (mean and 95 %% interval over seeds):\n");
    for (const auto& r : o.seed_rows)
      std::printf("  %-24s %5g dB  %lld seeds  DC %.3f +- %.3f  S_e %.2f +- %.2f mm\n", r.group.c_str(), r.psnr_db,
                  (long long)r.dc.n, r.dc.mean, r.dc.ci95, r.se_mm.mean, r.se_mm.ci95);
    std::printf("wrote %s\n", o.seeds.c_str());
  }
  for (const auto& u : res.unavailable) std::fprintf(stderr, "isc3: unavailable: %s\n", u.c_str());
}

int eval(const Global& g, const EvalArgs& a) {
  EvalRequest req;
  req.cfg = g.load_config();
  if (a.seed) req.cfg.seed = *a.seed;
  std::vector<double> tune_values;
  if (!a.tune.empty()) {
    tune_values = parse_numbers(a.tune_values, "--values");
    req.schemes = tuning_schemes(a.tune, a.tune_param, tune_values);
  } else {
    req.schemes = expand_scheme_names(split_list(a.schemes));
  }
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
  req.power = a.power;
  req.commit = a.commit;
  std::unique_ptr<Progress> prog;
  const EvalResult res = run_evaluation(req, [&](int64_t done, int64_t total) {
    if (!prog) prog = std::make_unique<Progress>("eval", total, "episodes");
    prog->update(done);
  });
  if (prog) prog->finish();
  print_eval_outputs(write_eval_outputs(a.out, res.rows, a.tune, a.tune_param, tune_values), res, a.tune_param);
  return res.rows.empty() ? 1 : 0;
}

}  // namespace isc3::cli
