// The OctoMap of LIDAR sweeps answers occupied / free / unknown on the block field.
#include <gtest/gtest.h>

#include "foothold/fusion/lidar_octomap.hpp"
#include "foothold/fusion/options_config.hpp"
#include "foothold/fusion/synthetic_scene.hpp"

namespace ff = foothold::fusion;

namespace {

// One sweep over the block field from the head 1.6 m up, then occupancy queries whose answer
// does not depend on the leaf size (points well inside one kind of space).
void expect_block_field_occupancy(double resolution_m, double max_range_m) {
  const ff::SyntheticScene scene = ff::block_field_scene();
  const Eigen::Vector3d origin_W(0.0, 0.0, 1.6);
  const std::vector<Eigen::Vector3f> sweep = ff::lidar_sweep(scene, origin_W, 120, 1081, 30.0);
  ASSERT_GT(sweep.size(), 50000u);
  ff::LidarOctomap octomap(resolution_m, max_range_m);
  EXPECT_GT(octomap.insert_sweep(sweep, origin_W), 0.0);
  EXPECT_GT(octomap.leaf_count(), 1000u);

  // The top of the single block at (1.6, -0.3) (z = 0.15 m) and the ground beside it.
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

}  // namespace

TEST(LidarOctomap, SweepMarksSurfacesOccupiedRaysFreeAndHiddenSpaceUnknown) { expect_block_field_occupancy(0.05, 10.0); }

TEST(LidarOctomap, TheConfiguredCoarseTreeAnswersTheSameQueries) {
  const ff::FusionConfig defaults;
  expect_block_field_occupancy(defaults.octomap_resolution_m, defaults.octomap_max_range_m);
}
