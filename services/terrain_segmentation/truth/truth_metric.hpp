// Segmented regions against a course's true geometry, as the footstep planner uses them: how
// much of each block top near the stance a convex piece on its plane covers, and how much
// piece area claims a height the terrain there does not have (bleed onto a neighbour).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

#include <vector>

#include "foothold/common/terrain_course.hpp"
#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

struct TruthMetricOptions {
  double radius_m = 1.5;          // block tops whose centre lies this close to the stance (xy)
  double cell_m = 0.01;           // sampling grid of the areas
  double on_plane_m = 0.02;       // a piece covers a top cell when its height there is this close
  double bleed_m = 0.03;          // a piece cell farther than this from the terrain's top is bleed,
  double bleed_deg = 5.0;         // ... and one whose plane is tilted this much from the top there;
  double bleed_inset_m = 0.02;    // only cells this far inside the piece count (LIDAR edges spill 1-2 cm)
  double hole_depth_m = 0.05;     // an inset piece cell is over a hole where the terrain's top lies this far below it
  double walkable_slope_deg = 25.0;
};

struct TopCoverage {
  int box = -1;
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();  // of the (uncovered part of the) top
  double slope_deg = 0;
  double area_m2 = 0;
  double covered_m2 = 0;      // by a piece within on_plane_m of it
  int points = 0;             // cloud points above it within on_plane_m (what the sweep saw)
};

struct RegionBleed {
  int region = -1;            // index into the regions
  bool ground = false;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // rectangle centre
  double piece_area_m2 = 0;   // all its convex pieces
  double bleed_m2 = 0;        // ... off the terrain's top (bleed_m, bleed_deg)
  double over_hole_m2 = 0;    // ... over a crack or a drop (hole_depth_m, same inset): a sole there stands on nothing
  int pieces_over_hole = 0;   // its pieces with any such cell
};

struct TruthFigures {
  std::vector<TopCoverage> tops;     // block tops near the stance
  std::vector<RegionBleed> regions;  // every region with convex pieces
  double top_area_m2 = 0, covered_m2 = 0;
  double bleed_m2 = 0;               // block regions
  double ground_bleed_m2 = 0;        // the reported ground (its pieces under block edges)
  double over_hole_m2 = 0;           // block regions' piece area over a hole
  int pieces_over_hole = 0;
};

/// Measures regions (world frame, z up) against the world's geometry around stance_W (xy).
/// Tops are the world's walkable box faces (covered parts removed); the terrain's top at a
/// cell is the topmost surface under it: a piece cell is bleed where its plane lies more than
/// bleed_m from that surface or is tilted more than bleed_deg from it (a flat region over a
/// rolled block's low side lies within centimetres of it, and no foot stands there flat). An
/// inset piece cell is over a hole where that surface lies hole_depth_m or more below the
/// piece's plane (a crack between coplanar blocks, a drop past an edge).
/// points_W (may be empty) only counts what was seen.
TruthFigures measure_against_truth(const terrain::World& world, const std::vector<PlanarRegion>& regions,
                                   const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector2d& stance_W,
                                   const TruthMetricOptions& options = TruthMetricOptions{});

/// A simulated LIDAR sweep (multisense-sim's defaults) from a stance on the course, standing:
/// the surface and mixed-edge returns (no self returns: the stack's lidar filter drops them).
struct SimulatedSweep {
  std::vector<Eigen::Vector3f> points_W;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  // stance frame on the course
  Eigen::Vector3f viewpoint_W = Eigen::Vector3f::Zero();   // the sensor, as the service takes it
};
SimulatedSweep simulate_lidar_sweep(const terrain::World& world, double x, double y, double yaw_rad, uint64_t seed);

}  // namespace foothold::terrain_segmentation
