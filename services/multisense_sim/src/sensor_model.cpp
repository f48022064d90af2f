#include "foothold/multisense_sim/sensor_model.hpp"

#include "foothold/common/geometry.hpp"

#include <cmath>

namespace foothold::multisense_sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Isometry3d pose_xyz_rpy_deg(double x, double y, double z, double r, double p, double w) {
  return make_isometry(x, y, z, r * kDegToRad, p * kDegToRad, w * kDegToRad);
}

double number(const Config& c, const std::string& key, double fallback, double lo, double hi) {
  const double v = c.get<double>(key, fallback);
  if (!std::isfinite(v)) c.fail(key, "must be finite");
  if (v < lo || v > hi) {
    c.fail(key, std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

int integer(const Config& c, const std::string& key, int fallback, int lo, int hi) {
  const int v = c.get<int>(key, fallback);
  if (v < lo || v > hi) {
    c.fail(key, std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

// {xyz: [x, y, z], rpy_deg: [roll, pitch, yaw]}
Eigen::Isometry3d pose(const Config& c, const std::string& key, const Eigen::Isometry3d& fallback) {
  if (!c.has(key)) return fallback;
  const std::vector<double> xyz = c.get_vector(key + ".xyz", 3);
  const std::vector<double> rpy =
      c.has(key + ".rpy_deg") ? c.get_vector(key + ".rpy_deg", 3) : std::vector<double>{0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(xyz[i]) || std::abs(xyz[i]) > 10.0) c.fail(key + ".xyz", "must be finite and within 10 m");
    if (!std::isfinite(rpy[i]) || std::abs(rpy[i]) > 360.0) c.fail(key + ".rpy_deg", "must be finite degrees");
  }
  return pose_xyz_rpy_deg(xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]);
}

}  // namespace

SimOptions SimOptions::defaults() {
  SimOptions o;
  RobotModel& r = o.robot;
  // The head sits 0.68 m above the pelvis, pitched 40 degrees down to watch the terrain.
  r.X_PH = pose_xyz_rpy_deg(0.06, 0.0, 0.68, 0, 40, 0);
  // The spindle turns about the head's forward axis.
  r.X_HS0 = pose_xyz_rpy_deg(0.03, 0.0, 0.09, 0, 90, 0);
  // The Hokuyo's centre beam lies along the spindle axis; its scan plane contains the axis,
  // so the blind 90 degrees of the scanner point back into the head.
  r.X_S1L = pose_xyz_rpy_deg(0.0, 0.0, 0.035, 0, -90, 0);
  r.X_HC = pose_xyz_rpy_deg(0.05, 0.035, -0.01, -90, 0, -90);
  for (double side : {1.0, -1.0}) {
    const double y = side * r.stance_width_m / 2;
    SelfBox thigh, shin, foot;
    thigh.X_PB = pose_xyz_rpy_deg(0.0, y, -0.22, 0, 0, 0);
    thigh.size = {0.16, 0.14, 0.36};
    shin.X_PB = pose_xyz_rpy_deg(0.02, y, -0.59, 0, 0, 0);
    shin.size = {0.12, 0.11, 0.36};
    foot.X_PB = pose_xyz_rpy_deg(0.04, y, -0.81, 0, 0, 0);
    foot.size = {0.25, 0.15, 0.08};
    r.self_boxes.insert(r.self_boxes.end(), {thigh, shin, foot});
  }
  return o;
}

SimOptions SimOptions::from_config(const Config& c) {
  SimOptions o = defaults();
  RobotModel& r = o.robot;
  r.pelvis_height_m = number(c, "robot.pelvis_height_m", r.pelvis_height_m, 0.3, 2.0);
  r.stance_width_m = number(c, "robot.stance_width_m", r.stance_width_m, 0.05, 0.8);
  r.X_PH = pose(c, "head.pelvis_to_head", r.X_PH);
  r.X_HS0 = pose(c, "head.head_to_pre_spindle", r.X_HS0);
  r.X_S1L = pose(c, "head.spindle_to_laser", r.X_S1L);
  r.X_HC = pose(c, "head.head_to_left_camera", r.X_HC);
  if (c.has("robot.self_boxes")) {
    r.self_boxes.clear();
    const std::vector<Config> boxes = c.list("robot.self_boxes");
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      SelfBox b;
      b.X_PB = pose(boxes[i], "pose", Eigen::Isometry3d::Identity());
      const std::vector<double> size = boxes[i].get_vector("size", 3);
      for (double s : size) {
        if (!(s > 0.0 && s < 3.0)) boxes[i].fail("size", "sides must be in (0, 3) m");
      }
      b.size = {size[0], size[1], size[2]};
      r.self_boxes.push_back(b);
    }
  }

  LidarOptions& l = o.lidar;
  l.beams = integer(c, "lidar.beams", l.beams, 2, 100000);
  l.arc_deg = number(c, "lidar.arc_deg", l.arc_deg, 1, 360);
  l.line_rate_hz = number(c, "lidar.line_rate_hz", l.line_rate_hz, 1, 1000);
  l.max_range_m = number(c, "lidar.max_range_m", l.max_range_m, 0.5, 200);
  l.min_range_m = number(c, "lidar.min_range_m", l.min_range_m, 0, l.max_range_m);
  l.spindle_rpm = number(c, "lidar.spindle_rpm", l.spindle_rpm, -60, 60);
  l.sweep_start_deg = number(c, "lidar.sweep_start_deg", l.sweep_start_deg, -360, 360);
  l.range_sigma_near_m = number(c, "lidar.range_sigma_near_m", l.range_sigma_near_m, 0, 1);
  l.range_sigma_far_m = number(c, "lidar.range_sigma_far_m", l.range_sigma_far_m, 0, 1);
  l.noise_far_range_m = number(c, "lidar.noise_far_range_m", l.noise_far_range_m, 0.1, 200);
  l.flying_points = c.get<bool>("lidar.flying_points.enabled", l.flying_points);
  l.footprint_deg = number(c, "lidar.flying_points.footprint_deg", l.footprint_deg, 0, 5);
  l.min_depth_jump_m = number(c, "lidar.flying_points.min_depth_jump_m", l.min_depth_jump_m, 0, 10);
  l.flying_probability = number(c, "lidar.flying_points.probability", l.flying_probability, 0, 1);
  l.self_observation = c.get<bool>("lidar.self_observation", l.self_observation);
  l.dropouts = c.get<bool>("lidar.dropouts.enabled", l.dropouts);
  l.dropout_probability = number(c, "lidar.dropouts.probability", l.dropout_probability, 0, 1);
  l.grazing_dropout_deg = number(c, "lidar.dropouts.grazing_deg", l.grazing_dropout_deg, 0, 90);
  l.grazing_dropout_probability =
      number(c, "lidar.dropouts.grazing_probability", l.grazing_dropout_probability, 0, 1);
  l.intensity_scale = number(c, "lidar.intensity_scale", l.intensity_scale, 0, 1e6);

  StereoOptions& s = o.stereo;
  s.width = integer(c, "camera.width", s.width, 16, 4096);
  s.height = integer(c, "camera.height", s.height, 16, 4096);
  s.fx_px = number(c, "camera.fx_px", s.fx_px, 1, 1e5);
  s.fy_px = number(c, "camera.fy_px", s.fy_px, 1, 1e5);
  s.cx_px = number(c, "camera.cx_px", s.cx_px, 0, s.width);
  s.cy_px = number(c, "camera.cy_px", s.cy_px, 0, s.height);
  s.baseline_m = number(c, "camera.baseline_m", s.baseline_m, 0.001, 2);
  s.rate_hz = number(c, "camera.rate_hz", s.rate_hz, 0.1, 120);
  s.left_jpeg_quality = integer(c, "camera.left_jpeg_quality", s.left_jpeg_quality, 0, 100);
  s.min_disparity_px = number(c, "camera.min_disparity_px", s.min_disparity_px, 0.0625, 1000);
  s.max_disparity_px = number(c, "camera.max_disparity_px", s.max_disparity_px, s.min_disparity_px, 4000);
  s.sigma_min_px = number(c, "camera.noise.sigma_min_px", s.sigma_min_px, 0, 10);
  s.sigma_max_px = number(c, "camera.noise.sigma_max_px", s.sigma_max_px, s.sigma_min_px, 10);
  s.slant_max_deg = number(c, "camera.noise.slant_max_deg", s.slant_max_deg, 1, 89);
  s.wavy_edges = c.get<bool>("camera.wavy_edges.enabled", s.wavy_edges);
  s.edge_jump_px = number(c, "camera.wavy_edges.jump_px", s.edge_jump_px, 0.1, 100);
  s.edge_amplitude_px = number(c, "camera.wavy_edges.amplitude_px", s.edge_amplitude_px, 0, 50);
  s.edge_period_px = number(c, "camera.wavy_edges.period_px", s.edge_period_px, 2, 10000);
  s.occlusion_holes = c.get<bool>("camera.occlusion_holes", s.occlusion_holes);
  s.speckles = c.get<bool>("camera.speckles.enabled", s.speckles);
  s.speckles_per_frame = number(c, "camera.speckles.per_frame", s.speckles_per_frame, 0, 1000);
  s.speckle_min_area_px = integer(c, "camera.speckles.min_area_px", s.speckle_min_area_px, 1, 100000);
  s.speckle_max_area_px =
      integer(c, "camera.speckles.max_area_px", s.speckle_max_area_px, s.speckle_min_area_px, 100000);
  s.speckle_offset_min_px = number(c, "camera.speckles.offset_min_px", s.speckle_offset_min_px, 0.5, 500);
  s.speckle_offset_max_px =
      number(c, "camera.speckles.offset_max_px", s.speckle_offset_max_px, s.speckle_offset_min_px, 500);
  s.holes = c.get<bool>("camera.holes.enabled", s.holes);
  s.holes_per_frame = number(c, "camera.holes.per_frame", s.holes_per_frame, 0, 1000);
  s.hole_min_area_px = integer(c, "camera.holes.min_area_px", s.hole_min_area_px, 1, 1000000);
  s.hole_max_area_px = integer(c, "camera.holes.max_area_px", s.hole_max_area_px, s.hole_min_area_px, 1000000);

  o.walkable_slope_deg = number(c, "truth.walkable_slope_deg", o.walkable_slope_deg, 0, 89);
  o.truth_min_points = integer(c, "truth.min_points", o.truth_min_points, 1, 1000000);
  return o;
}

Eigen::Isometry3d stance_on_course(const terrain::World& world, const RobotModel& robot, double x,
                                   double y, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const double half = robot.stance_width_m / 2;
  double z_sum = 0.0;
  for (double side : {1.0, -1.0}) {
    terrain::RayHit hit;
    const double fx = x - s * side * half, fy = y + c * side * half;
    z_sum += world.surface_below(fx, fy, 100.0, &hit) ? hit.point_W.z() : world.course().ground_z;
  }
  return make_isometry(x, y, z_sum / 2, 0, 0, yaw_rad);
}

Eigen::Isometry3d pelvis_from_stance(const RobotModel& robot, const Eigen::Isometry3d& X_WS) {
  Eigen::Isometry3d X_WP = X_WS;
  X_WP.translation().z() += robot.pelvis_height_m;
  return X_WP;
}

Eigen::Isometry3d left_camera_from_pelvis(const RobotModel& robot, const Eigen::Isometry3d& X_WP) {
  return X_WP * robot.X_PH * robot.X_HC;
}

}  // namespace foothold::multisense_sim
