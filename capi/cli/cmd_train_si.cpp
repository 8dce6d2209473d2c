// `isc3 train sfe` and `isc3 train sfr`: the semantic modules (agents/sfe_mine, agents/sfr_lstm).
// Each run writes the model file, its checkpoint (removed when the run finishes), the loss curve CSV
// and, with --plot, a PNG of it (scripts/plot_training.py, /usr/bin/python3 + matplotlib).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "agents/semantic_models.hpp"
#include "agents/sfe_mine.hpp"
#include "agents/sfr_lstm.hpp"
#include "capi/cli/commands.hpp"
#include "capi/cli/python_script.hpp"
#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3::cli {

namespace {

// scripts/plot_training.py (capi/cli/python_script.hpp); a failed plot is a note, not a failure.
void plot_curve(const std::string& csv, const std::string& title, std::vector<std::string> flags) {
  std::string png = csv;
  if (png.size() > 4 && png.compare(png.size() - 4, 4, ".csv") == 0) png.resize(png.size() - 4);
  png += ".png";
  std::vector<std::string> args = {csv, "--out", png, "--title", title};
  args.insert(args.end(), flags.begin(), flags.end());
  try {
    const ScriptRun r = run_python_script("plot_training.py", args);
    if (r.status != 0) throw Error(r.output);
    std::printf("plot: %s\n", png.c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "isc3: note: plotting failed: %s\n", e.what());
  }
}

void prepare_output(const std::string& model_path) {
  const auto parent = std::filesystem::path(model_path).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
}

}  // namespace

int train_sfe(const Global& g, const TrainSiArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  prepare_output(a.out);
  SfeTrainOptions opt;
  opt.data_dir = a.data_dir;
  opt.model_path = a.out;
  opt.seed = cfg.seed;
  opt.steps = a.steps.value_or(0);
  opt.stop_after = a.stop_after;
  opt.resume = !a.restart;
  if (a.restart) std::filesystem::remove(checkpoint_path(a.out));
  const SfeTrainResult r = isc3::train_sfe(cfg, opt);
  if (!r.finished) {
    std::printf("stopped after step %lld; checkpoint %s (run again to resume)\n", (long long)r.steps_done,
                checkpoint_path(a.out).c_str());
    return 0;
  }
  std::printf("wrote %s: %lld steps (resumed from %lld), %.1f s, %.0f pairs/s\n", a.out.c_str(), (long long)r.steps_done,
              (long long)r.resumed_from, r.seconds, r.pairs_per_s);
  std::printf("DV estimate of I(V_i; V_t) with the training lag mix: train %.4f nats, test %.4f nats; log Z = %.4f\n",
              r.train_mi, r.test_mi, r.log_norm);
  std::printf("lag_slots  mi_nats  mean_m_i   (test split)\n");
  for (size_t k = 0; k < r.lags.size(); ++k) std::printf("%9d  %7.4f  %8.4f\n", r.lags[k], r.lag_mi[k], r.lag_mean_m[k]);
  std::printf("loss curve: %s\n", loss_csv_path(a.out).c_str());
  if (a.plot) plot_curve(loss_csv_path(a.out), "isc3 train sfe (MINE)", {"--separate", "--smooth", "10"});
  return 0;
}

int train_sfr(const Global& g, const TrainSiArgs& a) {
  Config cfg = g.load_config();
  if (a.seed) cfg.seed = *a.seed;
  prepare_output(a.out);
  SfrTrainOptions opt;
  opt.data_dir = a.data_dir;
  opt.model_path = a.out;
  opt.seed = cfg.seed;
  opt.steps = a.steps.value_or(0);
  opt.stop_after = a.stop_after;
  opt.resume = !a.restart;
  opt.evaluate = !a.no_eval;
  opt.init_model = a.init;
  if (a.restart) std::filesystem::remove(checkpoint_path(a.out));
  const SfrTrainResult r = isc3::train_sfr(cfg, opt);
  if (!r.finished) {
    std::printf("stopped after step %lld; checkpoint %s (run again to resume)\n", (long long)r.steps_done,
                checkpoint_path(a.out).c_str());
    return 0;
  }
  std::printf("wrote %s: %lld steps (resumed from %lld), training %.1f s, %.1f sequences/s, total %.1f s\n",
              a.out.c_str(), (long long)r.steps_done, (long long)r.resumed_from, r.train_seconds, r.sequences_per_s,
              r.seconds);
  std::printf("final mse (scaled velocity units): train %.5f, validation %.5f\n", r.final_train_mse, r.final_val_mse);
  std::printf("loss curve: %s\n", loss_csv_path(a.out).c_str());
  if (opt.evaluate) {
    const std::string md = r.table.markdown();
    std::printf("\n%s", md.c_str());
    std::string eval_path = loss_csv_path(a.out);
    eval_path.resize(eval_path.size() - std::string(".loss.csv").size());
    eval_path += ".eval.md";
    write_file_atomic(eval_path, md);
    std::printf("evaluation: %s\n", eval_path.c_str());
  }
  if (a.plot) plot_curve(loss_csv_path(a.out), "isc3 train sfr (LSTM encoder-decoder)", {"--logy"});
  return 0;
}

}  // namespace isc3::cli
