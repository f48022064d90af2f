// Where a foot really lands on a terrain course, and whether its swing path is clear.
// This is the simulator's physical truth: the planner never sees it.
#pragma once

#include <Eigen/Geometry>

#include "foothold/common/terrain_course.hpp"

namespace foothold::atlas_sim {

/// The sole and the tolerances of the contact model.
struct ContactOptions {
  double sole_length_m = 0.25;      // along the sole's x (forward)
  double sole_width_m = 0.15;       // along the sole's y
  // Sole sample grid used for support (>= 2 each way), about 1 cm apart: a sample column that
  // falls into a 1 cm crack at the sole's edge then costs 6 % of the support, not the 14 %
  // of a 7-column grid, which failed soles overhanging a coplanar block's edge by 1 cm.
  int samples_along = 26;
  int samples_across = 16;
  double foot_height_m = 0.08;      // height of the foot box swept along the swing path
  double swing_clearance_m = 0.01;  // the swept box starts this far above the sole, so a foot
                                    // resting on a face does not "collide" with it
  double swing_shrink_m = 0.005;    // the swept box is this much smaller on each side
  int swing_samples = 40;           // poses checked along one swing
};

/// The result of dropping a flat foot vertically onto the course.
struct Landing {
  bool found = false;               // something is under the sole at all
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();  // settled sole frame in world
  int box = -1;                     // face landed on: box index (-1 ground) and face id
  int face = -1;
  double support_fraction = 0.0;    // support polygon on that face's plane / sole area, 0..1
  double slope_deg = 0.0;           // angle of that face's normal from +z
};

/// Drops a foot with sole centre (x, y) and heading yaw_rad from z_from down onto the course.
/// It rests on the face of the highest point under the sole; its z axis becomes that face's
/// normal and its x axis the heading projected onto the face. support_fraction is the area of
/// the support polygon (the convex hull of the sole cells resting on that face's plane, within
/// 5 mm and 2 degrees) over the sole's: coplanar block tops either side of a crack carry a
/// foot together, and a foot half over an edge reports about 0.5.
Landing settle_foot(const terrain::World& world, const ContactOptions& options, double x_m,
                    double y_m, double yaw_rad, double z_from_m);

/// The swing foot's sole pose at phase s in [0, 1]: it rises to apex_z_m in the first 30 %,
/// moves across between 15 % and 85 %, and comes down in the last 30 %.
Eigen::Isometry3d swing_pose(const Eigen::Isometry3d& X_W_start, const Eigen::Isometry3d& X_W_end,
                             double apex_z_m, double s);

/// The first swing phase s in (0, 1] at which the swept foot box overlaps a course box, or a
/// negative value when the whole path is clear.
double first_swing_collision(const terrain::World& world, const ContactOptions& options,
                             const Eigen::Isometry3d& X_W_start, const Eigen::Isometry3d& X_W_end,
                             double apex_z_m);

}  // namespace foothold::atlas_sim
