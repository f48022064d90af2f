// Synthetic terrain for the segmentation tests: flat ground with boxes, sampled on a grid with
// Gaussian noise, and the true top faces to compare against.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace foothold::terrain_segmentation::testing {

constexpr double kPi = 3.14159265358979323846;

/// A box standing on z = 0 whose top face is centred at top_center and rotated by
/// Rz(yaw) Ry(pitch); its sides drop vertically to the ground.
struct Box {
  Eigen::Vector3f top_center;
  float yaw_rad = 0;
  float pitch_rad = 0;
  Eigen::Vector2f size_m;  // top face extent along its x and y

  Eigen::Matrix3f R() const {
    return (Eigen::AngleAxisf(yaw_rad, Eigen::Vector3f::UnitZ()) *
            Eigen::AngleAxisf(pitch_rad, Eigen::Vector3f::UnitY()))
        .toRotationMatrix();
  }
  Eigen::Vector3f normal() const { return R().col(2); }
  Eigen::Vector3f top_point(float u, float v) const { return top_center + R() * Eigen::Vector3f(u, v, 0); }
  /// Top-face corners, counter-clockwise from above.
  std::vector<Eigen::Vector3f> top_corners() const {
    const float hx = size_m.x() / 2, hy = size_m.y() / 2;
    return {top_point(-hx, -hy), top_point(hx, -hy), top_point(hx, hy), top_point(-hx, hy)};
  }
  /// Whether the ground point (x, y) lies under the box (its yawed footprint).
  bool covers(const Eigen::Vector2f& xy) const {
    const Eigen::Vector2f local =
        Eigen::Rotation2Df(-yaw_rad) * (xy - top_center.head<2>());
    const float hx = size_m.x() / 2 * std::cos(pitch_rad) + 0.01f, hy = size_m.y() / 2 + 0.01f;
    return std::abs(local.x()) <= hx && std::abs(local.y()) <= hy;
  }
};

/// Ground over [-extent, extent]^2 (not under the boxes), the boxes' tops and sides, every
/// spacing_m, with N(0, noise_m) on each coordinate. Deterministic.
inline std::vector<Eigen::Vector3f> sample_terrain(const std::vector<Box>& boxes, float extent_m,
                                                   float spacing_m, float noise_m, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, noise_m);
  auto jitter = [&](const Eigen::Vector3f& p) { return Eigen::Vector3f(p.x() + noise(rng), p.y() + noise(rng), p.z() + noise(rng)); };
  std::vector<Eigen::Vector3f> points;
  for (float x = -extent_m; x <= extent_m; x += spacing_m) {
    for (float y = -extent_m; y <= extent_m; y += spacing_m) {
      bool covered = false;
      for (const Box& box : boxes) covered = covered || box.covers(Eigen::Vector2f(x, y));
      if (!covered) points.push_back(jitter(Eigen::Vector3f(x, y, 0)));
    }
  }
  for (const Box& box : boxes) {
    const float hx = box.size_m.x() / 2, hy = box.size_m.y() / 2;
    for (float u = -hx; u <= hx + 1e-6f; u += spacing_m) {
      for (float v = -hy; v <= hy + 1e-6f; v += spacing_m) points.push_back(jitter(box.top_point(u, v)));
    }
    // Sides: from each top edge straight down to the ground.
    auto side = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
      const float length = (b - a).norm();
      for (float s = 0; s <= length; s += spacing_m) {
        const Eigen::Vector3f top = a + (b - a) * (s / length);
        for (float z = top.z() - spacing_m; z > spacing_m / 2; z -= spacing_m) {
          points.push_back(jitter(Eigen::Vector3f(top.x(), top.y(), z)));
        }
      }
    };
    const std::vector<Eigen::Vector3f> c = box.top_corners();
    for (int e = 0; e < 4; ++e) side(c[e], c[(e + 1) % 4]);
  }
  return points;
}

/// Points of a polygon in the frame of a box top (x, y on the face).
inline std::vector<cv::Point2f> in_top_frame(const Box& box, const std::vector<Eigen::Vector3f>& polygon) {
  std::vector<cv::Point2f> out;
  const Eigen::Matrix3f R = box.R();
  for (const Eigen::Vector3f& p : polygon) {
    const Eigen::Vector3f local = R.transpose() * (p - box.top_center);
    out.emplace_back(local.x(), local.y());
  }
  return out;
}

/// Intersection over union of two convex polygons.
inline double convex_iou(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  std::vector<cv::Point2f> intersection;
  const double inter = cv::intersectConvexConvex(a, b, intersection, true);
  const double area_a = std::abs(cv::contourArea(a)), area_b = std::abs(cv::contourArea(b));
  return inter / (area_a + area_b - inter);
}

}  // namespace foothold::terrain_segmentation::testing
