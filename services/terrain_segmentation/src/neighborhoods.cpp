#include "foothold/terrain_segmentation/neighborhoods.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <new>
#include <string>
#include <utility>

#include <sys/mman.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FOOTHOLD_HAVE_AVX512_PATH 1
#endif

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

// The candidates inside the ball, in order: out_d_sq / out_index[0 .. returned) get d_sq[t]
// and index[t] for every t < n with d_sq[t] <= radius_sq and index[t] != self. Both outputs
// need room for n + 16 entries (the vector versions write whole vectors).
std::size_t keep_inside_scalar(const float* d_sq, const uint32_t* index, std::size_t n, float radius_sq,
                               uint32_t self, float* out_d_sq, uint32_t* out_index) {
  std::size_t m = 0;
  for (std::size_t t = 0; t < n; ++t) {
    // Branch-free: whether a candidate is inside is a coin flip for the predictor.
    out_d_sq[m] = d_sq[t];
    out_index[m] = index[t];
    m += static_cast<std::size_t>((d_sq[t] <= radius_sq) & (index[t] != self));
  }
  return m;
}

#ifdef FOOTHOLD_HAVE_AVX512_PATH
// Where the CPU has AVX-512, a compress instruction keeps 16 candidates at once where the loop
// above takes six instructions per candidate; with the distances computed in the same pass
// the neighbourhood search of terrain_med.pcd went from 13 to 9.5 ms (one thread). The
// compress goes to a register and the register to memory: a compress straight to memory is
// microcoded on some AMD cores. The lists are the same as the scalar code's.
// FOOTHOLD_SIMD=scalar takes the scalar path anyway (the test of both on one machine).
bool cpu_has_avx512() {
  const char* simd = std::getenv("FOOTHOLD_SIMD");
  if (simd && std::string(simd) == "scalar") return false;
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");
}

__attribute__((target("avx512f"))) inline __mmask16 first_lanes(std::size_t left) {
  return left >= 16 ? __mmask16{0xFFFF} : static_cast<__mmask16>((1u << left) - 1);
}

// Appends the valid lanes within the radius and not the query point itself to out_*; returns how many.
__attribute__((target("avx512f"))) inline std::size_t keep_lanes_inside(__mmask16 valid, __m512 d_sq, __m512i index,
                                                                        __m512 radius_sq, __m512i self,
                                                                        float* out_d_sq, uint32_t* out_index) {
  const __mmask16 inside =
      _mm512_mask_cmp_ps_mask(valid, d_sq, radius_sq, _CMP_LE_OQ) & _mm512_cmpneq_epi32_mask(index, self);
  _mm512_storeu_ps(out_d_sq, _mm512_maskz_compress_ps(inside, d_sq));
  _mm512_storeu_si512(out_index, _mm512_maskz_compress_epi32(inside, index));
  return static_cast<std::size_t>(__builtin_popcount(inside));
}

// keep_inside_scalar().
__attribute__((target("avx512f"))) std::size_t keep_inside_avx512(const float* d_sq, const uint32_t* index,
                                                                  std::size_t n, float radius_sq, uint32_t self,
                                                                  float* out_d_sq, uint32_t* out_index) {
  const __m512 radius = _mm512_set1_ps(radius_sq);
  const __m512i self_index = _mm512_set1_epi32(static_cast<int>(self));
  std::size_t m = 0;
  for (std::size_t t = 0; t < n; t += 16) {
    const __mmask16 valid = first_lanes(n - t);
    const __m512 d = _mm512_maskz_loadu_ps(valid, d_sq + t);
    const __m512i j = _mm512_maskz_loadu_epi32(valid, index + t);
    m += keep_lanes_inside(valid, d, j, radius, self_index, out_d_sq + m, out_index + m);
  }
  return m;
}

