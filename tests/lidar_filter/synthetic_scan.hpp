// Synthetic scan lines for the lidar-filter tests: beams raycast against 2-D segments in the
// laser's scan plane, with the option to plant mixed returns at depth edges.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <vector>

#include "foothold/lidar_filter/scan_filter.hpp"

namespace foothold::lidar_filter::testing {

struct Segment {
  Eigen::Vector2d a, b;
};

/// Range along the unit direction from the origin to the nearest segment, 0 if none.
inline float raycast(const std::vector<Segment>& segments, double theta) {
  const Eigen::Vector2d d(std::cos(theta), std::sin(theta));
  double best = std::numeric_limits<double>::infinity();
  for (const Segment& s : segments) {
    const Eigen::Vector2d e = s.b - s.a;
    const double den = d.x() * (-e.y()) - d.y() * (-e.x());
    if (std::abs(den) < 1e-12) continue;
    // Solve t d = a + u e.
    const double t = (s.a.x() * (-e.y()) - s.a.y() * (-e.x())) / den;
    const double u = (d.x() * s.a.y() - d.y() * s.a.x()) / den;
    if (t > 0 && u >= 0 && u <= 1 && t < best) best = t;
  }
  return std::isfinite(best) ? static_cast<float>(best) : 0.0f;
}

/// A line of n beams from rad0 with step radstep against the segments.
inline ScanLine make_line(const std::vector<Segment>& segments, int n, double rad0, double radstep,
                          int64_t utime_end = 1'000'000) {
  ScanLine line;
  line.utime_end = utime_end;
  line.rad0_rad = static_cast<float>(rad0);
  line.radstep_rad = static_cast<float>(radstep);
  for (int i = 0; i < n; ++i) line.ranges_m.push_back(raycast(segments, rad0 + i * radstep));
  return line;
}

}  // namespace foothold::lidar_filter::testing
