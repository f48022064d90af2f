// Flying-point, range and validation behaviour of one scan line (thesis eq. 2.1 / 2.2).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "foothold/common/validate.hpp"
#include "foothold/lidar_filter/scan_filter.hpp"
#include "synthetic_scan.hpp"

namespace foothold::lidar_filter {
namespace {

using testing::make_line;
using testing::Segment;

constexpr double kDeg = M_PI / 180.0;
constexpr double kStep = 0.25 * kDeg;  // UTM-30LX beam spacing

// A wall 2 m ahead covering y < 0 with a second wall 4 m ahead behind its edge; the two
// beams past the edge return mixed ranges one and two thirds of the way from the front
// wall's plane to the back wall.
struct StepScene {
  ScanLine line;
  int first_back = -1;  // first beam that hits the back wall
};

StepScene step_scene() {
  StepScene scene;
  const std::vector<Segment> walls = {{{2.0, -3.0}, {2.0, 0.0}}, {{4.0, -6.0}, {4.0, 6.0}}};
  scene.line = make_line(walls, 241, -30 * kDeg, kStep);
  for (int i = 0; i < 241; ++i) {
    if (scene.line.ranges_m[i] > 3.0f) {
      scene.first_back = i;
      break;
    }
  }
  for (int k = 0; k < 2; ++k) {
    const int i = scene.first_back + k;
    const double theta = scene.line.rad0_rad + i * kStep;
    const double r_front = 2.0 / std::cos(theta);
    const double r_back = scene.line.ranges_m[i];
    scene.line.ranges_m[i] = static_cast<float>(r_front + (r_back - r_front) * (k + 1) / 3.0);
  }
  return scene;
}

ScanFilterOptions angle_options(double a_f_deg) {
  ScanFilterOptions options;
  options.flying.method = FlyingMethod::kAngle;
  options.flying.max_angle_deg = a_f_deg;
  return options;
}

TEST(ScanFilter, AngleFilterRejectsMixedReturnsAndKeepsBothWallEdges) {
  const StepScene scene = step_scene();
  ASSERT_GT(scene.first_back, 100);
  std::vector<Verdict> verdicts;
  classify_returns(scene.line, angle_options(8.0), &verdicts);
  for (int i = 0; i < 241; ++i) {
    const bool mixed = i == scene.first_back || i == scene.first_back + 1;
    EXPECT_EQ(verdicts[i], mixed ? Verdict::kFlying : Verdict::kKept) << "beam " << i;
  }
}

TEST(ScanFilter, AngleFilterNeedsBothNeighboursAlongTheRay) {
  // One mixed return alone: the segments to its two neighbours (front and back wall) both
  // run along its ray, so it goes; the wall edges on either side have one neighbour across
  // the ray and stay.
  StepScene scene = step_scene();
  const int i = scene.first_back;
  scene.line.ranges_m[i + 1] = make_line({{{4.0, -6.0}, {4.0, 6.0}}}, 241, -30 * kDeg, kStep).ranges_m[i + 1];
  std::vector<Verdict> verdicts;
  classify_returns(scene.line, angle_options(8.0), &verdicts);
  EXPECT_EQ(verdicts[i], Verdict::kFlying);
  EXPECT_EQ(verdicts[i - 1], Verdict::kKept);
  EXPECT_EQ(verdicts[i + 1], Verdict::kKept);
}

TEST(ScanFilter, AngleFilterKeepsGroundAtGrazingIncidenceAboveTheThreshold) {
  // Ground 1.7 m below the sensor seen out to 10 m: the shallowest incidence is
  // asin(1.7 / 10) = 9.8 degrees, above A_f = 8 degrees.
  const std::vector<Segment> ground = {{{0.0, -1.7}, {9.85, -1.7}}};
  const ScanLine line = make_line(ground, 400, -80 * kDeg, kStep);
  std::vector<Verdict> verdicts;
  classify_returns(line, angle_options(8.0), &verdicts);
  int returns = 0;
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    if (line.ranges_m[i] == 0.0f) continue;
    ++returns;
    EXPECT_EQ(verdicts[i], Verdict::kKept) << "beam " << i << " at " << line.ranges_m[i] << " m";
  }
  EXPECT_GT(returns, 250);
  // With A_f above the incidence the far ground goes, which is why A_f must stay below it.
  classify_returns(line, angle_options(12.0), &verdicts);
  int far_rejected = 0;
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    if (line.ranges_m[i] > 8.5f && verdicts[i] == Verdict::kFlying) ++far_rejected;
  }
  EXPECT_GT(far_rejected, 5);
}

