// fusion-bench: per-frame cost of TSDF integration and raycasting on 1024 x 544 frames at
// 2 cm, and the fused-versus-raw depth error.
//   fusion-bench [--frames D/frames.txt] [--count N] [--sigma-px S] [--threads T] [--config F]
//                [--error-png raw_vs_fused.png]
// Without --frames it renders a walk over an analytic block field (boxes on a ground plane)
// with Gaussian disparity noise; with --frames it uses a multisense-sim --stereo-walk folder
// (and its true depth_*.png, when present, for the error figures).
#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <foothold/common/args.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/time.hpp>

#include "foothold/fusion/frames_io.hpp"
#include "foothold/fusion/lidar_octomap.hpp"
#include "foothold/fusion/options_config.hpp"
#include "foothold/fusion/stereo_fusion.hpp"
#include "foothold/fusion/synthetic_scene.hpp"
#ifdef FOOTHOLD_HAVE_OPEN3D
#include "bench_open3d.hpp"
#endif

namespace ff = foothold::fusion;

namespace {

struct Walk {
  std::string description;
  ff::PinholeCamera camera;
  std::vector<cv::Mat> disparity16;
  std::vector<Eigen::Isometry3d> X_WC;
  cv::Mat last_truth_m;  // empty when unknown
};

Walk synthetic_walk(int count, double sigma_px) {
  Walk walk;
  char text[160];
  std::snprintf(text, sizeof(text), "synthetic block field, walking 5 cm per frame, disparity noise %.2f px", sigma_px);
  walk.description = text;
  const ff::SyntheticScene scene = ff::block_field_scene();
  std::mt19937 rng(7);
  cv::Mat truth;
  for (int k = 0; k < count; ++k) {
    const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.05 * k, 0.0, 0.0);
    scene.render_depth(walk.camera, X_WC, &truth);
    cv::Mat disparity;
    ff::noisy_disparity(truth, walk.camera, sigma_px, &rng, &disparity);
    walk.disparity16.push_back(disparity);
    walk.X_WC.push_back(X_WC);
  }
  walk.last_truth_m = truth.clone();
  return walk;
}

Walk file_walk(const std::string& frames_path, int count) {
  Walk walk;
  walk.description = frames_path;
  walk.camera = ff::read_camera_yaml((std::filesystem::path(frames_path).parent_path() / "camera.yaml").string());
  std::string last_image;
  for (const ff::FrameRecord& record : ff::read_frames_txt(frames_path)) {
    if (static_cast<int>(walk.X_WC.size()) >= count) break;
    if (!record.X_WC) continue;
    cv::Mat disparity = cv::imread(record.image_path, cv::IMREAD_UNCHANGED);
    if (disparity.type() != CV_16UC1) throw std::runtime_error(record.image_path + ": not a 16-bit PNG");
    walk.disparity16.push_back(disparity);
    walk.X_WC.push_back(*record.X_WC);
    last_image = record.image_path;
  }
  if (walk.X_WC.empty()) throw std::runtime_error(frames_path + ": no usable frames");
  // multisense-sim writes depth_NNNN.png (uint16 mm) beside disparity_NNNN.png.
  std::filesystem::path truth_path(last_image);
  const std::string name = truth_path.filename().string();
  if (name.rfind("disparity_", 0) == 0) {
    truth_path.replace_filename("depth_" + name.substr(10));
    const cv::Mat depth_mm = cv::imread(truth_path.string(), cv::IMREAD_UNCHANGED);
    if (depth_mm.type() == CV_16UC1) ff::depth_mm_to_m(depth_mm, 1e-3, 1e3, &walk.last_truth_m);
  }
  return walk;
}

// Surfaces this close to the volume's faces are left out of the quality figures: their
// truncation band is partly outside.
constexpr double kVolumeMarginM = 0.08;


double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Run {
  double cpu_ms = 0.0;  // CPU time of all threads per frame: unaffected by other processes
  double align_ms = 0.0, integrate_ms = 0.0, raycast_ms = 0.0, max_total_ms = 0.0, blocks = 0.0;
  int dropped = 0;  // frames the alignment judged inconsistent with the volume
  std::vector<double> frame_integrate_ms, frame_raycast_ms, frame_cpu_ms;
  int frames = 0;
  double extract_ms = 0.0;  // the whole volume's surface cloud (STEREO_FUSED_CLOUD), once
  std::size_t surface_points = 0;
  cv::Mat fused_m;
  Eigen::Vector3d volume_lo, volume_hi;
};

