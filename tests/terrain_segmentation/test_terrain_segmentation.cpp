// Terrain segmentation on synthetic terrain: each step of Algorithm 1 and the whole.
#include <gtest/gtest.h>

#include <cstdlib>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>

#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/polygon_fitting.hpp"
#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"
#include "foothold/terrain_segmentation/voxel_grid.hpp"
#include "synthetic_terrain.hpp"

namespace foothold::terrain_segmentation {
namespace {

using testing::Box;
using testing::kPi;

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0f, 1.0f)) * 180.0 / kPi;
}

// --- Step 1 -------------------------------------------------------------------------------

TEST(VoxelGrid, KeepsOneCentroidPerOccupiedVoxel) {
  const std::vector<Eigen::Vector3f> points = {
      {0.001f, 0.001f, 0.001f}, {0.003f, 0.003f, 0.003f},  // one voxel of 5 mm
      {0.011f, 0.001f, 0.001f},                            // another
      {std::numeric_limits<float>::quiet_NaN(), 0, 0}};
  std::vector<Eigen::Vector3f> out;
  ASSERT_TRUE(voxel_downsample(points, 0.005, 100, &out));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3f(0.002f, 0.002f, 0.002f), 1e-5f));
  EXPECT_FALSE(voxel_downsample(points, 0.005, 1, &out)) << "more voxels than allowed must fail";
}

// --- Step 3: the reason for RANSAC normals ------------------------------------------------

// A 15 cm step: top at z = 0.15 for x < 0, riser at x = 0, floor for x > 0. Points 1.5 to
// 3.5 cm from the edge (beyond the 1 cm consensus band, within the 5 cm ball) have
// neighbours on the riser; a least-squares normal tilts toward it.
TEST(RobustNormalEstimator, KeepsTheStepEdgeWhereLeastSquaresRoundsIt) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  std::vector<Eigen::Vector3f> points;
  const float s = 0.005f;
  for (float y = -0.2f; y <= 0.2f; y += s) {
    for (float x = -0.3f; x < 0.0f; x += s) points.emplace_back(x + noise(rng), y + noise(rng), 0.15f + noise(rng));
    for (float z = s; z < 0.15f; z += s) points.emplace_back(noise(rng), y + noise(rng), z + noise(rng));
    for (float x = s; x <= 0.3f; x += s) points.emplace_back(x + noise(rng), y + noise(rng), noise(rng));
  }
  SegmentationOptions options;
  const Neighborhoods neighbors = build_neighborhoods(&points, options.neighborhood, 2);

  auto edge_angles = [&](bool robust) {
    options.normals.robust = robust;
    std::vector<Eigen::Vector3f> normals;
    std::vector<float> residual;
    RobustNormalEstimator(options.normals, options.neighborhood.radius_m, 2).estimate(points, neighbors, &normals, &residual);
    std::vector<double> angles;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3f& p = points[i];
      if (p.z() > 0.14f && p.x() > -0.035f && p.x() < -0.015f && std::abs(p.y()) < 0.15f) {
        EXPECT_GT(normals[i].squaredNorm(), 0.5f);
        angles.push_back(angle_deg(normals[i], Eigen::Vector3f::UnitZ()));

      }
    }
    std::sort(angles.begin(), angles.end());
    return angles;
  };
  const std::vector<double> ransac = edge_angles(true);
  const std::vector<double> pca = edge_angles(false);
  ASSERT_GT(ransac.size(), 50u);
  // RANSAC normals stay vertical but for rare unlucky draws; the median PCA normal tilts.
  const std::size_t n = ransac.size();
  EXPECT_LT(ransac[n / 2], 2.0);
  EXPECT_LT(ransac[n * 95 / 100], 5.0);
  EXPECT_LT(std::count_if(ransac.begin(), ransac.end(), [](double a) { return a > 20.0; }), static_cast<long>(n / 50) + 1);
  EXPECT_GT(pca[pca.size() / 2], 10.0);
}

