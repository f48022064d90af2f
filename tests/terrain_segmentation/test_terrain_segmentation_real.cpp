// Terrain segmentation on real Atlas LIDAR (terrain_med.pcd, MIT DRC cinder-block terrain), and
// the one-shot command line that other tools call.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <foothold/common/pointcloud.hpp>

#include <sys/resource.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>

#include "foothold/terrain_segmentation/terrain_segmenter.hpp"

namespace foothold::terrain_segmentation {
namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kTerrainMed = std::string(FOOTHOLD_TEST_DATA_DIR) + "/real/terrain_med.pcd";

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0f, 1.0f)) * 180.0 / kPi;
}

class TerrainMed : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cloud_ = new PointCloud(read_pcd(kTerrainMed));
    result_ = new SegmentationResult(segment_terrain(cloud_->points, SegmentationOptions{}));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete cloud_;
  }
  static PointCloud* cloud_;
  static SegmentationResult* result_;
};
PointCloud* TerrainMed::cloud_ = nullptr;
SegmentationResult* TerrainMed::result_ = nullptr;

TEST_F(TerrainMed, FindsTheGroundAboutTenDegreesOffTheCloudZ) {
  ASSERT_EQ(cloud_->size(), 68913u);
  const double tilt = angle_deg(result_->up, Eigen::Vector3f::UnitZ());
  EXPECT_GT(tilt, 7.0);
  EXPECT_LT(tilt, 13.0);
  const long ground = std::count(result_->labels.begin(), result_->labels.end(), kLabelGround);
  EXPECT_GT(ground, static_cast<long>(result_->labels.size() / 5)) << "the lab floor is a large part of the scan";
}

TEST_F(TerrainMed, FindsAPlausibleNumberOfBlockTops) {
  // The scan shows a field of about 30 cinder-block tops (plane_seg reported 14 blocks with its
  // stricter size filter) plus a few other surfaces; count regions of block-top size.
  int block_sized = 0;
  for (const PlanarRegion& region : result_->regions) {
    const float small = std::min(region.rectangle_size_m.x(), region.rectangle_size_m.y());
    const float large = std::max(region.rectangle_size_m.x(), region.rectangle_size_m.y());
    if (small > 0.12f && large < 0.6f) ++block_sized;
  }
  EXPECT_GE(block_sized, 14);
  EXPECT_LE(block_sized, 45);
  EXPECT_LE(result_->regions.size(), 60u);
}

TEST_F(TerrainMed, BlockTopsAreNearlyLevelAndFlat) {
  // The DRC terrain tilts its blocks by up to 15 degrees (block tops found here: 12 to 16
  // degrees, a few level); nothing steeper than the filter's 25 degrees may appear, and each region must be one flat face (no region spans two
  // heights: block tops differ by 15 cm, the region's points stay within 3 cm of its plane).
  const Eigen::Matrix3f& R_AC = result_->R_AC;
  std::map<int, float> max_distance;
  for (std::size_t i = 0; i < result_->points_A.size(); ++i) {
    const int label = result_->labels[i];
    if (label < 0) continue;
    const PlanarRegion& region = result_->regions[static_cast<std::size_t>(label)];
    const Eigen::Vector3f p_C = R_AC.transpose() * result_->points_A[i];
    float& d = max_distance[label];
    d = std::max(d, std::abs(region.normal.dot(p_C) + region.d));
  }
  for (const PlanarRegion& region : result_->regions) {
    const bool block_sized = region.rectangle_size_m.minCoeff() > 0.12f && region.rectangle_size_m.maxCoeff() < 0.6f;
    EXPECT_LT(angle_deg(region.normal, result_->up), block_sized ? 18.0 : 25.0) << "region " << region.id;
    EXPECT_LT(region.rms_m, 0.01f) << "region " << region.id;
    EXPECT_LT(max_distance[region.id], 0.03f) << "region " << region.id << " spans two heights";
    EXPECT_GE(region.rectangle_size_m.minCoeff(), 0.05f);
  }
}

// --- One-shot command line ----------------------------------------------------------------

std::string binary() {
  const char* bin = std::getenv("FOOTHOLD_BIN");
  return std::string(bin ? bin : FOOTHOLD_BINARY_DIR "/bin") + "/terrain-segmentation";
}

struct CliRun {
  int status = -1;
  std::string output;  // stdout + stderr
};

CliRun run(const std::string& arguments) {
  CliRun r;
  const std::string command = binary() + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe)) r.output += buffer;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("foothold_seg_" + std::to_string(getpid()) + "_" + name)).string();
}

double signed_area_seen_from(const nlohmann::json& polygon, const Eigen::Vector3f& up) {
  // Twice the area vector's component along up: positive for counter-clockwise from above.
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % polygon.size()];
    sum += Eigen::Vector3f(a[0], a[1], a[2]).cross(Eigen::Vector3f(b[0], b[1], b[2]));
  }
  return 0.5 * sum.dot(up);
}

