// Region preprocessing, foot orientation on a plane, and the exact plan validator.
#include "foothold/footstep_planner/planner.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace foothold::footstep_planner {

const char* status_name(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOptimal: return "optimal";
    case PlanStatus::kFeasible: return "feasible";
    case PlanStatus::kInfeasible: return "infeasible";
    case PlanStatus::kTimeout: return "timeout";
  }
  return "infeasible";
}

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

std::vector<Eigen::Vector2d> clip(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& a, double b) {
  std::vector<Eigen::Vector2d> out;
  clip_halfplane(poly, a, b, &out);
  return out;
}

}  // namespace

void clip_halfplane(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& a, double b,
                    std::vector<Eigen::Vector2d>* out) {
  out->clear();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % n];
    const double fp = a.dot(p) - b, fq = a.dot(q) - b;
    if (fp <= 0) out->push_back(p);
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) out->push_back(p + (q - p) * (fp / (fp - fq)));
  }
}

double Region::signed_distance(const Eigen::Vector2d& p) const {
  double worst = -1e300;
  for (size_t i = 0; i < normals_xy.size(); ++i) worst = std::max(worst, normals_xy[i].dot(p) - offsets[i]);
  if (worst <= 0) return worst;
  // Outside: the true distance is to the nearest edge segment.
  double best = 1e300;
  const size_t n = polygon_xy.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = polygon_xy[i], b = polygon_xy[(i + 1) % n];
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

namespace {

struct Surface {
  Eigen::Vector4d plane_W;
  std::vector<Eigen::Vector2d> polygon_xy;  // counter-clockwise, strictly convex
  bool walkable = false;
  double height(const Eigen::Vector2d& p) const {
    return -(plane_W[0] * p.x() + plane_W[1] * p.y() + plane_W[3]) / plane_W[2];
  }
};

// Projects a region onto xy and checks it; returns "" or why it cannot be used at all.
std::string make_surface(const RegionInput& in, Surface* out) {
  bool finite = in.plane_W.allFinite();
  for (const auto& v : in.polygon_W) finite = finite && v.allFinite();
  if (!finite) return "non-finite plane or vertex";
  const double norm = in.plane_W.head<3>().norm();
  if (norm < 1e-9) return "zero plane normal";
  out->plane_W = in.plane_W / norm;
  std::vector<Eigen::Vector2d> pts;
  double plane_error = 0.0;
  for (const auto& v : in.polygon_W) {
    plane_error = std::max(plane_error, std::abs(out->plane_W.head<3>().dot(v) + out->plane_W[3]));
    const Eigen::Vector2d p = v.head<2>();
    if (pts.empty() || (p - pts.back()).norm() > 1e-9) pts.push_back(p);
  }
  while (pts.size() > 1 && (pts.front() - pts.back()).norm() <= 1e-9) pts.pop_back();
  if (plane_error > 0.05) return "vertices are off its plane by more than 5 cm";
  if (pts.size() < 3) return "degenerate polygon (fewer than 3 distinct vertices)";
  double area2 = 0.0;
  for (size_t i = 0; i < pts.size(); ++i) area2 += cross(pts[i], pts[(i + 1) % pts.size()]);
  if (std::abs(area2) < 2e-6) return "degenerate polygon (zero area seen from above)";
  if (area2 < 0) std::reverse(pts.begin(), pts.end());
  // Drop collinear vertices, then require every turn to be to the left.
  std::vector<Eigen::Vector2d>& poly = out->polygon_xy;
  const size_t n = pts.size();
  bool convex = true;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = pts[(i + n - 1) % n];
    const Eigen::Vector2d& b = pts[i];
    const Eigen::Vector2d& c = pts[(i + 1) % n];
    const double turn = cross(b - a, c - b) / ((b - a).norm() * (c - b).norm());
    if (turn < -1e-6) convex = false;
    if (turn > 1e-9) poly.push_back(b);
  }
  // A star-shaped vertex order can turn left everywhere yet wind twice.
  double winding = 0.0;
  for (size_t i = 0; i < poly.size() && convex; ++i) {
    const Eigen::Vector2d e0 = poly[(i + 1) % poly.size()] - poly[i];
    const Eigen::Vector2d e1 = poly[(i + 2) % poly.size()] - poly[(i + 1) % poly.size()];
    winding += std::atan2(cross(e0, e1), e0.dot(e1));
  }
  if (!convex || poly.size() < 3 || std::abs(winding - 2 * M_PI) > 1e-3) return "polygon is not convex";
  return "";
}

std::vector<Eigen::Vector2d> edge_normals(const std::vector<Eigen::Vector2d>& poly, std::vector<double>* offsets) {
  std::vector<Eigen::Vector2d> normals;
  offsets->clear();
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
    const Eigen::Vector2d a = Eigen::Vector2d(e.y(), -e.x()).normalized();
    normals.push_back(a);
    offsets->push_back(a.dot(poly[i]));
  }
  return normals;
}

