// The fast exact path: branch-and-bound over each step's (region, yaw sector), one banded
// QP per node; depth-first until the first valid plan, then best-bound first with dives
// (on PlannerParams::threads threads, in rounds whose result does not depend on timing).
//
// Model (Deits & Tedrake 2014, with our sector construction). Per step j: x, y, z, yaw θ
// and the rotation variables (c, s) that stand for (cos θ, sin θ).
//  * Yaw sector k (width w) fixes (c, s) to the chord between the sector's end points,
//    linear in θ. The chord lies within e = max|chord − (cos, sin)| of the true rotation,
//    so every rotated offset o is within e·|o| of its true position: reach circles and
//    region half-planes are tightened by e·|o|, which makes every model-feasible step
//    truly feasible (reach is never overestimated).
//  * Reach: the step lies in discs fixed to the previous foot whose intersection is inside
//    the box [-max_backward, max_forward] × [min_width, max_width]: the lens of two discs
//    through the box's side midpoints (16-gons), or with rounded_reach four 1 m discs with
//    their apexes on the box's sides (32-gons). Each polygon has world-fixed normals, so
//    with (c, s) linear the constraint is linear.
//  * Whole-foot containment: the four corners p + R(θ)κ satisfy the region's half-planes.
//  * Number of steps: each (lead foot, n) is its own sub-problem, equivalent to monotone
//    trim binaries; the step cost is the reward of a trimmed step.
// Relaxation at a node (steps assigned in order 1..k): an unassigned step's centre lies in
// the bounding box of the regions it can still reach, its z in their height range and
// under / over the sloped edges of their hull in (distance along the walk, z) and (distance
// across it, z), so height follows position as on the terrain; its θ
// in the interval reachable through the yaw limits and (c, s) in the convex hull of the
// arc over every sector a child may pick; reach uses the same (c, s), plus the reach set's
// support over the yaw interval. Every child's feasible set lies inside its parent's, so
// the QP optimum (and, before convergence, the QP's dual bound) is a valid lower bound.
// The height changes of open steps on flat regions are left out of the QP and bounded
// instead over the sequences of regions the steps may use (Search::region_sequence_bound),
// exactly as a staircase's treads impose them; the sum stays a lower bound. Beside it, the
// same sequences bound the last two feet's goal terms by where their regions let a whole
// sole stand, plus every height change, without a QP; a node takes the larger.
// Goals on a region are checked first against the region graph (unreachable or needing
// more than max_steps: infeasible at once; fewer steps than the graph allows: skipped).
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/banded_qp.hpp"
#include "guide.hpp"
#include "internal.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

