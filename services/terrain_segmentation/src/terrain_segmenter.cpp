#include "foothold/terrain_segmentation/terrain_segmenter.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "foothold/terrain_segmentation/ground.hpp"
#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/parallel.hpp"
#include "foothold/terrain_segmentation/crack_split.hpp"
#include "foothold/terrain_segmentation/polygon_fitting.hpp"
#include "foothold/terrain_segmentation/region_grower.hpp"
#include "foothold/terrain_segmentation/robust_normal_estimator.hpp"
#include "foothold/terrain_segmentation/voxel_grid.hpp"

namespace foothold::terrain_segmentation {
namespace {

class StageClock {
 public:
  /// Milliseconds since the previous call (or construction).
  double lap_ms() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

std::vector<Eigen::Vector3f> crop_around(const std::vector<Eigen::Vector3f>& points,
                                         const Eigen::Vector3f& center, const Eigen::Vector3f& up,
                                         double radius_m) {
  const float radius_sq = static_cast<float>(radius_m * radius_m);
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3f offset = p - center;
    if ((offset - offset.dot(up) * up).squaredNorm() <= radius_sq) kept.push_back(p);
  }
  return kept;
}

void rotate_region(const Eigen::Matrix3f& R, PlanarRegion* region) {
  auto rotate_all = [&](Polygon3* polygon) {
    for (Eigen::Vector3f& p : *polygon) p = R * p;
  };
  region->normal = R * region->normal;  // d is unchanged: the frames share their origin
  rotate_all(&region->hull);
  rotate_all(&region->rectangle);
  rotate_all(&region->outline);
  for (Polygon3& piece : region->convex_pieces) rotate_all(&piece);
  region->R_rectangle = R * region->R_rectangle;
  region->rectangle_center = R * region->rectangle_center;
}

// Each point of `indices` onto the plane, along its beam from the viewpoint or straight down
// the normal, whichever lands nearer the region's centre. Along the beam is where a face's
// return was (range noise moves it along the beam); but a return that is not on the face
// (the foot of the next step's riser, 1 cm up and within eps_d) lands 2 to 3 cm past the
// tread that way, and straight down on the riser. Both err outwards only, so the inner
// one is the better. Beams grazing the plane (under 5 deg) or moving a point more than 10
// cm keep the straight projection.
void project_onto_plane(const Plane& plane, const Eigen::Vector3f& viewpoint, const std::vector<uint32_t>& indices,
                        std::vector<Eigen::Vector3f>* points) {
  constexpr float kMinSine = 0.0872f;  // sin 5 deg
  constexpr float kMaxShift_m = 0.10f;
  if (indices.empty()) return;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  for (uint32_t i : indices) centre += (*points)[i];
  centre /= static_cast<float>(indices.size());
  for (uint32_t i : indices) {
    Eigen::Vector3f& p = (*points)[i];
    const float distance = plane.distance(p);
    const Eigen::Vector3f beam = p - viewpoint;
    const float length = beam.norm();
    const float along_normal = plane.normal.dot(beam);
    const Eigen::Vector3f straight = p - distance * plane.normal;
    if (length > 0 && std::abs(along_normal) >= kMinSine * length &&
        std::abs(distance / along_normal) * length <= kMaxShift_m) {
      const Eigen::Vector3f along_beam = p - (distance / along_normal) * beam;
      p = (along_beam - centre).squaredNorm() < (straight - centre).squaredNorm() ? along_beam : straight;
    } else {
      p = straight;
    }
  }
}

}  // namespace

SegmentationResult segment_terrain(const std::vector<Eigen::Vector3f>& points_C,
                                   const SegmentationOptions& options,
                                   const std::optional<Eigen::Vector3f>& up_C,
                                   const Eigen::Isometry3f& X_CS,
                                   const std::optional<Eigen::Vector3f>& viewpoint_C) {
  StageClock clock;
  SegmentationResult result;
  result.input_points = points_C.size();
  if (points_C.empty()) throw SegmentationError("the cloud is empty");
  if (points_C.size() > options.voxel.max_input_points) {
    std::ostringstream message;
    message << "the cloud has " << points_C.size() << " points, over the limit of "
            << options.voxel.max_input_points;
    throw SegmentationError(message.str());
  }
  if (up_C && !(up_C->allFinite() && up_C->norm() > 1e-6f)) {
    throw SegmentationError("the up vector is zero or not finite");
  }
  if (viewpoint_C && !viewpoint_C->allFinite()) throw SegmentationError("the viewpoint is not finite");
  const int threads = std::max(1, options.threads);

  // Optional crop, around the stance frame.
  std::vector<Eigen::Vector3f> cropped;
  const std::vector<Eigen::Vector3f>* source = &points_C;
  if (options.crop.radius_m > 0) {
    cropped = crop_around(points_C, X_CS.translation(),
                          up_C ? up_C->normalized() : Eigen::Vector3f::UnitZ(), options.crop.radius_m);
    source = &cropped;
  }

  // 1. Voxel grid; a cloud that would keep too many points gets a coarser leaf.
  std::vector<Eigen::Vector3f> points;
  double leaf_m = options.voxel.leaf_m;
  while (!voxel_downsample(*source, leaf_m, options.voxel.max_points, &points, threads)) {
    leaf_m *= 2;
    std::ostringstream note;
    note << "over " << options.voxel.max_points << " voxels: leaf enlarged to " << leaf_m << " m";
    result.notes.push_back(note.str());
  }
  result.leaf_m = leaf_m;
  if (points.empty()) {
    throw SegmentationError(source == &cropped ? "no finite point within the crop radius"
                                               : "the cloud has no finite point");
  }
  result.timing_ms.voxel = clock.lap_ms();

  // 2. Up, then ground removal in the up-aligned frame A.
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  if (up_C) {
    up = up_C->normalized();
  } else if (const std::optional<Eigen::Vector3f> found = estimate_up(points, options.up, threads)) {
    up = *found;
  } else {
    result.notes.push_back("no dominant plane found: using the cloud's z axis as up");
  }
  result.up = up;
  result.R_AC = Eigen::Quaternionf::FromTwoVectors(up, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3f R_AC = result.R_AC;
  parallel_for(points.size(), threads, 16384, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) points[i] = R_AC * points[i];
  });
  const GroundModel ground = find_ground(points, options.ground, threads);
  std::vector<Eigen::Vector3f> working, ground_points;
  working.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    (ground.is_ground[i] ? ground_points : working).push_back(points[i]);
  }
  if (options.ground.mode != SegmentationOptions::Ground::Mode::kOff && !ground.plane) {
    result.notes.push_back("no ground plane found: nothing removed");
  }
  result.timing_ms.ground = clock.lap_ms();

  // 3. Robust normals over bounded neighbourhoods.
  // Each run of columns gets its normals as soon as its lists are complete, on the thread
  // that built them.
  const RobustNormalEstimator estimator(options.normals, options.neighborhood.radius_m, threads);
  std::vector<Eigen::Vector3f> normals;
  std::vector<float> residual_m;
  RobustNormalEstimator::start(working.size(), &normals, &residual_m);
  std::vector<std::vector<float>> normal_scratch(static_cast<std::size_t>(threads));
  const Neighborhoods neighbors = build_neighborhoods(
      &working, options.neighborhood, threads,
      [&](const Neighborhoods& lists, std::size_t begin, std::size_t end, int thread) {
        estimator.estimate_range(working, lists, begin, end, &normals, &residual_m,
                                 &normal_scratch[static_cast<std::size_t>(thread)]);
      });
  result.timing_ms.normals = clock.lap_ms();

  // 4. Filter by normal.
  const std::vector<uint8_t> eligible = filter_by_normal(normals, options.filter);
  result.timing_ms.filter = clock.lap_ms();

  // 5. Planar region growing (Algorithm 2).
  std::vector<int> labels;
  const std::vector<GrownRegion> grown =
      RegionGrower(options.grow, threads).grow(working, normals, residual_m, eligible, neighbors, &labels);
  result.timing_ms.grow = clock.lap_ms();

  // 6. Polygons, one region per task; with a viewpoint, each region's points go onto its
  // plane along their beams where that is the inner choice.
  const Eigen::Vector3f stance_x_A = result.R_AC * X_CS.linear().col(0);
  const PolygonFitter fitter(options.polygons);
  std::vector<Eigen::Vector3f> on_planes;
  if (viewpoint_C) {
    on_planes = working;
    const Eigen::Vector3f viewpoint_A = result.R_AC * *viewpoint_C;
    for (const GrownRegion& region : grown) project_onto_plane(region.plane, viewpoint_A, region.points, &on_planes);
  }
  const std::vector<Eigen::Vector3f>& polygon_points = viewpoint_C ? on_planes : working;
  // The ground, when reported, is the largest region by far (half the crop's points): it
  // goes first, so one thread fits its outline while the other fits the block tops.
  const bool fit_ground = options.ground.report_as_region && ground.plane && ground_points.size() >= 3;
  const std::size_t first_region = fit_ground ? 1 : 0;
  std::vector<PlanarRegion> fitted(grown.size());
  std::vector<uint8_t> usable(grown.size(), 0);
  PlanarRegion ground_region;
  bool ground_usable = false;
  parallel_for(grown.size() + first_region, threads, 1, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t task = begin; task < end; ++task) {
      if (task < first_region) {
        std::vector<uint32_t> all(ground_points.size());
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<uint32_t>(i);
        Plane plane;
        float rms = 0;
        ground_usable = fit_plane(ground_points, &all, Eigen::Vector3f::UnitZ(), &plane, &rms) &&
                        fitter.fit(ground_points, all, plane, stance_x_A, &ground_region);
        ground_region.num_points = static_cast<int>(ground_points.size());
        ground_region.rms_m = rms;
        ground_region.is_ground = true;
        continue;
      }
      const std::size_t r = task - first_region;
      usable[r] = fitter.fit(polygon_points, grown[r].points, grown[r].plane, stance_x_A, &fitted[r]);
      fitted[r].num_points = static_cast<int>(grown[r].points.size());
      fitted[r].rms_m = grown[r].rms_m;
    }
  });
  std::vector<int> new_label(grown.size(), kLabelNone);
  int degenerate = 0;
  for (std::size_t r = 0; r < grown.size(); ++r) {
    if (!usable[r]) {
      ++degenerate;
      continue;
    }
    new_label[r] = static_cast<int>(result.regions.size());
    fitted[r].id = new_label[r];
    result.regions.push_back(std::move(fitted[r]));
  }
  if (degenerate > 0) {
    result.notes.push_back(std::to_string(degenerate) +
                           " region(s) dropped: collinear points, or under min_area_m2 or min_width_m");
  }
  for (int& label : labels) {
    if (label >= 0) label = new_label[static_cast<std::size_t>(label)];
  }
  if (ground_usable) {
    ground_region.id = static_cast<int>(result.regions.size());
    result.regions.push_back(std::move(ground_region));
  }
  result.points_A = std::move(working);
  result.labels = std::move(labels);
  result.points_A.insert(result.points_A.end(), ground_points.begin(), ground_points.end());
  result.labels.resize(result.points_A.size(), kLabelGround);
  if (const int cuts = split_pieces_at_cracks(result.points_A, options.polygons.cracks,
                                              options.polygons.min_piece_area_m2, &result.regions)) {
    result.notes.push_back(std::to_string(cuts) + " convex piece(s) cut at cracks seen below them");
  }
  const Eigen::Matrix3f R_CA = result.R_AC.transpose();
  for (PlanarRegion& region : result.regions) rotate_region(R_CA, &region);
  result.timing_ms.polygons = clock.lap_ms();
  result.timing_ms.total = result.timing_ms.voxel + result.timing_ms.ground + result.timing_ms.normals +
                           result.timing_ms.filter + result.timing_ms.grow + result.timing_ms.polygons;
  return result;
}

}  // namespace foothold::terrain_segmentation
