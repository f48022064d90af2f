// The wire messages of lidar-filter as the library's plain types, validated at the boundary
// (shared by the LCM service and the one-shot log mode). No transport here.
#pragma once

#include <Eigen/Geometry>

#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <foothold/scan_labels_t.hpp>

#include "foothold/lidar_filter/scan_filter.hpp"

namespace foothold::lidar_filter {

/// Throws InvalidInput when nranges / nintensities disagree with the arrays. The contents
/// are checked by validate() when the line is added to a SweepBuilder.
ScanLine from_message(const bot_core::planar_lidar_t& msg);
/// The line with `ranges_m` in place of its own ranges.
bot_core::planar_lidar_t to_message(const ScanLine& line, const std::vector<float>& ranges_m);

/// Spindle angle (radians) of a PRE_SPINDLE_TO_POST_SPINDLE transform. Throws InvalidInput
/// unless utime > 0 and quat is a finite unit quaternion about z: (cos(a/2), 0, 0, sin(a/2)).
double spindle_angle_rad(const bot_core::rigid_transform_t& msg);

/// X_WB of POSE_BODY. Throws InvalidInput unless utime > 0, pos is finite and orientation
/// a unit quaternion.
Eigen::Isometry3d body_pose(const bot_core::pose_t& msg);

/// Truth labels of SIM_TRUTH_SCAN_LABELS; throws InvalidInput when nranges disagrees with
/// the array or a label is not a LABEL_* value.
std::vector<int8_t> labels_from_message(const foothold::scan_labels_t& msg);

}  // namespace foothold::lidar_filter
