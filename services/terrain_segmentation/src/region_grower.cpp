#include "foothold/terrain_segmentation/region_grower.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <utility>

#include <Eigen/Eigenvalues>

#include "foothold/terrain_segmentation/parallel.hpp"
#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {
namespace {
// Below this many points the least-squares plane is noisier than the seed's robust normal.
constexpr int kMinPointsToRefit = 10;
// Loops over a region's points in growing's (breadth-first) order ask for the neighbour list
// of the point this many places ahead (the lists are scattered in that order).
constexpr std::size_t kPrefetchAhead = 6;
// A region absorbs adjacent regions of at most 1 / kFragmentShare its size. (At 1 / 4, a
// block top took in a coplanar one beyond a lower block, through the fragments at the edges
// between them, on the simulated lab course.)
constexpr std::size_t kFragmentShare = 8;
// Two regions are cut along the line where their planes meet when at least this many points
// touch the other region, the line through those points (principal direction) runs within
// 20 degrees of it and their centre lies within kMaxCreaseOffset_m of it: on the simulated
// DRC peak's ridge 0.4 and 1.0 cm; where growing stopped at the distance test instead
// (heights eps_d apart, a ramp's leak onto a rolled pallet) 2 to 3 cm.
constexpr int kMinCreaseContacts = 10;
const float kMinCreaseAlignmentCos = static_cast<float>(std::cos(20.0 * 3.14159265358979323846 / 180.0));
constexpr float kMaxCreaseOffset_m = 0.015f;
// The cut reaches this far beyond the touching stretch, and across the line this far beyond
// where growing could have run.
constexpr float kCreaseMargin_m = 0.05f;

// The eligible points by increasing residual, ties by index: what sorting (residual, index)
// pairs gives, from a stable radix sort on the residuals' bits (IEEE order is integer order
// for non-negative floats): linear in the seeds, where std::sort on the pairs took 1 to 2 %
// of a whole segmentation.
std::vector<uint32_t> seeds_by_residual(const std::vector<float>& residual_m, const std::vector<uint8_t>& eligible) {
  std::vector<uint32_t> order, scratch;
  std::vector<uint32_t> keys(residual_m.size());
  for (std::size_t i = 0; i < residual_m.size(); ++i) {
    if (!eligible[i]) continue;
    std::memcpy(&keys[i], &residual_m[i], sizeof(float));
    order.push_back(static_cast<uint32_t>(i));
  }
  scratch.resize(order.size());
  constexpr int kDigitBits = 11;
  constexpr uint32_t kBuckets = 1u << kDigitBits;
  std::vector<uint32_t> count(kBuckets);
  for (int shift = 0; shift < 32; shift += kDigitBits) {
    std::fill(count.begin(), count.end(), 0u);
    for (uint32_t i : order) ++count[(keys[i] >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (uint32_t& c : count) {
      const uint32_t here = c;
      c = sum;
      sum += here;
    }
    for (uint32_t i : order) scratch[count[(keys[i] >> shift) & (kBuckets - 1)]++] = i;
    order.swap(scratch);
  }
  return order;
}

}  // namespace

// Grow::max_gap_m. A link longer than that must pass over the surface: near each of the
// points a quarter, half and three quarters of the way along it (within kBridgeShare of its
// length) lies a return with a normal within eps_d of the surface, among the neighbours of
// the link's start. A link across a crack between coplanar blocks (4 to 5 cm) has one of them
// over the crack, where the only returns are a few displaced by the range noise or mixed at
// the edges (the middle alone is not enough: a link from inside the far top has its middle
// near the far edge); on a top sampled 1 to 2 cm apart most long links pass, and growing
// reaches the others' points through shorter ones.
class GapTest {
 public:
  GapTest(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& eligible,
          const Neighborhoods& neighbors, double max_gap_m, float max_distance)
      : points_(points), eligible_(eligible), neighbors_(neighbors),
        min_link_sq_(static_cast<float>(max_gap_m * max_gap_m)), max_distance_(max_distance),
        enabled_(max_gap_m > 0) {}
  // off_surface(k): point k's distance from the surface the link lies on. Every link is
  // bridged while the test is off (max_gap_m 0).
  template <typename OffSurface>
  bool bridged(uint32_t from, uint32_t to, OffSurface&& off_surface) const {
    if (!enabled_) return true;
    const Eigen::Vector2f a = points_[from].head<2>(), b = points_[to].head<2>();
    const float length_sq = (b - a).squaredNorm();
    if (length_sq <= min_link_sq_) return true;
    const float reach_sq = kBridgeShare * kBridgeShare * length_sq;
    const uint32_t* ids = neighbors_.of(from);
    const int count = neighbors_.size_of(from);
    // Each of kStations points along the link needs a return of the surface near it.
    uint32_t found = 0;
    for (int j = 0; j < count && found != kAllStations; ++j) {
      const uint32_t k = ids[j];
      if (k == to || !eligible_[k] || !(std::abs(off_surface(k)) < max_distance_)) continue;
      const Eigen::Vector2f q = points_[k].head<2>();
      for (int s = 0; s < kStations; ++s) {
        const float t = static_cast<float>(s + 1) / static_cast<float>(kStations + 1);
        if ((q - (a + t * (b - a))).squaredNorm() < reach_sq) found |= 1u << s;
      }
    }
    return found == kAllStations;
  }
  // A link between two points of different regions, for adjacency: the surface is the
  // height halfway between its ends.
  bool bridged(uint32_t from, uint32_t to) const {
    const float mid_z = 0.5f * (points_[from].z() + points_[to].z());
    return bridged(from, to, [&](uint32_t k) { return points_[k].z() - mid_z; });
  }

 private:
  static constexpr float kBridgeShare = 0.25f;
  static constexpr int kStations = 3;
  static constexpr uint32_t kAllStations = (1u << kStations) - 1;
  const std::vector<Eigen::Vector3f>& points_;
  const std::vector<uint8_t>& eligible_;
  const Neighborhoods& neighbors_;
  float min_link_sq_;
  float max_distance_;
  bool enabled_;
};

namespace {

// The regions adjacent to region r (labels of its points' neighbours, other than r, over a
// link that gap bridges), sorted, each once: stamp[b] == r marks b as listed.
void list_adjacent(const std::vector<uint32_t>& members, int r, const std::vector<int>& labels,
                   const Neighborhoods& neighbors, const GapTest& gap, std::vector<int>* stamp,
                   std::vector<int>* adjacent) {
  adjacent->clear();
  const int* label = labels.data();
  int* listed = stamp->data();
  for (std::size_t t = 0; t < members.size(); ++t) {
    if (t + kPrefetchAhead < members.size()) neighbors.prefetch(members[t + kPrefetchAhead]);  // growing's order
    const uint32_t m = members[t];
    const uint32_t* ids = neighbors.of(m);
    const int count = neighbors.size_of(m);
    for (int j = 0; j < count; ++j) {
      const int b = label[ids[j]];
      if (b < 0 || b == r || listed[b] == r) continue;
      if (!gap.bridged(m, ids[j])) continue;
      listed[b] = r;
      adjacent->push_back(b);
    }
  }
  std::sort(adjacent->begin(), adjacent->end());
}

// For the large regions (large_id[r] >= 0, numbered 0, 1, ... in region order):
// adjacent[r], the large regions their points' neighbours belong to, sorted, and
// boundary[r], their points with a neighbour in any other region, in index order. One pass
// over the points in index order, one contiguous range per thread, merged in order: the
// neighbour lists are read as a stream (in a region's own order each one was a cache
// miss). Links are bits of a large x large bit matrix.
void link_large_regions(const std::vector<int>& labels, const Neighborhoods& neighbors,
                        const std::vector<int>& large_id, std::size_t num_large, int threads,
                        std::vector<std::vector<int>>* adjacent, std::vector<std::vector<uint32_t>>* boundary) {
  const std::size_t n = labels.size();
  adjacent->assign(large_id.size(), {});
  boundary->assign(large_id.size(), {});
  if (num_large == 0) return;
  const std::size_t words = (num_large + 63) / 64;
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(n / 4096) + 1));
  std::vector<std::vector<uint64_t>> bits(static_cast<std::size_t>(workers),
                                          std::vector<uint64_t>(num_large * words, 0));
  std::vector<std::vector<std::vector<uint32_t>>> found(static_cast<std::size_t>(workers),
                                                        std::vector<std::vector<uint32_t>>(num_large));
  const int* label = labels.data();
  parallel_for(static_cast<std::size_t>(workers), workers, 1, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t w = begin; w < end; ++w) {
      uint64_t* matrix = bits[w].data();
      for (std::size_t i = n * w / workers; i < n * (w + 1) / workers; ++i) {
        if (label[i] < 0) continue;
        const int a = large_id[static_cast<std::size_t>(label[i])];
        if (a < 0) continue;
        uint64_t* row = matrix + static_cast<std::size_t>(a) * words;
        const uint32_t* ids = neighbors.of(i);
        bool on_boundary = false;
        for (int j = 0; j < neighbors.size_of(i); ++j) {
          const int other = label[ids[j]];
          if (other < 0 || other == label[i]) continue;
          on_boundary = true;
          const int b = large_id[static_cast<std::size_t>(other)];
          if (b >= 0) row[b >> 6] |= uint64_t{1} << (b & 63);
        }
        if (on_boundary) found[w][static_cast<std::size_t>(a)].push_back(static_cast<uint32_t>(i));
      }
    }
  });
  std::vector<int> region_of(num_large);
  for (std::size_t r = 0; r < large_id.size(); ++r) {
    if (large_id[r] >= 0) region_of[static_cast<std::size_t>(large_id[r])] = static_cast<int>(r);
  }
  for (std::size_t a = 0; a < num_large; ++a) {
    const std::size_t r = static_cast<std::size_t>(region_of[a]);
    for (std::size_t k = 0; k < words; ++k) {
      uint64_t word = 0;
      for (const std::vector<uint64_t>& matrix : bits) word |= matrix[a * words + k];
      for (; word; word &= word - 1) {
        (*adjacent)[r].push_back(region_of[k * 64 + static_cast<std::size_t>(__builtin_ctzll(word))]);
      }
    }
    for (const std::vector<std::vector<uint32_t>>& part : found) {
      (*boundary)[r].insert((*boundary)[r].end(), part[a].begin(), part[a].end());
    }
  }
}

