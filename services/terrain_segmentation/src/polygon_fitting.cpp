#include "foothold/terrain_segmentation/polygon_fitting.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

namespace foothold::terrain_segmentation {
namespace {

inline float cross2(const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  return a.x() * b.y() - a.y() * b.x();
}
inline Eigen::Vector2f perp(const Eigen::Vector2f& v) { return Eigen::Vector2f(-v.y(), v.x()); }

// Segments a-b and c-d cross at a point interior to both.
bool segments_cross(const Eigen::Vector2f& a, const Eigen::Vector2f& b, const Eigen::Vector2f& c,
                    const Eigen::Vector2f& d) {
  const float d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
  const float d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool inside(const Polygon2& polygon, const Eigen::Vector2f& p) {
  bool in = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2f& a = polygon[i];
    const Eigen::Vector2f& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

// Indices of the convex hull vertices of `polygon`, CCW (monotone chain on indices).
std::vector<int> hull_indices(const Polygon2& polygon) {
  std::vector<int> order(polygon.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return polygon[a].x() < polygon[b].x() || (polygon[a].x() == polygon[b].x() && polygon[a].y() < polygon[b].y());
  });
  std::vector<int> hull(2 * order.size());
  std::size_t k = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t floor = k;
    for (std::size_t t = 0; t < order.size(); ++t) {
      const int i = pass == 0 ? order[t] : order[order.size() - 1 - t];
      while (k >= floor + 2 &&
             cross2(polygon[hull[k - 1]] - polygon[hull[k - 2]], polygon[i] - polygon[hull[k - 2]]) <= 0) {
        --k;
      }
      hull[k++] = i;
    }
    --k;  // the last point of each chain starts the other
  }
  hull.resize(k);
  return hull;
}

// A binary raster as rows of 64-bit words (column c is bit c % 64 of word c / 64): the
// closing below works on 64 pixels per operation. On one byte per pixel its passes over the
// raster (clearing, the per-row running sums, the boundary scan) were most of the polygons'
// time: a few points spread over a large raster (far faces in scan lines) cost as much as
// a dense block top. (OpenCV's own: cv::distanceTransform took 0.5 ms on a 120 px square,
// morphology with a disc kernel costs pixels x kernel area.)
class BitRaster {
 public:
  BitRaster(int rows, int cols)
      : rows_(rows), cols_(cols), words_((cols + 63) / 64), bits_(static_cast<std::size_t>(rows) * words_, 0) {}
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  int words() const { return words_; }
  uint64_t* row(int r) { return bits_.data() + static_cast<std::size_t>(r) * words_; }
  const uint64_t* row(int r) const { return bits_.data() + static_cast<std::size_t>(r) * words_; }
  void set(int r, int c) { row(r)[c >> 6] |= uint64_t{1} << (c & 63); }
  /// The word-k mask of the columns [first, last].
  static uint64_t columns_mask(int k, int first, int last) {
    const int lo = std::max(first - 64 * k, 0), hi = std::min(last - 64 * k, 63);
    if (lo > hi) return 0;
    const uint64_t up_to_hi = hi == 63 ? ~uint64_t{0} : (uint64_t{1} << (hi + 1)) - 1;
    return up_to_hi & ~((uint64_t{1} << lo) - 1);
  }

