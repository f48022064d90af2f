#include "foothold/fusion/stereo_fusion.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include <foothold/common/log.hpp>

namespace foothold::fusion {

std::string check_camera_pose(const Eigen::Isometry3d& X_WC) {
  if (!X_WC.matrix().allFinite()) return "camera pose is not finite";
  if (X_WC.translation().norm() > 1e6) return "camera position is more than 1e6 m from the origin";
  const Eigen::Matrix3d R = X_WC.linear();
  if (!(R.transpose() * R).isIdentity(1e-3) || std::abs(R.determinant() - 1.0) > 1e-3)
    return "camera rotation is not a rotation";
  return {};
}

StereoFusion::StereoFusion(const PinholeCamera& camera, const FusionOptions& options, double reset_jump_m)
    : fusion_(camera, options), reset_jump_m_(reset_jump_m) {}

void StereoFusion::reset() {
  fusion_.reset();
  has_last_pose_ = false;
  rejected_in_row_ = 0;
}

std::string StereoFusion::check_frame(const cv::Mat& image, const std::optional<Eigen::Isometry3d>& X_WC) const {
  const PinholeCamera& camera = fusion_.camera();
  if (image.empty()) return "empty image";
  if (image.type() != CV_16UC1) return "image is not 16-bit single-channel";
  if (image.cols != camera.width || image.rows != camera.height) {
    std::ostringstream out;
    out << "image is " << image.cols << "x" << image.rows << ", the camera is " << camera.width << "x"
        << camera.height;
    return out.str();
  }
  if (!X_WC) return "no camera pose for this frame";
  return check_camera_pose(*X_WC);
}

FrameOutcome StereoFusion::drop(const std::string& frame_name, const std::string& reason) const {
  log::warn(frame_name, ": dropped frame: ", reason);
  FrameOutcome outcome;
  outcome.dropped_reason = reason;
  return outcome;
}

FrameOutcome StereoFusion::process_disparity(const cv::Mat& disparity16, const std::optional<Eigen::Isometry3d>& X_WC,
                                             const std::string& frame_name, bool raycast) {
  const std::string problem = check_frame(disparity16, X_WC);
  if (!problem.empty()) return drop(frame_name, problem);
  const FusionOptions& o = fusion_.options();
  disparity_to_depth(disparity16, fusion_.camera(), o.min_depth_m, o.max_depth_m, &input_depth_m_);
  return fuse(*X_WC, frame_name, raycast);
}

FrameOutcome StereoFusion::process_depth_mm(const cv::Mat& depth_mm, const std::optional<Eigen::Isometry3d>& X_WC,
                                            const std::string& frame_name, bool raycast) {
  const std::string problem = check_frame(depth_mm, X_WC);
  if (!problem.empty()) return drop(frame_name, problem);
  const FusionOptions& o = fusion_.options();
  depth_mm_to_m(depth_mm, o.min_depth_m, o.max_depth_m, &input_depth_m_);
  return fuse(*X_WC, frame_name, raycast);
}

FrameOutcome StereoFusion::fuse(const Eigen::Isometry3d& X_WC, const std::string& frame_name, bool raycast) {
  if (cv::countNonZero(input_depth_m_) == 0) return drop(frame_name, "no valid depth in range");
  FrameOutcome outcome;
  if (has_last_pose_) {
    const double jump_m = (X_WC.translation() - last_X_WC_.translation()).norm();
    if (jump_m > reset_jump_m_) {
      log::warn(frame_name, ": camera moved ", jump_m, " m since the last frame (limit ", reset_jump_m_,
                " m): pose jump, volume reset");
      fusion_.reset();
      outcome.volume_reset = true;
    }
  } else {
    outcome.volume_reset = true;
  }
  Eigen::Isometry3d X_WC_fused = X_WC;
  if (fusion_.options().align_to_model && !outcome.volume_reset) {
    outcome.align = fusion_.align(input_depth_m_, X_WC);
    const AlignResult& a = outcome.align;
    if (!a.consistent) {
      std::ostringstream reason;
      reason << std::fixed << std::setprecision(1) << "disagrees with the fused surface (" << 100.0 * a.free_space_fraction << " % of " << a.points
             << " samples in fused free space after a correction that moves them " << 100.0 * a.shift_m
             << " cm along the surface: " << 100.0 * a.correction_m << " cm, " << a.correction_deg
             << " deg): is its pose that of the image?";
      if (++rejected_in_row_ < fusion_.options().align_reset_after) {
        FrameOutcome dropped = drop(frame_name, reason.str());
        dropped.align = a;
        return dropped;
      }
      log::warn(frame_name, ": ", rejected_in_row_, " frames in a row disagreed with the fused surface: volume reset");
      fusion_.reset();
      outcome.volume_reset = true;
    } else if (a.judged && fusion_.options().align_apply_correction) {
      X_WC_fused = a.X_WC;
    }
  }
  rejected_in_row_ = 0;
  outcome.integrate = fusion_.integrate(input_depth_m_, X_WC_fused);
  last_X_WC_ = X_WC_fused;
  has_last_pose_ = true;
  if (raycast) outcome.raycast = fusion_.raycast(X_WC_fused, &fused_depth_m_, &input_depth_m_);
  outcome.fused = true;
  return outcome;
}

RaycastStats StereoFusion::render(const Eigen::Isometry3d& X_WC) { return fusion_.raycast(X_WC, &fused_depth_m_); }

void depth_to_points_W(const cv::Mat& depth_m, const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                       int stride, std::vector<Eigen::Vector3f>* points_W) {
  points_W->clear();
  const Eigen::Matrix3f R = X_WC.linear().cast<float>();
  const Eigen::Vector3f t = X_WC.translation().cast<float>();
  for (int v = 0; v < depth_m.rows; v += stride) {
    const float* row = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_m.cols; u += stride) {
      const float z = row[u];
      if (z <= 0.0f) continue;
      const Eigen::Vector3f p_C(static_cast<float>((u - camera.cx) / camera.fx) * z,
                                static_cast<float>((v - camera.cy) / camera.fy) * z, z);
      points_W->push_back(R * p_C + t);
    }
  }
}

}  // namespace foothold::fusion
