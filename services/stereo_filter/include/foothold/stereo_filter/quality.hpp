// Scoring a filtered disparity image against the true depth (multisense-sim writes it beside
// every frame): how many speckle pixels went, how many true surface pixels stayed.
#pragma once

#include <opencv2/core.hpp>

#include "foothold/stereo_filter/frame_filter.hpp"

namespace foothold::stereo_filter {

/// Counts over valid (non-zero) input pixels. A measured disparity more than 2 px off the
/// truth (or where the truth has nothing) is a speckle, one within 1 px a surface pixel;
/// pixels within 5 px of a true depth edge are left out, since the simulator bleeds
/// foreground over edges by up to 3 px, which no component filter is meant to remove.
struct Quality {
  long speckle = 0, speckle_removed = 0, surface = 0, surface_kept = 0;
  double removed_fraction() const { return speckle ? static_cast<double>(speckle_removed) / speckle : 1.0; }
  double kept_fraction() const { return surface ? static_cast<double>(surface_kept) / surface : 1.0; }
};

/// Adds one frame: `before` and `after` filtering (CV_16UC1, 1/16 px), the true depth
/// (CV_16UC1, mm along the optical axis, 0 = none).
void score(const cv::Mat& before, const cv::Mat& after, const cv::Mat& depth_mm, const CameraModel& camera,
           Quality* quality);

}  // namespace foothold::stereo_filter
