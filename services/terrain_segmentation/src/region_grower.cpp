#include "foothold/terrain_segmentation/region_grower.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {
namespace {
// Below this many points the least-squares plane is noisier than the seed's robust normal.
constexpr int kMinPointsToRefit = 10;
// A region absorbs adjacent regions of at most 1 / kFragmentShare its size. (At 1 / 4, a
// block top took in a coplanar one beyond a lower block, through the fragments at the edges
// between them, on the simulated lab course.)
constexpr std::size_t kFragmentShare = 8;

// The eligible points by increasing residual, ties by index: what sorting (residual, index)
// pairs gives, from a stable radix sort on the residuals' bits (IEEE order is integer order
// for non-negative floats): linear in the seeds, where std::sort on the pairs took 1 to 2 %
// of a whole segmentation.
std::vector<uint32_t> seeds_by_residual(const std::vector<float>& residual_m, const std::vector<uint8_t>& eligible) {
  std::vector<uint32_t> order, scratch;
  std::vector<uint32_t> keys(residual_m.size());
  for (std::size_t i = 0; i < residual_m.size(); ++i) {
    if (!eligible[i]) continue;
    std::memcpy(&keys[i], &residual_m[i], sizeof(float));
    order.push_back(static_cast<uint32_t>(i));
  }
  scratch.resize(order.size());
  constexpr int kDigitBits = 11;
  constexpr uint32_t kBuckets = 1u << kDigitBits;
  std::vector<uint32_t> count(kBuckets);
  for (int shift = 0; shift < 32; shift += kDigitBits) {
    std::fill(count.begin(), count.end(), 0u);
    for (uint32_t i : order) ++count[(keys[i] >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (uint32_t& c : count) {
      const uint32_t here = c;
      c = sum;
      sum += here;
    }
    for (uint32_t i : order) scratch[count[(keys[i] >> shift) & (kBuckets - 1)]++] = i;
    order.swap(scratch);
  }
  return order;
}

}  // namespace

std::vector<GrownRegion> RegionGrower::grow(const std::vector<Eigen::Vector3f>& points,
                                            const std::vector<Eigen::Vector3f>& normals,
                                            const std::vector<float>& residual_m,
                                            const std::vector<uint8_t>& eligible,
                                            const Neighborhoods& neighbors,
                                            std::vector<int>* labels) const {
  const std::size_t n = points.size();
  labels->assign(n, kLabelNone);
  const std::vector<uint32_t> seeds = seeds_by_residual(residual_m, eligible);

  // in_region: taken by the region being grown, a kept one or (absorb_fragments) a fragment
  // waiting to be absorbed. may_seed: cleared for every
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
  for (const uint32_t seed : seeds) {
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
    // Fragments under min_points get no plane: they can only join a larger region.
    GrownRegion region;
    const bool fragment = static_cast<int>(members.size()) < options_.min_points;
    if (fragment ? !options_.absorb_fragments : !estimator.fit(up, &region.plane, &region.rms_m)) {
      for (uint32_t m : members) in_region[m] = 0;
      continue;
    }
    region.points = members;
    const int label = static_cast<int>(regions.size());
    for (uint32_t m : members) (*labels)[m] = label;
    regions.push_back(std::move(region));
  }
  if (options_.absorb_fragments) absorb_fragments(points, neighbors, &regions, labels);

  // Small regions go now, after the fragments of a surface have joined it.
  std::vector<GrownRegion> kept;
  std::vector<int> new_label(regions.size(), kLabelNone);
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (static_cast<int>(regions[r].points.size()) < options_.min_points) continue;
    new_label[r] = static_cast<int>(kept.size());
    kept.push_back(std::move(regions[r]));
  }
  for (int& label : *labels) {
    if (label >= 0) label = new_label[static_cast<std::size_t>(label)];
  }
  return kept;
}

void RegionGrower::absorb_fragments(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                                    std::vector<GrownRegion>* regions, std::vector<int>* labels) const {
  const std::size_t num_regions = regions->size();
  if (num_regions < 2) return;
  // Adjacent regions: each point adds each other label among its neighbours once (a border
  // point sees one or two), then each region's short list is deduplicated: one sort of all
  // links took a fifth of a 150k-point segmentation.
  std::vector<std::vector<int>> adjacent(num_regions);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int a = (*labels)[i];
    if (a < 0) continue;
    const uint32_t* ids = neighbors.of(i);
    int seen[4] = {a, a, a, a};
    for (int j = 0; j < neighbors.size_of(i); ++j) {
      const int b = (*labels)[ids[j]];
      if (b < 0 || b == seen[0] || b == seen[1] || b == seen[2] || b == seen[3]) continue;
      seen[j & 3] = b;
      adjacent[static_cast<std::size_t>(a)].push_back(b);
    }
  }
  for (std::vector<int>& list : adjacent) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }

  // Largest first, each region takes in the adjacent fragments that lie on its plane, then
  // the fragments adjacent to those, and so on.
  std::vector<int> order(num_regions);
  for (std::size_t r = 0; r < num_regions; ++r) order[r] = static_cast<int>(r);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (*regions)[a].points.size() > (*regions)[b].points.size();
  });
  const float max_distance = static_cast<float>(options_.max_plane_distance_m);
  std::vector<int> owner(num_regions, -1);
  std::vector<int> queue;
  for (int big : order) {
    if (owner[big] >= 0) continue;
    if (static_cast<int>((*regions)[big].points.size()) < options_.min_points) break;  // the rest are fragments
    owner[big] = big;
    GrownRegion& into = (*regions)[big];
    IncrementalPlaneEstimator estimator;
    for (uint32_t m : into.points) estimator.add(points[m]);
    queue.assign(adjacent[big].begin(), adjacent[big].end());
    while (!queue.empty()) {
      const int small = queue.back();
      queue.pop_back();
      GrownRegion& from = (*regions)[small];
      // Only fragments, under an eighth of the region's size: two faces that growing kept
      // apart stay apart (coplanar block tops with a lower one between them are adjacent
      // through the fragments at its edges).
      if (owner[small] >= 0 || kFragmentShare * from.points.size() > into.points.size()) continue;
      // Algorithm 2's distance test, for a whole fragment: its points within eps_d of this
      // plane (all but a tenth, for the noise). Not its own plane: a fragment is often a strip
      // along one scan line, whose plane the noise tilts at will (10 to 16 degrees on the
      // simulated courses), while a neighbour of another tilt or height fails the distances.
      std::size_t near = 0;
      for (uint32_t m : from.points) near += std::abs(into.plane.distance(points[m])) < max_distance;
      if (10 * near < 9 * from.points.size()) continue;
      owner[small] = big;
      for (uint32_t m : from.points) {
        estimator.add(points[m]);
        (*labels)[m] = big;
      }
      into.points.insert(into.points.end(), from.points.begin(), from.points.end());
      from.points.clear();
      queue.insert(queue.end(), adjacent[small].begin(), adjacent[small].end());
      Plane refined;
      float rms = 0;
      if (estimator.fit(Eigen::Vector3f::UnitZ(), &refined, &rms)) {
        into.plane = refined;
        into.rms_m = rms;
      }
    }
  }
}

}  // namespace foothold::terrain_segmentation
