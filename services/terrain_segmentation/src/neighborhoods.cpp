#include "foothold/terrain_segmentation/neighborhoods.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <new>
#include <utility>

#include <sys/mman.h>

#include "foothold/terrain_segmentation/cell_hash.hpp"
#include "foothold/terrain_segmentation/parallel.hpp"

namespace foothold::terrain_segmentation {
namespace {
// On a surface the ball covers about a third of the 3 x 3 columns it is searched in: 4
// candidates per wanted neighbour fill the list where the ball holds enough points.
constexpr uint32_t kCandidatesPerNeighbor = 4;
constexpr int kRings = 8;

// The lists are the largest buffer of a segmentation (100 bytes a point) and written once:
// in 2 MiB pages where the kernel offers them (transparent huge pages on request), a
// fresh process takes a few page faults for them instead of one per 4 KiB (a quarter of
// the one-shot's faults on terrain_med.pcd).
uint32_t* allocate_lists(std::size_t entries) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  const std::size_t bytes = std::max<std::size_t>(1, entries * sizeof(uint32_t));
  const bool huge = bytes >= kHugePage;
  void* memory = huge ? std::aligned_alloc(kHugePage, (bytes + kHugePage - 1) / kHugePage * kHugePage)
                      : std::malloc(bytes);
  if (!memory) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  if (huge) madvise(memory, bytes, MADV_HUGEPAGE);  // advice only: without huge pages, plain pages
#endif
  return static_cast<uint32_t*>(memory);
}
}  // namespace

void Neighborhoods::Free::operator()(uint32_t* p) const { std::free(p); }