// The least-squares fits run across blocks of points in vector lanes: every point's plane must
// still be its own neighbourhood's, including the points of short last blocks, points without
// enough neighbours and degenerate (collinear) neighbourhoods among them.
TEST(RobustNormalEstimator, LeastSquaresNormalsAreEachNeighbourhoodsOwn) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<Eigen::Vector3f> points;
  // A gently curved surface: the normal turns by up to ~30 degrees over the patch.
  for (int i = 0; i < 3001; ++i) {
    const float x = u(rng), y = u(rng);
    points.emplace_back(x, y, 0.3f * x * x - 0.2f * x * y + 0.1f * y + noise(rng));
  }
  // A collinear line far from it, and isolated points with fewer than 3 neighbours.
  for (int i = 0; i < 20; ++i) points.emplace_back(3.0f + 0.004f * static_cast<float>(i), 3.0f, 1.0f);
  for (int i = 0; i < 7; ++i) points.emplace_back(-3.0f - static_cast<float>(i), -3.0f, 0.0f);
  SegmentationOptions options;
  options.normals.robust = false;
  const Neighborhoods neighbors = build_neighborhoods(&points, options.neighborhood, 2);
  for (const int threads : {1, 2}) {
    std::vector<Eigen::Vector3f> normals;
    std::vector<float> residual;
    RobustNormalEstimator(options.normals, options.neighborhood.radius_m, threads)
        .estimate(points, neighbors, &normals, &residual);
    ASSERT_EQ(normals.size(), points.size());
    // (build_neighborhoods reorders the points: the line is at x = 3, the isolated ones at x < -2.)
    int fitted = 0, line_degenerate = 0, isolated_sparse = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const int count = neighbors.size_of(i);
      if (count < options.normals.min_neighbors) {
        EXPECT_EQ(normals[i].squaredNorm(), 0.0f) << "point " << i << " has " << count << " neighbours";
        isolated_sparse += points[i].x() < -2.0f;
        continue;
      }
      // The reference: the same points (the point and its neighbours) in double precision.
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      std::vector<Eigen::Vector3d> q{points[i].cast<double>()};
      for (int j = 0; j < count; ++j) q.push_back(points[neighbors.of(i)[j]].cast<double>());
      for (const Eigen::Vector3d& v : q) mean += v / static_cast<double>(q.size());
      Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
      for (const Eigen::Vector3d& v : q) covariance += (v - mean) * (v - mean).transpose() / static_cast<double>(q.size());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
      if (!(solver.eigenvalues()(1) > 1e-10)) {  // collinear
        EXPECT_EQ(normals[i].squaredNorm(), 0.0f) << "collinear point " << i;
        line_degenerate += points[i].x() > 2.0f;
        continue;
      }
      Eigen::Vector3d expected = solver.eigenvectors().col(0);
      if (expected.z() < 0) expected = -expected;
      ASSERT_GT(normals[i].squaredNorm(), 0.5f) << "point " << i;
      EXPECT_LT(angle_deg(normals[i], expected.cast<float>()), 0.05) << "point " << i;
      EXPECT_NEAR(residual[i], std::sqrt(std::max(0.0, solver.eigenvalues()(0))), 2e-5) << "point " << i;
      fitted += std::abs(points[i].x()) < 1.0f;
    }
    EXPECT_GT(fitted, 2900);
    EXPECT_EQ(line_degenerate, 20);
    EXPECT_EQ(isolated_sparse, 7);
  }
}

TEST(Neighborhoods, AreWithinTheRadiusNearestFirstAndBounded) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 0.3f);
  std::vector<Eigen::Vector3f> points(20000);
  for (auto& p : points) p = Eigen::Vector3f(u(rng), u(rng), 0.01f * u(rng));  // dense slab
  SegmentationOptions::Neighborhood options;
  const Neighborhoods n = build_neighborhoods(&points, options, 2);
  const float r = static_cast<float>(options.radius_m);
  for (std::size_t i = 0; i < points.size(); i += 97) {
    ASSERT_LE(n.size_of(i), options.max_neighbors);
    const Eigen::Vector3f& p = points[i];
    if (p.x() > r && p.x() < 0.3f - r && p.y() > r && p.y() < 0.3f - r) {
      EXPECT_EQ(n.size_of(i), options.max_neighbors) << "a dense slab fills every inner list";
    }
    float previous_ring = 0;
    for (int j = 0; j < n.size_of(i); ++j) {
      const uint32_t other = n.of(i)[j];
      ASSERT_NE(other, i);
      const float d = (points[other] - points[i]).norm();
      EXPECT_LE(d, r + 1e-6f);
      const float ring = std::floor(8 * d * d / (r * r));
      EXPECT_GE(ring, previous_ring) << "not nearest first";
      previous_ring = ring;
    }
  }
}