TEST(OneShot, WritesRegionsJsonInTheAgreedFormat) {
  const std::string json_path = temp_path("regions.json"), png_path = temp_path("regions.png");
  const CliRun r = run("--input " + kTerrainMed + " --output " + json_path + " --render " + png_path);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_TRUE(doc.contains("regions"));
  for (const char* key : {"voxel", "ground", "normals", "filter", "grow", "polygons", "total"}) {
    EXPECT_TRUE(doc["timing_ms"].contains(key)) << key;
  }
  ASSERT_GT(doc["regions"].size(), 10u);
  // up is not in the file; the regions' mean normal is close to it (all within 20 deg).
  Eigen::Vector3f up = Eigen::Vector3f::Zero();
  for (const auto& region : doc["regions"]) up += Eigen::Vector3f(region["plane"][0], region["plane"][1], region["plane"][2]);
  up.normalize();
  for (const auto& region : doc["regions"]) {
    ASSERT_EQ(region.size(), 7u) << region.dump();
    const Eigen::Vector3f n(region["plane"][0], region["plane"][1], region["plane"][2]);
    const float d = region["plane"][3];
    EXPECT_NEAR(n.norm(), 1.0f, 1e-4f);
    EXPECT_GT(n.dot(up), 0.9f) << "normals point up";
    EXPECT_GT(region["num_points"].get<int>(), 0);
    EXPECT_GE(region["rms_m"].get<double>(), 0.0);
    ASSERT_EQ(region["rectangle"].size(), 4u);
    ASSERT_GE(region["hull"].size(), 3u);
    ASSERT_GE(region["convex_pieces"].size(), 1u);
    for (const auto& p : region["hull"]) EXPECT_NEAR(n.dot(Eigen::Vector3f(p[0], p[1], p[2])) + d, 0.0f, 1e-3f);
    EXPECT_GT(signed_area_seen_from(region["hull"], n), 0.0) << "hull must be CCW from above";
    EXPECT_GT(signed_area_seen_from(region["rectangle"], n), 0.0);
    for (const auto& piece : region["convex_pieces"]) EXPECT_GT(signed_area_seen_from(piece, n), 0.0);
  }
  EXPECT_GT(std::filesystem::file_size(png_path), 10000u);
  std::filesystem::remove(json_path);
  std::filesystem::remove(png_path);
}

TEST(OneShot, UpOverrideIsUsed) {
  const std::string json_path = temp_path("up.json");
  // Forcing the cloud's own z (10 deg off the floor normal) still gives regions, now with
  // normals around z; a zero vector is refused.
  const CliRun r = run("--input " + kTerrainMed + " --output " + json_path + " --up 0,0,1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("up (0, 0, 1)"), std::string::npos) << r.output;
  EXPECT_NE(run("--input " + kTerrainMed + " --output " + json_path + " --up 0,0,0").status, 0);
  std::filesystem::remove(json_path);
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(OneShot, BadInputGivesAMessageAndANonZeroExit) {
  const std::string out = temp_path("bad.json");
  {
    const CliRun r = run("--input /nonexistent/cloud.pcd --output " + out);
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find("/nonexistent/cloud.pcd"), std::string::npos) << r.output;
  }
  {
    const std::string empty = temp_path("empty.pcd");
    write_text(empty,
               "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n");
    const CliRun r = run("--input " + empty + " --output " + out);
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find("empty"), std::string::npos) << r.output;
    std::filesystem::remove(empty);
  }
  {
    const std::string nan = temp_path("nan.pcd");
    write_text(nan, "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n"
                    "DATA ascii\nnan nan nan\nnan 1 2\n3 nan 1\n");
    const CliRun r = run("--input " + nan + " --output " + out);
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find(nan), std::string::npos) << r.output;
    std::filesystem::remove(nan);
  }
  {
    // A single plane: all ground, no region to step on.
    PointCloud plane;
    for (float x = 0; x < 1.0f; x += 0.01f)
      for (float y = 0; y < 1.0f; y += 0.01f) plane.push_back(Eigen::Vector3f(x, y, 0.3f * x));
    const std::string path = temp_path("plane.pcd");
    write_pcd(path, plane);
    const CliRun r = run("--input " + path + " --output " + out);
    EXPECT_EQ(r.status, 3) << r.output;
    EXPECT_NE(r.output.find("no planar region"), std::string::npos) << r.output;
    std::filesystem::remove(path);
  }
  {
    // Collinear points (one scan line): no region, told so, and no crash.
    PointCloud line;
    for (int i = 0; i < 5000; ++i) line.push_back(Eigen::Vector3f(0.001f * i, 0.0005f * i, 0.2f));
    const std::string path = temp_path("line.pcd");
    write_pcd(path, line);
    const CliRun r = run("--input " + path + " --output " + out);
    EXPECT_EQ(r.status, 3) << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    std::filesystem::remove(path);
  }
  {
    // A damaged file: the message names it.
    const std::string path = temp_path("damaged.pcd");
    std::ofstream(path) << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\n"
                           "POINTS 100\nDATA binary_compressed\n\x10\x00\x00\x00\xb0\x04\x00\x00garbage";
    const CliRun r = run("--input " + path + " --output " + out);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    std::filesystem::remove(path);
  }
  {
    const CliRun r = run("--input " + kTerrainMed);
    EXPECT_EQ(r.status, 2) << "--output is required";
  }
  std::filesystem::remove(out);
}

TEST(OneShot, FiveMillionPointsAreDownsampledInBoundedTimeAndMemory) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> xy(-5.0f, 5.0f);
  std::normal_distribution<float> z(0.0f, 0.01f);
  PointCloud huge;
  huge.points.resize(5'000'000);
  for (auto& p : huge.points) p = Eigen::Vector3f(xy(rng), xy(rng), z(rng));
  const std::string path = temp_path("huge.pcd"), out = temp_path("huge.json");
  write_pcd(path, huge);
  huge.clear();
  const auto start = std::chrono::steady_clock::now();
  const CliRun r = run("--input " + path + " --output " + out);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage children;
  getrusage(RUSAGE_CHILDREN, &children);
  EXPECT_TRUE(r.status == 0 || r.status == 3) << r.output;
  EXPECT_NE(r.output.find("leaf enlarged"), std::string::npos) << "the log says it downsampled: " << r.output;
  EXPECT_LT(seconds, 30.0);
  EXPECT_LT(children.ru_maxrss, 1'500'000) << "kB";  // the cloud is 60 MB
  std::filesystem::remove(path);
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace foothold::terrain_segmentation
