// stereo-filter's algorithm on whole frames: CAMERA (LEFT + DISPARITY_ZIPPED) in,
// CAMERA_FILTERED out, plus disparity -> points for the one-shot mode.
#pragma once

#include <opencv2/core.hpp>

#include <bot_core/images_t.hpp>

#include <cstdint>
#include <optional>

#include "foothold/common/config.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/stereo_filter/speckle_filter.hpp"

namespace foothold::stereo_filter {

/// Rectified left camera of the stereo pair; keys camera.* as in multisense_sim.yaml.
struct CameraModel {
  int width = 1024, height = 544;
  double fx_px = 556.0, fy_px = 556.0, cx_px = 511.5, cy_px = 271.5;
  double baseline_m = 0.07;
};

struct StereoFilterOptions {
  SpeckleOptions speckle;
  /// Returns farther than this are cleared; <= 0: no limit (needs camera).
  double max_range_m = 0.0;
  /// Frames must have the camera's size; without a camera any size is accepted.
  std::optional<CameraModel> camera;
  int compression_level = 1;  // libdeflate level of CAMERA_FILTERED's disparity
};

/// The camera under `prefix` ({width, height, fx_px, fy_px, cx_px, cy_px, baseline_m}), or
/// at the top level when prefix is empty (multisense-sim's camera.yaml); throws ConfigError
/// naming file and key for a non-positive or out-of-range value. Absent keys keep the
/// MultiSense SL defaults above.
CameraModel load_camera(const Config& config, const std::string& prefix = "camera");
/// speckle.min_component_px, speckle.step_px, max_range_m, compression_level and camera.
StereoFilterOptions load_options(const Config& config);

/// Stage timings of one frame, milliseconds, and what was cleared.
struct FrameStats {
  double decode_ms = 0, filter_ms = 0, encode_ms = 0;
  std::size_t cleared_px = 0;
  double total_ms() const { return decode_ms + filter_ms + encode_ms; }
};

class FrameFilter {
 public:
  explicit FrameFilter(StereoFilterOptions options);

  /// Filters one CAMERA message into CAMERA_FILTERED (LEFT passed through when present,
  /// DISPARITY_ZIPPED filtered). Throws InvalidInput, dropping the frame, when utime is not
  /// positive or goes back, the DISPARITY_ZIPPED image is missing, truncated, corrupt or of
  /// another size than the camera's, or LEFT's size differs from the disparity's.
  FrameStats filter(const bot_core::images_t& in, bot_core::images_t* out);

  /// Filters a decoded disparity image in place (speckles, max range); returns pixels cleared.
  std::size_t filter_disparity(cv::Mat* disparity16) { return speckle_.apply(disparity16); }

  const StereoFilterOptions& options() const { return options_; }

 private:
  StereoFilterOptions options_;
  SpeckleFilter speckle_;
  cv::Mat disparity_;
  int64_t last_utime_ = 0;
};

/// The points of a disparity image (1/16 px) in the camera's optical frame (z forward,
/// x right, y down), metres; channel "disparity_px".
PointCloud disparity_to_cloud(const cv::Mat& disparity16, const CameraModel& camera);

}  // namespace foothold::stereo_filter