// keep_inside_scalar() of the candidates at (x, y, z)[0 .. n), their squared distances to p computed
// on the way as the scalar code computes them, (dx dx + dy dy) + dz dz, with no fused
// multiply-add (the *_round forms are never contracted into one).
__attribute__((target("avx512f"))) std::size_t keep_inside_ball_avx512(const float* x, const float* y,
                                                                       const float* z, const uint32_t* index,
                                                                       std::size_t n, const Eigen::Vector3f& p,
                                                                       float radius_sq, uint32_t self,
                                                                       float* out_d_sq, uint32_t* out_index) {
  constexpr int kRound = _MM_FROUND_CUR_DIRECTION;
  const __m512 px = _mm512_set1_ps(p.x()), py = _mm512_set1_ps(p.y()), pz = _mm512_set1_ps(p.z());
  const __m512 radius = _mm512_set1_ps(radius_sq);
  const __m512i self_index = _mm512_set1_epi32(static_cast<int>(self));
  std::size_t m = 0;
  for (std::size_t t = 0; t < n; t += 16) {
    const __mmask16 valid = first_lanes(n - t);
    const __m512 dx = _mm512_maskz_sub_round_ps(valid, _mm512_maskz_loadu_ps(valid, x + t), px, kRound);
    const __m512 dy = _mm512_maskz_sub_round_ps(valid, _mm512_maskz_loadu_ps(valid, y + t), py, kRound);
    const __m512 dz = _mm512_maskz_sub_round_ps(valid, _mm512_maskz_loadu_ps(valid, z + t), pz, kRound);
    const __m512 xy = _mm512_maskz_add_round_ps(valid, _mm512_maskz_mul_round_ps(valid, dx, dx, kRound),
                                                _mm512_maskz_mul_round_ps(valid, dy, dy, kRound), kRound);
    const __m512 d = _mm512_maskz_add_round_ps(valid, xy, _mm512_maskz_mul_round_ps(valid, dz, dz, kRound), kRound);
    const __m512i j = _mm512_maskz_loadu_epi32(valid, index + t);
    m += keep_lanes_inside(valid, d, j, radius, self_index, out_d_sq + m, out_index + m);
  }
  return m;
}

// order_by_ring()'s order (stable within a ring): each ring's entries compressed out of the
// list 16 at a time, the rings computed as there (one multiply, a truncation). The counting
// sort's increments are a chain through memory: this took 6 % off the search on
// terrain_med.pcd (`--stage-cpu`).
__attribute__((target("avx512f"))) void order_by_ring_avx512(const float* d_sq, const uint32_t* index,
                                                               std::size_t m, float rings_per_sq_m, int32_t* ring,
                                                               uint32_t* out) {
  const __m512 scale = _mm512_set1_ps(rings_per_sq_m);
  const __m512i last_ring = _mm512_set1_epi32(kRings - 1);
  for (std::size_t t = 0; t < m; t += 16) {
    const __mmask16 valid = first_lanes(m - t);
    const __m512 scaled = _mm512_maskz_mul_ps(valid, _mm512_maskz_loadu_ps(valid, d_sq + t), scale);
    const __m512i r = _mm512_maskz_min_epi32(valid, _mm512_maskz_cvttps_epi32(valid, scaled), last_ring);
    _mm512_mask_storeu_epi32(ring + t, valid, r);
  }
  std::size_t written = 0;
  for (int b = 0; b < kRings && written < m; ++b) {
    const __m512i wanted = _mm512_set1_epi32(b);
    for (std::size_t t = 0; t < m; t += 16) {
      const __mmask16 valid = first_lanes(m - t);
      const __mmask16 in_ring = _mm512_mask_cmpeq_epi32_mask(valid, _mm512_maskz_loadu_epi32(valid, ring + t), wanted);
      const __m512i kept = _mm512_maskz_compress_epi32(in_ring, _mm512_maskz_loadu_epi32(valid, index + t));
      const int count = __builtin_popcount(in_ring);
      _mm512_mask_storeu_epi32(out + written, static_cast<__mmask16>((1u << count) - 1), kept);
      written += static_cast<std::size_t>(count);
    }
  }
}
#else
bool cpu_has_avx512() { return false; }
#endif

