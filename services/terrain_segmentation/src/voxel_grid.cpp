#include "foothold/terrain_segmentation/voxel_grid.hpp"

#include <algorithm>

#include "foothold/terrain_segmentation/cell_hash.hpp"

namespace foothold::terrain_segmentation {

bool voxel_downsample(const std::vector<Eigen::Vector3f>& points, double leaf_m,
                      std::size_t max_voxels, std::vector<Eigen::Vector3f>* out) {
  const float inv_leaf = static_cast<float>(1.0 / leaf_m);
  CellHashMap voxels(std::min(points.size(), max_voxels));
  std::vector<Eigen::Vector3d> sums;
  std::vector<int32_t> counts;
  sums.reserve(std::min(points.size(), max_voxels));
  counts.reserve(sums.capacity());
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i c = cell_of(p, inv_leaf);
    const int32_t id = voxels.insert(cell_key(c.x(), c.y(), c.z()));
    if (static_cast<std::size_t>(id) == sums.size()) {
      if (sums.size() == max_voxels) return false;
      sums.emplace_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[id] += p.cast<double>();
    ++counts[id];
  }
  out->resize(sums.size());
  for (std::size_t i = 0; i < sums.size(); ++i) {
    (*out)[i] = (sums[i] / counts[i]).cast<float>();
  }
  return true;
}

}  // namespace foothold::terrain_segmentation