namespace foothold::footstep_planner {
namespace {

constexpr int kNv = 6;  // variables per step
enum Quantity { kX = 0, kY, kZ, kYaw, kC, kS };
// Directions of the reach support rows bounding a step after one whose sector is open.
// 8 instead of 16 (tenth pass; the sixth had found no CPU gained, before the compact node
// QP): bench nodes +0.9 % (rounded) / +1.8 % (lens), the walk requests within 1 %,
// instructions -7 % on the 7 x 4 stones and the stairs (callgrind, rounded, 100 s).
constexpr int kPolygonSides = 8;
constexpr int kUnassigned = INT_MIN;
constexpr int kFinalFirstRegions = 24;
constexpr double kGoalYawPiece = 0.1;  // rad, see Search::region_goal_least
// Relative accuracy of an inner node's bound (BandedQp::solve's stop_gap). Measured on the
// stairs: 1e-5 leaves every node count as it was and takes the QPs that end optimal from
// 12.8 to 10.4 iterations; 1e-4 10.0, 1e-3 9.5 with 1 % more nodes.
constexpr double kNodeStopGap = 1e-5;
// Share of the reach discs' tabulated bearing range whose sides an inner node keeps (a leaf
// keeps them all; see Search::build). Measured with 0.5: the same node counts on the stairs
// and tilted blocks, 8-13 % fewer instructions on flat ground, stones and stairs; with 0.25
// up to 2.5x the nodes (stairs re-plans, the 7 x 4 stones).
constexpr double kInnerBearingScale = 0.5;
// A step with more candidate regions than this is branched on its region before its sector
// (Search::children). Measured in the fifth pass: with 1 or 2 the stairs' treads (2-3
// candidates) took 14 % fewer nodes but no less CPU time; with 3, 5 or 8 the stairs were
// unchanged and the tilted blocks took 2 247, 2 564 and 3 019 nodes (3 425 without). Since
// a region-only node's QP bounds its sole's corners (ninth pass) 1 pays: stairs up
// 2 348 -> 1 663 nodes (lens) and 580 -> 439 (rounded), stairs down 2 889 -> 2 127 and
// 534 -> 391, instructions on the stairs family -10 % / -12 %; tilted blocks, stones and
// flat ground within 0.4 %, the peak pallet +1-2 %, the gap +5 %; the walk requests within
// 2 % of their nodes.
constexpr int kRegionsFirst = 1;
constexpr double kFlatRegionM = 0.01;  // height range of a "flat" region, see Search::region_sequence_bound
// How much wider than its centre box a chosen region's step is taken when reach rows are
// tested for redundancy (Search::build).
constexpr double kBoxMarginM = 0.01;
const double kInf = std::numeric_limits<double>::infinity();

struct Assignment {
  int region = -1;  // index into the preprocessed region list
  int sector = kUnassigned;
};

// A solved node's relaxed steps (Search::poses) and final QP iterate, shared by its
// children to start their QPs from.
struct ParentStart {
  std::vector<double> pose;
  QpIterate iterate;
};

struct Node {
  int problem = 0;
  std::vector<Assignment> assigned;  // a prefix, and perhaps the final step's region
  double lower_bound = -kInf;
  std::shared_ptr<const ParentStart> parent;  // null at a root
  long order = 0;  // when it was opened, in the rounds of search_window (breaks ties in the bound)
};

struct SubProblem {
  Foot lead = Foot::kLeft;
  int n = 1;
  double root_bound = -kInf;
  std::vector<Assignment> seed;  // warm start, empty when none
};

struct Fixed {
  double v[kNv];
};

// a·p + c·z <= h for a step's centre p (xy) and height z.
struct HeightCut {
  Eigen::Vector2d a;
  double c;
  double h;
};

struct Candidates {
  bool ready = false;
  int count = 0;  // regions the step may still use
  Eigen::Vector2d lo, hi;  // their foot-centre boxes' bounding box
  double zlo = 0, zhi = 0;
  std::vector<HeightCut> cuts;
  std::vector<int> regions;  // their indices
};

using Clock = std::chrono::steady_clock;

class Search {
 public:
  Search(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions)
      : problem_(problem), params_(params), regions_(regions) {
    const double yl = problem.start_left.yaw_rad;
    theta_ref_ = yl + 0.5 * wrap_pi(problem.start_right.yaw_rad - yl);
    w_ = params.yaw_sector_rad;
    e_ = sector_chord_error(w_);
    reach_max_ = std::hypot(std::max(params.max_forward_m, params.max_backward_m), params.max_width_m);
    // The reach geometry depends on the reach box only and takes a few milliseconds of
    // sampling: computed once per thread and box, so a warm re-plan does not pay for it.
    struct ReachGeometry {
      double box[5] = {-1, -1, -1, -1, -1};
      int num_discs = 0;
      Disc discs[kMaxDiscs];
      std::vector<double> support, support_block;
      double support_pad = 0.0;
    };
    thread_local ReachGeometry cached;
    const double box[5] = {params.max_forward_m, params.max_backward_m, params.min_width_m, params.max_width_m,
                           params.rounded_reach ? 1.0 : 0.0};
    if (std::equal(box, box + 5, cached.box)) {
      num_discs_ = cached.num_discs;
      std::copy(cached.discs, cached.discs + kMaxDiscs, discs_);
      support_ = cached.support;
      support_block_ = cached.support_block;
      support_pad_ = cached.support_pad;
    } else {
      const double x0 = -params.max_backward_m, x1 = params.max_forward_m;
      const double y0 = params.min_width_m, y1 = params.max_width_m;
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      if (!params.rounded_reach) {
        // Reach set (left foot moving, previous foot's frame): the lens of two equal discs
        // through the box's top, bottom and its forward/backward ends (inscribed 16-gons).
        // Everything inside one disc lies on the far side of the other's centre, where only
        // sides within π/2 + π/8 of its apex direction can bind.
        const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
        const double r = (hx * hx + hy * hy) / (2.0 * hy);
        const double keep = 0.5 * M_PI + M_PI / 8 - M_PI / 16;  // the side's half angle is added in build()
        num_discs_ = 2;
        discs_[0] = {Eigen::Vector2d(cx, y1 - r), r, 16, 0.5 * M_PI - keep, 0.5 * M_PI + keep};
        discs_[1] = {Eigen::Vector2d(cx, y0 + r), r, 16, -0.5 * M_PI - keep, -0.5 * M_PI + keep};
      } else {
        // The intersection of four 1 m discs, each with its apex on one side of the reach
        // box [-max_backward, max_forward] × [min_width, max_width] (inscribed 32-gons): it
        // lies inside the box and keeps most of its corners, which the lens loses (forward
        // 0.3 m at width 0.2 m, which stepping stones need, is outside the lens).
        const double r = 1.0;
        num_discs_ = 4;
        const double apex[4] = {0.5 * M_PI, -0.5 * M_PI, 0.0, M_PI};
        discs_[0] = {Eigen::Vector2d(cx, y1 - r), r, 32, 0, 0};  // outer (max width) side
        discs_[1] = {Eigen::Vector2d(cx, y0 + r), r, 32, 0, 0};  // inner (min width) side
        discs_[2] = {Eigen::Vector2d(x1 - r, cy), r, 32, 0, 0};  // forward
        discs_[3] = {Eigen::Vector2d(x0 + r, cy), r, 32, 0, 0};  // backward
        // Bearings (from each disc's centre) of every point the other discs leave: only sides
        // of the disc's polygon facing those can bind, so the others are left out.
        std::vector<Eigen::Vector2d> pts;
        for (int ix = -60; ix <= 60; ++ix)
          for (int iy = -60; iy <= 60; ++iy) pts.emplace_back(cx + 0.02 * ix, cy + 0.02 * iy);
        for (int d = 0; d < num_discs_; ++d) {
          double lo = kInf, hi = -kInf;
          for (const auto& p : pts) {
            bool inside = true;
            for (int k = 0; k < num_discs_ && inside; ++k)
              if (k != d) inside = (p - discs_[k].c).norm() <= discs_[k].r + 0.02;
            if (!inside) continue;
            // Relative to the apex direction, so the range is continuous across ±π.
            const double rel = wrap_pi(std::atan2(p.y() - discs_[d].c.y(), p.x() - discs_[d].c.x()) - apex[d]);
            lo = std::min(lo, rel);
            hi = std::max(hi, rel);
          }
          discs_[d].bearing_lo = apex[d] + lo - 0.02;
          discs_[d].bearing_hi = apex[d] + hi + 0.02;
        }
      }
      // Support function of the reach set (left foot moving), tabulated over bearing: a step
      // from a foot whose yaw is only known to lie in [lo, hi] stays inside every half-plane
      // n·d <= max over that range, whatever (c, s) the relaxation picks.
      {
        std::vector<Eigen::Vector2d> boundary;
        for (int d = 0; d < num_discs_; ++d) {
          for (int i = 0; i < 2000; ++i) {
            const double a = 2 * M_PI * i / 2000;
            const Eigen::Vector2d p = discs_[d].c + discs_[d].r * Eigen::Vector2d(std::cos(a), std::sin(a));
            bool inside = true;
            for (int k = 0; k < num_discs_ && inside; ++k)
              if (k != d) inside = (p - discs_[k].c).norm() <= discs_[k].r + 1e-12;
            if (inside) boundary.push_back(p);
          }
        }
        support_.assign(kSupportBins, -1e300);
        double max_norm = 0.0;
        for (const auto& p : boundary) max_norm = std::max(max_norm, p.norm());
        for (int k = 0; k < kSupportBins; ++k) {
          const Eigen::Vector2d dir(std::cos(2 * M_PI * k / kSupportBins), std::sin(2 * M_PI * k / kSupportBins));
          for (const auto& p : boundary) support_[k] = std::max(support_[k], dir.dot(p));
        }
        // Between bins the support changes by at most |u|max per radian; sampled arcs
        // (2000 per circle) lose under r(1 − cos(π/2000)) < 2e-6.
        support_pad_ = max_norm * (M_PI / kSupportBins) + 1e-5;
        // Twice over: a range of bins that wraps past 2π reads contiguously (support_max).
        support_.resize(2 * kSupportBins);
        std::copy(support_.begin(), support_.begin() + kSupportBins, support_.begin() + kSupportBins);
        support_block_.assign(2 * kSupportBins / kSupportBlock, -1e300);
        for (int k = 0; k < 2 * kSupportBins; ++k)
          support_block_[k / kSupportBlock] = std::max(support_block_[k / kSupportBlock], support_[k]);
      }
      std::copy(box, box + 5, cached.box);
      cached.num_discs = num_discs_;
      std::copy(discs_, discs_ + kMaxDiscs, cached.discs);
      cached.support = support_;
      cached.support_block = support_block_;
      cached.support_pad = support_pad_;
    }
    // Trigonometry build() needs for every node, once: the discs' side normals, the
    // support rows' directions, the sector ends and middles.
    cos_half_w_ = std::cos(0.5 * w_);
    for (int d = 0; d < num_discs_; ++d) {
      discs_[d].apothem = std::cos(M_PI / discs_[d].sides);
      side_cs_[d].resize(discs_[d].sides);
      for (int m = 0; m < discs_[d].sides; ++m) {
        const double phi = 2 * M_PI * m / discs_[d].sides;
        side_cs_[d][m] = Eigen::Vector2d(std::cos(phi), std::sin(phi));
      }
    }
    for (int m = 0; m < kPolygonSides; ++m) {
      const double phi = 2 * M_PI * m / kPolygonSides;
      polygon_cs_[m] = Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    for (int b = -kSectorTable; b <= kSectorTable; ++b) {
      end_cs_[b + kSectorTable] = Eigen::Vector2d(std::cos(sector_lo(b)), std::sin(sector_lo(b)));
      const double mid = theta_ref_ + b * w_;
      mid_cs_[b + kSectorTable] = Eigen::Vector2d(std::cos(mid), std::sin(mid));
    }
    corner_[0] = Eigen::Vector2d(0.5 * params.foot_length_m, 0.5 * params.foot_width_m);
    corner_[1] = Eigen::Vector2d(0.5 * params.foot_length_m, -0.5 * params.foot_width_m);
    corner_[2] = -corner_[0];
    corner_[3] = -corner_[1];

    start_[0] = fixed_of(problem.start_left);
    start_[1] = fixed_of(problem.start_right);
    goal_yaw_ = theta_ref_ + wrap_pi(problem.goal.yaw_rad - theta_ref_);
    const int nr = static_cast<int>(regions.size());
    region_dist_.assign(nr * nr, 0.0);
    for (int a = 0; a < nr; ++a)
      for (int b = 0; b < nr; ++b) region_dist_[a * nr + b] = box_distance(regions[a], regions[b]);
    // Steps at least from a foot on region a to one on region b: breadth-first over the
    // one-step graph (foot-centre boxes within reach, heights within the step limits). A
    // chain of regions that turns (stones crossed diagonally, a way round a gap) needs more
    // steps than the straight distance says.
    region_hops_.assign(nr * nr, -1);
    {
      std::vector<int> queue;
      for (int a = 0; a < nr; ++a) {
        int* hops = &region_hops_[a * nr];
        hops[a] = 0;
        queue.assign(1, a);
        for (size_t head = 0; head < queue.size(); ++head) {
          const int u = queue[head];
          for (int b = 0; b < nr; ++b) {
            if (hops[b] >= 0 || region_dist_[u * nr + b] > reach_max_ + 1e-9) continue;
            if (regions[b].z_min - regions[u].z_max > params.max_step_up_m ||
                regions[u].z_min - regions[b].z_max > params.max_step_down_m)
              continue;
            hops[b] = hops[u] + 1;
            queue.push_back(b);
          }
        }
      }
    }
    {
      const Eigen::Vector2d d = problem.goal.p_W.head<2>() - 0.5 * (problem.start_left.p_W + problem.start_right.p_W).head<2>();
      if (d.norm() > 0.1) walk_dir_ = d.normalized();
    }
    // Hops from each region to the goal's region(s) in the region graph: dives head for
    // regions that lead to the goal rather than for the nearest one on a straight line.
    hops_to_goal_.assign(nr, -1);
    std::vector<int> queue;
    for (int r = 0; r < nr; ++r)
      if (regions[r].signed_distance(problem.goal.p_W.head<2>()) <= 0.0) {
        hops_to_goal_[r] = 0;
        queue.push_back(r);
        any_hops_ = true;
      }
    for (size_t head = 0; head < queue.size(); ++head) {
      const int b = queue[head];
      for (int a = 0; a < nr; ++a) {
        if (hops_to_goal_[a] >= 0 || region_dist_[a * nr + b] > reach_max_ + 1e-9) continue;
        if (regions[b].z_min - regions[a].z_max > params.max_step_up_m ||
            regions[a].z_min - regions[b].z_max > params.max_step_down_m)
          continue;
        hops_to_goal_[a] = hops_to_goal_[b] + 1;
        queue.push_back(a);
      }
    }
  }

  /// A lower bound on the number of steps from the start stance to a stance at the goal,
  /// or -1 when no chain of regions within step reach (and step height) connects them.
  /// Breadth-first search over the regions' foot-centre boxes, which over-approximates
  /// where a foot can go, so -1 proves that the goal cannot be reached.
  int steps_to_goal_lower_bound() {
    const int nr = static_cast<int>(regions_.size());
    std::vector<int>& depth = depth_from_start_;
    depth.assign(nr, -1);
    std::vector<int> queue;
    for (int r = 0; r < nr; ++r) {
      for (int f = 0; f < 2; ++f) {
        const Fixed& st = start_[f];
        const Region& cand = regions_[r];
        const double dx = std::max({0.0, cand.lo_xy.x() - st.v[kX], st.v[kX] - cand.hi_xy.x()});
        const double dy = std::max({0.0, cand.lo_xy.y() - st.v[kY], st.v[kY] - cand.hi_xy.y()});
        if (depth[r] < 0 && std::hypot(dx, dy) <= reach_max_ + 1e-9 && cand.z_min - st.v[kZ] <= params_.max_step_up_m &&
            st.v[kZ] - cand.z_max <= params_.max_step_down_m) {
          depth[r] = 1;
          queue.push_back(r);
        }
      }
    }
    for (size_t head = 0; head < queue.size(); ++head) {
      const int a = queue[head];
      for (int b = 0; b < nr; ++b) {
        if (depth[b] >= 0 || region_dist_[a * nr + b] > reach_max_ + 1e-9) continue;
        if (regions_[b].z_min - regions_[a].z_max > params_.max_step_up_m ||
            regions_[a].z_min - regions_[b].z_max > params_.max_step_down_m)
          continue;
        depth[b] = depth[a] + 1;
        queue.push_back(b);
      }
    }
    const Eigen::Vector2d g = problem_.goal.p_W.head<2>();
    const Eigen::Vector2d s = 0.5 * Eigen::Vector2d(start_[0].v[kX] + start_[1].v[kX], start_[0].v[kY] + start_[1].v[kY]);
    // A step moves one foot at most reach_max from the other, hence the stance centre at
    // most reach_max: (|new − old| <= |new − other| + |other − old|) / 2.
    const int by_distance = static_cast<int>(std::floor((g - s).norm() / reach_max_));
    int best = -1;
    for (int r = 0; r < nr; ++r) {
      if (depth[r] < 0 || regions_[r].signed_distance(g) > 0.0) continue;
      if (best < 0 || depth[r] < best) best = depth[r];
    }
    return best < 0 ? -1 : std::max(best, by_distance);
  }

  /// Steps needed at least to reach each region from the start (-1: never), valid after
  /// steps_to_goal_lower_bound(); and region-graph hops from each region to the goal's.
  const std::vector<int>& depth_from_start() const { return depth_from_start_; }
  const std::vector<int>& hops_to_goal() const { return hops_to_goal_; }
  double reach_max() const { return reach_max_; }

  // cos and sin of sector k's lower end (sector_end(k + 1): its upper end) and middle.
  Eigen::Vector2d sector_end(int k) const {
    if (k >= -kSectorTable && k <= kSectorTable) return end_cs_[k + kSectorTable];
    return {std::cos(sector_lo(k)), std::sin(sector_lo(k))};
  }
  Eigen::Vector2d sector_mid(int k) const {
    if (k >= -kSectorTable && k <= kSectorTable) return mid_cs_[k + kSectorTable];
    const double mid = theta_ref_ + k * w_;
    return {std::cos(mid), std::sin(mid)};
  }

  int sector_of(double theta) const { return static_cast<int>(std::floor((theta - theta_ref_) / w_ + 0.5)); }
  double sector_lo(int k) const { return theta_ref_ + (k - 0.5) * w_; }
  double sector_hi(int k) const { return theta_ref_ + (k + 0.5) * w_; }

  Foot foot_of(const SubProblem& sp, int j) const { return (j % 2 == 1) ? sp.lead : other(sp.lead); }

  // Pose index j <= 0: 0 is the foot that stays (opposite of the lead), -1 the lead's start.
  const Fixed& fixed_pose(const SubProblem& sp, int j) const {
    const Foot f = j == 0 ? other(sp.lead) : sp.lead;
    return start_[f == Foot::kLeft ? 0 : 1];
  }

  /// Builds the node's QP. Returns false when a step has no candidate region left (or no
  /// chain of them from the start), or when goal_bound() alone reaches `prune_at` (then the
  /// QP is left unbuilt). The node's bound is the QP's plus constant().
  bool build(const SubProblem& sp, const std::vector<Assignment>& as, BandedQp& qp, double prune_at = kInf) {
    const int n = sp.n;
    leaf_ = true;  // every step's region and sector chosen: the QP must be the exact model
    for (const Assignment& a : as) leaf_ = leaf_ && a.region >= 0 && a.sector != kUnassigned;
    qp.reset(kNv * n, 2 * kNv - 1);
    constant_ = params_.step_cost * n;
    // Per step: physical quantities as linear forms of the variables.
    phys_.resize(n + 1);
    intervals_.resize(n + 1);
    int last = 0;  // the last step before j with region and sector assigned (0 = start)
    from_.resize(n + 1);
    for (int j = 1; j <= n; ++j) {
      const int b = kNv * (j - 1);
      LinearForm* q = phys_[j].q;
      for (int i = 0; i < kNv; ++i) {  // emptied, not value-initialised (that zeroes 200 bytes each)
        q[i].size = 0;
        q[i].constant = 0.0;
      }
      q[kX].add(b + kX, 1);
      q[kY].add(b + kY, 1);
      q[kYaw].add(b + kYaw, 1);
      const Assignment& a = as[j - 1];
      if (a.region >= 0) {
        const Region& r = regions_[a.region];
        const double nz = r.plane_W[2];
        q[kZ].add(b + kX, -r.plane_W[0] / nz);
        q[kZ].add(b + kY, -r.plane_W[1] / nz);
        q[kZ].constant = -r.plane_W[3] / nz;
        qp.add_diagonal(b + kZ, 1.0);
      } else {
        q[kZ].add(b + kZ, 1);
      }
      if (a.sector != kUnassigned) {
        const double lo = sector_lo(a.sector);
        const Eigen::Vector2d cs_lo = sector_end(a.sector), cs_hi = sector_end(a.sector + 1);
        const double gc = (cs_hi.x() - cs_lo.x()) / w_, gs = (cs_hi.y() - cs_lo.y()) / w_;
        q[kC].add(b + kYaw, gc);
        q[kC].constant = cs_lo.x() - gc * lo;
        q[kS].add(b + kYaw, gs);
        q[kS].constant = cs_lo.y() - gs * lo;
        qp.add_diagonal(b + kC, 1.0);
        qp.add_diagonal(b + kS, 1.0);
      } else {
        q[kC].add(b + kC, 1);
        q[kS].add(b + kS, 1);
        qp.add_diagonal(b + kC, 1e-6);
        qp.add_diagonal(b + kS, 1e-6);
      }
      for (int i = 0; i < kNv; ++i) qp.add_diagonal(b + i, 1e-9);
    }
    // Yaw intervals propagated from the start through the yaw-change limits and, where
    // assigned, intersected with the sector: a child's intervals then always lie inside
    // its parent's, so the relaxation only tightens down the tree.
    {
      double lo = fixed_pose(sp, 0).v[kYaw], hi = lo;
      for (int j = 1; j <= n; ++j) {
        double dmin, dmax;
        yaw_limits(foot_of(sp, j), &dmin, &dmax);
        lo += dmin;
        hi += dmax;
        if (as[j - 1].sector != kUnassigned) {
          lo = std::max(lo, sector_lo(as[j - 1].sector));
          hi = std::min(hi, sector_hi(as[j - 1].sector));
          if (lo > hi) return false;
        }
        intervals_[j] = {lo, hi};
      }
      if (std::isfinite(prune_at) && !tighten_yaw_to_goal(sp, prune_at)) return false;
    }
    // The bound over region sequences first: a node it prunes costs no QP assembly.
    for (int j = 1, done = 0; j <= n; ++j) {
      from_[j] = done;
      if (as[j - 1].region >= 0 && as[j - 1].sector != kUnassigned) done = j;
    }
    if (!region_sequence_bound(sp, as, prune_at)) return false;
    goal_bound_ = constant_ + (n == 1 ? fixed_goal_cost(sp) : 0.0) + sequence_all_;
    if (goal_bound_ >= prune_at) return false;
    constant_ += height_split_;

    // The xy box a step's centre is held in by its own rows: an open step's candidate box,
    // a chosen region's centre box (1 cm wider: with a sector's chord the corner rows imply
    // it only to within the chord error), the staying start foot's point. False when the
    // step has no candidate (build fails at that step anyway).
    auto step_box = [&](int k, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
      if (k == 0) {
        const Fixed& f = fixed_pose(sp, 0);
        *lo = *hi = Eigen::Vector2d(f.v[kX], f.v[kY]);
        return true;
      }
      const Assignment& ak = as[k - 1];
      if (ak.region >= 0) {
        const Eigen::Vector2d margin(kBoxMarginM, kBoxMarginM);
        *lo = regions_[ak.region].lo_xy - margin;
        *hi = regions_[ak.region].hi_xy + margin;
        return true;
      }
      const Candidates& c = candidates(sp, as, from_[k], k - from_[k]);
      *lo = c.lo;
      *hi = c.hi;
      return c.count > 0;
    };
    for (int j = 1; j <= n; ++j) {
      const Foot foot = foot_of(sp, j);
      const double sigma = side_sign(foot);
      const double e_prev = j == 1 ? 0.0 : e_;
      // A reach row n·(p_j − p_{j−1}) + (terms in the previous foot's (c, s)) <= h that
      // cannot bind anywhere in the two steps' boxes is implied by their rows and left out:
      // the feasible set, hence the node's bound, stays the same (stones between two chosen
      // stones: the rows facing backwards and inwards).
      Eigen::Vector2d box_lo, box_hi, prev_lo, prev_hi;
      const bool boxed = step_box(j, &box_lo, &box_hi) && step_box(j - 1, &prev_lo, &prev_hi);
      auto reach_max = [&](double ux, double uy) {  // max of u·(p_j − p_{j−1}) over the boxes
        return (ux >= 0 ? ux * box_hi.x() - ux * prev_lo.x() : ux * box_lo.x() - ux * prev_hi.x()) +
               (uy >= 0 ? uy * box_hi.y() - uy * prev_lo.y() : uy * box_lo.y() - uy * prev_hi.y());
      };
      // The previous foot's (c, s) at the ends of its yaw interval (exact for the start foot,
      // on its sector's chord otherwise): a row's (c, s) terms are largest at one of them.
      Eigen::Vector2d prev_cs[2];
      if (j == 1) {
        const Fixed& f = fixed_pose(sp, 0);
        prev_cs[0] = prev_cs[1] = Eigen::Vector2d(f.v[kC], f.v[kS]);
      } else if (as[j - 2].sector != kUnassigned) {
        const int k = as[j - 2].sector;
        const Eigen::Vector2d cs_lo = sector_end(k), cs_hi = sector_end(k + 1);
        const Eigen::Vector2d g = (cs_hi - cs_lo) / w_;
        prev_cs[0] = cs_lo + g * (intervals_[j - 1].first - sector_lo(k));
        prev_cs[1] = cs_lo + g * (intervals_[j - 1].second - sector_lo(k));
      }
      // Reach: the discs, each an inscribed polygon about its (approximately)
      // rotated centre, shrunk by the chord error e·|o|. With the previous foot's rotation
      // a chord (or exact), only the sides facing the bearings the other discs leave can
      // bind (tabulated in the constructor, widened by the sector's half width and a side's
      // half angle); the others are left out without changing the feasible set.
      // With the previous foot's sector open, its (c, s) may lie anywhere in the hull of
      // the arc; the discs are then left out altogether and the support rows below bound
      // the reach (a relaxation; a leaf has every sector). Over half of a node QP's rows
      // were those 32 sides per open step: 3-20 % more nodes, about a quarter fewer
      // instructions on the stairs and tilted blocks (README, sixth pass). An inner node
      // keeps only the sides within half the tabulated bearing range (kInnerBearingScale),
      // again a relaxation.
      const bool prev_chord = j == 1 || as[j - 2].sector != kUnassigned;
      const double prev_mid = j == 1 ? fixed_pose(sp, 0).v[kYaw]
                               : (prev_chord ? 0.5 * (sector_lo(as[j - 2].sector) + sector_hi(as[j - 2].sector)) : 0.0);
      const double prev_half = j == 1 ? 0.0 : 0.5 * w_;
      for (int d = 0; d < num_discs_ && prev_chord; ++d) {
        const int sides = discs_[d].sides;
        const Eigen::Vector2d o(discs_[d].c.x(), sigma * discs_[d].c.y());
        const double rho = (discs_[d].r - e_prev * o.norm()) * discs_[d].apothem;
        // A right foot's frame is the left's mirrored in y: bearings change sign.
        const double b_lo = sigma > 0 ? discs_[d].bearing_lo : -discs_[d].bearing_hi;
        const double b_hi = sigma > 0 ? discs_[d].bearing_hi : -discs_[d].bearing_lo;
        const double b_mid = prev_mid + 0.5 * (b_lo + b_hi);
        const double b_half = 0.5 * (b_hi - b_lo) * (leaf_ ? 1.0 : kInnerBearingScale) + prev_half + M_PI / sides;
        for (int m = 0; m < sides; ++m) {
          const double phi = 2 * M_PI * m / sides;
          if (std::abs(wrap_pi(phi - b_mid)) > b_half) continue;
          const double nx = side_cs_[d][m].x(), ny = side_cs_[d][m].y();
          const double kc = -(nx * o.x() + ny * o.y()), ks = -(-nx * o.y() + ny * o.x());
          if (boxed && reach_max(nx, ny) + std::max(kc * prev_cs[0].x() + ks * prev_cs[0].y(), kc * prev_cs[1].x() + ks * prev_cs[1].y()) <
                           rho - 1e-9)
            continue;
          LinearForm f;
          axpy(f, nx, sp, j, kX);
          axpy(f, ny, sp, j, kY);
          axpy(f, -nx, sp, j - 1, kX);
          axpy(f, -ny, sp, j - 1, kY);
          // R o = (c ox - s oy, s ox + c oy)
          axpy(f, -(nx * o.x() + ny * o.y()), sp, j - 1, kC);
          axpy(f, -(-nx * o.y() + ny * o.x()), sp, j - 1, kS);
          f.constant -= rho;
          qp.add_constraint(f, row_tag(j, 0, 64 * d + m));
        }
      }
      if (!prev_chord) {
        const double lo = intervals_[j - 1].first, hi = intervals_[j - 1].second;
        for (int m = 0; m < kPolygonSides; ++m) {
          const double phi = 2 * M_PI * m / kPolygonSides;
          // Bearing of n in the previous foot's frame, mirrored for a right foot.
          const double h = sigma > 0 ? support_max(phi - hi, phi - lo) : support_max(lo - phi, hi - phi);
          const Eigen::Vector2d& u = polygon_cs_[m];
          if (boxed && reach_max(u.x(), u.y()) < h - 1e-9) continue;
          LinearForm f;
          axpy(f, u.x(), sp, j, kX);
          axpy(f, u.y(), sp, j, kY);
          axpy(f, -u.x(), sp, j - 1, kX);
          axpy(f, -u.y(), sp, j - 1, kY);
          f.constant -= h;
          qp.add_constraint(f, row_tag(j, 1, m));
        }
      }
      // Height change and yaw change limits. A height limit that the two steps' height
      // ranges already keep (a chosen region's range over its polygon, an open step's
      // candidate range, the start foot's height) is implied and left out, as are the
      // reach rows above.
      {
        double zlo[2], zhi[2];  // step j, step j - 1
        for (int t = 0; t < 2; ++t) {
          const int k = j - t;
          if (k == 0) {
            zlo[t] = zhi[t] = fixed_pose(sp, 0).v[kZ];
          } else if (as[k - 1].region >= 0) {
            zlo[t] = regions_[as[k - 1].region].z_min;
            zhi[t] = regions_[as[k - 1].region].z_max;
          } else {
            const Candidates& c = candidates(sp, as, from_[k], k - from_[k]);
            zlo[t] = c.count > 0 ? c.zlo : -kInf;
            zhi[t] = c.count > 0 ? c.zhi : kInf;
          }
        }
        LinearForm up;
        axpy(up, 1, sp, j, kZ);
        axpy(up, -1, sp, j - 1, kZ);
        LinearForm down = negated(up);
        up.constant -= params_.max_step_up_m;
        down.constant -= params_.max_step_down_m;
        if (zhi[0] - zlo[1] > params_.max_step_up_m - 1e-9) qp.add_constraint(up, row_tag(j, 2, 0));
        if (zhi[1] - zlo[0] > params_.max_step_down_m - 1e-9) qp.add_constraint(down, row_tag(j, 2, 1));
        double dmin, dmax;
        yaw_limits(foot, &dmin, &dmax);
        LinearForm dy;
        axpy(dy, 1, sp, j, kYaw);
        axpy(dy, -1, sp, j - 1, kYaw);
        LinearForm dyn = negated(dy);
        dy.constant -= dmax;
        dyn.constant += dmin;
        // The yaw intervals are bounds of their own (rows below): a limit they keep is
        // implied (the first step's, propagated from the start, always).
        const double prev_lo = j == 1 ? fixed_pose(sp, 0).v[kYaw] : intervals_[j - 1].first;
        const double prev_hi = j == 1 ? prev_lo : intervals_[j - 1].second;
        if (intervals_[j].second - prev_lo > dmax + 1e-12) qp.add_constraint(dy, row_tag(j, 2, 2));
        if (intervals_[j].first - prev_hi < dmin - 1e-12) qp.add_constraint(dyn, row_tag(j, 2, 3));
      }
      // Region.
      const Assignment& a = as[j - 1];
      if (a.region >= 0) {
        const Region& r = regions_[a.region];
        const double e_here = a.sector != kUnassigned ? e_ : 0.0;
        // With the sector's chord, n·M(θ)κ is linear in θ, so a corner whose value is at or
        // below another corner's at both ends of the step's yaw interval can never bind
        // first (all corners have the same |κ|, hence the same tightened offset): its row is
        // implied and left out. The feasible set stays exactly the same; for a rectangle about 2
        // of the 4 corners remain per edge.
        Eigen::Vector2d chord_lo = Eigen::Vector2d::Zero(), chord_hi = Eigen::Vector2d::Zero();
        if (a.sector != kUnassigned) {
          const double slo = sector_lo(a.sector);
          const Eigen::Vector2d cs_lo = sector_end(a.sector), cs_hi = sector_end(a.sector + 1);
          const double gc = (cs_hi.x() - cs_lo.x()) / w_, gs = (cs_hi.y() - cs_lo.y()) / w_;
          const double t0 = intervals_[j].first, t1 = intervals_[j].second;
          chord_lo = Eigen::Vector2d(cs_lo.x() + gc * (t0 - slo), cs_lo.y() + gs * (t0 - slo));
          chord_hi = Eigen::Vector2d(cs_lo.x() + gc * (t1 - slo), cs_lo.y() + gs * (t1 - slo));
        }
        auto corner_value = [](const Eigen::Vector2d& nv, const Eigen::Vector2d& k, const Eigen::Vector2d& cs) {
          return nv.x() * (cs.x() * k.x() - cs.y() * k.y()) + nv.y() * (cs.y() * k.x() + cs.x() * k.y());
        };
        for (size_t ed = 0; ed < r.normals_xy.size(); ++ed) {
          const Eigen::Vector2d& nv = r.normals_xy[ed];
          for (int ki = 0; ki < 4; ++ki) {
            const Eigen::Vector2d& k = corner_[ki];
            if (a.sector != kUnassigned) {
              const double vlo = corner_value(nv, k, chord_lo), vhi = corner_value(nv, k, chord_hi);
              bool implied = false;
              for (int kj = 0; kj < 4 && !implied; ++kj) {
                if (kj == ki) continue;
                const double wlo = corner_value(nv, corner_[kj], chord_lo), whi = corner_value(nv, corner_[kj], chord_hi);
                const bool dominates = wlo >= vlo && whi >= vhi;
                const bool strictly = wlo > vlo || whi > vhi;
                implied = dominates && (strictly || kj < ki);
              }
              if (implied) continue;
            }
            LinearForm f;
            axpy(f, nv.x(), sp, j, kX);
            axpy(f, nv.y(), sp, j, kY);
            if (a.sector != kUnassigned) {
              axpy(f, nv.x() * k.x() + nv.y() * k.y(), sp, j, kC);
              axpy(f, -nv.x() * k.y() + nv.y() * k.x(), sp, j, kS);
            }
            // Without a sector only the centre's half-foot-width clearance is implied.
            f.constant -= a.sector != kUnassigned ? r.offsets[ed] - e_here * k.norm()
                                                  : r.offsets[ed] - 0.5 * params_.foot_width_m;
            qp.add_constraint(f, row_tag(j, 3, static_cast<int>(4 * ed) + ki));
            if (a.sector == kUnassigned) break;
          }
        }
        // A region chosen ahead of its sector: each child's sole corners satisfy the rows
        // below with its chord for (c, s) and the chord-error margin, so they hold with the
        // relaxed (c, s) too (kept near the unit circle by the chord edges and angle cuts).
        // They bound how near an edge the sole can stand where the centre clearance above
        // alone let it stand half a width from every edge (ninth pass: the live request
        // fast_drc_15 5 261 -> 3 577 nodes to prove, fast_drc_25 9 259 -> 7 717, request_26
        // 458 -> 35; bench nodes -2 % with the lens, -4 % with the rounded reach).
        if (a.sector == kUnassigned) {
          for (size_t ed = 0; ed < r.normals_xy.size(); ++ed) {
            const Eigen::Vector2d& nv = r.normals_xy[ed];
            for (int ki = 0; ki < 4; ++ki) {
              const Eigen::Vector2d& k = corner_[ki];
              LinearForm f;
              axpy(f, nv.x(), sp, j, kX);
              axpy(f, nv.y(), sp, j, kY);
              axpy(f, nv.x() * k.x() + nv.y() * k.y(), sp, j, kC);
              axpy(f, -nv.x() * k.y() + nv.y() * k.x(), sp, j, kS);
              f.constant -= r.offsets[ed] - e_ * k.norm();
              qp.add_constraint(f, row_tag(j, 3, 512 + static_cast<int>(4 * ed) + ki));
            }
          }
        }
      } else {
        const Candidates& cand = candidates(sp, as, last, j - last);
        if (cand.count == 0) return false;
        bound(qp, sp, j, kX, cand.lo.x(), cand.hi.x(), row_tag(j, 4, 0));
        bound(qp, sp, j, kY, cand.lo.y(), cand.hi.y(), row_tag(j, 4, 2));
        bound(qp, sp, j, kZ, cand.zlo, cand.zhi, row_tag(j, 4, 4));
        for (const HeightCut& cut : cand.cuts) {
          LinearForm f;
          axpy(f, cut.a.x(), sp, j, kX);
          axpy(f, cut.a.y(), sp, j, kY);
          axpy(f, cut.c, sp, j, kZ);
          f.constant -= cut.h;
          qp.add_constraint(f, row_tag(j, 5, static_cast<int>(&cut - cand.cuts.data())));
        }
      }
      // Yaw sector or interval, and the hull of the arc for unassigned (c, s).
      bound(qp, sp, j, kYaw, intervals_[j].first, intervals_[j].second, row_tag(j, 6, 0));
      if (a.sector == kUnassigned) {
        // Every child's (c, s) lies on the chord of the sector it picks, and the chords of
        // consecutive sectors (less than a turn of them) are edges of one polygon inscribed
        // in the unit circle: (c, s) lies on the inner side of each of their lines,
        // u(mid_k)·(c, s) <= cos(w/2). Tighter than tangents of the arc (<= 1) and fewer
        // rows (ninth pass: bench nodes 13.2 k -> 12.8 k with the cuts below, stairs up
        // 2 511 -> 2 348; stairs instructions -7 %). Wider spans keep tangents.
        const int k0 = sector_of(intervals_[j].first), k1 = sector_of(intervals_[j].second);
        const double lo = sector_lo(k0), hi = sector_hi(k1);
        const double width = hi - lo;
        if (k1 - k0 + 1 <= 8 && (k1 - k0 + 1) * w_ < 2 * M_PI - 1e-9) {
          for (int k = k0; k <= k1; ++k) {
            const Eigen::Vector2d u = sector_mid(k);
            LinearForm f;
            axpy(f, u.x(), sp, j, kC);
            axpy(f, u.y(), sp, j, kS);
            f.constant -= cos_half_w_;
            qp.add_constraint(f, row_tag(j, 7, k - k0));
          }
        } else {
          const int tangents = width < M_PI ? 5 : 8;
          for (int t = 0; t < tangents; ++t) {
            const double phi = width < M_PI ? lo + width * t / (tangents - 1) : 2 * M_PI * t / tangents;
            LinearForm f;
            axpy(f, std::cos(phi), sp, j, kC);
            axpy(f, std::sin(phi), sp, j, kS);
            f.constant -= 1.0;
            qp.add_constraint(f, row_tag(j, 7, t));
          }
        }
        if (width < M_PI) {
          const double mid = 0.5 * (lo + hi);
          LinearForm f;
          axpy(f, -std::cos(mid), sp, j, kC);
          axpy(f, -std::sin(mid), sp, j, kS);
          f.constant += std::cos(0.5 * width);
          qp.add_constraint(f, row_tag(j, 7, 9));
        }
        // Tie (c, s) to θ: over an interval within ±π/2 of a direction φ, cos(θ − φ) is
        // concave, so it lies above its chord ℓ(θ); every child's (c, s) is within e of the
        // true rotation, so c cos φ + s sin φ >= ℓ(θ) − e holds in every child. Without
        // these the relaxation shrinks (c, s) towards zero and the nominal stance offsets
        // with it, and the bound says almost nothing about the relative-displacement cost.
        // Directions at the interval's ends and middle hold |(c, s)| up; the two farthest
        // ones that keep the interval within ±π/2 (yhi − π/2, ylo + π/2) hold the angle of
        // (c, s) to θ: 6 % fewer nodes on the bench, 14.5 % with the yaw intervals narrowed
        // by the cutoff (with the narrowing alone, the three inner cuts of a narrower
        // interval bounded some nodes lower than those of the wider one had).
        const double ylo = intervals_[j].first, yhi = intervals_[j].second, span = yhi - ylo;
        const double phis[5] = {yhi - 0.5 * M_PI, ylo, 0.5 * (ylo + yhi), yhi, ylo + 0.5 * M_PI};
        for (int k = 0; k < 5; ++k) {
          const double phi = phis[k];
          if (std::max(phi - ylo, yhi - phi) > 0.5 * M_PI + 1e-12) continue;  // cos(θ − φ) not concave there
          if ((k == 0 && std::abs(phi - ylo) < 1e-6) || (k == 4 && std::abs(phi - yhi) < 1e-6)) continue;  // an end's cut
          // Where every sector the interval touches lies within ±π/2 of φ, the chords'
          // u(φ)·(c, s) is itself a concave piecewise-linear function of θ (it interpolates
          // cos(θ − φ) at the sector ends), so it lies above its own chord across the
          // interval and the cut needs no chord-error slack e.
          const int s0 = sector_of(ylo), s1 = sector_of(yhi);
          const bool exact = sector_lo(s0) >= phi - 0.5 * M_PI - 1e-12 && sector_hi(s1) <= phi + 0.5 * M_PI + 1e-12;
          auto chord_value = [&](double t) {
            const int q = sector_of(t);
            const double a = sector_lo(q), b = sector_hi(q);
            return ((t - a) * std::cos(b - phi) + (b - t) * std::cos(a - phi)) / w_;
          };
          const double flo = exact ? chord_value(ylo) : std::cos(ylo - phi);
          const double fhi = exact ? chord_value(yhi) : std::cos(yhi - phi);
          const double slope = span > 1e-9 ? (fhi - flo) / span : 0.0;
          LinearForm f;
          axpy(f, -std::cos(phi), sp, j, kC);
          axpy(f, -std::sin(phi), sp, j, kS);
          axpy(f, slope, sp, j, kYaw);
          f.constant += flo - slope * ylo - (exact ? 0.0 : e_) - (span > 1e-9 ? 0.0 : 1e-9);
          qp.add_constraint(f, row_tag(j, 8, k));
        }
      }

      // Cost: displacement from the nominal placement in the previous foot's frame.
      const bool final_step = j == sp.n;
      const double* wt = final_step ? params_.final_relative_weights : params_.relative_weights;
      const Eigen::Vector2d nom(final_step ? 0.0 : params_.nominal_forward_m, sigma * params_.nominal_width_m);
      LinearForm rx, ry, rz, ryaw;
      axpy(rx, 1, sp, j, kX);
      axpy(rx, -1, sp, j - 1, kX);
      axpy(rx, -nom.x(), sp, j - 1, kC);
      axpy(rx, nom.y(), sp, j - 1, kS);
      axpy(ry, 1, sp, j, kY);
      axpy(ry, -1, sp, j - 1, kY);
      axpy(ry, -nom.x(), sp, j - 1, kS);
      axpy(ry, -nom.y(), sp, j - 1, kC);
      axpy(rz, 1, sp, j, kZ);
      axpy(rz, -1, sp, j - 1, kZ);
      axpy(ryaw, 1, sp, j, kYaw);
      axpy(ryaw, -1, sp, j - 1, kYaw);
      qp.add_square(rx, wt[0]);
      qp.add_square(ry, wt[1]);
      if (!height_in_bound_[j]) qp.add_square(rz, wt[2]);
      qp.add_square(ryaw, wt[5]);
      if (a.region >= 0 && a.sector != kUnassigned) last = j;
    }
    // Goal terms on the last two feet. A foot whose region is open pays at least the least
    // goal cost on the regions it may use (region_goal_least) whatever the QP does. When that
    // is what a goal_tolerance_m miss costs or more, it replaces the foot's goal terms as a
    // constant: the QP would let them vanish anywhere in the hull of the candidates (a goal
    // beside a gap, as the live walk's carrot past a ramp's end). Below it the QP keeps the
    // terms, whose pull on the relaxed feet orders the children (replacing every positive
    // bound: 30 % more nodes on the easy live-walk requests).
    const double split_above = std::min(params_.goal_weights[0], params_.goal_weights[1]) * params_.goal_tolerance_m *
                               params_.goal_tolerance_m;
    for (int j = std::max(0, n - 1); j <= n; ++j) {
      const Foot foot = j >= 1 ? foot_of(sp, j) : other(sp.lead);
      const Eigen::Vector2d target = goal_foot(foot);
      LinearForm gx, gy, gyaw;
      axpy(gx, 1, sp, j, kX);
      gx.constant -= target.x();
      axpy(gy, 1, sp, j, kY);
      gy.constant -= target.y();
      axpy(gyaw, 1, sp, j, kYaw);
      gyaw.constant -= goal_yaw_;
      if (j == 0) {
        constant_ += fixed_goal_cost(sp);
        continue;
      }
      const double least = goal_least_[n - j];
      if (as[j - 1].region < 0 && least >= split_above) {
        constant_ += least;
        continue;
      }
      qp.add_square(gx, params_.goal_weights[0]);
      qp.add_square(gy, params_.goal_weights[1]);
      qp.add_square(gyaw, params_.goal_weights[5]);
    }
    return true;
  }

  double constant() const { return constant_; }
  /// Whether the node built last has every step's region and sector: its QP is the exact
  /// model and its solution a plan; an inner node's QP is a relaxation.
  bool leaf() const { return leaf_; }
  /// A second lower bound on every plan below the node built last, valid with the QP's:
  /// the step costs plus the goal terms of the last two feet when each stands as near to its
  /// goal pose as its region in some chain of regions from the start allows, plus the
  /// height changes along that chain (the other relative costs taken as zero).
  /// The QP lets a foot whose region is open stand anywhere in the hull of its candidates,
  /// so with a goal beside a gap (the live walk's carrot past a ramp's end, on a crease
  /// between two halves of the peak) its bound stays near zero; this one does not, and it
  /// prunes a node before its QP is solved.
  double goal_bound() const { return goal_bound_; }

  /// Every step's x, y, z, yaw, c, s (kNv per step) in the QP solution v of the node built
  /// last.
  void poses(const std::vector<double>& v, int n, std::vector<double>* out) const {
    out->resize(static_cast<size_t>(kNv) * n);
    for (int j = 1; j <= n; ++j)
      for (int i = 0; i < kNv; ++i) (*out)[kNv * (j - 1) + i] = phys_[j].q[i].eval(v.data());
  }

  /// A starting point for the QP of the node built last that puts its steps where `pose`
  /// (from poses() at its parent) has them: variables that still stand for a quantity take
  /// its value, those the node fixed (z on a region's plane, c and s on a sector's chord)
  /// stay at 0, their minimiser.
  void start_from(const std::vector<double>& pose, int n, std::vector<double>* v) const {
    v->assign(static_cast<size_t>(kNv) * n, 0.0);
    for (int j = 1; j <= n; ++j)
      for (int i = 0; i < kNv; ++i) {
        const LinearForm& q = phys_[j].q[i];
        if (q.size == 1 && q.idx[0] == kNv * (j - 1) + i && q.coef[0] == 1.0 && q.constant == 0.0)
          (*v)[kNv * (j - 1) + i] = pose[kNv * (j - 1) + i];
      }
  }

  /// The step's relaxed or exact position from a QP solution.
  Eigen::Vector3d position(const std::vector<double>& v, int j) const {
    const LinearForm* q = phys_[j].q;
    return {q[kX].eval(v.data()), q[kY].eval(v.data()), q[kZ].eval(v.data())};
  }
  double yaw(const std::vector<double>& v, int j) const { return phys_[j].q[kYaw].eval(v.data()); }

  /// The step (0-based) a node branches on, or -1 at a leaf. The last two steps' regions
  /// are chosen first: they carry the goal terms, and until they stand on regions the
  /// relaxation lets them sit at the goal at whatever height is cheapest (tilted blocks: gap
  /// 79 % → 3 % at the 1 s deadline; 4 × 3 stones, 17 regions, proven in under 1 s). Not
  /// when either may use more than kFinalFirstRegions regions: that many branches near the
  /// root cost more than they prove (7 × 4 stones, 30 regions: proven in 0.8 s in order, not
  /// within 1 s final-first). Then steps in order, each step's sector with its region (the
  /// region alone first for a step with more than kRegionsFirst candidates, see children();
  /// the sector alone for a step whose region was chosen ahead).
  int branch_index(const SubProblem& sp, const std::vector<Assignment>& as) {
    int first = 0;
    while (first < sp.n && as[first].region >= 0 && as[first].sector != kUnassigned) ++first;
    if (first == sp.n) return -1;
    if (final_first_ && first < sp.n - 2) {
      const int steps = sp.n - first;  // from step `first` (0 = start) to the final step
      const int last_count = candidates(sp, as, first, steps).count;
      const int before_count = candidates(sp, as, first, steps - 1).count;
      // With one region each there is nothing to choose ahead: the extra node would only
      // repeat its parent's relaxation.
      if (last_count <= kFinalFirstRegions && before_count <= kFinalFirstRegions &&
          std::max(last_count, before_count) > 1) {
        if (as[sp.n - 1].region < 0) return sp.n - 1;
        if (as[sp.n - 2].region < 0) return sp.n - 2;
      }
    }
    return first;
  }

  /// Whether branch_index may choose the last two regions first: only for searches that
  /// prove optimality towards a goal on a region (a window aimed at a corridor waypoint wants
  /// its first plan fast, and with the goal on no region the relaxation sits beside it
  /// anyway), once a plan reaching that goal is known.
  void set_final_first(bool on) { final_first_ = on; }

  /// Children of a node on step index `k` (from branch_index), best first.
  void children(const SubProblem& sp, const std::vector<Assignment>& as, int k, const std::vector<double>& v,
                std::vector<Assignment>* out) {
    out->clear();
    const int j = k + 1;
    int prev = k;  // the last step before j with region and sector (0 = start)
    while (prev > 0 && (as[prev - 1].region < 0 || as[prev - 1].sector == kUnassigned)) --prev;
    // A step with a wide choice of regions gets its region first and its sectors one level
    // down (a final step chosen ahead of the others always does): the bound of a
    // region-only child already has the region's plane, height sequence and goal cost, so
    // a region that cannot win is pruned once rather than once per sector. With few
    // candidates the extra level costs about what it saves (see kRegionsFirst).
    const bool region_only =
        as[k].region < 0 && (prev < k || candidates(sp, as, prev, j - prev).count > kRegionsFirst);
    double lo, hi;
    if (prev == 0) {
      lo = hi = fixed_pose(sp, 0).v[kYaw];
    } else {
      lo = sector_lo(as[prev - 1].sector);
      hi = sector_hi(as[prev - 1].sector);
    }
    for (int i = prev + 1; i <= j; ++i) {
      double dmin, dmax;
      yaw_limits(foot_of(sp, i), &dmin, &dmax);
      lo += dmin;
      hi += dmax;
    }
    // The node was built last: its intervals may be narrowed by the cutoff
    // (tighten_yaw_to_goal), and a sector outside them holds no plan worth a QP.
    lo = std::max(lo, intervals_[j].first);
    hi = std::min(hi, intervals_[j].second);
    const Eigen::Vector2d p = position(v, j).head<2>();
    const double theta = yaw(v, j);
    scored_.clear();
    for (int r = 0; r < static_cast<int>(regions_.size()); ++r) {
      if (as[k].region >= 0 ? r != as[k].region : !reachable(sp, as, prev, r, j - prev)) continue;
      const double hop_m = hops_to_goal_[r] >= 0 ? 0.3 * hops_to_goal_[r] : 100.0;
      const double dist = regions_[r].signed_distance(p) + (any_hops_ ? hop_m : 0.0);
      const bool seeded_region = !sp.seed.empty() && sp.seed[j - 1].region == r;
      if (region_only) {
        scored_.push_back({seeded_region ? -kInf : dist, {r, kUnassigned}});
        continue;
      }
      for (int s = sector_of(lo); s <= sector_of(hi); ++s) {
        if (sector_hi(s) < lo || sector_lo(s) > hi) continue;
        double score = dist + 0.05 * std::abs(theta - 0.5 * (sector_lo(s) + sector_hi(s))) / w_;
        if (seeded_region && sp.seed[j - 1].sector == s) score = -kInf;
        scored_.push_back({score, {r, s}});
      }
    }
    std::sort(scored_.begin(), scored_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& s : scored_) out->push_back(s.second);
  }

  /// Plan steps from a leaf solution.
  std::vector<PlannedStep> extract(const SubProblem& sp, const std::vector<Assignment>& as,
                                   const std::vector<double>& v) const {
    std::vector<PlannedStep> steps;
    for (int j = 1; j <= sp.n; ++j) {
      const Region& r = regions_[as[j - 1].region];
      PlannedStep st;
      st.foot = foot_of(sp, j);
      st.p_W = position(v, j);
      st.rpy_rad = foot_rpy(r.plane_W.head<3>(), wrap_pi(yaw(v, j)));
      st.region_id = r.id;
      st.region_index = r.index;
      steps.push_back(st);
    }
    return steps;
  }

  /// Assignment that reproduces earlier steps on the current regions, or empty.
  std::vector<Assignment> seed_from(const std::vector<PlannedStep>& steps) const {
    std::vector<Assignment> seed;
    double prev_theta = theta_ref_;
    for (const PlannedStep& st : steps) {
      int best = -1;
      double best_d = 1e300;
      for (int r = 0; r < static_cast<int>(regions_.size()); ++r) {
        if (std::abs(regions_[r].height(st.p_W.x(), st.p_W.y()) - st.p_W.z()) > 0.05) continue;
        const double d = regions_[r].signed_distance(st.p_W.head<2>());
        if (d < best_d) { best_d = d; best = r; }
      }
      if (best < 0 || best_d > 0) return {};
      const double theta = prev_theta + wrap_pi(st.rpy_rad.z() - prev_theta);
      prev_theta = theta;
      seed.push_back({best, sector_of(theta)});
    }
    return seed;
  }

 private:
  struct Phys {
    LinearForm q[kNv];
  };

  // Narrows the yaw intervals of the node being built (build(), after the forward pass) to
  // the yaws a plan cheaper than `prune_at` can have. Every plan pays the step costs and
  // the goal yaw terms w (θ − θ_goal)² of its last two feet, so with the slack
  // prune_at − step costs those feet lie within sqrt(slack / w) of the goal yaw; the
  // yaw-change limits carry that back to every earlier step. A plan outside the narrowed
  // intervals costs at least prune_at, which no node below needs to beat, so the QP and
  // the children (sectors outside are not enumerated) only lose plans that cannot matter,
  // as the region-sequence bound drops regions past the cutoff. False when no yaw is left.
  bool tighten_yaw_to_goal(const SubProblem& sp, double prune_at) {
    const int n = sp.n;
    const double w = params_.goal_weights[5];
    const double slack = prune_at - params_.step_cost * n - (n == 1 ? fixed_goal_cost(sp) : 0.0);
    if (slack <= 0.0) return false;
    if (w <= 0.0) return true;
    const double tol = std::sqrt(slack / w);
    for (int j = std::max(1, n - 1); j <= n; ++j) {
      intervals_[j].first = std::max(intervals_[j].first, goal_yaw_ - tol);
      intervals_[j].second = std::min(intervals_[j].second, goal_yaw_ + tol);
    }
    // One backward pass makes the chain of intervals consistent (a further forward pass
    // was measured to change no node on the bench).
    for (int j = n - 1; j >= 1; --j) {
      double dmin, dmax;
      yaw_limits(foot_of(sp, j + 1), &dmin, &dmax);
      intervals_[j].first = std::max(intervals_[j].first, intervals_[j + 1].first - dmax);
      intervals_[j].second = std::min(intervals_[j].second, intervals_[j + 1].second - dmin);
    }
    for (int j = 1; j <= n; ++j)
      if (intervals_[j].first > intervals_[j].second) return false;
    return true;
  }

  // A lower bound over every sequence of regions the steps may still use (one step between
  // consecutive regions: region_hops_ <= 1), each region standing for the height range of
  // its foot-centre polygon, by dynamic programming over (step, region):
  //  * sequence_all_: the height-change costs w_z (z_j − z_{j−1})² of every step plus the
  //    least goal terms of the last two steps on their regions (region_goal_least), the
  //    goal bound (goal_bound()). Taken apart, each of the two feet would pay the least
  //    goal cost on any of its candidate regions; in a sequence the regions must also form
  //    a chain from the start, so on stairs the goal stance cannot stand on the landing
  //    without the climb: the root bound of the 9-step climb rises from the step costs
  //    alone (0.900) to 1.0125 against the optimum 1.109. goal_least_ keeps each foot's
  //    least goal cost over the regions a chain reaches.
  //  * height_split_: the height-change costs alone of the steps with an open region on
  //    flat regions (a tread, a stone, a floor), which the QP then leaves out (exact for flat
  //    regions): its hull lets such a step stand at any height on the ramp between treads,
  //    so a staircase's height cost is spread over every step and mostly lost. Pairs on
  //    sloped regions stay in the QP, whose height cuts tie z to x there, and pairs with
  //    both regions chosen are exact in it.
  //    A region whose least goal cost alone takes one of the last two steps to `prune_at`
  //    is left out of this sequence: no plan through it can beat the incumbent, so the
  //    bound holds for every plan that still matters (on stairs the goal stance must then
  //    stand on the landing, so the climb's height cost is bounded from the root on), and
  //    a gap reported from such bounds errs by at most the cutoff's relative_gap.
  // False when no sequence of regions connects the start to the last step (or none but
  // through regions that cannot beat `prune_at`).
  bool region_sequence_bound(const SubProblem& sp, const std::vector<Assignment>& as, double prune_at) {
    const int n = sp.n, nr = static_cast<int>(regions_.size());
    if (centre_z_.empty()) {
      centre_z_.resize(2 * nr);
      for (int r = 0; r < nr; ++r) {
        double lo = kInf, hi = -kInf;
        for (const Eigen::Vector2d& v : centre_polygon(r)) {
          const double z = regions_[r].height(v.x(), v.y());
          lo = std::min(lo, z);
          hi = std::max(hi, z);
        }
        centre_z_[2 * r] = lo;
        centre_z_[2 * r + 1] = hi;
      }
    }
    height_in_bound_.assign(n + 1, 0);
    step_list_.resize(n + 1);
    step_flat_.assign(n + 1, 1);
    for (int j = 1; j <= n; ++j) {
      std::vector<int>& list = step_list_[j];
      list.clear();
      if (as[j - 1].region >= 0) list.push_back(as[j - 1].region);
      else list = candidates(sp, as, from_[j], j - from_[j]).regions;
      if (list.empty()) return false;
      for (int r : list)
        if (centre_z_[2 * r + 1] - centre_z_[2 * r] > kFlatRegionM) step_flat_[j] = 0;
    }
    const double z0 = fixed_pose(sp, 0).v[kZ];
    const double base = params_.step_cost * n + (n == 1 ? fixed_goal_cost(sp) : 0.0);
    // dp_all_[r] / dp_split_[r]: the least cost (sequence_all_'s / height_split_'s terms)
    // of the steps so far with the current one on region r; prev_ holds the previous step's
    // regions that some sequence reaches, packed.
    dp_all_.assign(nr, kInf);
    dp_split_.assign(nr, kInf);
    goal_least_[0] = goal_least_[1] = kInf;
    for (int j = 1; j <= n; ++j) {
      const double w = j == n ? params_.final_relative_weights[2] : params_.relative_weights[2];
      const bool open = as[j - 1].region < 0 || (j > 1 && as[j - 2].region < 0);
      const bool split = open && step_flat_[j] && step_flat_[j - 1];
      const bool goal_step = j >= n - 1;
      height_in_bound_[j] = split;
      prev_.clear();
      if (j > 1)
        for (int q : step_list_[j - 1])
          if (std::isfinite(dp_all_[q])) prev_.push_back({q, dp_all_[q], dp_split_[q], centre_z_[2 * q], centre_z_[2 * q + 1]});
      for (int r : step_list_[j]) {
        const double lo = centre_z_[2 * r], hi = centre_z_[2 * r + 1];
        double all = kInf, part = kInf;
        if (j == 1) {
          const double d = std::max({0.0, lo - z0, z0 - hi});
          all = w * d * d;
          part = split ? all : 0.0;
        } else {
          const int* hops_to_r = &region_hops_[r];
          for (const PrevRegion& q : prev_) {
            const int hops = hops_to_r[q.region * nr];
            if (hops < 0 || hops > 1) continue;
            const double d = std::max({0.0, lo - q.zhi, q.zlo - hi});
            all = std::min(all, q.all + w * d * d);
            part = std::min(part, q.split + (split ? w * d * d : 0.0));
          }
        }
        if (goal_step && std::isfinite(all)) {
          const double g = region_goal_least(sp, j, r);
          goal_least_[n - j] = std::min(goal_least_[n - j], g);
          all += g;
          if (base + g >= prune_at) part = kInf;
        }
        dp_all_[r] = all;
        dp_split_[r] = part;
      }
    }
    sequence_all_ = kInf;
    height_split_ = kInf;
    for (int r : step_list_[n]) {
      sequence_all_ = std::min(sequence_all_, dp_all_[r]);
      height_split_ = std::min(height_split_, dp_split_[r]);
    }
    return std::isfinite(sequence_all_) && std::isfinite(height_split_);
  }

  // The least goal cost (position and yaw) step j, one of the last two, can have on region
  // r at a yaw in its interval. The interval is cut along a fixed grid of kGoalYawPiece: on
  // each piece the yaw misses the goal yaw by at least the piece's distance from it, and
  // the sole's centre stands no nearer the goal foot position than piece_distance2 allows.
  // Turning the sole along an edge to stand nearer the goal costs the yaw term, so the
  // minimum over pieces couples the two. Valid after build() filled intervals_.
  double region_goal_least(const SubProblem& sp, int j, int r) {
    const int foot = foot_of(sp, j) == Foot::kLeft ? 0 : 1;
    const Eigen::Vector2d target = goal_foot(foot == 0 ? Foot::kLeft : Foot::kRight);
    const double w_xy = std::min(params_.goal_weights[0], params_.goal_weights[1]), w_yaw = params_.goal_weights[5];
    const double lo = intervals_[j].first, hi = intervals_[j].second;
    const int k0 = static_cast<int>(std::floor((lo - theta_ref_) / kGoalYawPiece));
    const int k1 = static_cast<int>(std::floor((hi - theta_ref_) / kGoalYawPiece));
    // Outwards from the piece nearest the goal yaw, so the yaw cost only grows on each side
    // and a side ends once that alone is no better than the best found.
    const int kg = std::clamp(static_cast<int>(std::floor((goal_yaw_ - theta_ref_) / kGoalYawPiece)), k0, k1);
    double best = kInf;
    for (int side = 0; side < 2; ++side) {
      for (int k = side == 0 ? kg : kg + 1; k >= k0 && k <= k1; k += side == 0 ? -1 : 1) {
        const double a = std::max(lo, theta_ref_ + k * kGoalYawPiece), b = std::min(hi, theta_ref_ + (k + 1) * kGoalYawPiece);
        const double miss = std::max({0.0, a - goal_yaw_, goal_yaw_ - b});
        const double yaw_cost = w_yaw * miss * miss;
        if (yaw_cost >= best) break;
        best = std::min(best, yaw_cost + w_xy * piece_distance2(r, foot, k, target));
      }
    }
    return best;
  }

  // Goal terms of the start foot that stays (a one-step plan ends beside it).
  double fixed_goal_cost(const SubProblem& sp) const {
    const Fixed& f = fixed_pose(sp, 0);
    const Eigen::Vector2d d = Eigen::Vector2d(f.v[kX], f.v[kY]) - goal_foot(other(sp.lead));
    const double yaw = f.v[kYaw] - goal_yaw_;
    return params_.goal_weights[0] * d.x() * d.x() + params_.goal_weights[1] * d.y() * d.y() +
           params_.goal_weights[5] * yaw * yaw;
  }

  // Squared distance from `target` (foot 0 left, 1 right) to the centres that keep the
  // whole sole on region r at some yaw of grid piece k: every edge moved in by the sole's
  // least support along its normal over the piece (at least half the sole's width; half its
  // length where the piece keeps the sole square to the edge, as at a ramp's end). Cached.
  double piece_distance2(int r, int foot, int k, const Eigen::Vector2d& target) {
    constexpr int kPieces = 256;  // cached grid pieces, centred on theta_ref_
    const int slot_k = k + kPieces / 2;
    const bool cached = slot_k >= 0 && slot_k < kPieces;
    const size_t slot = (static_cast<size_t>(foot) * regions_.size() + r) * kPieces + slot_k;
    if (cached && piece_d2_.empty()) piece_d2_.assign(2 * regions_.size() * kPieces, -1.0);
    if (cached && piece_d2_[slot] >= 0.0) return piece_d2_[slot];
    const Region& reg = regions_[r];
    const double a = theta_ref_ + k * kGoalYawPiece;
    goal_poly_ = reg.polygon_xy;
    for (size_t e = 0; e < reg.normals_xy.size() && !goal_poly_.empty(); ++e) {
      clip_halfplane(goal_poly_, reg.normals_xy[e], reg.offsets[e] - least_support(reg.normals_xy[e], a, a + kGoalYawPiece),
                     &goal_clip_);
      goal_poly_.swap(goal_clip_);
    }
    const double d2 = goal_poly_.empty() ? kInf : distance2_to(goal_poly_, target);
    if (cached) piece_d2_[slot] = d2;
    return d2;
  }

  // min over yaw θ in [lo, hi] of the sole's support along the unit normal n:
  // ½L|n·(cos θ, sin θ)| + ½W|n·(−sin θ, cos θ)|. Between the yaws where either term is
  // zero the function is concave, so its minimum is at an end or at one of those yaws.
  double least_support(const Eigen::Vector2d& n, double lo, double hi) const {
    const double a = 0.5 * params_.foot_length_m, b = 0.5 * params_.foot_width_m;
    const double phi = std::atan2(n.y(), n.x());
    auto support = [&](double t) { return a * std::abs(std::cos(t - phi)) + b * std::abs(std::sin(t - phi)); };
    if (hi - lo >= M_PI) return std::min(a, b);
    double best = std::min(support(lo), support(hi));
    const double step = 0.5 * M_PI;
    for (double t = phi + step * std::ceil((lo - phi) / step); t <= hi; t += step) best = std::min(best, support(t));
    return best;
  }

  // Squared distance from p to a convex polygon (either orientation; 0 inside).
  static double distance2_to(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
    const size_t m = poly.size();
    if (m == 0) return kInf;
    if (m == 1) return (p - poly[0]).squaredNorm();
    double best = kInf;
    int sign = 0;
    bool inside = m >= 3;
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d ab = poly[(i + 1) % m] - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * ab - p).squaredNorm());
      const double cross = ab.x() * (p.y() - a.y()) - ab.y() * (p.x() - a.x());
      const int side = cross > 0 ? 1 : (cross < 0 ? -1 : 0);
      if (side != 0) {
        if (sign == 0) sign = side;
        else if (side != sign) inside = false;
      }
    }
    return inside ? 0.0 : best;
  }

