// Synthetic planning scenes shared by the tests and footstep-planner-bench. Geometry is in
// world coordinates, metres; every scene starts with the feet side by side at the origin
// facing +x (left at y = +0.13) unless it says otherwise.
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <vector>

namespace foothold::footstep_planner::scenes {

/// A horizontal or tilted rectangle centred at c (x, y, z), size lx × ly, pitched about y
/// by pitch_rad and rolled about x by roll_rad.
inline RegionInput rectangle(int id, const Eigen::Vector3d& c, double lx, double ly, double pitch_rad = 0.0,
                             double roll_rad = 0.0) {
  const Eigen::Vector3d ax(std::cos(pitch_rad), 0.0, -std::sin(pitch_rad));
  const Eigen::Vector3d ay(0.0, std::cos(roll_rad), std::sin(roll_rad));
  RegionInput r;
  r.id = id;
  for (const auto& k : {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1)})
    r.polygon_W.push_back(c + 0.5 * lx * k.x() * ax + 0.5 * ly * k.y() * ay);
  const Eigen::Vector3d n = ax.cross(ay).normalized();
  r.plane_W << n, -n.dot(c);
  return r;
}

inline void stand_at_origin(Problem* p, double z = 0.0) {
  p->start_left.p_W = Eigen::Vector3d(0, 0.13, z);
  p->start_right.p_W = Eigen::Vector3d(0, -0.13, z);
  p->start_left.yaw_rad = p->start_right.yaw_rad = 0.0;
}

/// One 8 × 4 m floor; goal at (x, y) with yaw.
inline Problem flat(double x, double y, double yaw_rad) {
  Problem p;
  p.regions.push_back(rectangle(0, {2.0, 0.0, 0.0}, 8.0, 4.0));
  stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(x, y, 0.0);
  p.goal.yaw_rad = yaw_rad;
  return p;
}

/// Floor, `treads` steps of rise_m each (tread 0.4 m deep, 1 m wide) and a top landing;
/// with down = true the robot starts on the top landing and walks down.
inline Problem stairs(int treads, double rise_m, bool down) {
  Problem p;
  const double tread = 0.4;
  p.regions.push_back(rectangle(0, {-0.1, 0.0, 0.0}, 0.8, 1.0));
  for (int i = 1; i <= treads; ++i) p.regions.push_back(rectangle(i, {0.3 + tread * (i - 0.5), 0, rise_m * i}, tread, 1.0));
  const double top_x = 0.3 + tread * treads + 0.4;
  p.regions.push_back(rectangle(treads + 1, {top_x, 0, rise_m * (treads + 1)}, 0.8, 1.0));
  if (!down) {
    stand_at_origin(&p);
    p.goal.p_W = Eigen::Vector3d(top_x, 0, rise_m * (treads + 1));
  } else {
    p.start_left.p_W = Eigen::Vector3d(top_x, 0.13, rise_m * (treads + 1));
    p.start_right.p_W = Eigen::Vector3d(top_x, -0.13, rise_m * (treads + 1));
    p.goal.p_W = Eigen::Vector3d(-0.1, 0, 0);
    p.start_left.yaw_rad = p.start_right.yaw_rad = M_PI;
    std::swap(p.start_left.p_W, p.start_right.p_W);
    p.goal.yaw_rad = M_PI;
  }
  return p;
}

/// Start and goal platforms with a field of rows × cols stones (size_x × size_y) between
/// them on a pitch_x × pitch_y grid, heights varying by ±dz_m in a fixed pattern. With
/// Atlas' reach the stones are only crossable diagonally, one row per step.
inline Problem stepping_stones(int rows, int cols, double size_x, double size_y, double pitch_x, double pitch_y,
                               double dz_m) {
  Problem p;
  p.regions.push_back(rectangle(0, {-0.2, 0, 0}, 0.8, 1.2));
  int id = 1;
  const double gap = pitch_x - size_x;
  const double x0 = 0.2 + gap + 0.5 * size_x;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double y = (c - 0.5 * (cols - 1)) * pitch_y;
      const double z = dz_m * (((r * 7 + c * 3) % 5) - 2) / 2.0;
      p.regions.push_back(rectangle(id++, {x0 + r * pitch_x, y, z}, size_x, size_y));
    }
  }
  const double platform_x = x0 + (rows - 1) * pitch_x + 0.5 * size_x + gap;
  p.regions.push_back(rectangle(id, {platform_x + 0.4, 0, 0}, 0.8, 1.2));
  stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(platform_x + 0.3, 0, 0);
  return p;
}

