#include "foothold/footstep_planner/render.hpp"

#include "foothold/common/validate.hpp"
#include "foothold/footstep_planner/planner.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace foothold::footstep_planner {

void render_plan_png(const std::string& path, const Problem& problem, const PlannerParams& params, const Plan& plan) {
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, nullptr);
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  auto extend = [&](const Eigen::Vector2d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const Region& r : regions)
    for (const auto& p : r.polygon_xy) extend(p);
  extend(problem.start_left.p_W.head<2>());
  extend(problem.start_right.p_W.head<2>());
  extend(problem.goal.p_W.head<2>());
  for (const auto& s : plan.steps) extend(s.p_W.head<2>());
  lo -= Eigen::Vector2d(0.3, 0.3);
  hi += Eigen::Vector2d(0.3, 0.3);
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double px_per_m = std::clamp(1600.0 / extent, 20.0, 400.0);
  const int width = static_cast<int>(std::ceil((hi.x() - lo.x()) * px_per_m));
  const int height = static_cast<int>(std::ceil((hi.y() - lo.y()) * px_per_m));
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * px_per_m)),
                     static_cast<int>(std::lround((hi.y() - p.y()) * px_per_m)));
  };
  double zlo = 1e300, zhi = -1e300;
  for (const Region& r : regions) {
    zlo = std::min(zlo, r.z_min);
    zhi = std::max(zhi, r.z_max);
  }
  std::vector<size_t> order(regions.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return regions[a].z_max < regions[b].z_max; });
  for (size_t i : order) {
    const Region& r = regions[i];
    std::vector<cv::Point> poly;
    for (const auto& p : r.polygon_xy) poly.push_back(px(p));
    const double t = zhi > zlo ? (0.5 * (r.z_min + r.z_max) - zlo) / (zhi - zlo) : 0.5;
    const int g = static_cast<int>(120 + 110 * t);
    cv::fillConvexPoly(img, poly, cv::Scalar(g - 40, g, g - 40), cv::LINE_AA);
    cv::polylines(img, poly, true, cv::Scalar(60, 90, 60), 1, cv::LINE_AA);
  }
  auto foot = [&](const Eigen::Vector3d& p, double yaw, const cv::Scalar& colour, bool filled) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    std::vector<cv::Point> poly;
    for (const auto& k : {Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1), Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1)}) {
      const Eigen::Vector2d kk(k.x() * 0.5 * params.foot_length_m, k.y() * 0.5 * params.foot_width_m);
      poly.push_back(px(p.head<2>() + Eigen::Vector2d(c * kk.x() - s * kk.y(), s * kk.x() + c * kk.y())));
    }
    if (filled) cv::fillConvexPoly(img, poly, colour, cv::LINE_AA);
    cv::polylines(img, poly, true, filled ? cv::Scalar(0, 0, 0) : colour, 2, cv::LINE_AA);
    cv::line(img, px(p.head<2>()), px(p.head<2>() + 0.1 * Eigen::Vector2d(c, s)), cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  const cv::Scalar left(200, 80, 30), right(40, 40, 210);
  foot(problem.start_left.p_W, problem.start_left.yaw_rad, left, false);
  foot(problem.start_right.p_W, problem.start_right.yaw_rad, right, false);
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const auto& s = plan.steps[i];
    foot(s.p_W, s.rpy_rad.z(), s.foot == Foot::kLeft ? left : right, true);
    cv::putText(img, std::to_string(i + 1), px(s.p_W.head<2>()), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1);
  }
  const cv::Point g = px(problem.goal.p_W.head<2>());
  cv::drawMarker(img, g, cv::Scalar(0, 160, 255), cv::MARKER_CROSS, 20, 2);
  cv::putText(img, std::string(status_name(plan.status)) + "  " + std::to_string(plan.steps.size()) + " steps",
              cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw InvalidInput(path + ": cannot write PNG");
}

}  // namespace foothold::footstep_planner
