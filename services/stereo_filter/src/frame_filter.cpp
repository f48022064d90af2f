#include "foothold/stereo_filter/frame_filter.hpp"

#include <cmath>
#include <string>

#include "foothold/common/image_codec.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::stereo_filter {
namespace {

SpeckleOptions with_max_range(SpeckleOptions speckle, const StereoFilterOptions& options) {
  if (options.max_range_m > 0.0) {
    if (!options.camera) throw std::invalid_argument("max_range_m needs a camera model");
    speckle.min_disparity_16 =
        min_disparity_for_range(options.camera->fx_px, options.camera->baseline_m, options.max_range_m);
  }
  return speckle;
}

double positive(const Config& config, const std::string& key, double fallback) {
  const double value = config.get<double>(key, fallback);
  if (!(value > 0.0) || !std::isfinite(value)) config.fail(key, "must be a positive number");
  return value;
}

}  // namespace

CameraModel load_camera(const Config& config, const std::string& prefix) {
  // Keys under `prefix`, or at the top level (multisense-sim's camera.yaml) when it is empty.
  auto k = [&prefix](const char* name) { return prefix.empty() ? std::string(name) : prefix + "." + name; };
  CameraModel camera;
  camera.width = config.get<int>(k("width"), camera.width);
  camera.height = config.get<int>(k("height"), camera.height);
  if (camera.width <= 0 || camera.width > kMaxImageSide) config.fail(k("width"), "must be in 1..8192");
  if (camera.height <= 0 || camera.height > kMaxImageSide) config.fail(k("height"), "must be in 1..8192");
  camera.fx_px = positive(config, k("fx_px"), camera.fx_px);
  camera.fy_px = positive(config, k("fy_px"), camera.fy_px);
  camera.cx_px = config.get<double>(k("cx_px"), camera.cx_px);
  camera.cy_px = config.get<double>(k("cy_px"), camera.cy_px);
  camera.baseline_m = positive(config, k("baseline_m"), camera.baseline_m);
  return camera;
}

StereoFilterOptions load_options(const Config& config) {
  StereoFilterOptions options;
  options.speckle.min_component_px = config.get<int>("speckle.min_component_px", options.speckle.min_component_px);
  if (options.speckle.min_component_px < 1) config.fail("speckle.min_component_px", "must be at least 1");
  options.speckle.step_px = positive(config, "speckle.step_px", options.speckle.step_px);
  options.max_range_m = config.get<double>("max_range_m", options.max_range_m);
  if (!std::isfinite(options.max_range_m)) config.fail("max_range_m", "must be finite");
  options.compression_level = config.get<int>("compression_level", options.compression_level);
  if (options.compression_level < 0 || options.compression_level > 12) {
    config.fail("compression_level", "must be in 0..12");
  }
  options.camera = load_camera(config);
  return options;
}

FrameFilter::FrameFilter(StereoFilterOptions options)
    : options_(std::move(options)),
      speckle_(with_max_range(options_.speckle, options_)) {}

FrameStats FrameFilter::filter(const bot_core::images_t& in, bot_core::images_t* out) {
  require(in.utime > 0, "utime " + std::to_string(in.utime) + " is not positive");
  require(in.utime > last_utime_, "utime " + std::to_string(in.utime) + " goes back from " + std::to_string(last_utime_));
  const bot_core::image_t* disparity = find_image(in, bot_core::images_t::DISPARITY_ZIPPED);
  require(disparity != nullptr, "no DISPARITY_ZIPPED image");
  if (options_.camera) {
    require(disparity->width == options_.camera->width && disparity->height == options_.camera->height,
            "disparity is " + std::to_string(disparity->width) + " x " + std::to_string(disparity->height) +
                ", the camera " + std::to_string(options_.camera->width) + " x " +
                std::to_string(options_.camera->height));
  }
  const bot_core::image_t* left = find_image(in, bot_core::images_t::LEFT);
  if (left) {
    require(left->width == disparity->width && left->height == disparity->height,
            "LEFT is " + std::to_string(left->width) + " x " + std::to_string(left->height) +
                ", DISPARITY_ZIPPED " + std::to_string(disparity->width) + " x " + std::to_string(disparity->height));
  }

  FrameStats stats;
  Stopwatch watch;
  decode_uint16_image(*disparity, /*zipped=*/true, &disparity_);
  stats.decode_ms = watch.elapsed_ms();
  last_utime_ = in.utime;

  watch.reset();
  stats.cleared_px = speckle_.apply(&disparity_);
  stats.filter_ms = watch.elapsed_ms();

  watch.reset();
  out->utime = in.utime;
  out->n_images = left ? 2 : 1;
  out->image_types.clear();
  out->images.resize(static_cast<std::size_t>(out->n_images));
  std::size_t slot = 0;
  if (left) {
    out->image_types.push_back(bot_core::images_t::LEFT);
    out->images[slot++] = *left;
  }
  out->image_types.push_back(bot_core::images_t::DISPARITY_ZIPPED);
  encode_uint16_image(disparity_, disparity->utime, /*zipped=*/true, &out->images[slot], options_.compression_level);
  stats.encode_ms = watch.elapsed_ms();
  return stats;
}

PointCloud disparity_to_cloud(const cv::Mat& disparity16, const CameraModel& camera) {
  PointCloud cloud;
  cloud.frame_id = "left_camera_optical";
  std::vector<float>& disparity_px = cloud.add_channel("disparity_px");
  const double fb = camera.fx_px * camera.baseline_m;
  for (int v = 0; v < disparity16.rows; ++v) {
    const uint16_t* row = disparity16.ptr<uint16_t>(v);
    for (int u = 0; u < disparity16.cols; ++u) {
      if (row[u] == 0) continue;
      const double d = row[u] / 16.0;
      const double z = fb / d;
      cloud.points.emplace_back(static_cast<float>((u - camera.cx_px) * z / camera.fx_px),
                                static_cast<float>((v - camera.cy_px) * z / camera.fy_px), static_cast<float>(z));
      disparity_px.push_back(static_cast<float>(d));
    }
  }
  return cloud;
}

}  // namespace foothold::stereo_filter
