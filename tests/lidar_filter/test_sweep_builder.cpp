// Sweep accumulation: per-beam interpolation of spindle angle and body pose, half-turn
// sweeps, self-observation rejection and lines that cannot be placed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "foothold/common/config.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/lidar_filter/options.hpp"
#include "foothold/lidar_filter/sweep_builder.hpp"

namespace foothold::lidar_filter {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kBeams = 1081;
constexpr double kLinePeriod_s = 0.025;
const double kBeamInterval_s = 0.025 / 1440.0;

// The simulator's head chain (config/lidar_filter.yaml).
LaserExtrinsics head_chain() {
  return load_extrinsics(Config::load(config_path("lidar_filter.yaml")));
}

// A robot walking forward at 0.5 m/s while turning at 10 deg/s; the spindle at 30 rpm so
// that the motion within one line is large enough to matter.
struct Motion {
  double speed_m_s = 0.5;
  double yaw_rate_rad_s = 10 * kDeg;
  double spindle_rad_s = M_PI;  // 30 rpm
  Eigen::Isometry3d X_WB(double t_s) const {
    return make_isometry(speed_m_s * t_s, 0.0, 0.85, 0.0, 0.0, yaw_rate_rad_s * t_s);
  }
  double spindle(double t_s) const { return spindle_rad_s * t_s + 0.1; }
};

// Ranges that grow along the line, so every beam lands somewhere distinct.
ScanLine ramp_line(int64_t utime_end) {
  ScanLine line;
  line.utime_end = utime_end;
  line.rad0_rad = static_cast<float>(-135 * kDeg);
  line.radstep_rad = static_cast<float>(270 * kDeg / (kBeams - 1));
  for (int i = 0; i < kBeams; ++i) line.ranges_m.push_back(1.0f + 4.0f * i / (kBeams - 1));
  return line;
}

SweepOptions plain_options() {
  SweepOptions options;
  options.extrinsics = head_chain();
  options.filter.flying.method = FlyingMethod::kOff;
  options.filter.min_range_m = 0.1;
  return options;
}

struct Collected {
  std::vector<PointCloud> sweeps;
  std::vector<std::string> drops;
  std::vector<std::vector<Verdict>> verdicts;
  std::vector<std::vector<float>> free_ranges;
  SweepCallbacks callbacks() {
    SweepCallbacks c;
    c.on_line = [this](const ScanLine&, const LineResult& r) {
      verdicts.push_back(r.verdicts);
      free_ranges.push_back(r.free_ranges_m);
    };
    c.on_sweep = [this](PointCloud&& sweep) { sweeps.push_back(std::move(sweep)); };
    c.on_drop = [this](const ScanLine&, const std::string& reason) { drops.push_back(reason); };
    return c;
  }
};

int64_t us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)) + 1'000'000; }

// Feeds lines ending at k * 25 ms (k = 1..lines) with spindle samples at each line's start
// and end and poses at 1 kHz, in the order the MultiSense driver and the state estimator
// would publish them.
void feed(SweepBuilder& builder, const Motion& motion, int lines) {
  const double line_duration_s = kBeamInterval_s * (kBeams - 1);
  int pose_k = 0;
  for (int k = 1; k <= lines; ++k) {
    const double t_end = k * kLinePeriod_s;
    const double t_start = t_end - line_duration_s;
    for (; pose_k * 1e-3 <= t_end + 1e-3; ++pose_k) {
      builder.add_body_pose(us(pose_k * 1e-3), motion.X_WB(pose_k * 1e-3));
    }
    builder.add_spindle_angle(us(t_start), wrap_angle(motion.spindle(t_start)));
    builder.add_spindle_angle(us(t_end), wrap_angle(motion.spindle(t_end)));
    builder.add_line(ramp_line(us(t_end)));
  }
}