  Fixed fixed_of(const FootPose& f) const {
    const double th = theta_ref_ + wrap_pi(f.yaw_rad - theta_ref_);
    return {{f.p_W.x(), f.p_W.y(), f.p_W.z(), th, std::cos(th), std::sin(th)}};
  }

  // Max of the reach set's support over bearings [a, b] (radians, any range), padded to be an
  // upper bound.
  double support_max(double a, double b) const {
    if (b - a >= 2 * M_PI) return *std::max_element(support_.begin(), support_.begin() + kSupportBins) + support_pad_;
    const double bin = 2 * M_PI / kSupportBins;
    const long k0 = static_cast<long>(std::floor(a / bin)), k1 = static_cast<long>(std::ceil(b / bin));
    // support_ holds the table twice over, so the bins from k0 on are contiguous; whole
    // blocks of kSupportBlock bins are read from their maxima (support_block_).
    long i = ((k0 % kSupportBins) + kSupportBins) % kSupportBins;
    const long end = i + std::min<long>(k1 - k0 + 1, kSupportBins);
    double best = -1e300;
    for (; i < end && i % kSupportBlock != 0; ++i) best = std::max(best, support_[i]);
    for (; i + kSupportBlock <= end; i += kSupportBlock) best = std::max(best, support_block_[i / kSupportBlock]);
    for (; i < end; ++i) best = std::max(best, support_[i]);
    return best + support_pad_;
  }

