#include "foothold/common/pointcloud.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "foothold/common/validate.hpp"

namespace foothold {

const std::vector<float>* PointCloud::channel(const std::string& name) const {
  for (std::size_t c = 0; c < channel_names.size(); ++c) {
    if (channel_names[c] == name) return &channels[c];
  }
  return nullptr;
}

std::vector<float>& PointCloud::add_channel(const std::string& name) {
  for (std::size_t c = 0; c < channel_names.size(); ++c) {
    if (channel_names[c] == name) return channels[c];
  }
  channel_names.push_back(name);
  channels.emplace_back(points.size(), 0.0f);
  return channels.back();
}

void PointCloud::push_back(const Eigen::Vector3f& p, std::initializer_list<float> channel_values) {
  points.push_back(p);
  auto value = channel_values.begin();
  for (auto& ch : channels) {
    ch.push_back(value != channel_values.end() ? *value++ : 0.0f);
  }
}

void PointCloud::clear() {
  points.clear();
  for (auto& ch : channels) ch.clear();
}

PointCloud from_lcm(const bot_core::pointcloud_t& msg, std::size_t max_points) {
  require_count(msg.n_points, static_cast<int64_t>(max_points), "n_points");
  require_size(msg.points.size(), static_cast<std::size_t>(msg.n_points), "points");
  require_count(msg.n_channels, 64, "n_channels");
  require_size(msg.channel_names.size(), static_cast<std::size_t>(msg.n_channels), "channel_names");
  require_size(msg.channels.size(), static_cast<std::size_t>(msg.n_channels), "channels");
  PointCloud cloud;
  cloud.utime = msg.utime;
  cloud.frame_id = msg.frame_id;
  cloud.points.resize(msg.points.size());
  for (std::size_t i = 0; i < msg.points.size(); ++i) {
    const auto& p = msg.points[i];
    require_size(p.size(), 3, "points[i]");
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw InvalidInput("points[" + std::to_string(i) + "] is not finite");
    }
    cloud.points[i] = Eigen::Vector3f(p[0], p[1], p[2]);
  }
  cloud.channel_names = msg.channel_names;
  cloud.channels.resize(msg.channels.size());
  for (std::size_t c = 0; c < msg.channels.size(); ++c) {
    require_size(msg.channels[c].size(), msg.points.size(), "channels[c]");
    cloud.channels[c] = msg.channels[c];
  }
  return cloud;
}

bot_core::pointcloud_t to_lcm(const PointCloud& cloud, int32_t seq) {
  bot_core::pointcloud_t msg;
  msg.utime = cloud.utime;
  msg.seq = seq;
  msg.frame_id = cloud.frame_id;
  msg.n_points = static_cast<int32_t>(cloud.points.size());
  msg.points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    msg.points[i] = {cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z()};
  }
  msg.n_channels = static_cast<int32_t>(cloud.channels.size());
  msg.channel_names = cloud.channel_names;
  msg.channels = cloud.channels;
  return msg;
}

namespace {

float read_as_float(const uint8_t* at, uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: return static_cast<float>(*reinterpret_cast<const int8_t*>(at));
    case pcl::PCLPointField::UINT8: return static_cast<float>(*at);
    case pcl::PCLPointField::INT16: { int16_t v; std::memcpy(&v, at, 2); return v; }
    case pcl::PCLPointField::UINT16: { uint16_t v; std::memcpy(&v, at, 2); return v; }
    case pcl::PCLPointField::INT32: { int32_t v; std::memcpy(&v, at, 4); return static_cast<float>(v); }
    case pcl::PCLPointField::UINT32: { uint32_t v; std::memcpy(&v, at, 4); return static_cast<float>(v); }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, at, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, at, 8); return static_cast<float>(v); }
    default: return std::nanf("");
  }
}

}  // namespace

PointCloud read_pcd(const std::string& path) {
  if (!std::ifstream(path)) throw std::runtime_error(path + ": cannot open PCD file");
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  // PCL prints its own diagnostics on stderr; our message below names the file.
  if (reader.read(path, blob) < 0) throw std::runtime_error(path + ": not a readable PCD file");

  const pcl::PCLPointField* axes[3] = {nullptr, nullptr, nullptr};
  std::vector<const pcl::PCLPointField*> extra;
  for (const auto& field : blob.fields) {
    if (field.name == "x") axes[0] = &field;
    else if (field.name == "y") axes[1] = &field;
    else if (field.name == "z") axes[2] = &field;
    else if (field.name != "_" && !field.name.empty()) extra.push_back(&field);
  }
  const char* axis_names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!axes[a]) throw std::runtime_error(path + ": field '" + axis_names[a] + "' is missing");
    if (axes[a]->datatype != pcl::PCLPointField::FLOAT32 && axes[a]->datatype != pcl::PCLPointField::FLOAT64) {
      throw std::runtime_error(path + ": field '" + axis_names[a] + "' is not a float type");
    }
  }
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  if (blob.data.size() < n * blob.point_step) {
    throw std::runtime_error(path + ": data is shorter than its header declares (" +
                             std::to_string(n) + " points)");
  }

  PointCloud cloud;
  cloud.points.reserve(n);
  for (const auto* field : extra) cloud.channel_names.push_back(field->name);
  cloud.channels.resize(extra.size());
  for (auto& ch : cloud.channels) ch.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t* point = blob.data.data() + i * blob.point_step;
    const Eigen::Vector3f p(read_as_float(point + axes[0]->offset, axes[0]->datatype),
                            read_as_float(point + axes[1]->offset, axes[1]->datatype),
                            read_as_float(point + axes[2]->offset, axes[2]->datatype));
    if (!p.allFinite()) continue;  // organized clouds mark missing returns with NaN
    cloud.points.push_back(p);
    for (std::size_t c = 0; c < extra.size(); ++c) {
      cloud.channels[c].push_back(read_as_float(point + extra[c]->offset, extra[c]->datatype));
    }
  }
  return cloud;
}

void write_pcd(const std::string& path, const PointCloud& cloud) {
  pcl::PCLPointCloud2 blob;
  const std::size_t n_fields = 3 + cloud.channels.size();
  const char* axis_names[3] = {"x", "y", "z"};
  for (std::size_t f = 0; f < n_fields; ++f) {
    pcl::PCLPointField field;
    field.name = f < 3 ? axis_names[f] : cloud.channel_names[f - 3];
    field.offset = static_cast<uint32_t>(4 * f);
    field.datatype = pcl::PCLPointField::FLOAT32;
    field.count = 1;
    blob.fields.push_back(field);
  }
  blob.height = 1;
  blob.width = static_cast<uint32_t>(cloud.points.size());
  blob.point_step = static_cast<uint32_t>(4 * n_fields);
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = true;
  blob.data.resize(static_cast<std::size_t>(blob.row_step));
  float* out = reinterpret_cast<float*>(blob.data.data());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    float* row = out + i * n_fields;
    row[0] = cloud.points[i].x();
    row[1] = cloud.points[i].y();
    row[2] = cloud.points[i].z();
    for (std::size_t c = 0; c < cloud.channels.size(); ++c) row[3 + c] = cloud.channels[c][i];
  }
  pcl::PCDWriter writer;
  if (writer.writeBinary(path, blob) != 0) throw std::runtime_error(path + ": cannot write PCD file");
}

}  // namespace foothold
