// stereo-filter: removes disparity speckles (connected components under 4000 px) and,
// optionally, returns beyond a range, from the MultiSense SL's stereo stream.
//   in:  CAMERA (bot_core.images_t: LEFT + DISPARITY_ZIPPED, 1/16 px)
//   out: CAMERA_FILTERED (bot_core.images_t: LEFT + filtered DISPARITY_ZIPPED)
// One-shot: stereo-filter --input disparity.png --output filtered.png [--camera camera.yaml --cloud out.pcd]
#include <bot_core/images_t.hpp>

#include <opencv2/imgcodecs.hpp>

#include <exception>
#include <iostream>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/common/time.hpp"
#include "foothold/stereo_filter/frame_filter.hpp"

namespace {

using namespace foothold;
using namespace foothold::stereo_filter;

const char* kUsage =
    "usage: stereo-filter [--config stereo_filter.yaml]\n"
    "         [--input disparity.png --output filtered.png [--camera camera.yaml --cloud out.pcd]]\n"
    "  Without --input: the LCM service (CAMERA in, CAMERA_FILTERED out). With --input: filters a\n"
    "  16-bit disparity PNG (1/16 px, 0 = no match); --cloud writes the kept points in the\n"
    "  camera's optical frame using --camera (keys width, height, fx_px, fy_px, cx_px, cy_px,\n"
    "  baseline_m at the top level or under camera:).\n";

int run_one_shot(StereoFilterOptions options, const Args& args) {
  const std::string input = *args.get("--input");
  const std::string output = *args.get("--output");
  if (args.has("--cloud") && !args.has("--camera")) {
    std::cerr << "stereo-filter: --cloud needs --camera\n" << kUsage;
    return 2;
  }
  if (args.has("--camera")) {
    const std::string camera_file = *args.get("--camera");
    const Config camera_config = Config::load(camera_file);
    options.camera = load_camera(camera_config, camera_config.has("camera") ? "camera" : "");
  } else if (options.max_range_m <= 0.0) {
    options.camera.reset();  // any image size then
  }
  cv::Mat disparity = cv::imread(input, cv::IMREAD_UNCHANGED);
  if (disparity.empty()) {
    log::error(input, ": cannot read as an image");
    return 1;
  }
  if (disparity.type() != CV_16UC1) {
    log::error(input, ": not a 16-bit single-channel disparity image (OpenCV type ", disparity.type(), ")");
    return 1;
  }
  if (options.camera && (disparity.cols != options.camera->width || disparity.rows != options.camera->height)) {
    log::error(input, ": image is ", disparity.cols, " x ", disparity.rows, ", the camera ", options.camera->width,
               " x ", options.camera->height);
    return 1;
  }
  FrameFilter filter(options);
  const std::size_t valid_before = static_cast<std::size_t>(cv::countNonZero(disparity));
  Stopwatch watch;
  const std::size_t cleared = filter.filter_disparity(&disparity);
  const double filter_ms = watch.elapsed_ms();
  if (!cv::imwrite(output, disparity)) {
    log::error(output, ": cannot write PNG");
    return 1;
  }
  log::info(input, ": cleared ", cleared, " of ", valid_before, " pixels in ", filter_ms, " ms -> ", output);
  if (args.has("--cloud")) {
    const std::string cloud_file = *args.get("--cloud");
    const PointCloud cloud = disparity_to_cloud(disparity, *options.camera);
    write_pcd(cloud_file, cloud);
    log::info(cloud_file, ": ", cloud.size(), " points in the left camera's optical frame");
  }
  return 0;
}

int run_service(const StereoFilterOptions& options) {
  LcmNode node;
  FrameFilter filter(options);
  bot_core::images_t out;
  SubscribeOptions subscribe;
  subscribe.latest_only = true;  // a late frame is worth less than the next one
  node.subscribe<bot_core::images_t>(
      "CAMERA",
      [&](const bot_core::images_t& msg, const Received&) {
        const FrameStats stats = filter.filter(msg, &out);
        node.publish("CAMERA_FILTERED", out);
        log::debug("CAMERA ", msg.utime, ": cleared ", stats.cleared_px, " px; decode ", stats.decode_ms,
                   " ms, filter ", stats.filter_ms, " ms, encode ", stats.encode_ms, " ms");
      },
      subscribe);
  log::info("listening on CAMERA");
  return node.run();
}

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("stereo-filter");
  const Args args = Args::parse_or_exit(argc, argv, {"--config", "--input", "--output", "--camera", "--cloud"}, {},
                                        kUsage);
  try {
    const StereoFilterOptions options =
        load_options(Config::load(args.get("--config", config_path("stereo_filter.yaml"))));
    if (args.has("--input") != args.has("--output")) {
      std::cerr << "stereo-filter: --input and --output go together\n" << kUsage;
      return 2;
    }
    if (args.has("--input")) return run_one_shot(options, args);
    return run_service(options);
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
