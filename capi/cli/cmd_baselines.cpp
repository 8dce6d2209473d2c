// `isc3 baselines` and `isc3 train scpc|semccc`: the reference schemes of agents/schemes.hpp and
// the two learned baselines' training (agents/scpc.hpp, agents/semccc.hpp; docs/baselines.md).
#include <cstdio>
#include <filesystem>
#include <string>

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
  const fs::path parent = fs::path(a.out).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  fs::path card = fs::path(a.out);
  card.replace_extension(".md");
  std::string md;
  if (a.scheme == "scpc") {
    ScpcTrainOptions opt;
    opt.seed = cfg.seed;
    Progress prog("train scpc", int64_t(opt.psnr_db.size()), "bins");
    const ScpcModel m = train_scpc(cfg, train, opt, [&](int d, int) { prog.update(d); });
    prog.finish();
    m.save(a.out);
    md = scpc_model_card(m, opt, a.data_dir, train.size(), a.out, cfg.seed);
    for (const auto& b : m.bins)
      std::printf("PSNR %4g dB: S = %2ld, H = %3ld, reconstruction error %.2f mm\n", b.psnr_db, b.interval_slots,
                  b.horizon_slots, b.recon_error_mm);
  } else if (a.scheme == "semccc") {
    SemcccTrainOptions opt;
    opt.seed = cfg.seed;
    if (a.steps) opt.steps = int(*a.steps);
    Progress prog("train semccc", opt.steps, "steps");
    const SemcccTrainResult r = train_semccc(cfg, train, opt, [&](int s, int, double loss) {
      prog.update(s, "loss " + std::to_string(loss));
    });
    prog.finish();
    r.model.save(a.out);
    md = semccc_model_card(r, opt, a.data_dir, train.size(), a.out, cfg.seed);
    std::printf("semccc: %s\n", r.model.note.c_str());
  } else {
    throw Error("train: unknown baseline \"" + a.scheme + "\" (scpc or semccc)");
  }
  write_file_atomic(card.string(), md);
  std::printf("wrote %s and %s\n", a.out.c_str(), card.string().c_str());
  return 0;
}

}  // namespace isc3::cli