Neighborhoods build_neighborhoods(std::vector<Eigen::Vector3f>* points,
                                  const SegmentationOptions::Neighborhood& options, int threads) {
  const std::size_t n = points->size();
  const float radius = static_cast<float>(options.radius_m);
  const float radius_sq = radius * radius;
  const float inv_cell = 1.0f / radius;
  const int k = std::max(1, options.max_neighbors);

  // Points are sorted by vertical column of cells (edge = radius), then by cell height: a
  // column's neighbours are found with 9 hash lookups per column rather than 27 per cell,
  // which matters because each lookup is a cache miss.
  // A 5 cm column holds about ten points of a LIDAR sweep: start the table at that, not at
  // one column per point (the fresh memory of an oversized table is most of its cost).
  CellHashMap columns(n / 8);
  std::vector<int32_t> column_of_point(n);
  std::vector<int32_t> cell_z(n);
  std::vector<Eigen::Vector2i> column_coords;
  column_coords.reserve(n / 8);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3i c = cell_of((*points)[i], inv_cell);
    const int32_t id = columns.insert(cell_key(c.x(), c.y(), 0));
    if (static_cast<std::size_t>(id) == column_coords.size()) column_coords.emplace_back(c.x(), c.y());
    column_of_point[i] = id;
    cell_z[i] = c.z();
  }
  const std::size_t num_columns = column_coords.size();
  std::vector<uint32_t> column_start(num_columns + 1, 0);
  for (int32_t id : column_of_point) ++column_start[static_cast<std::size_t>(id) + 1];
  for (std::size_t c = 0; c < num_columns; ++c) column_start[c + 1] += column_start[c];
  std::vector<int32_t> sorted_z(n);
  {
    std::vector<uint32_t> order(n);
    std::vector<uint32_t> fill(column_start.begin(), column_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[column_of_point[i]]++] = static_cast<uint32_t>(i);
    for (std::size_t c = 0; c < num_columns; ++c) {
      std::sort(order.begin() + column_start[c], order.begin() + column_start[c + 1],
                [&](uint32_t a, uint32_t b) { return cell_z[a] < cell_z[b]; });
    }
    std::vector<Eigen::Vector3f> sorted(n);
    for (std::size_t i = 0; i < n; ++i) {
      sorted[i] = (*points)[order[i]];
      sorted_z[i] = cell_z[order[i]];
    }
    points->swap(sorted);
  }
  const Eigen::Vector3f* pts_data = points->data();

  Neighborhoods result;
  result.stride = k;
  // Not value-initialized: only the first count[i] entries of a list are written and read.
  result.index.reset(allocate_lists(n * static_cast<std::size_t>(k)));
  result.count.resize(n);

  const int workers = std::max(1, threads);
  // The strided scan below tests fewer than 2 * kCandidatesPerNeighbor * k + 9 candidates.
  const float rings_per_sq_m = static_cast<float>(kRings) / radius_sq;
  auto ring_of = [rings_per_sq_m](float d_sq) {
    return std::min(kRings - 1, static_cast<int>(d_sq * rings_per_sq_m));
  };
  const std::size_t max_candidates = 2 * kCandidatesPerNeighbor * static_cast<std::size_t>(k) + 16;
  std::vector<std::vector<std::pair<float, uint32_t>>> scratch(static_cast<std::size_t>(workers));
  for (auto& s : scratch) s.resize(max_candidates);

  parallel_for(num_columns, workers, 32, [&](std::size_t begin, std::size_t end, int thread) {
    std::vector<std::pair<float, uint32_t>>& candidates = scratch[static_cast<std::size_t>(thread)];
    // Per neighbour column: its points, and the window of them within one cell of height,
    // which only moves up as the query point does.
    struct Window {
      uint32_t first, last, lo, hi;
    };
    std::array<Window, 9> windows;
    for (std::size_t c = begin; c < end; ++c) {
      int num_windows = 0;
      const Eigen::Vector2i& cc = column_coords[c];
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy) {
          const int32_t id = columns.find(cell_key(cc.x() + dx, cc.y() + dy, 0));
          if (id != CellHashMap::kMissing) {
            windows[num_windows++] = {column_start[id], column_start[id + 1], column_start[id], column_start[id]};
          }
        }
      for (uint32_t i = column_start[c]; i < column_start[c + 1]; ++i) {
        const Eigen::Vector3f p = pts_data[i];
        const int32_t z = sorted_z[i];
        uint32_t total = 0;
        for (int w = 0; w < num_windows; ++w) {
          Window& win = windows[w];
          while (win.lo < win.last && sorted_z[win.lo] < z - 1) ++win.lo;
          if (win.hi < win.lo) win.hi = win.lo;
          while (win.hi < win.last && sorted_z[win.hi] <= z + 1) ++win.hi;
          total += win.hi - win.lo;
        }
        // Dense neighbourhoods (near the sensor) would cost hundreds of distance tests for a
        // list capped at k anyway: test an evenly strided subset of about
        // kCandidatesPerNeighbor * k candidates instead, the same stratified subsample.
        const uint32_t stride = std::max<uint32_t>(1, total / (kCandidatesPerNeighbor * static_cast<uint32_t>(k)));
        std::pair<float, uint32_t>* found = candidates.data();
        std::size_t m = 0;
        uint32_t skip = i % stride;  // vary the subset between neighbouring points
        for (int w = 0; w < num_windows; ++w) {
          uint32_t j = windows[w].lo + skip;
          const uint32_t hi = windows[w].hi;
          for (; j < hi; j += stride) {
            // Branch-free: whether a candidate is inside is a coin flip for the predictor.
            const float d_sq = (pts_data[j] - p).squaredNorm();
            found[m] = {d_sq, j};
            m += static_cast<std::size_t>((d_sq <= radius_sq) & (j != i));
          }
          skip = j - hi;
        }
        if (m > static_cast<std::size_t>(k)) {
          // Evenly spaced picks over the column-ordered list: a spatially stratified subsample.
          for (int t = 0; t < k; ++t) found[t] = found[(static_cast<std::size_t>(2 * t + 1) * m) / (2 * static_cast<std::size_t>(k))];
          m = static_cast<std::size_t>(k);
        }
        // Nearest first, by a counting sort over kRings rings of equal area: a comparison
        // sort of the list cost as much as finding it (its branches are unpredictable).
        std::array<uint16_t, kRings + 1> ring_start{};
        for (std::size_t t = 0; t < m; ++t) ++ring_start[ring_of(found[t].first) + 1];
        for (int b = 0; b < kRings; ++b) ring_start[b + 1] += ring_start[b];
        uint32_t* out = result.index.get() + static_cast<std::size_t>(i) * k;
        for (std::size_t t = 0; t < m; ++t) out[ring_start[ring_of(found[t].first)]++] = found[t].second;
        result.count[i] = static_cast<uint16_t>(m);
      }
    }
  });
  return result;
}

}  // namespace foothold::terrain_segmentation