// The AVX-512 path (where the CPU has it) and the scalar path give the same lists.
TEST(Neighborhoods, TheVectorAndScalarPathsAgree) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 0.6f);
  std::vector<Eigen::Vector3f> cloud(30000);
  for (auto& p : cloud) p = Eigen::Vector3f(u(rng), u(rng), 0.05f * u(rng));
  SegmentationOptions::Neighborhood options;
  std::vector<Eigen::Vector3f> vector_points = cloud, scalar_points = cloud;
  unsetenv("FOOTHOLD_SIMD");
  const Neighborhoods vector_lists = build_neighborhoods(&vector_points, options, 2);
  setenv("FOOTHOLD_SIMD", "scalar", 1);
  const Neighborhoods scalar_lists = build_neighborhoods(&scalar_points, options, 2);
  unsetenv("FOOTHOLD_SIMD");
  ASSERT_EQ(vector_points, scalar_points) << "the same reordering";
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(vector_lists.size_of(i), scalar_lists.size_of(i)) << "point " << i;
    for (int j = 0; j < vector_lists.size_of(i); ++j) ASSERT_EQ(vector_lists.of(i)[j], scalar_lists.of(i)[j]);
  }
}

// --- Step 6: polygons ---------------------------------------------------------------------

TEST(PolygonFitting, ConvexHullIsCounterClockwiseWithoutInteriorPoints) {
  const Polygon2 hull = convex_hull({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.5f}, {0.5f, 0}});
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_NEAR(signed_area(hull), 1.0, 1e-6);
  EXPECT_LT(convex_hull({{0, 0}, {1, 1}, {2, 2}}).size(), 3u) << "collinear points have no hull";
}

TEST(PolygonFitting, MinimumAreaRectangleFindsARotatedBoxAndOrientsItsX) {
  const float yaw = 0.6f;
  const Eigen::Rotation2Df R(yaw);
  Polygon2 points;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f), v(-0.1f, 0.1f);
  for (int i = 0; i < 500; ++i) points.push_back(R * Eigen::Vector2f(u(rng), v(rng)) + Eigen::Vector2f(1, 2));
  for (float s : {-1.0f, 1.0f}) {  // exact corners
    points.push_back(R * Eigen::Vector2f(0.2f * s, 0.1f) + Eigen::Vector2f(1, 2));
    points.push_back(R * Eigen::Vector2f(0.2f * s, -0.1f) + Eigen::Vector2f(1, 2));
  }
  const Polygon2 hull = convex_hull(points);
  const Rectangle2 along_x = min_area_rectangle(hull, Eigen::Vector2f::UnitX());
  EXPECT_NEAR(along_x.size.x() * along_x.size.y(), 0.08, 1e-4);
  EXPECT_TRUE(along_x.center.isApprox(Eigen::Vector2f(1, 2), 1e-4f));
  // X is the edge direction closest to the preferred one: the long side (yaw 0.6 rad).
  EXPECT_NEAR(std::atan2(along_x.axis_x.y(), along_x.axis_x.x()), yaw, 1e-3);
  EXPECT_NEAR(along_x.size.x(), 0.4f, 1e-4);
  const Rectangle2 along_y = min_area_rectangle(hull, Eigen::Vector2f::UnitY());
  EXPECT_NEAR(std::atan2(along_y.axis_x.y(), along_y.axis_x.x()), yaw + kPi / 2, 1e-3);
  EXPECT_NEAR(along_y.size.x(), 0.2f, 1e-4);
  EXPECT_GT(signed_area(along_y.corners()), 0.0) << "corners must be counter-clockwise";
}

Polygon2 sample_l_shape(float spacing) {
  // An L: [0, 0.6] x [0, 0.2] plus [0, 0.2] x [0.2, 0.6].
  Polygon2 points;
  for (float x = 0; x <= 0.6f; x += spacing)
    for (float y = 0; y <= 0.6f; y += spacing)
      if (y <= 0.2f || x <= 0.2f) points.emplace_back(x, y);
  return points;
}

TEST(PolygonFitting, ConcaveOutlineFollowsAnLShape) {
  const Polygon2 outline = concave_outline(sample_l_shape(0.01f), 0.05, 0.005, 0.005);
  ASSERT_GE(outline.size(), 6u);
  EXPECT_GT(signed_area(outline), 0.0);
  EXPECT_NEAR(signed_area(outline), 0.2, 0.02) << "the L covers 0.2 m^2, its hull 0.28";
}

