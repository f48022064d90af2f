#include "foothold/lidar_filter/options.hpp"

#include <cmath>
#include <stdexcept>

#include "foothold/common/geometry.hpp"

namespace foothold::lidar_filter {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Vector3d vec3(const Config& config, const std::string& key, const Eigen::Vector3d& fallback) {
  if (!config.has(key)) return fallback;
  const std::vector<double> v = config.get_vector(key, 3);
  for (double x : v) {
    if (!std::isfinite(x)) config.fail(key, "values must be finite");
  }
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// {xyz: [m], rpy_deg: [deg]} -> X_parent_child; `fallback` when the key is absent.
Eigen::Isometry3d transform(const Config& config, const std::string& key,
                            const Eigen::Isometry3d& fallback = Eigen::Isometry3d::Identity()) {
  if (!config.has(key)) return fallback;
  const Eigen::Vector3d xyz = vec3(config, key + ".xyz", Eigen::Vector3d::Zero());
  const Eigen::Vector3d rpy = vec3(config, key + ".rpy_deg", Eigen::Vector3d::Zero()) * kDegToRad;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_from_rpy(rpy);
  X.translation() = xyz;
  return X;
}

double positive(const Config& config, const std::string& key, double fallback) {
  const double value = config.get<double>(key, fallback);
  if (!(value > 0.0) || !std::isfinite(value)) config.fail(key, "must be a positive number");
  return value;
}

}  // namespace

FlyingMethod parse_flying_method(const std::string& name) {
  if (name == "angle") return FlyingMethod::kAngle;
  if (name == "range_delta") return FlyingMethod::kRangeDelta;
  if (name == "off") return FlyingMethod::kOff;
  throw std::invalid_argument("flying method '" + name + "' is not angle, range_delta or off");
}

LaserExtrinsics load_extrinsics(const Config& config) {
  return load_extrinsics(config, LaserExtrinsics{});
}

LaserExtrinsics load_extrinsics(const Config& config, const LaserExtrinsics& base) {
  LaserExtrinsics extrinsics = base;
  extrinsics.X_BH = transform(config, "head.pelvis_to_head", base.X_BH);
  extrinsics.X_HP = transform(config, "head.head_to_pre_spindle", base.X_HP);
  extrinsics.X_SL = transform(config, "head.spindle_to_laser", base.X_SL);
  return extrinsics;
}

SweepOptions load_options(const Config& config) {
  SweepOptions options;
  ScanFilterOptions& filter = options.filter;
  filter.min_range_m = config.get<double>("filter.min_range_m", filter.min_range_m);
  if (!(filter.min_range_m >= 0.0)) config.fail("filter.min_range_m", "must be >= 0");
  filter.max_range_m = positive(config, "filter.max_range_m", filter.max_range_m);
  if (filter.max_range_m <= filter.min_range_m) config.fail("filter.max_range_m", "must exceed min_range_m");
  const std::string method = config.get<std::string>("filter.flying_method", "angle");
  try {
    filter.flying.method = parse_flying_method(method);
  } catch (const std::invalid_argument& e) {
    config.fail("filter.flying_method", e.what());
  }
  filter.flying.max_angle_deg = positive(config, "filter.max_angle_deg", filter.flying.max_angle_deg);
  if (filter.flying.max_angle_deg >= 90.0) config.fail("filter.max_angle_deg", "must be under 90");
  filter.flying.max_range_delta_m =
      positive(config, "filter.max_range_delta_m", filter.flying.max_range_delta_m);
  filter.rejected_range_m = config.get<float>("filter.rejected_range_m", filter.rejected_range_m);
  if (filter.rejected_range_m >= filter.min_range_m && filter.rejected_range_m <= filter.max_range_m) {
    config.fail("filter.rejected_range_m", "must lie outside [min_range_m, max_range_m]");
  }
  for (const Config& entry : config.list("filter.self_boxes")) {
    BodyBox box;
    const Eigen::Isometry3d X_BBox = transform(entry, "pose");
    box.center_B = X_BBox.translation();
    box.R_BBox = X_BBox.linear();
    box.size = vec3(entry, "size", box.size);
    if (!(box.size.array() > 0.0).all()) entry.fail("size", "extents must be positive");
    filter.self_boxes.push_back(box);
  }

  options.beam_interval_s = positive(config, "timing.beam_interval_s", options.beam_interval_s);
  options.history_s = positive(config, "timing.history_s", options.history_s);
  options.max_wait_s = positive(config, "timing.max_wait_s", options.max_wait_s);

  options.extrinsics = load_extrinsics(config);
  return options;
}

}  // namespace foothold::lidar_filter
