// The one-shot CLI on a stereo-walk folder in multisense-sim's format, written here from the
// analytic block field: fusion --frames D/frames.txt --output fused.pcd --depth-out depth.png
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <foothold/common/pointcloud.hpp>

#include "foothold/fusion/synthetic_scene.hpp"

namespace ff = foothold::fusion;
namespace fs = std::filesystem;

namespace {

struct Result {
  int status = -1;
  std::string out, err;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

Result run_fusion(const std::string& arguments, const fs::path& dir) {
  const char* bin = std::getenv("FOOTHOLD_BIN");
  const std::string exe = std::string(bin ? bin : FOOTHOLD_BINARY_DIR "/bin") + "/fusion";
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string command = exe + " " + arguments + " > " + out.string() + " 2> " + err.string();
  Result result;
  const int raw = std::system(command.c_str());
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = read_text(out);
  result.err = read_text(err);
  return result;
}

// Unsigned distance from p to the scene's nearest surface (ground or box face).
double distance_to_scene(const ff::SyntheticScene& scene, const Eigen::Vector3d& p) {
  double best = std::abs(p.z() - scene.ground_z);
  for (const ff::SceneBox& box : scene.boxes) {
    const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
    const Eigen::Vector3d o = p - box.center_W;
    const Eigen::Vector3d q(std::abs(c * o.x() + s * o.y()), std::abs(-s * o.x() + c * o.y()), std::abs(o.z()));
    const Eigen::Vector3d excess = q - 0.5 * box.size;
    const double outside = excess.cwiseMax(0.0).norm();
    const double inside = std::min(0.0, excess.maxCoeff());
    best = std::min(best, std::abs(outside + inside));
  }
  return best;
}

class FusionCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("fusion_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream camera(dir_ / "camera.yaml");
    camera << "width: " << camera_.width << "\nheight: " << camera_.height << "\nfx_px: " << camera_.fx
           << "\nfy_px: " << camera_.fy << "\ncx_px: " << camera_.cx << "\ncy_px: " << camera_.cy
           << "\nbaseline_m: " << camera_.baseline_m << "\n";
    std::ofstream frames(dir_ / "frames.txt");
    frames.precision(10);
    std::mt19937 rng(5);
    cv::Mat truth, disparity;
    for (int k = 0; k < 12; ++k) {
      const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.05 * k, 0.0, 0.0);
      scene_.render_depth(camera_, X_WC, &truth);
      ff::noisy_disparity(truth, camera_, 0.2, &rng, &disparity);
      const std::string name = "disparity_" + std::to_string(k) + ".png";
      ASSERT_TRUE(cv::imwrite((dir_ / name).string(), disparity));
      const Eigen::Quaterniond q(X_WC.linear());
      const Eigen::Vector3d t = X_WC.translation();
      frames << name << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.w() << ' ' << q.x() << ' ' << q.y()
             << ' ' << q.z() << '\n';
      if (k == 4) frames << name << " 0.2 0 1.65\n";                  // pose cut short
      if (k == 6) frames << name << " nan 0 1.65 1 0 0 0\n";          // NaN pose
      if (k == 8) frames << "missing.png 0.4 0 1.65 1 0 0 0\n";       // no such image
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  ff::PinholeCamera camera_;
  ff::SyntheticScene scene_ = ff::block_field_scene();
};

}  // namespace

TEST_F(FusionCli, FusesAWalkIntoACloudOnTheSceneAndReportsTiming) {
  const Result r = run_fusion("--frames " + (dir_ / "frames.txt").string() + " --output " +
                                  (dir_ / "fused.pcd").string() + " --depth-out " + (dir_ / "depth.png").string(),
                              dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  // Bad lines are dropped with a log line each, the rest fused.
  EXPECT_NE(r.err.find("expected 7 pose numbers"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pose is not finite"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.png: dropped frame: cannot read"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("frames_fused 12\nframes_dropped 3\n"), std::string::npos) << r.out;
  // The last line is the timing.
  const std::size_t last = r.out.rfind("ms_per_frame ");
  ASSERT_NE(last, std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\n', last), r.out.size() - 1);
  EXPECT_GT(std::stod(r.out.substr(last + 13)), 0.0);

  const foothold::PointCloud cloud = foothold::read_pcd((dir_ / "fused.pcd").string());
  ASSERT_GT(cloud.size(), 20000u);
  // The volume's whole surface, including its far end seen only at 4-5 m where one frame's
  // depth noise is about 10 cm: nearly all of it within a voxel of the scene, almost nothing
  // far off.
  std::size_t within_voxel = 0, within_10cm = 0;
  for (const Eigen::Vector3f& p : cloud.points) {
    const double d = distance_to_scene(scene_, p.cast<double>());
    within_voxel += d < 0.02;
    within_10cm += d < 0.10;
  }
  EXPECT_GT(static_cast<double>(within_voxel), 0.93 * cloud.size());
  EXPECT_GT(static_cast<double>(within_10cm), 0.99 * cloud.size());

  const cv::Mat depth = cv::imread((dir_ / "depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(depth.cols, camera_.width);
  EXPECT_EQ(depth.rows, camera_.height);
  EXPECT_GT(cv::countNonZero(depth), depth.total() / 3);
}

TEST_F(FusionCli, BadInputExitsNonZeroNamingTheFileAndField) {
  Result r = run_fusion("--frames " + (dir_ / "nope.txt").string() + " --output " + (dir_ / "x.pcd").string(), dir_);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("nope.txt"), std::string::npos) << r.err;

  std::ofstream(dir_ / "camera.yaml") << "width: 1024\nheight: 544\nfx_px: -3\nfy_px: 556\ncx_px: 511.5\n"
                                         "cy_px: 271.5\nbaseline_m: 0.07\n";
  r = run_fusion("--frames " + (dir_ / "frames.txt").string() + " --output " + (dir_ / "x.pcd").string(), dir_);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("camera.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fx_px"), std::string::npos) << r.err;

  r = run_fusion("--frames " + (dir_ / "frames.txt").string(), dir_);
  EXPECT_EQ(r.status, 2);
}
