// Synthetic 1024 x 544 disparity frames for the stereo-filter tests: a ground plane, a box
// face and a wall with SGM-like sub-pixel noise, holes, and planted speckle blobs whose
// pixels are marked in a truth mask.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace foothold::stereo_filter::testing {

struct SyntheticFrame {
  cv::Mat disparity;  // CV_16UC1, 1/16 px
  cv::Mat speckle;    // CV_8UC1, 255 where a planted speckle is
};

enum Surface { kSky, kBox, kWall, kGround };

inline Surface surface_at(int u, int v) {
  if (u >= 300 && u < 500 && v >= 200 && v < 350) return kBox;  // a box face facing the camera
  if (u >= 700 && u < 900 && v >= 120 && v < 330) return kWall;  // a slanted wall
  return v > 150 ? kGround : kSky;
}

/// Disparity of the scene (px, 0 = nothing) at pixel (u, v).
inline double scene_disparity(int u, int v) {
  switch (surface_at(u, v)) {
    case kBox: return 40.0;
    case kWall: return 12.0 + 0.02 * (u - 700);
    case kGround: return 0.2 * (v - 150);  // towards the horizon
    default: return 0.0;
  }
}

inline uint16_t to_16(double disparity_px) {
  return static_cast<uint16_t>(std::clamp<long>(std::lround(16 * disparity_px), 1, 65535));
}

inline SyntheticFrame make_frame(uint32_t seed, int speckles = 20, int min_area = 20, int max_area = 3000,
                                 double noise_px = 0.25) {
  constexpr int kW = 1024, kH = 544;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  SyntheticFrame frame;
  frame.disparity = cv::Mat::zeros(kH, kW, CV_16UC1);
  frame.speckle = cv::Mat::zeros(kH, kW, CV_8UC1);
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const double d = scene_disparity(u, v);
      if (d > 0) frame.disparity.at<uint16_t>(v, u) = to_16(d + noise(rng));
    }
  }
  // Holes: rectangles without a match.
  std::uniform_int_distribution<int> hu(0, kW - 60), hv(160, kH - 40), hs(10, 50);
  for (int k = 0; k < 6; ++k) {
    const int u0 = hu(rng), v0 = hv(rng), w = hs(rng), h = hs(rng);
    frame.disparity(cv::Rect(u0, v0, w, h)).setTo(0);
  }
  // Speckles: blobs grown pixel by pixel from a seed, offset 3..15 px from the surface. A
  // blob never touches another one nor crosses onto another surface, so each is a component
  // of its own under max_area.
  cv::Mat blob_id = cv::Mat::zeros(kH, kW, CV_32SC1);
  std::uniform_int_distribution<int> su(20, kW - 20), sv(20, kH - 20), area(min_area, max_area), dir(0, 3);
  std::uniform_real_distribution<double> offset(3.0, 15.0), sign(0.0, 1.0);
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  auto free_for = [&](const cv::Point& p, int id, Surface surface) {
    if (p.x < 1 || p.y < 1 || p.x >= kW - 1 || p.y >= kH - 1 || blob_id.at<int>(p) != 0) return false;
    for (int d = 0; d < 4; ++d) {
      const int other = blob_id.at<int>(p.y + dv[d], p.x + du[d]);
      if (other != 0 && other != id) return false;
      if (surface_at(p.x + du[d], p.y + dv[d]) != surface) return false;
    }
    return true;
  };
  for (int k = 1; k <= speckles; ++k) {
    const double off = offset(rng) * (sign(rng) < 0.5 ? -1.0 : 1.0);
    const int target = area(rng);
    const cv::Point seed_px(su(rng), sv(rng));
    const Surface surface = surface_at(seed_px.x, seed_px.y);
    if (!free_for(seed_px, k, surface)) continue;
    std::vector<cv::Point> blob = {seed_px};
    blob_id.at<int>(seed_px) = k;
    for (int guard = 0; static_cast<int>(blob.size()) < target && guard < target * 50; ++guard) {
      const cv::Point from = blob[std::uniform_int_distribution<std::size_t>(0, blob.size() - 1)(rng)];
      const int d = dir(rng);
      const cv::Point p(from.x + du[d], from.y + dv[d]);
      if (!free_for(p, k, surface)) continue;
      blob_id.at<int>(p) = k;
      blob.push_back(p);
    }
    // Over the sky a speckle floats at a far disparity; elsewhere it follows the surface, on
    // the near side where the far side would leave no positive disparity.
    for (const cv::Point& p : blob) {
      const double surface = std::max(scene_disparity(p.x, p.y), 5.0);
      const double d = surface + off >= 1.0 ? surface + off : surface - off;
      frame.disparity.at<uint16_t>(p) = to_16(d + noise(rng));
      frame.speckle.at<uint8_t>(p) = 255;
    }
  }
  return frame;
}

}  // namespace foothold::stereo_filter::testing