// Point i's neighbourhood centroid: the point and its neighbours, all of them or (eligible
// non-null) only the eligible ones.
Eigen::Vector3f neighborhood_centroid(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>* eligible,
                                      const Neighborhoods& neighbors, std::size_t i) {
  const uint32_t* ids = neighbors.of(i);
  const int count = neighbors.size_of(i);
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  int used = 1;
  for (int j = 0; j < count; ++j) {
    if (eligible && !(*eligible)[ids[j]]) continue;
    sum += points[ids[j]] - points[i];
    ++used;
  }
  return points[i] + sum / static_cast<float>(used);
}

// Two regions whose boundary runs along the line where their planes meet (a crease, like the
// DRC peak's ridge) are cut along that line: growing let one run over the other until the
// distance test failed (5 cm at 16 deg, 8.6 cm at 10 deg). A point on the other's side goes
// to the other when within eps_d of its plane, else to none. A boundary that crosses the
// line or runs beside it (a pitched ramp meeting a rolled pallet: a step along most of it,
// the same height only where the line crosses) says nothing about where either ends: no cut.
// boundary[r]: the points of region r with a neighbour in another region.
void cut_along_crease(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                      const std::vector<std::vector<uint32_t>>& boundary, std::size_t a, std::size_t b, float max_distance,
                      std::vector<GrownRegion>* regions, std::vector<int>* labels, std::vector<uint8_t>* changed) {
  const Plane& plane_a = (*regions)[a].plane;
  const Plane& plane_b = (*regions)[b].plane;
  // g = height of plane b minus height of plane a (up = +z): the crease is g = 0.
  const Eigen::Vector3f g = Eigen::Vector3f(plane_a.normal.x(), plane_a.normal.y(), plane_a.d) / plane_a.normal.z() -
                            Eigen::Vector3f(plane_b.normal.x(), plane_b.normal.y(), plane_b.d) / plane_b.normal.z();
  const float gradient = std::hypot(g.x(), g.y());
  if (!(gradient > 1e-6f)) return;
  const Eigen::Vector2f direction(-g.y() / gradient, g.x() / gradient);
  const auto across = [&](const Eigen::Vector3f& p) { return (g.x() * p.x() + g.y() * p.y() + g.z()) / gradient; };
  // The boundary: points of either with a neighbour in the other.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sum_sq = Eigen::Matrix2d::Zero();
  int contacts = 0;
  float along_lo = std::numeric_limits<float>::infinity(), along_hi = -along_lo;
  for (const std::size_t r : {a, b}) {
    const int other = static_cast<int>(r == a ? b : a);
    for (uint32_t m : boundary[r]) {
      if ((*labels)[m] != static_cast<int>(r)) continue;
      const uint32_t* ids = neighbors.of(m);
      bool touches = false;
      for (int j = 0; j < neighbors.size_of(m) && !touches; ++j) touches = (*labels)[ids[j]] == other;
      if (!touches) continue;
      ++contacts;
      const Eigen::Vector2d q = points[m].head<2>().cast<double>();
      sum += q;
      sum_sq += q * q.transpose();
      const float t = direction.dot(points[m].head<2>());
      along_lo = std::min(along_lo, t);
      along_hi = std::max(along_hi, t);
    }
  }
  if (contacts < kMinCreaseContacts) return;
  const Eigen::Vector2d centre = sum / contacts;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(sum_sq / contacts - centre * centre.transpose());
  if (std::abs(solver.eigenvectors().col(1).dot(direction.cast<double>())) < kMinCreaseAlignmentCos) return;
  if (std::abs(across(Eigen::Vector3f(static_cast<float>(centre.x()), static_cast<float>(centre.y()), 0.0f))) >
      kMaxCreaseOffset_m) {
    return;
  }
  // Growing ran at most eps_d / sin(angle) past the crease, along the stretch where they touch.
  const float cos_ab = plane_a.normal.dot(plane_b.normal);
  const float reach = max_distance / std::sqrt(std::max(1e-6f, 1.0f - cos_ab * cos_ab)) + kCreaseMargin_m;
  along_lo -= kCreaseMargin_m;
  along_hi += kCreaseMargin_m;
  const auto in_window = [&](const Eigen::Vector3f& p, float offset) {
    const float t = direction.dot(p.head<2>());
    return std::abs(offset) <= reach && t >= along_lo && t <= along_hi;
  };
  // Each region's side: where most of its points in that window lie.
  float side[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const std::size_t r = k == 0 ? a : b;
    for (uint32_t m : (*regions)[r].points) {
      if ((*labels)[m] != static_cast<int>(r)) continue;
      const float offset = across(points[m]);
      if (in_window(points[m], offset)) side[k] += offset > 0 ? 1.0f : -1.0f;
    }
  }
  if (!(side[0] * side[1] < 0)) return;
  for (int k = 0; k < 2; ++k) {
    const std::size_t r = k == 0 ? a : b, other = k == 0 ? b : a;
    const Plane& other_plane = (*regions)[other].plane;
    for (uint32_t m : (*regions)[r].points) {
      if ((*labels)[m] != static_cast<int>(r)) continue;
      const float offset = across(points[m]);
      if (offset * side[k] >= 0 || !in_window(points[m], offset)) continue;
      (*labels)[m] = std::abs(other_plane.distance(points[m])) < max_distance ? static_cast<int>(other) : kLabelNone;
      (*changed)[r] = (*changed)[other] = 1;
    }
  }
}

