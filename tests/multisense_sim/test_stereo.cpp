// The stereo model: rasterised depth against raycasts, the disparity error model (noise
// sigma and its growth with slant, speckle sizes against a 4000 px component filter, holes,
// occlusions, wavy edges) and the encoding in 1/16 px.
#include "foothold/multisense_sim/stereo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <set>

namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;
using Eigen::Vector3d;

namespace {

// A wall facing the camera 3 m ahead, blocks before it, the ground everywhere.
ft::Course scene() {
  return ft::parse_course(
      "name: scene\nboxes:\n"
      "  - {center: [4.0, 0, 1.0], size: [0.2, 6, 2.0]}\n"
      "  - {center: [1.6, 0.3, 0.2], size: [0.39, 0.4, 0.4]}\n"
      "  - {center: [1.9, -0.5, 0.1], size: [0.39, 0.4, 0.2], rpy_deg: [0, 15, 30]}\n"
      "start: [0, 0, 0]\ngoal: [3, 0]\n",
      "scene.yaml");
}

// Left camera 1.6 m up looking along +x, pitched down 20 degrees.
Eigen::Isometry3d camera_pose(double pitch_deg) {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_look;  // camera axes in a forward-looking body frame: z fwd, x right, y down
  R_look << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  X_WC.linear() = Eigen::AngleAxisd(pitch_deg * M_PI / 180, Vector3d::UnitY()).toRotationMatrix() * R_look;
  X_WC.translation() = Vector3d(0, 0, 1.6);
  return X_WC;
}

Vector3d pixel_ray_W(const fm::StereoOptions& o, const Eigen::Isometry3d& X_WC, double u, double v) {
  return X_WC.linear() * Vector3d((u - o.cx_px) / o.fx_px, (v - o.cy_px) / o.fy_px, 1.0);
}

fm::StereoOptions quiet(fm::StereoOptions o) {
  o.wavy_edges = o.speckles = o.holes = o.occlusion_holes = false;
  o.sigma_min_px = o.sigma_max_px = 0.0;
  return o;
}

// Connected components of a 1/16 px disparity image with 4-neighbours linked when they differ
// by at most max_diff (the rule of a speckle filter); returns each pixel's component size.
std::vector<int> component_sizes(const cv::Mat& disparity, int max_diff) {
  const int W = disparity.cols, H = disparity.rows;
  std::vector<int> comp(W * H, -1), sizes;
  const uint16_t* d = disparity.ptr<uint16_t>();
  std::vector<int> stack;
  for (int p0 = 0; p0 < W * H; ++p0) {
    if (d[p0] == 0 || comp[p0] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    stack = {p0};
    comp[p0] = id;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      ++sizes[id];
      const int u = p % W, v = p / W;
      for (int q : {u > 0 ? p - 1 : -1, u + 1 < W ? p + 1 : -1, v > 0 ? p - W : -1, v + 1 < H ? p + W : -1}) {
        if (q < 0 || d[q] == 0 || comp[q] >= 0 || std::abs(int(d[q]) - int(d[p])) > max_diff) continue;
        comp[q] = id;
        stack.push_back(q);
      }
    }
  }
  std::vector<int> out(W * H, 0);
  for (int p = 0; p < W * H; ++p) out[p] = comp[p] >= 0 ? sizes[comp[p]] : 0;
  return out;
}

}  // namespace

TEST(Stereo, RasterisedDepthMatchesRaycasts) {
  const ft::World world(scene());
  const fm::StereoOptions o = quiet(fm::SimOptions::defaults().stereo);
  fm::StereoSimulator stereo(world, o, 1);
  fm::StereoFrame frame;
  const Eigen::Isometry3d X_WC = camera_pose(20);
  stereo.render(X_WC, &frame);
  ASSERT_EQ(frame.depth_mm.cols, 1024);
  ASSERT_EQ(frame.depth_mm.rows, 544);
  int checked = 0, mismatched = 0, boxes = 0;
  for (int v = 0; v < 544; v += 7) {
    for (int u = 0; u < 1024; u += 7) {
      const Vector3d ray = pixel_ray_W(o, X_WC, u, v);  // z component 1 in the camera
      ft::RayHit hit;
      const bool found = world.raycast(X_WC.translation(), ray.normalized(), 60.0, &hit);
      const double z_mm = found ? 1000.0 * hit.range / ray.norm() : 0.0;
      const int depth = frame.depth_mm.at<uint16_t>(v, u);
      ++checked;
      if (!found || z_mm >= 65535) {
        mismatched += depth != 0;
        continue;
      }
      boxes += hit.box >= 0;
      if (std::abs(depth - z_mm) > 1.0) ++mismatched;
      const float d = frame.true_disparity.at<float>(v, u);
      EXPECT_NEAR(d, o.fx_px * o.baseline_m / (z_mm / 1000.0), 1e-3 * d + 1e-4);
    }
  }
  EXPECT_GT(boxes, checked / 5);
  // Only pixels exactly on a face boundary may pick the other face.
  EXPECT_LT(mismatched, checked / 500 + 1);
}

