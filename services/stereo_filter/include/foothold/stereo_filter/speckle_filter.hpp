// Removal of disparity speckles: connected components of a 16-bit disparity image (1/16 px,
// 0 = no match) smaller than a minimum area are set to 0. Two 4-neighbours belong to one
// component when both have a disparity and they differ by less than a step.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace foothold::stereo_filter {

struct SpeckleOptions {
  /// Components with fewer pixels are removed (thesis: 4000 px on 1024 x 544).
  int min_component_px = 4000;
  /// Neighbours connect when their disparities differ by less than this, pixels. SGM's
  /// sub-pixel noise on a slanted surface stays well under it; a speckle's offset from the
  /// surface around it (several px) does not.
  double step_px = 1.0;
  /// Disparities under this (1/16 px units, from a max range) are cleared first; 0: off.
  uint16_t min_disparity_16 = 0;
};

/// Connected-component labelling on runs of a row: union-find over the runs, so the cost is
/// one comparison per pixel and per pair of touching runs, where cv::filterSpeckles floods
/// every component pixel by pixel through an int32 label image. Kept because it is ~10x
/// faster with the same output: on the 10 frames of
///   multisense-sim --terrain config/terrain/drc_finals_like.yaml --stereo-walk -1,0,0 --frames 10 --step 0.3
/// (1024 x 544), `stereo-filter-bench --frames DIR --reps 10`, Release, this shared 2-core
/// machine at load ~8: 0.60-0.63 ms per frame against 6.3-10.3 ms for cv::filterSpeckles
/// (maxSpeckleSize 3999, maxDiff 15), 0 pixels different (also checked in test_stereo_filter).
class SpeckleFilter {
 public:
  explicit SpeckleFilter(SpeckleOptions options = {});
  /// Filters a CV_16UC1 image in place; returns the number of pixels cleared (speckles and,
  /// when enabled, beyond max range). Allocates only when the image grows.
  std::size_t apply(cv::Mat* disparity16);
  const SpeckleOptions& options() const { return options_; }

 private:
  struct Run {
    int32_t x0, x1;  // [x0, x1) in its row
    int32_t y;
  };
  int32_t find(int32_t r);

  SpeckleOptions options_;
  std::vector<Run> runs_;
  std::vector<int32_t> parent_;
  std::vector<int32_t> area_;
  std::vector<int32_t> row_begin_;
};

/// The minimum disparity (1/16 px) of returns within max_range_m for a rectified pair of
/// focal length fx_px and baseline baseline_m; 0 when max_range_m <= 0 (no limit).
uint16_t min_disparity_for_range(double fx_px, double baseline_m, double max_range_m);

}  // namespace foothold::stereo_filter