  void yaw_limits(Foot moving, double* dmin, double* dmax) const {
    if (moving == Foot::kLeft) {
      *dmin = -params_.yaw_inward_rad;
      *dmax = params_.yaw_outward_rad;
    } else {
      *dmin = -params_.yaw_outward_rad;
      *dmax = params_.yaw_inward_rad;
    }
  }

  Eigen::Vector2d goal_foot(Foot foot) const {
    const double g = problem_.goal.yaw_rad;
    const double half = 0.5 * side_sign(foot) * params_.nominal_width_m;
    return problem_.goal.p_W.head<2>() + Eigen::Vector2d(-std::sin(g) * half, std::cos(g) * half);
  }

  void axpy(LinearForm& f, double a, const SubProblem& sp, int j, int quantity) const {
    if (j <= 0) {
      f.constant += a * fixed_pose(sp, j).v[quantity];
      return;
    }
    const LinearForm& g = phys_[j].q[quantity];
    for (int k = 0; k < g.size; ++k) f.add(g.idx[k], a * g.coef[k]);
    f.constant += a * g.constant;
  }

  // A row's identity across nodes (step, kind of row, index within the kind), increasing in
  // the order build() adds rows, so a child's QP can take its parent's multipliers.
  static int row_tag(int j, int kind, int index) { return (j * 16 + kind) * 1024 + std::min(index, 1023); }

