#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"

#include <cmath>
#include <limits>

#include "foothold/terrain_segmentation/parallel.hpp"
#include "foothold/terrain_segmentation/random.hpp"

// GCC and Clang on x86-64 build the hot loop for AVX2 as well; elsewhere it is built once.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FOOTHOLD_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define FOOTHOLD_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define FOOTHOLD_VECTOR_CLONES
#define FOOTHOLD_ALWAYS_INLINE inline
#endif

namespace foothold::terrain_segmentation {
namespace {

// Sampled triangles must span at least this fraction of the squared radius (|a x b|).
constexpr float kMinTriangleFraction = 0.05f;

// Least-squares plane (unit normal, and offset: normal . centroid) of the neighbour offsets
// (x, y, z)[0..n) within `band` of the plane select . q = select_offset (all of them when
// select is zero), plus the query point itself (the origin). Weights are 0/1 masks so the
// loop vectorizes. False when degenerate. The smallest eigenvector of the 3x3 covariance C comes from its adjugate,
// adj(C) = sum over eigenpairs of (product of the two other eigenvalues) v v^T, which is
// dominated by the smallest one's v for planar sets; two power steps with adj(C) sharpen it.
// That is a fraction of the cost of Eigen's closed-form solver (cubic roots through atan2/cos),
// which took 9 % of the whole segmentation.
FOOTHOLD_ALWAYS_INLINE bool least_squares_normal(const float* xs, const float* ys, const float* zs, int n,
                          const Eigen::Vector3f& select, float select_offset, float band,
                          Eigen::Vector3f* normal, float* offset, float* rms_m) {
  const float sx = select.x(), sy = select.y(), sz = select.z();
  const float band_sq = select.squaredNorm() > 0 ? band * band : std::numeric_limits<float>::infinity();
  float w = 1, x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (int j = 0; j < n; ++j) {
    const float d = sx * xs[j] + sy * ys[j] + sz * zs[j] - select_offset;
    const float m = d * d < band_sq ? 1.0f : 0.0f;
    const float mx = m * xs[j], my = m * ys[j], mz = m * zs[j];
    w += m;
    x += mx;
    y += my;
    z += mz;
    xx += mx * xs[j];
    xy += mx * ys[j];
    xz += mx * zs[j];
    yy += my * ys[j];
    yz += my * zs[j];
    zz += mz * zs[j];
  }
  if (w < 3) return false;
  // In float: the sums already are, and the double version of this epilogue (divisions,
  // square roots, conversions) took more time than the loop above.
  const float inv_w = 1.0f / w;
  const float mx = x * inv_w, my = y * inv_w, mz = z * inv_w;
  const float c00 = xx * inv_w - mx * mx, c01 = xy * inv_w - mx * my, c02 = xz * inv_w - mx * mz;
  const float c11 = yy * inv_w - my * my, c12 = yz * inv_w - my * mz, c22 = zz * inv_w - mz * mz;
  Eigen::Matrix3f adj;
  adj(0, 0) = c11 * c22 - c12 * c12;
  adj(1, 1) = c00 * c22 - c02 * c02;
  adj(2, 2) = c00 * c11 - c01 * c01;
  adj(0, 1) = adj(1, 0) = c02 * c12 - c01 * c22;
  adj(0, 2) = adj(2, 0) = c01 * c12 - c02 * c11;
  adj(1, 2) = adj(2, 1) = c01 * c02 - c00 * c12;
  int column = 0;
  float column_sq = adj.col(0).squaredNorm();
  for (int c = 1; c < 3; ++c) {
    const float sq = adj.col(c).squaredNorm();
    if (sq > column_sq) {
      column_sq = sq;
      column = c;
    }
  }
  const float trace = c00 + c11 + c22;
  // Collinear or coincident points: two eigenvalues ~0 make the adjugate vanish.
  if (!(trace > 1e-12f) || !(column_sq > 1e-12f * trace * trace * trace * trace)) return false;
  // Two power steps. The adjugate's entries are products of variances (1e-8 m^4 at 1 cm):
  // rescaling after each step keeps the float far from underflow.
  Eigen::Vector3f v = adj.col(column) * (1.0f / std::sqrt(column_sq));
  v = adj * v;
  v = adj * (v * (1.0f / v.norm()));
  v *= 1.0f / v.norm();
  if (v.z() < 0) v = -v;
  *normal = v;
  *offset = v.x() * mx + v.y() * my + v.z() * mz;
  const float spread = v.x() * (c00 * v.x() + c01 * v.y() + c02 * v.z()) +
                       v.y() * (c01 * v.x() + c11 * v.y() + c12 * v.z()) +
                       v.z() * (c02 * v.x() + c12 * v.y() + c22 * v.z());
  *rms_m = std::sqrt(std::max(0.0f, spread));
  return true;
}

struct NormalTask {
  const Eigen::Vector3f* points;
  const Neighborhoods* neighbors;
  SegmentationOptions::Normals options;
  float threshold, threshold_sq, radius_sq;
  int min_neighbors;
  Eigen::Vector3f* normals;
  float* residual_m;
};

// Points [begin, end); xs, ys, zs: room for neighbors->stride offsets. Compiled twice, for
// AVX2 + FMA and for the baseline x86-64 (picked at load time): the scoring and least-squares
// loops run over 24 neighbours, three 8-wide steps instead of six 4-wide ones.
FOOTHOLD_VECTOR_CLONES
void estimate_range(const NormalTask& task, std::size_t begin, std::size_t end, float* xs, float* ys, float* zs) {
  const float threshold = task.threshold, threshold_sq = task.threshold_sq, radius_sq = task.radius_sq;
  const int min_neighbors = task.min_neighbors;
  for (std::size_t i = begin; i < end; ++i) {
    const int count = task.neighbors->size_of(i);
    if (count < min_neighbors) continue;
    const uint32_t* ids = task.neighbors->of(i);
    const Eigen::Vector3f p = task.points[i];
    for (int j = 0; j < count; ++j) {
      const Eigen::Vector3f q = task.points[ids[j]] - p;
      xs[j] = q.x();
      ys[j] = q.y();
      zs[j] = q.z();
    }

    Eigen::Vector3f normal;
    float rms = 0;
    if (task.options.robust) {
      // MSAC score of the plane through the point with unit normal n: residuals truncated
      // at the band, not a plain inlier count. Beside an edge a plane slanted through both
      // faces can catch as many points within the band as the true face, but the true
      // face's points sit tightly on it.
      auto score = [&](const Eigen::Vector3f& n, int* support) {
        const float nx = n.x(), ny = n.y(), nz = n.z();
        float cost = 0;
        int inside = 0;
        for (int j = 0; j < count; ++j) {
          const float d = nx * xs[j] + ny * ys[j] + nz * zs[j];
          const float d_sq = d * d;
          cost += std::min(d_sq, threshold_sq);
          inside += d_sq < threshold_sq;
        }
        *support = inside;
        return cost;
      };
      const int early_exit = static_cast<int>(task.options.early_exit_fraction * count);
      Eigen::Vector3f best = Eigen::Vector3f::Zero();
      float best_cost = std::numeric_limits<float>::infinity();
      int best_support = 0;
      uint32_t state = static_cast<uint32_t>(i) * 2654435761u + 0x9E3779B9u;
      if (state == 0) state = 1;
      // Triangles thinner than this (in |a x b|, m^2) give planes that noise tilts at will.
      const float min_cross = kMinTriangleFraction * radius_sq;
      for (int it = 0; it < task.options.ransac_iterations && best_support < early_exit; ++it) {
        // The plane passes through the point itself: it must lie on the face it reports.
        const uint32_t a = next_random(&state) % static_cast<uint32_t>(count);
        const uint32_t b = next_random(&state) % static_cast<uint32_t>(count);
        Eigen::Vector3f candidate =
            Eigen::Vector3f(xs[a], ys[a], zs[a]).cross(Eigen::Vector3f(xs[b], ys[b], zs[b]));
        const float length = candidate.norm();
        if (!(length > min_cross)) continue;
        candidate /= length;
        int support = 0;
        const float cost = score(candidate, &support);
        if (cost < best_cost) {
          best_cost = cost;
          best_support = support;
          best = candidate;
        }
      }
      if (best_support < 2) continue;
      // Least squares on the consensus, then again on the points within half the band of
      // that fit: the band of a top face also catches the top rows of the face below an
      // edge, which tilt the first fit by a few degrees.
      float offset = 0;
      if (!least_squares_normal(xs, ys, zs, count, best, 0, threshold, &normal, &offset,
                                &rms)) {
        continue;
      }
      Eigen::Vector3f refined;
      float refined_offset = 0, refined_rms = 0;
      if (least_squares_normal(xs, ys, zs, count, normal, offset, 0.5f * threshold,
                               &refined, &refined_offset, &refined_rms)) {
        normal = refined;
        rms = refined_rms;
      }
    } else {
      float offset = 0;
      if (!least_squares_normal(xs, ys, zs, count, Eigen::Vector3f::Zero(), 0, 0, &normal,
                                &offset, &rms)) {
        continue;
      }
    }
    task.normals[i] = normal;
    task.residual_m[i] = rms;
  }
}

}  // namespace

void RobustNormalEstimator::estimate(const std::vector<Eigen::Vector3f>& points,
                                     const Neighborhoods& neighbors,
                                     std::vector<Eigen::Vector3f>* normals,
                                     std::vector<float>* residual_m) const {
  const std::size_t n = points.size();
  normals->assign(n, Eigen::Vector3f::Zero());
  residual_m->assign(n, std::numeric_limits<float>::infinity());
  NormalTask task;
  task.points = points.data();
  task.neighbors = &neighbors;
  task.options = options_;
  task.threshold = static_cast<float>(options_.inlier_m);
  task.threshold_sq = task.threshold * task.threshold;
  task.radius_sq = static_cast<float>(radius_m_ * radius_m_);
  task.min_neighbors = std::max(2, options_.min_neighbors);
  task.normals = normals->data();
  task.residual_m = residual_m->data();
  parallel_for(n, threads_, 1024, [&](std::size_t begin, std::size_t end, int) {
    // Neighbour offsets as separate x, y, z arrays so the scoring loop vectorizes.
    const std::size_t stride = static_cast<std::size_t>(neighbors.stride);
    std::vector<float> xs(stride), ys(stride), zs(stride);
    estimate_range(task, begin, end, xs.data(), ys.data(), zs.data());
  });
}

std::vector<uint8_t> filter_by_normal(const std::vector<Eigen::Vector3f>& normals,
                                      const SegmentationOptions::Filter& options) {
  const float min_cos = static_cast<float>(std::cos(options.max_angle_deg * 3.14159265358979323846 / 180.0));
  std::vector<uint8_t> keep(normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const bool has_normal = normals[i].squaredNorm() > 0.5f;
    keep[i] = has_normal && (!options.enabled || normals[i].z() >= min_cos);
  }
  return keep;
}

}  // namespace foothold::terrain_segmentation
