// Point clouds: foothold's light cloud type, bot_core.pointcloud_t <-> it, PCD files.
// No PCL in this header (PCL headers compile slowly); pcl_conversions.hpp converts to PCL.
#pragma once

#include <Eigen/Core>

#include <bot_core/pointcloud_t.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace foothold {

/// An unorganized cloud: xyz in metres plus named per-point float channels
/// ("intensity", "label", "rejected", ...).
struct PointCloud {
  int64_t utime = 0;              // microseconds
  std::string frame_id = "local"; // "local" = world
  std::vector<Eigen::Vector3f> points;
  std::vector<std::string> channel_names;
  std::vector<std::vector<float>> channels;  // channels[c][i] belongs to points[i]

  std::size_t size() const { return points.size(); }
  /// The channel's values, or nullptr when the cloud has no such channel.
  const std::vector<float>* channel(const std::string& name) const;
  /// Adds (or returns the existing) channel, sized to the cloud.
  std::vector<float>& add_channel(const std::string& name);
  /// Appends a point with a value for each existing channel (missing values are 0).
  void push_back(const Eigen::Vector3f& p, std::initializer_list<float> channel_values = {});
  void clear();
};

/// Validates and converts: array sizes must agree, points must be finite (a message holding
/// any NaN point is invalid), at most `max_points`. Throws InvalidInput naming the field.
PointCloud from_lcm(const bot_core::pointcloud_t& msg, std::size_t max_points = 10'000'000);
bot_core::pointcloud_t to_lcm(const PointCloud& cloud, int32_t seq = 0);

/// Reads any PCD (ascii, binary, binary_compressed) with fields x y z and any others, which
/// become channels (first element of each, as float). Points with a non-finite coordinate
/// are skipped. Throws std::runtime_error "FILE: ..." naming the file and the missing or bad
/// field.
PointCloud read_pcd(const std::string& path);
/// Writes a binary PCD with fields x y z and one float field per channel.
void write_pcd(const std::string& path, const PointCloud& cloud);

}  // namespace foothold