TEST(PolygonFitting, ConvexDecompositionSplitsAtDeepNotchesOnly) {
  const Polygon2 l_shape = {{0, 0}, {0.6f, 0}, {0.6f, 0.2f}, {0.2f, 0.2f}, {0.2f, 0.6f}, {0, 0.6f}};
  const std::vector<Polygon2> pieces = convex_decomposition(l_shape, 0.04, 0.001);
  ASSERT_EQ(pieces.size(), 2u);
  double total = 0;
  for (const Polygon2& piece : pieces) {
    EXPECT_GT(signed_area(piece), 0.0);
    total += signed_area(piece);
  }
  EXPECT_NEAR(total, 0.2, 1e-4) << "the pieces tile the L";

  // A 2 cm dent in a 40 cm square is shallower than tau = 4 cm: one piece.
  const Polygon2 dented = {{0, 0}, {0.2f, 0.02f}, {0.4f, 0}, {0.4f, 0.4f}, {0, 0.4f}};
  EXPECT_EQ(convex_decomposition(dented, 0.04, 0.001).size(), 1u);
}

// --- The whole of Algorithm 1 on boxes ----------------------------------------------------

std::vector<Box> course() {
  return {
      {{0.5f, 0.0f, 0.15f}, 0.0f, 0.0f, {0.4f, 0.4f}},
      {{0.9f, 0.0f, 0.30f}, 0.0f, 0.0f, {0.4f, 0.4f}},  // touches the first, 15 cm higher
      {{-0.5f, 0.4f, 0.15f}, 0.5f, 0.0f, {0.4f, 0.2f}},  // yawed
      {{-0.4f, -0.5f, 0.25f}, 0.3f, static_cast<float>(15 * kPi / 180), {0.4f, 0.4f}},  // pitched 15 deg
      {{0.3f, 0.7f, 0.10f}, -0.4f, 0.0f, {0.6f, 0.3f}},
  };
}

void expect_boxes_found(const std::vector<Box>& boxes, const SegmentationResult& result,
                        const Eigen::Matrix3f& R_CW = Eigen::Matrix3f::Identity()) {
  EXPECT_EQ(result.regions.size(), boxes.size()) << "one region per top, none for sides or ground";
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const Box& box = boxes[b];
    // Regions whose rectangle centre lies on the top (within the face, 3 cm of its plane),
    // with the box expressed in the cloud frame C.
    const Eigen::Matrix3f R_C = R_CW * box.R();
    const PlanarRegion* found = nullptr;
    int count = 0;
    for (const PlanarRegion& region : result.regions) {
      const Eigen::Vector3f local = R_C.transpose() * (region.rectangle_center - R_CW * box.top_center);
      if (std::abs(local.x()) < box.size_m.x() / 2 && std::abs(local.y()) < box.size_m.y() / 2 &&
          std::abs(local.z()) < 0.03f) {
        found = &region;
        ++count;
      }
    }
    ASSERT_EQ(count, 1) << "box " << b << " must be exactly one region";
    const PlanarRegion& region = *found;
    EXPECT_LT(angle_deg(region.normal, R_C.col(2)), 2.0) << "box " << b;
    EXPECT_NEAR(region.normal.norm(), 1.0f, 1e-4f);
    EXPECT_NEAR(region.normal.dot(R_CW * box.top_center) + region.d, 0.0f, 0.01f) << "box " << b;
    std::vector<Eigen::Vector3f> hull_W;
    for (const Eigen::Vector3f& p : region.hull) hull_W.push_back(R_CW.transpose() * p);
    const double iou = testing::convex_iou(testing::in_top_frame(box, hull_W), testing::in_top_frame(box, box.top_corners()));
    EXPECT_GE(iou, 0.8) << "box " << b;
    ASSERT_FALSE(region.convex_pieces.empty());
    ASSERT_EQ(region.rectangle.size(), 4u);
  }
}