// eligible[i] cleared for the eligible points at the foot of a steep face (Grow::min_foot_lift_m).
void drop_feet_of_steep_faces(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                              const Neighborhoods& neighbors, float min_foot_lift_m, int threads,
                              std::vector<uint8_t>* eligible) {
  const std::size_t n = points.size();
  std::vector<uint8_t> foot(n, 0);
  const uint8_t* is_eligible = eligible->data();
  parallel_for(n, threads, 4096, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      if (!is_eligible[i]) continue;
      const uint32_t* ids = neighbors.of(i);
      const int count = neighbors.size_of(i);
      Eigen::Vector3f sum_eligible = Eigen::Vector3f::Zero(), sum_steep = Eigen::Vector3f::Zero();
      int num_eligible = 1, num_steep = 0;  // the point itself is eligible
      for (int j = 0; j < count; ++j) {
        const uint32_t k = ids[j];
        if (is_eligible[k]) {
          sum_eligible += points[k] - points[i];
          ++num_eligible;
        } else if (normals[k].squaredNorm() > 0.5f) {
          sum_steep += points[k] - points[i];
          ++num_steep;
        }
      }
      if (num_steep == 0) continue;
      const Eigen::Vector3f eligible_centroid = sum_eligible / static_cast<float>(num_eligible);
      const Eigen::Vector3f with_normal_centroid =
          (sum_eligible + sum_steep) / static_cast<float>(num_eligible + num_steep);
      foot[i] = normals[i].dot(with_normal_centroid - eligible_centroid) > min_foot_lift_m;
    }
  });
  for (std::size_t i = 0; i < n; ++i) {
    if (foot[i]) (*eligible)[i] = 0;
  }
}

