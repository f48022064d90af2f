// Files of a recorded or simulated stereo walk (multisense-sim --stereo-walk ... --output-dir D):
//   D/camera.yaml  the left camera: width, height, fx_px, fy_px, cx_px, cy_px, baseline_m
//   D/frames.txt   one line per frame: "disparity.png x y z qw qx qy qz", the left-camera
//                  pose X_WC (camera frame z forward, x right, y down) in world, metres;
//                  image paths relative to D.
#pragma once

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

#include "foothold/fusion/camera.hpp"

namespace foothold::fusion {

/// Reads camera.yaml. Throws std::runtime_error "FILE: key 'fx_px': ..." when a key is
/// missing or not a positive finite number.
PinholeCamera read_camera_yaml(const std::string& path);

struct FrameRecord {
  std::string image_path;                 // resolved against the frames file's folder
  std::optional<Eigen::Isometry3d> X_WC;  // empty when the line has no usable pose
  std::string problem;                    // why X_WC is empty: "frames.txt:7: ..."
};

/// Reads frames.txt. Blank lines and lines starting with '#' are skipped. A line whose pose
/// is missing, not a number, non-finite or a non-unit quaternion (|q| off 1 by over 1e-3)
/// still yields its frame, without a pose and with the reason, so the pipeline drops it with
/// a log line. Throws std::runtime_error when the file cannot be read.
std::vector<FrameRecord> read_frames_txt(const std::string& path);

}  // namespace foothold::fusion
