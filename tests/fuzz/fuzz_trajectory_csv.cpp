// libFuzzer target: the operator trajectory CSV reader (core/trajectory.hpp).
// Any input either parses into a trajectory that keeps the format's promises (times strictly
// increasing, every value finite, the written CSV parses back to the same length) or throws
// isc3::Error. Anything else (a crash, a sanitizer report, another exception type) is a finding.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/trajectory.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_trajectory_csv: invariant broken: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  isc3::Trajectory traj;
  try {
    traj = isc3::parse_trajectory_csv(text, "fuzz.csv");
  } catch (const isc3::Error&) {
    return 0;
  }
  check(traj.t_s.size() == traj.pos_mm.size(), "t and pos lengths differ");
  for (size_t i = 0; i < traj.size(); ++i) {
    check(std::isfinite(traj.t_s[i]), "non-finite time");
    for (int a = 0; a < 3; ++a) check(std::isfinite(traj.pos_mm[i][a]), "non-finite position");
    if (i > 0) check(traj.t_s[i] > traj.t_s[i - 1], "times not strictly increasing");
  }
  // What the writer makes of it must read back (6-decimal times may collapse: that is an Error, fine).
  try {
    const isc3::Trajectory again = isc3::parse_trajectory_csv(isc3::format_trajectory_csv(traj), "fuzz-again.csv");
    check(again.size() == traj.size(), "round trip changed the number of samples");
  } catch (const isc3::Error&) {
  }
  // The consumers of a parsed file: statistics and resampling to the slot rate (what the env does at
  // load). A time span too long to resample must be an Error, not an allocation of the whole memory.
  // Legal resamples of 10^6 to 10^7 samples (the limit) only cost time, seconds to a minute per
  // input under ASan (a 20-hour gap in a 120 Hz file: the statistics resample to the median rate and
  // take a Welch PSD of 8.6e6 samples). They are skipped; the limit and all beyond it are fuzzed.
  const auto costly = [&](double rate_hz) {
    const double samples = traj.duration_s() * rate_hz;
    return samples > 1e6 && samples < 1e7;
  };
  std::vector<double> dt;
  for (size_t i = 1; i < traj.size(); ++i) dt.push_back(traj.t_s[i] - traj.t_s[i - 1]);
  std::sort(dt.begin(), dt.end());
  const double median_rate_hz = dt.empty() ? 0.0 : 1.0 / dt[dt.size() / 2];
  try {
    if (traj.size() >= 3 && !costly(median_rate_hz)) (void)isc3::trajectory_stats(traj);
    if (traj.size() >= 2 && !costly(120.0)) {
      const isc3::Trajectory r = isc3::at_rate(traj, 120.0);
      for (size_t i = 0; i < r.size(); ++i)
        for (int a = 0; a < 3; ++a) check(std::isfinite(r.pos_mm[i][a]), "resampling made a non-finite value");
    }
  } catch (const isc3::Error&) {
  }
  return 0;
}
