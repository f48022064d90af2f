// The lab course around rows 10-12 (thesis_lab_course.yaml): the pitched row 10, the uneven
// flat row 11 (tops at 0.28 and 0.14 m) and the rolled row 12, whose low sides meet row 11's
// tops at the same height; and the coplanar rows 7-8 with 4-5 cm cracks between their blocks.
// LIDAR sweeps from rows 9-10, as the walking stack segments them
// (config/walking/terrain_segmentation.yaml), measured against the course's true tops.
#include <gtest/gtest.h>

#include <foothold/common/config.hpp>
#include <foothold/common/terrain_course.hpp>

#include "foothold/terrain_segmentation/options_config.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"
#include "truth_metric.hpp"

namespace ts = foothold::terrain_segmentation;
namespace terrain = foothold::terrain;

namespace {

const terrain::World& lab_course() {
  static const terrain::World world(terrain::load_course(foothold::config_path("terrain/thesis_lab_course.yaml")));
  return world;
}

// The true top of the box whose top centre lies at (x, y), as a region with one piece.
ts::PlanarRegion region_on_top(double x, double y, const Eigen::Vector3f& shift = Eigen::Vector3f::Zero()) {
  for (const terrain::Face& face : lab_course().walkable_faces(25.0, 1.0)) {
    if (face.box < 0) continue;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& v : face.polygon_W) centre += v / static_cast<double>(face.polygon_W.size());
    if ((centre.head<2>() - Eigen::Vector2d(x, y)).norm() > 0.05) continue;
    ts::PlanarRegion region;
    region.normal = face.normal_W.cast<float>();
    ts::Polygon3 piece;
    for (const Eigen::Vector3d& v : face.polygon_W) piece.push_back(v.cast<float>() + shift);
    region.d = -region.normal.dot(piece[0]);
    region.rectangle_center = centre.cast<float>() + shift;
    region.convex_pieces.push_back(piece);
    return region;
  }
  ADD_FAILURE() << "no top at " << x << ", " << y;
  return {};
}

}  // namespace

// The metric itself: the true tops cover themselves and bleed nowhere; a flat top moved
// 8 cm onto the rolled block beside it bleeds over the 8 cm it moved (less the inset).
TEST(JunctionTruth, TheMetricSeesCoverageAndBleed) {
  const Eigen::Vector2d stance(4.67, 0.0);
  const std::vector<ts::PlanarRegion> truth = {region_on_top(5.055, 0.2), region_on_top(5.445, 0.2)};
  const ts::TruthFigures exact = ts::measure_against_truth(lab_course(), truth, {}, stance);
  int row_11 = 0;
  for (const ts::TopCoverage& top : exact.tops) {
    if (std::abs(top.centre_W.x() - 5.055) < 0.01 && std::abs(top.centre_W.y() - 0.2) < 0.01) {
      ++row_11;
      EXPECT_GT(top.covered_m2, 0.97 * top.area_m2);
    }
  }
  EXPECT_EQ(row_11, 1);
  EXPECT_LT(exact.bleed_m2, 0.002);  // cells along shared edges only

  const std::vector<ts::PlanarRegion> moved = {region_on_top(5.055, 0.2, Eigen::Vector3f(0.08f, 0, 0))};
  const ts::TruthFigures bleeding = ts::measure_against_truth(lab_course(), moved, {}, stance);
  // 6 cm (8 less the 2 cm inset) by 36 cm of the rolled block, tilted 15 deg from the piece.
  EXPECT_NEAR(bleeding.bleed_m2, 0.06 * 0.36, 0.004);
}

// A piece over rows 7 and 8 of one column lies over the 4 cm crack between them: 4 cm by the
// 36 cm of it at least 2 cm inside the piece. The true tops lie over none.
TEST(JunctionTruth, TheMetricSeesAPieceOverACrack) {
  const Eigen::Vector2d stance(4.27, 0.0);
  const std::vector<ts::PlanarRegion> truth = {region_on_top(3.375, -0.225), region_on_top(3.805, -0.225)};
  const ts::TruthFigures exact = ts::measure_against_truth(lab_course(), truth, {}, stance);
  EXPECT_EQ(exact.pieces_over_hole, 0);
  EXPECT_EQ(exact.over_hole_m2, 0.0);

  ts::PlanarRegion bridge = truth[0];
  bridge.convex_pieces = {{Eigen::Vector3f(3.18f, -0.425f, 0.28f), Eigen::Vector3f(4.0f, -0.425f, 0.28f),
                           Eigen::Vector3f(4.0f, -0.025f, 0.28f), Eigen::Vector3f(3.18f, -0.025f, 0.28f)}};
  const ts::TruthFigures bridged = ts::measure_against_truth(lab_course(), {bridge}, {}, stance);
  EXPECT_EQ(bridged.pieces_over_hole, 1);
  EXPECT_NEAR(bridged.over_hole_m2, 0.04 * 0.36, 0.001);
}

