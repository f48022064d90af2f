// Frame-to-model alignment on the fused TSDF (the SDF tracking of Bylow et al. 2013 and
// Canelhas' SDF-tracker, here as a check of a given pose): a frame's points should lie on the
// fused zero level set, so the pose is refined by Gauss-Newton on the sampled distances; a
// frame that needs too large a correction, or still disagrees, is reported as inconsistent.
#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include <foothold/common/time.hpp>

#include "foothold/fusion/tsdf_fusion.hpp"

namespace foothold::fusion {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

}  // namespace

bool TsdfFusion::sample_with_gradient(const Eigen::Vector3f& q, uint16_t min_weight, float* tsdf,
                                      Eigen::Vector3f* gradient) const {
  const int32_t *tx, *ty, *tz;
  float frac[3];
  if (!trilinear_cell(q, &tx, &ty, &tz, frac)) return false;
  const Voxel* data = volume_.data();
  float c[8];
  for (int k = 0; k < 8; ++k) {
    const Voxel& v = data[tx[k & 1] + ty[(k >> 1) & 1] + tz[k >> 2]];
    if (v.weight < min_weight) return false;
    c[k] = v.tsdf();
  }
  const float fx = frac[0], fy = frac[1], fz = frac[2];
  // Along x first, then y, then z; the gradient from the same differences.
  const float x00 = c[0] + fx * (c[1] - c[0]), x10 = c[2] + fx * (c[3] - c[2]);
  const float x01 = c[4] + fx * (c[5] - c[4]), x11 = c[6] + fx * (c[7] - c[6]);
  const float y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  *tsdf = y0 + fz * (y1 - y0);
  const float dx00 = c[1] - c[0], dx10 = c[3] - c[2], dx01 = c[5] - c[4], dx11 = c[7] - c[6];
  const float dx0 = dx00 + fy * (dx10 - dx00), dx1 = dx01 + fy * (dx11 - dx01);
  (*gradient)[0] = dx0 + fz * (dx1 - dx0);
  const float dy0 = x10 - x00, dy1 = x11 - x01;
  (*gradient)[1] = dy0 + fz * (dy1 - dy0);
  (*gradient)[2] = y1 - y0;
  return true;
}

