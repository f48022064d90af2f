// Step 1 of Algorithm 1: voxel-grid downsampling.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace foothold::terrain_segmentation {

/// Replaces the points in each occupied cube of edge leaf_m (cubes aligned to the origin) by
/// their centroid. Non-finite points are skipped. Returns false, leaving *out unspecified, as
/// soon as more than max_voxels cubes are occupied, so memory stays bounded on huge clouds.
/// The same output for any thread count.
bool voxel_downsample(const std::vector<Eigen::Vector3f>& points, double leaf_m,
                      std::size_t max_voxels, std::vector<Eigen::Vector3f>* out, int threads = 1);

}  // namespace foothold::terrain_segmentation
