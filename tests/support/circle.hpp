#pragma once
// The test trajectory the env tests share: a circle drawn in the Touch box (Touch mm), 120 Hz, centred
// at (79, 25, −60) mm, at a constant speed (100 mm/s unless given).
#include <cmath>

#include "core/trajectory.hpp"

namespace isc3::test_support {

inline Trajectory circle(long n, double radius_mm = 60.0, double speed_mm_s = 100.0) {
  Trajectory t;
  const double w = speed_mm_s / radius_mm;
  for (long i = 0; i < n; ++i) {
    const double s = double(i) / 120.0;
    t.push(s, {79.0 + radius_mm * std::cos(w * s), 25.0 + radius_mm * std::sin(w * s), -60.0});
  }
  return t;
}

}  // namespace isc3::test_support
