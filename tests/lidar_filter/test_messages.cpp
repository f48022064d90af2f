// Validation of the wire messages at lidar-filter's boundary.
#include <gtest/gtest.h>

#include <cmath>

#include "foothold/common/validate.hpp"
#include "foothold/lidar_filter/messages.hpp"

namespace foothold::lidar_filter {
namespace {

TEST(Messages, SpindleAngleFromTheDriversQuaternion) {
  for (double a : {-3.0, -1.0, 0.0, 0.5, 3.1}) {
    bot_core::rigid_transform_t msg{};
    msg.utime = 10;
    msg.quat[0] = std::cos(a / 2);
    msg.quat[3] = std::sin(a / 2);
    EXPECT_NEAR(spindle_angle_rad(msg), a, 1e-12);
  }
  bot_core::rigid_transform_t tilted{};
  tilted.utime = 10;
  tilted.quat[0] = std::cos(0.2);
  tilted.quat[1] = std::sin(0.2);
  EXPECT_THROW(spindle_angle_rad(tilted), InvalidInput);
  bot_core::rigid_transform_t zero{};
  zero.utime = 10;
  EXPECT_THROW(spindle_angle_rad(zero), InvalidInput) << "zero quaternion";
  bot_core::rigid_transform_t nan{};
  nan.utime = 10;
  nan.quat[0] = std::nan("");
  EXPECT_THROW(spindle_angle_rad(nan), InvalidInput);
}

TEST(Messages, BodyPoseValidated) {
  bot_core::pose_t msg{};
  msg.utime = 5;
  msg.pos[0] = 1.0;
  msg.orientation[0] = 1.0;
  EXPECT_NEAR(body_pose(msg).translation().x(), 1.0, 1e-12);
  msg.pos[2] = std::nan("");
  EXPECT_THROW(body_pose(msg), InvalidInput);
  msg.pos[2] = 0.0;
  msg.orientation[0] = 2.0;
  EXPECT_THROW(body_pose(msg), InvalidInput);
  msg.orientation[0] = 1.0;
  msg.utime = -1;
  EXPECT_THROW(body_pose(msg), InvalidInput);
}

TEST(Messages, ScanArraysMustMatchTheirCounts) {
  bot_core::planar_lidar_t msg{};
  msg.utime = 7;
  msg.nranges = 3;
  msg.ranges = {1.0f, 2.0f, 3.0f};
  msg.nintensities = 0;
  msg.rad0 = -0.1f;
  msg.radstep = 0.1f;
  const ScanLine line = from_message(msg);
  EXPECT_EQ(line.ranges_m.size(), 3u);
  EXPECT_EQ(to_message(line, {0.0f, 2.0f, 3.0f}).ranges[0], 0.0f);
  msg.nranges = 4;
  EXPECT_THROW(from_message(msg), InvalidInput);
  msg.nranges = 3;
  msg.nintensities = 2;
  EXPECT_THROW(from_message(msg), InvalidInput);
}

TEST(Messages, TruthLabelsMustBeKnownValues) {
  foothold::scan_labels_t msg{};
  msg.utime = 1;
  msg.nranges = 3;
  msg.labels = {0, 1, 3};
  EXPECT_EQ(labels_from_message(msg).size(), 3u);
  msg.labels[1] = 9;
  EXPECT_THROW(labels_from_message(msg), InvalidInput);
  msg.nranges = 2;
  EXPECT_THROW(labels_from_message(msg), InvalidInput);
}

}  // namespace
}  // namespace foothold::lidar_filter
