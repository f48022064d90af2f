#include "foothold/fusion/synthetic_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foothold::fusion {

double SyntheticScene::ray_depth(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W, double max_t) const {
  double best = max_t;
  if (dir_W.z() < -1e-12) {
    const double t = (ground_z - origin_W.z()) / dir_W.z();
    if (t > 0.0) best = std::min(best, t);
  }
  for (const SceneBox& box : boxes) {
    // Slab test in the box frame.
    const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
    const Eigen::Vector3d o = origin_W - box.center_W;
    const Eigen::Vector3d o_B(c * o.x() + s * o.y(), -s * o.x() + c * o.y(), o.z());
    const Eigen::Vector3d d_B(c * dir_W.x() + s * dir_W.y(), -s * dir_W.x() + c * dir_W.y(), dir_W.z());
    double t_in = 0.0, t_out = best;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      const double half = 0.5 * box.size[a];
      if (std::abs(d_B[a]) < 1e-12) {
        miss = std::abs(o_B[a]) > half;
        continue;
      }
      double t0 = (-half - o_B[a]) / d_B[a], t1 = (half - o_B[a]) / d_B[a];
      if (t0 > t1) std::swap(t0, t1);
      t_in = std::max(t_in, t0);
      t_out = std::min(t_out, t1);
      miss = t_in > t_out;
    }
    if (!miss && t_in > 0.0) best = std::min(best, t_in);
  }
  return best < max_t ? best : 0.0;
}

void SyntheticScene::render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& X_WC, cv::Mat* depth_m,
                                  double max_range_m) const {
  depth_m->create(camera.height, camera.width, CV_32FC1);
  const Eigen::Matrix3d R = X_WC.linear();
  for (int v = 0; v < camera.height; ++v) {
    float* row = depth_m->ptr<float>(v);
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray_C((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
      const Eigen::Vector3d dir_W = R * ray_C;
      row[u] = static_cast<float>(ray_depth(X_WC.translation(), dir_W, max_range_m / dir_W.norm()));
    }
  }
}

SyntheticScene block_field_scene() {
  SyntheticScene scene;
  // 0.4 x 0.4 x 0.15 m blocks: a row of singles, a row of doubles, some yawed, like a DRC course.
  const double block_h = 0.15;
  for (int i = 0; i < 4; ++i) {
    const double y = -0.9 + 0.6 * i;
    scene.boxes.push_back({Eigen::Vector3d(1.6, y, 0.5 * block_h), Eigen::Vector3d(0.4, 0.4, block_h), 0.0});
    scene.boxes.push_back(
        {Eigen::Vector3d(2.4, y + 0.2, block_h), Eigen::Vector3d(0.4, 0.4, 2 * block_h), (i % 2) * 0.26});
  }
  scene.boxes.push_back({Eigen::Vector3d(3.2, 0.0, 1.5 * block_h), Eigen::Vector3d(0.8, 1.6, 3 * block_h), 0.0});
  return scene;
}

Eigen::Isometry3d head_camera_pose(double x_m, double y_m, double yaw_rad, double height_m, double pitch_down_rad) {
  // Camera axes in a level, +x-looking body frame: x_C = -y, y_C = -z, z_C = +x.
  Eigen::Matrix3d R_level;
  R_level.col(0) = Eigen::Vector3d(0, -1, 0);
  R_level.col(1) = Eigen::Vector3d(0, 0, -1);
  R_level.col(2) = Eigen::Vector3d(1, 0, 0);
  // Pitching down turns the optical axis towards -z about the camera's x (right) axis.
  const Eigen::Matrix3d R_WC = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_level *
                               Eigen::AngleAxisd(-pitch_down_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = R_WC;
  X_WC.translation() = Eigen::Vector3d(x_m, y_m, height_m);
  return X_WC;
}

std::vector<Eigen::Vector3f> lidar_sweep(const SyntheticScene& scene, const Eigen::Vector3d& origin_W, int lines,
                                         int beams, double max_range_m) {
  std::vector<Eigen::Vector3f> points;
  const double arc_rad = 270.0 * M_PI / 180.0;
  for (int line = 0; line < lines; ++line) {
    const double spindle_rad = M_PI * line / lines;
    for (int beam = 0; beam < beams; ++beam) {
      const double b = -0.5 * arc_rad + arc_rad * beam / (beams - 1);
      const Eigen::Vector3d dir(std::cos(b), std::sin(b) * std::cos(spindle_rad), std::sin(b) * std::sin(spindle_rad));
      const double range = scene.ray_depth(origin_W, dir, max_range_m);
      if (range > 0.0) points.push_back((origin_W + range * dir).cast<float>());
    }
  }
  return points;
}

void noisy_disparity(const cv::Mat& depth_m, const PinholeCamera& camera, double sigma_px, std::mt19937* rng,
                     cv::Mat* disparity16) {
  disparity16->create(depth_m.rows, depth_m.cols, CV_16UC1);
  std::normal_distribution<double> noise(0.0, sigma_px);
  const double fb = camera.fx * camera.baseline_m;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* out = disparity16->ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      if (in[u] <= 0.0f) {
        out[u] = 0;
        continue;
      }
      const double d16 = std::round((fb / in[u] + (sigma_px > 0.0 ? noise(*rng) : 0.0)) * kDisparityUnitsPerPixel);
      out[u] = static_cast<uint16_t>(std::clamp(d16, 1.0, 65535.0));
    }
  }
}