// Returns without a normal (fewer than normals.min_neighbors neighbours, or all of them on
// one scan line: a quarter of the far block tops' returns) join the region of a neighbour
// when within max_distance of its plane: Algorithm 2's distance test, without the normal
// test they cannot take. Two passes: along a scan line a joined return makes the next one
// adjacent. Only regions of min_points take any (fragments have no plane yet); the planes
// of those that did are refitted.
void adopt_points_without_normal(const std::vector<Eigen::Vector3f>& points,
                                 const std::vector<Eigen::Vector3f>& normals, const Neighborhoods& neighbors,
                                 float max_distance, int min_points, int threads,
                                 std::vector<GrownRegion>* regions, std::vector<int>* labels) {
  constexpr int kPasses = 2;
  const std::size_t n = points.size();
  std::vector<uint8_t> changed(regions->size(), 0);
  std::vector<std::pair<uint32_t, int>> joins;
  // Each pass reads the labels as they were before it: its scan runs on all threads, in
  // fixed slices whose joins are applied in index order.
  constexpr std::size_t kSlices = 8;
  std::array<std::vector<std::pair<uint32_t, int>>, kSlices> slice_joins;
  for (int pass = 0; pass < kPasses; ++pass) {
    parallel_for(kSlices, threads, 1, [&](std::size_t begin, std::size_t end, int) {
      for (std::size_t slice = begin; slice < end; ++slice) {
        std::vector<std::pair<uint32_t, int>>& found = slice_joins[slice];
        found.clear();
        for (std::size_t i = n * slice / kSlices; i < n * (slice + 1) / kSlices; ++i) {
          if ((*labels)[i] != kLabelNone || normals[i].squaredNorm() > 0.5f) continue;
          const uint32_t* ids = neighbors.of(i);
          const int count = neighbors.size_of(i);
          float best = max_distance;
          int into = kLabelNone;
          for (int j = 0; j < count; ++j) {
            const int r = (*labels)[ids[j]];
            if (r < 0 || static_cast<int>((*regions)[static_cast<std::size_t>(r)].points.size()) < min_points) continue;
            const float distance = std::abs((*regions)[static_cast<std::size_t>(r)].plane.distance(points[i]));
            if (distance < best) {
              best = distance;
              into = r;
            }
          }
          if (into != kLabelNone) found.emplace_back(static_cast<uint32_t>(i), into);
        }
      }
    });
    joins.clear();
    for (const auto& found : slice_joins) joins.insert(joins.end(), found.begin(), found.end());
    for (const auto& [i, r] : joins) {
      (*labels)[i] = r;
      (*regions)[static_cast<std::size_t>(r)].points.push_back(i);
      changed[static_cast<std::size_t>(r)] = 1;
    }
  }
  for (std::size_t r = 0; r < regions->size(); ++r) {
    if (!changed[r]) continue;
    GrownRegion& region = (*regions)[r];
    Plane refined;
    float rms = 0;
    if (fit_plane(points, &region.points, Eigen::Vector3f::UnitZ(), &refined, &rms)) {
      region.plane = refined;
      region.rms_m = rms;
    }
  }
}

}  // namespace