// keep_inside_scalar(), by AVX-512 where `avx512`.
std::size_t keep_inside(bool avx512, const float* d_sq, const uint32_t* index, std::size_t n, float radius_sq,
                        uint32_t self, float* out_d_sq, uint32_t* out_index) {
#ifdef FOOTHOLD_HAVE_AVX512_PATH
  if (avx512) return keep_inside_avx512(d_sq, index, n, radius_sq, self, out_d_sq, out_index);
#endif
  return keep_inside_scalar(d_sq, index, n, radius_sq, self, out_d_sq, out_index);
}

// keep_inside() of the candidates at (x, y, z)[0 .. n), with their squared distances to p
// (d_sq: room for n).
std::size_t keep_inside_ball(bool avx512, const float* x, const float* y, const float* z, const uint32_t* index,
                             std::size_t n, const Eigen::Vector3f& p, float radius_sq, uint32_t self, float* d_sq,
                             float* out_d_sq, uint32_t* out_index) {
#ifdef FOOTHOLD_HAVE_AVX512_PATH
  if (avx512) return keep_inside_ball_avx512(x, y, z, index, n, p, radius_sq, self, out_d_sq, out_index);
#endif
  for (std::size_t t = 0; t < n; ++t) {  // no branch, no dependence between candidates: vectorizes
    const float dx = x[t] - p.x(), dy = y[t] - p.y(), dz = z[t] - p.z();
    d_sq[t] = dx * dx + dy * dy + dz * dz;
  }
  return keep_inside_scalar(d_sq, index, n, radius_sq, self, out_d_sq, out_index);
}

// index[0 .. m) nearest first into out, by ring (kRings rings of equal area within the ball:
// ring = d_sq * rings_per_sq_m, truncated), stable within a ring: a counting sort, or
// order_by_ring_avx512() where `avx512`. A comparison sort of the list cost as much as
// finding it (its branches are unpredictable). ring and ring32: room for m.
void order_by_ring(bool avx512, const float* d_sq, const uint32_t* index, std::size_t m, float rings_per_sq_m,
                   uint8_t* ring, int32_t* ring32, uint32_t* out) {
#ifdef FOOTHOLD_HAVE_AVX512_PATH
  if (avx512) {
    order_by_ring_avx512(d_sq, index, m, rings_per_sq_m, ring32, out);
    return;
  }
#endif
  (void)ring32;
  std::array<uint16_t, kRings + 1> ring_start{};
  for (std::size_t t = 0; t < m; ++t) {
    ring[t] = static_cast<uint8_t>(std::min(kRings - 1, static_cast<int>(d_sq[t] * rings_per_sq_m)));
    ++ring_start[ring[t] + 1];
  }
  for (int b = 0; b < kRings; ++b) ring_start[b + 1] += ring_start[b];
  for (std::size_t t = 0; t < m; ++t) out[ring_start[ring[t]]++] = index[t];
}

}  // namespace

void Neighborhoods::Free::operator()(uint32_t* p) const { std::free(p); }