TEST(ScanFilter, RangeDeltaFilterRejectsMixedReturnsAndTheFrontEdge) {
  const StepScene scene = step_scene();
  ScanFilterOptions options;
  options.flying.method = FlyingMethod::kRangeDelta;
  options.flying.max_range_delta_m = 0.1;
  std::vector<Verdict> verdicts;
  classify_returns(scene.line, options, &verdicts);
  const int e = scene.first_back;
  EXPECT_EQ(verdicts[e], Verdict::kFlying);
  EXPECT_EQ(verdicts[e + 1], Verdict::kFlying);
  // Eq. 2.1 cannot tell the last front-wall return from a mixed one: its range jumps to the
  // neighbour behind it.
  EXPECT_EQ(verdicts[e - 1], Verdict::kFlying);
  EXPECT_EQ(verdicts[e - 5], Verdict::kKept);
  EXPECT_EQ(verdicts[e + 5], Verdict::kKept);
}

TEST(ScanFilter, RangeLimitsAndNoReturn) {
  ScanLine line = make_line({{{1.0, -5.0}, {1.0, 5.0}}}, 11, -5 * kDeg, 1 * kDeg);
  line.ranges_m[2] = 0.0f;    // no return
  line.ranges_m[3] = 0.2f;    // under min_range_m
  line.ranges_m[4] = 31.0f;   // beyond max_range_m
  ScanFilterOptions options;
  options.flying.method = FlyingMethod::kOff;
  std::vector<Verdict> verdicts;
  classify_returns(line, options, &verdicts);
  EXPECT_EQ(verdicts[1], Verdict::kKept);
  EXPECT_EQ(verdicts[2], Verdict::kNoReturn);
  EXPECT_EQ(verdicts[3], Verdict::kMinRange);
  EXPECT_EQ(verdicts[4], Verdict::kNoReturn);
  std::vector<float> free_ranges;
  apply_verdicts(line, verdicts, options, &free_ranges);
  EXPECT_FLOAT_EQ(free_ranges[1], line.ranges_m[1]);
  EXPECT_EQ(free_ranges[3], options.rejected_range_m);
  EXPECT_EQ(free_ranges[4], 31.0f) << "a no-return keeps its own out-of-range value";
}

TEST(ScanFilter, SelfBoxesContainOnlyTheirInside) {
  BodyBox box;
  box.center_B = {0.0, 0.13, -0.5};
  box.size = {0.2, 0.1, 0.4};
  box.R_BBox = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<BodyBox> boxes = {box};
  EXPECT_TRUE(inside_any(boxes, {0.0, 0.13, -0.5}));
  EXPECT_TRUE(inside_any(boxes, {0.04, 0.22, -0.65}));   // rotated: 0.1 across x, 0.2 along y
  EXPECT_FALSE(inside_any(boxes, {0.08, 0.13, -0.5}));
  EXPECT_FALSE(inside_any(boxes, {0.0, 0.13, -0.75}));
}

TEST(ScanFilter, ValidateRejectsImpossibleLines) {
  const ScanFilterOptions options;
  const ScanLine good = make_line({{{1.0, -5.0}, {1.0, 5.0}}}, 11, -5 * kDeg, 1 * kDeg);
  EXPECT_NO_THROW(validate(good, options));
  auto expect_invalid = [&](ScanLine line, const std::string& needle) {
    try {
      validate(line, options);
      ADD_FAILURE() << "accepted a line that should fail with '" << needle << "'";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  ScanLine bad = good;
  bad.ranges_m[4] = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(bad, "ranges[4] is NaN");
  bad = good;
  bad.ranges_m[6] = -1.0f;
  expect_invalid(bad, "ranges[6] is negative");
  bad = good;
  bad.ranges_m[0] = std::numeric_limits<float>::infinity();
  expect_invalid(bad, "ranges[0]");
  bad = good;
  bad.intensities = {1.0f, 2.0f};
  expect_invalid(bad, "nintensities");
  bad = good;
  bad.radstep_rad = 0.0f;
  expect_invalid(bad, "radstep");
  bad = good;
  bad.ranges_m.resize(2);
  expect_invalid(bad, "nranges");
  bad = good;
  bad.utime_end = 0;
  expect_invalid(bad, "utime");
}

}  // namespace
}  // namespace foothold::lidar_filter