TEST(SweepBuilder, EveryBeamUsesTheTransformsAtItsOwnTime) {
  const Motion motion;
  Collected out;
  SweepBuilder builder(plain_options(), out.callbacks());
  feed(builder, motion, 1);
  builder.finish();
  ASSERT_EQ(out.sweeps.size(), 1u);
  const PointCloud& sweep = out.sweeps[0];
  ASSERT_EQ(sweep.size(), static_cast<std::size_t>(kBeams));
  const LaserExtrinsics chain = head_chain();
  const ScanLine line = ramp_line(us(kLinePeriod_s));
  double worst_m = 0.0, worst_end_time_m = 0.0;
  for (int i = 0; i < kBeams; ++i) {
    const double t = kLinePeriod_s - kBeamInterval_s * (kBeams - 1 - i);
    const double theta = line.rad0_rad + i * line.radstep_rad;
    const Eigen::Vector3d p_L = line.ranges_m[i] * Eigen::Vector3d(std::cos(theta), std::sin(theta), 0);
    const Eigen::Vector3d truth = motion.X_WB(t) * chain.X_BL(motion.spindle(t)) * p_L;
    const Eigen::Vector3d at_end =
        motion.X_WB(kLinePeriod_s) * chain.X_BL(motion.spindle(kLinePeriod_s)) * p_L;
    worst_m = std::max(worst_m, (sweep.points[i].cast<double>() - truth).norm());
    worst_end_time_m = std::max(worst_end_time_m, (at_end - truth).norm());
  }
  EXPECT_LT(worst_m, 1e-4);
  // Placing every beam at the line's end time would be centimetres off.
  EXPECT_GT(worst_end_time_m, 0.05);
}

TEST(SweepBuilder, OneSweepPerHalfSpindleRevolution) {
  const Motion motion;  // pi rad/s from 0.1 rad: half turns complete at 0.968 s and 1.968 s
  Collected out;
  SweepBuilder builder(plain_options(), out.callbacks());
  feed(builder, motion, 100);
  EXPECT_EQ(out.sweeps.size(), 2u);
  builder.finish();
  ASSERT_EQ(out.sweeps.size(), 3u);
  // Lines end at k * 25 ms: 1..38, 39..78 and 79..100.
  EXPECT_EQ(out.sweeps[0].size(), 38u * kBeams);
  EXPECT_EQ(out.sweeps[1].size(), 40u * kBeams);
  EXPECT_EQ(out.sweeps[2].size(), 22u * kBeams);
  EXPECT_EQ(out.sweeps[0].frame_id, "local");
  EXPECT_TRUE(out.drops.empty());
}

TEST(SweepBuilder, WaitsForTransformsThatArriveAfterTheLine) {
  Collected out;
  SweepBuilder builder(plain_options(), out.callbacks());
  const Motion motion;
  const double t_end = kLinePeriod_s, t_start = t_end - kBeamInterval_s * (kBeams - 1);
  builder.add_body_pose(us(0.0), motion.X_WB(0.0));
  builder.add_spindle_angle(us(t_start), motion.spindle(t_start));
  builder.add_line(ramp_line(us(t_end)));
  EXPECT_EQ(builder.waiting_lines(), 1u);
  builder.add_spindle_angle(us(t_end), motion.spindle(t_end));
  EXPECT_EQ(builder.waiting_lines(), 1u) << "the pose at the line's end is still missing";
  builder.add_body_pose(us(t_end + 0.001), motion.X_WB(t_end + 0.001));
  EXPECT_EQ(builder.waiting_lines(), 0u);
  EXPECT_EQ(out.verdicts.size(), 1u);
  EXPECT_TRUE(out.drops.empty());
}

TEST(SweepBuilder, DropsLinesWhoseTransformsAreMissing) {
  Collected out;
  SweepBuilder builder(plain_options(), out.callbacks());
  // No pose ever arrives: the line is dropped once the spindle stream is max_wait_s past it.
  builder.add_spindle_angle(us(0.0), 0.0);
  builder.add_line(ramp_line(us(kLinePeriod_s)));
  builder.add_spindle_angle(us(0.1), 0.1);
  EXPECT_TRUE(out.drops.empty());
  builder.add_spindle_angle(us(0.4), 0.4);
  ASSERT_EQ(out.drops.size(), 1u);
  EXPECT_NE(out.drops[0].find("missing transforms: no body pose"), std::string::npos) << out.drops[0];

  // A line that starts before the oldest transform can never be placed.
  builder.add_body_pose(us(0.39), Eigen::Isometry3d::Identity());
  builder.add_line(ramp_line(us(0.4)));
  ASSERT_EQ(out.drops.size(), 2u);
  EXPECT_NE(out.drops[1].find("before the oldest body pose"), std::string::npos) << out.drops[1];
  EXPECT_TRUE(out.verdicts.empty());
}

