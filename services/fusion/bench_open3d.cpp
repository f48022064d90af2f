#include "bench_open3d.hpp"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>

#include <time.h>

#include <cstring>

#include <foothold/common/time.hpp>

namespace foothold::fusion {
namespace {

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

}  // namespace

Open3dRun run_open3d_scalable_tsdf(const std::vector<cv::Mat>& depth_m, const std::vector<Eigen::Isometry3d>& X_WC,
                                   const PinholeCamera& camera, double voxel_m, double truncation_m) {
  namespace o3d = open3d;
  // Open3D's defaults: 16^3-voxel units, one pixel in 4 x 4 allocates units (as our blocks).
  o3d::pipelines::integration::ScalableTSDFVolume volume(voxel_m, truncation_m,
                                                         o3d::pipelines::integration::TSDFVolumeColorType::NoColor);
  const o3d::camera::PinholeCameraIntrinsic intrinsic(camera.width, camera.height, camera.fx, camera.fy, camera.cx,
                                                      camera.cy);
  o3d::geometry::RGBDImage rgbd;
  rgbd.depth_.Prepare(camera.width, camera.height, 1, 4);  // float metres: Open3D uses them as they are
  Open3dRun run;
  for (std::size_t k = 0; k < depth_m.size(); ++k) {
    for (int v = 0; v < camera.height; ++v)
      std::memcpy(rgbd.depth_.PointerAt<float>(0, v), depth_m[k].ptr<float>(v), sizeof(float) * camera.width);
    const Eigen::Matrix4d X_CW = X_WC[k].inverse().matrix();  // Open3D's extrinsic: world -> camera
    const double cpu_before = process_cpu_ms();
    const Stopwatch stopwatch;
    volume.Integrate(rgbd, intrinsic, X_CW);
    run.integrate_ms.push_back(stopwatch.elapsed_ms());
    run.integrate_cpu_ms.push_back(process_cpu_ms() - cpu_before);
  }
  const Stopwatch stopwatch;
  run.points = volume.ExtractPointCloud()->points_.size();
  run.extract_ms = stopwatch.elapsed_ms();
  return run;
}

}  // namespace foothold::fusion
