// terrain-segmentation-truth: segments LIDAR sweeps of a course and measures the regions
// against its true geometry (truth_metric.hpp), one block of lines per stance.
//   terrain-segmentation-truth --terrain COURSE.yaml --stances "X,Y[,YAW_DEG];..."
//       [--input sweep.pcd] [--config F] [--seed N] [--radius M] [--quiet] [--list] [--labels points.txt]
// Without --input each stance gets a simulated sweep (multisense-sim's, seed N); with it the
// one cloud is measured at the (single) stance. Self returns (label 2) are dropped. --list
// prints every region: points, tilt, and the xy extent of its points and of each convex
// piece; --labels writes the segmented points as "x y z label" lines (the last stance's).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <foothold/common/args.hpp>
#include <foothold/common/config.hpp>
#include <foothold/common/pointcloud.hpp>
#include <foothold/common/terrain_course.hpp>

#include "foothold/multisense_sim/lidar.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/terrain_segmentation/options_config.hpp"
#include "foothold/terrain_segmentation/segmentation_service.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"
#include "truth_metric.hpp"

namespace fm = foothold::multisense_sim;
namespace ts = foothold::terrain_segmentation;

namespace {
const char* kUsage =
    "usage: terrain-segmentation-truth --terrain COURSE.yaml --stances \"X,Y[,YAW_DEG];...\"\n"
    "         [--input sweep.pcd] [--config F] [--seed N] [--radius M] [--quiet] [--list] [--labels points.txt]\n";

std::vector<Eigen::Vector3d> parse_stances(const std::string& text) {
  std::vector<Eigen::Vector3d> out;
  std::stringstream all(text);
  std::string one;
  while (std::getline(all, one, ';')) {
    if (one.empty()) continue;
    std::vector<double> v;
    std::stringstream parts(one);
    std::string number;
    while (std::getline(parts, number, ',')) v.push_back(std::stod(number));
    if (v.size() < 2 || v.size() > 3) throw std::invalid_argument("--stances: \"" + one + "\" is not X,Y[,YAW_DEG]");
    out.emplace_back(v[0], v[1], v.size() == 3 ? v[2] : 0.0);
  }
  if (out.empty()) throw std::invalid_argument("--stances: no stance");
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--terrain", "--stances", "--input", "--config", "--seed", "--radius", "--labels"}, {"--quiet", "--list"}, kUsage);
  try {
    if (!args.has("--terrain") || !args.has("--stances")) throw std::invalid_argument("--terrain and --stances are required");
    const foothold::terrain::World world(foothold::terrain::load_course(*args.get("--terrain")));
    const ts::SegmentationOptions options = ts::options_from_config(
        args.has("--config") ? foothold::Config::load(*args.get("--config"))
                             : foothold::Config::load(foothold::config_path("walking/terrain_segmentation.yaml")));
    const std::vector<Eigen::Vector3d> stances = parse_stances(*args.get("--stances"));
    if (args.has("--input") && stances.size() != 1) throw std::invalid_argument("--input takes one stance");
    ts::TruthMetricOptions metric;
    metric.radius_m = args.get_double("--radius", metric.radius_m);
    const bool quiet = args.has("--quiet");
    double all_top = 0, all_covered = 0, all_bleed = 0, all_ground_bleed = 0, all_over_hole = 0;
    int tops_under_90 = 0, num_tops = 0, all_pieces_over_hole = 0;
    for (const Eigen::Vector3d& s : stances) {
      std::vector<Eigen::Vector3f> cloud;
      Eigen::Isometry3d X_WS;
      Eigen::Vector3f viewpoint_W;
      if (const auto input = args.get("--input")) {
        const fm::SimOptions sim = fm::SimOptions::defaults();
        X_WS = fm::stance_on_course(world, sim.robot, s.x(), s.y(), s.z() * M_PI / 180.0);
        viewpoint_W = (fm::pelvis_from_stance(sim.robot, X_WS) * ts::ServiceOptions{}.sensor_in_pelvis_m).cast<float>();
        const foothold::PointCloud pcd = foothold::read_pcd(*input);
        const std::vector<float>* label = pcd.channel("label");
        for (std::size_t i = 0; i < pcd.size(); ++i) {
          if (label && ((*label)[i] == fm::kSelf || (*label)[i] == fm::kNone)) continue;
          if (pcd.points[i].allFinite()) cloud.push_back(pcd.points[i]);
        }
      } else {
        ts::SimulatedSweep sweep = ts::simulate_lidar_sweep(world, s.x(), s.y(), s.z() * M_PI / 180.0,
                                                            static_cast<uint64_t>(args.get_int("--seed", 11)));
        cloud = std::move(sweep.points_W);
        X_WS = sweep.X_WS;
        viewpoint_W = sweep.viewpoint_W;
      }
      const ts::SegmentationResult result =
          ts::segment_terrain(cloud, options, Eigen::Vector3f::UnitZ(), X_WS.cast<float>(), viewpoint_W);
      const ts::TruthFigures f =
          ts::measure_against_truth(world, result.regions, cloud, Eigen::Vector2d(s.x(), s.y()), metric);
      int under_90 = 0;
      for (const ts::TopCoverage& t : f.tops) under_90 += t.points >= 50 && t.covered_m2 < 0.9 * t.area_m2;
      std::printf("stance %.2f,%.2f,%.0f: %zu regions, %.1f ms; tops %zu: covered %.1f %% of %.2f m2, %d seen tops under 90 %%; "
                  "bleed %.0f cm2 (ground %.0f cm2); over hole %.0f cm2 in %d pieces\n",
                  s.x(), s.y(), s.z(), result.regions.size(), result.timing_ms.total, f.tops.size(),
                  f.top_area_m2 > 0 ? 100.0 * f.covered_m2 / f.top_area_m2 : 100.0, f.top_area_m2, under_90,
                  f.bleed_m2 * 1e4, f.ground_bleed_m2 * 1e4, f.over_hole_m2 * 1e4, f.pieces_over_hole);
      if (const auto path = args.get("--labels")) {
        FILE* out = std::fopen(path->c_str(), "w");
        if (!out) throw std::runtime_error("--labels: cannot write " + *path);
        for (std::size_t i = 0; i < result.labels.size(); ++i) {
          const Eigen::Vector3f& p = result.points_A[i];
          std::fprintf(out, "%.4f %.4f %.4f %d\n", p.x(), p.y(), p.z(), result.labels[i]);
        }
        std::fclose(out);
      }
      if (args.has("--list")) {
        for (const std::string& note : result.notes) std::printf("  note: %s\n", note.c_str());
        // Per region: its points' extent (the labels), against its pieces' extent.
        std::vector<Eigen::Vector3f> lo(result.regions.size(), Eigen::Vector3f::Constant(1e9f)), hi(result.regions.size(), Eigen::Vector3f::Constant(-1e9f));
        for (std::size_t i = 0; i < result.labels.size(); ++i) {
          const int l = result.labels[i];
          if (l < 0 || static_cast<std::size_t>(l) >= lo.size()) continue;
          lo[l] = lo[l].cwiseMin(result.points_A[i]);
          hi[l] = hi[l].cwiseMax(result.points_A[i]);
        }
        for (std::size_t r = 0; r < lo.size(); ++r) {
          if (result.regions[r].is_ground) continue;
          std::printf("  region %2zu points x %5.3f..%5.3f y %6.3f..%6.3f z %5.3f..%5.3f\n", r, lo[r].x(), hi[r].x(), lo[r].y(), hi[r].y(), lo[r].z(), hi[r].z());
        }
        for (std::size_t r = 0; r < result.regions.size(); ++r) {
          const ts::PlanarRegion& region = result.regions[r];
          std::printf("  region %2zu: %5d points, rms %.1f mm, tilt %4.1f deg, centre %5.2f %5.2f %5.2f\n", r,
                      region.num_points, region.rms_m * 1e3,
                      std::acos(std::min(1.0f, region.normal.z())) * 180.0 / M_PI, region.rectangle_center.x(),
                      region.rectangle_center.y(), region.rectangle_center.z());
          for (const ts::Polygon3& piece : region.convex_pieces) {
            Eigen::Vector3f lo = piece[0], hi = piece[0];
            for (const Eigen::Vector3f& v : piece) {
              lo = lo.cwiseMin(v);
              hi = hi.cwiseMax(v);
            }
            std::printf("      piece x %5.3f..%5.3f y %6.3f..%6.3f z %5.3f..%5.3f\n", lo.x(), hi.x(), lo.y(), hi.y(),
                        lo.z(), hi.z());
          }
        }
      }
      if (!quiet) {
        for (const ts::TopCoverage& t : f.tops) {
          std::printf("  top box %3d at %5.2f %5.2f %5.2f, %4.1f deg, %4d points: %5.1f %% of %.3f m2\n", t.box,
                      t.centre_W.x(), t.centre_W.y(), t.centre_W.z(), t.slope_deg, t.points,
                      100.0 * t.covered_m2 / t.area_m2, t.area_m2);
        }
        for (const ts::RegionBleed& b : f.regions) {
          if (b.bleed_m2 < 5e-4 && b.pieces_over_hole == 0) continue;
          std::printf("  region %2d%s at %5.2f %5.2f %5.2f: %.0f of %.0f cm2 off the terrain (> %.0f cm or %.0f deg, %.0f cm inside),"
                      " %.0f cm2 over a hole (%d pieces)\n",
                      b.region, b.ground ? " (ground)" : "", b.centre.x(), b.centre.y(), b.centre.z(), b.bleed_m2 * 1e4,
                      b.piece_area_m2 * 1e4, metric.bleed_m * 100, metric.bleed_deg, metric.bleed_inset_m * 100,
                      b.over_hole_m2 * 1e4, b.pieces_over_hole);
        }
      }
      all_top += f.top_area_m2;
      all_covered += f.covered_m2;
      all_bleed += f.bleed_m2;
      all_ground_bleed += f.ground_bleed_m2;
      all_over_hole += f.over_hole_m2;
      all_pieces_over_hole += f.pieces_over_hole;
      tops_under_90 += under_90;
      num_tops += static_cast<int>(f.tops.size());
    }
    std::printf("all %zu stances: tops %d covered %.1f %%, %d seen tops under 90 %%, bleed %.0f cm2 (ground %.0f cm2), "
                "over hole %.0f cm2 in %d pieces\n",
                stances.size(), num_tops, all_top > 0 ? 100.0 * all_covered / all_top : 100.0, tops_under_90,
                all_bleed * 1e4, all_ground_bleed * 1e4, all_over_hole * 1e4, all_pieces_over_hole);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "terrain-segmentation-truth: %s\n", e.what());
    return 1;
  }
}
