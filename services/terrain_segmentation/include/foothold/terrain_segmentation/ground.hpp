// The gravity direction of a file cloud, and step 2 of Algorithm 1: ground removal.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

#include "foothold/terrain_segmentation/options.hpp"
#include "foothold/terrain_segmentation/plane.hpp"

namespace foothold::terrain_segmentation {

/// RANSAC: the plane with most points within inlier_m among `candidates` (indices into points,
/// evenly subsampled to sample_points), restricted to normals within max_tilt_deg of `axis`,
/// refined by least squares on its inliers and oriented along `axis`. Deterministic (fixed
/// seed), the same for any thread count. nullopt when no such plane has at least 3 inliers.
std::optional<Plane> fit_dominant_plane(const std::vector<Eigen::Vector3f>& points,
                                        const std::vector<uint32_t>& candidates,
                                        const Eigen::Vector3f& axis, int iterations,
                                        double inlier_m, double max_tilt_deg, int sample_points,
                                        int threads = 1);

/// "Up" for a cloud without a pose: the normal of its dominant plane near the cloud's z axis
/// (the ground of a terrain scan), unit, with a positive z. nullopt when there is no plane.
std::optional<Eigen::Vector3f> estimate_up(const std::vector<Eigen::Vector3f>& points,
                                           const SegmentationOptions::Up& options, int threads = 1);

struct GroundModel {
  std::optional<Plane> plane;         // nullopt: no ground found (or removal off)
  std::vector<uint8_t> is_ground;     // per point, 1 = within inlier_m of the plane
  float z5_m = 0.0f;                  // the height percentile the band was centred on
};

/// Step 2, in the up-aligned frame (z up): z5 = the percentile of the heights; the RANSAC
/// ground plane among points within z5 +- band (or all points, Mode::kNoBand); marks its
/// inliers. Mode::kOff marks nothing.
GroundModel find_ground(const std::vector<Eigen::Vector3f>& points_A,
                        const SegmentationOptions::Ground& options, int threads = 1);

}  // namespace foothold::terrain_segmentation
