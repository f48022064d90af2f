#include "foothold/terrain_segmentation/crack_split.hpp"
#include "foothold/terrain_segmentation/polygon_fitting.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>

namespace foothold::terrain_segmentation {
namespace {

// Points bucketed by xy cell (a counting sort), for the points under one piece.
class XyGrid {
 public:
  XyGrid(const std::vector<Eigen::Vector3f>& points, double cell_m) : points_(points) {
    if (points.empty()) return;
    lo_ = hi_ = points.front().head<2>();
    for (const Eigen::Vector3f& p : points) {
      lo_ = lo_.cwiseMin(p.head<2>());
      hi_ = hi_.cwiseMax(p.head<2>());
    }
    // A cloud spread far and wide gets larger cells rather than an unbounded table.
    constexpr double kMaxCells = 4e6;
    cell_m_ = cell_m;
    const Eigen::Vector2f span = hi_ - lo_;
    while ((span.x() / cell_m_ + 1) * (span.y() / cell_m_ + 1) > kMaxCells) cell_m_ *= 2;
    nx_ = static_cast<int>(span.x() / cell_m_) + 1;
    ny_ = static_cast<int>(span.y() / cell_m_) + 1;
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    for (const Eigen::Vector3f& p : points) ++start_[cell_of(p.x(), p.y()) + 1];
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(points.size());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) order_[fill[cell_of(points[i].x(), points[i].y())]++] = static_cast<uint32_t>(i);
  }

  // Calls fn(point) for every point whose cell overlaps [lo, hi] in xy.
  template <typename Fn>
  void for_each_in(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, Fn&& fn) const {
    if (order_.empty()) return;
    const int x0 = std::max(0, static_cast<int>(std::floor((lo.x() - lo_.x()) / cell_m_)));
    const int y0 = std::max(0, static_cast<int>(std::floor((lo.y() - lo_.y()) / cell_m_)));
    const int x1 = std::min(nx_ - 1, static_cast<int>(std::floor((hi.x() - lo_.x()) / cell_m_)));
    const int y1 = std::min(ny_ - 1, static_cast<int>(std::floor((hi.y() - lo_.y()) / cell_m_)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const std::size_t c = static_cast<std::size_t>(y) * nx_ + x;
        for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) fn(points_[order_[k]]);
      }
    }
  }

 private:
  std::size_t cell_of(float x, float y) const {
    const int cx = std::min(nx_ - 1, static_cast<int>((x - lo_.x()) / cell_m_));
    const int cy = std::min(ny_ - 1, static_cast<int>((y - lo_.y()) / cell_m_));
    return static_cast<std::size_t>(cy) * nx_ + cx;
  }

  const std::vector<Eigen::Vector3f>& points_;
  Eigen::Vector2f lo_ = Eigen::Vector2f::Zero(), hi_ = Eigen::Vector2f::Zero();
  float cell_m_ = 0.1f;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> start_, order_;
};

bool inside(const Polygon2& poly, const Eigen::Vector2f& p) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2f e = poly[(i + 1) % poly.size()] - poly[i];
    const Eigen::Vector2f q = p - poly[i];
    if (e.x() * q.y() - e.y() * q.x() < 0.0f) return false;  // counter-clockwise: left of every edge
  }
  return true;
}

// The part of poly where a·p <= b.
Polygon2 clip(const Polygon2& poly, const Eigen::Vector2f& a, float b) {
  Polygon2 out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2f& p = poly[i];
    const Eigen::Vector2f& q = poly[(i + 1) % poly.size()];
    const float fp = a.dot(p) - b, fq = a.dot(q) - b;
    if (fp <= 0) out.push_back(p);
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) out.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return out;
}

struct Crack {
  Eigen::Vector2f normal;  // across the crack
  float lo = 0, hi = 0;    // the band normal·p in [lo, hi] holds its points
  std::size_t count = 0;
};

