// Step 6 of Algorithm 1: polygons of a planar region (thesis Sec. 3 and 4.1.1).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "foothold/terrain_segmentation/options.hpp"
#include "foothold/terrain_segmentation/planar_region.hpp"
#include "foothold/terrain_segmentation/plane.hpp"

namespace foothold::terrain_segmentation {

using Polygon2 = std::vector<Eigen::Vector2f>;

/// Signed area, positive for counter-clockwise vertices.
double signed_area(const Polygon2& polygon);

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear vertices.
/// Fewer than 3 vertices when the points are collinear or coincident.
Polygon2 convex_hull(Polygon2 points);

struct Rectangle2 {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();
  Eigen::Vector2f axis_x = Eigen::Vector2f::UnitX();  // unit; axis_y = perp(axis_x)
  Eigen::Vector2f size = Eigen::Vector2f::Zero();     // along axis_x, axis_y
  /// Corners counter-clockwise, starting at -x/2, -y/2.
  Polygon2 corners() const;
};

/// Minimum-area bounding rectangle of a convex CCW polygon (rotating calipers: one side of
/// the optimum lies on a hull edge, and the extreme vertices advance monotonically). Its
/// axis_x is then the rectangle edge direction closest to `preferred_x`.
Rectangle2 min_area_rectangle(const Polygon2& hull, const Eigen::Vector2f& preferred_x);

/// Concave outline of a point set: its alpha shape, computed as the morphological closing of
/// the points by a disc of radius alpha_m (the alpha hull is exactly the complement of the
/// union of the empty alpha-discs, which is that closing) on a raster of resolution_m, traced
/// and simplified to within simplify_m. CCW. Empty when the points are too few.
Polygon2 concave_outline(const Polygon2& points, double alpha_m, double resolution_m,
                         double simplify_m);

/// Approximate convex decomposition (thesis 4.1.1): while a notch of the polygon lies deeper
/// than notch_depth_m below its convex hull, cut the polygon at the deepest notch along the
/// shortest interior diagonal that resolves it. Returns the convex hulls of the pieces
/// (CCW), dropping pieces under min_piece_area_m2.
std::vector<Polygon2> convex_decomposition(const Polygon2& polygon, double notch_depth_m,
                                           double min_piece_area_m2);

/// Fits every polygon of one region, in the up-aligned frame. The plane frame's X is the
/// stance X projected on the plane. Returns false (region unusable) when the hull of the
/// points is degenerate, smaller than min_area_m2 or narrower than min_width_m.
class PolygonFitter {
 public:
  explicit PolygonFitter(const SegmentationOptions::Polygons& options) : options_(options) {}
  bool fit(const std::vector<Eigen::Vector3f>& points, const std::vector<uint32_t>& indices,
           const Plane& plane, const Eigen::Vector3f& stance_x, PlanarRegion* region) const;

 private:
  SegmentationOptions::Polygons options_;
};

}  // namespace foothold::terrain_segmentation
