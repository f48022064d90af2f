// terrain-segmentation-bench: per-stage milliseconds of Algorithm 1 on a cloud, at several
// voxel leaves, against PCL's own pipeline (VoxelGrid + NormalEstimationOMP + RegionGrowing)
// on the same cloud and threads.
//   terrain-segmentation-bench [--input cloud.pcd] [--repeats N] [--threads T] [--config F]
//   terrain-segmentation-bench --pcl-once [--input cloud.pcd] [--threads T]
//   terrain-segmentation-bench --stage-cpu [--input cloud.pcd] [--repeats N] [--config F]
// --pcl-once is the PCL pipeline as a whole process (PCL reads the file, one run, exit), to
// time against the terrain-segmentation one-shot with /usr/bin/time. --stage-cpu times the
// voxel grid, the neighbourhoods and the normals alone, on one thread, in thread CPU time.
#include <foothold/common/args.hpp>
#include <foothold/common/config.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/pcl_conversions.hpp>
#include <foothold/common/pointcloud.hpp>
#include <foothold/common/time.hpp>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/io/pcd_io.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>

#include <opencv2/core.hpp>

#include <malloc.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/options_config.hpp"
#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"
#include "foothold/terrain_segmentation/voxel_grid.hpp"

namespace ts = foothold::terrain_segmentation;

