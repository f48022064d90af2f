#include "foothold/terrain_segmentation/region_grower.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {
namespace {
// Below this many points the least-squares plane is noisier than the seed's robust normal.
constexpr int kMinPointsToRefit = 10;
}  // namespace

std::vector<GrownRegion> RegionGrower::grow(const std::vector<Eigen::Vector3f>& points,
                                            const std::vector<Eigen::Vector3f>& normals,
                                            const std::vector<float>& residual_m,
                                            const std::vector<uint8_t>& eligible,
                                            const Neighborhoods& neighbors,
                                            std::vector<int>* labels) const {
  const std::size_t n = points.size();
  labels->assign(n, kLabelNone);
  std::vector<std::pair<float, uint32_t>> seeds;
  seeds.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (eligible[i]) seeds.emplace_back(residual_m[i], static_cast<uint32_t>(i));
  }
  std::sort(seeds.begin(), seeds.end());

  // in_region: taken by the region being grown or a kept one. may_seed: cleared for every
  // point of a region, kept or discarded, so a noisy patch seeds at most once per point.
  std::vector<uint8_t> in_region(n, 0);
  std::vector<uint8_t> may_seed(eligible);
  const float max_distance = static_cast<float>(options_.max_plane_distance_m);
  const float min_cos = static_cast<float>(std::cos(options_.max_angle_deg * 3.14159265358979323846 / 180.0));
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();

  std::vector<GrownRegion> regions;
  std::vector<uint32_t> members;  // also the breadth-first queue
  members.reserve(n);
  IncrementalPlaneEstimator estimator;
  for (const auto& [residual, seed] : seeds) {
    if (!may_seed[seed] || in_region[seed]) continue;
    estimator.reset();
    estimator.add(points[seed]);
    Plane plane;
    plane.normal = normals[seed];
    plane.d = -plane.normal.dot(points[seed]);
    members.clear();
    members.push_back(seed);
    in_region[seed] = 1;
    int next_fit = kMinPointsToRefit;
    for (std::size_t head = 0; head < members.size(); ++head) {
      const uint32_t current = members[head];
      const uint32_t* ids = neighbors.of(current);
      const int count = neighbors.size_of(current);
      for (int j = 0; j < count; ++j) {  // nearest first
        const uint32_t candidate = ids[j];
        if (in_region[candidate] || !eligible[candidate]) continue;
        if (std::abs(plane.distance(points[candidate])) >= max_distance) continue;
        if (normals[candidate].dot(plane.normal) < min_cos) continue;
        in_region[candidate] = 1;
        members.push_back(candidate);
        estimator.add(points[candidate]);
        if (estimator.count() >= next_fit) {
          Plane refined;
          if (estimator.fit(up, &refined)) plane = refined;
          next_fit = estimator.count() + std::max(1, estimator.count() / 10);
        }
      }
    }
    for (uint32_t m : members) may_seed[m] = 0;
    if (static_cast<int>(members.size()) < options_.min_points) {
      for (uint32_t m : members) in_region[m] = 0;
      continue;
    }
    GrownRegion region;
    if (!estimator.fit(up, &region.plane, &region.rms_m)) {
      for (uint32_t m : members) in_region[m] = 0;
      continue;
    }
    region.points = members;
    const int label = static_cast<int>(regions.size());
    for (uint32_t m : members) (*labels)[m] = label;
    regions.push_back(std::move(region));
  }
  return regions;
}

}  // namespace foothold::terrain_segmentation
