// Cutting convex pieces where the cloud shows a crack below them (crack_split.hpp), on the
// lab course's geometry: cinder block tops 0.28 m up, 4.5 cm cracks, seen from the robot's
// side so that only the crack's far wall has returns.
#include <gtest/gtest.h>

#include <algorithm>

#include "foothold/terrain_segmentation/crack_split.hpp"

namespace foothold::terrain_segmentation {
namespace {

constexpr float kTop = 0.28f;

void add_top(float x0, float x1, float y0, float y1, std::vector<Eigen::Vector3f>* points) {
  for (float x = x0; x <= x1 + 1e-4f; x += 0.01f)
    for (float y = y0; y <= y1 + 1e-4f; y += 0.01f) points->emplace_back(x, y, kTop);
}

// A wall facing -x at x, from the floor to just below the top.
void add_wall(float x, float y0, float y1, std::vector<Eigen::Vector3f>* points) {
  for (float z = 0.0f; z <= kTop - 0.01f; z += 0.01f)
    for (float y = y0; y <= y1 + 1e-4f; y += 0.01f) points->emplace_back(x, y, z);
}

// One region on the plane z = kTop whose only convex piece is the rectangle given.
PlanarRegion region_over(float x0, float x1, float y0, float y1) {
  PlanarRegion r;
  r.normal = Eigen::Vector3f::UnitZ();
  r.d = -kTop;
  r.convex_pieces = {{{x0, y0, kTop}, {x1, y0, kTop}, {x1, y1, kTop}, {x0, y1, kTop}}};
  return r;
}

struct Extent {
  float x_lo = 1e9f, x_hi = -1e9f;
};
Extent x_extent(const Polygon3& piece) {
  Extent e;
  for (const auto& p : piece) {
    e.x_lo = std::min(e.x_lo, p.x());
    e.x_hi = std::max(e.x_hi, p.x());
  }
  return e;
}

CrackOptions enabled() {
  CrackOptions o;
  o.enabled = true;
  return o;
}

TEST(CrackSplit, APieceOverTwoBlocksSplitsAtTheCrackBetweenThem) {
  // Row 7 ends at x 0.40, row 8 starts at 0.445; the sweep sees row 8's rear face.
  std::vector<Eigen::Vector3f> points;
  add_top(0.0f, 0.40f, -0.40f, 0.0f, &points);
  add_top(0.445f, 0.845f, -0.40f, 0.0f, &points);
  add_wall(0.445f, -0.40f, 0.0f, &points);
  std::vector<PlanarRegion> regions = {region_over(0.0f, 0.845f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(points, enabled(), 0.005, &regions), 1);
  ASSERT_EQ(regions[0].convex_pieces.size(), 2u);
  std::vector<Extent> e = {x_extent(regions[0].convex_pieces[0]), x_extent(regions[0].convex_pieces[1])};
  std::sort(e.begin(), e.end(), [](const Extent& a, const Extent& b) { return a.x_lo < b.x_lo; });
  // Neither piece reaches into the crack; each keeps its block (within the 1 cm margin).
  EXPECT_LE(e[0].x_hi, 0.40f + 1e-4f);
  EXPECT_GE(e[0].x_hi, 0.39f - 1e-4f);
  EXPECT_GE(e[1].x_lo, 0.445f + 0.01f - 1e-4f);
  EXPECT_LE(e[1].x_lo, 0.46f);
  EXPECT_NEAR(e[0].x_lo, 0.0f, 1e-5f);
  EXPECT_NEAR(e[1].x_hi, 0.845f, 1e-5f);
  for (const auto& piece : regions[0].convex_pieces)
    for (const auto& p : piece) EXPECT_NEAR(p.z(), kTop, 1e-5f) << "a cut vertex left the plane";
}

// What a walk's sweep shows of a 4 cm crack: the upper centimetres of both walls lie
// within the top's noise band and scatter up to 1.5 cm into the crack along slanted beams,
// and a few returns land in the middle. 2 cm stay open: still a crack.
TEST(CrackSplit, ACrackNarrowedByScatterAndStraysStillSplits) {
  std::vector<Eigen::Vector3f> points;
  add_top(0.0f, 0.40f, -0.40f, 0.0f, &points);
  add_top(0.44f, 0.84f, -0.40f, 0.0f, &points);
  add_wall(0.44f, -0.40f, 0.0f, &points);
  for (float y = -0.40f; y <= 1e-4f; y += 0.01f) {
    points.emplace_back(0.405f, y, kTop - 0.02f);  // the near edge's scatter
    points.emplace_back(0.41f, y, kTop - 0.02f);
    points.emplace_back(0.435f, y, kTop - 0.01f);  // the far wall's top centimetres
  }
  points.emplace_back(0.42f, -0.30f, kTop - 0.01f);  // strays
  points.emplace_back(0.423f, -0.12f, kTop);
  std::vector<PlanarRegion> regions = {region_over(0.0f, 0.84f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(points, enabled(), 0.005, &regions), 1);
  ASSERT_EQ(regions[0].convex_pieces.size(), 2u);
  for (const auto& piece : regions[0].convex_pieces) {
    const Extent e = x_extent(piece);
    EXPECT_TRUE(e.x_hi <= 0.411f || e.x_lo >= 0.434f) << "a piece reaches into the crack: " << e.x_lo << ".." << e.x_hi;
  }
}

// Fused stereo rounds a riser's top corner: a centimetre of top at the edge, then 2 cm
// where the fused surface dips 8 cm and more (the DRC peak seen from the ramp below). That
// is the top's own edge, not a crack: trimming it shrank the peak as terrain above the
// ramp, and a foot planned below it hit it.
TEST(CrackSplit, ARisersBlurJustInsideATopsEdgeIsNoCrack) {
  std::vector<Eigen::Vector3f> points;
  add_top(0.0f, 0.01f, -0.40f, 0.0f, &points);
  add_top(0.03f, 0.40f, -0.40f, 0.0f, &points);
  for (float x = 0.012f; x <= 0.028f; x += 0.004f)  // the blurred corner, 9-20 cm down
    for (float y = -0.40f; y <= 1e-4f; y += 0.01f) points.emplace_back(x, y, kTop - 0.09f - 4.0f * x);
  std::vector<PlanarRegion> regions = {region_over(0.0f, 0.40f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(points, enabled(), 0.005, &regions), 0);
  ASSERT_EQ(regions[0].convex_pieces.size(), 1u);
  EXPECT_NEAR(x_extent(regions[0].convex_pieces[0]).x_lo, 0.0f, 1e-6f);
}

TEST(CrackSplit, APieceReachingOverACrackAtItsEdgeLosesTheOverhang) {
  // The region's outline runs 2 cm past its block's end over the crack.
  std::vector<Eigen::Vector3f> points;
  add_top(0.0f, 0.40f, -0.40f, 0.0f, &points);
  add_top(0.445f, 0.60f, -0.40f, 0.0f, &points);  // the next block, another region's
  add_wall(0.445f, -0.40f, 0.0f, &points);
  for (float x = 0.41f; x <= 0.44f; x += 0.01f)   // the crack's floor, seen at a steep angle
    for (float y = -0.40f; y <= 0.0f; y += 0.02f) points.emplace_back(x, y, 0.0f);
  std::vector<PlanarRegion> regions = {region_over(0.0f, 0.42f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(points, enabled(), 0.005, &regions), 1);
  ASSERT_EQ(regions[0].convex_pieces.size(), 1u);
  EXPECT_LE(x_extent(regions[0].convex_pieces[0]).x_hi, 0.40f + 1e-4f);
}

TEST(CrackSplit, SeamsAndRisersAreNotCracks) {
  // A 1 cm seam between pallets, seen into: the top stays one piece.
  std::vector<Eigen::Vector3f> seam;
  add_top(0.0f, 0.50f, -0.40f, 0.0f, &seam);
  add_top(0.51f, 1.0f, -0.40f, 0.0f, &seam);
  add_wall(0.51f, -0.40f, 0.0f, &seam);
  std::vector<PlanarRegion> regions = {region_over(0.0f, 1.0f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(seam, enabled(), 0.005, &regions), 0);
  EXPECT_EQ(regions[0].convex_pieces.size(), 1u);

  // A stair tread whose riser below the nose scatters 5 mm inside its outline: the tread
  // keeps its whole depth.
  std::vector<Eigen::Vector3f> stair;
  add_top(0.0f, 0.30f, -0.50f, 0.50f, &stair);
  for (float z = 0.0f; z <= kTop - 0.01f; z += 0.01f)
    for (float y = -0.50f; y <= 0.50f; y += 0.01f) stair.emplace_back(0.295f + 0.01f * ((static_cast<int>(y * 100) & 1) ? 1 : 0), y, z);
  regions = {region_over(0.0f, 0.30f, -0.50f, 0.50f)};
  EXPECT_EQ(split_pieces_at_cracks(stair, enabled(), 0.005, &regions), 0);
  EXPECT_NEAR(x_extent(regions[0].convex_pieces[0]).x_hi, 0.30f, 1e-6f);

  // Off, nothing is cut.
  std::vector<Eigen::Vector3f> crack;
  add_top(0.0f, 0.40f, -0.40f, 0.0f, &crack);
  add_top(0.445f, 0.845f, -0.40f, 0.0f, &crack);
  add_wall(0.445f, -0.40f, 0.0f, &crack);
  regions = {region_over(0.0f, 0.845f, -0.40f, 0.0f)};
  EXPECT_EQ(split_pieces_at_cracks(crack, CrackOptions{}, 0.005, &regions), 0);
}

}  // namespace
}  // namespace foothold::terrain_segmentation