/// A 3 × 3 field of 0.4 m cinder-block tops pitched or rolled by ±tilt_rad, between floors.
inline Problem tilted_blocks(double tilt_rad) {
  Problem p;
  p.regions.push_back(rectangle(0, {-0.2, 0, 0}, 0.8, 1.2));
  int id = 1;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const int k = r * 3 + c;
      const double pitch = (k % 3 == 0) ? tilt_rad : (k % 3 == 1 ? -tilt_rad : 0.0);
      const double roll = (k % 2 == 0) ? tilt_rad : -tilt_rad;
      p.regions.push_back(rectangle(id++, {0.4 + 0.4 * r, (c - 1) * 0.4, 0.15}, 0.4, 0.4, pitch, roll));
    }
  }
  p.regions.push_back(rectangle(id, {1.8, 0, 0}, 0.8, 1.2));
  stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(1.9, 0, 0);
  return p;
}

/// Two floors with a gap of gap_m between them (along x at x = 1).
inline Problem gap(double gap_m) {
  Problem p;
  p.regions.push_back(rectangle(0, {0.3, 0, 0}, 1.4, 1.2));
  p.regions.push_back(rectangle(1, {1.0 + gap_m + 0.7, 0, 0}, 1.4, 1.2));
  stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(1.0 + gap_m + 0.6, 0, 0);
  return p;
}

/// The DRC course's peak pallet in miniature: floor, a 10° ramp up (0.8 m long) to a flat
/// pallet top at top_z_m (0.6 × 1.2 m, higher than the ramp's end by top_z_m − 0.141), a
/// 10° ramp down to a far floor, and a row of blocks tilted by ±10° beside them (y = 0.8).
/// With on_top the robot starts on the pallet top and the goal is on the far floor;
/// otherwise it starts on the floor and the goal is on the pallet top.
inline Problem peak_pallet(double top_z_m, bool on_top) {
  const double t = 10 * M_PI / 180, ramp = 0.8, rise = ramp * std::tan(t);
  Problem p;
  p.regions.push_back(rectangle(0, {-0.2, 0, 0}, 0.8, 1.2));
  p.regions.push_back(rectangle(1, {0.2 + 0.5 * ramp, 0, 0.5 * rise}, ramp / std::cos(t), 1.2, -t));
  p.regions.push_back(rectangle(2, {0.2 + ramp + 0.3, 0, top_z_m}, 0.6, 1.2));
  p.regions.push_back(rectangle(3, {0.2 + ramp + 0.6 + 0.5 * ramp, 0, 0.5 * rise}, ramp / std::cos(t), 1.2, t));
  for (int k = 0; k < 4; ++k)
    p.regions.push_back(rectangle(4 + k, {0.4 + 0.4 * k, 0.8, 0.15}, 0.4, 0.4, k % 2 ? t : -t, k % 3 ? t : -t));
  p.regions.push_back(rectangle(8, {0.2 + 2 * ramp + 0.6 + 0.4, 0, 0}, 0.8, 1.2));
  if (on_top) {
    stand_at_origin(&p, top_z_m);
    p.start_left.p_W.x() = p.start_right.p_W.x() = 1.3;
    p.goal.p_W = Eigen::Vector3d(2.2, 0, 0);
  } else {
    stand_at_origin(&p);
    p.goal.p_W = Eigen::Vector3d(1.3, 0, top_z_m);
  }
  return p;
}

/// A problem with the name the benchmarks print.
struct Named {
  std::string name;
  Problem problem;
};

/// The benchmark problems (10-step plans on flat ground, stairs, stones, tilted
/// blocks, a gap), shared by footstep-planner-bench and footstep-planner-compare so that
/// both time the same problems.
inline std::vector<Named> benchmark_set() {
  return {
      {"flat straight 2 m", flat(2.0, 0.0, 0.0)},
      {"flat turn 90 deg", flat(1.0, 1.0, M_PI / 2)},
      {"flat side step 0.5 m", flat(0.0, -0.5, 0.0)},
      {"stairs up 4 x 0.15 m", stairs(4, 0.15, false)},
      {"stairs down 4 x 0.15 m", stairs(4, 0.15, true)},
      {"stepping stones 4x3 (14 regs)", stepping_stones(4, 3, 0.3, 0.2, 0.34, 0.28, 0.05)},
      {"stepping stones 7x4 (30 regs)", stepping_stones(7, 4, 0.3, 0.2, 0.34, 0.28, 0.05)},
      {"tilted blocks 10 deg", tilted_blocks(10 * M_PI / 180)},
      {"gap 0.05 m", gap(0.05)},
  };
}

}  // namespace foothold::footstep_planner::scenes