namespace {

// CPU time of the whole process (all threads), ms: on a machine shared with other jobs it is
// a steadier figure than wall time.
double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// CPU time of the calling thread, ms.
double thread_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

ts::StageTimes median_times(const std::vector<ts::StageTimes>& runs) {
  auto pick = [&](double ts::StageTimes::*field) {
    std::vector<double> v;
    for (const ts::StageTimes& t : runs) v.push_back(t.*field);
    return median(v);
  };
  ts::StageTimes m;
  m.voxel = pick(&ts::StageTimes::voxel);
  m.ground = pick(&ts::StageTimes::ground);
  m.normals = pick(&ts::StageTimes::normals);
  m.filter = pick(&ts::StageTimes::filter);
  m.grow = pick(&ts::StageTimes::grow);
  m.polygons = pick(&ts::StageTimes::polygons);
  m.total = pick(&ts::StageTimes::total);
  return m;
}

struct PclTimes {
  double voxel = 0, normals = 0, grow = 0, total = 0;
  std::size_t clusters = 0;
};

// PCL's pipeline as a user would write it: 1 cm voxels, normals from the 5 cm ball, region
// growing on smoothness (the parameters of PCL's region growing tutorial, neighbours 30).
PclTimes run_pcl(const pcl::PointCloud<pcl::PointXYZ>::Ptr& input, int threads) {
  PclTimes t;
  foothold::Stopwatch clock;
  pcl::PointCloud<pcl::PointXYZ>::Ptr filtered(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> voxel;
  voxel.setInputCloud(input);
  voxel.setLeafSize(0.01f, 0.01f, 0.01f);
  voxel.filter(*filtered);
  t.voxel = clock.elapsed_ms();
  clock.reset();
  pcl::search::Search<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator(threads);
  estimator.setSearchMethod(tree);
  estimator.setInputCloud(filtered);
  estimator.setRadiusSearch(0.05);
  estimator.compute(*normals);
  t.normals = clock.elapsed_ms();
  clock.reset();
  pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> grower;
  grower.setMinClusterSize(40);
  grower.setSearchMethod(tree);
  grower.setNumberOfNeighbours(30);
  grower.setInputCloud(filtered);
  grower.setInputNormals(normals);
  grower.setSmoothnessThreshold(static_cast<float>(3.0 / 180.0 * M_PI));
  grower.setCurvatureThreshold(1.0);
  std::vector<pcl::PointIndices> clusters;
  grower.extract(clusters);
  t.grow = clock.elapsed_ms();
  t.total = t.voxel + t.normals + t.grow;
  t.clusters = clusters.size();
  return t;
}

// The three stages that hold most of a segmentation's CPU time, each alone on one thread,
// least thread CPU time of `repeats` runs: on a machine shared with other jobs, the figure
// that moves least with their load (preemption stops a thread's CPU clock, not the wall
// clock). The neighbourhoods and normals run on the points a segmentation keeps after
// ground removal, in the order it leaves them (by column: the column sort costs a little less
// than in a segmentation).
void print_stage_cpu(const foothold::PointCloud& cloud, ts::SegmentationOptions options, int repeats) {
  options.threads = 1;
  const ts::SegmentationResult segmented = ts::segment_terrain(cloud.points, options);
  std::vector<Eigen::Vector3f> working;
  for (std::size_t i = 0; i < segmented.points_A.size(); ++i) {
    if (segmented.labels[i] != ts::kLabelGround) working.push_back(segmented.points_A[i]);
  }
  double voxel = 1e300, neighborhoods = 1e300, normals = 1e300;
  std::vector<Eigen::Vector3f> downsampled, points, normal;
  std::vector<float> residual;
  for (int r = 0; r < repeats; ++r) {
    double start = thread_cpu_ms();
    ts::voxel_downsample(cloud.points, options.voxel.leaf_m, options.voxel.max_points, &downsampled, 1);
    voxel = std::min(voxel, thread_cpu_ms() - start);
    points = working;
    start = thread_cpu_ms();
    const ts::Neighborhoods lists = ts::build_neighborhoods(&points, options.neighborhood, 1);
    neighborhoods = std::min(neighborhoods, thread_cpu_ms() - start);
    start = thread_cpu_ms();
    ts::RobustNormalEstimator(options.normals, options.neighborhood.radius_m, 1).estimate(points, lists, &normal,
                                                                                          &residual);
    normals = std::min(normals, thread_cpu_ms() - start);
  }
  std::printf("%zu points, %zu after the voxel grid, %zu after ground removal; one thread, least thread CPU of "
              "%d runs (ms):\nvoxel grid %.2f  neighbourhoods %.2f  normals %.2f\n",
              cloud.size(), downsampled.size(), working.size(), repeats, voxel, neighborhoods, normals);
}

void print_row(const char* label, const ts::StageTimes& t, double min_total, double cpu, double min_cpu,
               std::size_t points, std::size_t regions) {
  std::printf("%-22s %8zu %7.2f %7.2f %7.2f %7.2f %7.2f %8.2f %8.2f %8.2f %8.2f %8.2f %7zu\n", label, points, t.voxel,
              t.ground, t.normals, t.filter, t.grow, t.polygons, t.total, min_total, cpu, min_cpu, regions);
}

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("terrain-segmentation-bench");
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--input", "--repeats", "--threads", "--config", "--pcl-repeats"},
      {"--no-pcl", "--pcl-once", "--stage-cpu"},
      "usage: terrain-segmentation-bench [--input cloud.pcd] [--repeats N] [--threads T] [--config F]\n"
      "                                  [--pcl-repeats N] [--no-pcl]\n"
      "       terrain-segmentation-bench --pcl-once [--input cloud.pcd] [--threads T]\n"
      "       terrain-segmentation-bench --stage-cpu [--input cloud.pcd] [--repeats N] [--config F]\n");
  // Freed buffers stay in the process, as in the long-running service: the VM this runs on
  // charges ~20 ms of page faults per segmentation otherwise.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  cv::setNumThreads(1);  // as the executable does: segmentation runs its own threads
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  try {
    const std::string input = args.get("--input", std::string(FOOTHOLD_TEST_DATA_DIR) + "/real/terrain_med.pcd");
    const int repeats = args.get_int("--repeats", 20);
    if (repeats < 1) throw std::runtime_error("--repeats must be at least 1");
    const foothold::Config config = args.has("--config") ? foothold::Config::load(*args.get("--config"))
                                                         : foothold::Config::parse("{}", "(defaults)");
    ts::SegmentationOptions options = ts::options_from_config(config);
    options.threads = args.get_int("--threads", options.threads);
    if (args.has("--pcl-once")) {
      const pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_cloud(new pcl::PointCloud<pcl::PointXYZ>);
      if (pcl::io::loadPCDFile(input, *pcl_cloud) != 0) throw std::runtime_error(input + ": PCL cannot read it");
      const PclTimes t = run_pcl(pcl_cloud, options.threads);
      std::printf("PCL pipeline: %zu points, %zu clusters, %.1f ms\n", pcl_cloud->size(), t.clusters, t.total);
      return 0;
    }
    const foothold::PointCloud cloud = foothold::read_pcd(input);
    if (args.has("--stage-cpu")) {
      print_stage_cpu(cloud, options, repeats);
      return 0;
    }
    std::printf("%s: %zu points, %d threads, median of %d runs (ms; min = fastest total, cpu = process\n"
                "CPU time of all threads per run, cpu min = the least of those)\n",
                input.c_str(), cloud.size(), options.threads, repeats);
    std::printf("%-22s %8s %7s %7s %7s %7s %7s %8s %8s %8s %8s %8s %7s\n", "configuration", "points", "voxel",
                "ground", "normals", "filter", "grow", "polygons", "total", "min", "cpu", "cpu min", "regions");

    double ours_default_ms = 0;
    const double leaves_m[] = {options.voxel.leaf_m, 0.005, 0.01, 0.02};
    for (std::size_t l = 0; l < std::size(leaves_m); ++l) {
      ts::SegmentationOptions run_options = options;
      run_options.voxel.leaf_m = leaves_m[l];
      std::vector<ts::StageTimes> runs;
      std::vector<double> cpu_ms;
      ts::SegmentationResult result;
      for (int r = 0; r < repeats + 1; ++r) {
        const double cpu_start = process_cpu_ms();
        result = ts::segment_terrain(cloud.points, run_options);
        if (r == 0) continue;  // the first run warms caches and heap
        cpu_ms.push_back(process_cpu_ms() - cpu_start);
        runs.push_back(result.timing_ms);
      }
      const ts::StageTimes m = median_times(runs);
      double min_total = runs.front().total;
      for (const ts::StageTimes& t : runs) min_total = std::min(min_total, t.total);
      char label[64];
      std::snprintf(label, sizeof label, l == 0 ? "config (leaf %.1f cm)" : "leaf %.1f cm", leaves_m[l] * 100);
      print_row(label, m, min_total, median(cpu_ms), *std::min_element(cpu_ms.begin(), cpu_ms.end()),
                result.points_A.size(), result.regions.size());
      if (l == 0) ours_default_ms = m.total;
    }

    if (!args.has("--no-pcl")) {
      const int pcl_repeats = args.get_int("--pcl-repeats", 3);
      const pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_cloud = foothold::to_pcl(cloud);
      std::vector<double> voxel, normals, grow, total;
      std::size_t clusters = 0;
      for (int r = 0; r < pcl_repeats; ++r) {
        const PclTimes t = run_pcl(pcl_cloud, options.threads);
        voxel.push_back(t.voxel);
        normals.push_back(t.normals);
        grow.push_back(t.grow);
        total.push_back(t.total);
        clusters = t.clusters;
      }
      std::printf("%-22s %8s %7.2f %7s %7.2f %7s %7.2f %8s %8.2f %8s %8s %8s %7zu\n", "PCL (leaf 1.0 cm)", "",
                  median(voxel), "-", median(normals), "-", median(grow), "-", median(total), "", "", "", clusters);
      std::printf("PCL pipeline / ours (default config): %.1fx\n", median(total) / ours_default_ms);
    }
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
  return 0;
}
