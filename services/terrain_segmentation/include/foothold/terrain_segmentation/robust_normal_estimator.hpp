// Step 3 of Algorithm 1: robust (RANSAC) normals, and step 4: the filter by normal.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/options.hpp"

namespace foothold::terrain_segmentation {

/// Per-point normals that stay true up to a sharp edge: a least-squares (PCA) normal of a
/// neighbourhood straddling a block edge averages the two faces and rounds the edge, while
/// the consensus of the best plane through the point itself belongs to one face only.
class RobustNormalEstimator {
 public:
  /// radius_m: the neighbourhood radius the lists were built with.
  RobustNormalEstimator(const SegmentationOptions::Normals& options, double radius_m, int threads)
      : options_(options), radius_m_(radius_m), threads_(threads) {}

  /// normals[i]: unit, oriented to +z (up-aligned frame), or zero when point i has fewer
  /// than min_neighbors neighbours or a degenerate neighbourhood. residual_m[i]: RMS distance
  /// of the consensus to its fitted plane (seeds for region growing start at the flattest).
  /// Deterministic for any thread count: each point draws from its own random stream.
  void estimate(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                std::vector<Eigen::Vector3f>* normals, std::vector<float>* residual_m) const;

  /// estimate() in parts, as the lists become complete (build_neighborhoods' on_lists):
  /// start() sizes normals and residual_m for n points with none yet; estimate_range() then
  /// sets them for points [begin, end), whose lists must be complete, on the calling thread
  /// (ranges may run concurrently; scratch, one per thread, is sized on first use). The
  /// results are estimate()'s.
  static void start(std::size_t n, std::vector<Eigen::Vector3f>* normals, std::vector<float>* residual_m);
  void estimate_range(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors, std::size_t begin,
                      std::size_t end, std::vector<Eigen::Vector3f>* normals, std::vector<float>* residual_m,
                      std::vector<float>* scratch) const;

 private:
  SegmentationOptions::Normals options_;
  double radius_m_;
  int threads_;
};

/// Step 4: 1 for points whose normal is within max_angle_deg of +z (the up-aligned frame's
/// up); with the filter disabled, 1 for every point that has a normal.
std::vector<uint8_t> filter_by_normal(const std::vector<Eigen::Vector3f>& normals,
                                      const SegmentationOptions::Filter& options);

}  // namespace foothold::terrain_segmentation
