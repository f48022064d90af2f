// The OctoMap of LIDAR sweeps answers occupied / free / unknown on the block field.
#include <gtest/gtest.h>

#include "foothold/fusion/lidar_octomap.hpp"
#include "foothold/fusion/synthetic_scene.hpp"

namespace ff = foothold::fusion;

TEST(LidarOctomap, SweepMarksSurfacesOccupiedRaysFreeAndHiddenSpaceUnknown) {
  const ff::SyntheticScene scene = ff::block_field_scene();
  const Eigen::Vector3d origin_W(0.0, 0.0, 1.6);
  const std::vector<Eigen::Vector3f> sweep = ff::lidar_sweep(scene, origin_W, 120, 1081, 30.0);
  ASSERT_GT(sweep.size(), 50000u);
  ff::LidarOctomap octomap(0.05, 10.0);
  EXPECT_GT(octomap.insert_sweep(sweep, origin_W), 0.0);
  EXPECT_GT(octomap.leaf_count(), 1000u);

  // The top of the single block at (1.6, -0.3) (z = 0.15 m, the leaf [0.15, 0.20)) and the
  // ground beside it (the leaf [0, 0.05)).
  EXPECT_EQ(octomap.query({1.6, -0.3, 0.16}), ff::Occupancy::kOccupied);
  EXPECT_EQ(octomap.query({1.2, 0.0, 0.01}), ff::Occupancy::kOccupied);
  // The air the beams crossed on their way down.
  EXPECT_EQ(octomap.query({1.0, 0.0, 0.8}), ff::Occupancy::kFree);
  EXPECT_EQ(octomap.query({1.6, -0.3, 0.5}), ff::Occupancy::kFree);
  // Inside the big box and under the ground nothing was seen.
  EXPECT_EQ(octomap.query({3.2, 0.0, 0.1}), ff::Occupancy::kUnknown);
  EXPECT_EQ(octomap.query({1.2, 0.0, -0.5}), ff::Occupancy::kUnknown);
  octomap.clear();
  EXPECT_EQ(octomap.query({1.6, -0.3, 0.16}), ff::Occupancy::kUnknown);
}