// The edges of `piece` that lie on the region's own boundary `outline` move in by
// params.edge_margin_m: segmented boundaries are uncertain by a centimetre or two. Edges cut
// by the terrain above already keep obstacle_margin_m and stay. The margin gives way where
// the piece is barely longer than a foot across that edge (a 30 cm stair tread under a
// 25 cm sole): it never takes more than leaves kPlacement_m of room for the foot centre.
constexpr double kPlacement_m = 0.005;

std::vector<Eigen::Vector2d> with_edge_margin(const std::vector<Eigen::Vector2d>& piece,
                                              const std::vector<Eigen::Vector2d>& outline, const PlannerParams& params) {
  if (params.edge_margin_m <= 0.0) return piece;
  std::vector<double> offsets, outline_offsets;
  const std::vector<Eigen::Vector2d> normals = edge_normals(piece, &offsets);
  const std::vector<Eigen::Vector2d> outline_normals = edge_normals(outline, &outline_offsets);
  std::vector<Eigen::Vector2d> out = piece;
  for (size_t e = 0; e < normals.size() && out.size() >= 3; ++e) {
    bool on_outline = false;
    for (size_t k = 0; k < outline_normals.size() && !on_outline; ++k)
      on_outline = normals[e].dot(outline_normals[k]) > 1.0 - 1e-9 && std::abs(offsets[e] - outline_offsets[k]) < 1e-6;
    if (!on_outline) continue;
    double lo = 1e300, hi = -1e300;
    for (const auto& v : piece) {
      lo = std::min(lo, normals[e].dot(v));
      hi = std::max(hi, normals[e].dot(v));
    }
    const double spare = 0.5 * (hi - lo) - 0.5 * params.foot_length_m - kPlacement_m;
    const double margin = std::clamp(spare, 0.0, params.edge_margin_m);
    if (margin > 0.0) out = clip(out, normals[e], offsets[e] - margin);
  }
  return out;
}

// Clipping leaves repeated and collinear vertices: the strict corners of a convex,
// counter-clockwise polygon.
std::vector<Eigen::Vector2d> strict_corners(const std::vector<Eigen::Vector2d>& poly) {
  std::vector<Eigen::Vector2d> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n && n >= 3; ++i) {
    const Eigen::Vector2d& p = poly[(i + n - 1) % n];
    const Eigen::Vector2d& q = poly[i];
    const Eigen::Vector2d& r = poly[(i + 1) % n];
    if ((q - p).norm() > 1e-9 && (r - q).norm() > 1e-9 && cross(q - p, r - q) > 1e-12) out.push_back(q);
  }
  return out;
}

double area(const std::vector<Eigen::Vector2d>& poly) {
  double a2 = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) a2 += cross(poly[i], poly[(i + 1) % poly.size()]);
  return 0.5 * std::abs(a2);
}

