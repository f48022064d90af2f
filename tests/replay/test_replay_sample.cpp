// ./foothold replay on the sample log shipped in logs/samples (cut from a demo run on the
// DRC-Finals-like course): the real perception services, in their own network namespace,
// turn the replayed SCAN / CAMERA streams into regions, and the LIDAR sweep's regions lie
// on the course's true surfaces.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "foothold/common/terrain_course.hpp"
#include "process.hpp"

namespace foothold {
namespace {

const std::string kSample = std::string(FOOTHOLD_SOURCE_DIR) + "/logs/samples/drc_finals_like.lcmlog";
const std::string kCourse = std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/drc_finals_like.yaml";

struct Checked {
  int regions = 0, on_truth = 0;
  long points = 0, points_on_truth = 0;
  std::string first_miss;
};

// A region is on the truth when, at its hull's vertex centroid and at each hull vertex pulled
// 30 % toward it (or within 1.5 cm of there), the topmost true surface is within 3 cm of the
// region's plane and tilted less than 3 degrees from it.
Checked check_against_course(const nlohmann::json& regions, const terrain::World& world) {
  Checked c;
  for (const auto& r : regions.at("regions")) {
    const Eigen::Vector3d n(r.at("plane")[0], r.at("plane")[1], r.at("plane")[2]);
    const double d = r.at("plane")[3];
    std::vector<Eigen::Vector3d> hull;
    for (const auto& v : r.at("hull")) hull.emplace_back(v[0], v[1], v[2]);
    if (hull.size() < 3) continue;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& v : hull) centroid += v;
    centroid /= static_cast<double>(hull.size());
    std::vector<Eigen::Vector3d> probes{centroid};
    for (const auto& v : hull) probes.push_back(centroid + 0.7 * (v - centroid));
    bool ok = true;
    std::string miss;
    for (const auto& p : probes) {
      // Blocks stand 1 cm apart: a probe that falls into a gap may look 1.5 cm to each side.
      bool matched = false;
      for (const auto& offset : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.015, 0), Eigen::Vector2d(-0.015, 0),
                                 Eigen::Vector2d(0, 0.015), Eigen::Vector2d(0, -0.015)}) {
        const Eigen::Vector2d q = p.head<2>() + offset;
        const double plane_z = -(d + n.x() * q.x() + n.y() * q.y()) / n.z();
        terrain::RayHit hit;
        if (!world.surface_below(q.x(), q.y(), plane_z + 0.3, &hit)) {
          miss = "nothing below";
          continue;
        }
        const double angle_deg = std::acos(std::min(1.0, std::abs(hit.normal_W.dot(n.normalized())))) * 180.0 / M_PI;
        if (std::abs(hit.point_W.z() - plane_z) <= 0.03 && angle_deg <= 3.0) {
          matched = true;
          break;
        }
        miss = "true surface at z " + std::to_string(hit.point_W.z()) + ", region plane at " + std::to_string(plane_z) +
               ", " + std::to_string(angle_deg) + " deg apart, at (" + std::to_string(q.x()) + ", " + std::to_string(q.y()) + ")";
      }
      if (!matched) {
        ok = false;
        break;
      }
    }
    const long points = r.at("num_points");
    ++c.regions;
    c.points += points;
    if (ok) {
      ++c.on_truth;
      c.points_on_truth += points;
    } else if (c.first_miss.empty()) {
      c.first_miss = "region " + std::to_string(r.at("id").get<int>()) + " at (" + std::to_string(centroid.x()) + ", " +
                     std::to_string(centroid.y()) + "): " + miss;
    }
  }
  return c;
}

TEST(ReplaySample, PerceptionServicesTurnTheSampleIntoRegionsOnTheTrueSurfaces) {
  ASSERT_TRUE(std::filesystem::exists(kSample)) << kSample;
  const std::string out = ::testing::TempDir() + "/foothold_replay_sample";
  std::filesystem::remove_all(out);
  testing::ChildProcess replay({std::string(FOOTHOLD_SOURCE_DIR) + "/scripts/replay", kSample, "--output-dir", out});
  ASSERT_EQ(replay.wait(150.0), 0) << "see " << out;

  const terrain::World world(terrain::load_course(kCourse));
  for (const std::string channel : {"LIDAR_SWEEP_CLOUD", "STEREO_FUSED_CLOUD"}) {
    const std::string path = out + "/regions_" + channel + ".json";
    ASSERT_TRUE(std::filesystem::exists(path)) << channel << " was never segmented; see " << out;
    nlohmann::json regions;
    std::ifstream(path) >> regions;
    const Checked c = check_against_course(regions, world);
    std::printf("%s: %d regions, %d on the true surfaces (%.1f %% of %ld points)\n", channel.c_str(), c.regions,
                c.on_truth, 100.0 * c.points_on_truth / std::max(1L, c.points), c.points);
    EXPECT_TRUE(std::filesystem::exists(out + "/regions_" + channel + ".png"));
    if (channel == "LIDAR_SWEEP_CLOUD") {
      // The sweep sees the ground and several block tops ahead of the robot, and its regions
      // lie on them.
      EXPECT_GE(c.regions, 4);
      EXPECT_GE(c.points_on_truth, 0.95 * c.points) << c.first_miss;
    } else {
      // The fused stereo chain runs and yields regions; their agreement with the truth is
      // printed above, not asserted: segmentation still merges fused stereo across the
      // courses' 10-degree creases (see services/terrain_segmentation/README.md).
      EXPECT_GE(c.regions, 2);
    }
  }
}

}  // namespace
}  // namespace foothold
