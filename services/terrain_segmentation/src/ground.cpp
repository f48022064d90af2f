#include "foothold/terrain_segmentation/ground.hpp"

#include <algorithm>
#include <cmath>

#include "foothold/terrain_segmentation/random.hpp"

namespace foothold::terrain_segmentation {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

std::optional<Plane> fit_dominant_plane(const std::vector<Eigen::Vector3f>& points,
                                        const std::vector<uint32_t>& candidates,
                                        const Eigen::Vector3f& axis, int iterations,
                                        double inlier_m, double max_tilt_deg, int sample_points) {
  if (candidates.size() < 3) return std::nullopt;
  std::vector<Eigen::Vector3f> sample;
  const std::size_t stride =
      std::max<std::size_t>(1, candidates.size() / static_cast<std::size_t>(std::max(3, sample_points)));
  sample.reserve(candidates.size() / stride + 1);
  for (std::size_t i = 0; i < candidates.size(); i += stride) sample.push_back(points[candidates[i]]);

  const float min_cos_tilt = static_cast<float>(std::cos(max_tilt_deg * kPi / 180.0));
  const float threshold = static_cast<float>(inlier_m);
  const Eigen::Vector3f unit_axis = axis.normalized();
  uint32_t state = 0x2545F491u;
  int best_inliers = 0;
  Plane best;
  const uint32_t m = static_cast<uint32_t>(sample.size());
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Vector3f& a = sample[next_random(&state) % m];
    const Eigen::Vector3f& b = sample[next_random(&state) % m];
    const Eigen::Vector3f& c = sample[next_random(&state) % m];
    Eigen::Vector3f normal = (b - a).cross(c - a);
    const float length = normal.norm();
    if (!(length > 1e-9f)) continue;
    normal /= length;
    if (normal.dot(unit_axis) < 0) normal = -normal;
    if (normal.dot(unit_axis) < min_cos_tilt) continue;
    const float d = -normal.dot(a);
    int inliers = 0;
    for (const Eigen::Vector3f& p : sample) inliers += std::abs(normal.dot(p) + d) < threshold;
    if (inliers > best_inliers) {
      best_inliers = inliers;
      best.normal = normal;
      best.d = d;
    }
  }
  if (best_inliers < 3) return std::nullopt;

  // Least squares on the consensus of all candidates, not just the sample.
  std::vector<uint32_t> consensus;
  consensus.reserve(candidates.size());
  for (uint32_t i : candidates) {
    if (std::abs(best.distance(points[i])) < threshold) consensus.push_back(i);
  }
  Plane refined;
  if (!fit_plane(points, &consensus, unit_axis, &refined)) return best;
  if (refined.normal.dot(unit_axis) < min_cos_tilt) return best;
  return refined;
}

std::optional<Eigen::Vector3f> estimate_up(const std::vector<Eigen::Vector3f>& points,
                                           const SegmentationOptions::Up& options) {
  std::vector<uint32_t> all(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) all[i] = static_cast<uint32_t>(i);
  const std::optional<Plane> plane =
      fit_dominant_plane(points, all, Eigen::Vector3f::UnitZ(), options.iterations,
                         options.inlier_m, options.max_tilt_deg, options.sample_points);
  if (!plane) return std::nullopt;
  return plane->normal;
}

GroundModel find_ground(const std::vector<Eigen::Vector3f>& points_A,
                        const SegmentationOptions::Ground& options) {
  GroundModel model;
  model.is_ground.assign(points_A.size(), 0);
  if (options.mode == SegmentationOptions::Ground::Mode::kOff || points_A.empty()) return model;

  std::vector<float> heights(points_A.size());
  for (std::size_t i = 0; i < points_A.size(); ++i) heights[i] = points_A[i].z();
  const std::size_t rank = std::min(
      heights.size() - 1, static_cast<std::size_t>(options.percentile * static_cast<double>(heights.size())));
  std::nth_element(heights.begin(), heights.begin() + static_cast<std::ptrdiff_t>(rank), heights.end());
  model.z5_m = heights[rank];

  std::vector<uint32_t> candidates;
  candidates.reserve(points_A.size());
  const bool band = options.mode == SegmentationOptions::Ground::Mode::kBand;
  for (std::size_t i = 0; i < points_A.size(); ++i) {
    if (!band || std::abs(points_A[i].z() - model.z5_m) <= options.band_m) {
      candidates.push_back(static_cast<uint32_t>(i));
    }
  }
  model.plane = fit_dominant_plane(points_A, candidates, Eigen::Vector3f::UnitZ(), options.iterations,
                                   options.inlier_m, options.max_tilt_deg, options.sample_points);
  if (!model.plane) return model;
  const float threshold = static_cast<float>(options.inlier_m);
  for (std::size_t i = 0; i < points_A.size(); ++i) {
    model.is_ground[i] = std::abs(model.plane->distance(points_A[i])) < threshold;
  }
  return model;
}

}  // namespace foothold::terrain_segmentation