// The line through the most hole points within tolerance: a sweep over directions 2° apart,
// for each the densest window of the points' offsets across it. Ties keep the first found.
Crack strongest_line(const std::vector<Eigen::Vector2f>& holes, const CrackOptions& options,
                     std::vector<float>* offsets) {
  Crack best;
  const float window = static_cast<float>(2.0 * options.line_tolerance_m);
  constexpr int kDirections = 90;
  for (int k = 0; k < kDirections; ++k) {
    const double theta = M_PI * k / kDirections;
    const Eigen::Vector2f v(static_cast<float>(std::cos(theta)), static_cast<float>(std::sin(theta)));
    offsets->clear();
    for (const Eigen::Vector2f& h : holes) offsets->push_back(v.dot(h));
    std::sort(offsets->begin(), offsets->end());
    std::size_t j = 0;
    for (std::size_t i = 0; i < offsets->size(); ++i) {
      while ((*offsets)[i] - (*offsets)[j] > window) ++j;
      const std::size_t count = i - j + 1;
      if (count > best.count) {
        best.count = count;
        best.normal = v;
        best.lo = (*offsets)[j];
        best.hi = (*offsets)[i];
      }
    }
  }
  if (best.count == 0) return best;
  // The band then takes in every hole point that continues it within the tolerance: a 5 cm
  // crack's two walls are further apart than the window.
  offsets->clear();
  for (const Eigen::Vector2f& h : holes) offsets->push_back(best.normal.dot(h));
  std::sort(offsets->begin(), offsets->end());
  // No wider than a crack region growing can bridge: scattered holes beside it (a block's
  // own side seen at a grazing angle, far across the piece) must not chain into the band.
  const float tolerance = static_cast<float>(options.line_tolerance_m);
  const float widest = static_cast<float>(options.max_width_m);
  const auto first = std::lower_bound(offsets->begin(), offsets->end(), best.lo);
  for (auto it = std::make_reverse_iterator(first);
       it != offsets->rend() && *it >= best.lo - tolerance && best.hi - *it <= widest; ++it)
    best.lo = *it;
  const auto last = std::upper_bound(offsets->begin(), offsets->end(), best.hi);
  for (auto it = last; it != offsets->end() && *it <= best.hi + tolerance && *it - best.lo <= widest; ++it)
    best.hi = *it;
  return best;
}

