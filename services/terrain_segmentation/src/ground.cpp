#include "foothold/terrain_segmentation/ground.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "foothold/terrain_segmentation/parallel.hpp"
#include "foothold/terrain_segmentation/random.hpp"

namespace foothold::terrain_segmentation {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The rank-th smallest height (z) of the points: nth_element's value, by a radix selection on
// the heights' bits mapped to unsigned integers of the same order (three digits, each pass
// over the points left in the chosen bucket, without a data-dependent branch). nth_element
// partitions with a branch that is a coin flip: 0.4 ms on terrain_med's 69k points, serial.
float height_of_rank(const std::vector<Eigen::Vector3f>& points, std::size_t rank) {
  std::vector<uint32_t> keys(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    uint32_t bits;
    const float z = points[i].z();
    std::memcpy(&bits, &z, sizeof bits);
    keys[i] = (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
  }
  constexpr int kDigitBits[3] = {11, 11, 10};
  std::vector<uint32_t> count(std::size_t{1} << kDigitBits[0]);
  std::size_t left = keys.size();
  int shift = 32;
  for (const int digit_bits : kDigitBits) {
    shift -= digit_bits;
    const uint32_t mask = (1u << digit_bits) - 1;
    std::fill(count.begin(), count.end(), 0u);
    for (std::size_t k = 0; k < left; ++k) ++count[(keys[k] >> shift) & mask];
    uint32_t bucket = 0;
    while (rank >= count[bucket]) rank -= count[bucket++];
    std::size_t kept = 0;
    for (std::size_t k = 0; k < left; ++k) {
      keys[kept] = keys[k];
      kept += ((keys[k] >> shift) & mask) == bucket;
    }
    left = kept;
  }
  const uint32_t bits = (keys[0] & 0x80000000u) ? (keys[0] & 0x7FFFFFFFu) : ~keys[0];
  float z;
  std::memcpy(&z, &bits, sizeof z);
  return z;
}

}  // namespace

std::optional<Plane> fit_dominant_plane(const std::vector<Eigen::Vector3f>& points,
                                        const std::vector<uint32_t>& candidates,
                                        const Eigen::Vector3f& axis, int iterations,
                                        double inlier_m, double max_tilt_deg, int sample_points,
                                        int threads) {
  if (candidates.size() < 3 || iterations <= 0) return std::nullopt;
  // The sample as separate x, y, z arrays, so that counting inliers vectorizes.
  const std::size_t stride =
      std::max<std::size_t>(1, candidates.size() / static_cast<std::size_t>(std::max(3, sample_points)));
  const std::size_t m = (candidates.size() + stride - 1) / stride;
  std::vector<float> xs(m), ys(m), zs(m);
  for (std::size_t s = 0; s < m; ++s) {
    const Eigen::Vector3f& p = points[candidates[s * stride]];
    xs[s] = p.x();
    ys[s] = p.y();
    zs[s] = p.z();
  }

  // All hypotheses are drawn first, in one sequence, then scored in parallel: the result does
  // not depend on the thread count.
  const float min_cos_tilt = static_cast<float>(std::cos(max_tilt_deg * kPi / 180.0));
  const float threshold = static_cast<float>(inlier_m);
  const Eigen::Vector3f unit_axis = axis.normalized();
  uint32_t state = 0x2545F491u;
  std::vector<Plane> hypotheses(static_cast<std::size_t>(iterations));
  std::vector<int> inliers(hypotheses.size(), 0);
  auto sample_point = [&](uint32_t s) { return Eigen::Vector3f(xs[s], ys[s], zs[s]); };
  for (Plane& h : hypotheses) {
    const Eigen::Vector3f a = sample_point(next_random(&state) % static_cast<uint32_t>(m));
    const Eigen::Vector3f b = sample_point(next_random(&state) % static_cast<uint32_t>(m));
    const Eigen::Vector3f c = sample_point(next_random(&state) % static_cast<uint32_t>(m));
    Eigen::Vector3f normal = (b - a).cross(c - a);
    const float length = normal.norm();
    h.normal = Eigen::Vector3f::Zero();  // marks a rejected draw
    if (!(length > 1e-9f)) continue;
    normal /= length;
    if (normal.dot(unit_axis) < 0) normal = -normal;
    if (normal.dot(unit_axis) < min_cos_tilt) continue;
    h.normal = normal;
    h.d = -normal.dot(a);
  }
  parallel_for(hypotheses.size(), threads, 16, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t h = begin; h < end; ++h) {
      const Plane& plane = hypotheses[h];
      if (plane.normal.squaredNorm() == 0) continue;
      const float nx = plane.normal.x(), ny = plane.normal.y(), nz = plane.normal.z(), d = plane.d;
      int count = 0;
      for (std::size_t s = 0; s < m; ++s) count += std::abs(nx * xs[s] + ny * ys[s] + nz * zs[s] + d) < threshold;
      inliers[h] = count;
    }
  });
  int best_inliers = 0;
  Plane best;
  for (std::size_t h = 0; h < hypotheses.size(); ++h) {
    if (inliers[h] > best_inliers) {
      best_inliers = inliers[h];
      best = hypotheses[h];
    }
  }
  if (best_inliers < 3) return std::nullopt;

  // Least squares on the consensus, repeated with the consensus of each fit: the best
  // hypothesis is three sampled points, and the consensus of one tilted by noise is itself
  // tilted (on terrain_med.pcd the first fit varied from 8.5 to 11.4 degrees with the order of
  // the points; four fits agree to within 0.3). The first rounds use the sample, the last
  // one every candidate.
  constexpr int kRefinements = 4;
  for (int round = 0; round < kRefinements; ++round) {
    const bool last = round + 1 == kRefinements;
    IncrementalPlaneEstimator estimator;
    if (last) {
      for (uint32_t i : candidates) {
        if (std::abs(best.distance(points[i])) < threshold) estimator.add(points[i]);
      }
    } else {
      for (std::size_t s = 0; s < m; ++s) {
        const Eigen::Vector3f p(xs[s], ys[s], zs[s]);
        if (std::abs(best.distance(p)) < threshold) estimator.add(p);
      }
    }
    Plane refined;
    if (!estimator.fit(unit_axis, &refined) || refined.normal.dot(unit_axis) < min_cos_tilt) break;
    best = refined;
  }
  return best;
}

