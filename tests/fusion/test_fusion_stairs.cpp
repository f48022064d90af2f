// The fused treads of the stairs course's descending flight (issue 11): the robot walks the
// landing toward the first step down with the 55 deg neck the stereo mode used until
// session 7 (config/walking/multisense_stereo.yaml now has 65 deg) in
// `./foothold demo --stereo --terrain config/terrain/stairs.yaml`, on multisense-sim's stereo
// (all its error models) through stereo-filter's speckle filter, and each tread top of the
// whole-volume cloud (the STEREO_FUSED_CLOUD the stack segments) is compared with the part of
// that tread the camera actually saw (the simulator's true depth over the same frames).
//
// Seen from above, a descending tread's near part is hidden by the nose of the step above it
// (true occlusion, which only a camera further forward removes); its far end is its own nose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <foothold/common/config.hpp>
#include <foothold/common/geometry.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/terrain_course.hpp>

#include "foothold/fusion/stereo_fusion.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/multisense_sim/stereo.hpp"
#include "foothold/stereo_filter/speckle_filter.hpp"

namespace ff = foothold::fusion;
namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;

namespace {

// The descending treads (config/terrain/stairs.yaml): the landing (only its nose is measured:
// the points kept start at x 3.3), then the 30 cm treads.
struct Tread {
  const char* name;
  double top_z, x_back, x_nose;  // true top height and extent along x, metres
};
constexpr Tread kTreads[] = {
    {"landing", 0.86, 2.50, 3.50},
    {"step 1 down", 0.70, 3.50, 3.80},
    {"step 2 down", 0.52, 3.80, 4.10},
};
constexpr double kSliceHalfWidthM = 0.40;  // |y| <= this: clear of the treads' side edges
constexpr double kStripM = 0.04;           // the extent is taken per strip of y, then the median

// x extent of the points lying on a tread's top (within `z_tol_m` of it, |y| within the slice):
// per y strip the smallest and largest x within the tread's true extent +- 10 cm, then the
// medians over the strips, so that one stray point does not set it.
struct Extent {
  double x_min = NAN, x_max = NAN;
  double depth() const { return x_max - x_min; }
};
Extent tread_extent(const std::vector<Eigen::Vector3f>& points_W, const Tread& t, double z_tol_m) {
  const std::size_t strips = static_cast<std::size_t>(std::lround(2.0 * kSliceHalfWidthM / kStripM));
  std::vector<double> lo(strips, INFINITY), hi(strips, -INFINITY);
  for (const Eigen::Vector3f& p : points_W) {
    if (std::abs(p.z() - t.top_z) > z_tol_m || std::abs(p.y()) >= kSliceHalfWidthM) continue;
    if (p.x() < t.x_back - 0.10 || p.x() > t.x_nose + 0.10) continue;
    const std::size_t s = std::min(strips - 1, static_cast<std::size_t>((p.y() + kSliceHalfWidthM) / kStripM));
    lo[s] = std::min(lo[s], static_cast<double>(p.x()));
    hi[s] = std::max(hi[s], static_cast<double>(p.x()));
  }
  std::vector<double> l, h;
  for (std::size_t s = 0; s < strips; ++s) {
    if (!std::isfinite(lo[s])) continue;
    l.push_back(lo[s]);
    h.push_back(hi[s]);
  }
  Extent e;
  if (l.size() < strips / 2) return e;  // the tread was not seen across the slice
  const auto median = [](std::vector<double>* v) {
    std::nth_element(v->begin(), v->begin() + static_cast<long>(v->size() / 2), v->end());
    return (*v)[v->size() / 2];
  };
  e.x_min = median(&l);
  e.x_max = median(&h);
  return e;
}

// Every frame's points of the slice over the descending flight (the rest is not measured).
void keep_near_the_treads(const std::vector<Eigen::Vector3f>& points_W, std::vector<Eigen::Vector3f>* kept_W) {
  for (const Eigen::Vector3f& p : points_W) {
    if (std::abs(p.y()) < kSliceHalfWidthM && p.x() > 3.3f && p.x() < 4.3f) kept_W->push_back(p);
  }
}

// The stairs course, the simulator with the stereo-mode neck of sessions 5-6 (55 deg), its left camera as
// fusion models it, and a fusion with the default options.
fm::SimOptions stereo_mode_sim() {
  fm::SimOptions sim =
      fm::SimOptions::from_config(foothold::Config::load(FOOTHOLD_SOURCE_DIR "/config/multisense_sim.yaml"));
  sim.robot.X_PH.linear() = foothold::rotation_from_rpy(0.0, 55.0 * M_PI / 180.0, 0.0);
  return sim;
}

ff::PinholeCamera camera_of(const fm::StereoOptions& stereo) {
  ff::PinholeCamera camera;
  camera.width = stereo.width, camera.height = stereo.height;
  camera.fx = stereo.fx_px, camera.fy = stereo.fy_px;
  camera.cx = stereo.cx_px, camera.cy = stereo.cy_px;
  camera.baseline_m = stereo.baseline_m;
  return camera;
}

struct StairsRig {
  const ft::World world{ft::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/stairs.yaml")};
  const fm::SimOptions sim = stereo_mode_sim();
  const ff::PinholeCamera camera = camera_of(sim.stereo);
  fm::StereoSimulator stereo{world, sim.stereo, 3};
  ff::StereoFusion fusion{camera, ff::FusionOptions{}};
};

struct StairsWalk {
  std::vector<Eigen::Vector3f> fused_W;     // whole-volume cloud after the walk
  std::vector<Eigen::Vector3f> seen_W;      // every pixel's true surface point, all frames
  std::vector<Eigen::Vector3f> measured_W;  // every pixel's filtered stereo point, all frames
  int frames = 0, dropped = 0;
};

// Stances every `step_m` from x0 to x1 on the landing (y 0), `frames_per_stance` frames at each.
// `true_depth`: fuse the simulator's exact depth instead of its filtered stereo.
StairsWalk walk_the_landing(double x0, double x1, double step_m, int frames_per_stance, bool true_depth) {
  StairsRig rig;
  const ft::World& world = rig.world;
  const fm::SimOptions& sim = rig.sim;
  const ff::PinholeCamera& camera = rig.camera;
  const ff::FusionOptions& options = rig.fusion.fusion().options();
  fm::StereoSimulator& stereo = rig.stereo;
  ff::StereoFusion& fusion = rig.fusion;
  foothold::stereo_filter::SpeckleFilter speckle_filter;

  StairsWalk walk;
  fm::StereoFrame frame;
  cv::Mat filtered, depth_m, measured_m;
  std::vector<Eigen::Vector3f> points;
  foothold::log::set_sink([](foothold::log::Level, const std::string&) {});
  for (double x = x0; x <= x1 + 1e-9; x += step_m) {
    const Eigen::Isometry3d X_WS = fm::stance_on_course(world, sim.robot, x, 0.0, 0.0);
    const Eigen::Isometry3d X_WC = fm::left_camera_from_pelvis(sim.robot, fm::pelvis_from_stance(sim.robot, X_WS));
    for (int r = 0; r < frames_per_stance; ++r) {
      stereo.render(X_WC, &frame);
      filtered = frame.disparity.clone();
      speckle_filter.apply(&filtered);
      const ff::FrameOutcome outcome = true_depth ? fusion.process_depth_mm(frame.depth_mm, X_WC, "frame", false)
                                                  : fusion.process_disparity(filtered, X_WC, "frame", false);
      ++walk.frames;
      walk.dropped += !outcome.fused;
      frame.depth_mm.convertTo(depth_m, CV_32F, 1e-3);
      ff::depth_to_points_W(depth_m, camera, X_WC, 1, &points);
      keep_near_the_treads(points, &walk.seen_W);
      ff::disparity_to_depth(filtered, camera, options.min_depth_m, options.max_depth_m, &measured_m);
      ff::depth_to_points_W(measured_m, camera, X_WC, 1, &points);
      keep_near_the_treads(points, &walk.measured_W);
    }
  }
  foothold::log::set_sink({});
  fusion.fusion().extract_surface_W(&walk.fused_W);
  return walk;
}

struct TreadFigures {
  Extent seen, measured, fused;
};

std::vector<TreadFigures> tread_figures(const StairsWalk& walk) {
  std::vector<TreadFigures> out;
  for (const Tread& t : kTreads) {
    TreadFigures f;
    f.seen = tread_extent(walk.seen_W, t, 0.005);
    f.measured = tread_extent(walk.measured_W, t, 0.03);
    f.fused = tread_extent(walk.fused_W, t, 0.02);
    std::printf("%-12s true %.3f..%.3f  seen %.3f..%.3f  stereo %.3f..%.3f  fused %.3f..%.3f (%.1f cm deep; "
                "back %+.1f cm, nose %+.1f cm from the seen edges)\n",
                t.name, t.x_back, t.x_nose, f.seen.x_min, f.seen.x_max, f.measured.x_min, f.measured.x_max,
                f.fused.x_min, f.fused.x_max, 100.0 * f.fused.depth(), 100.0 * (f.fused.x_min - f.seen.x_min),
                100.0 * (f.seen.x_max - f.fused.x_max));
    out.push_back(f);
  }
  return out;
}

}  // namespace

TEST(FusionOnTheStairs, FusedTreadsReachTheirVisibleEdges) {
  // Stances every 5 cm from 2.90 to 3.40 (where the stack's robot stops at the landing's
  // edge), three frames each.
  const StairsWalk walk = walk_the_landing(2.90, 3.40, 0.05, 3, false);
  std::printf("%d frames, %d dropped, %zu fused points\n", walk.frames, walk.dropped, walk.fused_W.size());
  // Every pose is exact, so the frame-to-model check keeps every frame: the pose may slide
  // along x, which treads seen from above do not constrain (it judged that slide, 2.7-4.6 cm
  // at x 3.30, and dropped all three frames there).
  EXPECT_EQ(walk.dropped, 0);
  const std::vector<TreadFigures> figures = tread_figures(walk);
  ASSERT_EQ(figures.size(), std::size(kTreads));
  // The landing: its nose, seen from above, where it is.
  ASSERT_TRUE(std::isfinite(figures[0].fused.x_max));
  EXPECT_NEAR(figures[0].fused.x_max, kTreads[0].x_nose, 0.015);
  for (std::size_t i = 1; i < figures.size(); ++i) {
    const Tread& t = kTreads[i];
    const TreadFigures& f = figures[i];
    SCOPED_TRACE(t.name);
    ASSERT_TRUE(std::isfinite(f.seen.x_min) && std::isfinite(f.fused.x_min) && std::isfinite(f.fused.x_max));
    // The premise: the near part of the tread is hidden from every pose on the landing (the
    // nose above it, or the image's bottom edge), so the seen edge is the reference there.
    EXPECT_GT(f.seen.x_min, t.x_back + 0.01);
    // Each fused edge within 1.5 cm of the seen one: the 2 cm voxels sample the top at their
    // centres, so an edge on a voxel boundary ends up to a centre (1 cm) inside, plus the
    // stereo's fattened noses. The old extraction ended step 1 down 2 cm inside its seen back.
    EXPECT_LE(f.fused.x_min - f.seen.x_min, 0.015);
    EXPECT_GE(f.fused.x_min - f.seen.x_min, -0.01);  // nothing invented in the shadow
    EXPECT_NEAR(f.fused.x_max, f.seen.x_max, 0.015);
    // The tread as deep as seen, less at most those two half voxels (it was 2.5 cm short: a
    // 24.5 cm region, too short for the 25 cm sole).
    EXPECT_GE(f.fused.depth(), f.seen.depth() - 0.02);
  }
}

TEST(FusionOnTheStairs, ExactDepthFusesEachTreadUpToItsVisibleEdges) {
  // The same walk on the simulator's exact depth: no stereo noise and no fattened noses, so
  // what is left is the fusion's own loss at the view borders and the voxel sampling.
  const StairsWalk walk = walk_the_landing(2.90, 3.40, 0.05, 2, true);
  std::printf("%d frames, %d dropped, %zu fused points\n", walk.frames, walk.dropped, walk.fused_W.size());
  const std::vector<TreadFigures> figures = tread_figures(walk);
  for (std::size_t i = 1; i < figures.size(); ++i) {
    SCOPED_TRACE(kTreads[i].name);
    const TreadFigures& f = figures[i];
    ASSERT_TRUE(std::isfinite(f.seen.x_min) && std::isfinite(f.fused.x_min) && std::isfinite(f.fused.x_max));
    EXPECT_LE(f.fused.x_min - f.seen.x_min, 0.015);
    EXPECT_GE(f.fused.x_min - f.seen.x_min, -0.01);
    EXPECT_NEAR(f.fused.x_max, f.seen.x_max, 0.011);
  }
}

namespace {

// Share of a cell grid (4 cm cells over x0..x1, |y| < kSliceHalfWidthM) holding a fused point
// within 2 cm of height z.
double covered_fraction(const std::vector<Eigen::Vector3f>& points_W, double z, double x0, double x1) {
  constexpr double kCellM = 0.04;
  const int nx = static_cast<int>(std::lround((x1 - x0) / kCellM));
  const int ny = static_cast<int>(std::lround(2.0 * kSliceHalfWidthM / kCellM));
  std::vector<char> hit(static_cast<std::size_t>(nx * ny), 0);
  for (const Eigen::Vector3f& p : points_W) {
    if (std::abs(p.z() - z) > 0.02 || p.x() < x0 || p.x() >= x1 || std::abs(p.y()) >= kSliceHalfWidthM) continue;
    const int i = std::min(nx - 1, static_cast<int>((p.x() - x0) / kCellM));
    const int j = std::min(ny - 1, static_cast<int>((p.y() + kSliceHalfWidthM) / kCellM));
    hit[static_cast<std::size_t>(i * ny + j)] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / static_cast<double>(hit.size());
}

}  // namespace

TEST(FusionOnTheStairs, TheVolumeFollowsTheRobotDownTheFlight) {
  // The stance path of the stereo walk down the flight (issue 11): from the landing's edge to
  // the third tread down (z 0.32), where the robot must see the fourth tread (z 0.15) and the
  // ground to go on. With the volume up to 0.64 m slow to follow vertically its floor stayed
  // at 0.27 m in the walk (here at 0.00: the ground ahead was still not fused), neither was
  // ever segmented, and the robot stepped in place until it fell.
  StairsRig rig;
  const ft::World& world = rig.world;
  const fm::SimOptions& sim = rig.sim;
  fm::StereoSimulator& stereo = rig.stereo;
  ff::StereoFusion& fusion = rig.fusion;
  fm::StereoFrame frame;
  foothold::log::set_sink([](foothold::log::Level, const std::string&) {});
  // Stance centres as the walk had them: feet together on a tread, or one foot a tread lower.
  for (const double x : {3.35, 3.50, 3.66, 3.82, 3.99, 4.14, 4.29}) {
    const Eigen::Isometry3d X_WS = fm::stance_on_course(world, sim.robot, x, 0.0, 0.0);
    const Eigen::Isometry3d X_WC = fm::left_camera_from_pelvis(sim.robot, fm::pelvis_from_stance(sim.robot, X_WS));
    for (int r = 0; r < 2; ++r) {
      stereo.render(X_WC, &frame);
      fusion.process_depth_mm(frame.depth_mm, X_WC, "frame", false);
    }
  }
  foothold::log::set_sink({});
  std::vector<Eigen::Vector3f> fused_W;
  fusion.fusion().extract_surface_W(&fused_W);
  const double floor_z = fusion.fusion().volume().min_corner_W().z();
  // Step 4 down beyond the part the nose above hides from step 2 down (x 4.43), and the
  // ground from beyond step 4's nose to 0.8 m on.
  const double step4 = covered_fraction(fused_W, 0.15, 4.46, 4.70);
  const double ground = covered_fraction(fused_W, 0.0, 4.74, 5.50);
  std::printf("volume floor z %.2f m; fused: step 4 down %.0f %%, ground %.0f %% of 4 cm cells\n", floor_z,
              100.0 * step4, 100.0 * ground);
  EXPECT_LT(floor_z, -0.1) << "the volume does not reach below the ground ahead";
  EXPECT_GE(step4, 0.8);
  EXPECT_GE(ground, 0.8);
}
