#include "foothold/multisense_sim/lidar.hpp"

#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"

#include <cmath>
#include <limits>

namespace foothold::multisense_sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

double albedo_of(int box) {
  if (box == -1) return 0.45;  // ground
  if (box < 0) return 0.25;    // the robot's dark legs
  // Cinder blocks differ a little from one another.
  const uint32_t h = static_cast<uint32_t>(box) * 2654435761u;
  return 0.5 + 0.2 * static_cast<double>(h >> 24) / 255.0;
}

Eigen::Isometry3d rotation_z(double angle_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

}  // namespace

LidarSimulator::LidarSimulator(const terrain::World& world, const RobotModel& robot,
                               const LidarOptions& options, uint64_t seed)
    : world_(world), robot_(robot), options_(options), rng_(seed) {
  require(options.beams >= 2, "lidar.beams must be at least 2");
  for (const SelfBox& b : robot_.self_boxes) self_X_BP_.push_back(b.X_PB.inverse());
}

Eigen::Isometry3d LidarSimulator::laser_pose(const Eigen::Isometry3d& X_WP, double spindle_rad) const {
  return X_WP * robot_.X_PH * robot_.X_HS0 * rotation_z(spindle_rad) * robot_.X_S1L;
}

bool LidarSimulator::cast(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W,
                          const Eigen::Isometry3d& X_PW, Return* out) const {
  terrain::RayHit hit;
  bool found = world_.raycast(origin_W, dir_W, options_.max_range_m, &hit);
  if (found) {
    out->range = hit.range;
    out->normal_W = hit.normal_W;
    out->box = hit.box;
    out->face = hit.face;
  }
  if (!options_.self_observation) return found;
  const Eigen::Vector3d o_P = X_PW * origin_W;
  const Eigen::Vector3d d_P = X_PW.linear() * dir_W;
  for (std::size_t b = 0; b < self_X_BP_.size(); ++b) {
    const Eigen::Vector3d o = self_X_BP_[b] * o_P;
    const Eigen::Vector3d d = self_X_BP_[b].linear() * d_P;
    const Eigen::Vector3d half = 0.5 * robot_.self_boxes[b].size;
    double t_enter = -std::numeric_limits<double>::infinity();
    double t_exit = std::numeric_limits<double>::infinity();
    int axis = -1;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      if (std::abs(d[k]) < 1e-15) {
        miss = std::abs(o[k]) > half[k];
        continue;
      }
      double t0 = (-half[k] - o[k]) / d[k], t1 = (half[k] - o[k]) / d[k];
      if (t0 > t1) std::swap(t0, t1);
      if (t0 > t_enter) t_enter = t0, axis = k;
      t_exit = std::min(t_exit, t1);
      miss = t_enter > t_exit;
    }
    if (miss || axis < 0 || t_enter <= 0.0 || (found && t_enter >= out->range) ||
        t_enter > options_.max_range_m) {
      continue;
    }
    Eigen::Vector3d n_B = Eigen::Vector3d::Zero();
    n_B[axis] = d[axis] > 0 ? -1.0 : 1.0;
    out->range = t_enter;
    out->normal_W = X_PW.linear().transpose() * (robot_.self_boxes[b].X_PB.linear() * n_B);
    out->box = -2;
    out->face = -1;
    found = true;
  }
  return found;
}