TEST(SegmentTerrain, FindsEveryBoxTopAsOneRegion) {
  const std::vector<Box> boxes = course();
  const std::vector<Eigen::Vector3f> cloud = testing::sample_terrain(boxes, 1.5f, 0.01f, 0.002f);
  SegmentationOptions options;
  const SegmentationResult result = segment_terrain(cloud, options, Eigen::Vector3f::UnitZ());
  expect_boxes_found(boxes, result);
  EXPECT_TRUE(result.up.isApprox(Eigen::Vector3f::UnitZ()));
  for (const PlanarRegion& region : result.regions) {
    EXPECT_GT(region.normal.z(), 0.9f) << "normals point up";
    EXPECT_GT(region.rms_m, 0.0f);
    EXPECT_LT(region.rms_m, 0.005f);
    // Rectangles align with the stance X (identity stance: the cloud's x).
    const Eigen::Vector3f x = region.R_rectangle.col(0);
    EXPECT_GE(x.x(), std::abs(x.y()) - 1e-4f) << "rectangle X is the edge closest to stance X";
    EXPECT_TRUE(region.R_rectangle.col(2).isApprox(region.normal, 1e-4f));
  }
}

// The parallel stages share one pool of kept threads; a second segmentation running at the
// same time finds it busy and starts threads of its own. Either way the output is the same.
TEST(SegmentTerrain, TwoAtOnceGiveWhatOneAtATimeGives) {
  const std::vector<Eigen::Vector3f> cloud = testing::sample_terrain(course(), 1.5f, 0.01f, 0.002f);
  SegmentationOptions options;
  options.threads = 2;
  const SegmentationResult alone = segment_terrain(cloud, options, Eigen::Vector3f::UnitZ());
  ASSERT_FALSE(alone.regions.empty());
  constexpr int kConcurrent = 3;
  std::vector<SegmentationResult> together(kConcurrent);
  std::vector<std::thread> callers;
  for (int c = 0; c < kConcurrent; ++c) {
    callers.emplace_back([&, c] {
      for (int repeat = 0; repeat < 3; ++repeat) together[c] = segment_terrain(cloud, options, Eigen::Vector3f::UnitZ());
    });
  }
  for (std::thread& caller : callers) caller.join();
  for (const SegmentationResult& result : together) {
    EXPECT_EQ(result.labels, alone.labels);
    ASSERT_EQ(result.regions.size(), alone.regions.size());
    for (std::size_t r = 0; r < alone.regions.size(); ++r) {
      EXPECT_EQ(result.regions[r].normal, alone.regions[r].normal) << "region " << r;
      EXPECT_EQ(result.regions[r].d, alone.regions[r].d) << "region " << r;
      EXPECT_EQ(result.regions[r].hull, alone.regions[r].hull) << "region " << r;
      EXPECT_EQ(result.regions[r].outline, alone.regions[r].outline) << "region " << r;
    }
  }
}

