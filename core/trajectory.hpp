#pragma once
// Operator recordings: the pen's position over time, `t,x,y,z` in s and Touch-space mm.
//
// CSV format (docs/data.md): a header line whose first four names are `t,x,y,z` (more named columns
// may follow and are ignored), then one row per sample with exactly as many cells as the header.
// Times strictly increase; every cell is a finite decimal number. Lines are at most
// kMaxCsvLineBytes long. Errors name the file and the line, and nothing is written.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.hpp"

namespace isc3 {

inline constexpr size_t kMaxCsvLineBytes = 4096;

struct Trajectory {
  std::vector<double> t_s;      // sample times, strictly increasing
  std::vector<Vec3d> pos_mm;    // pen position in Touch space (mm), same length as t_s

  size_t size() const { return t_s.size(); }
  bool empty() const { return t_s.empty(); }
  double duration_s() const { return t_s.size() < 2 ? 0.0 : t_s.back() - t_s.front(); }
  void reserve(size_t n) { t_s.reserve(n); pos_mm.reserve(n); }
  void push(double t, const Vec3d& p) { t_s.push_back(t); pos_mm.push_back(p); }
};

// Parse CSV text; `source` names the file in error messages ("file:line: what").
Trajectory parse_trajectory_csv(std::string_view text, std::string_view source);
// Read a CSV file, streaming with a bounded line buffer (a file without newlines cannot exhaust memory).
// Throws IoError when the file is missing, unreadable or corrupt (its line says what).
Trajectory read_trajectory_csv(const std::string& path);
// The CSV text: `t,x,y,z`, t with 6 decimals (µs), positions with 4 decimals (0.1 µm). Same input,
// same bytes.
std::string format_trajectory_csv(const Trajectory& traj);
// Atomic write (temporary file, fsync, rename): a crash leaves the old file or none, never half.
void write_trajectory_csv(const std::string& path, const Trajectory& traj);

// Resample onto a uniform grid t0 + k/rate_hz (k = 0.. while <= the last time) with 4-point
// Lagrange (cubic) interpolation on the possibly non-uniform input times; 2-3 samples fall back to
// linear. No anti-alias filter: pen motion has next to no energy above 30 Hz (docs/data.md).
Trajectory resample(const Trajectory& in, double rate_hz = 120.0);
// `in` itself when its mean rate is already rate_hz (within 0.1 %), else resample(in, rate_hz).
Trajectory at_rate(Trajectory in, double rate_hz);
// Reads a CSV file and brings it to rate_hz; throws isc3::Error if it has fewer than 2 samples.
Trajectory read_trajectory_at_rate(const std::string& path, double rate_hz);
// Read `in_path`, resample to rate_hz, write `out_path` atomically. A bad input throws before
// anything is written.
void resample_trajectory_file(const std::string& in_path, const std::string& out_path, double rate_hz = 120.0);

// One-sided power spectral density (Welch: Hann window, 50 % overlap, per-segment linear detrend).
// psd[k] is in unit²/Hz at frequency k * fs / segment; segment is rounded down to a power of two,
// and shortened to fit a short signal.
struct Psd {
  double df_hz = 0;
  std::vector<double> power;  // power[k] at k * df_hz, k = 0 .. segment/2
  double band_power(double lo_hz, double hi_hz) const;  // integral over [lo, hi] (unit²)
  double peak_hz(double lo_hz, double hi_hz) const;     // frequency of the largest bin in [lo, hi]
};
Psd welch_psd(const std::vector<double>& x, double fs_hz, size_t segment = 256);

struct TrajectoryStats {
  int64_t samples = 0;
  double duration_s = 0;
  double rate_hz = 0;                 // median sample rate
  double path_length_mm = 0;
  // Pen speed from central differences (mm/s): percentiles 5, 25, 50, 75, 95 and the maximum.
  std::array<double, 5> speed_pct_mm_s{};
  double speed_max_mm_s = 0;
  // Power of the position in the tremor band (Welch PSD, summed over the three axes), mm², and its
  // square root (mm): the tremor RMS when the band holds no voluntary motion.
  double tremor_band_power_mm2 = 0;
  double tremor_band_rms_mm = 0;
  double tremor_peak_hz = 0;          // largest PSD bin in the band, summed over axes
  double tremor_lo_hz = 8, tremor_hi_hz = 12;
  Vec3d bbox_lo_mm{0, 0, 0}, bbox_hi_mm{0, 0, 0};
};
inline constexpr std::array<double, 5> kSpeedPercentiles{5, 25, 50, 75, 95};

// Statistics of one trajectory. Needs >= 3 samples for speeds; the tremor band is [lo, hi] Hz.
TrajectoryStats trajectory_stats(const Trajectory& traj, double tremor_lo_hz = 8.0, double tremor_hi_hz = 12.0);
// Pooled statistics of several trajectories (speeds pooled over all samples, band power weighted by
// samples, bounding box of all). Rate is the sample-weighted mean of the per-file medians.
TrajectoryStats pooled_stats(const std::vector<Trajectory>& trajs, double tremor_lo_hz = 8.0,
                             double tremor_hi_hz = 12.0);

// Pen speeds (mm/s) by central differences, one per sample (one-sided at the ends).
std::vector<double> speeds_mm_s(const Trajectory& traj);

}  // namespace isc3