// Half-planes a·p <= b whose intersection is the convex polygon q grown by margin_m: each
// edge moved out by the margin (edge i by extra_m[i] more, where given), and where two
// edges meet at an acute corner (a box side seen from above is a sliver with corners of a
// degree or less) a bevel through the corner's bisector, margin_m (and the larger extra of
// the two edges) beyond it. Without the bevels the moved edges of a sliver meet metres
// beyond its ends and cut a band along its line out of every region there (eod_cinders: a
// cinder wall's sliver cut the top layer's far edge off). Every point outside the grown
// set is still at least margin_m from q (the bisector lies in the corner's normal cone, so
// no point of q is beyond the corner along it).
std::vector<Eigen::Vector2d> grown_halfplanes(const std::vector<Eigen::Vector2d>& q, double margin_m,
                                              const std::vector<double>& extra_m, std::vector<double>* offsets) {
  std::vector<Eigen::Vector2d> normals = edge_normals(q, offsets);
  const size_t n = q.size();
  auto extra = [&](size_t i) { return i < extra_m.size() ? extra_m[i] : 0.0; };
  for (size_t i = 0; i < n; ++i) (*offsets)[i] += margin_m + extra(i);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = normals[(i + n - 1) % n];
    const Eigen::Vector2d& b = normals[i];
    // The mitre reaches margin / cos(half the turn) from the corner: bevel beyond 2×.
    if (a.dot(b) >= -0.5) continue;
    const Eigen::Vector2d bisector = (a + b).norm() > 1e-12 ? Eigen::Vector2d((a + b).normalized()) : Eigen::Vector2d(-a.y(), a.x());
    normals.push_back(bisector);
    offsets->push_back(bisector.dot(q[i]) + margin_m + std::max(extra((i + n - 1) % n), extra(i)));
  }
  return normals;
}

// How far the solid under a tilted top reaches beyond each edge of `raised` (part of
// top's polygon) over `base`, in xy. A block resting tilted has side faces square to its
// top, so on the side its top rises toward, the side face leans out as it goes down: the
// lab course's cinder blocks tilted 15° overhang the row behind by 3.6 cm at 10 cm above
// its top, beyond anything the segmented top face shows. Going down a side face square to
// a top whose height rises along g (z = g·p + c) moves a·g outward per metre of drop for an
// edge with outward normal a. The drop is at most the edge's height above the base, and at
// most max_face_m: a block tilted on a stack leans out only along its own side face (the
// stack under it is square to the base). Taking the whole height cut 10 cm off the rear of
// the lab course's row-11 top beside a block tilted 0.37 m above it (its face leans out
// 3.6 cm): 27 cm of the 39 cm top were left, too little for the wider obstacle margin in front.
std::vector<double> overhangs(const Surface& top, const Surface& base, const std::vector<Eigen::Vector2d>& raised,
                              double max_face_m) {
  std::vector<double> out(raised.size(), 0.0);
  // A face too steep to walk on is a block's side seen from above: its xy already is the
  // footprint.
  if (!top.walkable) return out;
  const Eigen::Vector2d g(-top.plane_W[0] / top.plane_W[2], -top.plane_W[1] / top.plane_W[2]);
  std::vector<double> offsets;
  const std::vector<Eigen::Vector2d> normals = edge_normals(raised, &offsets);
  for (size_t i = 0; i < raised.size(); ++i) {
    const double lean = normals[i].dot(g);
    if (lean <= 0.0) continue;
    const Eigen::Vector2d& p = raised[i];
    const Eigen::Vector2d& q = raised[(i + 1) % raised.size()];
    const double drop =
        std::min(max_face_m, std::max({0.0, top.height(p) - base.height(p), top.height(q) - base.height(q)}));
    out[i] = lean * drop;
  }
  return out;
}

