// The fast exact path: branch-and-bound over each step's (region, yaw sector), one banded
// QP per node; depth-first until the first valid plan, then best-bound first with dives.
//
// Model (Deits & Tedrake 2014, with our sector construction). Per step j: x, y, z, yaw θ
// and the rotation variables (c, s) that stand for (cos θ, sin θ).
//  * Yaw sector k (width w) fixes (c, s) to the chord between the sector's end points,
//    linear in θ. The chord lies within e = max|chord − (cos, sin)| of the true rotation,
//    so every rotated offset o is within e·|o| of its true position: reach circles and
//    region half-planes are tightened by e·|o|, which makes every model-feasible step
//    truly feasible (reach is never overestimated).
//  * Reach: the step lies in the lens of two discs fixed to the previous foot, whose
//    intersection is inside the box [-max_backward, max_forward] × [min_width, max_width];
//    each disc is an inscribed 16-gon with world-fixed normals, so with (c, s) linear the
//    constraint is linear.
//  * Whole-foot containment: the four corners p + R(θ)κ satisfy the region's half-planes.
//  * Number of steps: each (lead foot, n) is its own sub-problem, equivalent to monotone
//    trim binaries; the step cost is the reward of a trimmed step.
// Relaxation at a node (steps assigned in order 1..k): an unassigned step's centre lies in
// the bounding box of the regions it can still reach, its z in their height range, its θ
// in the interval reachable through the yaw limits and (c, s) in the convex hull of the
// arc over every sector a child may pick; reach uses the same (c, s), plus the lens'
// support over the yaw interval. Every child's feasible set lies inside its parent's, so
// the QP optimum (and, before convergence, the QP's dual bound) is a valid lower bound.
// Goals on a region are checked first against the region graph (unreachable or needing
// more than max_steps: infeasible at once; fewer steps than the graph allows: skipped).
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/banded_qp.hpp"
#include "internal.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <sstream>

