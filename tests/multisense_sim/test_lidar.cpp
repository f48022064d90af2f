// The spinning LIDAR against the MultiSense SL / Hokuyo UTM-30LX spec: beam geometry and
// per-beam timing, flying points only at depth edges, noise statistics, self-observation.
#include "foothold/multisense_sim/lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180.0;

ft::Course flat_course() {
  ft::Course c;
  c.name = "flat";
  c.goal_x = 5;
  return c;
}

ft::Course blocks_course() {
  // A climb of stacked blocks ahead of the robot: plenty of depth edges.
  return ft::parse_course(
      "name: blocks\nboxes:\n"
      "  - {center: [1.2, 0, 0.07], size: [0.39, 1.6, 0.14]}\n"
      "  - {center: [1.6, 0, 0.14], size: [0.39, 1.6, 0.28]}\n"
      "  - {center: [2.0, -0.4, 0.21], size: [0.39, 0.4, 0.42]}\n"
      "  - {center: [2.0, 0.4, 0.25], size: [0.39, 0.4, 0.14], rpy_deg: [0, 15, 0]}\n"
      "start: [0, 0, 0]\ngoal: [3, 0]\n",
      "blocks.yaml");
}

fm::LidarOptions ideal(fm::LidarOptions o) {
  o.range_sigma_near_m = o.range_sigma_far_m = 0.0;
  o.flying_points = false;
  o.dropouts = false;
  o.self_observation = false;
  return o;
}

// Spindle angle of beam i per the spec: beams 25 ms / 1440 apart, the last one at the line's
// end, the spindle turning at rate_rad_s.
double beam_spindle_angle(const fm::ScanLine& line, int i, double rate_rad_s) {
  const double beam_period_s = 0.025 / 1440.0;
  return line.spindle_end_rad - rate_rad_s * (1080 - i) * beam_period_s;
}

Eigen::Isometry3d robot_pelvis(const ft::World& world, const fm::SimOptions& o) {
  return fm::pelvis_from_stance(o.robot, fm::stance_on_course(world, o.robot, 0, 0, 0));
}

}  // namespace

TEST(Lidar, BeamGeometryAndTimingMatchTheSpec) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar = ideal(o.lidar);
  fm::LidarSimulator lidar(world, o.robot, o.lidar, 1);
  const Eigen::Isometry3d X_WP = robot_pelvis(world, o);
  // 60 rpm: the spindle turns 6.75 degrees during one line, so a line simulated at one angle
  // would miss the points below by centimetres.
  const double rate = 2 * M_PI;
  fm::ScanLine line;
  lidar.simulate_line(5'000'000, 0.3, rate, X_WP, X_WP, &line);
  ASSERT_EQ(line.ranges.size(), 1081u);
  EXPECT_EQ(line.utime, 5'000'000);
  EXPECT_EQ(line.utime_start, 5'000'000 - 18'750);  // 1080 beams of 17.36 us
  EXPECT_NEAR(line.rad0, -135 * kDeg, 1e-12);
  EXPECT_NEAR(line.radstep, 0.25 * kDeg, 1e-12);
  EXPECT_NEAR(line.spindle_start_rad, 0.3 - rate * 0.01875, 1e-12);
  int returns = 0;
  for (int i = 0; i < 1081; ++i) {
    if (line.labels[i] == fm::kNone) continue;
    ++returns;
    const Eigen::Isometry3d X_WL = lidar.laser_pose(X_WP, beam_spindle_angle(line, i, rate));
    const double theta = -135 * kDeg + i * 0.25 * kDeg;
    const Vector3d dir = X_WL.linear() * Vector3d(std::cos(theta), std::sin(theta), 0);
    // Analytic ground intersection along that beam.
    const double r = -X_WL.translation().z() / dir.z();
    ASSERT_GT(r, 0.0);
    EXPECT_NEAR(line.ranges[i], r, 1e-4 * r) << i;
    EXPECT_NEAR((line.points_W[i].cast<double>() - (X_WL.translation() + r * dir)).norm(), 0, 1e-4 * r) << i;
    EXPECT_NEAR(line.points_W[i].z(), 0.0, 1e-5);
    EXPECT_GT(line.intensities[i], 0.0f);
  }
  EXPECT_GT(returns, 300);
}