 private:
  int rows_, cols_, words_;
  std::vector<uint64_t> bits_;
};

// Bit c of the result is bit c - 1 (toward_higher) or c + 1 of the row: word k of it, given
// the row's words k - 1, k and k + 1 (zero outside the row).
inline uint64_t shifted_toward_higher(uint64_t below, uint64_t word) { return (word << 1) | (below >> 63); }
inline uint64_t shifted_toward_lower(uint64_t word, uint64_t above) { return (word >> 1) | (above << 63); }

// Every pixel within radius_px of a set pixel of `seeds` (the disc: rows dy with half-width
// floor(sqrt(r^2 - dy^2))), clipped to the raster. Each non-empty seed row is widened by
// 0 .. radius_px columns (one column per step), and each output row ORs the widening its
// distance from the seed row allows: cost per seed row radius_px x words, whatever the
// number of seeds.
BitRaster dilate_by_disc(const BitRaster& seeds, int radius_px) {
  const int rows = seeds.rows(), words = seeds.words();
  std::vector<int> half_width(static_cast<std::size_t>(radius_px + 1));
  for (int dy = 0; dy <= radius_px; ++dy) {
    half_width[static_cast<std::size_t>(dy)] =
        static_cast<int>(std::floor(std::sqrt(static_cast<double>(radius_px * radius_px - dy * dy))));
  }
  BitRaster out(rows, seeds.cols());
  // widened[w * words + k]: word k of the seed row widened by w columns each side.
  std::vector<uint64_t> widened(static_cast<std::size_t>(radius_px + 1) * words);
  for (int y = 0; y < rows; ++y) {
    const uint64_t* seed_row = seeds.row(y);
    if (std::all_of(seed_row, seed_row + words, [](uint64_t word) { return word == 0; })) continue;
    std::copy(seed_row, seed_row + words, widened.begin());
    for (int w = 1; w <= radius_px; ++w) {
      const uint64_t* narrower = widened.data() + static_cast<std::size_t>(w - 1) * words;
      uint64_t* wider = widened.data() + static_cast<std::size_t>(w) * words;
      for (int k = 0; k < words; ++k) {
        const uint64_t below = k > 0 ? narrower[k - 1] : 0, above = k + 1 < words ? narrower[k + 1] : 0;
        wider[k] = narrower[k] | shifted_toward_higher(below, narrower[k]) | shifted_toward_lower(narrower[k], above);
      }
    }
    for (int dy = -radius_px; dy <= radius_px; ++dy) {
      const int r = y + dy;
      if (r < 0 || r >= rows) continue;
      const uint64_t* source = widened.data() + static_cast<std::size_t>(half_width[static_cast<std::size_t>(std::abs(dy))]) * words;
      uint64_t* target = out.row(r);
      for (int k = 0; k < words; ++k) target[k] |= source[k];
    }
  }
  // Widening ran past the last column into the last word's spare bits.
  const uint64_t last_word = BitRaster::columns_mask(words - 1, 0, seeds.cols() - 1);
  for (int r = 0; r < rows; ++r) out.row(r)[words - 1] &= last_word;
  return out;
}

// The 8 pixels (0 or 255) of each value of 8 raster bits, bit b first.
struct ByteExpansion {
  uint8_t pixels[256][8];
  ByteExpansion() {
    for (int v = 0; v < 256; ++v) {
      for (int b = 0; b < 8; ++b) pixels[v][b] = ((v >> b) & 1) ? 255 : 0;
    }
  }
};

// 255 where the raster is set, for OpenCV. Eight pixels per table lookup: one bit at a time,
// this was a tenth of the polygons' time (0.7 Mpx of outlines per terrain_med segmentation).
cv::Mat to_mat(const BitRaster& raster) {
  static const ByteExpansion expansion;
  cv::Mat out(raster.rows(), raster.cols(), CV_8UC1);
  std::vector<uint8_t> bytes(static_cast<std::size_t>(raster.words()) * 64);
  for (int r = 0; r < raster.rows(); ++r) {
    const uint64_t* row = raster.row(r);
    for (int k = 0; k < raster.words(); ++k) {
      for (int j = 0; j < 8; ++j) {
        std::memcpy(&bytes[static_cast<std::size_t>(64 * k + 8 * j)], expansion.pixels[(row[k] >> (8 * j)) & 0xFF], 8);
      }
    }
    std::copy(bytes.begin(), bytes.begin() + raster.cols(), out.ptr<uint8_t>(r));
  }
  return out;
}

constexpr int kMaxDecompositionDepth = 12;
constexpr double kFilledHullFraction = 0.9;

void decompose(const Polygon2& polygon, double notch_depth_m, double min_piece_area_m2, int depth,
               std::vector<Polygon2>* pieces) {
  const int n = static_cast<int>(polygon.size());
  if (n < 3 || std::abs(signed_area(polygon)) < min_piece_area_m2) return;
  const std::vector<int> hull = hull_indices(polygon);
  if (hull.size() < 3) return;

  // Deepest notch: the polygon vertex farthest inside the hull edge that bridges its pocket.
  int notch = -1;
  float notch_depth = 0;
  for (std::size_t h = 0; h < hull.size(); ++h) {
    const int a = hull[h], b = hull[(h + 1) % hull.size()];
    const Eigen::Vector2f edge = polygon[b] - polygon[a];
    const float length = edge.norm();
    if (!(length > 0)) continue;
    for (int v = (a + 1) % n; v != b; v = (v + 1) % n) {
      const float inset = cross2(edge, polygon[v] - polygon[a]) / length;
      if (inset > notch_depth) {
        notch_depth = inset;
        notch = v;
      }
    }
  }
  if (notch < 0 || notch_depth <= notch_depth_m || depth >= kMaxDecompositionDepth) {
    Polygon2 piece = convex_hull(polygon);
    if (piece.size() >= 3 && signed_area(piece) >= min_piece_area_m2) pieces->push_back(std::move(piece));
    return;
  }

  // Cut from the notch along the shortest interior diagonal, preferring diagonals that leave
  // both angles at the notch convex (the direction lies between the incoming edge's
  // continuation and the outgoing edge reversed) and ending at another notch.
  const Eigen::Vector2f& r = polygon[notch];
  const Eigen::Vector2f e_in = r - polygon[(notch + n - 1) % n];
  const Eigen::Vector2f e_out = polygon[(notch + 1) % n] - r;
  int best = -1;
  float best_score = std::numeric_limits<float>::infinity();
  for (int v = 0; v < n; ++v) {
    if (v == notch || v == (notch + 1) % n || v == (notch + n - 1) % n) continue;
    const Eigen::Vector2f& q = polygon[v];
    bool crosses = false;
    for (int e = 0; e < n && !crosses; ++e) {
      const int f = (e + 1) % n;
      if (e == notch || f == notch || e == v || f == v) continue;
      crosses = segments_cross(r, q, polygon[e], polygon[f]);
    }
    if (crosses || !inside(polygon, 0.5f * (r + q))) continue;
    const Eigen::Vector2f d = q - r;
    const bool resolves = cross2(e_in, d) >= 0 && cross2(d, -e_out) >= 0;
    const Eigen::Vector2f v_in = q - polygon[(v + n - 1) % n];
    const Eigen::Vector2f v_out = polygon[(v + 1) % n] - q;
    const bool ends_at_notch = cross2(v_in, v_out) < 0;
    const float score = d.norm() * (resolves ? 1.0f : 4.0f) * (ends_at_notch ? 0.7f : 1.0f);
    if (score < best_score) {
      best_score = score;
      best = v;
    }
  }
  if (best < 0) {
    Polygon2 piece = convex_hull(polygon);
    if (piece.size() >= 3 && signed_area(piece) >= min_piece_area_m2) pieces->push_back(std::move(piece));
    return;
  }
  Polygon2 first, second;
  for (int v = notch;; v = (v + 1) % n) {
    first.push_back(polygon[v]);
    if (v == best) break;
  }
  for (int v = best;; v = (v + 1) % n) {
    second.push_back(polygon[v]);
    if (v == notch) break;
  }
  decompose(first, notch_depth_m, min_piece_area_m2, depth + 1, pieces);
  decompose(second, notch_depth_m, min_piece_area_m2, depth + 1, pieces);
}

}  // namespace

double signed_area(const Polygon2& polygon) {
  double twice = 0;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    twice += static_cast<double>(polygon[j].x()) * polygon[i].y() -
             static_cast<double>(polygon[i].x()) * polygon[j].y();
  }
  return polygon.size() < 3 ? 0.0 : 0.5 * twice;
}

