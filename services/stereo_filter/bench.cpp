// stereo-filter-bench: time and quality of the speckle filter on multisense-sim frames.
//   multisense-sim --terrain COURSE --stereo-walk X,Y,YAW --frames N --output-dir DIR
//   stereo-filter-bench --frames DIR [--reps R]
// Per frame: the whole CAMERA -> CAMERA_FILTERED step (libdeflate inflate, labelling,
// deflate, through common's codec), our labelling against cv::filterSpeckles, common's codec
// (libdeflate) against plain zlib on the same frames (why common uses libdeflate), and
// quality against the true depth the simulator writes beside each frame.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <time.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/image_codec.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/time.hpp"
#include "foothold/stereo_filter/frame_filter.hpp"
#include "foothold/stereo_filter/quality.hpp"

namespace {

using namespace foothold;
using namespace foothold::stereo_filter;

const char* kUsage = "usage: stereo-filter-bench --frames DIR [--reps R] [--config stereo_filter.yaml]\n"
                     "  DIR: the output of multisense-sim --stereo-walk (disparity_*.png, depth_*.png).\n";

// CPU time of this thread, ms: on a shared machine the wall clock also counts the time other
// processes held the core.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int run(const Args& args) {
  const std::string dir = *args.get("--frames");
  const int reps = args.get_int("--reps", 20);
  StereoFilterOptions options = load_options(Config::load(args.get("--config", config_path("stereo_filter.yaml"))));
  const Config camera_config = Config::load(dir + "/camera.yaml");
  options.camera = load_camera(camera_config, "");
  std::vector<std::string> frames;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("disparity_", 0) == 0 && entry.path().extension() == ".png") frames.push_back(name.substr(10));
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) {
    log::error(dir, ": no disparity_*.png");
    return 1;
  }

  FrameFilter filter(options);
  SpeckleFilter labelling(filter.options().speckle);
  std::vector<double> total_cpu_ms, total_ms, decode_ms, filter_ms, encode_ms, ours_ms, opencv_ms, zlib_inflate_ms, zlib_deflate_ms;
  Quality quality;
  std::size_t zlib_bytes = 0, deflate_bytes = 0;
  long mismatched_px = 0;
  int64_t utime = 1;
  for (const std::string& frame : frames) {
    const cv::Mat disparity = cv::imread(dir + "/disparity_" + frame, cv::IMREAD_UNCHANGED);
    const cv::Mat depth = cv::imread(dir + "/depth_" + frame, cv::IMREAD_UNCHANGED);
    cv::Mat left = cv::imread(dir + "/left_" + frame, cv::IMREAD_GRAYSCALE);
    if (disparity.type() != CV_16UC1 || depth.type() != CV_16UC1) {
      log::error(dir, "/", frame, ": disparity or depth is not 16-bit");
      return 1;
    }
    if (left.empty()) left = cv::Mat(disparity.size(), CV_8UC1, cv::Scalar(0));
    bot_core::images_t camera;
    camera.image_types = {bot_core::images_t::LEFT, bot_core::images_t::DISPARITY_ZIPPED};
    camera.images = {encode_gray_image(left, utime), encode_uint16_image(disparity, utime, true)};
    camera.n_images = 2;
    bot_core::images_t out;
    for (int r = 0; r < reps; ++r) {
      camera.utime = utime++;
      const double cpu0 = thread_cpu_ms();
      Stopwatch watch;
      const FrameStats stats = filter.filter(camera, &out);
      total_ms.push_back(watch.elapsed_ms());
      total_cpu_ms.push_back(thread_cpu_ms() - cpu0);
      decode_ms.push_back(stats.decode_ms);
      filter_ms.push_back(stats.filter_ms);
      encode_ms.push_back(stats.encode_ms);
    }
    deflate_bytes += out.images[1].data.size();

    cv::Mat ours, theirs;
    for (int r = 0; r < reps; ++r) {
      ours = disparity.clone();
      Stopwatch watch;
      labelling.apply(&ours);
      ours_ms.push_back(watch.elapsed_ms());
      disparity.convertTo(theirs, CV_16SC1);
      watch.reset();
      cv::filterSpeckles(theirs, 0, options.speckle.min_component_px - 1,
                         std::lround(options.speckle.step_px * 16) - 1);
      opencv_ms.push_back(watch.elapsed_ms());
    }
    theirs.convertTo(theirs, CV_16UC1);
    mismatched_px += cv::countNonZero(ours != theirs);

    // Plain zlib on the same frame, for the comparison.
    const uLong raw_bytes = static_cast<uLong>(ours.total() * 2);
    std::vector<Bytef> zipped(compressBound(raw_bytes)), inflated(raw_bytes);
    for (int r = 0; r < reps; ++r) {
      uLongf zipped_bytes = static_cast<uLongf>(zipped.size());
      Stopwatch watch;
      compress2(zipped.data(), &zipped_bytes, ours.data, raw_bytes, Z_BEST_SPEED);
      zlib_deflate_ms.push_back(watch.elapsed_ms());
      uLongf inflated_bytes = raw_bytes;
      watch.reset();
      uncompress(inflated.data(), &inflated_bytes, zipped.data(), zipped_bytes);
      zlib_inflate_ms.push_back(watch.elapsed_ms());
      if (r == 0) zlib_bytes += zipped_bytes;
    }
    score(disparity, ours, depth, *options.camera, &quality);
  }

  std::printf("%zu frames of %d x %d from %s, %d repetitions each; medians:\n", frames.size(), options.camera->width,
              options.camera->height, dir.c_str(), reps);
  std::printf("  CAMERA -> CAMERA_FILTERED: %.2f ms wall, %.2f ms CPU (inflate %.2f + components %.2f + "
              "deflate %.2f, wall)\n",
              median(total_ms), median(total_cpu_ms), median(decode_ms), median(filter_ms), median(encode_ms));
  std::printf("  labelling: ours %.2f ms, cv::filterSpeckles %.2f ms; %ld pixels differ\n", median(ours_ms),
              median(opencv_ms), mismatched_px);
  std::printf("  plain zlib: inflate %.2f ms, deflate level 1 %.2f ms; common's codec (libdeflate) level %d: "
              "%.0f kB per frame, zlib %.0f kB\n",
              median(zlib_inflate_ms), median(zlib_deflate_ms), options.compression_level,
              deflate_bytes / 1024.0 / frames.size(), zlib_bytes / 1024.0 / frames.size());
  std::printf("  quality: %.2f %% of %ld speckle pixels removed, %.2f %% of %ld surface pixels kept\n",
              100.0 * quality.removed_fraction(), quality.speckle, 100.0 * quality.kept_fraction(), quality.surface);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("stereo-filter-bench");
  const Args args = Args::parse_or_exit(argc, argv, {"--frames", "--reps", "--config"}, {}, kUsage);
  if (!args.has("--frames")) {
    std::cerr << kUsage;
    return 2;
  }
  try {
    return run(args);
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