TEST(Stereo, DisparityNoiseGrowsWithSlant) {
  const ft::World world(scene());
  fm::StereoOptions o = quiet(fm::SimOptions::defaults().stereo);
  o.sigma_min_px = 0.1;
  o.sigma_max_px = 0.3;
  fm::StereoSimulator stereo(world, o, 2);
  fm::StereoFrame frame;
  const Eigen::Isometry3d X_WC = camera_pose(0);  // level: the wall faces the camera head-on
  double wall_sum2 = 0, ground_sum2 = 0, sum = 0;
  int wall_n = 0, ground_n = 0, n = 0;
  for (int k = 0; k < 3; ++k) {
    stereo.render(X_WC, &frame);
    for (int v = 0; v < 544; ++v) {
      for (int u = 0; u < 1024; ++u) {
        const float truth = frame.true_disparity.at<float>(v, u);
        const uint16_t d16 = frame.disparity.at<uint16_t>(v, u);
        if (truth <= 0 || d16 == 0) continue;
        const double e = d16 / 16.0 - truth;
        sum += e;
        ++n;
        ft::RayHit hit;
        world.raycast(X_WC.translation(), pixel_ray_W(o, X_WC, u, v).normalized(), 60, &hit);
        const double cos_inc = std::abs(hit.normal_W.dot(pixel_ray_W(o, X_WC, u, v).normalized()));
        if (hit.box == 0 && hit.face == 1 && cos_inc > 0.95) wall_sum2 += e * e, ++wall_n;
        if (hit.box == -1 && cos_inc < std::cos(80 * M_PI / 180)) ground_sum2 += e * e, ++ground_n;
      }
    }
  }
  ASSERT_GT(wall_n, 10000);
  ASSERT_GT(ground_n, 10000);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  // 1/16 px quantisation adds 1/16/sqrt(12) = 0.018 px in quadrature.
  EXPECT_NEAR(std::sqrt(wall_sum2 / wall_n), std::hypot(0.1 + 0.2 * (1 - 0.97) / (1 - std::cos(75 * M_PI / 180)), 0.018), 0.02);
  EXPECT_NEAR(std::sqrt(ground_sum2 / ground_n), std::hypot(0.3, 0.018), 0.02);
}

TEST(Stereo, SpecklesAreSmallIsolatedBlobsThatAComponentFilterRemoves) {
  const ft::World world(scene());
  fm::StereoOptions o = fm::SimOptions::defaults().stereo;
  o.holes = false;
  fm::StereoSimulator stereo(world, o, 3);
  fm::StereoFrame frame;
  int speckles = 0;
  for (int k = 0; k < 6; ++k) {
    stereo.render(camera_pose(20 + k), &frame);
    const std::vector<int> size = component_sizes(frame.disparity, 16);  // linked within 1 px
    int speckle_pixels = 0, removed_speckle = 0, true_pixels = 0, removed_true = 0;
    for (int p = 0; p < 1024 * 544; ++p) {
      const uint8_t label = frame.error_label.ptr<uint8_t>()[p];
      if (label == fm::kPixelSpeckle) {
        ++speckle_pixels;
        removed_speckle += size[p] < 4000;
        EXPECT_LT(size[p], 4000);
      } else if (label == fm::kPixelTrue) {
        ++true_pixels;
        removed_true += size[p] < 4000;
      }
    }
    for (int a : frame.speckle_areas_px) {
      EXPECT_GE(a, o.speckle_min_area_px);
      EXPECT_LE(a, o.speckle_max_area_px);
      EXPECT_LT(a, 4000);
    }
    speckles += static_cast<int>(frame.speckle_areas_px.size());
    int area_sum = 0;
    for (int a : frame.speckle_areas_px) area_sum += a;
    EXPECT_EQ(speckle_pixels, area_sum);
    EXPECT_EQ(removed_speckle, speckle_pixels) << "a 4000 px filter must remove every speckle";
    EXPECT_LT(removed_true, true_pixels / 50) << "and keep the true surfaces";
  }
  EXPECT_GT(speckles, 20);
}