  static LinearForm negated(const LinearForm& f) {
    LinearForm g = f;
    for (int k = 0; k < g.size; ++k) g.coef[k] = -g.coef[k];
    g.constant = -g.constant;
    return g;
  }

  void bound(BandedQp& qp, const SubProblem& sp, int j, int quantity, double lo, double hi, int tag) const {
    LinearForm up, down;
    axpy(up, 1, sp, j, quantity);
    up.constant -= hi;
    axpy(down, -1, sp, j, quantity);
    down.constant += lo;
    qp.add_constraint(up, tag);
    qp.add_constraint(down, tag + 1);
  }

  static double box_distance(const Region& a, const Region& b) {
    const double dx = std::max({0.0, b.lo_xy.x() - a.hi_xy.x(), a.lo_xy.x() - b.hi_xy.x()});
    const double dy = std::max({0.0, b.lo_xy.y() - a.hi_xy.y(), a.lo_xy.y() - b.hi_xy.y()});
    return std::hypot(dx, dy);
  }

  /// The regions an unassigned step `steps` after step `from` may still use, summarised as
  /// the relaxation's constraints on that step; cached, since they depend on `from`'s region
  /// (or start foot) and `steps` only.
  const Candidates& candidates(const SubProblem& sp, const std::vector<Assignment>& as, int from, int steps) {
    const int nr = static_cast<int>(regions_.size());
    const int key = from == 0 ? nr + (sp.lead == Foot::kLeft ? 0 : 1) : as[from - 1].region;
    const size_t slot = static_cast<size_t>(key) * (params_.max_steps + 1) + steps;
    if (candidates_.size() < static_cast<size_t>(nr + 2) * (params_.max_steps + 1))
      candidates_.resize(static_cast<size_t>(nr + 2) * (params_.max_steps + 1));
    Candidates& c = candidates_[slot];
    if (c.ready) return c;
    c.ready = true;
    c.lo = Eigen::Vector2d(kInf, kInf);
    c.hi = -c.lo;
    c.zlo = kInf;
    c.zhi = -kInf;
    std::vector<Eigen::Vector2d> along, across;  // (u·p, z) and (u⊥·p, z) of the regions' vertices
    for (int r = 0; r < nr; ++r) {
      if (!reachable(sp, as, from, r, steps)) continue;
      const Region& reg = regions_[r];
      ++c.count;
      c.regions.push_back(r);
      c.lo = c.lo.cwiseMin(reg.lo_xy);
      c.hi = c.hi.cwiseMax(reg.hi_xy);
      c.zlo = std::min(c.zlo, reg.z_min);
      c.zhi = std::max(c.zhi, reg.z_max);
      for (const Eigen::Vector2d& v : centre_polygon(r)) {
        const double z = reg.height(v.x(), v.y());
        along.emplace_back(walk_dir_.dot(v), z);
        across.emplace_back(-walk_dir_.y() * v.x() + walk_dir_.x() * v.y(), z);
      }
    }
    if (c.count == 0 || c.zhi - c.zlo < 1e-6) return c;
    // The step's (u·p, z) lies on one of these regions, so inside the hull of their
    // vertices' projections: its sloped edges tie the step's height to where it stands
    // (without them the relaxation leaves every unassigned step at whatever height is
    // cheapest, and the height-change cost of stairs and blocks is missing from the bound).
    const Eigen::Vector2d u = walk_dir_, uperp(-walk_dir_.y(), walk_dir_.x());
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<Eigen::Vector2d>& pts = pass == 0 ? along : across;
      const Eigen::Vector2d& dir = pass == 0 ? u : uperp;
      for (const auto& e : hull_edges(pts)) {
        // e = outward normal (n_s, n_z) and offset of an edge: n_s (dir·p) + n_z z <= h.
        if (std::abs(e.first.y()) < 0.05 || std::abs(e.first.x()) < 1e-3) continue;  // near-vertical or flat
        c.cuts.push_back({e.first.x() * dir, e.first.y(), e.second});
      }
    }
    return c;
  }

  // Where region r can hold a foot's centre at any yaw: its polygon with every edge moved
  // in by half the foot width (the raw polygon when that leaves nothing).
  const std::vector<Eigen::Vector2d>& centre_polygon(int r) {
    if (centre_polygons_.empty()) centre_polygons_.resize(regions_.size());
    std::vector<Eigen::Vector2d>& poly = centre_polygons_[r];
    if (!poly.empty()) return poly;
    const Region& reg = regions_[r];
    poly = reg.polygon_xy;
    std::vector<Eigen::Vector2d> clipped;
    for (size_t e = 0; e < reg.normals_xy.size() && !poly.empty(); ++e) {
      clip_halfplane(poly, reg.normals_xy[e], reg.offsets[e] - 0.5 * params_.foot_width_m, &clipped);
      poly.swap(clipped);
    }
    if (poly.empty()) poly = reg.polygon_xy;
    return poly;
  }

  // Edges of the convex hull of `pts` (monotone chain) as outward unit normals and offsets;
  // `pts` is reordered.
  static std::vector<std::pair<Eigen::Vector2d, double>> hull_edges(std::vector<Eigen::Vector2d>& pts) {
    std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    });
    std::vector<Eigen::Vector2d> h(2 * pts.size());
    size_t k = 0;
    auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
    };
    for (size_t i = 0; i < pts.size(); ++i) {
      while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 1e-12) --k;
      h[k++] = pts[i];
    }
    for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
      while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 1e-12) --k;
      h[k++] = pts[i];
    }
    std::vector<std::pair<Eigen::Vector2d, double>> edges;
    if (k < 3) return edges;
    for (size_t i = 0; i + 1 < k; ++i) {
      const Eigen::Vector2d d = h[i + 1] - h[i];
      if (d.norm() < 1e-9) continue;
      const Eigen::Vector2d n = Eigen::Vector2d(d.y(), -d.x()).normalized();  // counter-clockwise hull: outward
      // Rounding must never cut off a vertex: the offset is the largest over all points.
      double off = -kInf;
      for (const Eigen::Vector2d& p : pts) off = std::max(off, n.dot(p));
      edges.push_back({n, off + 1e-9});
    }
    return edges;
  }

  // Can region r hold a step `steps` steps after step `from` (0 = the start stance)?
  // Distances are between the regions' foot-centre boxes and hops are over the graph they
  // make, so this never rejects a region that a plan could use.
  bool reachable(const SubProblem& sp, const std::vector<Assignment>& as, int from, int r, int steps) const {
    const Region& cand = regions_[r];
    double dist, z_lo, z_hi;
    if (from == 0) {
      const Fixed& f = fixed_pose(sp, 0);
      const double dx = std::max({0.0, cand.lo_xy.x() - f.v[kX], f.v[kX] - cand.hi_xy.x()});
      const double dy = std::max({0.0, cand.lo_xy.y() - f.v[kY], f.v[kY] - cand.hi_xy.y()});
      dist = std::hypot(dx, dy);
      z_lo = z_hi = f.v[kZ];
    } else {
      const int prev = as[from - 1].region;
      const int hops = region_hops_[prev * regions_.size() + r];
      if (hops < 0 || hops > steps) return false;
      dist = region_dist_[prev * regions_.size() + r];
      z_lo = regions_[prev].z_min;
      z_hi = regions_[prev].z_max;
    }
    return dist <= steps * reach_max_ + 1e-9 && cand.z_min - z_hi <= steps * params_.max_step_up_m + 1e-9 &&
           z_lo - cand.z_max <= steps * params_.max_step_down_m + 1e-9;
  }

  const Problem& problem_;
  const PlannerParams& params_;
  const std::vector<Region>& regions_;
  struct Disc {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();  // centre, left foot moving, previous foot's frame
    double r = 0.0;
    int sides = 16;                               // of the inscribed polygon
    double bearing_lo = 0.0, bearing_hi = 0.0;    // bearings from c that can bind
    double apothem = 1.0;                         // cos(π / sides), set with the trig tables
  };
  static constexpr int kMaxDiscs = 4;
  int num_discs_ = 0;
  double theta_ref_ = 0, w_ = 0, e_ = 0, reach_max_ = 0, goal_yaw_ = 0, cos_half_w_ = 1;
  Disc discs_[kMaxDiscs];
  Eigen::Vector2d corner_[4];
  Fixed start_[2];
  std::vector<double> region_dist_;
  std::vector<int> region_hops_;  // steps at least between regions (-1: none), see the constructor
  static constexpr int kSupportBins = 720;
  std::vector<double> support_;
  static constexpr int kSectorTable = 64;  // sectors -64..64 about theta_ref_ tabulated
  std::vector<Eigen::Vector2d> side_cs_[kMaxDiscs];
  Eigen::Vector2d polygon_cs_[kPolygonSides];
  Eigen::Vector2d end_cs_[2 * kSectorTable + 1], mid_cs_[2 * kSectorTable + 1];
  static constexpr int kSupportBlock = 16;  // divides kSupportBins
  std::vector<double> support_block_;        // max of each kSupportBlock bins of support_
  double support_pad_ = 0.0;
  std::vector<int> hops_to_goal_;
  std::vector<int> depth_from_start_;
  bool any_hops_ = false;  // the goal lies on some region
  Eigen::Vector2d walk_dir_ = Eigen::Vector2d::UnitX();  // start stance towards the goal
  std::vector<Candidates> candidates_;
  bool final_first_ = false;
  std::vector<std::vector<Eigen::Vector2d>> centre_polygons_;
  std::vector<Phys> phys_;
  std::vector<std::pair<double, double>> intervals_;
  std::vector<int> from_;  // per step: the last step before it with region and sector (0 = start)
  std::vector<std::pair<double, Assignment>> scored_;
  double constant_ = 0.0;
  bool leaf_ = false;
  double goal_bound_ = 0.0;
  double goal_least_[2] = {0, 0};  // least goal cost of the last step and the one before (region_sequence_bound)
  std::vector<double> piece_d2_;  // piece_distance2 per (foot, region, yaw piece); -1 until computed
  std::vector<Eigen::Vector2d> goal_poly_, goal_clip_;
  // region_sequence_bound: per region the foot centre's height range, per step the regions
  // it may use and whether its height change is bounded there rather than in the QP.
  std::vector<double> centre_z_;
  std::vector<std::vector<int>> step_list_;
  std::vector<char> height_in_bound_;
  std::vector<char> step_flat_;
  std::vector<double> dp_all_, dp_split_;
  struct PrevRegion {
    int region;
    double all, split, zlo, zhi;
  };
  std::vector<PrevRegion> prev_;
  double sequence_all_ = 0.0, height_split_ = 0.0;
};

// Why no plan within max_steps can reach the goal's region, by the region graph's lower
// bound on the steps to it (-1: no chain of regions leads there); "" when one may.
std::string unreachable_goal(int hops, int max_steps) {
  if (hops < 0) return "goal not reachable: no chain of regions within step reach leads from the start to the goal's region";
  if (hops > max_steps) {
    return "goal not reachable within max_steps: it needs at least " + std::to_string(hops) + " steps";
  }
  return "";
}

// Is the start foot standing on a walkable region? Where the robot stands is known to hold
// it, while segmented polygons and the obstacle margin lie some centimetres inside the true
// edges, so the foot's centre may sit up to 12 cm outside a region at its height.
bool on_some_region(const std::vector<Region>& regions, const Eigen::Vector3d& p) {
  for (const Region& r : regions)
    if (r.signed_distance(p.head<2>()) <= 0.12 && std::abs(r.height(p.x(), p.y()) - p.z()) <= 0.1) return true;
  return false;
}

bool finite_problem(const Problem& p) {
  return p.start_left.p_W.allFinite() && p.start_right.p_W.allFinite() && std::isfinite(p.start_left.yaw_rad) &&
         std::isfinite(p.start_right.yaw_rad) && p.goal.p_W.allFinite() && std::isfinite(p.goal.yaw_rad);
}

// Where the final stance (the last step and the foot beside it) is centred.
Eigen::Vector2d final_stance_xy(const Problem& problem, const std::vector<PlannedStep>& steps) {
  if (steps.empty()) return 0.5 * (problem.start_left.p_W + problem.start_right.p_W).head<2>();
  const PlannedStep& last = steps.back();
  const Eigen::Vector3d& other_foot = steps.size() >= 2 ? steps[steps.size() - 2].p_W
                                      : (last.foot == Foot::kLeft ? problem.start_right.p_W : problem.start_left.p_W);
  return 0.5 * (last.p_W + other_foot).head<2>();
}

double goal_miss_m(const Problem& problem, const std::vector<PlannedStep>& steps) {
  return (final_stance_xy(problem, steps) - problem.goal.p_W.head<2>()).norm();
}

/// What one branch-and-bound over a window of at most params.max_steps steps found.
struct WindowResult {
  Plan plan;               // steps, cost, gap, nodes; status left to the caller
  bool timed_out = false;
  bool proven = false;     // optimal within params.relative_gap over the window's steps
};

// What one dive of a parallel round did (DiverPool): its plan, if it found one cheaper than
// the round's incumbent, the siblings it left open and its counts.
struct DiveOutcome {
  std::vector<Node> siblings;
  bool found = false;
  double cost = kInf;
  bool reaches = false;
  std::vector<PlannedStep> steps;
  long nodes = 0, iterations = 0, failures = 0;
  double open_bound = kInf;
  bool timed_out = false;
  bool by_helper = false;  // delivered by a helper thread
  double root = kInf;      // a root round's bound (search_window)
};

// One searcher of a window: a Search (the window's own, or a copy for a helper thread), its
// QP and scratch, the incumbent its dives prune against, and what it solved and left open.
struct Diver {
  explicit Diver(Search& s) : search(s) {}
  Search& search;
  BandedQp qp;
  std::vector<Assignment> kids;
  std::vector<double> start;
  double incumbent = kInf;
  bool reaches = false;  // the incumbent's final stance is at the goal (or the goal is on no region)
  std::vector<PlannedStep> best;
  double open_bound = kInf;  // smallest lower bound of a node left unresolved
  bool timed_out = false;
  long nodes = 0, iterations = 0, failures = 0;
  double root = kInf;  // the bound of the root solved last in a root round
  // In a parallel round: the dive's task state (2 once another diver delivered the same
  // dive: this one may stop) and where the dive's outcome goes.
  const std::atomic<int>* cancel = nullptr;
  DiveOutcome out;
};

// Open nodes taken per round of the parallel best-first phase (search_window). Each round's
// dives prune against the incumbent as the round began, so a larger round may solve nodes
// that a plan found during it would have pruned; a smaller one synchronises the threads
// more often (most dives end at their first node: on the stairs 8 dives solved 6.2 QPs).
// Measured on the bench's stairs, blocks and 7 x 4 stones with 1, 4, 8, 16, 32 and 64: the
// same node counts within 0.4 % (blocks 1 439-1 445).
constexpr size_t kRoundNodes = 16;
// Roots per round of phase 1 when there are helper threads (search_window).
constexpr size_t kFirstRound = 2;
// Root bounds are solved in one parallel round when there are at least this many.
constexpr size_t kRootRound = 4;

