#include "foothold/fusion/lidar_octomap.hpp"

#include <octomap/OcTree.h>

#include <cmath>
#include <stdexcept>

#include <foothold/common/time.hpp>

namespace foothold::fusion {

LidarOctomap::LidarOctomap(double resolution_m, double max_range_m) : max_range_m_(max_range_m) {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0 && std::isfinite(max_range_m) && max_range_m > 0.0))
    throw std::invalid_argument("LidarOctomap: resolution and range must be positive");
  tree_ = std::make_unique<octomap::OcTree>(resolution_m);
}

LidarOctomap::~LidarOctomap() = default;

double LidarOctomap::insert_sweep(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3d& sensor_origin_W) {
  const Stopwatch stopwatch;
  octomap::Pointcloud cloud;
  cloud.reserve(points_W.size());
  for (const Eigen::Vector3f& p : points_W) cloud.push_back(p.x(), p.y(), p.z());
  const octomap::point3d origin(static_cast<float>(sensor_origin_W.x()), static_cast<float>(sensor_origin_W.y()),
                                static_cast<float>(sensor_origin_W.z()));
  // Discretised: rays to endpoints in one leaf are cast once. Lazy: inner nodes are updated
  // and pruned once per sweep instead of once per leaf update, about a third faster
  // (fusion-bench; the tree is the same).
  tree_->insertPointCloud(cloud, origin, max_range_m_, /*lazy_eval=*/true, /*discretize=*/true);
  tree_->updateInnerOccupancy();
  tree_->prune();
  return stopwatch.elapsed_ms();
}

Occupancy LidarOctomap::query(const Eigen::Vector3d& p_W) const {
  const octomap::OcTreeNode* node = tree_->search(p_W.x(), p_W.y(), p_W.z());
  if (node == nullptr) return Occupancy::kUnknown;
  return tree_->isNodeOccupied(node) ? Occupancy::kOccupied : Occupancy::kFree;
}

std::size_t LidarOctomap::leaf_count() const { return tree_->getNumLeafNodes(); }

void LidarOctomap::clear() { tree_->clear(); }

}  // namespace foothold::fusion
