// multisense-sim-bench: how fast the simulator produces scan lines and stereo frames on one
// core, on the DRC-like course (the real-time need: 40 lines/s and 15 frames/s).
//   multisense-sim-bench [--terrain F] [--config multisense_sim.yaml] [--seconds S]   (CPU seconds per part)
#include <time.h>

#include <cmath>
#include <cstdio>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/image_codec.hpp"
#include "foothold/common/time.hpp"
#include "foothold/multisense_sim/lidar.hpp"
#include "foothold/multisense_sim/stereo.hpp"

namespace fm = foothold::multisense_sim;

namespace {
// CPU seconds of this (single-threaded) process: the machine may be shared, and the need is
// real time on one core, so rates are per CPU second; wall-clock rates are printed beside.
double cpu_s() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
}  // namespace

int main(int argc, char** argv) {
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--terrain", "--config", "--seconds"}, {},
      "usage: multisense-sim-bench [--terrain F] [--config F] [--seconds S]");
  try {
    const foothold::terrain::World world(foothold::terrain::load_course(
        args.get("--terrain", foothold::config_path("terrain/drc_finals_like.yaml"))));
    const fm::SimOptions options = fm::SimOptions::from_config(
        foothold::Config::load(args.get("--config", foothold::config_path("multisense_sim.yaml"))));
    const double seconds = args.get_double("--seconds", 3.0);
    const foothold::terrain::Course& c = world.course();
    // Walking into the course: from the start to a metre in, where the most boxes are in view.
    auto pelvis_at = [&](double f) {
      const double x = c.start_x + f * std::cos(c.start_yaw_rad), y = c.start_y + f * std::sin(c.start_yaw_rad);
      return fm::pelvis_from_stance(options.robot,
                                    fm::stance_on_course(world, options.robot, x, y, c.start_yaw_rad));
    };

    fm::LidarSimulator lidar(world, options.robot, options.lidar, 1);
    fm::ScanLine line;
    const double rate_rad_s = options.lidar.spindle_rpm * 2 * M_PI / 60;
    const double line_period_s = 1.0 / options.lidar.line_rate_hz;
    int lines = 0, returns = 0;
    foothold::Stopwatch lidar_watch;
    const double lidar_cpu0 = cpu_s();
    while (cpu_s() - lidar_cpu0 < seconds) {
      const double f = std::fmod(lines * 0.002, 1.0);
      lidar.simulate_line(1'000'000 + lines * 25'000, lines * rate_rad_s * line_period_s, rate_rad_s,
                          pelvis_at(f), pelvis_at(f + 0.002), &line);
      for (int8_t l : line.labels) returns += l != fm::kNone;
      ++lines;
    }
    const double lines_per_s = lines / (cpu_s() - lidar_cpu0);
    const double lines_per_wall_s = lines / lidar_watch.elapsed_s();

    fm::StereoSimulator stereo(world, options.stereo, 2);
    fm::StereoFrame frame;
    bot_core::image_t left, disparity, depth;
    int frames = 0;
    std::size_t bytes = 0;
    double render_s = 0, encode_camera_s = 0, encode_depth_s = 0;
    foothold::Stopwatch stereo_watch;
    const double stereo_cpu0 = cpu_s();
    while (cpu_s() - stereo_cpu0 < seconds) {
      const Eigen::Isometry3d X_WC = fm::left_camera_from_pelvis(options.robot, pelvis_at(std::fmod(frames * 0.05, 1.0)));
      double t0 = cpu_s();
      stereo.render(X_WC, &frame);
      render_s += cpu_s() - t0;
      // What the service sends per frame: CAMERA (left + zipped disparity) and the true depth.
      t0 = cpu_s();
      const int quality = options.stereo.left_jpeg_quality;
      left = quality > 0 ? foothold::encode_jpeg_image(frame.left, 0, quality) : foothold::encode_gray_image(frame.left, 0);
      foothold::encode_uint16_image(frame.disparity, 0, true, &disparity);
      encode_camera_s += cpu_s() - t0;
      t0 = cpu_s();
      foothold::encode_uint16_image(frame.depth_mm, 0, true, &depth);
      encode_depth_s += cpu_s() - t0;
      bytes += left.size + disparity.size + depth.size;
      ++frames;
    }
    const double frames_per_s = frames / (cpu_s() - stereo_cpu0);
    const double frames_per_wall_s = frames / stereo_watch.elapsed_s();
    std::printf("course %s (%zu boxes), one core\n", c.name.c_str(), c.boxes.size());
    std::printf("lines/s: %.1f per CPU second (%.1f wall; %d lines of %d beams, %.0f returns per line; "
                "real time needs %.0f)\n",
                lines_per_s, lines_per_wall_s, lines, options.lidar.beams, double(returns) / lines,
                options.lidar.line_rate_hz);
    std::printf("frames/s: %.1f per CPU second (%.1f wall; %d frames %dx%d; per frame: render+errors %.1f ms, CAMERA encoding %.1f ms, "
                "SIM_TRUTH_DEPTH encoding %.1f ms, %.0f kB sent; real time needs %.0f)\n",
                frames_per_s, frames_per_wall_s, frames, options.stereo.width, options.stereo.height, 1e3 * render_s / frames,
                1e3 * encode_camera_s / frames, 1e3 * encode_depth_s / frames, bytes / 1024.0 / frames,
                options.stereo.rate_hz);
    return lines_per_s >= options.lidar.line_rate_hz && frames_per_s >= options.stereo.rate_hz ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "multisense-sim-bench: %s\n", e.what());
    return 1;
  }
}
