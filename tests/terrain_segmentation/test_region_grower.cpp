// Region growing (step 5) at the foot of a riser: a step up, treads and riser sampled alike
// (every 7 mm, 5 mm of noise on each coordinate), as a LIDAR sees a stair from below; and
// across a crack between two coplanar block tops with the LIDAR's centimetre noise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/options.hpp"
#include "foothold/terrain_segmentation/planar_region.hpp"
#include "foothold/terrain_segmentation/region_grower.hpp"
#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"

namespace foothold::terrain_segmentation {
namespace {

enum class Face { kLowerTread, kRiser, kUpperTread };

struct Sample {
  Eigen::Vector3f p;
  Face face;
};

// Lower tread z = 0 for x in [-0.4, 0], the riser at x = 0 up to 0.2 m, the upper tread
// z = 0.2 for x in [0, 0.4]; y in [-0.3, 0.3]; every spacing_m.
std::vector<Sample> sample_step(float spacing_m, float noise_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, noise_m);
  std::vector<Sample> samples;
  const auto add = [&](float x, float y, float z, Face face) {
    samples.push_back({Eigen::Vector3f(x + noise(rng), y + noise(rng), z + noise(rng)), face});
  };
  for (float y = -0.3f; y <= 0.3f + 1e-6f; y += spacing_m) {
    for (float x = -0.4f; x < -1e-6f; x += spacing_m) add(x, y, 0.0f, Face::kLowerTread);
    for (float x = spacing_m; x <= 0.4f + 1e-6f; x += spacing_m) add(x, y, 0.2f, Face::kUpperTread);
    for (float z = spacing_m; z < 0.2f - 1e-6f; z += spacing_m) add(0.0f, y, z, Face::kRiser);
  }
  return samples;
}

// Returns on the riser just above the lower tread get the tread's normal (most of their
// neighbours lie on it) and are within eps_d of its plane; growing took them into the tread,
// whose back then reached into the riser: 68 of the 237 such returns over these six seeds
// were in the tread before the riser-foot pass (0 to 17 per seed), 4 now (at most
// 1 per seed). The tread still reaches the riser to within 3 cm (within 5 mm now).
TEST(RegionGrower, LeavesTheFootOfARiserOutOfTheTreadBelow) {
  int riser_returns_eligible = 0, riser_in_tread = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    const std::vector<Sample> samples = sample_step(0.007f, 0.005f, seed);
    std::vector<Eigen::Vector3f> points;
    std::map<std::tuple<float, float, float>, Face> face_of;
    for (const Sample& s : samples) {
      points.push_back(s.p);
      face_of[{s.p.x(), s.p.y(), s.p.z()}] = s.face;
    }
    const SegmentationOptions options;
    const Neighborhoods neighbors = build_neighborhoods(&points, options.neighborhood, 1);  // reorders
    std::vector<Eigen::Vector3f> normals;
    std::vector<float> residual_m;
    RobustNormalEstimator(options.normals, options.neighborhood.radius_m, 1)
        .estimate(points, neighbors, &normals, &residual_m);
    const std::vector<uint8_t> eligible = filter_by_normal(normals, options.filter);
    std::vector<int> labels;
    const std::vector<GrownRegion> regions =
        RegionGrower(options.grow, 1).grow(points, normals, residual_m, eligible, neighbors, &labels);

    // The lower tread's region: the one with most lower-tread points.
    std::vector<int> on_lower(regions.size(), 0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Face face = face_of.at({points[i].x(), points[i].y(), points[i].z()});
      if (face == Face::kRiser && eligible[i] && points[i].z() < 0.015f) ++riser_returns_eligible;
      if (labels[i] >= 0 && face == Face::kLowerTread) ++on_lower[static_cast<std::size_t>(labels[i])];
    }
    ASSERT_FALSE(regions.empty());
    const int lower = static_cast<int>(std::max_element(on_lower.begin(), on_lower.end()) - on_lower.begin());
    ASSERT_GT(on_lower[static_cast<std::size_t>(lower)], 4000) << "seed " << seed << ": the lower tread is one region";
    float back_x = -1.0f;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (labels[i] != lower) continue;
      const Face face = face_of.at({points[i].x(), points[i].y(), points[i].z()});
      riser_in_tread += face == Face::kRiser;
      if (face == Face::kLowerTread) back_x = std::max(back_x, points[i].x());
    }
    EXPECT_GT(back_x, -0.03f) << "seed " << seed << ": the tread's back eroded";
  }
  // The case is real: riser returns within eps_d of the tread have the tread's normal.
  EXPECT_GT(riser_returns_eligible, 150);
  EXPECT_LE(riser_in_tread, 8);
}

