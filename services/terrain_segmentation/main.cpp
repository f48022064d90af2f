// terrain-segmentation: planar regions from point clouds (thesis Algorithm 1 + 2).
//   One-shot:  terrain-segmentation --input cloud.pcd --output regions.json
//                [--config F] [--render regions.png] [--up nx,ny,nz]
//                [--stance x,y,z,yaw] [--viewpoint x,y,z]
//   Service:   terrain-segmentation [--config F]   (LCM; see segmentation_service.hpp)
#include <foothold/common/args.hpp>
#include <foothold/common/config.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/pointcloud.hpp>

#include <opencv2/core.hpp>

#include <malloc.h>

#include <cmath>
#include <exception>
#include <filesystem>
#include <optional>

#include "foothold/terrain_segmentation/options_config.hpp"
#include "foothold/terrain_segmentation/regions_json.hpp"
#include "foothold/terrain_segmentation/render.hpp"
#include "foothold/terrain_segmentation/segmentation_service.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"

namespace ts = foothold::terrain_segmentation;

namespace {

const char* const kUsage =
    "usage: terrain-segmentation --input cloud.pcd --output regions.json [--config FILE]\n"
    "                            [--render regions.png] [--up nx,ny,nz]\n"
    "                            [--stance x,y,z,yaw] [--viewpoint x,y,z]\n"
    "       terrain-segmentation [--config FILE]     (LCM service)\n"
    "One-shot: segments a PCD (ascii, binary or binary_compressed) into planar regions and\n"
    "writes regions.json. Without --up, up is the normal of the dominant (ground) plane.\n"
    "--stance is the frame the crop (crop.radius_m) and the rectangles are taken in, and\n"
    "--viewpoint the sensor the returns came from (polygons fitted along the beams), both\n"
    "in the cloud's frame: what the service takes from a request and the robot state\n"
    "(plan-request-extract prints them for a logged request).\n"
    "Exit status: 0 regions written, 1 bad input or failure, 2 bad usage, 3 no region found\n"
    "(regions.json is still written).\n";

foothold::Config load_config(const foothold::Args& args) {
  if (const auto path = args.get("--config")) return foothold::Config::load(*path);
  const std::string fallback = foothold::config_path("terrain_segmentation.yaml");
  if (std::filesystem::exists(fallback)) return foothold::Config::load(fallback);
  return foothold::Config::parse("{}", "(defaults)");
}

int run_one_shot(const foothold::Args& args, const ts::SegmentationOptions& options) {
  const std::optional<std::string> input = args.get("--input");
  const std::optional<std::string> output = args.get("--output");
  if (!input || !output) {
    foothold::log::error("one-shot mode needs both --input and --output");
    return 2;
  }
  std::optional<Eigen::Vector3f> up;
  if (args.has("--up")) {
    const std::vector<double> v = args.get_doubles("--up", 3);
    const Eigen::Vector3f up_vector(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (!up_vector.allFinite() || up_vector.norm() < 1e-6f) {
      foothold::log::error("--up: expected a non-zero finite vector");
      return 2;
    }
    up = up_vector;
  }
  Eigen::Isometry3f X_CS = Eigen::Isometry3f::Identity();
  if (args.has("--stance")) {
    const std::vector<double> v = args.get_doubles("--stance", 4);
    if (!std::isfinite(v[0] + v[1] + v[2] + v[3])) {
      foothold::log::error("--stance: expected finite x,y,z,yaw");
      return 2;
    }
    X_CS.translation() = Eigen::Vector3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    X_CS.linear() = Eigen::AngleAxisf(static_cast<float>(v[3]), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  }
  std::optional<Eigen::Vector3f> viewpoint;
  if (args.has("--viewpoint")) {
    const std::vector<double> v = args.get_doubles("--viewpoint", 3);
    const Eigen::Vector3f p(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (!p.allFinite()) {
      foothold::log::error("--viewpoint: expected finite x,y,z");
      return 2;
    }
    viewpoint = p;
  }
  foothold::PointCloud cloud;
  try {
    cloud = foothold::read_pcd(*input);
  } catch (const std::exception& e) {
    foothold::log::error(e.what());  // names the file and the field
    return 1;
  }
  ts::SegmentationResult result;
  try {
    result = ts::segment_terrain(cloud.points, options, up, X_CS, viewpoint);
  } catch (const ts::SegmentationError& e) {
    foothold::log::error(*input, ": ", e.what());
    return 1;
  }
  for (const std::string& note : result.notes) foothold::log::warn(*input, ": ", note);
  const Eigen::Vector3f& u = result.up;
  foothold::log::info(*input, ": ", result.input_points, " points -> ", result.points_A.size(),
                      " after the voxel grid; up (", u.x(), ", ", u.y(), ", ", u.z(), "); ",
                      result.regions.size(), " regions in ", result.timing_ms.total, " ms");
  ts::write_regions_json(*output, result);
  if (const auto render = args.get("--render")) ts::write_render(*render, result);
  if (result.regions.empty()) {
    // Nothing to step on (a single plane is all ground): callers must not plan on this.
    foothold::log::error(*input, ": no planar region found besides the ground");
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("terrain-segmentation");
  // Buffers of a segmentation (megabytes each) come from the heap and stay there when freed,
  // not from fresh mappings: the later stages and the next cloud reuse pages already
  // faulted in (a tenth of the one-shot's wall time on terrain_med.pcd).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // Segmentation spreads its own work over options.threads; OpenCV's pool inside each worker
  // would only oversubscribe the cores.
  cv::setNumThreads(1);
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--input", "--output", "--config", "--render", "--up", "--stance", "--viewpoint"}, {}, kUsage);
  try {
    const foothold::Config config = load_config(args);
    const ts::SegmentationOptions options = ts::options_from_config(config);
    if (args.has("--input") || args.has("--output") || args.has("--render") || args.has("--up") ||
        args.has("--stance") || args.has("--viewpoint")) {
      return run_one_shot(args, options);
    }
    return ts::SegmentationService(options, ts::service_options_from_config(config)).run();
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
}
