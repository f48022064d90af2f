// The one-shot modes of the multisense-sim executable, exactly as other tools call them.
#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <foothold/scan_labels_t.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "foothold/common/eventlog.hpp"
#include "foothold/common/pointcloud.hpp"

namespace {

const std::string kBin = std::string(FOOTHOLD_BINARY_DIR) + "/bin/multisense-sim";
const std::string kCourses = std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/";
const std::string kOut = std::string(FOOTHOLD_BINARY_DIR) + "/test_multisense_cli";

// Runs the simulator with `args`; returns its exit status, stderr in *err.
int run(const std::string& args, std::string* err = nullptr) {
  std::filesystem::create_directories(kOut);
  const std::string err_path = kOut + "/stderr.txt";
  const int status = std::system((kBin + " " + args + " 2> " + err_path).c_str());
  if (err) {
    std::ifstream in(err_path);
    std::stringstream s;
    s << in.rdbuf();
    *err = s.str();
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(MultisenseCli, SweepWritesALabelledWorldCloudAndTruth) {
  ASSERT_EQ(run("--terrain " + kCourses + "thesis_lab_course.yaml --sweep-at 0,0,0 --output " + kOut +
                "/sweep.pcd --truth " + kOut + "/truth.json --seed 4"), 0);
  const foothold::PointCloud cloud = foothold::read_pcd(kOut + "/sweep.pcd");
  ASSERT_GT(cloud.size(), 50000u);
  const std::vector<float>* label = cloud.channel("label");
  ASSERT_NE(label, nullptr);
  ASSERT_NE(cloud.channel("intensity"), nullptr);
  std::map<int, int> counts;
  for (float l : *label) ++counts[static_cast<int>(l)];
  EXPECT_GT(counts[0], 40000);
  EXPECT_GT(counts[1], 10);    // flying points at the block edges
  EXPECT_GT(counts[2], 10);    // the legs
  EXPECT_EQ(counts.count(3), 0u);  // no-return beams are not points
  // World frame: the ground returns lie at z = 0 (within noise).
  int on_ground = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) on_ground += (*label)[i] == 0 && std::abs(cloud.points[i].z()) < 0.05;
  EXPECT_GT(on_ground, 10000);

  const nlohmann::json truth = nlohmann::json::parse(slurp(kOut + "/truth.json"));
  ASSERT_GT(truth["surfaces"].size(), 10u);
  for (const auto& s : truth["surfaces"]) {
    EXPECT_TRUE(s["kind"] == "ground" || s["kind"] == "block_top");
    EXPECT_GT(s["plane"][2].get<double>(), 0.9);  // unit normal up (no face steeper than 25 deg)
  }

  // The same seed gives the same sweep, another seed another.
  ASSERT_EQ(run("--terrain " + kCourses + "thesis_lab_course.yaml --sweep-at 0,0,0 --output " + kOut +
                "/sweep2.pcd --seed 4"), 0);
  EXPECT_EQ(slurp(kOut + "/sweep.pcd"), slurp(kOut + "/sweep2.pcd"));
  ASSERT_EQ(run("--terrain " + kCourses + "thesis_lab_course.yaml --sweep-at 0,0,0 --output " + kOut +
                "/sweep3.pcd --seed 5"), 0);
  EXPECT_NE(slurp(kOut + "/sweep.pcd"), slurp(kOut + "/sweep3.pcd"));
}

TEST(MultisenseCli, LogHoldsTheDriverMessagesInTimeOrder) {
  ASSERT_EQ(run("--terrain " + kCourses + "drc_finals_like.yaml --sweep-at 1.0,0,0 --log " + kOut + "/raw.lcmlog"), 0);
  foothold::LogReader reader(kOut + "/raw.lcmlog");
  foothold::LogEvent e;
  std::map<std::string, int> counts;
  std::map<int64_t, double> spindle_at;  // utime -> angle
  int64_t last = 0;
  std::vector<int64_t> scan_utimes;
  while (reader.next(&e)) {
    ++counts[e.channel];
    EXPECT_GE(e.timestamp, last);
    last = e.timestamp;
    if (e.channel == "PRE_SPINDLE_TO_POST_SPINDLE") {
      const auto t = e.decode<bot_core::rigid_transform_t>();
      EXPECT_EQ(t.utime, e.timestamp);
      EXPECT_EQ(t.quat[1], 0.0);
      EXPECT_EQ(t.quat[2], 0.0);
      EXPECT_NEAR(t.quat[0] * t.quat[0] + t.quat[3] * t.quat[3], 1.0, 1e-12);
      spindle_at[t.utime] = 2 * std::atan2(t.quat[3], t.quat[0]);
    } else if (e.channel == "SCAN") {
      const auto s = e.decode<bot_core::planar_lidar_t>();
      EXPECT_EQ(s.nranges, 1081);
      EXPECT_EQ(s.nintensities, 1081);
      EXPECT_NEAR(s.rad0, -135 * M_PI / 180, 1e-6);
      EXPECT_NEAR(s.radstep, 0.25 * M_PI / 180, 1e-7);
      scan_utimes.push_back(s.utime);
    } else if (e.channel == "SIM_TRUTH_SCAN_LABELS") {
      const auto l = e.decode<foothold::scan_labels_t>();
      EXPECT_EQ(l.nranges, 1081);
      EXPECT_EQ(l.utime, scan_utimes.back());
    } else if (e.channel == "POSE_BODY") {
      const auto p = e.decode<bot_core::pose_t>();
      EXPECT_NEAR(p.pos[2], 0.85 + 0.20, 1e-9);  // standing on the first pallet, 20 cm up
    }
  }
  EXPECT_EQ(counts["SCAN"], 240);
  EXPECT_EQ(counts["SIM_TRUTH_SCAN_LABELS"], 240);
  EXPECT_EQ(counts["PRE_SPINDLE_TO_POST_SPINDLE"], 480);
  EXPECT_GT(counts["POSE_BODY"], 590);  // 100 Hz over 6 s
  for (int64_t utime : scan_utimes) {
    // A transform at the line's end (utime) and at its start, 18.75 ms earlier, 5 rpm apart.
    ASSERT_TRUE(spindle_at.count(utime));
    ASSERT_TRUE(spindle_at.count(utime - 18750));
    const double da = std::remainder(spindle_at[utime] - spindle_at[utime - 18750], 2 * M_PI);
    EXPECT_NEAR(da, 5.0 / 60 * 2 * M_PI * 0.01875, 1e-9);
  }
}

TEST(MultisenseCli, StereoWalkWritesPosesImagesAndCamera) {
  const std::string dir = kOut + "/walk";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(run("--terrain " + kCourses + "stairs.yaml --stereo-walk 0,0,0 --frames 3 --step 0.1 --output-dir " + dir), 0);
  std::ifstream frames(dir + "/frames.txt");
  std::string name;
  double x, y, z, qw, qx, qy, qz;
  int n = 0;
  double first_x = 0;
  while (frames >> name >> x >> y >> z >> qw >> qx >> qy >> qz) {
    EXPECT_NEAR(qw * qw + qx * qx + qy * qy + qz * qz, 1.0, 1e-6);
    if (n == 0) first_x = x;
    EXPECT_NEAR(x - first_x, 0.1 * n, 1e-6);  // walking forward 0.1 m per frame
    const cv::Mat disparity = cv::imread(dir + "/" + name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(disparity.type(), CV_16UC1) << name;
    EXPECT_EQ(disparity.cols, 1024);
    EXPECT_EQ(disparity.rows, 544);
    EXPECT_GT(cv::countNonZero(disparity), 100000);
    const cv::Mat depth = cv::imread(dir + "/depth_" + name.substr(std::string("disparity_").size()), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1);
    // Where both are valid, disparity (1/16 px) and depth (mm) agree to within the noise.
    int agree = 0, both = 0;
    for (int v = 0; v < 544; v += 4) {
      for (int u = 0; u < 1024; u += 4) {
        const int d = disparity.at<uint16_t>(v, u), mm = depth.at<uint16_t>(v, u);
        if (d == 0 || mm == 0) continue;
        ++both;
        agree += std::abs(d / 16.0 - 556.0 * 0.07 / (mm / 1000.0)) < 1.0;
      }
    }
    EXPECT_GT(agree, 0.9 * both);
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_NE(slurp(dir + "/camera.yaml").find("baseline_m: 0.07"), std::string::npos);
}

TEST(MultisenseCli, RendersEveryShippedCourse) {
  for (const char* course : {"flat", "thesis_lab_course", "drc_finals_like", "stairs"}) {
    const std::string png = kOut + "/" + course + ".png";
    ASSERT_EQ(run("--terrain " + kCourses + course + ".yaml --render " + png), 0) << course;
    const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
    EXPECT_GT(image.cols, 500) << course;
    EXPECT_GT(image.rows, 150) << course;
  }
}

TEST(MultisenseCli, BadInputFailsNamingFileAndField) {
  const std::string bad = kOut + "/bad_course.yaml";
  std::filesystem::create_directories(kOut);
  std::ofstream(bad) << "name: bad\nboxes:\n  - {center: [1, 0, 0.1], size: [0.4, 0, 0.2]}\nstart: [0, 0, 0]\ngoal: [2, 0]\n";
  std::string err;
  EXPECT_NE(run("--terrain " + bad + " --sweep-at 0,0,0 --output " + kOut + "/x.pcd", &err), 0);
  EXPECT_NE(err.find(bad + ":3: field 'boxes[0].size[1]'"), std::string::npos) << err;
  EXPECT_NE(run("--terrain " + kCourses + "flat.yaml --sweep-at 0,nan,0 --output " + kOut + "/x.pcd", &err), 0);
  EXPECT_NE(err.find("--sweep-at"), std::string::npos) << err;
  EXPECT_NE(run("--terrain " + kCourses + "flat.yaml --sweep-at 0,0 --output " + kOut + "/x.pcd", &err), 0);
  EXPECT_NE(err.find("--sweep-at"), std::string::npos) << err;
  EXPECT_NE(run("--terrain /nonexistent.yaml --render " + kOut + "/x.png", &err), 0);
  EXPECT_NE(err.find("/nonexistent.yaml"), std::string::npos) << err;
}