// What each edge of `raised` adds to obstacle_margin_m where it cuts `piece`: its overhang,
// plus up to obstacle_margin_wide_m - obstacle_margin_m more where the piece leaves room for
// it. Fused stereo rounds a block's top edges 2 to 4 cm inwards, so 2 cm let a toe land on
// the block beside it (a fast lab walk fell with 1.9 % support, its toe 1 cm onto a stack
// whose fused top began 3 cm inside); but a stair tread measured 28 cm has no 4 cm to give.
// The extra takes only what is left once the cut at obstacle_margin_m, a foot length, the
// far side's edge margin and kPlacement_m of room for the foot centre are taken.
std::vector<double> obstacle_extras(const std::vector<Eigen::Vector2d>& piece, const std::vector<Eigen::Vector2d>& raised,
                                    const std::vector<double>& overhang, const PlannerParams& params) {
  std::vector<double> extra = overhang;
  const double give = params.obstacle_margin_wide_m - params.obstacle_margin_m;
  if (give <= 0.0) return extra;
  std::vector<double> off;
  const std::vector<Eigen::Vector2d> normals = grown_halfplanes(raised, params.obstacle_margin_m, overhang, &off);
  const double needed = params.foot_length_m + params.edge_margin_m + kPlacement_m;
  for (size_t e = 0; e < raised.size(); ++e) {
    double reach = -1e300;
    for (const auto& v : piece) reach = std::max(reach, normals[e].dot(v));
    extra[e] += std::clamp(reach - off[e] - needed, 0.0, give);
  }
  return extra;
}

// Convex pieces of P \ (Q grown by margin_m, edge i by extra_m[i] more): each lies outside
// one of Q's edges (moved out by the margin) and inside the edges taken before it. The edge
// whose outside keeps the most of what is left goes first, so the pieces are as large as
// they can be: a stair tread reaching a centimetre into the grown hull of the landing above
// stays one piece (taken in polygon order, the landing's slanted edges cut it into slivers
// no foot fits on).
std::vector<std::vector<Eigen::Vector2d>> subtract(const std::vector<Eigen::Vector2d>& p,
                                                   const std::vector<Eigen::Vector2d>& q, double margin_m,
                                                   const std::vector<double>& extra_m) {
  std::vector<double> off;
  const std::vector<Eigen::Vector2d> nq = grown_halfplanes(q, margin_m, extra_m, &off);
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  std::vector<Eigen::Vector2d> rest = p;
  std::vector<bool> used(nq.size(), false);
  for (size_t taken = 0; taken < nq.size() && rest.size() >= 3; ++taken) {
    size_t best = nq.size();
    double best_area = -1.0;
    std::vector<Eigen::Vector2d> best_piece;
    for (size_t i = 0; i < nq.size(); ++i) {
      if (used[i]) continue;
      std::vector<Eigen::Vector2d> piece = clip(rest, -nq[i], -off[i]);
      const double a = piece.size() >= 3 ? area(piece) : 0.0;
      if (a > best_area) {
        best = i;
        best_area = a;
        best_piece = std::move(piece);
      }
    }
    used[best] = true;
    if (best_piece.size() >= 3) pieces.push_back(std::move(best_piece));
    rest = clip(rest, nq[best], off[best]);
  }
  return pieces;
}

// A region that is a start foot's sole and little more: a rectangle along the foot's yaw
// holding all four of its corners, at most 1.5 cm larger on every side (the executor sends
// each sole grown by 1 cm). A block top that holds a foot this tightly is rarer than the
// soles, and then counts as a sole too.
bool is_start_sole(const std::vector<Eigen::Vector3d>& polygon, const FootPose& foot, const PlannerParams& params) {
  if (polygon.size() != 4) return false;
  const double c = std::cos(foot.yaw_rad), s = std::sin(foot.yaw_rad);
  const double hl = 0.5 * params.foot_length_m, hw = 0.5 * params.foot_width_m;
  constexpr double kGrowth_m = 0.015, kAlign_rad = 0.02;
  double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300;
  for (size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d d = (polygon[k] - foot.p_W).head<2>();
    const double u = c * d.x() + s * d.y(), v = -s * d.x() + c * d.y();
    lo_u = std::min(lo_u, u);
    hi_u = std::max(hi_u, u);
    lo_v = std::min(lo_v, v);
    hi_v = std::max(hi_v, v);
    const Eigen::Vector2d e = (polygon[(k + 1) % 4] - polygon[k]).head<2>();
    const double angle = std::atan2(-s * e.x() + c * e.y(), c * e.x() + s * e.y());
    const double off_axis = std::abs(std::remainder(angle, M_PI / 2));
    if (off_axis > kAlign_rad) return false;
  }
  return lo_u <= -hl && hi_u >= hl && lo_v <= -hw && hi_v >= hw && lo_u >= -hl - kGrowth_m && hi_u <= hl + kGrowth_m &&
         lo_v >= -hw - kGrowth_m && hi_v <= hw + kGrowth_m;
}

}  // namespace

