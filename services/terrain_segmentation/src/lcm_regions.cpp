#include "foothold/terrain_segmentation/lcm_regions.hpp"

#include <foothold/common/geometry.hpp>

namespace foothold::terrain_segmentation {
namespace {

std::vector<std::vector<float>> to_rows(const Polygon3& polygon) {
  std::vector<std::vector<float>> rows;
  rows.reserve(polygon.size());
  for (const Eigen::Vector3f& p : polygon) rows.push_back({p.x(), p.y(), p.z()});
  return rows;
}

}  // namespace

foothold::planar_region_list_t to_region_list(const std::vector<PlanarRegion>& regions,
                                              int64_t utime, int64_t cloud_utime,
                                              int64_t request_id, const Eigen::Isometry3d& X_WS) {
  foothold::planar_region_list_t list;
  list.utime = utime;
  list.cloud_utime = cloud_utime;
  list.request_id = request_id;
  list.stance_frame = to_position_3d(X_WS);
  list.n_regions = static_cast<int32_t>(regions.size());
  list.regions.reserve(regions.size());
  for (const PlanarRegion& region : regions) {
    foothold::planar_region_t out;
    out.id = region.id;
    for (int a = 0; a < 3; ++a) out.normal[a] = region.normal[a];
    out.offset = region.d;
    out.num_points = region.num_points;
    out.rms_m = region.rms_m;
    out.hull = to_rows(region.hull);
    out.n_hull = static_cast<int32_t>(out.hull.size());
    for (int c = 0; c < 4; ++c) {
      for (int a = 0; a < 3; ++a) out.rectangle[c][a] = region.rectangle.size() == 4 ? region.rectangle[c][a] : 0.0f;
    }
    Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();
    X_WR.linear() = region.R_rectangle.cast<double>();
    X_WR.translation() = region.rectangle_center.cast<double>();
    out.rectangle_frame = to_position_3d(X_WR);
    out.rectangle_size[0] = region.rectangle_size_m.x();
    out.rectangle_size[1] = region.rectangle_size_m.y();
    out.outline = to_rows(region.outline);
    out.n_outline = static_cast<int32_t>(out.outline.size());
    for (const Polygon3& piece : region.convex_pieces) {
      foothold::convex_polygon_t polygon;
      polygon.vertices = to_rows(piece);
      polygon.n_vertices = static_cast<int32_t>(polygon.vertices.size());
      out.convex_pieces.push_back(std::move(polygon));
    }
    out.n_convex_pieces = static_cast<int32_t>(out.convex_pieces.size());
    list.regions.push_back(std::move(out));
  }
  return list;
}

}  // namespace foothold::terrain_segmentation