namespace foothold::footstep_planner {
namespace {

constexpr int kNv = 6;  // variables per step
enum Quantity { kX = 0, kY, kZ, kYaw, kC, kS };
constexpr int kPolygonSides = 16;
constexpr int kUnassigned = INT_MIN;
const double kInf = std::numeric_limits<double>::infinity();

struct Assignment {
  int region = -1;  // index into the preprocessed region list
  int sector = kUnassigned;
};

struct Node {
  int problem = 0;
  std::vector<Assignment> assigned;  // prefix 1..k assigned
  double lower_bound = -kInf;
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

using Clock = std::chrono::steady_clock;

class Search {
 public:
  Search(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions)
      : problem_(problem), params_(params), regions_(regions) {
    const double yl = problem.start_left.yaw_rad;
    theta_ref_ = yl + 0.5 * wrap_pi(problem.start_right.yaw_rad - yl);
    w_ = params.yaw_sector_rad;
    // Worst distance between the chord and the arc over one sector (sampled finely, padded).
    const double lo = -0.5 * w_, hi = 0.5 * w_;
    e_ = 0.0;
    for (int i = 0; i <= 2000; ++i) {
      const double t = lo + (hi - lo) * i / 2000.0;
      const double u = (t - lo) / (hi - lo);
      const double cx = std::cos(lo) + u * (std::cos(hi) - std::cos(lo));
      const double sx = std::sin(lo) + u * (std::sin(hi) - std::sin(lo));
      e_ = std::max(e_, std::hypot(cx - std::cos(t), sx - std::sin(t)));
    }
    e_ += 1e-7;
    // Lens of two equal discs through the box's top, bottom and its forward/backward ends.
    const double hx = 0.5 * (params.max_forward_m + params.max_backward_m);
    const double hy = 0.5 * (params.max_width_m - params.min_width_m);
    const double cx = 0.5 * (params.max_forward_m - params.max_backward_m);
    radius_ = (hx * hx + hy * hy) / (2.0 * hy);
    disc_[0] = Eigen::Vector2d(cx, params.max_width_m - radius_);
    disc_[1] = Eigen::Vector2d(cx, params.min_width_m + radius_);
    reach_max_ = std::hypot(std::max(params.max_forward_m, params.max_backward_m), params.max_width_m);
    // Support function of the lens (left foot moving), tabulated over bearing: a step from a
    // foot whose yaw is only known to lie in [lo, hi] stays inside every half-plane
    // n·d <= max over that range, whatever (c, s) the relaxation picks.
    {
      std::vector<Eigen::Vector2d> boundary;
      for (int d = 0; d < 2; ++d) {
        for (int i = 0; i < 1000; ++i) {
          const double a = 2 * M_PI * i / 1000;
          const Eigen::Vector2d p = disc_[d] + radius_ * Eigen::Vector2d(std::cos(a), std::sin(a));
          if ((p - disc_[1 - d]).norm() <= radius_ + 1e-12) boundary.push_back(p);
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
      // (1000 per circle) lose under r(1 − cos(π/1000)) < 3e-6.
      support_pad_ = max_norm * (M_PI / kSupportBins) + 1e-5;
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
  int steps_to_goal_lower_bound() const {
    const int nr = static_cast<int>(regions_.size());
    std::vector<int> depth(nr, -1);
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

  int sector_of(double theta) const { return static_cast<int>(std::floor((theta - theta_ref_) / w_ + 0.5)); }
  double sector_lo(int k) const { return theta_ref_ + (k - 0.5) * w_; }
  double sector_hi(int k) const { return theta_ref_ + (k + 0.5) * w_; }

  Foot foot_of(const SubProblem& sp, int j) const { return (j % 2 == 1) ? sp.lead : other(sp.lead); }

  // Pose index j <= 0: 0 is the foot that stays (opposite of the lead), -1 the lead's start.
  const Fixed& fixed_pose(const SubProblem& sp, int j) const {
    const Foot f = j == 0 ? other(sp.lead) : sp.lead;
    return start_[f == Foot::kLeft ? 0 : 1];
  }

  /// Builds the node's QP. Returns false when a step has no candidate region left.
  bool build(const SubProblem& sp, const std::vector<Assignment>& as, BandedQp& qp) {
    const int n = sp.n;
    qp.reset(kNv * n, 2 * kNv - 1);
    constant_ = params_.step_cost * n;
    // Per step: physical quantities as linear forms of the variables.
    phys_.resize(n + 1);
    intervals_.resize(n + 1);
    int last = 0;  // last assigned step (0 = start)
    for (int j = 1; j <= n; ++j) {
      const int b = kNv * (j - 1);
      LinearForm* q = phys_[j].q;
      for (int i = 0; i < kNv; ++i) q[i] = LinearForm();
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
        const double lo = sector_lo(a.sector), hi = sector_hi(a.sector);
        const double gc = (std::cos(hi) - std::cos(lo)) / w_, gs = (std::sin(hi) - std::sin(lo)) / w_;
        q[kC].add(b + kYaw, gc);
        q[kC].constant = std::cos(lo) - gc * lo;
        q[kS].add(b + kYaw, gs);
        q[kS].constant = std::sin(lo) - gs * lo;
        qp.add_diagonal(b + kC, 1.0);
        qp.add_diagonal(b + kS, 1.0);
      } else {
        q[kC].add(b + kC, 1);
        q[kS].add(b + kS, 1);
        qp.add_diagonal(b + kC, 1e-6);
        qp.add_diagonal(b + kS, 1e-6);
      }
      for (int i = 0; i < kNv; ++i) qp.add_diagonal(b + i, 1e-9);
      if (a.region >= 0 && a.sector != kUnassigned) last = j;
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
    }

    for (int j = 1; j <= n; ++j) {
      const Foot foot = foot_of(sp, j);
      const double sigma = side_sign(foot);
      const double e_prev = j == 1 ? 0.0 : e_;
      // Reach: two discs, each an inscribed 16-gon about its (approximately) rotated centre.
      // When the previous foot's rotation is a chord (or exact), everything inside disc B
      // lies on the far side of disc A's centre (and vice versa), where only A's sides
      // facing that way can bind (the binding side is within π/16 of the point's bearing):
      // the others are left out, which halves the rows without changing the feasible set.
      const bool prev_chord = j == 1 || as[j - 2].sector != kUnassigned;
      const double prev_mid = j == 1 ? fixed_pose(sp, 0).v[kYaw]
                               : (prev_chord ? 0.5 * (sector_lo(as[j - 2].sector) + sector_hi(as[j - 2].sector)) : 0.0);
      const double prev_half = j == 1 ? 0.0 : 0.5 * w_;
      for (int d = 0; d < 2; ++d) {
        const Eigen::Vector2d o(disc_[d].x(), sigma * disc_[d].y());
        const double rho = (radius_ - e_prev * o.norm()) * std::cos(M_PI / kPolygonSides);
        const double lens_bearing = prev_mid + (d == 0 ? sigma : -sigma) * 0.5 * M_PI;
        for (int m = 0; m < kPolygonSides; ++m) {
          const double phi = 2 * M_PI * m / kPolygonSides;
          if (prev_chord && std::abs(wrap_pi(phi - lens_bearing)) > 0.5 * M_PI + M_PI / 8 + prev_half) continue;
          const double nx = std::cos(phi), ny = std::sin(phi);
          LinearForm f;
          axpy(f, nx, sp, j, kX);
          axpy(f, ny, sp, j, kY);
          axpy(f, -nx, sp, j - 1, kX);
          axpy(f, -ny, sp, j - 1, kY);
          // R o = (c ox - s oy, s ox + c oy)
          axpy(f, -(nx * o.x() + ny * o.y()), sp, j - 1, kC);
          axpy(f, -(-nx * o.y() + ny * o.x()), sp, j - 1, kS);
          f.constant -= rho;
          qp.add_constraint(f);
        }
      }
      if (!prev_chord) {
        const double lo = intervals_[j - 1].first, hi = intervals_[j - 1].second;
        for (int m = 0; m < kPolygonSides; ++m) {
          const double phi = 2 * M_PI * m / kPolygonSides;
          // Bearing of n in the previous foot's frame, mirrored for a right foot.
          const double h = sigma > 0 ? support_max(phi - hi, phi - lo) : support_max(lo - phi, hi - phi);
          LinearForm f;
          axpy(f, std::cos(phi), sp, j, kX);
          axpy(f, std::sin(phi), sp, j, kY);
          axpy(f, -std::cos(phi), sp, j - 1, kX);
          axpy(f, -std::sin(phi), sp, j - 1, kY);
          f.constant -= h;
          qp.add_constraint(f);
        }
      }
      // Height change and yaw change limits.
      {
        LinearForm up;
        axpy(up, 1, sp, j, kZ);
        axpy(up, -1, sp, j - 1, kZ);
        LinearForm down = negated(up);
        up.constant -= params_.max_step_up_m;
        down.constant -= params_.max_step_down_m;
        qp.add_constraint(up);
        qp.add_constraint(down);
        double dmin, dmax;
        yaw_limits(foot, &dmin, &dmax);
        LinearForm dy;
        axpy(dy, 1, sp, j, kYaw);
        axpy(dy, -1, sp, j - 1, kYaw);
        LinearForm dyn = negated(dy);
        dy.constant -= dmax;
        dyn.constant += dmin;
        qp.add_constraint(dy);
        qp.add_constraint(dyn);
      }
      // Region.
      const Assignment& a = as[j - 1];
      if (a.region >= 0) {
        const Region& r = regions_[a.region];
        const double e_here = a.sector != kUnassigned ? e_ : 0.0;
        for (size_t ed = 0; ed < r.normals_xy.size(); ++ed) {
          const Eigen::Vector2d& nv = r.normals_xy[ed];
          for (const Eigen::Vector2d& k : corner_) {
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
            qp.add_constraint(f);
            if (a.sector == kUnassigned) break;
          }
        }
      } else {
        Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
        double zlo = kInf, zhi = -kInf;
        int count = 0;
        const int steps_away = j - last;
        for (int r = 0; r < static_cast<int>(regions_.size()); ++r) {
          if (!reachable(sp, as, last, r, steps_away)) continue;
          ++count;
          lo = lo.cwiseMin(regions_[r].lo_xy);
          hi = hi.cwiseMax(regions_[r].hi_xy);
          zlo = std::min(zlo, regions_[r].z_min);
          zhi = std::max(zhi, regions_[r].z_max);
        }
        if (count == 0) return false;
        bound(qp, sp, j, kX, lo.x(), hi.x());
        bound(qp, sp, j, kY, lo.y(), hi.y());
        bound(qp, sp, j, kZ, zlo, zhi);
      }
      // Yaw sector or interval, and the hull of the arc for unassigned (c, s).
      bound(qp, sp, j, kYaw, intervals_[j].first, intervals_[j].second);
      if (a.sector == kUnassigned) {
        // The hull covers every sector a child may pick, so each child's chord lies in it.
        const double lo = sector_lo(sector_of(intervals_[j].first)), hi = sector_hi(sector_of(intervals_[j].second));
        const double width = hi - lo;
        const int tangents = width < M_PI ? 5 : 8;
        for (int t = 0; t < tangents; ++t) {
          const double phi = width < M_PI ? lo + width * t / (tangents - 1) : 2 * M_PI * t / tangents;
          LinearForm f;
          axpy(f, std::cos(phi), sp, j, kC);
          axpy(f, std::sin(phi), sp, j, kS);
          f.constant -= 1.0;
          qp.add_constraint(f);
        }
        if (width < M_PI) {
          const double mid = 0.5 * (lo + hi);
          LinearForm f;
          axpy(f, -std::cos(mid), sp, j, kC);
          axpy(f, -std::sin(mid), sp, j, kS);
          f.constant += std::cos(0.5 * width);
          qp.add_constraint(f);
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
      qp.add_square(rz, wt[2]);
      qp.add_square(ryaw, wt[5]);
    }
    // Goal terms on the last two feet.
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
        constant_ += params_.goal_weights[0] * gx.constant * gx.constant +
                     params_.goal_weights[1] * gy.constant * gy.constant +
                     params_.goal_weights[5] * gyaw.constant * gyaw.constant;
        continue;
      }
      qp.add_square(gx, params_.goal_weights[0]);
      qp.add_square(gy, params_.goal_weights[1]);
      qp.add_square(gyaw, params_.goal_weights[5]);
    }
    return true;
  }

  double constant() const { return constant_; }

  /// The step's relaxed or exact position from a QP solution.
  Eigen::Vector3d position(const std::vector<double>& v, int j) const {
    const LinearForm* q = phys_[j].q;
    return {q[kX].eval(v.data()), q[kY].eval(v.data()), q[kZ].eval(v.data())};
  }
  double yaw(const std::vector<double>& v, int j) const { return phys_[j].q[kYaw].eval(v.data()); }

  /// Children of a node whose steps 1..k are assigned, best first.
  void children(const SubProblem& sp, const std::vector<Assignment>& as, int k, const std::vector<double>& v,
                std::vector<Assignment>* out) {
    out->clear();
    const int j = k + 1;
    double lo, hi;
    if (k == 0) {
      lo = hi = fixed_pose(sp, 0).v[kYaw];
    } else {
      lo = sector_lo(as[k - 1].sector);
      hi = sector_hi(as[k - 1].sector);
    }
    double dmin, dmax;
    yaw_limits(foot_of(sp, j), &dmin, &dmax);
    lo += dmin;
    hi += dmax;
    const Eigen::Vector2d p = position(v, j).head<2>();
    const double theta = yaw(v, j);
    scored_.clear();
    for (int r = 0; r < static_cast<int>(regions_.size()); ++r) {
      if (!reachable(sp, as, k, r, 1)) continue;
      const double hop_m = hops_to_goal_[r] >= 0 ? 0.3 * hops_to_goal_[r] : 100.0;
      const double dist = regions_[r].signed_distance(p) + (any_hops_ ? hop_m : 0.0);
      for (int s = sector_of(lo); s <= sector_of(hi); ++s) {
        if (sector_hi(s) < lo || sector_lo(s) > hi) continue;
        double score = dist + 0.05 * std::abs(theta - 0.5 * (sector_lo(s) + sector_hi(s))) / w_;
        if (!sp.seed.empty() && sp.seed[j - 1].region == r && sp.seed[j - 1].sector == s) score = -kInf;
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

  Fixed fixed_of(const FootPose& f) const {
    const double th = theta_ref_ + wrap_pi(f.yaw_rad - theta_ref_);
    return {{f.p_W.x(), f.p_W.y(), f.p_W.z(), th, std::cos(th), std::sin(th)}};
  }

  // Max of the lens support over bearings [a, b] (radians, any range), padded to be an
  // upper bound.
  double support_max(double a, double b) const {
    if (b - a >= 2 * M_PI) return *std::max_element(support_.begin(), support_.end()) + support_pad_;
    const double bin = 2 * M_PI / kSupportBins;
    const long k0 = static_cast<long>(std::floor(a / bin)), k1 = static_cast<long>(std::ceil(b / bin));
    double best = -1e300;
    for (long k = k0; k <= k1; ++k) best = std::max(best, support_[((k % kSupportBins) + kSupportBins) % kSupportBins]);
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

  static LinearForm negated(const LinearForm& f) {
    LinearForm g = f;
    for (int k = 0; k < g.size; ++k) g.coef[k] = -g.coef[k];
    g.constant = -g.constant;
    return g;
  }

  void bound(BandedQp& qp, const SubProblem& sp, int j, int quantity, double lo, double hi) const {
    LinearForm up, down;
    axpy(up, 1, sp, j, quantity);
    up.constant -= hi;
    axpy(down, -1, sp, j, quantity);
    down.constant += lo;
    qp.add_constraint(up);
    qp.add_constraint(down);
  }

  static double box_distance(const Region& a, const Region& b) {
    const double dx = std::max({0.0, b.lo_xy.x() - a.hi_xy.x(), a.lo_xy.x() - b.hi_xy.x()});
    const double dy = std::max({0.0, b.lo_xy.y() - a.hi_xy.y(), a.lo_xy.y() - b.hi_xy.y()});
    return std::hypot(dx, dy);
  }

  // Can region r hold a step `steps` steps after step `from` (0 = the start stance)?
  // Distances are between the regions' foot-centre boxes, so this never rejects a region
  // that a plan could use.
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
  double theta_ref_ = 0, w_ = 0, e_ = 0, radius_ = 0, reach_max_ = 0, goal_yaw_ = 0;
  Eigen::Vector2d disc_[2], corner_[4];
  Fixed start_[2];
  std::vector<double> region_dist_;
  static constexpr int kSupportBins = 720;
  std::vector<double> support_;
  double support_pad_ = 0.0;
  std::vector<int> hops_to_goal_;
  bool any_hops_ = false;  // the goal lies on some region
  std::vector<Phys> phys_;
  std::vector<std::pair<double, double>> intervals_;
  std::vector<std::pair<double, Assignment>> scored_;
  double constant_ = 0.0;
};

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

}  // namespace

Plan plan_footsteps(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>* previous) {
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params.timeout_s));
  auto elapsed_ms = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  Plan plan;
  auto finish = [&](PlanStatus status, const std::string& message) {
    plan.status = status;
    if (!message.empty()) plan.message = plan.message.empty() ? message : message + "; " + plan.message;
    plan.solve_ms = elapsed_ms();
    return plan;
  };
  if (!finite_problem(problem)) return finish(PlanStatus::kInfeasible, "start or goal is not finite");
  if (params.max_steps < 1 || params.min_steps < 1 || params.min_steps > params.max_steps)
    return finish(PlanStatus::kInfeasible, "max_steps must be >= min_steps >= 1");

  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, &notes);
  if (!notes.empty()) {
    std::ostringstream s;
    s << notes.size() << " region(s) ignored, first: " << notes.front();
    plan.message = s.str();
  }
  if (problem.regions.empty()) return finish(PlanStatus::kInfeasible, "empty region list");
  if (regions.empty()) return finish(PlanStatus::kInfeasible, "no walkable region");
  if (!on_some_region(regions, problem.start_left.p_W)) return finish(PlanStatus::kInfeasible, "start left foot is on no walkable region");
  if (!on_some_region(regions, problem.start_right.p_W)) return finish(PlanStatus::kInfeasible, "start right foot is on no walkable region");
  bool goal_on_region = false;
  for (const Region& r : regions)
    if (r.signed_distance(problem.goal.p_W.head<2>()) <= 0.0) goal_on_region = true;

  Search search(problem, params, regions);
  // Plans shorter than the region graph allows cannot reach a goal that lies on a region,
  // and such a plan would be reported infeasible anyway: skip those numbers of steps.
  int min_steps = params.min_steps;
  if (goal_on_region) {
    const int hops = search.steps_to_goal_lower_bound();
    min_steps = std::max(min_steps, hops);
    if (hops < 0) return finish(PlanStatus::kInfeasible, "goal not reachable: no chain of regions within step reach leads from the start to the goal's region");
    if (hops > params.max_steps) {
      std::ostringstream why;
      why << "goal not reachable within max_steps: it needs at least " << hops << " steps";
      return finish(PlanStatus::kInfeasible, why.str());
    }
  }
  std::vector<SubProblem> subs;
  for (Foot lead : {Foot::kLeft, Foot::kRight}) {
    if (problem.first_foot && lead != *problem.first_foot) continue;
    for (int n = min_steps; n <= params.max_steps; ++n) subs.push_back({lead, n, -kInf, {}});
  }

  BandedQp qp;
  double incumbent = kInf;
  std::vector<PlannedStep> best_steps;
  double open_bound = kInf;  // smallest lower bound of a node left unresolved
  bool timed_out = false;
  auto cutoff = [&] {
    return std::isfinite(incumbent) ? incumbent - std::max(1e-6, params.relative_gap * std::abs(incumbent)) : kInf;
  };
  auto out_of_time = [&] { return Clock::now() >= deadline; };

  auto try_leaf = [&](const SubProblem& sp, const std::vector<Assignment>& as, const std::vector<double>& v,
                      double cost) {
    std::vector<PlannedStep> steps = search.extract(sp, as, v);
    const std::string why = validate_plan_on(regions, problem, params, steps, 1e-6);
    if (!why.empty()) {
      open_bound = std::min(open_bound, cost);
      return;
    }
    if (cost < incumbent) {
      incumbent = cost;
      best_steps = std::move(steps);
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
    std::vector<Assignment> seed = search.seed_from(rest);
    const int n = static_cast<int>(seed.size());
    if (n >= params.min_steps && n <= params.max_steps) {
      for (SubProblem& sp : subs) {
        if (sp.lead != rest.front().foot || sp.n != n) continue;
        sp.seed = seed;
        if (search.build(sp, seed, qp) && qp.solve(kInf) == QpResult::kOptimal) {
          ++plan.nodes;
      plan.qp_iterations += qp.iterations();
          try_leaf(sp, seed, qp.solution(), qp.objective() + search.constant());
        }
      }
    }
  }

  // Root bounds order the sub-problems: the most promising number of steps first.
  for (SubProblem& sp : subs) {
    std::vector<Assignment> none(sp.n);
    if (!search.build(sp, none, qp)) {
      sp.root_bound = kInf;
      continue;
    }
    const QpResult res = qp.solve(kInf);
    ++plan.nodes;
      plan.qp_iterations += qp.iterations();
    sp.root_bound = res == QpResult::kOptimal ? qp.objective() + search.constant() : qp.lower_bound() + search.constant();
    if (res == QpResult::kInfeasible) sp.root_bound = kInf;
    if (out_of_time()) break;
  }
  std::vector<int> order(subs.size());
  for (size_t i = 0; i < subs.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return subs[a].root_bound < subs[b].root_bound; });

  // Best-first with dives: take the open node of smallest bound, then follow its best
  // child down to a leaf, leaving the siblings open. Dives find incumbents early; restarting
  // from the best bound keeps one bad early choice from trapping the search.
  auto worse = [](const Node& a, const Node& b) { return a.lower_bound > b.lower_bound; };
  std::vector<Node> open;
  for (int i : order)
    if (std::isfinite(subs[i].root_bound)) open.push_back({i, std::vector<Assignment>(subs[i].n), subs[i].root_bound});
  std::reverse(open.begin(), open.end());  // most promising sub-problem on top of the stack
  std::vector<Assignment> kids;
  // Until the first incumbent the open list is a stack (depth-first backtracking finds a
  // leaf); from then on a heap on the bound.
  bool heap = false;
  while (!open.empty() && !timed_out) {
    if (!heap && std::isfinite(incumbent)) {
      std::make_heap(open.begin(), open.end(), worse);
      heap = true;
    }
    if (heap) std::pop_heap(open.begin(), open.end(), worse);
    Node node = std::move(open.back());
    open.pop_back();
    if (!heap && node.lower_bound >= cutoff()) continue;
    if (node.lower_bound >= cutoff()) break;  // every other open node is worse still
    while (true) {
      if (out_of_time()) {
        timed_out = true;
        open_bound = std::min(open_bound, node.lower_bound);
        break;
      }
      const SubProblem& sp = subs[node.problem];
      if (!search.build(sp, node.assigned, qp)) break;
      const double c = search.constant();
      const QpResult res = qp.solve(cutoff() - c);
      ++plan.nodes;
      plan.qp_iterations += qp.iterations();
      if (res == QpResult::kInfeasible || res == QpResult::kCutoff) break;
      if (res == QpResult::kNotConverged) {
        if (qp.lower_bound() + c < cutoff()) open_bound = std::min(open_bound, qp.lower_bound() + c);
        break;
      }
      const double value = qp.objective() + c;
      if (value >= cutoff()) break;
      int k = 0;
      while (k < sp.n && node.assigned[k].region >= 0) ++k;
      if (k == sp.n) {
        try_leaf(sp, node.assigned, qp.solution(), value);
        break;
      }
      search.children(sp, node.assigned, k, qp.solution(), &kids);
      if (kids.empty()) break;
      for (size_t i = kids.size() - 1; i >= 1; --i) {
        Node sibling{node.problem, node.assigned, value};
        sibling.assigned[k] = kids[i];
        open.push_back(std::move(sibling));
        if (heap) std::push_heap(open.begin(), open.end(), worse);
      }
      node.assigned[k] = kids[0];
      node.lower_bound = value;
    }
  }
  if (timed_out)
    for (const Node& rest : open) open_bound = std::min(open_bound, rest.lower_bound);

  plan.cost = std::isfinite(incumbent) ? incumbent : 0.0;
  if (!goal_on_region) plan.message = plan.message.empty() ? "goal is on no walkable region" : "goal is on no walkable region; " + plan.message;
  if (!std::isfinite(incumbent)) {
    if (timed_out) return finish(PlanStatus::kTimeout, "deadline passed before a valid plan was found");
    if (std::isfinite(open_bound)) return finish(PlanStatus::kTimeout, "search incomplete (numerical trouble) and no valid plan found");
    return finish(PlanStatus::kInfeasible, "no plan reaches any region within the step limits");
  }
  plan.steps = best_steps;
  const double lb = std::min(open_bound, incumbent);
  plan.gap = std::max(0.0, (incumbent - lb) / std::max(1e-9, std::abs(incumbent)));
  const bool proven = !timed_out && plan.gap <= params.relative_gap;
  // A goal on a region must be reached; one on no region (a carrot ahead of the robot over
  // unmapped ground) is approached as closely as the regions allow.
  const PlannedStep& last = best_steps.back();
  const Eigen::Vector3d& other_foot =
      best_steps.size() >= 2 ? best_steps[best_steps.size() - 2].p_W
                             : (last.foot == Foot::kLeft ? problem.start_right.p_W : problem.start_left.p_W);
  const double miss_m = (0.5 * (last.p_W + other_foot) - problem.goal.p_W).head<2>().norm();
  if (goal_on_region && miss_m > params.goal_tolerance_m) {
    std::ostringstream why;
    why.precision(3);
    why << "goal not reached: the best plan found ends " << miss_m << " m from it";
    if (proven) return finish(PlanStatus::kInfeasible, why.str() + " (proven: no plan within max_steps reaches it)");
    return finish(PlanStatus::kTimeout, why.str() + " when the deadline passed");
  }
  return finish(proven ? PlanStatus::kOptimal : PlanStatus::kFeasible, "");
}

}  // namespace foothold::footstep_planner
