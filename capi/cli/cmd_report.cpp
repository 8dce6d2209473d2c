// `isc3 report`: the paper's figures and a Markdown report from a results CSV
// (scripts/plot_results.py; docs/results.md).
#include <cstdio>
#include <filesystem>

#include "agents/evaluation.hpp"
#include "agents/schemes.hpp"
#include "capi/cli/commands.hpp"
#include "capi/cli/python_script.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3::cli {

namespace fs = std::filesystem;

std::string make_report(const ReportArgs& a) {
  if (!fs::is_regular_file(a.results)) throw Error("report: " + a.results + ": no such results file");
  read_results_csv(a.results);  // fails early with file:line on a bad file
  make_dirs(a.out_dir);
  std::string traces = a.traces_dir;
  if (traces.empty()) {
    const fs::path t = fs::path(a.results).parent_path() / "traces";
    if (fs::is_directory(t)) traces = t.string();
  }
  std::vector<std::string> args = {"--results", a.results, "--out", a.out_dir, "--models",
                                   a.models_dir.empty() ? default_models_dir() : a.models_dir};
  if (!traces.empty()) args.insert(args.end(), {"--traces", traces});
  if (!a.tuning.empty()) args.insert(args.end(), {"--tuning", a.tuning});
  if (!a.bound.empty()) args.insert(args.end(), {"--bound", a.bound});
  const ScriptRun run = run_python_script("plot_results.py", args);
  if (run.status != 0) throw Error("report: scripts/plot_results.py failed: " + run.output);
  return a.out_dir + "/report.md";
}

int report(const Global&, const ReportArgs& a) {
  std::printf("wrote %s\n", make_report(a).c_str());
  return 0;
}

}  // namespace isc3::cli
