// fusion-bench's Open3D reference: the same depth frames and poses through
// open3d::pipelines::integration::ScalableTSDFVolume (built only when CMake finds Open3D; its
// headers stay out of everything else).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <vector>

#include "foothold/fusion/camera.hpp"

namespace foothold::fusion {

struct Open3dRun {
  std::vector<double> integrate_ms;      // per frame, wall clock
  std::vector<double> integrate_cpu_ms;  // per frame, CPU time of all the process's threads
  double extract_ms = 0.0;           // ExtractPointCloud of the whole volume, once
  std::size_t points = 0;
};

/// Integrates every depth image (CV_32FC1 metres, 0 = none) seen from X_WC[k] into a fresh
/// ScalableTSDFVolume of voxel_m voxels and truncation_m, and times each Integrate call.
Open3dRun run_open3d_scalable_tsdf(const std::vector<cv::Mat>& depth_m, const std::vector<Eigen::Isometry3d>& X_WC,
                                   const PinholeCamera& camera, double voxel_m, double truncation_m);

}  // namespace foothold::fusion