Run run(const Walk& walk, const ff::FusionOptions& options) {
  ff::StereoFusion fusion(walk.camera, options);
  Run result;
  for (std::size_t k = 0; k < walk.X_WC.size(); ++k) {
    const double cpu_before = process_cpu_ms();
    const ff::FrameOutcome outcome = fusion.process_disparity(walk.disparity16[k], walk.X_WC[k], "frame " + std::to_string(k));
    if (!outcome.fused) {
      ++result.dropped;
      continue;
    }
    result.frame_cpu_ms.push_back(process_cpu_ms() - cpu_before);
    result.cpu_ms += result.frame_cpu_ms.back();
    ++result.frames;
    result.align_ms += outcome.align.ms;
    result.integrate_ms += outcome.integrate.ms;
    result.raycast_ms += outcome.raycast.ms;
    result.frame_integrate_ms.push_back(outcome.align.ms + outcome.integrate.ms);
    result.frame_raycast_ms.push_back(outcome.raycast.ms);
    result.blocks += outcome.integrate.blocks_integrated;
    result.max_total_ms = std::max(result.max_total_ms, outcome.align.ms + outcome.integrate.ms + outcome.raycast.ms);
  }
  if (result.frames > 0) {
    result.align_ms /= result.frames;
    result.integrate_ms /= result.frames;
    result.raycast_ms /= result.frames;
    result.blocks /= result.frames;
    result.cpu_ms /= result.frames;
  }
  result.fused_m = fusion.fused_depth_m().clone();
  std::vector<Eigen::Vector3f> surface;
  const foothold::Stopwatch extract_clock;
  fusion.fusion().extract_surface_W(&surface);
  result.extract_ms = extract_clock.elapsed_ms();
  result.surface_points = surface.size();
  result.volume_lo = fusion.fusion().volume().min_corner_W();
  result.volume_hi = fusion.fusion().volume().max_corner_W();
  return result;
}

#ifdef FOOTHOLD_HAVE_OPEN3D
void compare_open3d(const Walk& walk, const ff::FusionOptions& options, const Run& ours) {
  std::vector<cv::Mat> depth(walk.disparity16.size());
  for (std::size_t k = 0; k < depth.size(); ++k)
    ff::disparity_to_depth(walk.disparity16[k], walk.camera, options.min_depth_m, options.max_depth_m, &depth[k]);
  // Open3D's band is fixed: the 8 cm our adaptive band has at 2.3 m.
  const double truncation_m = 0.08;
  const ff::Open3dRun o3d = ff::run_open3d_scalable_tsdf(depth, walk.X_WC, walk.camera, options.voxel_size_m, truncation_m);
  std::printf("open3d ScalableTSDFVolume (0.16, %.3f m voxels, truncation %.3f m, 16^3 units, OpenMP) on the same "
              "depth frames and poses.\nPer frame, ms: ours = align + integrate + raycast, open3d = integrate only (it has no "
              "raycast); wall clock, and CPU time of all threads\n",
              options.voxel_size_m, truncation_m);
  std::printf("%6s %10s %10s %12s %12s %12s %12s\n", "frame", "ours_wall", "ours_cpu", "open3d_wall", "open3d_cpu",
              "ratio_wall", "ratio_cpu");
  double o3d_wall = 0.0, o3d_cpu = 0.0, ours_wall = 0.0, ours_cpu = 0.0;
  const std::size_t n = std::min(o3d.integrate_ms.size(), ours.frame_cpu_ms.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double wall = ours.frame_integrate_ms[k] + ours.frame_raycast_ms[k];
    std::printf("%6zu %10.2f %10.2f %12.2f %12.2f %12.2f %12.2f\n", k, wall, ours.frame_cpu_ms[k], o3d.integrate_ms[k],
                o3d.integrate_cpu_ms[k], o3d.integrate_ms[k] / wall, o3d.integrate_cpu_ms[k] / ours.frame_cpu_ms[k]);
    o3d_wall += o3d.integrate_ms[k], o3d_cpu += o3d.integrate_cpu_ms[k];
    ours_wall += wall, ours_cpu += ours.frame_cpu_ms[k];
  }
  const double frames = static_cast<double>(n);
  std::printf("mean ms per frame: ours wall %.2f cpu %.2f, open3d wall %.2f cpu %.2f; open3d / ours: wall %.2f, "
              "cpu %.2f\n",
              ours_wall / frames, ours_cpu / frames, o3d_wall / frames, o3d_cpu / frames, o3d_wall / ours_wall,
              o3d_cpu / ours_cpu);
  std::printf("open3d ExtractPointCloud: %zu points in %.1f ms (ours, whole volume: %zu points in %.1f ms)\n",
              o3d.points, o3d.extract_ms, ours.surface_points, ours.extract_ms);
}
#endif