// Two coplanar block tops (z 0.28, 39 x 40 cm) with a 4 cm crack between them (x 0.39 to
// 0.43), as a sweep sees them from a metre past the far one: tops every 12 mm with 1 cm of
// height noise (the lab course's near tops: 1.4 cm) and the near block's wall only down to 6 cm
// below its top; no return over the crack itself (see the README, "Noisy tops and cracks": a
// return there every 3 cm, at the tops' height, chains two short links across it). grow_tops:
// the share of each top's returns in the region that holds most of it, and the returns of that
// region on the other top.
struct CrackFigures {
  double first_share = 0, second_share = 0;
  int first_region_on_second = 0, second_region_on_first = 0;
};
CrackFigures grow_tops(const SegmentationOptions& options, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> height_noise(0.0f, 0.01f), noise(0.0f, 0.002f);
  constexpr float kTop = 0.28f, kSpacing = 0.012f;
  std::vector<Eigen::Vector3f> points;
  for (float y = 0.0f; y <= 0.40f; y += kSpacing) {
    for (float x = 0.0f; x <= 0.39f; x += kSpacing) points.emplace_back(x + noise(rng), y + noise(rng), kTop + height_noise(rng));
    for (float x = 0.43f; x <= 0.82f; x += kSpacing) points.emplace_back(x + noise(rng), y + noise(rng), kTop + height_noise(rng));
    for (float z = kTop - 0.06f; z < kTop; z += kSpacing) points.emplace_back(0.39f + noise(rng), y + noise(rng), z);
  }
  const Neighborhoods neighbors = build_neighborhoods(&points, options.neighborhood, 1);  // reorders
  std::vector<Eigen::Vector3f> normals;
  std::vector<float> residual_m;
  RobustNormalEstimator(options.normals, options.neighborhood.radius_m, 1).estimate(points, neighbors, &normals, &residual_m);
  const std::vector<uint8_t> eligible = filter_by_normal(normals, options.filter);
  std::vector<int> labels;
  const std::vector<GrownRegion> regions =
      RegionGrower(options.grow, 1).grow(points, normals, residual_m, eligible, neighbors, &labels);
  // Per region, its returns on each top (the wall's count for neither).
  std::vector<int> on_first(regions.size() + 1, 0), on_second(regions.size() + 1, 0);
  int first = 0, second = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].z() < kTop - 0.04f || (points[i].x() > 0.395f && points[i].x() < 0.425f)) continue;
    const bool is_first = points[i].x() < 0.41f;
    (is_first ? first : second) += 1;
    const std::size_t r = labels[i] >= 0 ? static_cast<std::size_t>(labels[i]) : regions.size();
    ++(is_first ? on_first : on_second)[r];
  }
  const auto largest = [&](const std::vector<int>& count) {
    return static_cast<std::size_t>(std::max_element(count.begin(), count.end() - 1) - count.begin());
  };
  CrackFigures f;
  if (regions.empty()) return f;
  const std::size_t a = largest(on_first), b = largest(on_second);
  f.first_share = static_cast<double>(on_first[a]) / first;
  f.second_share = static_cast<double>(on_second[b]) / second;
  f.first_region_on_second = on_second[a];
  f.second_region_on_first = on_first[b];
  return f;
}

// With neighbourhood-mean normals (grow.smooth_normals, normals.inlier_m 0.02: the walking
// overlay) each noisy top is one region, and with links up to 5 cm that region ran over the
// crack into the other top (900+ returns of it) in every seed. Links over 3 cm only where
// returns of the surface lie near a quarter, half and three quarters of the way (grow.max_gap_m)
// keep the crack in every seed. (Returns near the middle alone missed it in 2 of 8: a link from
// 1 cm inside the far top to the near edge, 4.8 cm, has its middle 1.3 cm from the far edge.)
// Each top keeps its share (the near one loses the returns along its edge, whose
// neighbourhoods take in the wall: 72-76 % with or without the test).
TEST(RegionGrower, KeepsTheCrackBetweenCoplanarNoisyTops) {
  SegmentationOptions options;
  options.normals.inlier_m = 0.02;
  options.grow.smooth_normals = true;
  SegmentationOptions gap = options;
  gap.grow.max_gap_m = 0.03;
  int bridged_before = 0, bridged_after = 0, seeds = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u}) {
    ++seeds;
    const CrackFigures before = grow_tops(options, seed);
    bridged_before += before.first_region_on_second > 100 || before.second_region_on_first > 100;
    const CrackFigures after = grow_tops(gap, seed);
    bridged_after += after.first_region_on_second > 0 || after.second_region_on_first > 0;
    EXPECT_GE(after.first_share, 0.7) << "seed " << seed;
    EXPECT_GE(after.second_share, 0.8) << "seed " << seed;
  }
  EXPECT_EQ(bridged_before, seeds) << "without the gap test the crack is bridged";
  EXPECT_EQ(bridged_after, 0);
}

}  // namespace
}  // namespace foothold::terrain_segmentation