TEST(Stereo, OcclusionsAndTheLeftBorderHaveNoMatch) {
  const ft::World world(scene());
  fm::StereoOptions o = quiet(fm::SimOptions::defaults().stereo);
  o.occlusion_holes = true;
  fm::StereoSimulator stereo(world, o, 4);
  fm::StereoFrame frame;
  const Eigen::Isometry3d X_WC = camera_pose(20);
  stereo.render(X_WC, &frame);
  int occluded = 0;
  for (int v = 0; v < 544; ++v) {
    for (int u = 0; u < 1024; ++u) {
      const float d = frame.true_disparity.at<float>(v, u);
      const uint8_t label = frame.error_label.at<uint8_t>(v, u);
      if (d >= o.min_disparity_px && u - d < -0.5) {
        EXPECT_EQ(label, fm::kPixelOccluded) << u << "," << v;
      }
      if (label != fm::kPixelOccluded) continue;
      ++occluded;
      EXPECT_EQ(frame.disparity.at<uint16_t>(v, u), 0);
      if (u - d < -0.5) continue;
      // Seen from the right camera, something nearer is in the way within a pixel of where
      // the point projects (the renderer samples pixel centres).
      Eigen::Isometry3d X_WR = X_WC;
      X_WR.translation() += X_WC.linear().col(0) * o.baseline_m;
      const double z = o.fx_px * o.baseline_m / d;
      bool blocked = false;
      for (double du : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
        const Vector3d ray = pixel_ray_W(o, X_WR, u - d + du, v);
        ft::RayHit hit;
        if (world.raycast(X_WR.translation(), ray.normalized(), 60, &hit)) {
          blocked = blocked || hit.range / ray.norm() < z - 0.01;
        }
      }
      EXPECT_TRUE(blocked) << u << "," << v;
    }
  }
  EXPECT_GT(occluded, 1000);
}

TEST(Stereo, WavyEdgesBleedTheForegroundByAVaryingWidth) {
  const ft::World world(scene());
  fm::StereoOptions o = quiet(fm::SimOptions::defaults().stereo);
  o.wavy_edges = true;
  fm::StereoSimulator stereo(world, o, 5);
  fm::StereoFrame frame;
  stereo.render(camera_pose(20), &frame);
  std::set<int> widths;
  int edge_pixels = 0;
  for (int v = 0; v < 544; ++v) {
    int run = 0;
    for (int u = 0; u < 1024; ++u) {
      const bool edge = frame.error_label.at<uint8_t>(v, u) == fm::kPixelEdge;
      if (edge) {
        ++edge_pixels;
        // A bled pixel carries a nearer surface's disparity than its own (or than nothing,
        // where its own is out of the matcher's range).
        const float truth = frame.true_disparity.at<float>(v, u);
        const double own = truth >= o.min_disparity_px ? truth : 0.0;
        EXPECT_GT(frame.disparity.at<uint16_t>(v, u) / 16.0, own + o.edge_jump_px - 0.1);
        ++run;
      } else if (run > 0) {
        widths.insert(run);
        run = 0;
      }
    }
  }
  EXPECT_GT(edge_pixels, 200);
  EXPECT_GE(widths.size(), 3u) << "the bleed width must vary along the edges";
}

TEST(Stereo, HolesAndEncoding) {
  const ft::World world(scene());
  fm::StereoOptions o = quiet(fm::SimOptions::defaults().stereo);
  o.holes = true;
  o.holes_per_frame = 5;
  fm::StereoSimulator stereo(world, o, 6);
  fm::StereoFrame frame;
  stereo.render(camera_pose(20), &frame);
  int holes = 0;
  for (int p = 0; p < 1024 * 544; ++p) {
    const uint8_t label = frame.error_label.ptr<uint8_t>()[p];
    const uint16_t d16 = frame.disparity.ptr<uint16_t>()[p];
    const float truth = frame.true_disparity.ptr<float>()[p];
    if (label == fm::kPixelHole) {
      ++holes;
      EXPECT_EQ(d16, 0);
    } else if (label == fm::kPixelTrue) {
      EXPECT_NEAR(d16, 16.0 * truth, 0.5 + 1e-3);  // noise off: rounding to 1/16 px only
    } else if (label == fm::kPixelEmpty) {
      EXPECT_EQ(d16, 0);
    }
  }
  EXPECT_GT(holes, 100);
}