TEST(SweepBuilder, RejectsTimeGoingBackwards) {
  Collected out;
  SweepBuilder builder(plain_options(), out.callbacks());
  builder.add_spindle_angle(us(0.5), 0.0);
  EXPECT_THROW(builder.add_spindle_angle(us(0.4), 0.0), InvalidInput);
  builder.add_body_pose(us(0.5), Eigen::Isometry3d::Identity());
  EXPECT_THROW(builder.add_body_pose(us(0.5), Eigen::Isometry3d::Identity()), InvalidInput);
  builder.add_line(ramp_line(us(0.45)));
  EXPECT_THROW(builder.add_line(ramp_line(us(0.44))), InvalidInput);
  EXPECT_THROW(builder.add_spindle_angle(us(0.6), std::nan("")), InvalidInput);
}

TEST(SweepBuilder, SelfObservationsAreRejectedAndKeptOnlyOnRequest) {
  // The laser at the body origin looking along +x; a body box 1.2 .. 1.8 m ahead.
  SweepOptions options;
  options.filter.flying.method = FlyingMethod::kOff;
  BodyBox box;
  box.center_B = {1.5, 0.0, 0.0};
  box.size = {0.6, 0.6, 0.6};
  options.filter.self_boxes = {box};
  for (bool keep : {false, true}) {
    options.keep_rejected = keep;
    Collected out;
    SweepBuilder builder(options, out.callbacks());
    ScanLine line;
    line.utime_end = us(0.02);
    line.rad0_rad = static_cast<float>(-1 * kDeg);
    line.radstep_rad = static_cast<float>(1 * kDeg);
    line.ranges_m = {1.5f, 1.5f, 3.0f};  // beam 0 and 1 inside the box, beam 2 beyond it
    builder.add_spindle_angle(us(0.0), 0.0);
    builder.add_spindle_angle(us(0.03), 0.0);
    builder.add_body_pose(us(0.0), Eigen::Isometry3d::Identity());
    builder.add_body_pose(us(0.03), Eigen::Isometry3d::Identity());
    builder.add_line(line);
    builder.finish();
    ASSERT_EQ(out.verdicts.size(), 1u);
    EXPECT_EQ(out.verdicts[0][0], Verdict::kSelf);
    EXPECT_EQ(out.verdicts[0][1], Verdict::kSelf);
    EXPECT_EQ(out.verdicts[0][2], Verdict::kKept);
    EXPECT_EQ(out.free_ranges[0][0], options.filter.rejected_range_m);
    EXPECT_EQ(out.free_ranges[0][2], 3.0f);
    ASSERT_EQ(out.sweeps.size(), 1u);
    if (keep) {
      ASSERT_EQ(out.sweeps[0].size(), 3u);
      const std::vector<float>* rejected = out.sweeps[0].channel("rejected");
      ASSERT_NE(rejected, nullptr);
      EXPECT_EQ((*rejected)[0], 1.0f);
      EXPECT_EQ((*rejected)[2], 0.0f);
    } else {
      ASSERT_EQ(out.sweeps[0].size(), 1u);
      EXPECT_NEAR(out.sweeps[0].points[0].x(), 3.0f, 1e-3);
    }
  }
}

