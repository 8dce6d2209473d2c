#include "agents/curve_bands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"

namespace isc3 {

std::vector<BandProgress> band_progress(const std::vector<EpisodeRecord>& curve, double fraction) {
  if (!(fraction > 0 && fraction <= 0.5)) throw Error("band_progress: fraction must be in (0, 0.5]");
  const double edges[] = {10, 20, 30, 40, 50};
  std::vector<BandProgress> out;
  const size_t n = curve.size();
  const size_t k = size_t(std::floor(fraction * double(n)));
  for (int b = 0; b < 4; ++b) {
    BandProgress p;
    p.lo_db = edges[b];
    p.hi_db = edges[b + 1];
    const auto in_band = [&](double psnr) { return psnr >= p.lo_db && (psnr < p.hi_db || (b == 3 && psnr <= p.hi_db)); };
    const auto add = [&](const EpisodeRecord& r, int64_t& cnt, double& ret, double& dc, double& se) {
      if (!in_band(r.psnr_db)) return;
      ++cnt;
      ret += r.return_r;
      dc += r.dc;
      se += r.se_mm;
    };
    for (size_t i = 0; i < k; ++i) add(curve[i], p.n_first, p.return_first, p.dc_first, p.se_first_mm);
    for (size_t i = n - k; i < n && k > 0; ++i) add(curve[i], p.n_last, p.return_last, p.dc_last, p.se_last_mm);
    if (p.n_first) p.return_first /= double(p.n_first), p.dc_first /= double(p.n_first), p.se_first_mm /= double(p.n_first);
    if (p.n_last) p.return_last /= double(p.n_last), p.dc_last /= double(p.n_last), p.se_last_mm /= double(p.n_last);
    out.push_back(p);
  }
  return out;
}

std::string band_progress_table(const std::vector<BandProgress>& bands) {
  std::string o =
      "| PSNR band | episodes first / last | mean return first → last (mm²) | change | DC first → last | S_e first → last (mm) |\n"
      "|---|---|---|---|---|---|\n";
  char line[320];
  for (const auto& b : bands) {
    const double change = b.return_first != 0 ? (b.return_last - b.return_first) / std::abs(b.return_first) : 0.0;
    std::snprintf(line, sizeof line, "| %.0f-%.0f dB | %lld / %lld | %.4g → %.4g | %+.1f %%%s | %.3f → %.3f | %.2f → %.2f |\n",
                  b.lo_db, b.hi_db, (long long)b.n_first, (long long)b.n_last, b.return_first, b.return_last, 100 * change,
                  b.improved() ? "" : " (worse)", b.dc_first, b.dc_last, b.se_first_mm, b.se_last_mm);
    o += line;
  }
  return o;
}

}  // namespace isc3
