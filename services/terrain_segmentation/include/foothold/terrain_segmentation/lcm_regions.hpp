// PlanarRegion -> foothold.planar_region_t (TERRAIN_REGIONS), the one place the library's
// result meets the wire format.
#pragma once

#include <Eigen/Geometry>

#include <foothold/planar_region_list_t.hpp>

#include <cstdint>
#include <vector>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

/// The regions (world frame) as a planar_region_list_t; X_WS is the stance frame the
/// rectangles were oriented to.
foothold::planar_region_list_t to_region_list(const std::vector<PlanarRegion>& regions,
                                              int64_t utime, int64_t cloud_utime,
                                              int64_t request_id, const Eigen::Isometry3d& X_WS);

}  // namespace foothold::terrain_segmentation
