#include "foothold/common/terrain_render.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace foothold::terrain {

cv::Point TopView::to_pixel(double x, double y) const {
  return cv::Point(static_cast<int>(std::lround((x - min_x) * pixels_per_m)),
                   static_cast<int>(std::lround((max_y - y) * pixels_per_m)));
}

TopView render_top_view(const World& world, double pixels_per_m) {
  const Course& course = world.course();
  const Eigen::AlignedBox3d bounds = world.bounds(0.8);
  const int W = static_cast<int>(std::ceil(bounds.sizes().x() * pixels_per_m));
  const int H = static_cast<int>(std::ceil(bounds.sizes().y() * pixels_per_m));
  const double z_lo = course.ground_z;
  const double z_hi = std::max(bounds.max().z(), z_lo + 0.1);
  cv::Mat height_index(H, W, CV_8UC1, cv::Scalar(0));
  cv::Mat face(H, W, CV_32SC1, cv::Scalar(-1));
  cv::Mat shade(H, W, CV_32FC1, cv::Scalar(1.0f));
  // Image x to the right = world +x; image up = world +y.
  auto to_world = [&](int col, int row) {
    return Eigen::Vector2d(bounds.min().x() + (col + 0.5) / pixels_per_m,
                           bounds.max().y() - (row + 0.5) / pixels_per_m);
  };
  TopView view;
  view.min_x = bounds.min().x();
  view.max_y = bounds.max().y();
  view.pixels_per_m = pixels_per_m;
  auto to_pixel = [&](double x, double y) { return view.to_pixel(x, y); };
  for (int row = 0; row < H; ++row) {
    for (int col = 0; col < W; ++col) {
      const Eigen::Vector2d p = to_world(col, row);
      RayHit hit;
      if (!world.surface_below(p.x(), p.y(), z_hi + 1.0, &hit) || hit.box < 0) continue;
      height_index.at<uint8_t>(row, col) =
          static_cast<uint8_t>(1 + 254 * std::clamp((hit.point_W.z() - z_lo) / (z_hi - z_lo), 0.0, 1.0));
      face.at<int32_t>(row, col) = hit.box * 6 + hit.face;
      shade.at<float>(row, col) = static_cast<float>(0.55 + 0.45 * std::abs(hit.normal_W.z()) *
                                                                  std::abs(hit.normal_W.z()));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(height_index, colour, cv::COLORMAP_TURBO);
  for (int row = 0; row < H; ++row) {
    for (int col = 0; col < W; ++col) {
      cv::Vec3b& c = colour.at<cv::Vec3b>(row, col);
      const int id = face.at<int32_t>(row, col);
      if (id < 0) {
        c = cv::Vec3b(205, 205, 205);
        continue;
      }
      const bool edge = (col + 1 < W && face.at<int32_t>(row, col + 1) != id) ||
                        (row + 1 < H && face.at<int32_t>(row + 1, col) != id);
      const float s = edge ? 0.25f : shade.at<float>(row, col);
      for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(c[k] * s);
    }
  }
  // Start: stance frame, heading and the two feet; goal: the tolerance circle.
  const double c = std::cos(course.start_yaw_rad), s = std::sin(course.start_yaw_rad);
  for (double side : {1.0, -1.0}) {
    const double fx = course.start_x - s * side * 0.13, fy = course.start_y + c * side * 0.13;
    std::vector<cv::Point> sole;
    for (auto [a, b] : {std::pair{0.125, 0.075}, {0.125, -0.075}, {-0.125, -0.075}, {-0.125, 0.075}}) {
      sole.push_back(to_pixel(fx + c * a - s * b, fy + s * a + c * b));
    }
    cv::polylines(colour, sole, true, cv::Scalar(0, 140, 0), 2, cv::LINE_AA);
  }
  const cv::Point start = to_pixel(course.start_x, course.start_y);
  cv::circle(colour, start, 5, cv::Scalar(0, 160, 0), cv::FILLED, cv::LINE_AA);
  cv::arrowedLine(colour, start, to_pixel(course.start_x + 0.5 * c, course.start_y + 0.5 * s),
                  cv::Scalar(0, 160, 0), 2, cv::LINE_AA, 0, 0.25);
  const cv::Point goal = to_pixel(course.goal_x, course.goal_y);
  cv::circle(colour, goal, static_cast<int>(course.goal_tolerance_m * pixels_per_m),
             cv::Scalar(0, 0, 220), 2, cv::LINE_AA);
  cv::drawMarker(colour, goal, cv::Scalar(0, 0, 220), cv::MARKER_CROSS, 14, 2);
  const cv::Point bar(12, H - 14);
  cv::line(colour, bar, bar + cv::Point(static_cast<int>(pixels_per_m), 0), cv::Scalar(0, 0, 0), 3);
  cv::putText(colour, "1 m", bar + cv::Point(4, -6), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  char label[200];
  std::snprintf(label, sizeof(label), "%s: %zu boxes, heights %.2f..%.2f m (blue..red)",
                course.name.c_str(), course.boxes.size(), z_lo, z_hi);
  cv::putText(colour, label, cv::Point(10, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  view.image = colour;
  return view;
}

}  // namespace foothold::terrain