// Splits `piece` at up to `cracks_left` cracks among `holes` (the hole points inside it),
// appending the pieces it leaves to `out`; returns the cuts made. `tops` are the points on
// the piece's plane: how far apart they stay either side of a line of hole points is the
// crack's width (from the robot's side a crack shows only its far wall).
int split(const Polygon2& piece, std::vector<Eigen::Vector2f> holes, const std::vector<Eigen::Vector2f>& tops,
          int cracks_left, const CrackOptions& options, double min_area_m2, std::vector<Polygon2>* out) {
  std::vector<float> scratch;
  // Lines that are not cracks are set aside one by one; a few of them per piece is plenty.
  constexpr int kMaxLines = 8;
  for (int line = 0; line < kMaxLines && cracks_left > 0 && holes.size() >= options.min_points; ++line) {
    const Crack crack = strongest_line(holes, options, &scratch);
    if (crack.count < options.min_points) break;
    const Eigen::Vector2f& v = crack.normal;
    const Eigen::Vector2f u(-v.y(), v.x());
    float along_lo = 1e30f, along_hi = -1e30f;
    std::vector<Eigen::Vector2f> rest;
    for (const Eigen::Vector2f& h : holes) {
      const float o = v.dot(h);
      if (o >= crack.lo && o <= crack.hi) {
        along_lo = std::min(along_lo, u.dot(h));
        along_hi = std::max(along_hi, u.dot(h));
      } else {
        rest.push_back(h);
      }
    }
    // The widest stretch of the piece without top that the band lies in: the crack itself
    // (points on its walls just below the edge count as top, so the band alone does not
    // show how wide it is), or, where it reaches the piece's edge, the part of the piece
    // that hangs over the crack.
    float piece_lo = 1e30f, piece_hi = -1e30f;
    for (const Eigen::Vector2f& p : piece) {
      piece_lo = std::min(piece_lo, v.dot(p));
      piece_hi = std::max(piece_hi, v.dot(p));
    }
    std::vector<float>& top_offsets = scratch;
    top_offsets.clear();
    for (const Eigen::Vector2f& t : tops) {
      const float a = u.dot(t), o = v.dot(t);
      if (a >= along_lo && a <= along_hi && o > piece_lo && o < piece_hi) top_offsets.push_back(o);
    }
    top_offsets.push_back(piece_lo);
    top_offsets.push_back(piece_hi);
    std::sort(top_offsets.begin(), top_offsets.end());
    const float reach = static_cast<float>(options.line_tolerance_m);
    // The widest stretch without top by the band, allowing up to max_strays returns inside
    // it where the piece's own density would put at least ten times as many; a stretch out
    // to the piece's edge takes none.
    const float tops_per_m = static_cast<float>(top_offsets.size() - 2) / std::max(piece_hi - piece_lo, 1e-3f);
    auto widest_gap = [&](std::size_t max_strays, float* lo, float* hi) {
      constexpr float kStrayFraction = 0.1f;
      *lo = *hi = crack.lo;
      for (std::size_t i = 0; i + 1 < top_offsets.size(); ++i) {
        for (std::size_t strays = 0; strays <= max_strays && i + strays + 1 < top_offsets.size(); ++strays) {
          const bool to_edge = i == 0 || i + strays + 2 == top_offsets.size();
          if (strays > 0 && to_edge) break;
          const float a = top_offsets[i], b = top_offsets[i + strays + 1];
          if (static_cast<float>(strays) > kStrayFraction * tops_per_m * (b - a)) break;
          if (b - a > *hi - *lo && b >= crack.lo - reach && a <= crack.hi + reach) {
            *lo = a;
            *hi = b;
          }
        }
      }
    };
    // A crack runs a good way along the piece. Between two tops at least 5 cm wide it leaves
    // 1.5 cm or more without top, a few strays aside (kMaxStrays): the top's edge and the
    // far wall's upper centimetres both scatter into a 4 cm crack, which measured 1.1-2.8 cm
    // without the strays and 1.8-3.2 cm with them in a walk's sweep, while the DRC pallets'
    // 1 cm seams measure at most their width. Nearer a piece's edge it must leave 2.5 cm
    // clear: there fused stereo blurs a riser into the top (the DRC peak's top lost its
    // rear 2.7 cm at 1.5 cm, and a foot planned below it hit it). A piece hanging 1.5 cm
    // or more over one at its edge loses that part. A thin line of holes with top up to
    // the edge is the block's own side seen at a grazing angle (a stair riser under the
    // nose), which must not shave the tread.
    constexpr std::size_t kMaxStrays = 4;
    constexpr float kMinLength_m = 0.10f, kMinCrack_m = 0.015f, kMinEdgeCrack_m = 0.025f, kMinOverhang_m = 0.015f,
                    kMinSide_m = 0.05f;
    float gap_lo, gap_hi;
    auto wide_sides = [&] { return gap_lo - piece_lo >= kMinSide_m && piece_hi - gap_hi >= kMinSide_m; };
    widest_gap(kMaxStrays, &gap_lo, &gap_hi);
    if (!wide_sides() || gap_hi - gap_lo < kMinCrack_m) widest_gap(0, &gap_lo, &gap_hi);
    const bool at_lo = gap_lo <= piece_lo, at_hi = gap_hi >= piece_hi;
    const float gap = gap_hi - gap_lo;
    const float needed = at_lo || at_hi ? kMinOverhang_m : wide_sides() ? kMinCrack_m : kMinEdgeCrack_m;
    const bool cut = along_hi - along_lo >= kMinLength_m && !(at_lo && at_hi) && gap >= needed;
    if (!cut) {
      holes = std::move(rest);
      continue;
    }
    const float margin = static_cast<float>(options.margin_m);
    Polygon2 below, above;
    if (!at_lo && gap_lo - piece_lo >= kMinSide_m) below = clip(piece, v, std::min(crack.lo - margin, gap_lo));
    if (!at_hi && piece_hi - gap_hi >= kMinSide_m) above = clip(piece, -v, -std::max(crack.hi + margin, gap_hi));
    int cuts = 1;
    for (const Polygon2* side : {&below, &above}) {
      if (side->size() < 3 || signed_area(*side) < min_area_m2) continue;
      std::vector<Eigen::Vector2f> side_holes;
      for (const Eigen::Vector2f& h : rest)
        if (inside(*side, h)) side_holes.push_back(h);
      cuts += split(*side, std::move(side_holes), tops, cracks_left - 1, options, min_area_m2, out);
    }
    return cuts;
  }
  out->push_back(piece);
  return 0;
}

}  // namespace