TEST(Lidar, SweepIsHalfARevolutionAtTheCommandedRate) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  const std::vector<fm::ScanLine> sweep = fm::simulate_sweep(world, o, robot_pelvis(world, o), 1'000'000, 4);
  ASSERT_EQ(sweep.size(), 240u);  // 180 degrees at 5 rpm = 6 s of 40 Hz lines
  for (std::size_t k = 1; k < sweep.size(); ++k) {
    EXPECT_EQ(sweep[k].utime - sweep[k - 1].utime, 25'000);
    const double step = std::remainder(sweep[k].spindle_end_rad - sweep[k - 1].spindle_end_rad, 2 * M_PI);
    EXPECT_NEAR(step, 5.0 / 60.0 * 2 * M_PI * 0.025, 1e-9);
  }
  const double covered = std::remainder(sweep.back().spindle_end_rad - sweep.front().spindle_start_rad, 2 * M_PI);
  EXPECT_GE(std::abs(covered) + 1e-9, M_PI - 0.02);
}

TEST(Lidar, NoFlyingPointsWithoutDepthEdges) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar.self_observation = false;
  const std::vector<fm::ScanLine> sweep = fm::simulate_sweep(world, o, robot_pelvis(world, o), 1'000'000, 5);
  int flying = 0, surface = 0;
  for (const fm::ScanLine& line : sweep) {
    for (int8_t l : line.labels) flying += l == fm::kFlying, surface += l == fm::kSurface;
  }
  EXPECT_EQ(flying, 0);
  EXPECT_GT(surface, 50000);
}

TEST(Lidar, FlyingPointsOnlyAtDepthEdgesAndBetweenTheSurfaces) {
  const ft::World world(blocks_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar.self_observation = false;
  o.lidar.dropouts = false;
  const Eigen::Isometry3d X_WP = robot_pelvis(world, o);
  const std::vector<fm::ScanLine> sweep = fm::simulate_sweep(world, o, X_WP, 1'000'000, 6);
  fm::LidarSimulator geometry(world, o.robot, o.lidar, 0);
  const double rate = o.lidar.spindle_rpm / 60 * 2 * M_PI;
  int flying = 0, returns = 0;
  for (const fm::ScanLine& line : sweep) {
    for (int i = 0; i < 1081; ++i) {
      if (line.labels[i] == fm::kNone) continue;
      ++returns;
      if (line.labels[i] != fm::kFlying) continue;
      ++flying;
      // Noise-free ranges over a cone twice the footprint around the beam.
      const Eigen::Isometry3d X_WL = geometry.laser_pose(X_WP, beam_spindle_angle(line, i, rate));
      const double theta = line.rad0 + i * line.radstep;
      double near = 1e9, far = -1e9;
      int near_box = -3, far_box = -3;
      for (int a = -2; a <= 2; ++a) {
        for (int b = -2; b <= 2; ++b) {
          const double fp = std::tan(o.lidar.footprint_deg * kDeg) * 0.5;
          const Vector3d d_L = Vector3d(std::cos(theta), std::sin(theta), 0) +
                               a * fp * Vector3d(-std::sin(theta), std::cos(theta), 0) + b * fp * Vector3d::UnitZ();
          ft::RayHit hit;
          if (world.raycast(X_WL.translation(), (X_WL.linear() * d_L).normalized(), 30, &hit)) {
            if (hit.range < near) near = hit.range, near_box = hit.box;
            if (hit.range > far) far = hit.range, far_box = hit.box;
          }
        }
      }
      // An occluding edge: two objects at clearly different ranges within the footprint.
      ASSERT_GT(far - near, o.lidar.min_depth_jump_m) << "flying point away from any depth edge";
      ASSERT_NE(near_box, far_box) << "flying point on one object";
      EXPECT_GT(line.ranges[i], near - 0.15);
      EXPECT_LT(line.ranges[i], far + 0.15);
    }
  }
  EXPECT_GT(flying, 50);
  // Edges are a small part of the view.
  EXPECT_LT(flying, returns / 20);
}

TEST(Lidar, RangeNoiseHasTheConfiguredSigma) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar.flying_points = false;
  o.lidar.dropouts = false;
  o.lidar.self_observation = false;
  const Eigen::Isometry3d X_WP = robot_pelvis(world, o);
  fm::LidarSimulator lidar(world, o.robot, o.lidar, 11);
  const double rate = o.lidar.spindle_rpm / 60 * 2 * M_PI;
  double sum_z = 0, sum_z2 = 0, near_sum2 = 0;
  int n = 0, near_n = 0;
  fm::ScanLine line;
  for (int k = 0; k < 240; ++k) {
    lidar.simulate_line(1'000'000 + k * 25'000, k * rate * 0.025, rate, X_WP, X_WP, &line);
    for (int i = 0; i < 1081; ++i) {
      if (line.labels[i] != fm::kSurface) continue;
      const Eigen::Isometry3d X_WL = lidar.laser_pose(X_WP, beam_spindle_angle(line, i, rate));
      const double theta = line.rad0 + i * line.radstep;
      const Vector3d dir = X_WL.linear() * Vector3d(std::cos(theta), std::sin(theta), 0);
      const double r_true = -X_WL.translation().z() / dir.z();
      const double sigma = 0.01 + 0.02 * std::min(1.0, r_true / 10.0);
      const double residual = line.ranges[i] - r_true;
      sum_z += residual / sigma;
      sum_z2 += (residual / sigma) * (residual / sigma);
      ++n;
      if (r_true < 2.0) near_sum2 += residual * residual, ++near_n;
    }
  }
  ASSERT_GT(n, 50000);
  ASSERT_GT(near_n, 5000);
  EXPECT_NEAR(sum_z / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum_z2 / n), 1.0, 0.03);
  // Within 2 m the spec's 1 cm grows to at most 1.4 cm.
  const double near_sigma = std::sqrt(near_sum2 / near_n);
  EXPECT_GT(near_sigma, 0.0095);
  EXPECT_LT(near_sigma, 0.0145);
}