cv::Mat depth_edge_band(const cv::Mat& truth_m, int radius_px, double jump_m) {
  cv::Mat edges(truth_m.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u) {
      const float z = truth_m.at<float>(v, u);
      const int nu = std::min(u + 1, truth_m.cols - 1), nv = std::min(v + 1, truth_m.rows - 1);
      for (const float n : {truth_m.at<float>(v, nu), truth_m.at<float>(nv, u)}) {
        if ((z > 0.0f) != (n > 0.0f) || std::abs(n - z) > jump_m + 0.02 * std::max(z, n)) edges.at<uint8_t>(v, u) = 1;
      }
    }
  cv::Mat band(truth_m.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u) {
      if (!edges.at<uint8_t>(v, u)) continue;
      for (int dv = -radius_px; dv <= radius_px + 1; ++dv)
        for (int du = -radius_px; du <= radius_px + 1; ++du) {
          const int y = v + dv, x = u + du;
          if (y >= 0 && y < truth_m.rows && x >= 0 && x < truth_m.cols) band.at<uint8_t>(y, x) = 1;
        }
    }
  return band;
}

DepthErrors depth_errors(const cv::Mat& estimate_m, const cv::Mat& truth_m, const cv::Mat& mask, double outlier_m) {
  DepthErrors errors;
  double sum_sq = 0.0;
  int outliers = 0;
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u) {
      const float e = estimate_m.at<float>(v, u), t = truth_m.at<float>(v, u);
      if (!mask.at<uint8_t>(v, u) || e <= 0.0f || t <= 0.0f) continue;
      const double d = static_cast<double>(e) - t;
      sum_sq += d * d;
      outliers += std::abs(d) > outlier_m;
      ++errors.pixels;
    }
  if (errors.pixels > 0) {
    errors.rms_m = std::sqrt(sum_sq / errors.pixels);
    errors.outlier_fraction = static_cast<double>(outliers) / errors.pixels;
  }
  return errors;
}

EdgeErrors edge_errors(const cv::Mat& estimate_m, const cv::Mat& truth_m, const cv::Mat& mask, double fx_px,
                       int radius_px, double jump_m) {
  EdgeErrors errors;
  cv::Mat near_edge(truth_m.size(), CV_8UC1, cv::Scalar(0));
  const int rows = truth_m.rows, cols = truth_m.cols;
  for (int v = 0; v < rows; ++v)
    for (int u = 0; u < cols; ++u) {
      const float z = truth_m.at<float>(v, u);
      if (z <= 0.0f || !mask.at<uint8_t>(v, u)) continue;
      bool edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int n = 0; n < 4 && !edge; ++n) {
        const int x = u + du[n], y = v + dv[n];
        if (x < 0 || y < 0 || x >= cols || y >= rows) continue;
        const float far = truth_m.at<float>(y, x);
        edge = far <= 0.0f || far - z > jump_m;
      }
      if (!edge) continue;
      ++errors.edge_pixels;
      for (int y = std::max(0, v - radius_px); y <= std::min(rows - 1, v + radius_px); ++y)
        for (int x = std::max(0, u - radius_px); x <= std::min(cols - 1, u + radius_px); ++x) near_edge.at<uint8_t>(y, x) = 1;
    }
  double width_sum = 0.0;
  for (int v = 0; v < rows; ++v)
    for (int u = 0; u < cols; ++u) {
      const float e = estimate_m.at<float>(v, u), t = truth_m.at<float>(v, u);
      if (!near_edge.at<uint8_t>(v, u) || e <= 0.0f || t <= 0.0f || std::abs(e - t) <= jump_m) continue;
      ++errors.misplaced_pixels;
      width_sum += t / fx_px;
    }
  if (errors.edge_pixels > 0) errors.mean_width_m = width_sum / errors.edge_pixels;
  return errors;
}

FusionQuality compare_with_truth(const cv::Mat& raw_m, const cv::Mat& fused_m, const cv::Mat& truth_m,
                                 const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                                 const Eigen::Vector3d& lo_W, const Eigen::Vector3d& hi_W, double margin_m,
                                 double max_depth_m) {
  FusionQuality q;
  q.compared = cv::Mat(truth_m.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u) {
      const double z = truth_m.at<float>(v, u);
      if (z <= 0.0 || z > max_depth_m) continue;
      const Eigen::Vector3d p_W =
          X_WC * Eigen::Vector3d((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
      q.compared.at<uint8_t>(v, u) =
          (p_W.array() > lo_W.array() + margin_m).all() && (p_W.array() < hi_W.array() - margin_m).all();
    }
  q.surface = q.compared & (depth_edge_band(truth_m, 2, 0.05) == 0);
  q.raw_surface = depth_errors(raw_m, truth_m, q.surface, 0.05);
  q.fused_surface = depth_errors(fused_m, truth_m, q.surface, 0.05);
  q.raw_edges = edge_errors(raw_m, truth_m, q.compared, camera.fx, 3, 0.05);
  q.fused_edges = edge_errors(fused_m, truth_m, q.compared, camera.fx, 3, 0.05);
  return q;
}

}  // namespace foothold::fusion