std::vector<GrownRegion> RegionGrower::grow(const std::vector<Eigen::Vector3f>& points,
                                            const std::vector<Eigen::Vector3f>& normals,
                                            const std::vector<float>& residual_m,
                                            const std::vector<uint8_t>& eligible_by_normal,
                                            const Neighborhoods& neighbors,
                                            std::vector<int>* labels) const {
  const std::size_t n = points.size();
  labels->assign(n, kLabelNone);
  std::vector<uint8_t> eligible(eligible_by_normal);
  if (options_.min_foot_lift_m > 0) {
    drop_feet_of_steep_faces(points, normals, neighbors, static_cast<float>(options_.min_foot_lift_m), threads_,
                             &eligible);
  }
  const std::vector<uint32_t> seeds = seeds_by_residual(residual_m, eligible);
  // Grow::smooth_normals: a point's own normal carries the LIDAR's noise, its
  // neighbourhood's mean a fifth of it.
  std::vector<Eigen::Vector3f> smoothed;
  if (options_.smooth_normals) {
    smoothed.resize(n);
    parallel_for(n, threads_, 4096, [&](std::size_t begin, std::size_t end, int) {
      for (std::size_t i = begin; i < end; ++i) {
        if (eligible[i]) smoothed[i] = neighborhood_centroid(normals, &eligible, neighbors, i).normalized();
      }
    });
  }
  const std::vector<Eigen::Vector3f>& grow_normal = options_.smooth_normals ? smoothed : normals;

  // closed: not eligible, or taken by the region being grown, a kept one or
  // (absorb_fragments) a fragment waiting to be absorbed (one byte to test per candidate).
  // may_seed: cleared for every point of a region, kept or discarded, so a noisy patch seeds
  // at most once per point.
  std::vector<uint8_t> closed(n);
  for (std::size_t i = 0; i < n; ++i) closed[i] = !eligible[i];
  std::vector<uint8_t> may_seed(eligible);
  const float max_distance = static_cast<float>(options_.max_plane_distance_m);
  const float min_cos = static_cast<float>(std::cos(options_.max_angle_deg * 3.14159265358979323846 / 180.0));
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();

  // The neighbourhood centroids the later passes test, computed beside the growing (which
  // is serial) on the other threads: of all neighbours for the fragments' test, of the
  // eligible ones for the release (beside a block edge the others are its side, below
  // the edge, and every edge point would seem to leave the plane).
  const bool absorb_test = options_.absorb_fragments && options_.fragment_centroid_distance_m > 0;
  const bool release = options_.release_centroid_distance_m > 0;
  std::vector<Eigen::Vector3f> centroid_all(absorb_test ? n : 0), centroid_eligible(release ? n : 0);
  const auto compute_centroids = [&](int workers) {
    parallel_for(n, workers, 4096, [&](std::size_t begin, std::size_t end, int) {
      for (std::size_t i = begin; i < end; ++i) {
        if (!eligible[i]) continue;
        if (absorb_test) centroid_all[i] = neighborhood_centroid(points, nullptr, neighbors, i);
        if (release) centroid_eligible[i] = neighborhood_centroid(points, &eligible, neighbors, i);
      }
    });
  };
  std::thread beside;
  if (threads_ > 1) beside = std::thread(compute_centroids, threads_ - 1);
  struct JoinOnExit {  // also when growing throws
    std::thread& thread;
    ~JoinOnExit() {
      if (thread.joinable()) thread.join();
    }
  } join_on_exit{beside};

  const GapTest gap{points, eligible, neighbors, options_.max_gap_m, max_distance};
  std::vector<GrownRegion> regions;
  std::vector<uint32_t> members;  // also the breadth-first queue
  members.reserve(n);
  IncrementalPlaneEstimator estimator;
  std::vector<uint32_t> open_list(static_cast<std::size_t>(std::max(1, neighbors.stride)));
  uint32_t* const open = open_list.data();
  for (const uint32_t seed : seeds) {
    if (!may_seed[seed] || closed[seed]) continue;
    estimator.reset();
    estimator.add(points[seed]);
    Plane plane;
    plane.normal = grow_normal[seed];
    plane.d = -plane.normal.dot(points[seed]);
    members.clear();
    members.push_back(seed);
    closed[seed] = 1;
    int next_fit = kMinPointsToRefit;
    for (std::size_t head = 0; head < members.size(); ++head) {
      if (head + kPrefetchAhead < members.size()) neighbors.prefetch(members[head + kPrefetchAhead]);
      const uint32_t current = members[head];
      const uint32_t* ids = neighbors.of(current);
      const int count = neighbors.size_of(current);
      // The open neighbours first, without a branch: most are closed already (each point is
      // in two dozen lists), in no pattern the predictor could learn. A neighbour open now can
      // only be closed by its own acceptance below (a list holds each point once), so the
      // tests see the same candidates in the same order.
      int num_open = 0;
      for (int j = 0; j < count; ++j) {
        open[num_open] = ids[j];
        num_open += !closed[ids[j]];
      }
      for (int j = 0; j < num_open; ++j) {  // nearest first
        const uint32_t candidate = open[j];
        if (std::abs(plane.distance(points[candidate])) >= max_distance) continue;
        if (grow_normal[candidate].dot(plane.normal) < min_cos) continue;
        if (!gap.bridged(current, candidate, [&](uint32_t k) { return plane.distance(points[k]); })) continue;
        closed[candidate] = 1;
        members.push_back(candidate);
        estimator.add(points[candidate]);
        if (estimator.count() >= next_fit) {
          Plane refined;
          if (estimator.fit(up, &refined)) plane = refined;
          next_fit = estimator.count() + std::max(1, estimator.count() / 10);
        }
      }
    }
    for (uint32_t m : members) may_seed[m] = 0;
    // Fragments under min_points get no plane: they can only join a larger region.
    GrownRegion region;
    const bool fragment = static_cast<int>(members.size()) < options_.min_points;
    if (fragment ? !options_.absorb_fragments : !estimator.fit(up, &region.plane, &region.rms_m)) {
      for (uint32_t m : members) closed[m] = 0;  // all eligible
      continue;
    }
    region.points = members;
    const int label = static_cast<int>(regions.size());
    for (uint32_t m : members) (*labels)[m] = label;
    regions.push_back(std::move(region));
  }
  if (beside.joinable()) {
    beside.join();
  } else {
    compute_centroids(1);
  }
  if (options_.absorb_fragments) {
    absorb_fragments(points, neighbors, centroid_all, gap, &regions, labels);
  }
  if (options_.split_creases) split_creases(points, neighbors, &regions, labels);
  if (release) release_off_plane(points, neighbors, centroid_eligible, &regions, labels);
  adopt_points_without_normal(points, normals, neighbors, max_distance, options_.min_points, threads_, &regions,
                              labels);

  // Small regions go now, after the fragments of a surface have joined it.
  std::vector<GrownRegion> kept;
  std::vector<int> new_label(regions.size(), kLabelNone);
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (static_cast<int>(regions[r].points.size()) < options_.min_points) continue;
    new_label[r] = static_cast<int>(kept.size());
    kept.push_back(std::move(regions[r]));
  }
  for (int& label : *labels) {
    if (label >= 0) label = new_label[static_cast<std::size_t>(label)];
  }
  return kept;
}

