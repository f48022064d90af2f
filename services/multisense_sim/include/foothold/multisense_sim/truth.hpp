// Ground truth of a course for tests and reports: the true walkable faces (and which a sweep
// saw), and a top view of the course for a person to check by eye.
#pragma once

#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "foothold/common/terrain_course.hpp"
#include "foothold/multisense_sim/lidar.hpp"

namespace foothold::multisense_sim {

struct TruthSurface {
  int id = 0;
  std::string kind;                  // "ground" or "block_top"
  Eigen::Vector4d plane;             // (nx, ny, nz, d): unit normal up, n . p + d = 0
  std::vector<Eigen::Vector3d> hull; // convex, counter-clockwise seen from above, world frame
  int box = -1;                      // course box, -1 for the ground
  int face = -1;                     // box face (terrain::RayHit::face)
  int num_points = 0;                // sweep returns on it (count_returns)
};

/// Every walkable face of the course (normal within max_slope_deg of up), ground first; the
/// ground's hull is the course bounds grown by margin_m.
std::vector<TruthSurface> walkable_surfaces(const terrain::World& world, double max_slope_deg,
                                            double margin_m = 1.0);

/// The minimum-area rectangle around a surface's hull, on its plane.
struct SurfaceRectangle {
  std::vector<Eigen::Vector3d> corners;  // 4, counter-clockwise seen from above
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  // centre; X along the edge closest
                                                           // to stance_x_W, Z = plane normal
  double size_x_m = 0.0, size_y_m = 0.0;                   // extents along X and Y
};
SurfaceRectangle min_area_rectangle(const TruthSurface& surface, const Eigen::Vector3d& stance_x_W);

/// Adds to each surface's num_points the sweep's surface-labelled returns whose beam hit it.
void count_returns(const std::vector<ScanLine>& sweep, std::vector<TruthSurface>* surfaces);

/// {"surfaces":[{"id","kind","plane","hull","box","num_points"}]} for the surfaces with at
/// least min_points returns, ids renumbered from 0.
std::string truth_json(const std::vector<TruthSurface>& surfaces, int min_points);

}  // namespace foothold::multisense_sim
