// The stereo camera model fusion works with: a pinhole left camera plus the stereo baseline.
//
// Camera frame C (the MultiSense / OpenCV convention): z forward along the optical axis,
// x right, y down in the image. Pixel (u, v) = (column, row) sees the ray
//   p_C = z * ((u - cx) / fx, (v - cy) / fy, 1),
// so "depth" everywhere in this library is z, the distance along the optical axis, in metres.
#pragma once

#include <opencv2/core.hpp>

namespace foothold::fusion {

struct PinholeCamera {
  int width = 1024;          // pixels
  int height = 544;          // pixels
  double fx = 556.0;         // focal length, pixels
  double fy = 556.0;         // pixels
  double cx = 511.5;         // principal point, pixels
  double cy = 271.5;         // pixels
  double baseline_m = 0.07;  // left -> right camera distance, metres (MultiSense SL: 7 cm)

  /// True when sizes and focal lengths are positive and finite.
  bool valid() const;
  /// Depth in metres of a disparity given in pixels (fx * baseline / d).
  double depth_from_disparity_px(double disparity_px) const { return fx * baseline_m / disparity_px; }
};

/// Disparity images are CV_16UC1 in 1/16 pixel (0 = no match), the MultiSense convention.
constexpr double kDisparityUnitsPerPixel = 16.0;

/// Converts a 1/16-px disparity image to depth in metres (CV_32FC1, 0 where there is no
/// match or the depth falls outside [min_depth_m, max_depth_m]). `depth_m` is reused when it
/// already has the right size and type, so a caller that keeps it allocates nothing.
void disparity_to_depth(const cv::Mat& disparity16, const PinholeCamera& camera, double min_depth_m,
                        double max_depth_m, cv::Mat* depth_m);

/// Converts a depth image in uint16 millimetres (0 = none) to float metres, with the same
/// range gating as disparity_to_depth.
void depth_mm_to_m(const cv::Mat& depth_mm, double min_depth_m, double max_depth_m, cv::Mat* depth_m);

/// Float metres (0 = none) to uint16 millimetres, rounded; depths over 65.535 m become 0.
void depth_m_to_mm(const cv::Mat& depth_m, cv::Mat* depth_mm);

}  // namespace foothold::fusion