Neighborhoods build_neighborhoods(std::vector<Eigen::Vector3f>* points,
                                  const SegmentationOptions::Neighborhood& options, int threads,
                                  const ListsReady& on_lists) {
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
  const int workers = std::max(1, threads);
  std::vector<uint64_t> column_key(n);
  parallel_for(n, workers, 8192, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3i c = cell_of((*points)[i], inv_cell);
      column_key[i] = cell_key(c.x(), c.y(), 0);
      cell_z[i] = c.z();
    }
  });
  // Serial: column ids in order of first appearance, and each column's count (at
  // column_start[id + 1]). A point is mostly in the column of the point before it (clouds
  // come in scan order): that one is not looked up again.
  std::vector<uint32_t> column_start(1, 0);
  column_start.reserve(n / 8 + 2);
  uint64_t previous_key = ~uint64_t{0};
  int32_t previous_id = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (column_key[i] != previous_key) {
      previous_key = column_key[i];
      previous_id = columns.insert(previous_key);
      if (static_cast<std::size_t>(previous_id) == column_coords.size()) {
        const Eigen::Vector3i c = cell_of((*points)[i], inv_cell);
        column_coords.emplace_back(c.x(), c.y());
        column_start.push_back(0);
      }
    }
    column_of_point[i] = previous_id;
    ++column_start[static_cast<std::size_t>(previous_id) + 1];
  }
  const std::size_t num_columns = column_coords.size();
  for (std::size_t c = 0; c < num_columns; ++c) column_start[c + 1] += column_start[c];
  std::vector<int32_t> sorted_z(n);
  // Coordinates also as separate arrays, so that the distances of a run's candidates are
  // computed four or sixteen at a time.
  std::vector<float> xs(n), ys(n), zs(n);
  {
    std::vector<uint32_t> order(n);
    std::vector<uint32_t> fill(column_start.begin(), column_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[column_of_point[i]]++] = static_cast<uint32_t>(i);
    std::vector<Eigen::Vector3f> sorted(n);
    parallel_for(num_columns, workers, 256, [&](std::size_t begin, std::size_t end, int) {
      for (std::size_t c = begin; c < end; ++c) {
        std::sort(order.begin() + column_start[c], order.begin() + column_start[c + 1],
                  [&](uint32_t a, uint32_t b) { return cell_z[a] < cell_z[b]; });
        for (uint32_t i = column_start[c]; i < column_start[c + 1]; ++i) {
          const Eigen::Vector3f& p = (*points)[order[i]];
          sorted[i] = p;
          xs[i] = p.x();
          ys[i] = p.y();
          zs[i] = p.z();
          sorted_z[i] = cell_z[order[i]];
        }
      }
    });
    points->swap(sorted);
  }

  Neighborhoods result;
  result.stride = k;
  // Not value-initialized: only the first count[i] entries of a list are written and read.
  result.index.reset(allocate_lists(n * static_cast<std::size_t>(k)));
  result.count.resize(n);

  const float rings_per_sq_m = static_cast<float>(kRings) / radius_sq;
  // The strided scan below tests fewer than 2 * kCandidatesPerNeighbor * k + 9 candidates.
  const std::size_t max_tested = 2 * kCandidatesPerNeighbor * static_cast<std::size_t>(k) + 16;
  struct Scratch {
    // The candidates of one run of points (the points of a column in one cell of height
    // share their 3 x 3 x 3 cells): the windows' points one after the other, in scan order.
    std::vector<float> x, y, z;
    std::vector<uint32_t> index;
    // Per query point: squared distances of the tested candidates, then those inside.
    std::vector<float> d_sq, found_d_sq;
    std::vector<uint32_t> tested, found;
    std::vector<uint8_t> ring;  // ring of each kept neighbour
    std::vector<int32_t> ring32;  // the same, for the AVX-512 path
  };
  std::vector<Scratch> scratch(static_cast<std::size_t>(workers));
  for (Scratch& s : scratch) {
    for (auto* v : {&s.x, &s.y, &s.z}) v->resize(max_tested);
    s.index.resize(max_tested);
    s.d_sq.resize(max_tested);
    s.tested.resize(max_tested);
    s.found_d_sq.resize(max_tested + 16);
    s.found.resize(max_tested + 16);
    s.ring.resize(static_cast<std::size_t>(k));
    s.ring32.resize(static_cast<std::size_t>(k) + 16);
  }

  const bool avx512 = cpu_has_avx512();
  parallel_for(num_columns, workers, 32, [&](std::size_t begin, std::size_t end, int thread) {
    Scratch& s = scratch[static_cast<std::size_t>(thread)];
    const float r_sq = radius_sq;
    // Per neighbour column: its points, and the window of them within one cell of height,
    // which only moves up as the query points do.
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
      for (uint32_t run_begin = column_start[c]; run_begin < column_start[c + 1];) {
        const int32_t cz = sorted_z[run_begin];
        uint32_t run_end = run_begin + 1;
        while (run_end < column_start[c + 1] && sorted_z[run_end] == cz) ++run_end;
        uint32_t total = 0;
        for (int w = 0; w < num_windows; ++w) {
          Window& win = windows[w];
          while (win.lo < win.last && sorted_z[win.lo] < cz - 1) ++win.lo;
          if (win.hi < win.lo) win.hi = win.lo;
          while (win.hi < win.last && sorted_z[win.hi] <= cz + 1) ++win.hi;
          total += win.hi - win.lo;
        }
        // Dense neighbourhoods (near the sensor) would cost hundreds of distance tests for a
        // list capped at k anyway: test an evenly strided subset of about
        // kCandidatesPerNeighbor * k candidates instead, the same stratified subsample.
        const uint32_t stride = std::max<uint32_t>(1, total / (kCandidatesPerNeighbor * static_cast<uint32_t>(k)));
        // With stride 1 every point of the run tests every candidate: gathered once, they are
        // scanned as one contiguous array.
        if (stride == 1) {  // then total < max_tested
          std::size_t gathered = 0;
          for (int w = 0; w < num_windows; ++w) {
            for (uint32_t j = windows[w].lo; j < windows[w].hi; ++j, ++gathered) {
              s.x[gathered] = xs[j];
              s.y[gathered] = ys[j];
              s.z[gathered] = zs[j];
              s.index[gathered] = j;
            }
          }
        }
        float* const d_sq = s.d_sq.data();
        uint32_t* const tested = s.tested.data();
        float* const found_d_sq = s.found_d_sq.data();
        uint32_t* const found = s.found.data();
        uint8_t* const ring = s.ring.data();
        for (uint32_t i = run_begin; i < run_end; ++i) {
          const Eigen::Vector3f p(xs[i], ys[i], zs[i]);
          std::size_t m = 0;
          if (stride == 1) {
            m = keep_inside_ball(avx512, s.x.data(), s.y.data(), s.z.data(), s.index.data(), total, p, r_sq, i, d_sq,
                                 found_d_sq, found);
          } else {
            std::size_t num_tested = 0;
            uint32_t skip = i % stride;  // vary the subset between neighbouring points
            for (int w = 0; w < num_windows; ++w) {
              uint32_t j = windows[w].lo + skip;
              const uint32_t hi = windows[w].hi;
              for (; j < hi; j += stride, ++num_tested) {
                const float dx = xs[j] - p.x(), dy = ys[j] - p.y(), dz = zs[j] - p.z();
                d_sq[num_tested] = dx * dx + dy * dy + dz * dz;
                tested[num_tested] = j;
              }
              skip = j - hi;
            }
            m = keep_inside(avx512, d_sq, tested, num_tested, r_sq, i, found_d_sq, found);
          }
          if (m > static_cast<std::size_t>(k)) {
            // Evenly spaced picks over the column-ordered list: a spatially stratified subsample.
            // Pick t is (2t + 1) m / 2k, stepped as quotient and remainder: a 64-bit division
            // per pick was 9 % of the search on terrain_med.pcd.
            const std::size_t denominator = 2 * static_cast<std::size_t>(k);
            const std::size_t step_quotient = 2 * m / denominator, step_remainder = 2 * m % denominator;
            std::size_t pick = m / denominator, remainder = m % denominator;
            for (int t = 0; t < k; ++t) {
              found_d_sq[t] = found_d_sq[pick];
              found[t] = found[pick];
              pick += step_quotient;
              remainder += step_remainder;
              const bool carry = remainder >= denominator;
              pick += carry;
              remainder -= carry ? denominator : 0;
            }
            m = static_cast<std::size_t>(k);
          }
          // Nearest first.
          order_by_ring(avx512, found_d_sq, found, m, rings_per_sq_m, ring, s.ring32.data(),
                        result.index.get() + static_cast<std::size_t>(i) * k);
          result.count[i] = static_cast<uint16_t>(m);
        }
        run_begin = run_end;
      }
    }
    if (on_lists) on_lists(result, column_start[begin], column_start[end], thread);
  });
  return result;
}

}  // namespace foothold::terrain_segmentation
