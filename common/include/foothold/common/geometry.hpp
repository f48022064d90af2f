// Geometry: Eigen poses <-> bot_core types, and the angle conventions of the project.
//
// Conventions (the same everywhere in foothold and in the original stack):
//  * Quaternions on the wire are (w, x, y, z), Hamilton, unit norm; q rotates vectors from
//    the child frame into the parent frame, so X_WB = (R(q), t) maps p_B to p_W = R p_B + t.
//  * Roll-pitch-yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll), radians (terrain files use degrees).
//  * World frame: z up; a robot's stance frame has X forward, Z up.
#pragma once

#include <Eigen/Geometry>

#include <bot_core/pose_t.hpp>
#include <bot_core/position_3d_t.hpp>
#include <bot_core/rigid_transform_t.hpp>

namespace foothold {

Eigen::Quaterniond quaternion_from_wxyz(const double wxyz[4]);
void quaternion_to_wxyz(const Eigen::Quaterniond& q, double wxyz[4]);

/// R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad);
Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy_rad);
/// Inverse of rotation_from_rpy, pitch in [-pi/2, pi/2].
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);
/// Heading of the rotated x axis projected on the world xy plane, radians.
double yaw_of(const Eigen::Matrix3d& R);
/// Wraps an angle to (-pi, pi].
double wrap_angle(double angle_rad);

Eigen::Isometry3d to_isometry(const bot_core::position_3d_t& pose);
/// The pose as sent, the quaternion NOT normalised, so that a check downstream can refuse a
/// non-unit one instead of acting on a silently repaired pose.
Eigen::Isometry3d to_isometry_as_sent(const bot_core::position_3d_t& pose);
Eigen::Isometry3d to_isometry(const bot_core::rigid_transform_t& transform);
Eigen::Isometry3d to_isometry(const bot_core::pose_t& pose);
bot_core::position_3d_t to_position_3d(const Eigen::Isometry3d& X);
bot_core::rigid_transform_t to_rigid_transform(const Eigen::Isometry3d& X, int64_t utime);
/// Velocities and accelerations are left zero.
bot_core::pose_t to_pose(const Eigen::Isometry3d& X, int64_t utime);

/// Pose from x, y, z and roll, pitch, yaw (radians).
Eigen::Isometry3d make_isometry(double x, double y, double z, double roll_rad, double pitch_rad,
                                double yaw_rad);

/// Interpolates between two poses: linear in translation, slerp in rotation; t in [0, 1].
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t);

}  // namespace foothold