// Dives of the parallel rounds of search_window: on the calling thread (with the window's
// Search) and on threads − 1 helper threads, each with its own copy of the Search (whose
// caches hold only functions of their keys). run() dives from every node of a round, each
// on whichever diver takes it first, and returns once every dive is delivered. A dive's
// outcome is a function of its node and the round alone, so when a helper is slow (on a
// loaded machine it may wait a scheduler slice mid-dive) the calling thread dives from the
// same node itself and whichever finishes first delivers; the other stops at its next node
// and its work is not counted. Helpers start with the first round that holds at least its
// `start_at` nodes: a small search ends before a thread would have paid for its start.
class DiverPool {
 public:
  using DiveFn = std::function<void(Diver&, Node)>;  // dives, siblings into d.out.siblings
  DiverPool(Search& search, int threads, DiveFn dive) : search_(search), threads_(std::max(1, threads)), dive_(std::move(dive)) {
    divers_.push_back(std::make_unique<Diver>(search));
  }
  DiverPool(const DiverPool&) = delete;
  DiverPool& operator=(const DiverPool&) = delete;
  ~DiverPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    started_.notify_all();
    for (std::thread& t : threads_running_) t.join();
  }

  /// Dives from every node, pruning against `incumbent` (and what each dive finds), with
  /// the last two regions chosen first when `final_first`; outcome i is node i's.
  void run(std::vector<Node> nodes, size_t start_at, double incumbent, bool reaches, bool final_first,
           std::vector<DiveOutcome>* outcomes) {
    auto round = std::make_shared<Round>();
    const size_t count = nodes.size();
    round->nodes = std::move(nodes);
    round->incumbent = incumbent;
    round->reaches = reaches;
    round->final_first = final_first;
    round->outcomes = outcomes;
    round->state.reset(new std::atomic<int>[count]);
    for (size_t i = 0; i < count; ++i) round->state[i] = 0;
    if (count >= std::max<size_t>(2, start_at) && threads_running_.empty())
      for (int t = 1; t < threads_; ++t) launch();
    if (!threads_running_.empty()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        current_ = round;
        ++generation_;
      }
      started_.notify_all();
    }
    Diver& own = *divers_[0];
    take(own, *round);
    // Dives still running elsewhere: wait a little (a running helper ends a typical dive in
    // well under a millisecond), then dive from the node here too.
    for (size_t i = 0; i < count; ++i) {
      const auto waited = Clock::now();
      while (round->state[i].load() != 2 && Clock::now() - waited < std::chrono::microseconds(200))
        std::this_thread::yield();
      if (round->state[i].load() != 2) execute(own, *round, i);
    }
    while (round->delivered.load() != count) std::this_thread::yield();
    std::lock_guard<std::mutex> lock(mutex_);
    current_.reset();
  }

  const std::vector<std::unique_ptr<Diver>>& divers() const { return divers_; }

 private:
  struct Round {
    std::vector<Node> nodes;
    double incumbent = kInf;
    bool reaches = false, final_first = false;
    std::vector<DiveOutcome>* outcomes = nullptr;
    std::unique_ptr<std::atomic<int>[]> state;  // per node: 0 free, 1 taken, 2 delivered
    std::atomic<size_t> next{0}, delivered{0};
  };

  // Dives from the round's nodes nobody has taken yet.
  void take(Diver& d, Round& round) {
    for (size_t i; (i = round.next.fetch_add(1)) < round.nodes.size();) {
      int free = 0;
      if (round.state[i].compare_exchange_strong(free, 1)) execute(d, round, i);
    }
  }
  // Dives from node i and delivers the outcome unless another diver did first.
  void execute(Diver& d, Round& round, size_t i) {
    d.out.siblings.clear();
    d.nodes = d.iterations = d.failures = 0;
    d.open_bound = kInf;
    d.timed_out = false;
    d.incumbent = round.incumbent;
    d.reaches = round.reaches;
    d.search.set_final_first(round.final_first);
    d.cancel = &round.state[i];
    dive_(d, round.nodes[i]);
    d.cancel = nullptr;
    DiveOutcome& o = d.out;
    o.found = d.incumbent < round.incumbent;
    if (o.found) {
      o.cost = d.incumbent;
      o.reaches = d.reaches;
      o.steps = std::move(d.best);
    }
    o.nodes = d.nodes;
    o.iterations = d.iterations;
    o.failures = d.failures;
    o.open_bound = d.open_bound;
    o.timed_out = d.timed_out;
    o.root = d.root;
    o.by_helper = &d != divers_[0].get();
    if (round.state[i].exchange(2) == 2) return;  // delivered by another diver
    std::swap((*round.outcomes)[i], o);
    round.delivered.fetch_add(1);
  }
  void launch() {
    searches_.push_back(std::make_unique<Search>(search_));
    divers_.push_back(std::make_unique<Diver>(*searches_.back()));
    Diver& d = *divers_.back();
    threads_running_.emplace_back([this, &d] {
      long seen = 0;
      while (true) {
        std::shared_ptr<Round> round;
        {
          std::unique_lock<std::mutex> lock(mutex_);
          started_.wait(lock, [&] { return stop_ || generation_ != seen; });
          if (stop_) return;
          seen = generation_;
          round = current_;
        }
        if (round) take(d, *round);
      }
    });
  }

  Search& search_;
  const int threads_;
  DiveFn dive_;
  std::vector<std::unique_ptr<Search>> searches_;
  std::vector<std::unique_ptr<Diver>> divers_;
  std::vector<std::thread> threads_running_;
  std::mutex mutex_;
  std::condition_variable started_;
  std::shared_ptr<Round> current_;
  long generation_ = 0;
  bool stop_ = false;
};

// The branch-and-bound proper. Phase 1 gives each sub-problem (lead foot, number of
// steps), most promising root bound first, a depth-first search with a node budget, so that a plan reaching the goal is found before
// the weak bounds of the short sub-problems are explored; phase 2 is best-first with dives
// over every node phase 1 left open, so the search stays complete. With params.threads > 1
// phase 2 runs in rounds on that many threads (see the round loop below).
WindowResult search_window(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                           Search& search, int min_steps, bool goal_on_region, const std::vector<PlannedStep>* previous,
                           Clock::time_point deadline, bool prove) {
  WindowResult out;
  Plan& plan = out.plan;
  search.set_final_first(false);
  std::vector<SubProblem> subs;
  for (Foot lead : {Foot::kLeft, Foot::kRight}) {
    if (problem.first_foot && lead != *problem.first_foot) continue;
    for (int n = min_steps; n <= params.max_steps; ++n) subs.push_back({lead, n, -kInf, {}});
  }

  Diver main(search);
  BandedQp& qp = main.qp;
  auto cutoff_of = [&](double incumbent) {
    return std::isfinite(incumbent) ? incumbent - std::max(1e-6, params.relative_gap * std::abs(incumbent)) : kInf;
  };
  auto cutoff = [&] { return cutoff_of(main.incumbent); };
  auto out_of_time = [&] { return Clock::now() >= deadline; };
  // No plan of this window can cost more than this: every step moves at most reach_max,
  // so each displacement, the goal miss and the yaw errors are bounded. A node whose dual
  // bound passes it is infeasible. Without a finite cutoff an infeasible node's multipliers
  // grow until the Newton matrix cannot be factored, which used to end the node as
  // "numerical trouble" rather than as pruned.
  const double n_max = params.max_steps, reach = search.reach_max();
  const double d0 = (final_stance_xy(problem, {}) - problem.goal.p_W.head<2>()).norm() + n_max * reach + 1.0;
  const double w_rel = std::max({params.relative_weights[0], params.relative_weights[1], params.relative_weights[2],
                                 params.final_relative_weights[0], params.final_relative_weights[1], params.final_relative_weights[2]});
  const double w_yaw = std::max(params.relative_weights[5], params.final_relative_weights[5]);
  const double yaw_span = M_PI + n_max * (params.yaw_outward_rad + params.yaw_inward_rad);
  const double cost_cap =
      10.0 * (params.step_cost * n_max + n_max * (3.0 * w_rel * 4.0 * (reach + 1.0) * (reach + 1.0) + w_yaw * yaw_span * yaw_span) +
              2.0 * (2.0 * std::max(params.goal_weights[0], params.goal_weights[1]) * d0 * d0 + params.goal_weights[5] * yaw_span * yaw_span)) +
      1.0;

  auto try_leaf = [&](Diver& d, const SubProblem& sp, const std::vector<Assignment>& as, const std::vector<double>& v,
                      double cost) {
    std::vector<PlannedStep> steps = d.search.extract(sp, as, v);
    const std::string why = validate_plan_on(regions, problem, params, steps, 1e-6);
    if (!why.empty()) {
      d.open_bound = std::min(d.open_bound, cost);
      return;
    }
    if (cost < d.incumbent) {
      d.incumbent = cost;
      d.reaches = !goal_on_region || goal_miss_m(problem, steps) <= params.goal_tolerance_m;
      d.best = std::move(steps);
      // Choosing the goal stance's regions first only pays once the goal is known to be
      // reachable: when it is not, the search must close every node, and the final steps'
      // many candidate regions multiply them (a stairs stance with no way on: proven in
      // 29 ms in step order, 1.36 s final-first).
      if (prove && goal_on_region && d.reaches) d.search.set_final_first(true);
    }
  };

  // Warm start: the earlier plan's steps that are still ahead, as one leaf.
  if (previous && !previous->empty()) {
    size_t first = 0;
    for (; first < previous->size(); ++first) {
      const PlannedStep& st = (*previous)[first];
      const FootPose& now = st.foot == Foot::kLeft ? problem.start_left : problem.start_right;
      if ((st.p_W - now.p_W).norm() > 0.02 || std::abs(wrap_pi(st.rpy_rad.z() - now.yaw_rad)) > 0.05) break;
    }
    std::vector<PlannedStep> rest(previous->begin() + first, previous->end());
    std::vector<Assignment> seed = rest.empty() ? std::vector<Assignment>() : search.seed_from(rest);
    const int n = static_cast<int>(seed.size());
    if (n >= 1 && n >= min_steps && n <= params.max_steps) {
      for (SubProblem& sp : subs) {
        if (sp.lead != rest.front().foot || sp.n != n) continue;
        sp.seed = seed;
        if (search.build(sp, seed, qp) && qp.solve(cost_cap - search.constant()) == QpResult::kOptimal) {
          ++main.nodes;
          main.iterations += qp.iterations();
          try_leaf(main, sp, seed, qp.solution(), qp.objective() + search.constant());
        }
      }
    }
  }

  // Ties in the bound go to the node opened first, so the order is a function of the nodes.
  auto worse = [](const Node& a, const Node& b) {
    return a.lower_bound > b.lower_bound || (a.lower_bound == b.lower_bound && a.order > b.order);
  };
  // Follows a node's best child down to a leaf, pruning against d's incumbent; the siblings
  // go to `pending` (a heap when `heap`). Returns the nodes solved.
  auto dive = [&](Diver& d, Node node, std::vector<Node>& pending, bool heap) {
    Search& s = d.search;
    long solved = 0;
    while (true) {
      if (out_of_time()) {
        d.timed_out = true;
        d.open_bound = std::min(d.open_bound, node.lower_bound);
        return solved;
      }
      // Another diver delivered this dive of a parallel round first (DiverPool).
      if (d.cancel && d.cancel->load(std::memory_order_relaxed) == 2) return solved;
      const SubProblem& sp = subs[node.problem];
      const double node_cutoff = std::min(cutoff_of(d.incumbent), cost_cap);
      if (!s.build(sp, node.assigned, d.qp, node_cutoff)) return solved;
      // A child's QP differs from its parent's in one step's rows: it starts from the
      // parent's steps and final multipliers (BandedQp::warm_start).
      if (node.parent) {
        s.start_from(node.parent->pose, sp.n, &d.start);
        d.qp.warm_start(d.start, &node.parent->iterate);
      }
      const double c = s.constant();
      // Only a leaf's solution becomes a plan; an inner node needs only its bound, which its
      // QP proves within kNodeStopGap of the optimum sooner than it converges.
      const bool leaf = s.leaf();
      const QpResult res = d.qp.solve(node_cutoff - c, leaf ? 0.0 : kNodeStopGap);
      ++d.nodes;
      ++solved;
      d.iterations += d.qp.iterations();
      if (res == QpResult::kInfeasible || res == QpResult::kCutoff) return solved;
      if (res == QpResult::kNotConverged) {
        // The QP's own fallbacks failed: keep its dual bound so the gap stays honest.
        ++d.failures;
        const double lb = std::max(d.qp.lower_bound() + c, s.goal_bound());
        if (lb < cutoff_of(d.incumbent)) d.open_bound = std::min(d.open_bound, lb);
        return solved;
      }
      // A child's plans are among its parent's: the parent's bound holds too.
      const double proven = leaf ? d.qp.objective() : d.qp.lower_bound();
      const double value = std::max({proven + c, s.goal_bound(), node.lower_bound});
      if (value >= cutoff_of(d.incumbent)) return solved;
      const int k = s.branch_index(sp, node.assigned);
      if (k < 0) {
        try_leaf(d, sp, node.assigned, d.qp.solution(), d.qp.objective() + c);
        return solved;
      }
      s.children(sp, node.assigned, k, d.qp.solution(), &d.kids);
      if (d.kids.empty()) return solved;
      {
        auto parent = std::make_shared<ParentStart>();
        s.poses(d.qp.solution(), sp.n, &parent->pose);
        d.qp.save_iterate(&parent->iterate);
        node.parent = std::move(parent);
      }
      for (size_t i = d.kids.size() - 1; i >= 1; --i) {
        Node sibling{node.problem, node.assigned, value, node.parent};
        sibling.assigned[k] = d.kids[i];
        pending.push_back(std::move(sibling));
        if (heap) std::push_heap(pending.begin(), pending.end(), worse);
      }
      node.assigned[k] = d.kids[0];
      node.lower_bound = value;
    }
  };

  // A sub-problem's root bound (no step assigned), on diver d: +inf when the root cannot
  // beat d's incumbent; -inf, with d timed out, when the deadline came first. Roots do not
  // change the incumbent, so they may be solved in any order and on any thread.
  auto root_bound = [&](Diver& d, const SubProblem& sp) {
    if (out_of_time()) {
      d.timed_out = true;
      return -kInf;
    }
    std::vector<Assignment> none(sp.n);
    if (!d.search.build(sp, none, d.qp, cutoff_of(d.incumbent))) return kInf;
    const QpResult res = d.qp.solve(cost_cap - d.search.constant());
    ++d.nodes;
    d.iterations += d.qp.iterations();
    if (res == QpResult::kNotConverged) ++d.failures;
    if (res == QpResult::kInfeasible || res == QpResult::kCutoff) return kInf;
    const double bound = res == QpResult::kOptimal ? d.qp.objective() : d.qp.lower_bound();
    return std::max(bound + d.search.constant(), d.search.goal_bound());
  };

  // Phase 1 from one root: depth-first with a node budget, ending early once a plan that
  // reaches the goal is found; what it leaves open goes to `left_open`. Budget 10 + 3n
  // instead of 30 + 6n (ninth pass): bench nodes 14.3 k -> 13.2 k in all (stairs up
  // 2 654 -> 2 511, 7 x 4 stones 393 -> 346, tilted blocks 1 757 -> 1 526), the seven walk
  // requests the same within 2.5 %, step_ups_and_downs 356 -> 651, simple_gaps 930 -> 442.
  // Scanned again after the tighter yaw and sole rows and region-first on every choice:
  // 5 + 2n, bench nodes 10.49 k -> 10.29 k (lens) and 4.84 k -> 4.59 k (rounded), walk
  // requests the same (0, 2 + 2n, 5 + 1n within 0.5 % of it or worse on request_07;
  // 20 + 3n, 10 + 6n worse).
  auto first_dives = [&](Diver& d, Node root, std::vector<Node>& left_open) {
    std::vector<Node> stack{std::move(root)};
    long budget = 5 + 2L * subs[stack.front().problem].n;
    while (!stack.empty() && budget > 0 && !d.timed_out) {
      Node node = std::move(stack.back());
      stack.pop_back();
      if (node.lower_bound >= cutoff_of(d.incumbent)) continue;
      const bool reached_before = d.reaches;
      budget -= dive(d, std::move(node), stack, false);
      if (d.reaches && !reached_before) break;
    }
    for (Node& rest : stack) left_open.push_back(std::move(rest));
  };

  std::vector<Node> open;
  // With helper threads both phases dive in rounds (see the round loop below): phase 1 from
  // kFirstRound roots at a time, phase 2 from the kRoundNodes best open nodes.
  // Before them, the root bounds: in one round when there are at least kRootRound roots.
  enum class Stage { kRoots, kFirst, kBest } stage = Stage::kRoots;
  std::unique_ptr<DiverPool> pool;
  std::vector<DiveOutcome> outcomes(std::max(kRoundNodes, subs.size()));
  long order_next = 0;
  if (params.threads > 1)
    pool = std::make_unique<DiverPool>(search, params.threads, [&](Diver& d, Node node) {
      switch (stage) {
        case Stage::kRoots: d.root = root_bound(d, subs[node.problem]); break;
        case Stage::kFirst: first_dives(d, std::move(node), d.out.siblings); break;
        case Stage::kBest: dive(d, std::move(node), d.out.siblings, false); break;
      }
    });

  // A round's outcomes in the nodes' order: a plan replaces the incumbent only if strictly
  // cheaper; open nodes join `open` (in phase 2 its heap, numbered in the order they came).
  // A root round finds no plan and leaves nothing open: only its counts are merged.
  auto merge = [&](size_t count) {
    for (size_t i = 0; i < count; ++i) {
      DiveOutcome& o = outcomes[i];
      if (o.found && o.cost < main.incumbent) {
        main.incumbent = o.cost;
        main.reaches = o.reaches;
        main.best = std::move(o.steps);
      }
      main.nodes += o.nodes;
      main.iterations += o.iterations;
      main.failures += o.failures;
      main.open_bound = std::min(main.open_bound, o.open_bound);
      main.timed_out = main.timed_out || o.timed_out;
      if (o.by_helper) plan.helper_nodes += o.nodes;
      for (Node& sibling : o.siblings) {
        open.push_back(std::move(sibling));
        if (stage == Stage::kBest) {
          open.back().order = order_next++;
          std::push_heap(open.begin(), open.end(), worse);
        }
      }
    }
  };
  // Root bounds: a sub-problem whose bound cannot beat the incumbent is never searched. A
  // root the deadline left unsolved is not searched either, and the window is timed out.
  std::vector<Node> batch;
  for (size_t i = 0; i < subs.size(); ++i) {
    if (params.step_cost * subs[i].n >= cutoff()) subs[i].root_bound = kInf;
    else batch.push_back(Node{static_cast<int>(i), {}, -kInf, {}});
  }
  if (pool && batch.size() >= kRootRound && !out_of_time()) {
    const size_t count = batch.size();
    std::vector<int> which;
    for (const Node& r : batch) which.push_back(r.problem);
    pool->run(std::move(batch), kRootRound, main.incumbent, main.reaches, false, &outcomes);
    batch = std::vector<Node>();
    for (size_t k = 0; k < count; ++k) subs[which[k]].root_bound = outcomes[k].root;
    merge(count);
  } else {
    for (const Node& r : batch) {
      subs[r.problem].root_bound = root_bound(main, subs[r.problem]);
      if (main.timed_out) break;
    }
  }
  std::vector<int> order;
  for (size_t i = 0; i < subs.size(); ++i)
    if (std::isfinite(subs[i].root_bound)) order.push_back(static_cast<int>(i));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return subs[a].root_bound < subs[b].root_bound; });
  // Roots in order of their bound; a root that cannot beat the incumbent, or that comes
  // more than two after a plan reached the goal, goes to phase 2 as it is. Until there is
  // an incumbent the calling thread searches one root at a time: the first root's dives
  // usually find the plan that prunes the others (paired from the start, the bench's flat
  // turn took 37 nodes instead of 27, the gap 255 instead of 173, walk request 26 65
  // instead of 34, and none was faster). With an incumbent (a warm start, or one found)
  // what is left is proving, which splits: kFirstRound roots per round, each starting from
  // the incumbent as the round began, so the nodes are the same on any number of threads
  // (a warm re-plan of the 7 x 4 stones with its lead foot named: 13.1 -> 10.5 ms p50).
  int tried_after_reaching = 0;
  stage = Stage::kFirst;
  for (size_t next = 0; next < order.size();) {
    batch.clear();
    const size_t round_size = pool && std::isfinite(main.incumbent) ? kFirstRound : 1;
    while (next < order.size() && batch.size() < round_size) {
      const int i = order[next++];
      Node root{i, std::vector<Assignment>(subs[i].n), subs[i].root_bound, {}};
      if (main.timed_out || root.lower_bound >= cutoff() || (main.reaches && ++tried_after_reaching > 2)) open.push_back(std::move(root));
      else batch.push_back(std::move(root));
    }
    if (batch.empty()) continue;
    if (round_size == 1) {
      first_dives(main, std::move(batch.front()), open);
      continue;
    }
    const size_t count = batch.size();
    pool->run(std::move(batch), kFirstRound, main.incumbent, main.reaches, prove && goal_on_region && main.reaches, &outcomes);
    batch = std::vector<Node>();
    merge(count);
  }
  // Without `prove` (a window towards a corridor waypoint) phase 1's plan is enough.
  if (!prove && std::isfinite(main.incumbent)) {
    for (const Node& rest : open) main.open_bound = std::min(main.open_bound, rest.lower_bound);
    open.clear();
  }
  // The best open node of the heap, or none once the heap is empty or its best cannot beat
  // the cutoff (every other open node is worse still: the heap is emptied).
  auto pop_best = [&]() -> std::optional<Node> {
    if (open.empty()) return std::nullopt;
    std::pop_heap(open.begin(), open.end(), worse);
    Node node = std::move(open.back());
    open.pop_back();
    if (node.lower_bound >= cutoff()) {
      open.clear();
      return std::nullopt;
    }
    return node;
  };
  if (params.threads <= 1) {
    std::make_heap(open.begin(), open.end(), worse);
    while (!main.timed_out) {
      std::optional<Node> node = pop_best();
      if (!node) break;
      dive(main, std::move(*node), open, true);
    }
  } else if (!open.empty()) {
    // Rounds: the kRoundNodes best open nodes are dived from by whichever thread is free,
    // each dive pruning against the incumbent as the round began (and what the dive finds
    // itself); then, in the nodes' order, a dive's plan replaces the incumbent only if
    // strictly cheaper and its open siblings join the heap. A dive's work is then a
    // function of the round, not of the thread that ran it or of timing, so the plan, cost
    // and node count are the same on every run and with any number of threads (only a
    // deadline cuts a search differently). The price: a plan found in a round prunes the
    // round's other dives only from the next round on.
    stage = Stage::kBest;
    for (Node& node : open) node.order = order_next++;
    std::make_heap(open.begin(), open.end(), worse);
    while (!open.empty() && !main.timed_out) {
      batch.clear();
      while (batch.size() < kRoundNodes) {
        std::optional<Node> node = pop_best();
        if (!node) break;
        batch.push_back(std::move(*node));
      }
      if (batch.empty()) break;
      const size_t count = batch.size();
      pool->run(std::move(batch), kRoundNodes, main.incumbent, main.reaches, prove && goal_on_region && main.reaches, &outcomes);
      batch = std::vector<Node>();
      merge(count);
    }
  }
  for (const Node& rest : open) main.open_bound = std::min(main.open_bound, rest.lower_bound);
  const double incumbent = main.incumbent;
  const double open_bound = main.open_bound;
  const bool timed_out = main.timed_out;
  plan.nodes += main.nodes;
  plan.qp_iterations += main.iterations;
  plan.qp_failures += main.failures;
  out.timed_out = timed_out;
  plan.cost = std::isfinite(incumbent) ? incumbent : 0.0;
  plan.steps = main.best;
  if (std::isfinite(incumbent)) {
    const double lb = std::min(open_bound, incumbent);
    plan.gap = std::max(0.0, (incumbent - lb) / std::max(1e-9, std::abs(incumbent)));
    out.proven = !timed_out && plan.gap <= params.relative_gap;
  } else {
    plan.gap = 0.0;
    out.proven = !timed_out && !std::isfinite(open_bound);
  }
  if (!std::isfinite(incumbent) && !timed_out && std::isfinite(open_bound)) plan.message = "search incomplete (numerical trouble)";
  return out;
}

