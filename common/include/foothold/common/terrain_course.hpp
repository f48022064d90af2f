// Terrain course files (config/terrain/*.yaml) and the geometric world they describe:
// a ground plane plus oriented boxes. Used by the simulators (raycasts, foot support,
// swing collisions), by tests (ground truth) and by report rendering.
//
// File format (fixed; other tools read it):
//   name: drc-finals-like
//   ground_z: 0.0                      # the ground plane, walkable everywhere
//   boxes:                             # oriented boxes, metres, world frame, z up
//     - {center: [x, y, z], size: [lx, ly, lz], rpy_deg: [roll, pitch, yaw]}
//   start: [x, y, yaw_deg]             # stance frame at start
//   goal: [x, y]                       # reached when the stance frame is within 0.3 m
// with R = Rz(yaw) * Ry(pitch) * Rx(roll).
#pragma once

#include <Eigen/Geometry>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace foothold::terrain {

/// A course file error; what() reads "FILE:LINE: field 'boxes[3].size': ...".
class CourseError : public std::runtime_error {
 public:
  explicit CourseError(const std::string& what) : std::runtime_error(what) {}
};

struct Box {
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();  // metres
  Eigen::Vector3d size = Eigen::Vector3d::Zero();      // full extents lx, ly, lz, metres
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  // box frame (centre) in world
  int line = 0;  // line in the course file, for messages
};

struct Course {
  std::string name;
  std::string source;   // file it was read from
  double ground_z = 0.0;
  std::vector<Box> boxes;
  double start_x = 0.0, start_y = 0.0, start_yaw_rad = 0.0;
  double goal_x = 0.0, goal_y = 0.0;
  double goal_tolerance_m = 0.3;
};

/// Reads and validates a course file. Throws CourseError naming the file, line and field
/// (sizes must be positive and finite, angles finite, start/goal present, ...).
Course load_course(const std::string& path);
/// Same, from YAML text (`source_name` stands in for the file name).
Course parse_course(const std::string& yaml, const std::string& source_name);

/// A planar face of the world: a box face or (box == -1) a patch of the ground plane.
struct Face {
  int box = -1;                       // index into Course::boxes, -1 for the ground
  int face = -1;                      // 0..5 as in RayHit::face, -1 for the ground
  Eigen::Vector3d normal_W;           // unit, outward
  double offset = 0.0;                // n . p + d = 0
  std::vector<Eigen::Vector3d> polygon_W;  // convex, counter-clockwise seen along -normal
};

/// The result of a ray query.
struct RayHit {
  double range = 0.0;                 // metres along the unit direction
  Eigen::Vector3d point_W;
  Eigen::Vector3d normal_W;           // unit, facing the ray origin's side
  int box = -1;                       // box hit, -1 for the ground
  int face = -1;                      // 0..5 for a box face (+x, -x, +y, -y, +z, -z), -1 ground
};

/// The course as geometry, with a bounding-volume hierarchy over the boxes so a ray costs
/// O(log boxes). Immutable after construction; safe to query from several threads.
class World {
 public:
  explicit World(const Course& course);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  const Course& course() const;

  /// Nearest hit of the ray origin + t * dir (dir unit), 0 < t <= max_range, boxes and ground.
  /// Surfaces are seen from outside: a ray that starts inside a box (or below the ground)
  /// does not hit that box (or the ground).
  bool raycast(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W, double max_range,
               RayHit* hit) const;

  /// The topmost surface under (x, y) below z_from (a vertical ray down). False if none.
  bool surface_below(double x, double y, double z_from, RayHit* hit) const;

  /// True when the oriented box (centre pose X_WO, full extents size) overlaps any course box.
  bool overlaps_any_box(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& size) const;

  /// Upward-facing box faces (normal within max_slope_deg of +z) whose top is not covered,
  /// plus the ground (as one Face spanning the course's bounding rectangle grown by margin_m).
  /// A face is covered where another box occupies the 10 cm above it; a partly covered face
  /// comes back as the convex pieces of its uncovered part (pieces under 2 cm^2 are dropped),
  /// so several Faces may share one (box, face). The ground Face comes first.
  std::vector<Face> walkable_faces(double max_slope_deg, double margin_m) const;

  /// Axis-aligned bounds of all boxes, the start and the goal: x and y grown by margin_m,
  /// z from the ground to the highest box corner.
  Eigen::AlignedBox3d bounds(double margin_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace foothold::terrain
