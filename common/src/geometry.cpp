#include "foothold/common/geometry.hpp"

#include <cmath>

namespace foothold {

Eigen::Quaterniond quaternion_from_wxyz(const double wxyz[4]) {
  return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized();
}

void quaternion_to_wxyz(const Eigen::Quaterniond& q, double wxyz[4]) {
  wxyz[0] = q.w();
  wxyz[1] = q.x();
  wxyz[2] = q.y();
  wxyz[3] = q.z();
}

Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy_rad) {
  return rotation_from_rpy(rpy_rad.x(), rpy_rad.y(), rpy_rad.z());
}

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin(p), R(2,1) = cos(p) sin(r), R(1,0) = sin(y) cos(p).
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double roll, yaw;
  if (std::abs(R(2, 0)) < 1.0 - 1e-9) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock: only roll - yaw (or roll + yaw) is defined; put it all in yaw.
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

double wrap_angle(double angle_rad) {
  double a = std::fmod(angle_rad + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

Eigen::Isometry3d to_isometry(const bot_core::position_3d_t& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.translation.x, pose.translation.y, pose.translation.z);
  X.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return X;
}

Eigen::Isometry3d to_isometry_as_sent(const bot_core::position_3d_t& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.translation.x, pose.translation.y, pose.translation.z);
  X.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .toRotationMatrix();
  return X;
}

Eigen::Isometry3d to_isometry(const bot_core::rigid_transform_t& transform) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(transform.trans[0], transform.trans[1], transform.trans[2]);
  X.linear() = quaternion_from_wxyz(transform.quat).toRotationMatrix();
  return X;
}

Eigen::Isometry3d to_isometry(const bot_core::pose_t& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.pos[0], pose.pos[1], pose.pos[2]);
  X.linear() = quaternion_from_wxyz(pose.orientation).toRotationMatrix();
  return X;
}

bot_core::position_3d_t to_position_3d(const Eigen::Isometry3d& X) {
  bot_core::position_3d_t out;
  out.translation.x = X.translation().x();
  out.translation.y = X.translation().y();
  out.translation.z = X.translation().z();
  const Eigen::Quaterniond q(X.linear());
  out.rotation.w = q.w();
  out.rotation.x = q.x();
  out.rotation.y = q.y();
  out.rotation.z = q.z();
  return out;
}

bot_core::rigid_transform_t to_rigid_transform(const Eigen::Isometry3d& X, int64_t utime) {
  bot_core::rigid_transform_t out;
  out.utime = utime;
  for (int i = 0; i < 3; ++i) out.trans[i] = X.translation()[i];
  quaternion_to_wxyz(Eigen::Quaterniond(X.linear()), out.quat);
  return out;
}

bot_core::pose_t to_pose(const Eigen::Isometry3d& X, int64_t utime) {
  bot_core::pose_t out{};
  out.utime = utime;
  for (int i = 0; i < 3; ++i) {
    out.pos[i] = X.translation()[i];
    out.vel[i] = 0.0;
    out.rotation_rate[i] = 0.0;
    out.accel[i] = 0.0;
  }
  quaternion_to_wxyz(Eigen::Quaterniond(X.linear()), out.orientation);
  return out;
}

Eigen::Isometry3d make_isometry(double x, double y, double z, double roll_rad, double pitch_rad,
                                double yaw_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_from_rpy(roll_rad, pitch_rad, yaw_rad);
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = (1.0 - t) * a.translation() + t * b.translation();
  X.linear() = Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

}  // namespace foothold
