// What terrain segmentation returns: planar regions with their polygons, and stage timings.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace foothold::terrain_segmentation {

/// A closed polygon in 3D, vertices counter-clockwise seen from above (last != first).
using Polygon3 = std::vector<Eigen::Vector3f>;

/// One planar region, in the frame of the input cloud.
struct PlanarRegion {
  int id = 0;
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, pointing up (normal . up > 0)
  float d = 0.0f;               // plane: normal . p + d = 0, metres
  int num_points = 0;           // supporting points after downsampling
  float rms_m = 0.0f;           // RMS point-to-plane distance of those points
  Polygon3 hull;                // convex hull of the points projected on the plane
  Polygon3 rectangle;           // minimum-area bounding rectangle, 4 corners
  Eigen::Matrix3f R_rectangle = Eigen::Matrix3f::Identity();  // columns X, Y, Z(=normal) of the
                                // rectangle frame; X along the edge closest to the stance X
  Eigen::Vector3f rectangle_center = Eigen::Vector3f::Zero();
  Eigen::Vector2f rectangle_size_m = Eigen::Vector2f::Zero();  // along X and Y
  Polygon3 outline;             // concave outline (alpha shape)
  std::vector<Polygon3> convex_pieces;  // approximate convex decomposition of the outline
  bool is_ground = false;
};

/// Milliseconds spent in each step of Algorithm 1 (the keys of regions.json's timing_ms).
struct StageTimes {
  double voxel = 0, ground = 0, normals = 0, filter = 0, grow = 0, polygons = 0, total = 0;
};

/// Labels of the downsampled points (SegmentationResult::labels).
constexpr int kLabelGround = -2;
constexpr int kLabelNone = -1;

struct SegmentationResult {
  std::vector<PlanarRegion> regions;
  StageTimes timing_ms;
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ();   // in the input frame
  /// Rotation taking input-frame vectors to the up-aligned frame (up -> +z).
  Eigen::Matrix3f R_AC = Eigen::Matrix3f::Identity();
  /// The downsampled points in the up-aligned frame and their labels (a region's index in
  /// `regions`, kLabelGround or kLabelNone), for rendering and inspection.
  std::vector<Eigen::Vector3f> points_A;
  std::vector<int> labels;
  std::size_t input_points = 0;
  double leaf_m = 0;            // voxel leaf actually used
  /// Things the caller should log (leaf enlarged, degenerate regions dropped, ...).
  std::vector<std::string> notes;
};

}  // namespace foothold::terrain_segmentation
