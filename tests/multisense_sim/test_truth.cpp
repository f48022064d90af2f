// Ground truth surfaces, their rectangles and JSON, and the sensor configuration file.
#include "foothold/multisense_sim/truth.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;
using Eigen::Vector3d;

namespace {

double signed_area_from_above(const std::vector<Vector3d>& hull) {
  double a = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector3d& p = hull[i];
    const Vector3d& q = hull[(i + 1) % hull.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

}  // namespace

TEST(SimConfig, ShippedFileMatchesTheDefaults) {
  const fm::SimOptions d = fm::SimOptions::defaults();
  const fm::SimOptions c = fm::SimOptions::from_config(
      foothold::Config::load(std::string(FOOTHOLD_SOURCE_DIR) + "/config/multisense_sim.yaml"));
  EXPECT_EQ(c.lidar.beams, 1081);
  EXPECT_DOUBLE_EQ(c.lidar.arc_deg, 270);
  EXPECT_DOUBLE_EQ(c.lidar.line_rate_hz, 40);
  EXPECT_DOUBLE_EQ(c.lidar.max_range_m, 30);
  EXPECT_DOUBLE_EQ(c.lidar.spindle_rpm, 5);
  EXPECT_EQ(c.stereo.width, 1024);
  EXPECT_EQ(c.stereo.height, 544);
  EXPECT_DOUBLE_EQ(c.stereo.baseline_m, 0.07);
  EXPECT_DOUBLE_EQ(c.stereo.rate_hz, 15);
  EXPECT_DOUBLE_EQ(c.robot.pelvis_height_m, 0.85);
  EXPECT_TRUE(c.robot.X_PH.isApprox(d.robot.X_PH, 1e-12));
  EXPECT_TRUE(c.robot.X_HS0.isApprox(d.robot.X_HS0, 1e-12));
  EXPECT_TRUE(c.robot.X_S1L.isApprox(d.robot.X_S1L, 1e-12));
  EXPECT_TRUE(c.robot.X_HC.isApprox(d.robot.X_HC, 1e-12));
  ASSERT_EQ(c.robot.self_boxes.size(), d.robot.self_boxes.size());
  for (std::size_t i = 0; i < d.robot.self_boxes.size(); ++i) {
    EXPECT_TRUE(c.robot.self_boxes[i].X_PB.isApprox(d.robot.self_boxes[i].X_PB, 1e-12)) << i;
    EXPECT_TRUE(c.robot.self_boxes[i].size.isApprox(d.robot.self_boxes[i].size, 1e-12)) << i;
  }
  // The beam timing the spec implies: 1440 beam slots per 25 ms mirror turn.
  EXPECT_NEAR(c.lidar.beam_period_s(), 0.025 / 1440, 1e-15);
  EXPECT_NEAR(c.lidar.line_duration_s(), 0.01875, 1e-12);
}

TEST(SimConfig, FrameChainPutsTheSensorsWhereTheyBelong) {
  const fm::SimOptions o = fm::SimOptions::defaults();
  const Eigen::Isometry3d X_WP = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.85));
  const Eigen::Isometry3d X_WC = fm::left_camera_from_pelvis(o.robot, X_WP);
  // The camera looks forward and down (40 degrees), left of the head's centre, about 1.5 m up.
  EXPECT_NEAR(std::asin(-X_WC.linear().col(2).z()) * 180 / M_PI, 40.0, 1e-9);
  EXPECT_GT(X_WC.linear().col(2).x(), 0.7);
  EXPECT_NEAR(X_WC.linear().col(0).y(), -1.0, 1e-9);  // image x = robot right
  EXPECT_GT(X_WC.translation().z(), 1.4);
  EXPECT_GT(X_WC.translation().y(), 0.0);
}

TEST(SimConfig, BadValuesNameFileLineAndKey) {
  try {
    fm::SimOptions::from_config(foothold::Config::parse("lidar:\n  beams: 1081\n  max_range_m: -3\n", "ms.yaml"));
    FAIL() << "no error";
  } catch (const foothold::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ms.yaml:3"), std::string::npos) << what;
    EXPECT_NE(what.find("lidar.max_range_m"), std::string::npos) << what;
  }
  EXPECT_THROW(fm::SimOptions::from_config(foothold::Config::parse("camera:\n  fx_px: .nan\n", "ms.yaml")),
               foothold::ConfigError);
  EXPECT_THROW(fm::SimOptions::from_config(foothold::Config::parse("head:\n  pelvis_to_head: {xyz: [0, 0]}\n", "ms.yaml")),
               foothold::ConfigError);
}