void RegionGrower::absorb_fragments(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                                    const std::vector<Eigen::Vector3f>& centroid, const GapTest& gap,
                                    std::vector<GrownRegion>* regions,
                                    std::vector<int>* labels) const {
  const std::size_t num_regions = regions->size();
  if (num_regions < 2) return;
  // Adjacency is listed only for the regions that take part: the large ones (min_points)
  // up front, on all threads, from the labels growing left, and each fragment once absorbed,
  // from the current labels (a 150k-point sweep has ten thousand fragments and a hundred
  // thousand links among them). A neighbour absorbed before a list is used shows in it as
  // itself (a large region's list) or as the region that took it (a fragment's): both have
  // an owner by then and are skipped alike.
  std::vector<int> stamp(num_regions, -1);
  std::vector<int> adjacent;
  std::vector<uint32_t> large;
  for (std::size_t r = 0; r < num_regions; ++r) {
    if (static_cast<int>((*regions)[r].points.size()) >= options_.min_points) large.push_back(static_cast<uint32_t>(r));
  }
  std::vector<std::vector<int>> large_adjacent(num_regions);
  {
    std::vector<std::vector<int>> stamps(static_cast<std::size_t>(std::max(1, threads_)),
                                         std::vector<int>(num_regions, -1));
    parallel_for(large.size(), threads_, 1, [&](std::size_t begin, std::size_t end, int thread) {
      for (std::size_t k = begin; k < end; ++k) {
        list_adjacent((*regions)[large[k]].points, static_cast<int>(large[k]), *labels, neighbors, gap,
                      &stamps[static_cast<std::size_t>(thread)], &large_adjacent[large[k]]);
      }
    });
  }

  // Largest first, each region takes in the adjacent fragments that lie on its plane, then
  // the fragments adjacent to those, and so on.
  std::vector<int> order(num_regions);
  for (std::size_t r = 0; r < num_regions; ++r) order[r] = static_cast<int>(r);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (*regions)[a].points.size() > (*regions)[b].points.size();
  });
  const float max_distance = static_cast<float>(options_.max_plane_distance_m);
  const bool centroid_test = options_.fragment_centroid_distance_m > 0;
  const float max_centroid_distance = static_cast<float>(options_.fragment_centroid_distance_m);
  std::vector<int> owner(num_regions, -1);
  // A fragment that failed against a plane fails again until the plane changes (a version
  // per absorption): it is often queued again through each fragment beside it.
  std::vector<int> failed_at(num_regions, -1);
  int version = 0;
  std::vector<int> queue;
  for (int big : order) {
    if (owner[big] >= 0) continue;
    if (static_cast<int>((*regions)[big].points.size()) < options_.min_points) break;  // the rest are fragments
    owner[big] = big;
    ++version;
    GrownRegion& into = (*regions)[big];
    IncrementalPlaneEstimator estimator;
    for (uint32_t m : into.points) estimator.add(points[m]);
    queue.assign(large_adjacent[big].begin(), large_adjacent[big].end());
    while (!queue.empty()) {
      const int small = queue.back();
      queue.pop_back();
      GrownRegion& from = (*regions)[small];
      // Only fragments, under an eighth of the region's size: two faces that growing kept
      // apart stay apart (coplanar block tops with a lower one between them are adjacent
      // through the fragments at its edges).
      if (owner[small] >= 0 || failed_at[small] == version ||
          kFragmentShare * from.points.size() > into.points.size()) {
        continue;
      }
      // Algorithm 2's distance test, for a whole fragment: its points within eps_d of this
      // plane (all but a tenth, for the noise). Not its own plane: a fragment is often a strip
      // along one scan line, whose plane the noise tilts at will (10 to 16 degrees on the
      // simulated courses), while a neighbour of another tilt or height fails the distances.
      std::size_t near = 0, centred = 0;
      for (uint32_t m : from.points) {
        near += std::abs(into.plane.distance(points[m])) < max_distance;
        // All neighbours: a strip of fragments over a crease or down an edge shows in them.
        if (centroid_test) centred += std::abs(into.plane.distance(centroid[m])) < max_centroid_distance;
      }
      // And the surface around them on the plane too: a strip just over a crease passes the
      // distances, not the centroids.
      if (10 * near < 9 * from.points.size() || (centroid_test && 10 * centred < 8 * from.points.size())) {
        failed_at[small] = version;
        continue;
      }
      owner[small] = big;
      ++version;
      if (static_cast<int>(from.points.size()) >= options_.min_points) {
        adjacent.swap(large_adjacent[small]);
      } else {
        list_adjacent(from.points, small, *labels, neighbors, gap, &stamp, &adjacent);
      }
      for (uint32_t m : from.points) {
        estimator.add(points[m]);
        (*labels)[m] = big;
      }
      into.points.insert(into.points.end(), from.points.begin(), from.points.end());
      from.points.clear();
      queue.insert(queue.end(), adjacent.begin(), adjacent.end());
      Plane refined;
      float rms = 0;
      if (estimator.fit(Eigen::Vector3f::UnitZ(), &refined, &rms)) {
        into.plane = refined;
        into.rms_m = rms;
      }
    }
  }
}