TEST(SegmentTerrain, FindsUpFromTheGroundOfATiltedCloud) {
  const std::vector<Box> boxes = course();
  const Eigen::Matrix3f R_CW =
      Eigen::AngleAxisf(static_cast<float>(10 * kPi / 180), Eigen::Vector3f(1, 1, 0).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3f> cloud = testing::sample_terrain(boxes, 1.5f, 0.01f, 0.002f);
  for (Eigen::Vector3f& p : cloud) p = R_CW * p;
  const SegmentationResult result = segment_terrain(cloud, SegmentationOptions{});
  EXPECT_LT(angle_deg(result.up, R_CW.col(2)), 0.5);
  expect_boxes_found(boxes, result, R_CW);
}

TEST(SegmentTerrain, SplitsAnLShapedTopIntoConvexPieces) {
  // Two boxes of one height, touching: one region with an L-shaped outline.
  const std::vector<Box> boxes = {{{0.3f, 0.1f, 0.2f}, 0, 0, {0.6f, 0.2f}}, {{0.1f, 0.4f, 0.2f}, 0, 0, {0.2f, 0.4f}}};
  const std::vector<Eigen::Vector3f> cloud = testing::sample_terrain(boxes, 1.0f, 0.01f, 0.002f);
  const SegmentationResult result = segment_terrain(cloud, SegmentationOptions{}, Eigen::Vector3f::UnitZ());
  ASSERT_EQ(result.regions.size(), 1u);
  const PlanarRegion& region = result.regions[0];
  ASSERT_GE(region.convex_pieces.size(), 2u);
  // Each piece lies on the L: its overlap with the two arms covers most of it.
  const std::vector<std::vector<cv::Point2f>> arms = {
      {{0, 0}, {0.6f, 0}, {0.6f, 0.2f}, {0, 0.2f}}, {{0, 0.2f}, {0.2f, 0.2f}, {0.2f, 0.6f}, {0, 0.6f}}};
  double covered = 0;
  for (const Polygon3& piece : region.convex_pieces) {
    std::vector<cv::Point2f> xy;
    for (const Eigen::Vector3f& p : piece) xy.emplace_back(p.x(), p.y());
    double inside = 0;
    for (const auto& arm : arms) {
      std::vector<cv::Point2f> intersection;
      inside += cv::intersectConvexConvex(xy, arm, intersection, true);
    }
    EXPECT_GT(inside / std::abs(cv::contourArea(xy)), 0.9) << "a piece reaches into the notch";
    covered += inside;
  }
  EXPECT_GT(covered / 0.2, 0.8) << "the pieces cover the L";
}

// --- Bad input ----------------------------------------------------------------------------

TEST(SegmentTerrain, RefusesEmptyAndNonFiniteClouds) {
  EXPECT_THROW(segment_terrain({}, SegmentationOptions{}), SegmentationError);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> all_nan(1000, Eigen::Vector3f(nan, nan, nan));
  EXPECT_THROW(segment_terrain(all_nan, SegmentationOptions{}), SegmentationError);
  EXPECT_THROW(segment_terrain({{0, 0, 0}}, SegmentationOptions{}, Eigen::Vector3f::Zero()), SegmentationError);
  EXPECT_THROW(segment_terrain({{0, 0, 0}}, SegmentationOptions{}, Eigen::Vector3f::UnitZ(), Eigen::Isometry3f::Identity(),
                               Eigen::Vector3f(nan, 0, 1)),
               SegmentationError)
      << "a non-finite viewpoint";
}

TEST(SegmentTerrain, ASinglePlaneIsAllGround) {
  const std::vector<Eigen::Vector3f> plane = testing::sample_terrain({}, 1.0f, 0.01f, 0.002f);
  const SegmentationResult result = segment_terrain(plane, SegmentationOptions{});
  EXPECT_TRUE(result.regions.empty());
  SegmentationOptions with_ground;
  with_ground.ground.report_as_region = true;
  const SegmentationResult ground = segment_terrain(plane, with_ground);
  ASSERT_EQ(ground.regions.size(), 1u);
  EXPECT_TRUE(ground.regions[0].is_ground);
  EXPECT_NEAR(std::abs(signed_area(convex_hull([&] {
                Polygon2 xy;
                for (const auto& p : ground.regions[0].hull) xy.emplace_back(p.x(), p.y());
                return xy;
              }()))),
              4.0, 0.1);
}

TEST(SegmentTerrain, CollinearPointsGiveNoRegionAndNoCrash) {
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 5000; ++i) line.emplace_back(0.001f * i, 0.0005f * i, 0.2f);
  SegmentationResult result;
  ASSERT_NO_THROW(result = segment_terrain(line, SegmentationOptions{}));
  EXPECT_TRUE(result.regions.empty());
  EXPECT_FALSE(result.notes.empty()) << "the caller gets told why";
}

TEST(SegmentTerrain, AHugeCloudIsDownsampledWithinBoundedTime) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> xy(-5.0f, 5.0f);
  std::normal_distribution<float> z(0.0f, 0.01f);
  std::vector<Eigen::Vector3f> huge(5'000'000);
  for (auto& p : huge) p = Eigen::Vector3f(xy(rng), xy(rng), z(rng));
  const auto start = std::chrono::steady_clock::now();
  const SegmentationResult result = segment_terrain(huge, SegmentationOptions{});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LE(result.points_A.size(), SegmentationOptions{}.voxel.max_points);
  EXPECT_GT(result.leaf_m, SegmentationOptions{}.voxel.leaf_m);
  ASSERT_FALSE(result.notes.empty());
  EXPECT_NE(result.notes[0].find("leaf enlarged"), std::string::npos);
  EXPECT_LT(seconds, 20.0);

  SegmentationOptions strict;
  strict.voxel.max_input_points = 1'000'000;
  EXPECT_THROW(segment_terrain(huge, strict), SegmentationError);
}

}  // namespace
}  // namespace foothold::terrain_segmentation