int split_pieces_at_cracks(const std::vector<Eigen::Vector3f>& points_A, const CrackOptions& options,
                           double min_piece_area_m2, std::vector<PlanarRegion>* regions_A) {
  if (!options.enabled || points_A.empty()) return 0;
  const XyGrid grid(points_A, 0.1);
  int cuts = 0;
  // Points this close to a piece's plane are its top.
  constexpr float kOnPlane_m = 0.03f;
  std::vector<Eigen::Vector2f> holes, tops;
  for (PlanarRegion& region : *regions_A) {
    if (region.is_ground || region.convex_pieces.empty() || !(std::abs(region.normal.z()) > 0.1f)) continue;
    const Eigen::Vector3f n = region.normal;
    const auto height = [&](const Eigen::Vector2f& p) { return -(n.x() * p.x() + n.y() * p.y() + region.d) / n.z(); };
    std::vector<Polygon3> pieces;
    bool changed = false;
    for (const Polygon3& piece3 : region.convex_pieces) {
      Polygon2 piece;
      Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
      for (const Eigen::Vector3f& p : piece3) {
        piece.push_back(p.head<2>());
        lo = lo.cwiseMin(p.head<2>());
        hi = hi.cwiseMax(p.head<2>());
      }
      if (signed_area(piece) < 0) std::reverse(piece.begin(), piece.end());
      holes.clear();
      tops.clear();
      grid.for_each_in(lo, hi, [&](const Eigen::Vector3f& p) {
        const Eigen::Vector2f xy = p.head<2>();
        const float below_m = height(xy) - p.z();
        if (below_m < options.min_depth_m && std::abs(below_m) > kOnPlane_m) return;
        if (!inside(piece, xy)) return;
        (below_m >= options.min_depth_m ? holes : tops).push_back(xy);
      });
      if (holes.size() < options.min_points) {
        pieces.push_back(piece3);
        continue;
      }
      // A piece over open ground (a far block top grazed by the sweep) can have thousands of
      // hole points; every n-th of them keeps the line search bounded and deterministic.
      constexpr std::size_t kMaxHoles = 400;
      if (holes.size() > kMaxHoles) {
        const std::size_t stride = (holes.size() + kMaxHoles - 1) / kMaxHoles;
        std::size_t kept = 0;
        for (std::size_t i = 0; i < holes.size(); i += stride) holes[kept++] = holes[i];
        holes.resize(kept);
      }
      std::vector<Polygon2> parts;
      const int made = split(piece, holes, tops, options.max_cracks_per_piece, options, min_piece_area_m2, &parts);
      if (made == 0) {
        pieces.push_back(piece3);
        continue;
      }
      cuts += made;
      changed = true;
      for (const Polygon2& part : parts) {
        Polygon3 out;
        for (const Eigen::Vector2f& p : part) out.emplace_back(p.x(), p.y(), height(p));
        pieces.push_back(std::move(out));
      }
    }
    if (changed) region.convex_pieces = std::move(pieces);
  }
  return cuts;
}

}  // namespace foothold::terrain_segmentation