TEST(Lidar, SeesItsOwnLegsLookingDown) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar.flying_points = false;
  const Eigen::Isometry3d X_WP = robot_pelvis(world, o);
  const std::vector<fm::ScanLine> sweep = fm::simulate_sweep(world, o, X_WP, 1'000'000, 7);
  int self = 0;
  for (const fm::ScanLine& line : sweep) {
    for (int i = 0; i < 1081; ++i) {
      if (line.labels[i] != fm::kSelf) continue;
      ++self;
      // On (within noise of) one of the leg boxes.
      const Vector3d p_P = X_WP.inverse() * line.points_W[i].cast<double>();
      bool on_leg = false;
      for (const fm::SelfBox& b : o.robot.self_boxes) {
        const Vector3d p_B = b.X_PB.inverse() * p_P;
        on_leg = on_leg || ((p_B.cwiseAbs() - 0.5 * b.size).maxCoeff() < 0.08);
      }
      EXPECT_TRUE(on_leg) << p_P.transpose();
    }
  }
  EXPECT_GT(self, 100);
  o.lidar.self_observation = false;
  for (const fm::ScanLine& line : fm::simulate_sweep(world, o, X_WP, 1'000'000, 7)) {
    for (int8_t l : line.labels) ASSERT_NE(l, fm::kSelf);
  }
}

TEST(Lidar, DropoutsAtTheConfiguredRate) {
  const ft::World world(flat_course());
  fm::SimOptions o = fm::SimOptions::defaults();
  o.lidar = ideal(o.lidar);
  o.lidar.dropouts = true;
  o.lidar.dropout_probability = 0.02;
  o.lidar.grazing_dropout_probability = 0.0;
  const Eigen::Isometry3d X_WP = robot_pelvis(world, o);
  fm::SimOptions reference = o;
  reference.lidar.dropouts = false;
  int dropped = 0, possible = 0;
  const auto with = fm::simulate_sweep(world, o, X_WP, 1'000'000, 8);
  const auto without = fm::simulate_sweep(world, reference, X_WP, 1'000'000, 8);
  for (std::size_t k = 0; k < with.size(); ++k) {
    for (int i = 0; i < 1081; ++i) {
      if (without[k].labels[i] == fm::kNone) continue;
      ++possible;
      dropped += with[k].labels[i] == fm::kNone;
    }
  }
  ASSERT_GT(possible, 50000);
  EXPECT_NEAR(double(dropped) / possible, 0.02, 0.003);
}
