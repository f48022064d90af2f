#include "foothold/terrain_segmentation/voxel_grid.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

#include "foothold/terrain_segmentation/cell_hash.hpp"
#include "foothold/terrain_segmentation/parallel.hpp"

namespace foothold::terrain_segmentation {
namespace {

// Voxels are split into two halves by a checkerboard of their cell coordinates, each half
// with its own hash map, so that two threads fill them without sharing anything. The split
// is fixed, whatever the thread count, so the output is the same for any thread count.
constexpr int kPartitions = 2;
constexpr uint64_t kNotFinite = ~uint64_t{0};
// Filling a partition's map asks for the slot of the point this many places ahead (at 5 mm
// nearly every point is a voxel of its own, and each new key a cache miss).
constexpr std::size_t kPrefetchAhead = 8;

int partition_of(uint64_t key) { return static_cast<int>((key ^ (key >> 21) ^ (key >> 42)) & 1); }

}  // namespace

bool voxel_downsample(const std::vector<Eigen::Vector3f>& points, double leaf_m,
                      std::size_t max_voxels, std::vector<Eigen::Vector3f>* out, int threads) {
  const float inv_leaf = static_cast<float>(1.0 / leaf_m);
  const std::size_t n = points.size();
  std::vector<uint64_t> keys(n);
  std::array<std::atomic<std::size_t>, kPartitions> in_partition{};
  parallel_for(n, threads, 16384, [&](std::size_t begin, std::size_t end, int) {
    std::array<std::size_t, kPartitions> counted{};
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3f& p = points[i];
      if (!p.allFinite()) {
        keys[i] = kNotFinite;
        continue;
      }
      const Eigen::Vector3i c = cell_of(p, inv_leaf);
      keys[i] = cell_key(c.x(), c.y(), c.z());
      ++counted[partition_of(keys[i])];
    }
    for (int part = 0; part < kPartitions; ++part) in_partition[part] += counted[part];
  });

  struct Partition {
    std::vector<Eigen::Vector3d> sums;
    std::vector<int32_t> counts;
  };
  std::array<Partition, kPartitions> parts;
  std::atomic<bool> too_many{false};
  parallel_for(kPartitions, threads, 1, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t part = begin; part < end; ++part) {
      // A partition has at most as many voxels as points, and fails beyond max_voxels: memory
      // stays bounded on huge clouds.
      const std::size_t capacity = std::min(in_partition[part].load(), max_voxels);
      CellHashMap voxels(capacity);
      Partition& mine = parts[part];
      mine.sums.reserve(capacity);
      mine.counts.reserve(capacity);
      // This partition's points first, without a branch: which partition a point falls in
      // is a coin flip for the predictor.
      std::vector<uint32_t> members(in_partition[part].load() + 1);
      std::size_t count = 0;
      for (std::size_t i = 0; i < n; ++i) {
        members[count] = static_cast<uint32_t>(i);
        count += static_cast<std::size_t>((keys[i] != kNotFinite) & (partition_of(keys[i]) == static_cast<int>(part)));
      }
      for (std::size_t m = 0; m < count && !too_many; ++m) {
        if (m + kPrefetchAhead < count) voxels.prefetch(keys[members[m + kPrefetchAhead]]);
        const std::size_t i = members[m];
        const uint64_t key = keys[i];
        const int32_t id = voxels.insert(key);
        if (static_cast<std::size_t>(id) == mine.sums.size()) {
          if (mine.sums.size() == capacity) {
            too_many = true;
            break;
          }
          mine.sums.emplace_back(Eigen::Vector3d::Zero());
          mine.counts.push_back(0);
        }
        mine.sums[id] += points[i].cast<double>();
        ++mine.counts[id];
      }
    }
  });
  std::size_t total = 0;
  for (const Partition& part : parts) total += part.sums.size();
  if (too_many || total > max_voxels) return false;
  out->resize(total);
  parallel_for(kPartitions, threads, 1, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t part = begin; part < end; ++part) {
      std::size_t next = 0;
      for (std::size_t before = 0; before < part; ++before) next += parts[before].sums.size();
      const Partition& mine = parts[part];
      for (std::size_t v = 0; v < mine.sums.size(); ++v) (*out)[next + v] = (mine.sums[v] / mine.counts[v]).cast<float>();
    }
  });
  return true;
}

}  // namespace foothold::terrain_segmentation