std::optional<Eigen::Vector3f> estimate_up(const std::vector<Eigen::Vector3f>& points,
                                           const SegmentationOptions::Up& options, int threads) {
  std::vector<uint32_t> all(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) all[i] = static_cast<uint32_t>(i);
  const std::optional<Plane> plane =
      fit_dominant_plane(points, all, Eigen::Vector3f::UnitZ(), options.iterations,
                         options.inlier_m, options.max_tilt_deg, options.sample_points, threads);
  if (!plane) return std::nullopt;
  return plane->normal;
}

GroundModel find_ground(const std::vector<Eigen::Vector3f>& points_A,
                        const SegmentationOptions::Ground& options, int threads) {
  GroundModel model;
  model.is_ground.assign(points_A.size(), 0);
  if (options.mode == SegmentationOptions::Ground::Mode::kOff || points_A.empty()) return model;

  const std::size_t rank = std::min(
      points_A.size() - 1, static_cast<std::size_t>(options.percentile * static_cast<double>(points_A.size())));
  model.z5_m = height_of_rank(points_A, rank);

  std::vector<uint32_t> candidates;
  candidates.reserve(points_A.size());
  const bool band = options.mode == SegmentationOptions::Ground::Mode::kBand;
  for (std::size_t i = 0; i < points_A.size(); ++i) {
    if (!band || std::abs(points_A[i].z() - model.z5_m) <= options.band_m) {
      candidates.push_back(static_cast<uint32_t>(i));
    }
  }
  model.plane = fit_dominant_plane(points_A, candidates, Eigen::Vector3f::UnitZ(), options.iterations,
                                   options.inlier_m, options.max_tilt_deg, options.sample_points, threads);
  if (!model.plane) return model;
  const float threshold = static_cast<float>(options.inlier_m);
  const Plane ground = *model.plane;
  parallel_for(points_A.size(), threads, 16384, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) model.is_ground[i] = std::abs(ground.distance(points_A[i])) < threshold;
  });
  return model;
}

}  // namespace foothold::terrain_segmentation
