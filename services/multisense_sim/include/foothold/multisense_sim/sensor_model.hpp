// The simulated MultiSense SL and the robot it sits on: frames, the spinning Hokuyo, the
// stereo camera, and the error models, with the defaults of config/multisense_sim.yaml.
//
// Frame chain (all rigid except the spindle):
//   world W -> pelvis P (POSE_BODY) -> head H -> pre-spindle S0 -> post-spindle S1 = S0 * Rz(a)
//   -> laser L (beams in L's xy plane at angle theta from +x);  head H -> left camera C
//   (z forward, x right, y down). The spindle angle a is what PRE_SPINDLE_TO_POST_SPINDLE
//   carries: quat = (cos(a/2), 0, 0, sin(a/2)).
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "foothold/common/config.hpp"
#include "foothold/common/terrain_course.hpp"

namespace foothold::multisense_sim {

/// A box rigidly attached to the pelvis (a leg segment), seen by the LIDAR as the robot itself.
struct SelfBox {
  Eigen::Isometry3d X_PB = Eigen::Isometry3d::Identity();  // box centre in the pelvis frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          // full extents, metres
};

struct RobotModel {
  double pelvis_height_m = 0.85;   // pelvis above the stance frame (mean of the feet)
  double stance_width_m = 0.26;    // distance between the feet centres
  Eigen::Isometry3d X_PH = Eigen::Isometry3d::Identity();    // pelvis -> head
  Eigen::Isometry3d X_HS0 = Eigen::Isometry3d::Identity();   // head -> pre-spindle
  Eigen::Isometry3d X_S1L = Eigen::Isometry3d::Identity();   // post-spindle -> laser
  Eigen::Isometry3d X_HC = Eigen::Isometry3d::Identity();    // head -> left camera
  std::vector<SelfBox> self_boxes;  // legs, in the pelvis frame
};

/// Hokuyo UTM-30LX on the spindle.
struct LidarOptions {
  int beams = 1081;
  double arc_deg = 270.0;            // beams cover [-arc/2, +arc/2] in the laser's xy plane
  double line_rate_hz = 40.0;        // mirror revolutions per second; one line each
  double max_range_m = 30.0;
  double min_range_m = 0.1;
  double spindle_rpm = 5.0;          // default commanded spindle speed
  double sweep_start_deg = 0.0;      // spindle angle where a one-shot sweep begins
  // Range noise: sigma grows linearly from near to far over [0, noise_far_range_m].
  double range_sigma_near_m = 0.01;
  double range_sigma_far_m = 0.03;
  double noise_far_range_m = 10.0;
  // Mixed returns: when the beam footprint (half-angle footprint_deg) straddles an occluding
  // edge (two objects whose ranges and planes differ by more than min_depth_jump_m), the
  // return lies between them along the beam with this probability.
  bool flying_points = true;
  double footprint_deg = 0.25;
  double min_depth_jump_m = 0.05;
  double flying_probability = 0.7;
  bool self_observation = true;      // legs are seen (labelled self)
  bool dropouts = true;
  double dropout_probability = 0.005;      // any beam
  double grazing_dropout_deg = 80.0;       // incidence beyond this ...
  double grazing_dropout_probability = 0.5;  // ... drops this often
  double intensity_scale = 4000.0;   // intensity of a white surface at normal incidence

  /// Seconds between two beams: the mirror turns 360 degrees per line.
  double beam_period_s() const { return 1.0 / (line_rate_hz * 360.0 / (arc_deg / (beams - 1))); }
  /// Seconds from the first to the last beam of a line.
  double line_duration_s() const { return beam_period_s() * (beams - 1); }
};

/// Pinhole left camera and the SGM-like disparity error model.
struct StereoOptions {
  int width = 1024, height = 544;
  double fx_px = 556.0, fy_px = 556.0, cx_px = 511.5, cy_px = 271.5;
  double baseline_m = 0.07;
  double rate_hz = 15.0;
  // CAMERA's left image goes out as JPEG at this quality, as the MultiSense driver sends it
  // (raw, it is 557 kB of the 931 kB a frame sends; JPEG, 141 kB); 0 sends raw GRAY.
  int left_jpeg_quality = 90;
  double min_disparity_px = 1.0;     // beyond fx * b / min (39 m): no match
  double max_disparity_px = 128.0;   // the matcher's search range: nearer is no match
  double near_clip_m = 0.05;
  // Sub-pixel noise: sigma from sigma_min (facing the camera) to sigma_max (at
  // slant_max_deg incidence and beyond).
  double sigma_min_px = 0.1;
  double sigma_max_px = 0.3;
  double slant_max_deg = 75.0;
  // Wavy edges: the nearer side of a disparity edge bleeds 0..edge_amplitude_px pixels into the
  // farther, varying smoothly along the edge with period edge_period_px.
  bool wavy_edges = true;
  double edge_jump_px = 1.0;
  double edge_amplitude_px = 3.0;
  double edge_period_px = 40.0;
  bool occlusion_holes = true;       // pixels the right camera cannot see have no match
  // Speckles: small connected blobs of spurious disparity, offset from the truth by
  // speckle_offset_min..max px, each under speckle_max_area_px (a 4000 px filter removes them).
  bool speckles = true;
  double speckles_per_frame = 8.0;
  int speckle_min_area_px = 20;
  int speckle_max_area_px = 3000;
  double speckle_offset_min_px = 3.0;
  double speckle_offset_max_px = 15.0;
  // Holes: blobs of no match (textureless or low-confidence patches).
  bool holes = true;
  double holes_per_frame = 3.0;
  int hole_min_area_px = 100;
  int hole_max_area_px = 3000;
};

struct SimOptions {
  RobotModel robot;
  LidarOptions lidar;
  StereoOptions stereo;
  double walkable_slope_deg = 25.0;  // truth faces: no steeper than this
  int truth_min_points = 20;         // a face is "visible" in a sweep with this many returns

  /// Defaults overridden by the file; throws ConfigError naming file, line and key for a
  /// missing-type, non-finite or out-of-range value.
  static SimOptions from_config(const Config& config);
  /// Defaults only (the same numbers as config/multisense_sim.yaml ships).
  static SimOptions defaults();
};

/// Stance frame on the course: at (x, y) with the given yaw, its z the mean height of the
/// surfaces under the two feet.
Eigen::Isometry3d stance_on_course(const terrain::World& world, const RobotModel& robot, double x,
                                   double y, double yaw_rad);
/// Pelvis pose for a stance frame (pelvis_height_m above it, same yaw).
Eigen::Isometry3d pelvis_from_stance(const RobotModel& robot, const Eigen::Isometry3d& X_WS);
/// Left camera pose for a pelvis pose.
Eigen::Isometry3d left_camera_from_pelvis(const RobotModel& robot, const Eigen::Isometry3d& X_WP);

}  // namespace foothold::multisense_sim
