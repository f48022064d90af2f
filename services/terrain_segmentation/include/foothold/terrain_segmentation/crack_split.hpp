// Cracks inside a region's convex pieces, seen as points deep below its plane.
//
// Region growing links points up to the neighbourhood radius apart (thesis: 5 cm), so two
// coplanar cinder blocks with a 4-5 cm crack between them grow into one region, and its
// outline (an alpha shape coarse enough for sparse far sweeps) bridges the crack: a foot
// planned across it loses support (a LIDAR lab walk fell with 12.5 % of the sole over one).
// Where the crack is open to the sensor, the cloud holds its walls and floor: points whose
// xy lies inside a piece but well below the piece's plane. Each such line of points cuts
// the piece in two, a band as wide as the points spread (plus a margin) taken out.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

struct CrackOptions {
  /// Off by default: the lab course's cracks need it, and the walking stack turns it on
  /// (config/walking/terrain_segmentation.yaml); on terrain_med.pcd it costs ~10 ms.
  bool enabled = false;
  /// A point at least this far below a piece's plane (along up) is a hole in it: deeper than
  /// the LIDAR's range noise (1-3 cm) and shallower than any crack between stacked blocks.
  double min_depth_m = 0.08;
  /// Fewer hole points than this in a piece are noise, not a crack.
  std::size_t min_points = 6;
  /// Hole points within this of the crack's line belong to it (the band's half-width is
  /// their largest distance from it).
  double line_tolerance_m = 0.02;
  /// The band is at most this wide: region growing bridges gaps up to the neighbourhood
  /// radius (5 cm), and the walls' points scatter a centimetre either side.
  double max_width_m = 0.07;
  /// Each side of the band moves back this much more: the crack's edges lie between the
  /// last top point and the first wall point.
  double margin_m = 0.01;
  /// At most this many cracks cut one piece (a piece spanning two rows and two columns of
  /// blocks has two).
  int max_cracks_per_piece = 3;
};

/// Finds the points of `points_A` (up-aligned frame: up = +z) below each non-ground region's
/// convex pieces and splits the pieces along the cracks they show, in place. Pieces smaller
/// than min_piece_area_m2 after a cut are dropped. Returns the number of cuts made.
/// Deterministic: the crack lines come from a fixed search over the hole points, not from
/// random samples.
int split_pieces_at_cracks(const std::vector<Eigen::Vector3f>& points_A, const CrackOptions& options,
                           double min_piece_area_m2, std::vector<PlanarRegion>* regions_A);

}  // namespace foothold::terrain_segmentation
