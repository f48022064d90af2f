#include "foothold/stereo_filter/quality.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace foothold::stereo_filter {

void score(const cv::Mat& before, const cv::Mat& after, const cv::Mat& depth_mm, const CameraModel& camera,
           Quality* q) {
  cv::Mat truth(before.size(), CV_32FC1, cv::Scalar(0));
  const double fb = camera.fx_px * camera.baseline_m;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      const uint16_t z = depth_mm.at<uint16_t>(v, u);
      if (z > 0) truth.at<float>(v, u) = static_cast<float>(fb / (z * 1e-3));
    }
  }
  cv::Mat edge = cv::Mat::zeros(truth.size(), CV_8UC1);
  for (int v = 0; v + 1 < truth.rows; ++v) {
    for (int u = 0; u + 1 < truth.cols; ++u) {
      const float d = truth.at<float>(v, u);
      if (std::abs(d - truth.at<float>(v, u + 1)) > 1.0f || std::abs(d - truth.at<float>(v + 1, u)) > 1.0f) {
        edge.at<uint8_t>(v, u) = 255;
      }
    }
  }
  cv::dilate(edge, edge, cv::Mat::ones(11, 11, CV_8UC1));
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      const uint16_t measured = before.at<uint16_t>(v, u);
      if (measured == 0 || edge.at<uint8_t>(v, u)) continue;
      const float t = truth.at<float>(v, u);
      const float error = std::abs(measured / 16.0f - t);
      const bool kept = after.at<uint16_t>(v, u) != 0;
      if (t == 0.0f || error > 2.0f) {
        ++q->speckle;
        q->speckle_removed += !kept;
      } else if (error <= 1.0f) {
        ++q->surface;
        q->surface_kept += kept;
      }
    }
  }
}

}  // namespace foothold::stereo_filter
