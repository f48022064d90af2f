// An OctoMap occupancy tree of the LIDAR sweeps, for occupancy queries (swing-path collision,
// occlusion reasoning) that a surface-only TSDF cannot answer: free and unknown space.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace octomap {
class OcTree;
}

namespace foothold::fusion {

enum class Occupancy { kUnknown, kFree, kOccupied };

class LidarOctomap {
 public:
  /// resolution_m: leaf size; max_range_m: returns farther than this from the sensor only
  /// clear space up to that range.
  LidarOctomap(double resolution_m, double max_range_m);
  ~LidarOctomap();
  LidarOctomap(const LidarOctomap&) = delete;
  LidarOctomap& operator=(const LidarOctomap&) = delete;

  /// Inserts one sweep (world-frame points) seen from sensor_origin_W: the ray to each point
  /// is cleared and its end marked occupied (OctoMap's log-odds update, rays discretised to
  /// the leaf grid so duplicate rays cost once; inner nodes updated and the tree pruned once
  /// at the end). Returns the insert time, milliseconds.
  double insert_sweep(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3d& sensor_origin_W);

  Occupancy query(const Eigen::Vector3d& p_W) const;
  std::size_t leaf_count() const;
  void clear();
  const octomap::OcTree& tree() const { return *tree_; }

 private:
  std::unique_ptr<octomap::OcTree> tree_;
  double max_range_m_;
};

}  // namespace foothold::fusion
