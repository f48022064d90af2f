#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "foothold/terrain_segmentation/parallel.hpp"
#include "foothold/terrain_segmentation/random.hpp"

// GCC and Clang on x86-64 build the hot loop for AVX2 as well; elsewhere it is built once.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FOOTHOLD_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define FOOTHOLD_ALWAYS_INLINE inline __attribute__((always_inline))
#define FOOTHOLD_NOINLINE __attribute__((noinline))
#else
#define FOOTHOLD_VECTOR_CLONES
#define FOOTHOLD_ALWAYS_INLINE inline
#define FOOTHOLD_NOINLINE
#endif

namespace foothold::terrain_segmentation {
namespace {

// Sampled triangles must span at least this fraction of the squared radius (|a x b|).
constexpr float kMinTriangleFraction = 0.05f;

// The neighbour loops run over whole 8-wide vectors: the offsets are padded with zeros to a
// multiple of kWidth. A remainder handled one neighbour at a time was as costly as the vector
// part (18 neighbours on average: two vectors and two single steps per pass).
constexpr int kWidth = 8;
inline int padded(int n) { return (n + kWidth - 1) / kWidth * kWidth; }

// Points go in blocks of kBlock: first each point's RANSAC, then the first least squares of
// every point, then the second. A least-squares fit ends in a long chain of dependent steps
// (divisions, square roots, the power steps); each round's sums are taken point by point and
// the fits from them run across the block (fit_planes).
constexpr std::size_t kBlock = 32;

// The least-squares sums of a block's points (see accumulate_moments), one array per sum,
// so that the fit that follows runs across the block's points in vector lanes.
struct BlockMoments {
  float w[kBlock], x[kBlock], y[kBlock], z[kBlock];
  float xx[kBlock], xy[kBlock], xz[kBlock], yy[kBlock], yz[kBlock], zz[kBlock];
};

// A block's least-squares planes: unit normal (nx, ny, nz) toward +z, offset = normal .
// centroid, RMS distance to the plane; ok[k] = 0 where degenerate.
struct BlockPlanes {
  float nx[kBlock], ny[kBlock], nz[kBlock], offset[kBlock], rms[kBlock];
  float ok[kBlock];  // 1 or 0: a float, as the other lanes (a byte kept the loop from vectorizing)
};

// Sums for the least-squares plane of the neighbour offsets (x, y, z)[0..n) within `band` of
// the plane select . q = select_offset (all of them when select is zero), plus the query
// point itself (the origin), into slot k of *moments; the arrays are zero-padded to padded(n).
// Weights are 0/1 masks so the loop vectorizes.
FOOTHOLD_ALWAYS_INLINE void accumulate_moments(const float* xs, const float* ys, const float* zs, int n,
                                               const Eigen::Vector3f& select, float select_offset, float band,
                                               BlockMoments* moments, std::size_t k) {
  const float sx = select.x(), sy = select.y(), sz = select.z();
  const float band_sq = select.squaredNorm() > 0 ? band * band : std::numeric_limits<float>::infinity();
  float w = 1, x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  const int width = padded(n);
  for (int j = 0; j < width; ++j) {
    const float d = sx * xs[j] + sy * ys[j] + sz * zs[j] - select_offset;
    const float m = (j < n) & (d * d < band_sq) ? 1.0f : 0.0f;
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
  moments->w[k] = w;
  moments->x[k] = x;
  moments->y[k] = y;
  moments->z[k] = z;
  moments->xx[k] = xx;
  moments->xy[k] = xy;
  moments->xz[k] = xz;
  moments->yy[k] = yy;
  moments->yz[k] = yz;
  moments->zz[k] = zz;
}

// The planes of the block's sums. The smallest eigenvector of the 3x3 covariance C
// comes from its adjugate, adj(C) = sum over eigenpairs of (product of the two other
// eigenvalues) v v^T, which is dominated by the smallest one's v for planar sets; two power
// steps with adj(C) sharpen it. That is a fraction of the cost of Eigen's closed-form solver
// (cubic roots through atan2/cos), which took 9 % of the whole segmentation. One point at a
// time, the fit's chain of dependent divisions and square roots was a quarter of the normals'
// time even with the next point's fit overlapping it; written across the block's points,
// without a branch, it runs in vector lanes, eight points a step (normals -25 %). Built for
// AVX2 and baseline x86-64 as estimate_points is (inlined there, the loop did not vectorize).
FOOTHOLD_VECTOR_CLONES FOOTHOLD_NOINLINE void fit_planes(const BlockMoments& m, BlockPlanes* out) {
  for (std::size_t k = 0; k < kBlock; ++k) {
    // In float: the sums already are, and a double epilogue (divisions, square roots,
    // conversions) took more time than the sums.
    const float w = m.w[k];
    const float inv_w = 1.0f / w;
    const float mx = m.x[k] * inv_w, my = m.y[k] * inv_w, mz = m.z[k] * inv_w;
    const float c00 = m.xx[k] * inv_w - mx * mx, c01 = m.xy[k] * inv_w - mx * my, c02 = m.xz[k] * inv_w - mx * mz;
    const float c11 = m.yy[k] * inv_w - my * my, c12 = m.yz[k] * inv_w - my * mz, c22 = m.zz[k] * inv_w - mz * mz;
    const float a00 = c11 * c22 - c12 * c12, a11 = c00 * c22 - c02 * c02, a22 = c00 * c11 - c01 * c01;
    const float a01 = c02 * c12 - c01 * c22, a02 = c01 * c12 - c02 * c11, a12 = c01 * c02 - c00 * c12;
    // The adjugate's largest column.
    const float sq0 = a00 * a00 + a01 * a01 + a02 * a02;
    const float sq1 = a01 * a01 + a11 * a11 + a12 * a12;
    const float sq2 = a02 * a02 + a12 * a12 + a22 * a22;
    const bool take1 = sq1 > sq0;
    float vx = take1 ? a01 : a00, vy = take1 ? a11 : a01, vz = take1 ? a12 : a02;
    float column_sq = take1 ? sq1 : sq0;
    const bool take2 = sq2 > column_sq;
    vx = take2 ? a02 : vx;
    vy = take2 ? a12 : vy;
    vz = take2 ? a22 : vz;
    column_sq = take2 ? sq2 : column_sq;
    const float trace = c00 + c11 + c22;
    // Collinear or coincident points: two eigenvalues ~0 make the adjugate vanish.
    const float trace_sq = trace * trace;
    out->ok[k] = (w >= 3) & (trace > 1e-12f) & (column_sq > 1e-12f * trace_sq * trace_sq) ? 1.0f : 0.0f;
    // Two power steps. The adjugate's entries are products of variances (1e-8 m^4 at 1 cm):
    // rescaling before each step keeps the float far from underflow.
    const float scale = 1.0f / std::sqrt(column_sq);
    vx *= scale;
    vy *= scale;
    vz *= scale;
    const auto power_step = [&] {
      const float ux = a00 * vx + a01 * vy + a02 * vz;
      const float uy = a01 * vx + a11 * vy + a12 * vz;
      const float uz = a02 * vx + a12 * vy + a22 * vz;
      const float inv_length = 1.0f / std::sqrt(ux * ux + uy * uy + uz * uz);
      vx = ux * inv_length;
      vy = uy * inv_length;
      vz = uz * inv_length;
    };
    power_step();
    power_step();
    const float sign = vz < 0 ? -1.0f : 1.0f;
    vx *= sign;
    vy *= sign;
    vz *= sign;
    out->nx[k] = vx;
    out->ny[k] = vy;
    out->nz[k] = vz;
    out->offset[k] = vx * mx + vy * my + vz * mz;
    const float spread = vx * (c00 * vx + c01 * vy + c02 * vz) + vy * (c01 * vx + c11 * vy + c12 * vz) +
                         vz * (c02 * vx + c12 * vy + c22 * vz);
    out->rms[k] = std::sqrt(std::max(0.0f, spread));
  }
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

// Points [begin, end); xs, ys, zs: room for kBlock * padded(neighbors->stride) offsets. Compiled
// twice, for AVX2 + FMA and for the baseline x86-64 (picked at load time): the scoring and
// least-squares loops run over 24 neighbours, three 8-wide steps instead of six 4-wide ones.
FOOTHOLD_VECTOR_CLONES
void estimate_points(const NormalTask& task, std::size_t begin, std::size_t end, float* xs_block, float* ys_block,
                    float* zs_block) {
  const float threshold = task.threshold, threshold_sq = task.threshold_sq, radius_sq = task.radius_sq;
  const int min_neighbors = task.min_neighbors;
  const std::size_t stride = static_cast<std::size_t>(padded(task.neighbors->stride));
  // Per point of the block: the plane of the current step (the RANSAC's, then the first
  // fit's), its offset (normal . centroid), and whether the point still has one.
  std::array<Eigen::Vector3f, kBlock> plane;
  std::array<float, kBlock> plane_offset;
  std::array<uint8_t, kBlock> has_plane;
  // Slots past a short last block keep earlier values: fitted (whole vectors), never used.
  BlockMoments moments{};
  BlockPlanes fits;
  for (std::size_t block = begin; block < end; block += kBlock) {
    const std::size_t block_size = std::min(end - block, kBlock);
    for (std::size_t k = 0; k < block_size; ++k) {
      const std::size_t i = block + k;
      has_plane[k] = 0;
      const int count = task.neighbors->size_of(i);
      if (count < min_neighbors) continue;
      float* const xs = xs_block + k * stride;
      float* const ys = ys_block + k * stride;
      float* const zs = zs_block + k * stride;
      const uint32_t* ids = task.neighbors->of(i);
      const Eigen::Vector3f p = task.points[i];
      for (int j = 0; j < count; ++j) {
        const Eigen::Vector3f q = task.points[ids[j]] - p;
        xs[j] = q.x();
        ys[j] = q.y();
        zs[j] = q.z();
      }
      for (int j = count; j < padded(count); ++j) xs[j] = ys[j] = zs[j] = 0;
      if (!task.options.robust) {
        plane[k] = Eigen::Vector3f::Zero();  // least squares on every neighbour
        plane_offset[k] = 0;
        has_plane[k] = 1;
        continue;
      }
      // MSAC scores of two planes through the point with unit normals n0 and n1: residuals
      // truncated at the band, not a plain inlier count. Beside an edge a plane slanted
      // through both faces can catch as many points within the band as the true face, but
      // the true face's points sit tightly on it. Two draws per pass over the neighbours:
      // the loads and the loop are shared, and the two sums are independent work.
      struct Score {
        float cost;
        int support;
      };
      auto score_two = [&](const Eigen::Vector3f& n0, const Eigen::Vector3f& n1, Score* s0, Score* s1) {
        const float ax = n0.x(), ay = n0.y(), az = n0.z(), bx = n1.x(), by = n1.y(), bz = n1.z();
        float cost0 = 0, cost1 = 0;
        // A zero offset of the padding costs nothing and counts as inside: taken off below.
        const int width = padded(count);
        int inside0 = count - width, inside1 = count - width;
        for (int j = 0; j < width; ++j) {
          const float d0 = ax * xs[j] + ay * ys[j] + az * zs[j];
          const float d1 = bx * xs[j] + by * ys[j] + bz * zs[j];
          const float d0_sq = d0 * d0, d1_sq = d1 * d1;
          cost0 += std::min(d0_sq, threshold_sq);
          cost1 += std::min(d1_sq, threshold_sq);
          inside0 += d0_sq < threshold_sq;
          inside1 += d1_sq < threshold_sq;
        }
        *s0 = {cost0, inside0};
        *s1 = {cost1, inside1};
      };
      const int early_exit = static_cast<int>(task.options.early_exit_fraction * count);
      Eigen::Vector3f best = Eigen::Vector3f::Zero();
      float best_cost = std::numeric_limits<float>::infinity();
      int best_support = 0;
      uint32_t state = static_cast<uint32_t>(i) * 2654435761u + 0x9E3779B9u;
      if (state == 0) state = 1;
      // Triangles thinner than this (in |a x b|, m^2) give planes that noise tilts at will.
      const float min_cross = kMinTriangleFraction * radius_sq;
      // The plane passes through the point itself: it must lie on the face it reports.
      // false: a degenerate draw, which counts as a try and is not scored.
      auto draw = [&](Eigen::Vector3f* n) {
        const uint32_t a = next_random(&state) % static_cast<uint32_t>(count);
        const uint32_t b = next_random(&state) % static_cast<uint32_t>(count);
        *n = Eigen::Vector3f(xs[a], ys[a], zs[a]).cross(Eigen::Vector3f(xs[b], ys[b], zs[b]));
        const float length = n->norm();
        if (!(length > min_cross)) return false;
        *n /= length;
        return true;
      };
      auto take = [&](bool usable, const Eigen::Vector3f& n, const Score& score) {
        if (usable && score.cost < best_cost) {
          best_cost = score.cost;
          best_support = score.support;
          best = n;
        }
      };
      // The tries of one draw after another, as if one at a time: the second of a pair is
      // dropped where the first ends the search (the early exit) or there is no try left.
      const int tries = task.options.ransac_iterations;
      for (int it = 0; it < tries && best_support < early_exit;) {
        Eigen::Vector3f n0 = Eigen::Vector3f::UnitZ(), n1 = Eigen::Vector3f::UnitZ();
        const bool usable0 = draw(&n0);
        const bool paired = it + 1 < tries;
        const bool usable1 = paired && draw(&n1);
        Score s0{0, 0}, s1{0, 0};
        if (usable0 || usable1) score_two(n0, n1, &s0, &s1);
        take(usable0, n0, s0);
        ++it;
        if (paired && best_support < early_exit) {
          take(usable1, n1, s1);
          ++it;
        }
      }
      plane[k] = best;
      plane_offset[k] = 0;
      has_plane[k] = best_support >= 2;
    }

    // Least squares on the consensus (on every neighbour without RANSAC), then, with RANSAC,
    // again on the points within half the band of that fit: the band of a top face also
    // catches the top rows of the face below an edge, which tilt the first fit by a few
    // degrees.
    for (int round = 0; round < (task.options.robust ? 2 : 1); ++round) {
      const float band = round == 0 ? threshold : 0.5f * threshold;
      for (std::size_t k = 0; k < block_size; ++k) {
        if (!has_plane[k]) {
          moments.w[k] = 0;  // not fitted
          continue;
        }
        accumulate_moments(xs_block + k * stride, ys_block + k * stride, zs_block + k * stride,
                           task.neighbors->size_of(block + k), plane[k], plane_offset[k], band, &moments, k);
      }
      fit_planes(moments, &fits);
      for (std::size_t k = 0; k < block_size; ++k) {
        if (!has_plane[k]) continue;
        if (fits.ok[k] == 0) {
          has_plane[k] = round > 0;  // a failed refit keeps the first fit
          continue;
        }
        const std::size_t i = block + k;
        plane[k] = Eigen::Vector3f(fits.nx[k], fits.ny[k], fits.nz[k]);
        plane_offset[k] = fits.offset[k];
        task.normals[i] = plane[k];
        task.residual_m[i] = fits.rms[k];
      }
    }
  }
}

}  // namespace

void RobustNormalEstimator::start(std::size_t n, std::vector<Eigen::Vector3f>* normals,
                                  std::vector<float>* residual_m) {
  normals->assign(n, Eigen::Vector3f::Zero());
  residual_m->assign(n, std::numeric_limits<float>::infinity());
}

void RobustNormalEstimator::estimate_range(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                                           std::size_t begin, std::size_t end, std::vector<Eigen::Vector3f>* normals,
                                           std::vector<float>* residual_m, std::vector<float>* scratch) const {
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
  // Neighbour offsets as separate x, y, z arrays so the scoring loop vectorizes.
  const std::size_t room = kBlock * static_cast<std::size_t>(padded(neighbors.stride));
  if (scratch->size() < 3 * room) scratch->resize(3 * room);
  estimate_points(task, begin, end, scratch->data(), scratch->data() + room, scratch->data() + 2 * room);
}

void RobustNormalEstimator::estimate(const std::vector<Eigen::Vector3f>& points,
                                     const Neighborhoods& neighbors,
                                     std::vector<Eigen::Vector3f>* normals,
                                     std::vector<float>* residual_m) const {
  start(points.size(), normals, residual_m);
  std::vector<std::vector<float>> scratch(static_cast<std::size_t>(std::max(1, threads_)));
  parallel_for(points.size(), threads_, 1024, [&](std::size_t begin, std::size_t end, int thread) {
    estimate_range(points, neighbors, begin, end, normals, residual_m, &scratch[static_cast<std::size_t>(thread)]);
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
