// config/fusion.yaml -> the fusion options, the service settings and the sensor model.
#pragma once

#include <Eigen/Geometry>

#include <optional>
#include <string>

#include "foothold/fusion/camera.hpp"
#include "foothold/fusion/tsdf_fusion.hpp"

namespace foothold::fusion {

struct FusionConfig {
  FusionOptions fusion;
  /// Camera moves over this between consecutive frames reset the volume, metres.
  double reset_jump_m = 0.5;

  // LCM service.
  /// true: CAMERA_FUSED and STEREO_FUSED_CLOUD after every frame; false: only when a
  /// SEGMENTATION_REQUEST (source STEREO or CONFIGURED) arrives.
  bool publish_every_frame = true;
  /// STEREO_FUSED_CLOUD holds the whole volume's surface ("volume") or the raycast view ("view").
  bool cloud_from_volume = true;
  /// A frame whose nearest POSE_BODY is further away in time than this has no pose, seconds.
  double max_pose_gap_s = 0.1;

  // Sensor: the left camera and where it sits on the robot (pelvis P -> head H -> camera C).
  PinholeCamera camera;
  Eigen::Isometry3d X_PH = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_HC = Eigen::Isometry3d::Identity();
  std::string sensor_source;  // the file the camera and extrinsics came from

  // OctoMap of LIDAR_SWEEP_CLOUD: coarse occupancy for swing-path and occlusion queries (the
  // surfaces themselves come from the 2 cm TSDF). 10 cm leaves and 8 m rays insert a sweep
  // 15x faster than 5 cm and 10 m (fusion-bench) and still cover the next steps' region.
  double octomap_resolution_m = 0.10;
  double octomap_max_range_m = 8.0;
};

/// Reads `path`, else config/fusion.yaml when it exists, else uses the defaults. The camera
/// (camera.width, height, fx_px, fy_px, cx_px, cy_px, baseline_m) and head extrinsics
/// (head.pelvis_to_head, head.head_to_left_camera as {xyz: [m], rpy_deg: [r, p, y]},
/// R = Rz Ry Rx) are read from config/multisense_sim.yaml when that file exists, so the
/// simulator and fusion cannot disagree; otherwise from the same keys in the fusion file.
/// Throws foothold::ConfigError naming the file and key on a bad value.
FusionConfig load_fusion_config(const std::optional<std::string>& path);

/// Reads the camera and head keys above from one more MultiSense file (`path`) over
/// `config`: a key it lacks keeps its value (config/walking/multisense_stereo.yaml pitches
/// only the neck). Throws foothold::ConfigError naming the file and key.
void apply_sensor_config(const std::string& path, FusionConfig* config);

}  // namespace foothold::fusion
