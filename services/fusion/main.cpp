// fusion: TSDF stereo depth fusion in a volume that follows the robot.
//   One-shot: fusion --frames D/frames.txt --output fused.pcd [--depth-out depth.png]
//                    [--camera D/camera.yaml] [--cloud volume|view] [--config F]
//   Service:  fusion [--config F]   (LCM; see fusion_service.hpp)
#include <opencv2/imgcodecs.hpp>

#include <exception>
#include <filesystem>
#include <optional>

#include <foothold/common/args.hpp>
#include <foothold/common/config.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/pointcloud.hpp>

#include "foothold/fusion/frames_io.hpp"
#include "foothold/fusion/fusion_service.hpp"
#include "foothold/fusion/options_config.hpp"
#include "foothold/fusion/stereo_fusion.hpp"

namespace ff = foothold::fusion;

namespace {

const char* const kUsage =
    "usage: fusion --frames D/frames.txt --output fused.pcd [--depth-out depth.png]\n"
    "              [--camera D/camera.yaml] [--cloud volume|view] [--config FILE]\n"
    "       fusion [--config FILE]     (LCM service)\n"
    "Both: [--sensor-config FILE] reads the camera and head keys of one more MultiSense file\n"
    "over config/multisense_sim.yaml's (the stereo walking overlay pitches the neck).\n"
    "One-shot: fuses every frame of a multisense-sim --stereo-walk folder (disparity PNGs and\n"
    "left-camera poses) and writes the fused world-frame cloud (the whole volume's surface, or\n"
    "with --cloud view the last frame's raycast) and, with --depth-out, the raycast depth of the\n"
    "last frame (uint16 mm). The last line printed is 'ms_per_frame X' (integrate + raycast).\n";

int run_one_shot(const foothold::Args& args, const ff::FusionConfig& config) {
  const std::optional<std::string> frames_path = args.get("--frames");
  const std::optional<std::string> output = args.get("--output");
  if (!frames_path || !output) {
    foothold::log::error("one-shot mode needs both --frames and --output");
    return 2;
  }
  const std::string cloud_mode = args.get("--cloud", config.cloud_from_volume ? "volume" : "view");
  if (cloud_mode != "volume" && cloud_mode != "view") {
    foothold::log::error("--cloud: expected volume or view, got '", cloud_mode, "'");
    return 2;
  }
  const std::string camera_path =
      args.get("--camera", (std::filesystem::path(*frames_path).parent_path() / "camera.yaml").string());
  const ff::PinholeCamera camera = ff::read_camera_yaml(camera_path);
  const std::vector<ff::FrameRecord> records = ff::read_frames_txt(*frames_path);

  ff::StereoFusion fusion(camera, config.fusion, config.reset_jump_m);
  double total_ms = 0.0;
  int fused = 0, dropped = 0;
  for (const ff::FrameRecord& record : records) {
    if (!record.X_WC) {
      foothold::log::warn(record.image_path, ": dropped frame: ", record.problem);
      ++dropped;
      continue;
    }
    const cv::Mat disparity = cv::imread(record.image_path, cv::IMREAD_UNCHANGED);
    if (disparity.empty()) {
      foothold::log::warn(record.image_path, ": dropped frame: cannot read the image");
      ++dropped;
      continue;
    }
    const ff::FrameOutcome outcome = fusion.process_disparity(disparity, record.X_WC, record.image_path);
    if (!outcome.fused) {
      ++dropped;
      continue;
    }
    ++fused;
    total_ms += outcome.integrate.ms + outcome.raycast.ms;
  }
  if (fused == 0) {
    foothold::log::error(*frames_path, ": no frame could be fused (", dropped, " dropped)");
    return 1;
  }

  foothold::PointCloud cloud;
  cloud.frame_id = "local";
  if (cloud_mode == "volume") {
    fusion.fusion().extract_surface_W(&cloud.points);
  } else {
    ff::depth_to_points_W(fusion.fused_depth_m(), camera, fusion.last_X_WC(), config.fusion.raycast_stride_px,
                          &cloud.points);
  }
  foothold::write_pcd(*output, cloud);
  if (const auto depth_out = args.get("--depth-out")) {
    cv::Mat depth_mm;
    ff::depth_m_to_mm(fusion.fused_depth_m(), &depth_mm);
    if (!cv::imwrite(*depth_out, depth_mm)) {
      foothold::log::error(*depth_out, ": cannot write");
      return 1;
    }
  }
  std::printf("frames_fused %d\nframes_dropped %d\npoints %zu\n", fused, dropped, cloud.size());
  std::printf("ms_per_frame %.2f\n", total_ms / fused);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--frames", "--output", "--depth-out", "--camera", "--cloud", "--config", "--sensor-config"}, {},
      kUsage);
  foothold::log::set_program_name("fusion");
  try {
    ff::FusionConfig config = ff::load_fusion_config(args.get("--config"));
    if (const auto sensor = args.get("--sensor-config")) {
      ff::apply_sensor_config(*sensor, &config);
    }
    if (args.has("--frames") || args.has("--output")) return run_one_shot(args, config);
    ff::FusionService service(config);
    return service.run();
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
}
