// DRC planning messages built by hand for tests: an iris region over a rectangle and a
// stance foot, the shapes the task executor sends the planner.
#pragma once

#include <drc/footstep_t.hpp>
#include <drc/iris_region_t.hpp>

#include "foothold/common/geometry.hpp"

namespace foothold::testing {

/// An iris region for the axis-aligned rectangle [x0, x1] × [y0, y1] at height z: four x-y
/// rows and two yaw rows (C-space limits, which the planner's conversion must ignore).
inline drc::iris_region_t rectangle_region(double x0, double x1, double y0, double y1, double z) {
  drc::iris_region_t r{};
  const double rows[6][4] = {{1, 0, 0, x1}, {-1, 0, 0, -x0}, {0, 1, 0, y1}, {0, -1, 0, -y0}, {0, 0, 1, 3}, {0, 0, -1, 3}};
  r.lin_con.m = 6;
  r.lin_con.n = 3;
  r.lin_con.m_times_n = 18;
  r.lin_con.A.assign(18, 0.0);
  r.lin_con.b.assign(6, 0.0);
  for (int k = 0; k < 6; ++k) {
    for (int c = 0; c < 3; ++c) r.lin_con.A[c * 6 + k] = rows[k][c];
    r.lin_con.b[k] = rows[k][3];
  }
  r.seed_pose = to_position_3d(make_isometry(0.5 * (x0 + x1), 0.5 * (y0 + y1), z, 0, 0, 0));
  return r;
}

/// A foot standing at (x, y, z), yaw 0.
inline drc::footstep_t stance_foot(double x, double y, double z, bool right) {
  drc::footstep_t f{};
  f.pos = to_position_3d(make_isometry(x, y, z, 0, 0, 0));
  f.is_right_foot = right;
  return f;
}

}  // namespace foothold::testing