// The objective of a plan with exact trigonometry (what the QP model approximates with
// chords): relative displacement costs, goal terms on the last two feet, and step costs.
double plan_cost(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>& steps) {
  if (steps.empty()) return 0.0;
  FootPose left = problem.start_left, right = problem.start_right;
  double cost = params.step_cost * static_cast<double>(steps.size());
  for (size_t j = 0; j < steps.size(); ++j) {
    const PlannedStep& st = steps[j];
    const FootPose& prev = st.foot == Foot::kLeft ? right : left;
    const bool final_step = j + 1 == steps.size();
    const double* wt = final_step ? params.final_relative_weights : params.relative_weights;
    const double c = std::cos(prev.yaw_rad), s = std::sin(prev.yaw_rad);
    const Eigen::Vector2d nom(final_step ? 0.0 : params.nominal_forward_m, side_sign(st.foot) * params.nominal_width_m);
    const Eigen::Vector2d target = prev.p_W.head<2>() + Eigen::Vector2d(c * nom.x() - s * nom.y(), s * nom.x() + c * nom.y());
    const Eigen::Vector2d d = st.p_W.head<2>() - target;
    const double dz = st.p_W.z() - prev.p_W.z();
    const double dyaw = wrap_pi(st.rpy_rad.z() - prev.yaw_rad);
    cost += wt[0] * d.x() * d.x() + wt[1] * d.y() * d.y() + wt[2] * dz * dz + wt[5] * dyaw * dyaw;
    FootPose& moved = st.foot == Foot::kLeft ? left : right;
    moved.p_W = st.p_W;
    moved.yaw_rad = st.rpy_rad.z();
  }
  for (const FootPose* f : {&left, &right}) {
    const Foot foot = f == &left ? Foot::kLeft : Foot::kRight;
    const double g = problem.goal.yaw_rad;
    const double half = 0.5 * side_sign(foot) * params.nominal_width_m;
    const Eigen::Vector2d target = problem.goal.p_W.head<2>() + Eigen::Vector2d(-std::sin(g) * half, std::cos(g) * half);
    const Eigen::Vector2d d = f->p_W.head<2>() - target;
    const double dyaw = wrap_pi(f->yaw_rad - g);
    cost += params.goal_weights[0] * d.x() * d.x() + params.goal_weights[1] * d.y() * d.y() +
            params.goal_weights[5] * dyaw * dyaw;
  }
  return cost;
}

// Regions a plan of at most `steps` steps from the problem's start can use on its way to
// the goal: reachable from the start (region-graph depth) and, when the goal lies on a
// region, still able to reach it in the steps left. Pruning the rest is exact for plans
// that reach the goal and shrinks every node's candidate loops.
std::vector<Region> prune_regions(const std::vector<Region>& regions, const Search& search, int steps, bool goal_on_region) {
  std::vector<Region> kept;
  const std::vector<int>& depth = search.depth_from_start();
  const std::vector<int>& hops = search.hops_to_goal();
  for (size_t r = 0; r < regions.size(); ++r) {
    if (depth[r] < 0 || depth[r] > steps) continue;
    if (goal_on_region && (hops[r] < 0 || depth[r] + hops[r] > steps)) continue;
    kept.push_back(regions[r]);
  }
  return kept;
}

// A corridor for long plans: the cheapest chain of regions (Dijkstra over the region graph,
// edge length between the foot-centre boxes' centres) from a region the start can step
// onto to one holding the goal, as waypoints: the start stance's centre, a point on each
// region of the chain near where the chain leaves it, and the goal.
std::vector<Eigen::Vector2d> corridor(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                                      const Search& search) {
  const int nr = static_cast<int>(regions.size());
  const double reach = search.reach_max();
  auto box_gap = [&](const Region& a, const Region& b) {
    const double dx = std::max({0.0, b.lo_xy.x() - a.hi_xy.x(), a.lo_xy.x() - b.hi_xy.x()});
    const double dy = std::max({0.0, b.lo_xy.y() - a.hi_xy.y(), a.lo_xy.y() - b.hi_xy.y()});
    return std::hypot(dx, dy);
  };
  auto centre = [&](int r) { return Eigen::Vector2d(0.5 * (regions[r].lo_xy + regions[r].hi_xy)); };
  auto clamp_to = [&](int r, const Eigen::Vector2d& p) {
    return Eigen::Vector2d(p.cwiseMax(regions[r].lo_xy).cwiseMin(regions[r].hi_xy));
  };
  const Eigen::Vector2d goal = problem.goal.p_W.head<2>();
  const Eigen::Vector2d start = 0.5 * (problem.start_left.p_W + problem.start_right.p_W).head<2>();
  std::vector<double> dist(nr, kInf);
  std::vector<int> parent(nr, -1);
  std::vector<bool> done(nr, false);
  const std::vector<int>& depth = search.depth_from_start();
  for (int r = 0; r < nr; ++r)
    if (depth[r] == 1) dist[r] = (clamp_to(r, start) - start).norm();
  while (true) {
    int a = -1;
    for (int r = 0; r < nr; ++r)
      if (!done[r] && std::isfinite(dist[r]) && (a < 0 || dist[r] < dist[a])) a = r;
    if (a < 0) break;
    done[a] = true;
    for (int b = 0; b < nr; ++b) {
      if (done[b] || box_gap(regions[a], regions[b]) > reach + 1e-9) continue;
      if (regions[b].z_min - regions[a].z_max > params.max_step_up_m ||
          regions[a].z_min - regions[b].z_max > params.max_step_down_m)
        continue;
      // Centre to centre, plus a step's worth for each change of region: the corridor
      // prefers large regions to many small ones.
      const double d = dist[a] + (centre(b) - centre(a)).norm() + 0.3;
      if (d < dist[b]) {
        dist[b] = d;
        parent[b] = a;
      }
    }
  }
  int end = -1;
  for (int r = 0; r < nr; ++r) {
    if (!std::isfinite(dist[r]) || regions[r].signed_distance(goal) > 0.0) continue;
    if (end < 0 || dist[r] + (centre(r) - goal).norm() < dist[end] + (centre(end) - goal).norm()) end = r;
  }
  std::vector<int> chain;
  for (int r = end; r >= 0; r = parent[r]) chain.push_back(r);
  std::reverse(chain.begin(), chain.end());
  std::vector<Eigen::Vector2d> waypoints{start};
  for (size_t i = 0; i < chain.size(); ++i) {
    const int r = chain[i];
    const Eigen::Vector2d next = i + 1 < chain.size() ? centre(chain[i + 1]) : goal;
    const Eigen::Vector2d prev = waypoints.back();
    waypoints.push_back(clamp_to(r, 0.5 * (clamp_to(r, prev) + clamp_to(r, next))));
  }
  waypoints.push_back(goal);
  return waypoints;
}

// The core of plan_footsteps on preprocessed regions: one window of at most
// params.max_steps steps, with the status decided as documented in types.hpp. Without
// `prove` (a window towards a corridor waypoint) phase 1's plan is taken as it is.
Plan solve_window(const Problem& problem, const PlannerParams& params, const std::vector<Region>& all_regions,
                  const std::vector<PlannedStep>* previous, Clock::time_point deadline, bool prove = true) {
  bool goal_on_region = false;
  for (const Region& r : all_regions)
    if (r.signed_distance(problem.goal.p_W.head<2>()) <= 0.0) goal_on_region = true;
  Plan plan;
  Search full(problem, params, all_regions);
  int min_steps = params.min_steps;
  const int hops = full.steps_to_goal_lower_bound();
  std::string unreachable;
  if (goal_on_region) {
    unreachable = unreachable_goal(hops, params.max_steps);
    if (!unreachable.empty() && !params.approach_unreachable_goal) {
      plan.status = PlanStatus::kInfeasible;
      plan.message = unreachable;
      return plan;
    }
    // Proven out of reach, the goal is approached as if it lay on no region.
    if (!unreachable.empty()) goal_on_region = false;
    else min_steps = std::max(min_steps, hops);
  }
  const std::vector<Region> regions = prune_regions(all_regions, full, params.max_steps, goal_on_region);
  Search search(problem, params, regions);
  search.steps_to_goal_lower_bound();
  WindowResult w = search_window(problem, params, regions, search, min_steps, goal_on_region, previous, deadline, prove);
  plan = std::move(w.plan);
  if (!unreachable.empty()) {
    std::ostringstream why;
    why.precision(3);
    why << unreachable << "; the plan approaches it";
    if (!plan.steps.empty()) why << " to " << goal_miss_m(problem, plan.steps) << " m";
    plan.status = PlanStatus::kInfeasible;
    plan.message = why.str();
    return plan;
  }
  if (!goal_on_region) plan.message = plan.message.empty() ? "goal is on no walkable region" : "goal is on no walkable region; " + plan.message;
  if (plan.steps.empty()) {
    if (w.timed_out) {
      plan.status = PlanStatus::kTimeout;
      plan.message = "deadline passed before a valid plan was found";
    } else if (!plan.message.empty() && plan.message.find("numerical") != std::string::npos) {
      plan.status = PlanStatus::kTimeout;
      plan.message += " and no valid plan found";
    } else {
      plan.status = PlanStatus::kInfeasible;
      plan.message = "no plan reaches any region within the step limits";
    }
    return plan;
  }
  const double miss_m = goal_miss_m(problem, plan.steps);
  if (goal_on_region && miss_m > params.goal_tolerance_m) {
    std::ostringstream why;
    why.precision(3);
    why << "goal not reached: the best plan found ends " << miss_m << " m from it";
    if (w.proven) {
      plan.status = PlanStatus::kInfeasible;
      plan.message = why.str() + " (proven: no plan within max_steps reaches it)";
    } else {
      plan.status = PlanStatus::kTimeout;
      plan.message = why.str() + " when the deadline passed";
    }
    return plan;
  }
  plan.status = w.proven ? PlanStatus::kOptimal : PlanStatus::kFeasible;
  return plan;
}

