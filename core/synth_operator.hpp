#pragma once
// The synthetic operator: human-like pen motion in Touch space (docs/spec.md §6, docs/data.md).
//
// The operator writes Hershey-font text, draws shapes (circles, spirals, polygons, stars, figure
// eights) on a virtual page, and makes free 3-D gestures (reaches, loops, waves). Every movement is
// a path followed in time by overlapping minimum-jerk submovements (0.1-0.5 s each) whose progress
// is measured in curvature-weighted arc length, so speed is bell-shaped per submovement and drops
// in curves after the two-thirds power law (v ~ (kappa + kappa_0)^(-1/3)). Sharp corners end a
// submovement at rest. Between strokes the pen lifts off the page; after some strokes it pauses.
// On top of the planned path: physiological tremor (narrow-band noise, 8-12 Hz, 0.05-0.2 mm RMS
// per axis by default) and a slow smooth drift. The result is sampled at [time] slot_hz and kept in
// the Touch box (the device's mechanical limits; the planner keeps margins, so this rarely acts).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.hpp"
#include "core/trajectory.hpp"

namespace isc3 {

enum class OperatorKind { text, shapes, gestures, mixed };
OperatorKind parse_operator_kind(std::string_view name);  // throws isc3::Error listing the choices
const char* operator_kind_name(OperatorKind kind);

// One planned submovement (the unit of "stroke duration").
struct Submovement {
  double t0_s = 0, duration_s = 0;
  bool pen_down = false;  // drawing on the page (text, shapes) vs pen lift or free gesture
};

struct SynthTrajectory {
  Trajectory recorded;       // what the pen reports: plan + drift + tremor, inside the Touch box
  Trajectory planned;        // the planned motion alone (same times)
  std::vector<Vec3d> tremor_mm;  // the tremor component of each sample
  std::vector<Submovement> submovements;
  int64_t clamped_samples = 0;   // samples the box limits had to move (0 in normal operation)
  double tremor_hz = 0;          // centre frequency of this trajectory's tremor
  double tremor_rms_mm = 0;      // its RMS per axis
};

// The operator's timing model on a given polyline (no tremor, no drift, no corner splitting): the
// path smoothed by corner cutting and followed by overlapping minimum-jerk submovements in
// curvature-weighted arc length, sampled every dt_s from t = 0 to the end (which it reaches at rest).
// mean_speed_mm_s is the speed on straight parts; curves are slower (two-thirds power law).
Trajectory draw_path(const std::vector<Vec3d>& pts, double mean_speed_mm_s, double dt_s,
                     double max_submovement_s = 0.4, double overlap = 0.3);

// One trajectory of `samples` samples at cfg.time.slot_hz, drawn from Rng::stream(seed, "operator",
// index). Same (cfg, kind, samples, seed, index), same result, on any platform.
SynthTrajectory synthesize_trajectory(const Config& cfg, OperatorKind kind, int64_t samples, uint64_t seed,
                                      uint64_t index);

}  // namespace isc3
