#include "foothold/fusion/options_config.hpp"

#include <cmath>
#include <filesystem>

#include <foothold/common/config.hpp>
#include <foothold/common/geometry.hpp>

namespace foothold::fusion {
namespace {

double number(const Config& c, const std::string& key, double fallback, double lo, double hi) {
  const double value = c.get<double>(key, fallback);
  if (!(std::isfinite(value) && value >= lo && value <= hi))
    c.fail(key, "must be within [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return value;
}

Eigen::Isometry3d pose(const Config& c, const std::string& key, const Eigen::Isometry3d& fallback) {
  if (!c.has(key)) return fallback;
  const std::vector<double> xyz = c.get_vector(key + ".xyz", 3);
  const std::vector<double> rpy = c.has(key + ".rpy_deg") ? c.get_vector(key + ".rpy_deg", 3) : std::vector<double>{0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(xyz[i]) || std::abs(xyz[i]) > 10.0) c.fail(key + ".xyz", "must be finite and within 10 m");
    if (!std::isfinite(rpy[i]) || std::abs(rpy[i]) > 360.0) c.fail(key + ".rpy_deg", "must be finite degrees");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_from_rpy(rpy[0] * M_PI / 180.0, rpy[1] * M_PI / 180.0, rpy[2] * M_PI / 180.0);
  X.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  return X;
}

void read_sensor(const Config& c, FusionConfig* config) {
  PinholeCamera& camera = config->camera;
  camera.width = static_cast<int>(number(c, "camera.width", camera.width, 1, 8192));
  camera.height = static_cast<int>(number(c, "camera.height", camera.height, 1, 8192));
  camera.fx = number(c, "camera.fx_px", camera.fx, 1e-3, 1e6);
  camera.fy = number(c, "camera.fy_px", camera.fy, 1e-3, 1e6);
  camera.cx = number(c, "camera.cx_px", camera.cx, -1e5, 1e5);
  camera.cy = number(c, "camera.cy_px", camera.cy, -1e5, 1e5);
  camera.baseline_m = number(c, "camera.baseline_m", camera.baseline_m, 1e-4, 10.0);
  config->X_PH = pose(c, "head.pelvis_to_head", config->X_PH);
  config->X_HC = pose(c, "head.head_to_left_camera", config->X_HC);
  config->sensor_source = c.source();
}

}  // namespace

FusionConfig load_fusion_config(const std::optional<std::string>& path) {
  Config c = Config::parse("{}", "(defaults)");
  if (path) {
    c = Config::load(*path);
  } else if (std::filesystem::exists(config_path("fusion.yaml"))) {
    c = Config::load(config_path("fusion.yaml"));
  }
  FusionConfig config;
  FusionOptions& o = config.fusion;
  o.voxel_size_m = number(c, "fusion.voxel_size_m", o.voxel_size_m, 0.002, 1.0);
  if (c.has("fusion.volume_size_m")) {
    const std::vector<double> size = c.get_vector("fusion.volume_size_m", 3);
    for (int a = 0; a < 3; ++a) {
      if (!(std::isfinite(size[a]) && size[a] > 0.0 && size[a] <= 100.0))
        c.fail("fusion.volume_size_m", "each extent must be in (0, 100] m");
      o.volume_size_m[a] = size[a];
    }
  }
  o.truncation_min_m = number(c, "fusion.truncation_min_m", o.truncation_min_m, o.voxel_size_m, 1.0);
  o.truncation_max_m = number(c, "fusion.truncation_max_m", o.truncation_max_m, o.truncation_min_m, 1.0);
  o.truncation_sigmas = number(c, "fusion.truncation_sigmas", o.truncation_sigmas, 0.0, 100.0);
  o.disparity_sigma_px = number(c, "fusion.disparity_sigma_px", o.disparity_sigma_px, 0.0, 10.0);
  o.max_weight = static_cast<float>(number(c, "fusion.max_weight", o.max_weight, 1.0, 1e6));
  o.min_weight = static_cast<float>(number(c, "fusion.min_weight", o.min_weight, 0.0, o.max_weight));
  o.min_depth_m = number(c, "fusion.min_depth_m", o.min_depth_m, 0.01, 100.0);
  o.max_depth_m = number(c, "fusion.max_depth_m", o.max_depth_m, o.min_depth_m, 100.0);
  o.lookahead_m = number(c, "fusion.lookahead_m", o.lookahead_m, -50.0, 50.0);
  o.center_below_camera_m = number(c, "fusion.center_below_camera_m", o.center_below_camera_m, -50.0, 50.0);
  o.recenter_distance_m = number(c, "fusion.recenter_distance_m", o.recenter_distance_m, 1e-3, 50.0);
  o.recenter_vertical_m = number(c, "fusion.recenter_vertical_m", o.recenter_vertical_m, 1e-3, 50.0);
  o.block_sample_stride_px = static_cast<int>(number(c, "fusion.block_sample_stride_px", o.block_sample_stride_px, 1, 64));
  o.raycast_stride_px = static_cast<int>(number(c, "fusion.raycast_stride_px", o.raycast_stride_px, 1, 8));
  o.raycast_coarse_first = c.get<bool>("fusion.raycast_coarse_first", o.raycast_coarse_first);
  o.threads = static_cast<int>(number(c, "fusion.threads", o.threads, 0, 256));
  o.align_to_model = c.get<bool>("fusion.align.enabled", o.align_to_model);
  o.align_apply_correction = c.get<bool>("fusion.align.apply_correction", o.align_apply_correction);
  o.align_stride_px = static_cast<int>(number(c, "fusion.align.stride_px", o.align_stride_px, 1, 256));
  o.align_iterations = static_cast<int>(number(c, "fusion.align.iterations", o.align_iterations, 1, 50));
  o.align_min_points = static_cast<int>(number(c, "fusion.align.min_points", o.align_min_points, 1, 1e6));
  o.align_max_shift_m = number(c, "fusion.align.max_shift_m", o.align_max_shift_m, 0.0, 10.0);
  o.align_max_free_space_fraction =
      number(c, "fusion.align.max_free_space_fraction", o.align_max_free_space_fraction, 0.0, 1.0);
  o.align_outlier_bands = number(c, "fusion.align.outlier_bands", o.align_outlier_bands, 0.1, 10.0);
  o.align_reset_after = static_cast<int>(number(c, "fusion.align.reset_after_frames", o.align_reset_after, 1, 1e9));
  config.reset_jump_m = number(c, "reset_jump_m", config.reset_jump_m, 1e-3, 1e3);

  const std::string publish = c.get<std::string>("service.publish", "every_frame");
  if (publish != "every_frame" && publish != "on_request") c.fail("service.publish", "expected every_frame or on_request");
  config.publish_every_frame = publish == "every_frame";
  const std::string cloud = c.get<std::string>("service.cloud", "volume");
  if (cloud != "volume" && cloud != "view") c.fail("service.cloud", "expected volume or view");
  config.cloud_from_volume = cloud == "volume";
  config.max_pose_gap_s = number(c, "service.max_pose_gap_s", config.max_pose_gap_s, 1e-4, 10.0);
  config.octomap_resolution_m = number(c, "octomap.resolution_m", config.octomap_resolution_m, 0.005, 2.0);
  config.octomap_max_range_m = number(c, "octomap.max_range_m", config.octomap_max_range_m, 0.1, 100.0);

  read_sensor(c, &config);
  const std::string sim = config_path("multisense_sim.yaml");
  if (std::filesystem::exists(sim)) read_sensor(Config::load(sim), &config);
  return config;
}

void apply_sensor_config(const std::string& path, FusionConfig* config) { read_sensor(Config::load(path), config); }

}  // namespace foothold::fusion