Polygon2 convex_hull(Polygon2 points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  Polygon2 hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

Polygon2 Rectangle2::corners() const {
  const Eigen::Vector2f x = 0.5f * size.x() * axis_x;
  const Eigen::Vector2f y = 0.5f * size.y() * perp(axis_x);
  return {center - x - y, center + x - y, center + x + y, center - x + y};
}

Rectangle2 min_area_rectangle(const Polygon2& hull, const Eigen::Vector2f& preferred_x) {
  Rectangle2 best;
  const std::size_t h = hull.size();
  if (h < 3) return best;
  auto at = [&](std::size_t i) -> const Eigen::Vector2f& { return hull[i % h]; };
  // Unwrapped vertex counters: right (max along the edge), top (max across), left (min along).
  std::size_t right = 1, top = 1, left = 1;
  double best_area = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h; ++i) {
    const Eigen::Vector2f base = at(i);
    const Eigen::Vector2f edge = at(i + 1) - base;
    const float length = edge.norm();
    if (!(length > 0)) continue;
    const Eigen::Vector2f u = edge / length;
    const Eigen::Vector2f v = perp(u);  // into the CCW hull
    right = std::max(right, i + 1);
    while (right < i + h && u.dot(at(right + 1) - at(right)) > 0) ++right;
    top = std::max(top, right);
    while (top < i + h && v.dot(at(top + 1) - at(top)) > 0) ++top;
    left = std::max(left, top);
    while (left < i + h && u.dot(at(left + 1) - at(left)) < 0) ++left;
    const float max_u = u.dot(at(right) - base);
    const float min_u = u.dot(at(left) - base);
    const float height = v.dot(at(top) - base);
    const double area = static_cast<double>(max_u - min_u) * height;
    if (area < best_area) {
      best_area = area;
      best.axis_x = u;
      best.size = Eigen::Vector2f(max_u - min_u, height);
      best.center = base + 0.5f * (max_u + min_u) * u + 0.5f * height * v;
    }
  }
  // Of the four edge directions, X is the one closest to the preferred direction.
  const Eigen::Vector2f u = best.axis_x, v = perp(u);
  const Eigen::Vector2f candidates[4] = {u, v, -u, -v};
  int choice = 0;
  for (int c = 1; c < 4; ++c) {
    if (candidates[c].dot(preferred_x) > candidates[choice].dot(preferred_x)) choice = c;
  }
  best.axis_x = candidates[choice];
  if (choice % 2 == 1) best.size = Eigen::Vector2f(best.size.y(), best.size.x());
  return best;
}