TEST(Truth, WalkableSurfacesAreUpwardConvexAndCounterClockwise) {
  const ft::World world(ft::parse_course(
      "name: t\nboxes:\n"
      "  - {center: [1, 0, 0.07], size: [0.39, 0.4, 0.14]}\n"
      "  - {center: [1, 0, 0.21], size: [0.39, 0.4, 0.14]}\n"       // covers the first top
      "  - {center: [2, 0.5, 0.1], size: [0.39, 0.4, 0.14], rpy_deg: [15, 0, 30]}\n"
      "  - {center: [3, 0, 0.2], size: [0.39, 0.4, 0.14], rpy_deg: [0, 40, 0]}\n"  // too steep
      "start: [0, 0, 0]\ngoal: [4, 0]\n",
      "t.yaml"));
  const std::vector<fm::TruthSurface> s = fm::walkable_surfaces(world, 25);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].kind, "ground");
  EXPECT_EQ(s[1].box, 1);
  EXPECT_EQ(s[2].box, 2);
  for (const fm::TruthSurface& surface : s) {
    EXPECT_NEAR(surface.plane.head<3>().norm(), 1.0, 1e-12);
    EXPECT_GT(surface.plane.z(), 0.0);
    EXPECT_GT(signed_area_from_above(surface.hull), 0.0);
    for (const Vector3d& p : surface.hull) EXPECT_NEAR(surface.plane.head<3>().dot(p) + surface.plane[3], 0, 1e-12);
  }
  EXPECT_NEAR(std::acos(s[2].plane.z()) * 180 / M_PI, 15.0, 1e-9);

  // The rectangle of the yawed, rolled top is the block's 0.39 x 0.40 face.
  const fm::SurfaceRectangle r = fm::min_area_rectangle(s[2], Vector3d::UnitX());
  EXPECT_NEAR(std::min(r.size_x_m, r.size_y_m), 0.39, 1e-9);
  EXPECT_NEAR(std::max(r.size_x_m, r.size_y_m), 0.40, 1e-9);
  EXPECT_GT(r.X_WR.linear().col(0).x(), std::cos(45 * M_PI / 180));  // X closest to the stance's X
  EXPECT_NEAR((r.X_WR.linear().col(2) - s[2].plane.head<3>()).norm(), 0, 1e-12);
  EXPECT_GT(signed_area_from_above(r.corners), 0.0);
}

TEST(Truth, JsonListsTheFacesASweepSaw) {
  const ft::World world(ft::load_course(std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/thesis_lab_course.yaml"));
  const fm::SimOptions o = fm::SimOptions::defaults();
  const Eigen::Isometry3d X_WP = fm::pelvis_from_stance(o.robot, fm::stance_on_course(world, o.robot, 0, 0, 0));
  std::vector<fm::TruthSurface> surfaces = fm::walkable_surfaces(world, 25);
  fm::count_returns(fm::simulate_sweep(world, o, X_WP, 1'000'000, 1), &surfaces);
  const nlohmann::json j = nlohmann::json::parse(fm::truth_json(surfaces, 20));
  ASSERT_TRUE(j.contains("surfaces"));
  int tops = 0, ground = 0;
  for (std::size_t i = 0; i < j["surfaces"].size(); ++i) {
    const auto& s = j["surfaces"][i];
    EXPECT_EQ(s["id"].get<int>(), static_cast<int>(i));
    EXPECT_EQ(s["plane"].size(), 4u);
    EXPECT_GE(s["hull"].size(), 3u);
    EXPECT_GE(s["num_points"].get<int>(), 20);
    tops += s["kind"] == "block_top";
    ground += s["kind"] == "ground";
  }
  EXPECT_EQ(ground, 1);
  // The first rows are in plain view; the far rows are partly hidden behind the climb.
  EXPECT_GT(tops, 15);
  EXPECT_LT(tops, static_cast<int>(surfaces.size()) - 1);
  // The top of the first row's block right ahead is seen densely.
  bool first_row_seen = false;
  for (const fm::TruthSurface& s : surfaces) {
    if (s.box >= 0 && s.box < 4) first_row_seen = first_row_seen || s.num_points > 200;
  }
  EXPECT_TRUE(first_row_seen);
}
