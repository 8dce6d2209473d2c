#pragma once
// A training curve read per PSNR band (docs/experiments/psnr_bands.md): each episode draws its
// PSNR, and the bands' returns differ by orders of magnitude, so a curve is judged band by band:
// the mean return, DC and S_e of the episodes in the band among the first and the last `fraction`
// of all episodes. A band improved when its last mean return is at least its first.
#include <string>
#include <vector>

#include "agents/hr_madrl_trainer.hpp"

namespace isc3 {

struct BandProgress {
  double lo_db = 0, hi_db = 0;    // [lo, hi); the last band includes hi
  int64_t n_first = 0, n_last = 0;  // episodes of the band in the first / last share
  double return_first = 0, return_last = 0;  // mean Σ r_i (mm²)
  double dc_first = 0, dc_last = 0, se_first_mm = 0, se_last_mm = 0;
  bool improved() const { return n_first > 0 && n_last > 0 && return_last >= return_first; }
};

// Bands [10, 20), [20, 30), [30, 40), [40, 50] dB (the default training range); bands without episodes
// in either share have n = 0. `fraction` in (0, 0.5].
std::vector<BandProgress> band_progress(const std::vector<EpisodeRecord>& curve, double fraction = 0.2);
// As a Markdown table, one row per band, with the relative change of the return.
std::string band_progress_table(const std::vector<BandProgress>& bands);

}  // namespace isc3