// Seen from row 10 the row-11 tops have 500 to 1000 returns each. With the points' own
// normals in growing's test and 1 cm normal inliers (the defaults, and the walking overlay
// before session 9), two of the four came out with no region at all from each of these
// stances (and the y = +0.2 stack in pieces from others). The walking overlay now has the
// two settings the sweeps' noise needs (normals.inlier_m 0.02, grow.smooth_normals).
TEST(JunctionTruth, Row11TopsAreCoveredFromRow10) {
  const ts::SegmentationOptions options =
      ts::options_from_config(foothold::Config::load(foothold::config_path("walking/terrain_segmentation.yaml")));
  for (const Eigen::Vector2d& stance : {Eigen::Vector2d(4.67, 0.0), Eigen::Vector2d(4.70, -0.2)}) {
    const ts::SimulatedSweep sweep = ts::simulate_lidar_sweep(lab_course(), stance.x(), stance.y(), 0.0, 11);
    const ts::SegmentationResult result = ts::segment_terrain(sweep.points_W, options, Eigen::Vector3f::UnitZ(),
                                                              sweep.X_WS.cast<float>(), sweep.viewpoint_W);
    const ts::TruthFigures figures = ts::measure_against_truth(lab_course(), result.regions, sweep.points_W, stance);
    int checked = 0;
    for (const ts::TopCoverage& top : figures.tops) {
      if (top.centre_W.x() < 4.86 || top.centre_W.x() > 5.25 || top.points < 300) continue;
      ++checked;
      // LIDAR edges lie 1 to 2 cm inside the true ones: a whole top is ~80-90 % covered.
      EXPECT_GE(top.covered_m2, 0.7 * top.area_m2)
          << "stance " << stance.transpose() << ": row-11 top at " << top.centre_W.transpose() << " ("
          << top.points << " returns) " << 100.0 * top.covered_m2 / top.area_m2 << " % covered";
    }
    EXPECT_EQ(checked, 4) << "stance " << stance.transpose();
  }
}

// The coplanar rows 7-8 seen from rows 9-10, a metre behind the robot: with whole tops
// (smooth normals) each column grew across the row 7-8 crack, whose wall shows only 5-6 cm
// deep from there, too little for the crack cut at 8 cm, and its pieces reached 120-430 cm2
// over the cracks. The overlay's links over the surface only (grow.max_gap_m) and 5 cm cracks
// (polygons.cracks.min_depth_m) keep every crack cut. Both halves are checked, so the test
// shows it is the two settings that cut them.
TEST(JunctionTruth, CracksOfRows7And8StayCutFromBehind) {
  const ts::SegmentationOptions overlay =
      ts::options_from_config(foothold::Config::load(foothold::config_path("walking/terrain_segmentation.yaml")));
  ASSERT_GT(overlay.grow.max_gap_m, 0.0);
  ts::SegmentationOptions bridging = overlay;
  bridging.grow.max_gap_m = 0.0;
  bridging.polygons.cracks.min_depth_m = 0.08;
  // Piece area over a hole in rows 7-9 (x 3.18 .. 4.47 m), m2.
  const auto over_cracks = [](const ts::SegmentationOptions& options, const ts::SimulatedSweep& sweep,
                              const Eigen::Vector2d& stance) {
    const ts::SegmentationResult result = ts::segment_terrain(sweep.points_W, options, Eigen::Vector3f::UnitZ(),
                                                              sweep.X_WS.cast<float>(), sweep.viewpoint_W);
    const ts::TruthFigures figures = ts::measure_against_truth(lab_course(), result.regions, {}, stance);
    double area = 0;
    for (const ts::RegionBleed& region : figures.regions) {
      if (!region.ground && region.centre.x() > 3.18f && region.centre.x() < 4.47f) area += region.over_hole_m2;
    }
    return area;
  };
  for (const Eigen::Vector2d& stance : {Eigen::Vector2d(4.27, 0.0), Eigen::Vector2d(4.5, 0.0), Eigen::Vector2d(4.70, -0.2)}) {
    const ts::SimulatedSweep sweep = ts::simulate_lidar_sweep(lab_course(), stance.x(), stance.y(), 0.0, 11);
    EXPECT_GT(over_cracks(bridging, sweep, stance), 0.03) << "stance " << stance.transpose();
    // A bridged crack is 120-430 cm2 here; pieces' inset edges over a block's side or the
    // crack's ends add up to 32 cm2 (4.70, -0.2).
    EXPECT_LT(over_cracks(overlay, sweep, stance), 0.005) << "stance " << stance.transpose();
  }
}