void LidarSimulator::simulate_line(int64_t utime_end, double spindle_end_rad,
                                   double spindle_rate_rad_s, const Eigen::Isometry3d& X_WP_start,
                                   const Eigen::Isometry3d& X_WP_end, ScanLine* line) {
  const LidarOptions& o = options_;
  const int n = o.beams;
  const double dt = o.beam_period_s();
  line->utime = utime_end;
  line->utime_start = utime_end - static_cast<int64_t>(std::llround(o.line_duration_s() * 1e6));
  line->spindle_end_rad = spindle_end_rad;
  line->spindle_start_rad = spindle_end_rad - spindle_rate_rad_s * o.line_duration_s();
  line->radstep = o.arc_deg * kDegToRad / (n - 1);
  line->rad0 = -0.5 * o.arc_deg * kDegToRad;
  line->ranges.assign(n, 0.0f);
  line->intensities.assign(n, 0.0f);
  line->labels.assign(n, kNone);
  line->points_W.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  line->hit_box.assign(n, -2);
  line->hit_face.assign(n, -1);

  const bool moving = !X_WP_start.isApprox(X_WP_end, 1e-12);
  const Eigen::Isometry3d X_PS0 = robot_.X_PH * robot_.X_HS0;
  Eigen::Isometry3d X_WP = X_WP_end;
  Eigen::Isometry3d X_PW = X_WP.inverse();
  Eigen::Isometry3d X_WS0 = X_WP * X_PS0;
  const double tan_fp = std::tan(o.footprint_deg * kDegToRad);
  const double cos_grazing = std::cos(o.grazing_dropout_deg * kDegToRad);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);

  for (int i = 0; i < n; ++i) {
    const double before_end_s = (n - 1 - i) * dt;
    if (moving) {
      X_WP = interpolate(X_WP_start, X_WP_end, static_cast<double>(i) / (n - 1));
      X_PW = X_WP.inverse();
      X_WS0 = X_WP * X_PS0;
    }
    const Eigen::Isometry3d X_WL =
        X_WS0 * rotation_z(spindle_end_rad - spindle_rate_rad_s * before_end_s) * robot_.X_S1L;
    const double theta = line->rad0 + i * line->radstep;
    const Eigen::Vector3d dir_L(std::cos(theta), std::sin(theta), 0.0);
    const Eigen::Vector3d origin = X_WL.translation();
    const Eigen::Vector3d dir = X_WL.linear() * dir_L;

    Return center;
    if (!cast(origin, dir, X_PW, &center)) continue;
    double range = center.range;
    int8_t label = center.box == -2 ? kSelf : kSurface;

    if (o.flying_points && tan_fp > 0.0) {
      // The beam's footprint: four rays at its rim, in and across the scan plane. A mixed
      // return needs an occluding edge inside it: the nearest and farthest of the five hits
      // lie on different objects, more than min_depth_jump_m apart in range, and neither lies
      // on the other's plane (so seams between coplanar blocks, concave corners and grazing
      // views of one surface give no flying points).
      const Eigen::Vector3d tangent_L(-std::sin(theta), std::cos(theta), 0.0);
      const Eigen::Vector3d rim_L[4] = {dir_L + tan_fp * tangent_L, dir_L - tan_fp * tangent_L,
                                        dir_L + tan_fp * Eigen::Vector3d::UnitZ(),
                                        dir_L - tan_fp * Eigen::Vector3d::UnitZ()};
      Return near = center, far = center;
      Eigen::Vector3d near_dir = dir, far_dir = dir;
      for (const Eigen::Vector3d& r : rim_L) {
        const Eigen::Vector3d rim_dir = (X_WL.linear() * r).normalized();
        Return side;
        if (!cast(origin, rim_dir, X_PW, &side)) continue;
        if (side.range < near.range) near = side, near_dir = rim_dir;
        if (side.range > far.range) far = side, far_dir = rim_dir;
      }
      if (far.range - near.range > o.min_depth_jump_m && near.box != far.box) {
        const Eigen::Vector3d p_near = origin + near.range * near_dir;
        const Eigen::Vector3d p_far = origin + far.range * far_dir;
        const double gap = std::min(std::abs(near.normal_W.dot(p_far - p_near)),
                                    std::abs(far.normal_W.dot(p_near - p_far)));
        if (gap > o.min_depth_jump_m && uniform(rng_) < o.flying_probability) {
          range = near.range + (0.1 + 0.8 * uniform(rng_)) * (far.range - near.range);
          label = kFlying;
        }
      }
    }

    const double cos_incidence = std::abs(center.normal_W.dot(dir));
    if (o.dropouts) {
      double p = o.dropout_probability;
      if (cos_incidence < cos_grazing) p += o.grazing_dropout_probability;
      if (uniform(rng_) < p) continue;
    }
    const double sigma =
        o.range_sigma_near_m + (o.range_sigma_far_m - o.range_sigma_near_m) *
                                   std::min(1.0, range / o.noise_far_range_m);
    range += sigma * gauss(rng_);
    if (range < o.min_range_m || range > o.max_range_m) continue;

    double intensity = o.intensity_scale * albedo_of(center.box) * (0.25 + 0.75 * cos_incidence);
    if (label == kFlying) intensity *= 0.5;  // part of the light missed the nearer surface
    intensity = std::max(0.0, intensity + 30.0 * gauss(rng_));

    line->ranges[i] = static_cast<float>(range);
    line->intensities[i] = static_cast<float>(intensity);
    line->labels[i] = label;
    line->points_W[i] = (origin + range * dir).cast<float>();
    line->hit_box[i] = center.box;
    line->hit_face[i] = static_cast<int8_t>(center.face);
  }
}

std::vector<ScanLine> simulate_sweep(const terrain::World& world, const SimOptions& options,
                                     const Eigen::Isometry3d& X_WP, int64_t utime0, uint64_t seed) {
  const LidarOptions& o = options.lidar;
  const double rate_rad_s = o.spindle_rpm * 2.0 * M_PI / 60.0;
  require(std::abs(rate_rad_s) > 1e-6, "lidar.spindle_rpm must not be 0 for a sweep");
  const double line_period_s = 1.0 / o.line_rate_hz;
  const int lines = static_cast<int>(std::ceil(M_PI / (std::abs(rate_rad_s) * line_period_s) - 1e-9));
  LidarSimulator lidar(world, options.robot, o, seed);
  std::vector<ScanLine> sweep(lines);
  const double start_rad = o.sweep_start_deg * kDegToRad;
  for (int k = 0; k < lines; ++k) {
    const double end_s = (k + 1) * line_period_s;
    lidar.simulate_line(utime0 + static_cast<int64_t>(std::llround(end_s * 1e6)),
                        wrap_angle(start_rad + rate_rad_s * end_s), rate_rad_s, X_WP, X_WP,
                        &sweep[k]);
  }
  return sweep;
}

}  // namespace foothold::multisense_sim
