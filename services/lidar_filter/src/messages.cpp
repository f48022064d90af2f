#include "foothold/lidar_filter/messages.hpp"

#include <cmath>
#include <string>

#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::lidar_filter {

ScanLine from_message(const bot_core::planar_lidar_t& msg) {
  require(msg.nranges >= 0, "nranges is negative");
  require(msg.nintensities >= 0, "nintensities is negative");
  require_size(msg.ranges.size(), static_cast<std::size_t>(msg.nranges), "ranges");
  require_size(msg.intensities.size(), static_cast<std::size_t>(msg.nintensities), "intensities");
  ScanLine line;
  line.utime_end = msg.utime;
  line.rad0_rad = msg.rad0;
  line.radstep_rad = msg.radstep;
  line.ranges_m = msg.ranges;
  line.intensities = msg.intensities;
  return line;
}

bot_core::planar_lidar_t to_message(const ScanLine& line, const std::vector<float>& ranges_m) {
  bot_core::planar_lidar_t msg;
  msg.utime = line.utime_end;
  msg.nranges = static_cast<int32_t>(ranges_m.size());
  msg.ranges = ranges_m;
  msg.nintensities = static_cast<int32_t>(line.intensities.size());
  msg.intensities = line.intensities;
  msg.rad0 = line.rad0_rad;
  msg.radstep = line.radstep_rad;
  return msg;
}

double spindle_angle_rad(const bot_core::rigid_transform_t& msg) {
  require(msg.utime > 0, "utime " + std::to_string(msg.utime) + " is not positive");
  require_unit_quaternion(msg.quat, "quat");
  require(std::abs(msg.quat[1]) < 1e-3 && std::abs(msg.quat[2]) < 1e-3,
          "quat is not a rotation about the spindle (z) axis");
  return 2.0 * std::atan2(msg.quat[3], msg.quat[0]);
}

Eigen::Isometry3d body_pose(const bot_core::pose_t& msg) {
  require(msg.utime > 0, "utime " + std::to_string(msg.utime) + " is not positive");
  require_finite(msg.pos, 3, "pos");
  require_unit_quaternion(msg.orientation, "orientation");
  return to_isometry(msg);
}

std::vector<int8_t> labels_from_message(const foothold::scan_labels_t& msg) {
  require(msg.nranges >= 0, "nranges is negative");
  require_size(msg.labels.size(), static_cast<std::size_t>(msg.nranges), "labels");
  for (std::size_t i = 0; i < msg.labels.size(); ++i) {
    require(msg.labels[i] >= foothold::scan_labels_t::LABEL_SURFACE &&
                msg.labels[i] <= foothold::scan_labels_t::LABEL_NONE,
            "labels[" + std::to_string(i) + "] = " + std::to_string(msg.labels[i]) +
                " is not a LABEL_* value");
  }
  return msg.labels;
}

}  // namespace foothold::lidar_filter