// |estimate - truth| coloured from 0 (blue) to 5 cm and beyond (red); grey where no depth.
cv::Mat error_image(const cv::Mat& estimate_m, const cv::Mat& truth_m, const cv::Mat& mask) {
  cv::Mat error8(truth_m.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u) {
      const float e = estimate_m.at<float>(v, u), t = truth_m.at<float>(v, u);
      if (e > 0.0f && t > 0.0f) error8.at<uint8_t>(v, u) = static_cast<uint8_t>(std::min(255.0f, std::abs(e - t) / 0.05f * 255.0f));
    }
  cv::Mat colour;
  cv::applyColorMap(error8, colour, cv::COLORMAP_JET);
  for (int v = 0; v < truth_m.rows; ++v)
    for (int u = 0; u < truth_m.cols; ++u)
      if (estimate_m.at<float>(v, u) <= 0.0f || truth_m.at<float>(v, u) <= 0.0f || !mask.at<uint8_t>(v, u))
        colour.at<cv::Vec3b>(v, u) = cv::Vec3b(64, 64, 64);
  return colour;
}

void print_quality(const Walk& walk, const ff::FusionOptions& options, const Run& fused,
                   const std::optional<std::string>& png_path) {
  if (walk.last_truth_m.empty()) {
    std::printf("quality: no true depth for the last frame, skipped\n");
    return;
  }
  cv::Mat raw;
  ff::disparity_to_depth(walk.disparity16.back(), walk.camera, options.min_depth_m, options.max_depth_m, &raw);
  // Compare where the truth lies inside the volume (what fusion can know about).
  const ff::FusionQuality q = ff::compare_with_truth(raw, fused.fused_m, walk.last_truth_m, walk.camera,
                                                     walk.X_WC.back(), fused.volume_lo, fused.volume_hi,
                                                     kVolumeMarginM, options.max_depth_m);
  const ff::DepthErrors &raw_s = q.raw_surface, &fused_s = q.fused_surface;
  const ff::EdgeErrors &raw_e = q.raw_edges, &fused_e = q.fused_edges;
  const cv::Mat& surface = q.surface;
  const cv::Mat& inside = q.compared;
  std::printf("quality after %d frames, last view, pixels whose true point is inside the volume:\n", fused.frames);
  std::printf("  surfaces (> 2 px from a depth edge): raw rms %.4f m (%d px), fused rms %.4f m (%d px), raw/fused %.2f\n",
              raw_s.rms_m, raw_s.pixels, fused_s.rms_m, fused_s.pixels, raw_s.rms_m / fused_s.rms_m);
  std::printf("  depth edges (%d px): misplaced surface per edge pixel, raw %.4f m, fused %.4f m\n", fused_e.edge_pixels,
              raw_e.mean_width_m, fused_e.mean_width_m);
  std::printf("  surfaces by true depth:");
  for (double lo = 1.0; lo < options.max_depth_m; lo += 1.0) {
    cv::Mat band = surface & (walk.last_truth_m >= lo) & (walk.last_truth_m < lo + 1.0);
    const ff::DepthErrors r = ff::depth_errors(raw, walk.last_truth_m, band, 0.05);
    const ff::DepthErrors f = ff::depth_errors(fused.fused_m, walk.last_truth_m, band, 0.05);
    if (f.pixels > 0) std::printf("  [%.0f, %.0f) m: raw %.4f fused %.4f (%d px)", lo, lo + 1.0, r.rms_m, f.rms_m, f.pixels);
  }
  std::printf("\n");
  if (png_path) {
    cv::Mat side_by_side;
    cv::hconcat(error_image(raw, walk.last_truth_m, inside), error_image(fused.fused_m, walk.last_truth_m, inside),
                side_by_side);
    if (!cv::imwrite(*png_path, side_by_side)) throw std::runtime_error(*png_path + ": cannot write");
    std::printf("  wrote %s: raw (left) and fused (right) depth error, blue 0 to red >= 5 cm\n", png_path->c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--frames", "--count", "--sigma-px", "--threads", "--config", "--error-png"}, {},
      "usage: fusion-bench [--frames D/frames.txt] [--count N] [--sigma-px S] [--threads T] [--config F]\n"
      "                    [--error-png raw_vs_fused.png]\n");
  foothold::log::set_program_name("fusion-bench");
  try {
    ff::FusionOptions options = ff::load_fusion_config(args.get("--config")).fusion;
    options.threads = args.get_int("--threads", options.threads);
    const int count = args.get_int("--count", 30);
    const Walk walk = args.has("--frames") ? file_walk(*args.get("--frames"), count)
                                           : synthetic_walk(count, args.get_double("--sigma-px", 0.2));
    const ff::StereoFusion probe(walk.camera, options);
    const Eigen::Vector3d extent = probe.fusion().volume().max_corner_W() - probe.fusion().volume().min_corner_W();
    std::printf("fusion-bench: %zu frames %dx%d (%s)\n", walk.X_WC.size(), walk.camera.width, walk.camera.height,
                walk.description.c_str());
    std::printf("voxel %.3f m, volume %.2f x %.2f x %.2f m, truncation %.3f-%.3f m, %d threads\n", options.voxel_size_m,
                extent.x(), extent.y(), extent.z(), options.truncation_min_m, options.truncation_max_m, options.threads);
    std::printf("wall-clock ms per frame (frame-to-model alignment, integrate, raycast, their sum, worst frame); cpu_ms: "
                "CPU time of all threads\n");
    std::printf("%-18s %10s %12s %12s %12s %12s %10s %14s %8s\n", "raycast_stride_px", "align_ms", "integrate_ms",
                "raycast_ms", "total_ms", "max_total_ms", "cpu_ms", "blocks/frame", "dropped");
    Run first;
    for (const int stride : {options.raycast_stride_px, 1}) {
      ff::FusionOptions o = options;
      o.raycast_stride_px = stride;
      const Run r = run(walk, o);
      std::printf("%-18d %10.2f %12.2f %12.2f %12.2f %12.2f %10.2f %14.0f %8d\n", stride, r.align_ms, r.integrate_ms,
                  r.raycast_ms, r.align_ms + r.integrate_ms + r.raycast_ms, r.max_total_ms, r.cpu_ms, r.blocks,
                  r.dropped);
      if (stride == options.raycast_stride_px) first = r;
      if (options.raycast_stride_px == 1) break;
    }
    std::printf("volume surface cloud: %zu points extracted in %.2f ms\n", first.surface_points, first.extract_ms);
    print_quality(walk, options, first, args.get("--error-png"));
#ifdef FOOTHOLD_HAVE_OPEN3D
    compare_open3d(walk, options, first);
#else
    std::printf("open3d: not built (CMake found no Open3D; apt-get install libopen3d-dev)\n");
#endif

    // OctoMap insert time per LIDAR sweep: half a spindle revolution at 5 rpm (6 s of 40 Hz
    // lines, 1081 beams) over the block field, from the head 1.6 m up; the configured leaf
    // size and range, then 5 cm and 10 m for reference.
    const ff::FusionConfig config = ff::load_fusion_config(args.get("--config"));
    const ff::SyntheticScene scene = ff::block_field_scene();
    for (const auto& [resolution_m, range_m] :
         {std::pair{config.octomap_resolution_m, config.octomap_max_range_m}, std::pair{0.05, 10.0}}) {
      ff::LidarOctomap octomap(resolution_m, range_m);
      double insert_ms = 0.0;
      std::size_t points = 0;
      constexpr int kSweeps = 3;
      for (int sweep = 0; sweep < kSweeps; ++sweep) {
        const Eigen::Vector3d origin_W(0.2 * sweep, 0.0, 1.6);
        const std::vector<Eigen::Vector3f> cloud = ff::lidar_sweep(scene, origin_W, 240, 1081, 30.0);
        points = cloud.size();
        insert_ms += octomap.insert_sweep(cloud, origin_W);
      }
      std::printf("octomap: %zu-point sweeps, resolution %.3f m, max range %.1f m: insert %.1f ms per sweep (%zu leaves)\n",
                  points, resolution_m, range_m, insert_ms / kSweeps, octomap.leaf_count());
    }
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
  return 0;
}
