#include "foothold/replay/replay_summary.hpp"

#include <bot_core/pointcloud_t.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "foothold/common/eventlog.hpp"

namespace foothold::replay {

namespace {

const char* const kCloudChannels[] = {"LIDAR_SWEEP_CLOUD", "STEREO_FUSED_CLOUD"};
constexpr std::size_t kKeptClouds = 4;  // a region list answers one of the last few clouds

nlohmann::json vertices_json(const std::vector<std::vector<float>>& vertices) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : vertices) {
    if (v.size() == 3) out.push_back({v[0], v[1], v[2]});
  }
  return out;
}

}  // namespace

ReplaySummary summarize_replay(const std::string& log_path) {
  ReplaySummary s;
  struct Cloud {
    std::string channel;
    int64_t utime;
    std::vector<Eigen::Vector3f> points;
  };
  std::vector<Cloud> recent;
  LogReader reader(log_path);
  LogEvent event;
  while (reader.next(&event)) {
    try {
      if (std::find(std::begin(kCloudChannels), std::end(kCloudChannels), event.channel) != std::end(kCloudChannels)) {
        const auto msg = event.decode<bot_core::pointcloud_t>();
        ++s.clouds[event.channel];
        Cloud cloud{event.channel, msg.utime, {}};
        cloud.points.reserve(msg.points.size());
        for (const auto& p : msg.points) {
          if (p.size() == 3 && std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) {
            cloud.points.emplace_back(p[0], p[1], p[2]);
          }
        }
        recent.push_back(std::move(cloud));
        if (recent.size() > kKeptClouds) recent.erase(recent.begin());
      } else if (event.channel == "TERRAIN_REGIONS") {
        auto msg = event.decode<foothold::planar_region_list_t>();
        s.regions_per_list.push_back(msg.n_regions);
        for (auto it = recent.rbegin(); it != recent.rend(); ++it) {
          if (it->utime != msg.cloud_utime) continue;
          RegionSnapshot& snapshot = s.last[it->channel];
          snapshot.cloud_channel = it->channel;
          snapshot.regions = std::move(msg);
          snapshot.points_W = it->points;
          break;
        }
      }
    } catch (const InvalidInput&) {
      ++s.undecodable;
    }
  }
  return s;
}

nlohmann::json regions_to_json(const foothold::planar_region_list_t& list) {
  nlohmann::json regions = nlohmann::json::array();
  for (const auto& r : list.regions) {
    nlohmann::json rectangle = nlohmann::json::array();
    for (const auto& corner : r.rectangle) rectangle.push_back({corner[0], corner[1], corner[2]});
    nlohmann::json pieces = nlohmann::json::array();
    for (const auto& piece : r.convex_pieces) pieces.push_back(vertices_json(piece.vertices));
    regions.push_back({{"id", r.id},
                       {"plane", {r.normal[0], r.normal[1], r.normal[2], r.offset}},
                       {"num_points", r.num_points},
                       {"rms_m", r.rms_m},
                       {"hull", vertices_json(r.hull)},
                       {"rectangle", rectangle},
                       {"convex_pieces", pieces}});
  }
  return {{"regions", regions}, {"cloud_utime", list.cloud_utime}};
}

cv::Mat render_snapshot(const RegionSnapshot& snapshot, double pixels_per_m) {
  // Bounds: the regions, and the points between their 2nd and 98th percentiles in x and y,
  // so a few far stray returns do not shrink everything else to a dot.
  Eigen::Vector2f lo(1e9f, 1e9f), hi(-1e9f, -1e9f);
  auto grow = [&](float x, float y) {
    lo = lo.cwiseMin(Eigen::Vector2f(x, y));
    hi = hi.cwiseMax(Eigen::Vector2f(x, y));
  };
  float z_lo = 1e9f, z_hi = -1e9f;
  if (!snapshot.points_W.empty()) {
    std::vector<float> xs, ys;
    xs.reserve(snapshot.points_W.size());
    ys.reserve(snapshot.points_W.size());
    for (const auto& p : snapshot.points_W) {
      xs.push_back(p.x());
      ys.push_back(p.y());
      z_lo = std::min(z_lo, p.z());
      z_hi = std::max(z_hi, p.z());
    }
    auto at = [](std::vector<float>& v, double q) {
      auto it = v.begin() + static_cast<std::ptrdiff_t>(q * (v.size() - 1));
      std::nth_element(v.begin(), it, v.end());
      return *it;
    };
    grow(at(xs, 0.02), at(ys, 0.02));
    grow(at(xs, 0.98), at(ys, 0.98));
  }
  for (const auto& r : snapshot.regions.regions) {
    for (const auto& v : r.hull) grow(v[0], v[1]);
  }
  if (lo.x() > hi.x()) lo = hi = Eigen::Vector2f::Zero();
  const Eigen::Vector2f size = (hi - lo).cwiseMin(Eigen::Vector2f(20.0f, 20.0f)) + Eigen::Vector2f(0.4f, 0.4f);
  const Eigen::Vector2f origin = lo - Eigen::Vector2f(0.2f, 0.2f);
  cv::Mat image(std::max(1, int(size.y() * pixels_per_m)), std::max(1, int(size.x() * pixels_per_m)), CV_8UC3,
                cv::Scalar(255, 255, 255));
  auto pixel = [&](float x, float y) {
    return cv::Point(int((x - origin.x()) * pixels_per_m), image.rows - 1 - int((y - origin.y()) * pixels_per_m));
  };
  const float z_span = std::max(0.05f, z_hi - z_lo);
  for (const auto& p : snapshot.points_W) {
    const cv::Point q = pixel(p.x(), p.y());
    if (q.x < 0 || q.y < 0 || q.x >= image.cols || q.y >= image.rows) continue;
    const int shade = 200 - int(150.0f * (p.z() - z_lo) / z_span);
    image.at<cv::Vec3b>(q) = cv::Vec3b(shade, shade, shade);
  }
  std::vector<std::vector<cv::Point>> hulls;
  std::vector<cv::Scalar> colours;
  for (std::size_t i = 0; i < snapshot.regions.regions.size(); ++i) {
    std::vector<cv::Point> hull;
    for (const auto& v : snapshot.regions.regions[i].hull) hull.push_back(pixel(v[0], v[1]));
    if (hull.size() < 3) continue;
    // Golden-angle hues: neighbouring ids get clearly different colours.
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(int(i * 137.5) % 180, 200, 230)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    hulls.push_back(std::move(hull));
    colours.emplace_back(c[0], c[1], c[2]);
  }
  cv::Mat fill = image.clone();
  for (std::size_t i = 0; i < hulls.size(); ++i) cv::fillConvexPoly(fill, hulls[i], colours[i], cv::LINE_AA);
  cv::addWeighted(fill, 0.35, image, 0.65, 0.0, image);
  for (std::size_t i = 0; i < hulls.size(); ++i) cv::polylines(image, hulls[i], true, colours[i] * 0.5, 2, cv::LINE_AA);
  const cv::Point bar(10, image.rows - 12);
  cv::line(image, bar, bar + cv::Point(int(pixels_per_m), 0), cv::Scalar(0, 0, 0), 3);
  cv::putText(image, "1 m", bar + cv::Point(0, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(image, snapshot.cloud_channel + ": " + std::to_string(snapshot.regions.n_regions) + " regions",
              cv::Point(10, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  return image;
}

}  // namespace foothold::replay
