// A top view of a terrain course, for people checking a course or a run by eye:
// multisense-sim --render and run-report draw on it.
#pragma once

#include <opencv2/core.hpp>

#include "foothold/common/terrain_course.hpp"

namespace foothold::terrain {

/// The picture and its mapping: image x to the right = world +x, image up = world +y.
struct TopView {
  cv::Mat image;  // CV_8UC3
  double min_x = 0, max_y = 0, pixels_per_m = 1;
  cv::Point to_pixel(double x_W, double y_W) const;
};

/// Heights coloured (ground grey), face edges dark, start (green, with heading and feet) and
/// goal (red, tolerance circle) marked, a 1 m scale bar; pixels_per_m sets the size.
TopView render_top_view(const World& world, double pixels_per_m = 150.0);

}  // namespace foothold::terrain