void mark_start_soles(Problem* problem, const PlannerParams& params) {
  for (RegionInput& r : problem->regions)
    r.start_sole = is_start_sole(r.polygon_W, problem->start_left, params) || is_start_sole(r.polygon_W, problem->start_right, params);
}

std::vector<Region> preprocess_regions(const std::vector<RegionInput>& input, const PlannerParams& params,
                                       std::vector<std::string>* notes) {
  auto note = [&](const RegionInput& r, size_t index, const std::string& why) {
    if (notes) {
      std::ostringstream s;
      s << "region " << r.id << " (entry " << index << ") ignored: " << why;
      notes->push_back(s.str());
    }
  };
  std::vector<Surface> surfaces(input.size());
  std::vector<bool> usable(input.size(), false);
  for (size_t i = 0; i < input.size(); ++i) {
    const std::string why = make_surface(input[i], &surfaces[i]);
    if (!why.empty()) {
      note(input[i], i, why);
      continue;
    }
    usable[i] = true;
    const double nz = surfaces[i].plane_W[2];
    if (nz <= 0.0) note(input[i], i, "faces down");
    else if (nz < std::cos(params.max_slope_rad)) note(input[i], i, "steeper than the walkable slope");
    else surfaces[i].walkable = true;
  }
  // Pieces of one region's convex decomposition that share an edge: a foot straddling the
  // cut lies in neither piece, although the region holds it (IHMC's decompositions cut
  // open ground into strips narrower than the foot). Bridge each such pair with
  // (A without the shared edge) ∩ (B without it): convex, inside A ∪ B (on either side of
  // the cut it satisfies all of that piece's edges) and covering both sides of the cut.
  std::vector<size_t> source(input.size());
  for (size_t i = 0; i < input.size(); ++i) source[i] = i;
  const size_t num_inputs = input.size();
  for (size_t a = 0; a < num_inputs; ++a) {
    for (size_t b = a + 1; b < num_inputs; ++b) {
      if (!surfaces[a].walkable || !surfaces[b].walkable || input[a].id != input[b].id) continue;
      if ((surfaces[a].plane_W - surfaces[b].plane_W).norm() > 1e-6) continue;
      std::vector<double> off_a, off_b;
      const auto na = edge_normals(surfaces[a].polygon_xy, &off_a);
      const auto nb = edge_normals(surfaces[b].polygon_xy, &off_b);
      for (size_t ea = 0; ea < na.size(); ++ea) {
        for (size_t eb = 0; eb < nb.size(); ++eb) {
          if (na[ea].dot(nb[eb]) > -1.0 + 1e-9 || std::abs(off_a[ea] + off_b[eb]) > 1e-6) continue;
          Eigen::Vector2d lo = surfaces[a].polygon_xy[0], hi = lo;
          for (const auto* poly : {&surfaces[a].polygon_xy, &surfaces[b].polygon_xy})
            for (const auto& v : *poly) {
              lo = lo.cwiseMin(v);
              hi = hi.cwiseMax(v);
            }
          std::vector<Eigen::Vector2d> bridge{lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
          for (size_t e = 0; e < na.size(); ++e)
            if (e != ea) bridge = clip(bridge, na[e], off_a[e]);
          for (size_t e = 0; e < nb.size(); ++e)
            if (e != eb) bridge = clip(bridge, nb[e], off_b[e]);
          Surface merged;
          merged.plane_W = surfaces[a].plane_W;
          merged.walkable = true;
          merged.polygon_xy = strict_corners(bridge);
          if (merged.polygon_xy.size() < 3) continue;
          // A bridge no larger than one of its pieces adds nothing.
          if (area(merged.polygon_xy) <= std::max(area(surfaces[a].polygon_xy), area(surfaces[b].polygon_xy)) + 1e-6) continue;
          surfaces.push_back(std::move(merged));
          usable.push_back(true);
          source.push_back(a);
        }
      }
    }
  }
  // Terrain above a region (a block standing on the ground, a barrier's top over its
  // ledge) is solid between the two: those parts of the lower region cannot be stepped on,
  // nor the obstacle_margin_m around them (a segmented top lies inside the true edges).
  //
  // Two faces of different tilt meeting at a crease (the DRC peak's ridge between halves
  // rolled ±8°, a ramp meeting a flat pallet) are not stacked, but segmented regions leak
  // across the crease by several centimetres, each claiming the other's face on its own
  // plane: a foot there stands on the wrong plane and loses support. Where two such
  // regions overlap at about the same height, the crease is the line where their planes
  // meet; each keeps only its own side of it, obstacle_margin_m away.
  const double kClearance_m = 0.02, kRobotHeight_m = 2.0;
  const double kCreaseTilt_rad = 5.0 * M_PI / 180.0, kCreaseHeight_m = 0.05;
  auto crease_side = [&](const Surface& base, const Surface& other, Eigen::Vector2d* a, double* b) {
    if (!other.walkable || base.plane_W.head<3>().dot(other.plane_W.head<3>()) > std::cos(kCreaseTilt_rad)) return false;
    std::vector<Eigen::Vector2d> overlap = base.polygon_xy;
    std::vector<double> off;
    const auto normals = edge_normals(other.polygon_xy, &off);
    for (size_t e = 0; e < normals.size() && overlap.size() >= 3; ++e) overlap = clip(overlap, normals[e], off[e]);
    if (overlap.size() < 3) return false;
    for (const auto& v : overlap)
      if (std::abs(other.height(v) - base.height(v)) > kCreaseHeight_m) return false;
    // base.height - other.height = g·p + g0 vanishes on the crease; base's own side is the
    // one its polygon's centroid lies on.
    const Eigen::Vector4d& n = base.plane_W;
    const Eigen::Vector4d& m = other.plane_W;
    const Eigen::Vector2d g(m[0] / m[2] - n[0] / n[2], m[1] / m[2] - n[1] / n[2]);
    const double g0 = m[3] / m[2] - n[3] / n[2];
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const auto& v : base.polygon_xy) centroid += v;
    centroid /= static_cast<double>(base.polygon_xy.size());
    const double side = g.dot(centroid) + g0 >= 0.0 ? 1.0 : -1.0;
    *a = -side * g;
    *b = side * g0 - params.obstacle_margin_m * g.norm();
    return true;
  };
  std::vector<Region> out;
  const double half_width = 0.5 * params.foot_width_m;
  for (size_t i = 0; i < surfaces.size(); ++i) {
    if (!surfaces[i].walkable) continue;
    const Surface& base = surfaces[i];
    std::vector<std::vector<Eigen::Vector2d>> pieces{base.polygon_xy};
    for (size_t k = 0; k < surfaces.size(); ++k) {
      if (k == i || !usable[k] || input[source[k]].start_sole) continue;
      const Surface& top = surfaces[k];
      double above_min = 1e300, above_max = -1e300;
      for (const auto& v : top.polygon_xy) {
        above_min = std::min(above_min, top.height(v) - base.height(v));
        above_max = std::max(above_max, top.height(v) - base.height(v));
      }
      // A face through the region (a box side) or far above it does not block it.
      const bool stacked = above_min >= kClearance_m && above_min <= kRobotHeight_m;
      Eigen::Vector2d crease_a;
      double crease_b;
      if (!stacked && crease_side(base, top, &crease_a, &crease_b)) {
        std::vector<std::vector<Eigen::Vector2d>> kept_side;
        for (const auto& piece : pieces) {
          std::vector<Eigen::Vector2d> half = clip(piece, crease_a, crease_b);
          if (half.size() >= 3) kept_side.push_back(std::move(half));
        }
        pieces = std::move(kept_side);
        continue;
      }
      // A walkable top only partly above the region's plane, and not at a crease (a pallet
      // rolled 8° whose outer side lies level with a 10° ramp's end and whose ridge side
      // stands 13 cm above it), whose raised part the region reaches under, blocks it where
      // it stands at least kClearance_m above: the solid block is under that part. On fused
      // stereo the ramp's region ran 5 cm under such a pallet and a foot was put there.
      std::vector<Eigen::Vector2d> raised;
      if (stacked) {
        raised = top.polygon_xy;
      } else if (top.walkable && above_max >= kClearance_m && above_min <= kRobotHeight_m) {
        // top.height - base.height = h·p + h0, linear in p.
        const Eigen::Vector4d& n = base.plane_W;
        const Eigen::Vector4d& m = top.plane_W;
        const Eigen::Vector2d h(n[0] / n[2] - m[0] / m[2], n[1] / n[2] - m[1] / m[2]);
        const double h0 = n[3] / n[2] - m[3] / m[2];
        raised = clip(top.polygon_xy, -h, h0 - kClearance_m);
        raised = strict_corners(clip(raised, h, kRobotHeight_m - h0));
        // Only where that part overlaps the region (its polygon reaches under the block): a
        // tilted neighbour that merely rises beside it leaves it as a stacked one would not.
        std::vector<Eigen::Vector2d> under = raised;
        std::vector<double> off;
        const auto normals = edge_normals(base.polygon_xy, &off);
        for (size_t e = 0; e < normals.size() && under.size() >= 3; ++e) under = clip(under, normals[e], off[e]);
        if (raised.size() < 3 || under.size() < 3 || area(under) < 1e-4) raised.clear();
      }
      if (raised.size() < 3) continue;
      const std::vector<double> overhang = overhangs(top, base, raised, params.max_leaning_face_m);
      std::vector<std::vector<Eigen::Vector2d>> next;
      for (const auto& piece : pieces) {
        const std::vector<double> extra = obstacle_extras(piece, raised, overhang, params);
        std::vector<double> off;
        const auto normals = grown_halfplanes(raised, params.obstacle_margin_m, extra, &off);
        bool disjoint = false;
        for (size_t e = 0; e < normals.size() && !disjoint; ++e) {
          disjoint = true;
          for (const auto& v : piece) disjoint = disjoint && normals[e].dot(v) >= off[e] - 1e-9;
        }
        if (disjoint) next.push_back(piece);
        else for (auto& sub : subtract(piece, raised, params.obstacle_margin_m, extra)) next.push_back(std::move(sub));
      }
      pieces = std::move(next);
    }
    size_t kept = 0;
    for (const auto& piece : pieces) {
      const std::vector<Eigen::Vector2d> poly = with_edge_margin(piece, base.polygon_xy, params);
      if (poly.size() < 3) continue;
      Region r;
      r.id = input[source[i]].id;
      r.index = static_cast<int>(source[i]);
      r.plane_W = base.plane_W;
      r.normals_xy = edge_normals(poly, &r.offsets);
      r.polygon_xy = poly;
      // The foot's centre lies at least half a foot width inside every edge.
      std::vector<Eigen::Vector2d> shrunk = poly;
      for (size_t e = 0; e < poly.size() && !shrunk.empty(); ++e)
        shrunk = clip(shrunk, r.normals_xy[e], r.offsets[e] - half_width);
      if (shrunk.size() < 3) continue;
      r.lo_xy = r.hi_xy = shrunk[0];
      for (const auto& p : shrunk) {
        r.lo_xy = r.lo_xy.cwiseMin(p);
        r.hi_xy = r.hi_xy.cwiseMax(p);
      }
      r.z_min = 1e300;
      r.z_max = -1e300;
      for (const auto& p : poly) {
        r.z_min = std::min(r.z_min, r.height(p.x(), p.y()));
        r.z_max = std::max(r.z_max, r.height(p.x(), p.y()));
      }
      out.push_back(std::move(r));
      ++kept;
    }
    if (kept == 0 && i < num_inputs) note(input[i], i, pieces.empty() ? "covered by terrain above it" : "too small to hold a foot");
  }
  return out;
}