void RegionGrower::split_creases(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                                 std::vector<GrownRegion>* regions, std::vector<int>* labels) const {
  const std::size_t num_regions = regions->size();
  if (num_regions < 2) return;
  const float max_cos = static_cast<float>(std::cos(options_.min_crease_angle_deg * 3.14159265358979323846 / 180.0));
  const float max_distance = static_cast<float>(options_.max_plane_distance_m);
  const auto big = [&](int r) {
    return static_cast<int>((*regions)[static_cast<std::size_t>(r)].points.size()) >= options_.min_points;
  };
  // Every pair of adjacent regions at least min_crease_angle_deg apart; planes are refitted
  // only after all cuts.
  std::vector<uint8_t> changed(num_regions, 0);
  // Each large region's adjacent large regions and boundary points (a neighbour in another
  // region, in index order).
  std::vector<int> large_id(num_regions, -1);
  std::size_t num_large = 0;
  for (std::size_t r = 0; r < num_regions; ++r) {
    if (big(static_cast<int>(r))) large_id[r] = static_cast<int>(num_large++);
  }
  std::vector<std::vector<int>> adjacent;
  std::vector<std::vector<uint32_t>> boundary;
  link_large_regions(*labels, neighbors, large_id, num_large, threads_, &adjacent, &boundary);
  for (std::size_t a = 0; a < num_regions; ++a) {
    for (const int b : adjacent[a]) {
      if (static_cast<std::size_t>(b) <= a) continue;
      if ((*regions)[a].plane.normal.dot((*regions)[static_cast<std::size_t>(b)].plane.normal) > max_cos) continue;
      cut_along_crease(points, neighbors, boundary, a, static_cast<std::size_t>(b), max_distance, regions, labels, &changed);
    }
  }
  // Membership from the labels, and the changed regions' planes refitted.
  for (std::size_t r = 0; r < num_regions; ++r) {
    if (changed[r]) (*regions)[r].points.clear();
  }
  for (std::size_t i = 0; i < labels->size(); ++i) {
    const int r = (*labels)[i];
    if (r >= 0 && changed[static_cast<std::size_t>(r)]) (*regions)[static_cast<std::size_t>(r)].points.push_back(static_cast<uint32_t>(i));
  }
  for (std::size_t r = 0; r < num_regions; ++r) {
    GrownRegion& region = (*regions)[r];
    if (!changed[r] || region.points.size() < 3) continue;
    Plane refined;
    float rms = 0;
    if (fit_plane(points, &region.points, Eigen::Vector3f::UnitZ(), &refined, &rms)) {
      region.plane = refined;
      region.rms_m = rms;
    }
  }
}

