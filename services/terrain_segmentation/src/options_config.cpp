#include "foothold/terrain_segmentation/options_config.hpp"

#include <string>

namespace foothold::terrain_segmentation {
namespace {

class Reader {
 public:
  explicit Reader(const Config& config) : config_(config) {}

  template <class T>
  void positive(const std::string& key, T* value) const {
    *value = config_.get<T>(key, *value);
    if (!(*value > 0)) config_.fail(key, "must be > 0");
  }
  template <class T>
  void non_negative(const std::string& key, T* value) const {
    *value = config_.get<T>(key, *value);
    if (!(*value >= 0)) config_.fail(key, "must be >= 0");
  }
  void angle(const std::string& key, double* value_deg) const {
    *value_deg = config_.get<double>(key, *value_deg);
    if (!(*value_deg >= 0 && *value_deg <= 90)) config_.fail(key, "must be within [0, 90] degrees");
  }
  void fraction(const std::string& key, double* value) const {
    *value = config_.get<double>(key, *value);
    if (!(*value >= 0 && *value <= 1)) config_.fail(key, "must be within [0, 1]");
  }
  void flag(const std::string& key, bool* value) const { *value = config_.get<bool>(key, *value); }
  void count(const std::string& key, std::size_t* value) const {
    const long long read = config_.get<long long>(key, static_cast<long long>(*value));
    if (read <= 0) config_.fail(key, "must be > 0");
    *value = static_cast<std::size_t>(read);
  }

 private:
  const Config& config_;
};

}  // namespace

SegmentationOptions options_from_config(const Config& config) {
  SegmentationOptions o;
  const Reader r(config);
  const std::string s = "segmentation.";
  r.positive(s + "threads", &o.threads);
  r.non_negative(s + "crop.radius_m", &o.crop.radius_m);

  r.positive(s + "voxel.leaf_m", &o.voxel.leaf_m);
  r.count(s + "voxel.max_points", &o.voxel.max_points);
  r.count(s + "voxel.max_input_points", &o.voxel.max_input_points);

  r.positive(s + "up.iterations", &o.up.iterations);
  r.positive(s + "up.inlier_m", &o.up.inlier_m);
  r.angle(s + "up.max_tilt_deg", &o.up.max_tilt_deg);
  r.positive(s + "up.sample_points", &o.up.sample_points);

  const std::string mode = config.get<std::string>(s + "ground.mode", "band");
  if (mode == "band") {
    o.ground.mode = SegmentationOptions::Ground::Mode::kBand;
  } else if (mode == "no_band") {
    o.ground.mode = SegmentationOptions::Ground::Mode::kNoBand;
  } else if (mode == "off") {
    o.ground.mode = SegmentationOptions::Ground::Mode::kOff;
  } else {
    config.fail(s + "ground.mode", "expected band, no_band or off, got \"" + mode + "\"");
  }
  r.fraction(s + "ground.percentile", &o.ground.percentile);
  r.positive(s + "ground.band_m", &o.ground.band_m);
  r.positive(s + "ground.inlier_m", &o.ground.inlier_m);
  r.angle(s + "ground.max_tilt_deg", &o.ground.max_tilt_deg);
  r.positive(s + "ground.iterations", &o.ground.iterations);
  r.positive(s + "ground.sample_points", &o.ground.sample_points);
  r.flag(s + "ground.report_as_region", &o.ground.report_as_region);

  r.positive(s + "neighborhood.radius_m", &o.neighborhood.radius_m);
  r.positive(s + "neighborhood.max_neighbors", &o.neighborhood.max_neighbors);
  if (o.neighborhood.max_neighbors > 65535) config.fail(s + "neighborhood.max_neighbors", "must be <= 65535");

  r.flag(s + "normals.robust", &o.normals.robust);
  r.positive(s + "normals.ransac_iterations", &o.normals.ransac_iterations);
  r.positive(s + "normals.inlier_m", &o.normals.inlier_m);
  r.fraction(s + "normals.early_exit_fraction", &o.normals.early_exit_fraction);
  r.positive(s + "normals.min_neighbors", &o.normals.min_neighbors);

  r.flag(s + "filter.enabled", &o.filter.enabled);
  r.angle(s + "filter.max_angle_deg", &o.filter.max_angle_deg);

  r.positive(s + "grow.max_plane_distance_m", &o.grow.max_plane_distance_m);
  r.angle(s + "grow.max_angle_deg", &o.grow.max_angle_deg);
  r.positive(s + "grow.min_points", &o.grow.min_points);
  r.flag(s + "grow.absorb_fragments", &o.grow.absorb_fragments);
  r.flag(s + "grow.smooth_normals", &o.grow.smooth_normals);
  r.non_negative(s + "grow.fragment_centroid_distance_m", &o.grow.fragment_centroid_distance_m);
  r.flag(s + "grow.split_creases", &o.grow.split_creases);
  r.angle(s + "grow.min_crease_angle_deg", &o.grow.min_crease_angle_deg);
  r.non_negative(s + "grow.release_centroid_distance_m", &o.grow.release_centroid_distance_m);
  r.non_negative(s + "grow.min_foot_lift_m", &o.grow.min_foot_lift_m);
  r.non_negative(s + "grow.max_gap_m", &o.grow.max_gap_m);

  r.non_negative(s + "polygons.min_area_m2", &o.polygons.min_area_m2);
  r.non_negative(s + "polygons.min_width_m", &o.polygons.min_width_m);
  r.positive(s + "polygons.alpha_m", &o.polygons.alpha_m);
  r.positive(s + "polygons.outline_resolution_m", &o.polygons.outline_resolution_m);
  r.non_negative(s + "polygons.simplify_m", &o.polygons.simplify_m);
  r.positive(s + "polygons.notch_depth_m", &o.polygons.notch_depth_m);
  r.non_negative(s + "polygons.min_piece_area_m2", &o.polygons.min_piece_area_m2);
  r.flag(s + "polygons.cracks.enabled", &o.polygons.cracks.enabled);
  r.count(s + "polygons.cracks.min_points", &o.polygons.cracks.min_points);
  r.positive(s + "polygons.cracks.min_depth_m", &o.polygons.cracks.min_depth_m);
  r.positive(s + "polygons.cracks.line_tolerance_m", &o.polygons.cracks.line_tolerance_m);
  r.positive(s + "polygons.cracks.max_width_m", &o.polygons.cracks.max_width_m);
  r.non_negative(s + "polygons.cracks.margin_m", &o.polygons.cracks.margin_m);
  return o;
}

}  // namespace foothold::terrain_segmentation