Eigen::Vector3d foot_rpy(const Eigen::Vector3d& n_W, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  // The normal in the yawed frame: Ry(p)Rx(r)·z = (cos r sin p, -sin r, cos r cos p).
  const Eigen::Vector3d n(c * n_W.x() + s * n_W.y(), -s * n_W.x() + c * n_W.y(), n_W.z());
  const double roll = std::asin(std::clamp(-n.y(), -1.0, 1.0));
  const double pitch = std::atan2(n.x(), n.z());
  return {roll, pitch, yaw_rad};
}

std::string validate_plan_on(const std::vector<Region>& regions, const Problem& problem,
                             const PlannerParams& params, const std::vector<PlannedStep>& steps,
                             double tol) {
  if (steps.empty()) return "";
  FootPose last_left = problem.start_left, last_right = problem.start_right;
  const double hl = 0.5 * params.foot_length_m, hw = 0.5 * params.foot_width_m;
  for (size_t j = 0; j < steps.size(); ++j) {
    const PlannedStep& st = steps[j];
    std::ostringstream where;
    where << "step " << j << " (" << foot_name(st.foot) << "): ";
    if (!st.p_W.allFinite() || !st.rpy_rad.allFinite()) return where.str() + "non-finite pose";
    if (j > 0 && st.foot == steps[j - 1].foot) return where.str() + "feet do not alternate";
    const FootPose& prev = st.foot == Foot::kLeft ? last_right : last_left;
    const double sigma = side_sign(st.foot);
    const double c = std::cos(prev.yaw_rad), s = std::sin(prev.yaw_rad);
    const Eigen::Vector2d d = (st.p_W - prev.p_W).head<2>();
    const double fwd = c * d.x() + s * d.y();
    const double lat = sigma * (-s * d.x() + c * d.y());
    if (fwd > params.max_forward_m + tol) return where.str() + "beyond the maximum forward step";
    if (fwd < -params.max_backward_m - tol) return where.str() + "beyond the maximum backward step";
    if (lat < params.min_width_m - tol) return where.str() + "narrower than the minimum step width";
    if (lat > params.max_width_m + tol) return where.str() + "wider than the maximum step width";
    const double dyaw = sigma * wrap_pi(st.rpy_rad.z() - prev.yaw_rad);
    if (dyaw > params.yaw_outward_rad + 1e-9 || dyaw < -params.yaw_inward_rad - 1e-9)
      return where.str() + "yaw change beyond the limits";
    const double dz = st.p_W.z() - prev.p_W.z();
    if (dz > params.max_step_up_m + tol || dz < -params.max_step_down_m - tol)
      return where.str() + "height change beyond the step up/down limit";
    bool on_region = false, inside = false;
    const double cy = std::cos(st.rpy_rad.z()), sy = std::sin(st.rpy_rad.z());
    for (const Region& region : regions) {
      if (region.index != st.region_index) continue;
      on_region = true;
      if (std::abs(region.height(st.p_W.x(), st.p_W.y()) - st.p_W.z()) > tol) continue;
      bool all = true;
      for (double kx : {-hl, hl}) {
        for (double ky : {-hw, hw}) {
          const Eigen::Vector2d corner(st.p_W.x() + cy * kx - sy * ky, st.p_W.y() + sy * kx + cy * ky);
          for (size_t e = 0; e < region.normals_xy.size(); ++e)
            all = all && region.normals_xy[e].dot(corner) <= region.offsets[e] + tol;
        }
      }
      inside = inside || all;
    }
    if (!on_region) return where.str() + "not assigned to a walkable region";
    if (!inside) return where.str() + "foot not inside (a free part of) its region, or off its plane";
    FootPose& moved = st.foot == Foot::kLeft ? last_left : last_right;
    moved.p_W = st.p_W;
    moved.yaw_rad = st.rpy_rad.z();
  }
  return "";
}

std::string validate_plan(const Problem& problem, const PlannerParams& params,
                          const std::vector<PlannedStep>& steps, double tolerance_m) {
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, nullptr);
  return validate_plan_on(regions, problem, params, steps, tolerance_m);
}

}  // namespace foothold::footstep_planner
