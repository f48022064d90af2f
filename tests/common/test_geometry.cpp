#include <gtest/gtest.h>

#include <cmath>

#include "foothold/common/geometry.hpp"

namespace foothold {
namespace {

TEST(Geometry, RpyIsZyxAndRoundTrips) {
  // Yaw of 90 degrees turns world x into world y.
  const Eigen::Matrix3d R_yaw = rotation_from_rpy(0, 0, M_PI / 2);
  EXPECT_TRUE((R_yaw * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  // R = Rz * Ry * Rx: a roll then pitch then yaw, applied right to left.
  const double r = 0.3, p = -0.4, y = 2.0;
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                   Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                   Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_TRUE(rotation_from_rpy(r, p, y).isApprox(expected, 1e-12));
  EXPECT_TRUE(rpy_from_rotation(expected).isApprox(Eigen::Vector3d(r, p, y), 1e-12));
  EXPECT_NEAR(yaw_of(expected), y, 1e-12);
}

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(0.25), 0.25, 1e-12);
}

TEST(Geometry, BotCoreConversionsUseWxyz) {
  const Eigen::Isometry3d X = make_isometry(1, 2, 3, 0.1, 0.2, 0.3);
  const bot_core::position_3d_t p = to_position_3d(X);
  const Eigen::Quaterniond q(X.linear());
  EXPECT_DOUBLE_EQ(p.rotation.w, q.w());
  EXPECT_DOUBLE_EQ(p.rotation.z, q.z());
  EXPECT_TRUE(to_isometry(p).isApprox(X, 1e-12));
  EXPECT_TRUE(to_isometry(to_rigid_transform(X, 5)).isApprox(X, 1e-12));
  const bot_core::pose_t pose = to_pose(X, 7);
  EXPECT_EQ(pose.utime, 7);
  EXPECT_DOUBLE_EQ(pose.orientation[0], q.w());
  EXPECT_TRUE(to_isometry(pose).isApprox(X, 1e-12));
}

TEST(Geometry, SpindleQuaternionConvention) {
  // The MultiSense driver's PRE_SPINDLE_TO_POST_SPINDLE: quat = (cos(a/2), 0, 0, sin(a/2)).
  const double a = 0.7;
  bot_core::rigid_transform_t t{};
  t.quat[0] = std::cos(a / 2);
  t.quat[3] = std::sin(a / 2);
  EXPECT_NEAR(yaw_of(to_isometry(t).linear()), a, 1e-12);
}

TEST(Geometry, InterpolateHalfway) {
  const Eigen::Isometry3d a = make_isometry(0, 0, 0, 0, 0, 0);
  const Eigen::Isometry3d b = make_isometry(2, 0, 0, 0, 0, 1.0);
  const Eigen::Isometry3d mid = interpolate(a, b, 0.5);
  EXPECT_NEAR(mid.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(yaw_of(mid.linear()), 0.5, 1e-12);
}

}  // namespace
}  // namespace foothold