// Long plans whose guide found no step at all (see solve_guided): receding-horizon windows
// along a region corridor. Each window plans at most window_steps steps towards a waypoint about a
// window's walk ahead (or to the goal once it is within reach) and keeps all but its last
// two steps, which only square the stance up. The result is valid end to end but not
// proven optimal.
Plan solve_chained(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                   Clock::time_point deadline) {
  Plan plan;
  Search full(problem, params, regions);
  const int hops = full.steps_to_goal_lower_bound();
  plan.message = unreachable_goal(hops, params.max_steps);
  if (!plan.message.empty()) {
    plan.status = PlanStatus::kInfeasible;
    return plan;
  }
  const std::vector<Eigen::Vector2d> path = corridor(problem, params, regions, full);
  std::vector<double> tail(path.size(), 0.0);  // corridor length from each waypoint to the goal
  for (size_t i = path.size() - 1; i-- > 0;) tail[i] = tail[i + 1] + (path[i + 1] - path[i]).norm();
  // Progress along the corridor: the stance centre projected onto the nearest segment at
  // or after the current one (a straight line to the goal would cut the corridor's corners).
  size_t seg = 0;
  auto remaining_m = [&](const Eigen::Vector2d& p) {
    double best_d = kInf, rest = tail[0] + (p - path[0]).norm();
    size_t best_i = seg;
    for (size_t i = seg; i + 1 < path.size(); ++i) {
      const Eigen::Vector2d ab = path[i + 1] - path[i];
      const double t = ab.squaredNorm() > 1e-12 ? std::clamp((p - path[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 1.0;
      const Eigen::Vector2d q = path[i] + t * ab;
      const double d = (p - q).norm();
      if (d <= best_d + 1e-9) {
        best_d = d;
        best_i = i;
        rest = (path[i + 1] - q).norm() + tail[i + 1];
      }
    }
    if (path.size() >= 2) seg = best_i;
    return rest;
  };

  const int horizon = params.window_steps;
  Problem window;
  window.start_left = problem.start_left;
  window.start_right = problem.start_right;
  window.first_foot = problem.first_foot;
  std::vector<PlannedStep> steps;
  double remaining = remaining_m(final_stance_xy(problem, {}));
  int stalls = 0, backtracks = 0;
  std::vector<size_t> commits;  // steps kept before each window's own
  bool shorter = false;
  while (static_cast<int>(steps.size()) < params.max_steps && Clock::now() < deadline) {
    const int left_steps = params.max_steps - static_cast<int>(steps.size());
    PlannerParams wp = params;
    wp.max_steps = std::min(horizon, left_steps);
    wp.min_steps = 1;
    // The final window aims at the goal; the others at the last corridor waypoint within
    // about a window's walk, whose yaw (the corridor's direction) is only a hint.
    // Aim at the corridor point about 0.2 m per step ahead (the goal itself once that is
    // within reach); a point that lies on no region falls back to the waypoint before it.
    // When the window cannot get there at all, aim at half the distance.
    double reach_m = 0.2 * wp.max_steps;
    Plan w;
    for (int attempt = 0; attempt < 4; ++attempt) {
      const double rest = remaining - reach_m;
      const bool final = rest <= 0.0;
      if (final) {
        window.goal = problem.goal;
        wp.goal_weights[5] = params.goal_weights[5];
        wp.relative_gap = std::max(params.relative_gap, 0.02);
      } else {
        size_t i = seg;
        while (i + 2 < path.size() && tail[i + 1] > rest) ++i;
        const Eigen::Vector2d dir = path[i + 1] - path[i];
        const double len = dir.norm();
        Eigen::Vector2d carrot = len > 1e-9 ? Eigen::Vector2d(path[i + 1] - dir * ((rest - tail[i + 1]) / len)) : path[i + 1];
        bool on_region = false;
        for (const Region& r : regions) on_region = on_region || r.signed_distance(carrot) <= 0.0;
        if (!on_region) carrot = i > seg ? path[i] : path[i + 1];
        window.goal.p_W << carrot, problem.goal.p_W.z();
        window.goal.yaw_rad = len > 1e-9 ? std::atan2(dir.y(), dir.x()) : problem.goal.yaw_rad;
        wp.goal_weights[5] = 1.0;  // a carrot is only a direction to walk in: its window proves nothing
      }
      const double left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
      const double slice_s = std::min(left_s, std::max(0.1, 0.15 * params.timeout_s));
      const auto window_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(slice_s));
      w = solve_window(window, wp, regions, nullptr, window_deadline, final);
      plan.nodes += w.nodes;
      plan.qp_iterations += w.qp_iterations;
      plan.qp_failures += w.qp_failures;
      plan.helper_nodes += w.helper_nodes;
      if (!w.steps.empty()) break;
      reach_m = std::min(reach_m, remaining) * 0.5;
    }
    // Puts the stance back to where the first `count` kept steps leave it.
    auto rewind = [&](size_t count) {
      steps.resize(count);
      window.start_left = problem.start_left;
      window.start_right = problem.start_right;
      for (const PlannedStep& st : steps)
        (st.foot == Foot::kLeft ? window.start_left : window.start_right) = FootPose{st.p_W, st.rpy_rad.z()};
      window.first_foot = steps.empty() ? problem.first_foot : std::optional<Foot>(other(steps.back().foot));
      seg = 0;
      remaining = remaining_m(0.5 * (window.start_left.p_W + window.start_right.p_W).head<2>());
    };
    // A dead end (no step onwards from the kept steps): go back to before the previous
    // window and keep one step less of it this time, which changes which foot stands where.
    if (w.steps.empty() && !commits.empty() && ++backtracks <= 4) {
      const size_t back = commits.back();
      commits.pop_back();
      rewind(back);
      shorter = true;
      continue;
    }
    if (w.steps.empty()) break;
    const bool reached = (window.goal.p_W - problem.goal.p_W).head<2>().norm() < 1e-9 &&
                         goal_miss_m(window, w.steps) <= params.goal_tolerance_m;
    // Keeping only the first half leaves the window's other half as a proven way on, so
    // the next window rarely starts in a dead end (a stance with no step that leads on).
    size_t keep = reached ? w.steps.size() : (w.steps.size() + 1) / 2;
    if (shorter && !reached && keep > 1) --keep;
    shorter = false;
    commits.push_back(steps.size());
    for (size_t k = 0; k < keep; ++k) {
      const PlannedStep& st = w.steps[k];
      steps.push_back(st);
      (st.foot == Foot::kLeft ? window.start_left : window.start_right) = FootPose{st.p_W, st.rpy_rad.z()};
    }
    window.first_foot = other(steps.back().foot);
    if (reached) break;
    const double now = remaining_m(0.5 * (window.start_left.p_W + window.start_right.p_W).head<2>());
    if (now > remaining - 0.05) {
      if (++stalls >= 2) break;
    } else {
      stalls = 0;
    }
    remaining = now;
  }
  plan.steps = steps;
  plan.cost = plan_cost(problem, params, steps);
  plan.gap = 1.0;  // chained windows prove nothing about the whole plan
  if (steps.empty()) {
    // Nothing is proven about the whole problem, so never "infeasible".
    plan.status = PlanStatus::kTimeout;
    plan.message = "goal not reached: no window found a valid step along the region corridor (not proven infeasible)";
    return plan;
  }
  const double miss_m = goal_miss_m(problem, steps);
  if (miss_m > params.goal_tolerance_m) {
    std::ostringstream why;
    why.precision(3);
    why << "goal not reached: the chained plan along the region corridor ends " << miss_m << " m from it"
        << (Clock::now() >= deadline ? " when the deadline passed" : " where its windows stalled (not proven infeasible)");
    plan.status = PlanStatus::kTimeout;
    plan.message = why.str();
    return plan;
  }
  plan.status = PlanStatus::kFeasible;
  plan.message = "chained receding-horizon windows (not proven optimal)";
  return plan;
}

// Long plans along a guide (plan_guide: a valid chain of stances from the start to the
// goal). Invariant: the guide's next step is valid from the stance the plan has reached.
// Each window re-plans the guide's next window_steps steps as a mixed-integer problem aimed
// at the guide's stance after them (warm-started with the guide's own steps); its plan is
// kept when it reaches that stance, takes no more steps and the guide's following step is
// valid from where it ends (so the invariant holds) or a new guide is found from there,
// else the guide's steps are kept. The last window aims at the goal and is searched for
// optimality. Whatever happens, the guide's remaining steps finish the plan, so a found
// guide always gives a plan that reaches the goal. `guide` may instead lead only to the
// stance nearest the goal that its search found (`exhausted`: it closed every stance);
// then the plan approaches the goal and says so.
Plan solve_guided(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                  std::vector<PlannedStep> guide, bool exhausted, Clock::time_point deadline) {
  Plan plan;
  Problem window;
  window.start_left = problem.start_left;
  window.start_right = problem.start_right;
  window.first_foot = guide.front().foot;
  std::vector<PlannedStep> steps;
  auto take = [&](const PlannedStep& st) {
    steps.push_back(st);
    (st.foot == Foot::kLeft ? window.start_left : window.start_right) = FootPose{st.p_W, st.rpy_rad.z()};
    window.first_foot = other(st.foot);
  };
  // Is guide step k valid from the current stance?
  auto connects = [&](size_t k) {
    return k >= guide.size() || (guide[k].foot == *window.first_foot &&
                                 validate_plan_on(regions, window, params, {guide[k]}, 1e-6).empty());
  };
  size_t n = guide.size();
  size_t i = 0;
  int kept_windows = 0, guide_windows = 0;
  bool final_optimal = false;
  while (i < n) {
    const double left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left_s < 0.02) break;
    const bool final = n - i <= static_cast<size_t>(params.window_steps);
    const size_t t = final ? n : i + params.window_steps;
    PlannerParams wp = params;
    wp.min_steps = 1;
    wp.max_steps = final ? std::min<int>(params.horizon_steps, params.max_steps - static_cast<int>(steps.size()))
                         : static_cast<int>(t - i);
    if (final) {
      window.goal = problem.goal;
      wp.relative_gap = std::max(params.relative_gap, 0.02);
    } else {
      const PlannedStep& a = guide[t - 1];
      const PlannedStep& b = guide[t - 2];
      window.goal.p_W = 0.5 * (a.p_W + b.p_W);
      window.goal.yaw_rad = a.rpy_rad.z() + 0.5 * wrap_pi(b.rpy_rad.z() - a.rpy_rad.z());
    }
    const std::vector<PlannedStep> seed(guide.begin() + i, guide.begin() + t);
    const double slice_s = std::min(left_s, std::max(0.05, (final ? 0.25 : 0.1) * params.timeout_s));
    const auto slice = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(slice_s));
    Plan w = solve_window(window, wp, regions, &seed, slice, final);
    plan.nodes += w.nodes;
    plan.qp_iterations += w.qp_iterations;
    plan.qp_failures += w.qp_failures;
    plan.helper_nodes += w.helper_nodes;
    const Problem before = window;
    const size_t kept_before = steps.size();
    bool kept = false;
    if (!w.steps.empty() && w.steps.front().foot == *window.first_foot) {
      if (final) {
        // Kept when it reaches the goal, or (a guide that only approaches it) ends nearer.
        const std::vector<PlannedStep> rest(guide.begin() + i, guide.end());
        const double miss_m = goal_miss_m(window, w.steps);
        kept = miss_m <= params.goal_tolerance_m || miss_m < goal_miss_m(window, rest) - 1e-9;
        if (kept) {
          for (const PlannedStep& st : w.steps) take(st);
          final_optimal = w.status == PlanStatus::kOptimal;
          i = n;
        }
      } else if (goal_miss_m(window, w.steps) <= params.goal_tolerance_m) {
        // Ending with the foot the guide placed last, the guide goes on at t; with the
        // other foot, at t - 1. No more steps than the guide's they replace, so the plan
        // never outgrows the guide (nor max_steps).
        const size_t next = w.steps.back().foot == guide[t - 1].foot ? t : t - 1;
        for (const PlannedStep& st : w.steps) take(st);
        kept = w.steps.size() <= next - i && connects(next);
        if (kept) {
          i = next;
        } else {
          // The guide does not go on from where the window ends: a new guide from there
          // (found within a short slice) keeps the window.
          const auto by = std::min(deadline, Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                                std::chrono::duration<double>(0.05 * params.timeout_s)));
          const GuideResult again = plan_guide(window, params, regions, problem.goal.p_W.head<2>(), by);
          kept = w.steps.size() <= t - i && !again.steps.empty() &&
                 steps.size() + again.steps.size() <= static_cast<size_t>(params.max_steps);
          if (kept) {
            guide = again.steps;
            n = guide.size();
            i = 0;
          }
        }
      }
    }
    if (kept) {
      ++kept_windows;
      continue;
    }
    steps.resize(kept_before);
    window = before;
    for (size_t k = i; k < t; ++k) take(guide[k]);
    i = t;
    ++guide_windows;
  }
  for (; i < n; ++i) take(guide[i]);
  // Squaring up: the guide stops at the first stance within the tolerance, and its last
  // window may not be kept. One or two more steps onto the goal stance's own foot poses
  // are added when that lowers the exact cost (a step costs step_cost; the goal terms
  // weigh 1000 per m² and 100 per rad²) and the stance stays at the goal.
  int squared = 0;
  if (goal_miss_m(problem, steps) <= params.goal_tolerance_m && !final_optimal) {
    std::vector<PlannedStep> longer = steps;
    FootPose feet[2] = {window.start_left, window.start_right};
    Foot mover = *window.first_foot;
    double best_cost = plan_cost(problem, params, steps);
    size_t best_size = steps.size();
    for (int k = 0; k < 2 && longer.size() < static_cast<size_t>(params.max_steps); ++k) {
      const double g = problem.goal.yaw_rad;
      const Eigen::Vector2d target = problem.goal.p_W.head<2>() +
                                     0.5 * side_sign(mover) * params.nominal_width_m * Eigen::Vector2d(-std::sin(g), std::cos(g));
      PlannedStep st;
      if (!nearest_step(params, regions, feet[mover == Foot::kLeft ? 1 : 0], mover, target, g, &st)) break;
      longer.push_back(st);
      feet[mover == Foot::kLeft ? 0 : 1] = FootPose{st.p_W, st.rpy_rad.z()};
      mover = other(mover);
      const double cost = plan_cost(problem, params, longer);
      if (goal_miss_m(problem, longer) <= params.goal_tolerance_m && cost < best_cost - 1e-9) {
        best_cost = cost;
        best_size = longer.size();
      }
    }
    squared = static_cast<int>(best_size - steps.size());
    for (size_t k = steps.size(); k < best_size; ++k) take(longer[k]);
  }
  plan.steps = steps;
  plan.cost = plan_cost(problem, params, steps);
  plan.gap = 1.0;  // stitched windows prove nothing about the whole plan
  std::ostringstream why;
  why << "guided windows (not proven optimal): " << kept_windows << " window plan(s) kept, " << guide_windows
      << " guide segment(s)" << (final_optimal ? ", final window optimal" : "")
      << (squared ? ", " + std::to_string(squared) + " step(s) squaring up at the goal" : std::string());
  plan.message = why.str();
  const double miss_m = goal_miss_m(problem, steps);
  if (miss_m > params.goal_tolerance_m) {
    std::ostringstream head;
    head.precision(3);
    head << "goal not reached: the plan ends " << miss_m << " m from it, at the stance nearest to it that the guide found (";
    plan.status = PlanStatus::kTimeout;
    plan.message = head.str() + (exhausted ? "it closed every stance it generates" : "its search timed out") + "); " + plan.message;
  } else {
    plan.status = PlanStatus::kFeasible;
  }
  return plan;
}

}  // namespace

double sector_chord_error(double sector_rad) {
  const double lo = -0.5 * sector_rad, hi = 0.5 * sector_rad;
  double e = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    const double t = lo + (hi - lo) * i / 2000.0;
    const double u = (t - lo) / (hi - lo);
    const double cx = std::cos(lo) + u * (std::cos(hi) - std::cos(lo));
    const double sx = std::sin(lo) + u * (std::sin(hi) - std::sin(lo));
    e = std::max(e, std::hypot(cx - std::cos(t), sx - std::sin(t)));
  }
  return e + 1e-7;
}

Plan plan_footsteps(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>* previous) {
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params.timeout_s));
  auto elapsed_ms = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  Plan plan;
  std::string notes_message;
  auto finish = [&](PlanStatus status, const std::string& message) {
    plan.status = status;
    if (!message.empty()) plan.message = message;
    if (!notes_message.empty()) plan.message = plan.message.empty() ? notes_message : plan.message + "; " + notes_message;
    plan.solve_ms = elapsed_ms();
    return plan;
  };
  if (!finite_problem(problem)) return finish(PlanStatus::kInfeasible, "start or goal is not finite");
  if (params.max_steps < 1 || params.min_steps < 1 || params.min_steps > params.max_steps)
    return finish(PlanStatus::kInfeasible, "max_steps must be >= min_steps >= 1");
  if (params.horizon_steps < 1 || params.window_steps < 3)
    return finish(PlanStatus::kInfeasible, "horizon_steps must be >= 1 and window_steps >= 3");

  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, &notes);
  if (!notes.empty()) {
    std::ostringstream s;
    s << notes.size() << " region(s) ignored, first: " << notes.front();
    notes_message = s.str();
  }
  if (problem.regions.empty()) return finish(PlanStatus::kInfeasible, "empty region list");
  if (regions.empty()) return finish(PlanStatus::kInfeasible, "no walkable region");
  if (!on_some_region(regions, problem.start_left.p_W)) return finish(PlanStatus::kInfeasible, "start left foot is on no walkable region");
  if (!on_some_region(regions, problem.start_right.p_W)) return finish(PlanStatus::kInfeasible, "start right foot is on no walkable region");

  if (params.max_steps <= params.horizon_steps) {
    plan = solve_window(problem, params, regions, previous, deadline);
    return finish(plan.status, "");
  }
  // A long budget of steps. First the guide: a valid chain of stances to the goal, found by
  // best-first search over exact footholds. When it is short (or missing), one direct
  // window (most goals need far fewer steps than the budget; warm-started with the guide):
  // its optimum is optimal overall when it costs less than the step costs alone of any
  // longer plan. Otherwise windows along the guide; without a guide, chained windows along
  // the region corridor.
  PlannerParams first = params;
  first.max_steps = std::max(params.horizon_steps, params.min_steps);
  auto at = [&](double fraction) {
    return t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(fraction * params.timeout_s));
  };
  GuideResult guide;
  {
    Search full(problem, params, regions);
    if (unreachable_goal(full.steps_to_goal_lower_bound(), params.max_steps).empty())
      guide = plan_guide(problem, params, regions, problem.goal.p_W.head<2>(), at(0.3));
  }
  if (static_cast<int>(guide.steps.size()) > params.max_steps) guide.steps.swap(guide.closest);
  if (static_cast<int>(guide.closest.size()) > params.max_steps) guide.closest.resize(params.max_steps);
  const bool short_guide = !guide.steps.empty() && static_cast<int>(guide.steps.size()) <= first.max_steps + 2;
  Plan one;
  if (guide.steps.empty() || short_guide) {
    const bool seed = !previous && short_guide && static_cast<int>(guide.steps.size()) <= first.max_steps;
    one = solve_window(problem, first, regions, seed ? &guide.steps : previous, at(guide.steps.empty() ? 0.6 : 0.5));
    if (one.status == PlanStatus::kOptimal || one.status == PlanStatus::kFeasible) {
      plan = std::move(one);
      const bool beats_longer = plan.cost < params.step_cost * (first.max_steps + 1);
      if (plan.status == PlanStatus::kOptimal && !beats_longer) plan.status = PlanStatus::kFeasible;
      return finish(plan.status, "");
    }
  }
  if (!guide.steps.empty() || !guide.closest.empty()) {
    // Without a way to the goal, the guide's way towards the nearest stance it found.
    Plan guided = solve_guided(problem, params, regions, guide.steps.empty() ? guide.closest : guide.steps,
                               guide.exhausted, deadline);
    guided.nodes += one.nodes;
    guided.qp_iterations += one.qp_iterations;
    guided.qp_failures += one.qp_failures;
    guided.helper_nodes += one.helper_nodes;
    plan = std::move(guided);
    return finish(plan.status, "");
  }
  Plan chained = solve_chained(problem, params, regions, deadline);
  chained.nodes += one.nodes;
  chained.qp_iterations += one.qp_iterations;
  chained.qp_failures += one.qp_failures;
  chained.helper_nodes += one.helper_nodes;
  plan = std::move(chained);
  return finish(plan.status, "");
}

}  // namespace foothold::footstep_planner
