// Thesis Algorithm 1: point cloud -> planar regions with polygons.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <stdexcept>
#include <vector>

#include "foothold/terrain_segmentation/options.hpp"
#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

/// Thrown for clouds that cannot be segmented (empty, no finite point, too large).
class SegmentationError : public std::runtime_error {
 public:
  explicit SegmentationError(const std::string& what) : std::runtime_error(what) {}
};

/// Segments a cloud (frame C, metres) into planar regions.
///  - up_C: the gravity direction in C (world-frame clouds: +z). nullopt: the normal of the
///    dominant plane (estimate_up).
///  - X_CS: the stance frame (mean of the feet, X forward) in C; rectangles align their X
///    with its X axis, and the crop is centred on it.
///  - viewpoint_C: where the sensor was (a LIDAR sweep: the head; roughly is enough, 10 cm
///    off moves a point by about a millimetre). Range noise moves a return along its beam,
///    so orthogonally onto the plane a face's returns spread past its edges by the noise's
///    horizontal part (1 to 3 cm on the MultiSense at 2 m); along the beam onto the plane
///    they land where the beam hit. With a viewpoint the polygons are fitted that way
///    (where that lands a point nearer its region's centre than orthogonally: returns off
///    the face, such as a riser's foot, land past the face along their beams); nullopt:
///    orthogonally.
/// Every region geometry in the result is in C; normals point along up. Throws
/// SegmentationError for an empty cloud, one without finite points, or one over
/// max_input_points; a cloud without any region is a valid result with no regions.
SegmentationResult segment_terrain(const std::vector<Eigen::Vector3f>& points_C,
                                   const SegmentationOptions& options,
                                   const std::optional<Eigen::Vector3f>& up_C = std::nullopt,
                                   const Eigen::Isometry3f& X_CS = Eigen::Isometry3f::Identity(),
                                   const std::optional<Eigen::Vector3f>& viewpoint_C = std::nullopt);

}  // namespace foothold::terrain_segmentation