void RegionGrower::release_off_plane(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                                     const std::vector<Eigen::Vector3f>& centroid, std::vector<GrownRegion>* regions,
                                     std::vector<int>* labels) const {
  const float min_release = static_cast<float>(options_.release_centroid_distance_m);
  const auto big = [&](int r) {
    return r >= 0 && static_cast<int>((*regions)[static_cast<std::size_t>(r)].points.size()) >= options_.min_points;
  };
  std::vector<uint8_t> leaves(labels->size(), 0);
  const int* label = labels->data();
  parallel_for(labels->size(), threads_, 4096, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      if (!big(label[i])) continue;
      const GrownRegion& region = (*regions)[static_cast<std::size_t>(label[i])];
      // The centroid of n + 1 points carries 1 / sqrt(n + 1) of their noise: three of those
      // are noise (sparse far neighbourhoods), beyond is a surface that leaves the plane.
      const float noise = 3.0f * region.rms_m / std::sqrt(static_cast<float>(neighbors.size_of(i) + 1));
      leaves[i] = std::abs(region.plane.distance(centroid[i])) > std::max(min_release, noise);
    }
  });
  parallel_for(regions->size(), threads_, 1, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t r = begin; r < end; ++r) {
      GrownRegion& region = (*regions)[r];
      if (!big(static_cast<int>(r))) continue;
      std::size_t kept = 0;
      for (const uint32_t m : region.points) {
        if (leaves[m]) {
          (*labels)[m] = kLabelNone;
        } else {
          region.points[kept++] = m;
        }
      }
      if (kept == region.points.size()) continue;
      region.points.resize(kept);
      Plane refined;
      float rms = 0;
      if (kept >= 3 && fit_plane(points, &region.points, Eigen::Vector3f::UnitZ(), &refined, &rms)) {
        region.plane = refined;
        region.rms_m = rms;
      }
    }
  });
}

}  // namespace foothold::terrain_segmentation