Polygon2 concave_outline(const Polygon2& points, double alpha_m, double resolution_m,
                         double simplify_m) {
  if (points.size() < 3) return {};
  Eigen::Vector2f lo = points.front(), hi = points.front();
  for (const Eigen::Vector2f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Keep the raster bounded (a 10 m ground region at 5 mm would be 4 Mpx): coarsen instead.
  constexpr double kMaxSide = 1500;
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y()) + 2.0 * alpha_m;
  const double resolution = std::max(resolution_m, extent / kMaxSide);
  const double pad = alpha_m + 2.0 * resolution;
  const int cols = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * pad) / resolution)) + 1;
  const int rows = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * pad) / resolution)) + 1;
  BitRaster raster(rows, cols);
  const double origin_x = lo.x() - pad, origin_y = lo.y() - pad;
  for (const Eigen::Vector2f& p : points) {
    raster.set(static_cast<int>((p.y() - origin_y) / resolution), static_cast<int>((p.x() - origin_x) / resolution));
  }
  // Closing = dilation by the disc, then erosion, which is the complement of dilating the
  // complement; the complement's dilation only needs its pixels that touch the set (off the
  // raster's border rows and columns).
  const int radius_px = std::max(1, static_cast<int>(std::lround(alpha_m / resolution)));
  const BitRaster dilated = dilate_by_disc(raster, radius_px);
  const int words = dilated.words();
  BitRaster touching(rows, cols);
  for (int r = 1; r + 1 < rows; ++r) {
    const uint64_t* above = dilated.row(r - 1);
    const uint64_t* row = dilated.row(r);
    const uint64_t* below = dilated.row(r + 1);
    uint64_t* out = touching.row(r);
    for (int k = 0; k < words; ++k) {
      const uint64_t left = k > 0 ? row[k - 1] : 0, right = k + 1 < words ? row[k + 1] : 0;
      const uint64_t beside = shifted_toward_higher(left, row[k]) | shifted_toward_lower(row[k], right);
      out[k] = ~row[k] & (beside | above[k] | below[k]) & BitRaster::columns_mask(k, 1, cols - 2);
    }
  }
  const BitRaster eroded = dilate_by_disc(touching, radius_px);
  for (int r = 0; r < rows; ++r) {
    uint64_t* out = raster.row(r);
    const uint64_t* set = dilated.row(r);
    const uint64_t* cleared = eroded.row(r);
    for (int k = 0; k < words; ++k) out[k] = set[k] & ~cleared[k];
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(to_mat(raster), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  if (contours.empty()) return {};
  std::size_t largest = 0;
  double largest_area = -1;
  for (std::size_t c = 0; c < contours.size(); ++c) {
    const double area = cv::contourArea(contours[c]);
    if (area > largest_area) {
      largest_area = area;
      largest = c;
    }
  }
  std::vector<cv::Point> simplified;
  cv::approxPolyDP(contours[largest], simplified, simplify_m / resolution, true);
  Polygon2 outline;
  outline.reserve(simplified.size());
  for (const cv::Point& q : simplified) {
    outline.emplace_back(static_cast<float>(origin_x + (q.x + 0.5) * resolution),
                         static_cast<float>(origin_y + (q.y + 0.5) * resolution));
  }
  if (outline.size() < 3) return {};
  // Rows grow with y, so the raster keeps the plane's handedness; only the tracing direction
  // needs fixing.
  if (signed_area(outline) < 0) std::reverse(outline.begin(), outline.end());
  return outline;
}

std::vector<Polygon2> convex_decomposition(const Polygon2& polygon, double notch_depth_m,
                                           double min_piece_area_m2) {
  std::vector<Polygon2> pieces;
  decompose(polygon, notch_depth_m, min_piece_area_m2, 0, &pieces);
  return pieces;
}

bool PolygonFitter::fit(const std::vector<Eigen::Vector3f>& points,
                        const std::vector<uint32_t>& indices, const Plane& plane,
                        const Eigen::Vector3f& stance_x, PlanarRegion* region) const {
  if (indices.size() < 3) return false;
  const Eigen::Vector3f n = plane.normal;
  Eigen::Vector3f e1 = stance_x - stance_x.dot(n) * n;
  if (e1.norm() < 1e-3f) e1 = n.unitOrthogonal();
  e1.normalize();
  const Eigen::Vector3f e2 = n.cross(e1);
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (uint32_t i : indices) centroid += points[i];
  centroid /= static_cast<float>(indices.size());
  const Eigen::Vector3f origin = centroid - plane.distance(centroid) * n;

  Polygon2 projected;
  projected.reserve(indices.size());
  for (uint32_t i : indices) {
    const Eigen::Vector3f q = points[i] - origin;
    projected.emplace_back(e1.dot(q), e2.dot(q));
  }
  const Polygon2 hull = convex_hull(projected);
  if (hull.size() < 3 || signed_area(hull) < options_.min_area_m2) return false;

  auto lift = [&](const Eigen::Vector2f& q) -> Eigen::Vector3f { return origin + q.x() * e1 + q.y() * e2; };
  auto lift_all = [&](const Polygon2& polygon) {
    Polygon3 out;
    out.reserve(polygon.size());
    for (const Eigen::Vector2f& q : polygon) out.push_back(lift(q));
    return out;
  };

  const Rectangle2 rectangle = min_area_rectangle(hull, Eigen::Vector2f::UnitX());
  if (rectangle.size.minCoeff() < options_.min_width_m) return false;
  // Far from the sensor a face is sampled in scan lines more than 2 alpha apart: the outline
  // at alpha would follow each line and the decomposition cut the face into strips. The
  // smallest alpha (up to 3 x) whose outline fills 90 % of the hull is taken; a truly concave
  // region (an L) fills less at every alpha and keeps the configured one.
  Polygon2 outline;
  const double hull_area = signed_area(hull);
  for (const double scale : {1.0, 2.0, 3.0}) {
    // The raster coarsens with alpha: the same disc in pixels, a quarter of the pixels at 2 x.
    Polygon2 candidate = concave_outline(projected, scale * options_.alpha_m, scale * options_.outline_resolution_m,
                                         options_.simplify_m);
    const bool fills = candidate.size() >= 3 && signed_area(candidate) >= kFilledHullFraction * hull_area;
    if (scale == 1.0 || fills) outline = std::move(candidate);
    if (fills) break;
  }
  if (outline.size() < 3) outline = hull;
  std::vector<Polygon2> pieces =
      convex_decomposition(outline, options_.notch_depth_m, options_.min_piece_area_m2);
  if (pieces.empty()) pieces.push_back(hull);

  region->normal = n;
  region->d = plane.d;
  region->hull = lift_all(hull);
  region->rectangle = lift_all(rectangle.corners());
  const Eigen::Vector3f x_axis = rectangle.axis_x.x() * e1 + rectangle.axis_x.y() * e2;
  region->R_rectangle.col(0) = x_axis;
  region->R_rectangle.col(1) = n.cross(x_axis);
  region->R_rectangle.col(2) = n;
  region->rectangle_center = lift(rectangle.center);
  region->rectangle_size_m = rectangle.size;
  region->outline = lift_all(outline);
  region->convex_pieces.clear();
  for (const Polygon2& piece : pieces) region->convex_pieces.push_back(lift_all(piece));
  return true;
}

}  // namespace foothold::terrain_segmentation