AlignResult TsdfFusion::align(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC_guess) {
  CV_Assert(depth_m.type() == CV_32FC1 && depth_m.cols == camera_.width && depth_m.rows == camera_.height);
  const Stopwatch stopwatch;
  AlignResult result;
  result.X_WC = X_WC_guess;
  if (!placed_) return result;

  // Sample points in the camera frame, with their truncation bands.
  const int stride = std::max(1, options_.align_stride_px);
  align_points_C_.clear();
  align_band_.clear();
  for (int v = stride / 2; v < camera_.height; v += stride) {
    const float* row = depth_m.ptr<float>(v);
    const float ry = static_cast<float>((v - camera_.cy) / camera_.fy);
    for (int u = stride / 2; u < camera_.width; u += stride) {
      const float d = row[u];
      if (d <= 0.0f) continue;
      align_points_C_.emplace_back(static_cast<float>((u - camera_.cx) / camera_.fx) * d, ry * d, d);
      align_band_.push_back(static_cast<float>(truncation_at_m(options_, camera_, d)));
    }
  }
  const int n = static_cast<int>(align_points_C_.size());

  const float s = static_cast<float>(volume_.voxel_size_m());
  const float inv_s = 1.0f / s;
  const float truncation_max = static_cast<float>(options_.truncation_max_m);
  const float gradient_scale = truncation_max * inv_s;  // tsdf per voxel -> metres per metre
  const uint16_t min_weight = static_cast<uint16_t>(std::max(1.0f, std::ceil(options_.min_weight)));
  const float outlier_bands = static_cast<float>(options_.align_outlier_bands);
  const float inlier_m = 2.0f * s;  // the residual rms counts samples within two voxels
  const float inv_sigmas = static_cast<float>(1.0 / (options_.truncation_sigmas > 0.0 ? options_.truncation_sigmas : 1.0));
  const Eigen::Vector3f origin_q = (volume_.origin_block() * TsdfVolume::kBlockSide).cast<float>();

  Eigen::Matrix3d R = X_WC_guess.linear();
  Eigen::Vector3d t = X_WC_guess.translation();
  Vector6d total = Vector6d::Zero();  // correction so far: rotation vector, translation (small)
  constexpr int kPointsPerTask = 512;
  const int tasks = (n + kPointsPerTask - 1) / kPointsPerTask;

  const auto pass = [&](bool build) {
    for (auto& a : align_sums_) a.clear();
    const Eigen::Matrix3f Rf = R.cast<float>();
    const Eigen::Vector3f tf = t.cast<float>();
    pool_.parallel_for(tasks, [&](int task, int thread) {
      AlignSums& acc = align_sums_[static_cast<std::size_t>(thread)];
      const int end = std::min(n, (task + 1) * kPointsPerTask);
      for (int i = task * kPointsPerTask; i < end; ++i) {
        const Eigen::Vector3f offset_W = Rf * align_points_C_[static_cast<std::size_t>(i)];  // p_W - camera
        const Eigen::Vector3f q = (offset_W + tf) * inv_s - origin_q;
        float f;
        Eigen::Vector3f g;
        if (!sample_with_gradient(q, min_weight, &f, &g)) continue;
        ++acc.points;
        const float r = f * truncation_max;
        const float band = align_band_[static_cast<std::size_t>(i)];
        if (r > outlier_bands * band) {
          ++acc.free_space;  // the frame sees a surface where the volume saw empty space
          continue;
        }
        if (r < -outlier_bands * band) continue;  // inside or behind: no gradient to follow
        // Each sample counts with the inverse variance of its depth (sigma = band / sigmas),
        // Huber beyond two sigmas: far samples are several times noisier than near ones.
        const float sigma = band * inv_sigmas;
        const float e = std::abs(r) / sigma;
        const float w = (e <= 2.0f ? 1.0f : 2.0f / e) / (sigma * sigma);
        if (std::abs(r) <= inlier_m) {
          acc.inlier_sq += static_cast<double>(r) * r;
          ++acc.inliers;
        }
        if (!build) continue;
        const Eigen::Vector3f grad = g * gradient_scale;
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = offset_W.cross(grad).cast<double>();
        J.tail<3>() = grad.cast<double>();
        acc.H.selfadjointView<Eigen::Upper>().rankUpdate(J, static_cast<double>(w));
        acc.b += (static_cast<double>(w) * r) * J;
        acc.weight_sum += w;
      }
    });
    AlignSums sum;
    sum.clear();
    for (const auto& a : align_sums_) {
      sum.H += a.H;
      sum.b += a.b;
      sum.points += a.points;
      sum.free_space += a.free_space;
      sum.inlier_sq += a.inlier_sq;
      sum.inliers += a.inliers;
      sum.weight_sum += a.weight_sum;
    }
    const Matrix6d full = sum.H.selfadjointView<Eigen::Upper>();
    sum.H = full;
    return sum;
  };

  AlignSums last;
  for (int iteration = 0; iteration < options_.align_iterations; ++iteration) {
    last = pass(true);
    if (last.points < options_.align_min_points) break;
    // A weak prior toward the given pose keeps what the view does not constrain (sliding
    // along a plane) where the guess put it.
    const double prior = 1e-3 * last.H.diagonal().tail<3>().mean();
    Matrix6d H = last.H;
    Vector6d b = last.b;
    H.diagonal().array() += prior;
    b += prior * total;
    const Vector6d step = -H.ldlt().solve(b);
    if (!step.allFinite()) break;
    const Eigen::Vector3d omega = step.head<3>();
    const double angle = omega.norm();
    const Eigen::Matrix3d dR =
        angle > 1e-12 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    R = dR * R;
    t += step.tail<3>();  // the pivot is the camera centre
    total += step;
    ++result.iterations;
    if (step.tail<3>().norm() < 1e-4 && angle < 1e-4) break;
  }
  // The normal equations at the refined pose: the correction's effect on the samples.
  last = pass(true);
  result.points = last.points;
  result.judged = last.points >= options_.align_min_points;
  if (result.judged) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    X.translation() = t;
    result.X_WC = X;
    result.correction_m = (t - X_WC_guess.translation()).norm();
    result.correction_deg = Eigen::AngleAxisd(X.linear() * X_WC_guess.linear().transpose()).angle() * 180.0 / M_PI;
    result.free_space_fraction = static_cast<double>(last.free_space) / last.points;
    if (last.weight_sum > 0.0) {
      result.shift_m = std::sqrt(std::max(0.0, total.dot(last.H * total)) / last.weight_sum);
    }
    result.rms_m = last.inliers > 0 ? std::sqrt(last.inlier_sq / last.inliers) : 0.0;
    result.consistent = result.shift_m <= options_.align_max_shift_m &&
                        result.free_space_fraction <= options_.align_max_free_space_fraction;
  }
  result.ms = stopwatch.elapsed_ms();
  return result;
}

}  // namespace foothold::fusion