TEST(SweepBuilder, LabelsTravelWithTheirBeams) {
  SweepOptions options = plain_options();
  options.keep_rejected = true;
  Collected out;
  SweepBuilder builder(options, out.callbacks());
  builder.add_spindle_angle(us(0.0), 0.0);
  builder.add_spindle_angle(us(0.03), 0.0);
  builder.add_body_pose(us(0.0), Eigen::Isometry3d::Identity());
  builder.add_body_pose(us(0.03), Eigen::Isometry3d::Identity());
  ScanLine line = ramp_line(us(0.025));
  line.ranges_m[10] = 0.0f;  // no return: not in the sweep
  std::vector<int8_t> labels(kBeams, 0);
  labels[10] = 3;
  labels[11] = 1;
  builder.add_line(line, labels);
  EXPECT_THROW(builder.add_line(ramp_line(us(0.026)), std::vector<int8_t>(5, 0)), InvalidInput);
  builder.finish();
  ASSERT_EQ(out.sweeps.size(), 1u);
  const std::vector<float>* label = out.sweeps[0].channel("label");
  ASSERT_NE(label, nullptr);
  ASSERT_EQ(label->size(), static_cast<std::size_t>(kBeams - 1));
  EXPECT_EQ((*label)[10], 1.0f) << "beam 11 is the 11th return";
}

TEST(LidarFilterConfig, ShippedConfigLoadsAndMatchesTheSimulatorsHead) {
  const SweepOptions options = load_options(Config::load(config_path("lidar_filter.yaml")));
  EXPECT_EQ(options.filter.flying.method, FlyingMethod::kAngle);
  EXPECT_EQ(options.filter.self_boxes.size(), 6u);
  const std::string sim_config = config_path("multisense_sim.yaml");
  if (!std::ifstream(sim_config).good()) GTEST_SKIP() << sim_config << " does not exist yet";
  const LaserExtrinsics sim = load_extrinsics(Config::load(sim_config));
  EXPECT_TRUE(sim.X_BH.isApprox(options.extrinsics.X_BH, 1e-9)) << "head.pelvis_to_head differs";
  EXPECT_TRUE(sim.X_HP.isApprox(options.extrinsics.X_HP, 1e-9)) << "head.head_to_pre_spindle differs";
  EXPECT_TRUE(sim.X_SL.isApprox(options.extrinsics.X_SL, 1e-9)) << "head.spindle_to_laser differs";
}

// The stereo walk pitches the neck through a MultiSense overlay that lidar-filter reads as
// --sensor-config: the neck must move and the spindle and laser stay where the filter's own
// file puts them.
TEST(LidarFilterConfig, TheStereoOverlayPitchesOnlyTheNeck) {
  const LaserExtrinsics own = load_options(Config::load(config_path("lidar_filter.yaml"))).extrinsics;
  const LaserExtrinsics stereo =
      load_extrinsics(Config::load(config_path("walking/multisense_stereo.yaml")), own);
  const double pitch_deg =
      std::acos(std::clamp((own.X_BH.linear().transpose() * stereo.X_BH.linear()).trace() * 0.5 - 0.5, -1.0, 1.0)) *
      180.0 / M_PI;
  EXPECT_NEAR(pitch_deg, 25.0, 1e-6) << "the overlay turns the head by 25 deg more (65 deg)";
  EXPECT_TRUE(stereo.X_BH.translation().isApprox(own.X_BH.translation(), 1e-12));
  EXPECT_TRUE(stereo.X_HP.isApprox(own.X_HP, 1e-12)) << "head.head_to_pre_spindle was reset";
  EXPECT_TRUE(stereo.X_SL.isApprox(own.X_SL, 1e-12)) << "head.spindle_to_laser was reset";
}

TEST(LidarFilterConfig, BadValuesNameTheKey) {
  try {
    load_options(Config::parse("filter:\n  max_angle_deg: -3\n", "bad.yaml"));
    FAIL() << "accepted a negative angle";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("filter.max_angle_deg"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_options(Config::parse("filter:\n  flying_method: magic\n", "bad.yaml")), ConfigError);
  EXPECT_THROW(load_options(Config::parse("filter:\n  self_boxes:\n    - {size: [0.1, -1, 0.1]}\n", "bad.yaml")),
               ConfigError);
}

}  // namespace
}  // namespace foothold::lidar_filter
