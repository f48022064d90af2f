#include "foothold/fusion/camera.hpp"

#include <cmath>

namespace foothold::fusion {

bool PinholeCamera::valid() const {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  return width > 0 && height > 0 && positive(fx) && positive(fy) && positive(baseline_m) &&
         std::isfinite(cx) && std::isfinite(cy);
}

void disparity_to_depth(const cv::Mat& disparity16, const PinholeCamera& camera, double min_depth_m,
                        double max_depth_m, cv::Mat* depth_m) {
  CV_Assert(disparity16.type() == CV_16UC1);
  depth_m->create(disparity16.rows, disparity16.cols, CV_32FC1);
  // depth = fx b / (d / 16): one multiply per pixel after this constant.
  const float numerator = static_cast<float>(camera.fx * camera.baseline_m * kDisparityUnitsPerPixel);
  const float lo = static_cast<float>(min_depth_m);
  const float hi = static_cast<float>(max_depth_m);
  for (int v = 0; v < disparity16.rows; ++v) {
    const uint16_t* in = disparity16.ptr<uint16_t>(v);
    float* out = depth_m->ptr<float>(v);
    for (int u = 0; u < disparity16.cols; ++u) {
      const float z = in[u] == 0 ? 0.0f : numerator / static_cast<float>(in[u]);
      out[u] = (z >= lo && z <= hi) ? z : 0.0f;
    }
  }
}

void depth_mm_to_m(const cv::Mat& depth_mm, double min_depth_m, double max_depth_m, cv::Mat* depth_m) {
  CV_Assert(depth_mm.type() == CV_16UC1);
  depth_m->create(depth_mm.rows, depth_mm.cols, CV_32FC1);
  const float lo = static_cast<float>(min_depth_m);
  const float hi = static_cast<float>(max_depth_m);
  for (int v = 0; v < depth_mm.rows; ++v) {
    const uint16_t* in = depth_mm.ptr<uint16_t>(v);
    float* out = depth_m->ptr<float>(v);
    for (int u = 0; u < depth_mm.cols; ++u) {
      const float z = static_cast<float>(in[u]) * 1e-3f;
      out[u] = (in[u] != 0 && z >= lo && z <= hi) ? z : 0.0f;
    }
  }
}

void depth_m_to_mm(const cv::Mat& depth_m, cv::Mat* depth_mm) {
  CV_Assert(depth_m.type() == CV_32FC1);
  depth_mm->create(depth_m.rows, depth_m.cols, CV_16UC1);
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* out = depth_mm->ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      const float mm = in[u] * 1e3f + 0.5f;
      out[u] = (in[u] > 0.0f && mm < 65535.5f) ? static_cast<uint16_t>(mm) : 0;
    }
  }
}

}  // namespace foothold::fusion
