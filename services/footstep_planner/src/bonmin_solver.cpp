// Bonmin on the fast path's mixed-integer model, written out as one MIQP per parity of the
// last foot (a plan ending on the left foot and one ending on the right: the trim binaries
// remove steps from the front, so the last slot's foot is fixed in each).
//
// Slots j = 1..N (N = max_steps), slot N the last step; slot 0 is the start pose of the
// foot that does not move first. Per slot: x, y, z, yaw, c, s (continuous), t (trimmed),
// H_r (region r), S_k (yaw sector k). Monotone trims t_1 >= ... >= t_N = 0 leave a
// trimmed slot at its foot's start pose with the exact (cos, sin) of the start yaw, so the
// first step taken moves from the other start foot exactly as the fast path's step 1 does.
// Per untrimmed slot, as in planner.cpp: the chord of the chosen sector for (c, s); every
// sole corner inside the region's half-planes tightened by e·|corner|; z on its plane; the
// reach set (the lens of two discs, or the four-disc rounded box, as inscribed polygons,
// tightened by e·|disc centre| unless the previous foot is a start foot); step height and
// yaw change limits.
//
// Formulation. Regions and sectors are disjunctions written in their convex-hull form
// (each choice gets its own share of the pose, zero unless chosen), which on the 2 x 2
// stepping stones halved Bonmin's time against one big-M row per region row even with a
// tight M per row. The rows a trimmed slot switches off (reach, step height, yaw change)
// are big-M rows whose M is the row's maximum over the variable bounds, and those bounds
// come from the region graph: a slot has binaries only for the regions one step from the
// previous slot's (or from the start foot beside it), and consecutive regions and sectors
// are linked by "this choice needs a compatible predecessor" rows. The cost is planner.cpp's,
// with each square in its own epigraph, and the relative term of a trimmed slot cancelled
// by a linear term in t (its value between the two start poses is a constant).
#include "foothold/footstep_planner/bonmin_solver.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "internal.hpp"
#include "mi_model.hpp"

#include <BonBonminSetup.hpp>
#include <BonCbc.hpp>
#include <BonTMINLP.hpp>

#include "foothold/common/log.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace foothold::footstep_planner {
namespace {

const double kInf = std::numeric_limits<double>::infinity();
using Clock = std::chrono::steady_clock;

struct Term {
  int var;
  double coef;
};

/// Affine form Σ coef·x[var] + constant, duplicates merged.
struct Form {
  std::vector<Term> terms;
  double constant = 0.0;
  void add(int var, double coef) {
    if (coef == 0.0) return;
    for (Term& t : terms)
      if (t.var == var) {
        t.coef += coef;
        return;
      }
    terms.push_back({var, coef});
  }
};

/// Mixed-integer QP in epigraph form: lo <= A x <= hi, w (a·x + b)² <= e for each square
/// term, minimise constant + linear·x (which carries the e's). Separate epigraphs let Bonmin's
/// outer approximation cut each term on its own, and tangent rows added up front give its
/// first MILP a tight picture of the cost: with one cut on the summed quadratic Cbc wandered
/// through thousands of nodes per OA iteration.
struct Miqp {
  std::vector<double> lo, hi, linear;
  std::vector<char> binary, nonlinear, epigraph;
  struct Row {
    std::vector<Term> terms;
    double lo, hi;
    bool cost_only = false;  // a tangent of a cost term: no bearing on the plan's validity
  };
  std::vector<Row> rows;
  struct Square {
    Form f;
    double w;
    int epi;  // the variable e >= w f²
  };
  std::vector<Square> squares;
  double constant = 0.0;

  int add_var(double l, double h, bool is_binary) {
    lo.push_back(l);
    hi.push_back(h);
    linear.push_back(0.0);
    binary.push_back(is_binary);
    nonlinear.push_back(false);
    epigraph.push_back(false);
    return static_cast<int>(lo.size()) - 1;
  }
  double max_over_box(const Form& f) const {
    double m = f.constant;
    for (const Term& t : f.terms) m += t.coef * (t.coef > 0 ? hi[t.var] : lo[t.var]);
    return m;
  }
  /// f <= 0.
  void add_le(const Form& f) {
    if (max_over_box(f) <= 1e-12) return;  // holds everywhere in the box
    rows.push_back({f.terms, -kInf, -f.constant});
  }
  /// f <= 0 whenever binary b == value; M is f's maximum over the box.
  void add_le_if(const Form& f, int b, int value) {
    if (lo[b] == hi[b]) {
      if (lo[b] == value) add_le(f);
      return;
    }
    const double m = max_over_box(f);
    if (m <= 1e-12) return;
    Row row{f.terms, -kInf, -f.constant};
    if (value == 1) {  // f <= M (1 - b)
      row.terms.push_back({b, m});
      row.hi += m;
    } else {  // f <= M b
      row.terms.push_back({b, -m});
    }
    rows.push_back(std::move(row));
  }
  double min_over_box(const Form& f) const {
    double m = f.constant;
    for (const Term& t : f.terms) m += t.coef * (t.coef > 0 ? lo[t.var] : hi[t.var]);
    return m;
  }
  /// Adds w f² to the cost. Call after every variable in f has its final bounds.
  void add_square(const Form& f, double w) {
    if (w == 0.0) return;
    const double r_lo = min_over_box(f), r_hi = max_over_box(f);
    const double r_max = std::max(std::abs(r_lo), std::abs(r_hi));
    const int e = add_var(0.0, w * r_max * r_max, false);
    linear[e] = 1.0;
    epigraph[e] = true;
    squares.push_back({f, w, e});
    for (const Term& t : f.terms) nonlinear[t.var] = true;
    // Tangents w (2 r0 r - r0²) <= e, denser near zero where optimal residuals lie.
    for (double r0 : {-1.0, -0.3, -0.1, -0.03, -0.01, 0.01, 0.03, 0.1, 0.3, 1.0}) {
      if (r0 < r_lo || r0 > r_hi) continue;
      Row row{{}, -kInf, w * r0 * r0 - 2.0 * w * r0 * f.constant, true};
      for (const Term& t : f.terms) row.terms.push_back({t.var, 2.0 * w * r0 * t.coef});
      row.terms.push_back({e, -1.0});
      rows.push_back(std::move(row));
    }
  }
  double residual(const Square& sq, const double* x) const {
    double r = sq.f.constant;
    for (const Term& t : sq.f.terms) r += t.coef * x[t.var];
    return r;
  }
  /// The linear objective Bonmin minimises.
  double objective(const double* x) const {
    double v = constant;
    for (size_t i = 0; i < linear.size(); ++i) v += linear[i] * x[i];
    return v;
  }
  /// The model's cost at x: every epigraph variable replaced by its square.
  double cost(const double* x) const {
    double v = objective(x);
    for (const Square& sq : squares) {
      const double r = residual(sq, x);
      v += sq.w * r * r - x[sq.epi];
    }
    return v;
  }
  /// Worst violation of the rows and bounds that define a plan (the cost's epigraphs aside).
  double max_violation(const double* x) const {
    double worst = 0.0;
    for (size_t i = 0; i < lo.size(); ++i)
      if (!epigraph[i]) worst = std::max({worst, lo[i] - x[i], x[i] - hi[i]});
    for (const Row& r : rows) {
      if (r.cost_only) continue;
      double v = 0.0;
      for (const Term& t : r.terms) v += t.coef * x[t.var];
      worst = std::max({worst, r.lo - v, v - r.hi});
    }
    return worst;
  }
};

/// The model of one parity, and how to read a plan out of its solution.
class ParityModel {
 public:
  struct Slot {
    Foot foot = Foot::kLeft;
    int x = -1, y = -1, z = -1, yaw = -1, c = -1, s = -1, t = -1;
    std::vector<std::pair<int, int>> regions;  // (region, binary)
    std::vector<std::pair<int, int>> sectors;  // (sector, binary)
    std::vector<int> sector_yaw;               // the yaw's share in each sector (0 unless chosen)
    double ylo = 0.0, yhi = 0.0;               // yaw range when the slot is not trimmed
  };

  /// Returns false (with `why`) when this parity cannot hold a plan at all.
  bool build(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
             const mi::Geometry& g, int min_steps, Foot last_foot, std::string* why) {
    const int n = params.max_steps;
    slots_.assign(n + 1, Slot());
    for (int j = 0; j <= n; ++j) slots_[j].foot = ((n - j) % 2 == 0) ? last_foot : other(last_foot);
    const int max_trims = n - min_steps;
    // With the first foot prescribed, the number of trims has a fixed parity.
    int trim_parity = -1;
    if (problem.first_foot) trim_parity = slots_[1].foot == *problem.first_foot ? 0 : 1;
    if (trim_parity == 1 && max_trims < 1) {
      *why = "the first foot cannot lead";
      return false;
    }
    auto trimmable = [&](int j) { return j <= max_trims; };
    // Region graph, as the fast path's reachability test: foot-centre boxes within one
    // step's reach and step height.
    const int nr = static_cast<int>(regions.size());
    auto one_step = [&](int a, int b) {
      return mi::box_distance(regions[a], regions[b]) <= g.reach_max + 1e-9 &&
             regions[b].z_min - regions[a].z_max <= params.max_step_up_m &&
             regions[a].z_min - regions[b].z_max <= params.max_step_down_m;
    };
    auto from_start = [&](Foot f, int r) {
      const Eigen::Vector3d& p = g.start_of(f).p_W;
      const Region& c = regions[r];
      const double dx = std::max({0.0, c.lo_xy.x() - p.x(), p.x() - c.hi_xy.x()});
      const double dy = std::max({0.0, c.lo_xy.y() - p.y(), p.y() - c.hi_xy.y()});
      return std::hypot(dx, dy) <= g.reach_max + 1e-9 && c.z_min - p.z() <= params.max_step_up_m &&
             p.z() - c.z_max <= params.max_step_down_m;
    };
    std::vector<char> reach_prev(nr, 0);

    for (int j = 1; j <= n; ++j) {
      Slot& sl = slots_[j];
      const FootPose& st = g.start_of(sl.foot);
      // Regions this slot can reach: one step from the previous slot's regions, or from the
      // start foot the previous slot stands on while trimmed.
      std::vector<int> cand;
      std::vector<char> reach(nr, 0);
      for (int r = 0; r < nr; ++r) {
        bool ok = (j == 1 || trimmable(j - 1)) && from_start(slots_[j - 1].foot, r);
        for (int q = 0; q < nr && !ok && j > 1; ++q) ok = reach_prev[q] && one_step(q, r);
        if (ok) {
          reach[r] = 1;
          cand.push_back(r);
        }
      }
      reach_prev = reach;
      if (cand.empty() && !trimmable(j)) {
        std::ostringstream s;
        s << "no region within reach of step slot " << j;
        *why = s.str();
        return false;
      }
      Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
      double zlo = kInf, zhi = -kInf;
      for (int r : cand) {
        lo = lo.cwiseMin(regions[r].lo_xy);
        hi = hi.cwiseMax(regions[r].hi_xy);
        zlo = std::min(zlo, regions[r].z_min);
        zhi = std::max(zhi, regions[r].z_max);
      }
      if (trimmable(j)) {
        lo = lo.cwiseMin(st.p_W.head<2>());
        hi = hi.cwiseMax(st.p_W.head<2>());
        zlo = std::min(zlo, st.p_W.z());
        zhi = std::max(zhi, st.p_W.z());
      }
      // ...and it stands within j reaches of a start foot.
      const double r_j = j * g.reach_max;
      const Eigen::Vector2d smin = g.start[0].p_W.head<2>().cwiseMin(g.start[1].p_W.head<2>());
      const Eigen::Vector2d smax = g.start[0].p_W.head<2>().cwiseMax(g.start[1].p_W.head<2>());
      lo = lo.cwiseMax((smin.array() - r_j).matrix());
      hi = hi.cwiseMin((smax.array() + r_j).matrix());
      // Yaw after the moves since the last trimmed slot k (its foot's start yaw).
      double ylo = kInf, yhi = -kInf;
      for (int k = 0; k < j; ++k) {
        if (k > 0 && !trimmable(k)) break;
        double a = g.start_of(slots_[k].foot).yaw_rad, b = a;
        for (int i = k + 1; i <= j; ++i) {
          double dmin, dmax;
          g.yaw_limits(slots_[i].foot, &dmin, &dmax);
          a += dmin;
          b += dmax;
        }
        ylo = std::min(ylo, a);
        yhi = std::max(yhi, b);
      }
      double tylo = ylo, tyhi = yhi;
      std::vector<int> sectors;
      double clo = kInf, chi = -kInf, slo = kInf, shi = -kInf;
      for (int k = g.sector_of(ylo); k <= g.sector_of(yhi); ++k) {
        if (g.sector_hi(k) < ylo || g.sector_lo(k) > yhi) continue;
        sectors.push_back(k);
        double gc, c0, gs, s0;
        g.chord(k, &gc, &c0, &gs, &s0);
        for (double th : {std::max(ylo, g.sector_lo(k)), std::min(yhi, g.sector_hi(k))}) {
          clo = std::min(clo, gc * th + c0);
          chi = std::max(chi, gc * th + c0);
          slo = std::min(slo, gs * th + s0);
          shi = std::max(shi, gs * th + s0);
        }
      }
      if (trimmable(j)) {
        tylo = std::min(tylo, st.yaw_rad);
        tyhi = std::max(tyhi, st.yaw_rad);
        clo = std::min(clo, std::cos(st.yaw_rad));
        chi = std::max(chi, std::cos(st.yaw_rad));
        slo = std::min(slo, std::sin(st.yaw_rad));
        shi = std::max(shi, std::sin(st.yaw_rad));
      }
      sl.x = m_.add_var(lo.x(), hi.x(), false);
      sl.y = m_.add_var(lo.y(), hi.y(), false);
      sl.z = m_.add_var(zlo, zhi, false);
      sl.yaw = m_.add_var(tylo, tyhi, false);
      sl.c = m_.add_var(clo, chi, false);
      sl.s = m_.add_var(slo, shi, false);
      const bool forced = trim_parity == 1 && j == 1;
      sl.t = m_.add_var(forced ? 1.0 : 0.0, trimmable(j) ? 1.0 : 0.0, true);
      for (int r : cand) sl.regions.push_back({r, m_.add_var(0.0, 1.0, true)});
      sl.ylo = ylo;
      sl.yhi = yhi;
      for (int k : sectors) {
        sl.sectors.push_back({k, m_.add_var(0.0, 1.0, true)});
        const double a = std::max(ylo, g.sector_lo(k)), b = std::min(yhi, g.sector_hi(k));
        sl.sector_yaw.push_back(m_.add_var(std::min(0.0, a), std::max(0.0, b), false));
      }
    }

    // Trims: monotone, in pairs when the first foot is prescribed.
    for (int j = 1; j < n; ++j) {
      Form f;
      f.add(slots_[j + 1].t, 1);
      f.add(slots_[j].t, -1);
      m_.add_le(f);
    }
    if (trim_parity >= 0) {
      for (int j = trim_parity + 1; j + 1 <= n; j += 2) {
        Form f;
        f.add(slots_[j].t, 1);
        f.add(slots_[j + 1].t, -1);
        m_.rows.push_back({f.terms, 0.0, 0.0});
      }
    }

    for (int j = 1; j <= n; ++j) {
      const Slot& sl = slots_[j];
      const FootPose& st = g.start_of(sl.foot);
      // One region and one sector each, unless trimmed.
      for (const auto* list : {&sl.regions, &sl.sectors}) {
        Miqp::Row row{{{sl.t, 1.0}}, 1.0, 1.0};
        for (const auto& [idx, var] : *list) row.terms.push_back({var, 1.0});
        m_.rows.push_back(std::move(row));
      }
      if (j >= 2) {
        // A region (sector) only follows one a step can reach from (turn to): redundant for
        // integral points, much tighter for the relaxations.
        const Slot& pv = slots_[j - 1];
        const Foot stance = pv.foot;
        for (const auto& [r, var] : sl.regions) {
          Miqp::Row row{{{var, 1.0}}, -kInf, 0.0};
          for (const auto& [q, qvar] : pv.regions)
            if (one_step(q, r)) row.terms.push_back({qvar, -1.0});
          if (m_.hi[pv.t] > 0 && from_start(stance, r)) row.terms.push_back({pv.t, -1.0});
          m_.rows.push_back(std::move(row));
        }
        double dmin, dmax;
        g.yaw_limits(sl.foot, &dmin, &dmax);
        for (const auto& [k, var] : sl.sectors) {
          Miqp::Row row{{{var, 1.0}}, -kInf, 0.0};
          for (const auto& [q, qvar] : pv.sectors)
            if (g.sector_lo(q) + dmin <= g.sector_hi(k) && g.sector_hi(q) + dmax >= g.sector_lo(k))
              row.terms.push_back({qvar, -1.0});
          const double y0 = g.start_of(stance).yaw_rad;
          if (m_.hi[pv.t] > 0 && y0 + dmin <= g.sector_hi(k) && y0 + dmax >= g.sector_lo(k))
            row.terms.push_back({pv.t, -1.0});
          m_.rows.push_back(std::move(row));
        }
      }
      // Yaw and its chords as a multiple choice over the sectors (and the trimmed start
      // pose): yaw = Σ u_k + yaw_start t, u_k in [lo_k, hi_k]·S_k, c = Σ (gc_k u_k + c0_k S_k)
      // + cos(yaw_start) t, likewise s. Its relaxation is the convex hull of the piecewise
      // linear chords, where big-M rows per sector were far weaker.
      {
        Miqp::Row ryaw{{{sl.yaw, 1.0}}, 0.0, 0.0}, rc{{{sl.c, 1.0}}, 0.0, 0.0}, rs{{{sl.s, 1.0}}, 0.0, 0.0};
        if (m_.hi[sl.t] > 0) {
          ryaw.terms.push_back({sl.t, -st.yaw_rad});
          rc.terms.push_back({sl.t, -std::cos(st.yaw_rad)});
          rs.terms.push_back({sl.t, -std::sin(st.yaw_rad)});
        }
        for (size_t q = 0; q < sl.sectors.size(); ++q) {
          const auto [k, var] = sl.sectors[q];
          const int u = sl.sector_yaw[q];
          double gc, c0, gs, s0;
          g.chord(k, &gc, &c0, &gs, &s0);
          ryaw.terms.push_back({u, -1.0});
          rc.terms.push_back({u, -gc});
          rc.terms.push_back({var, -c0});
          rs.terms.push_back({u, -gs});
          rs.terms.push_back({var, -s0});
          const double a = std::max(sl.ylo, g.sector_lo(k)), b = std::min(sl.yhi, g.sector_hi(k));
          m_.rows.push_back({{{u, 1.0}, {var, -b}}, -kInf, 0.0});
          m_.rows.push_back({{{u, -1.0}, {var, a}}, -kInf, 0.0});
        }
        m_.rows.push_back(std::move(ryaw));
        m_.rows.push_back(std::move(rc));
        m_.rows.push_back(std::move(rs));
      }
      {
        // Each region's share of the foot pose, zero unless chosen: x = Σ x_r + x_start t,
        // likewise y, c, s, and z = Σ (plane_r(x_r, y_r) scaled by H_r) + z_start t. The
        // containment rows hold on the shares, which makes their relaxation the convex hull
        // of the union of the regions' feasible sets (given the c, s box), where a big-M row
        // per region leaves most of each region's bounding box feasible.
        Miqp::Row lx{{{sl.x, 1.0}}, 0.0, 0.0}, ly{{{sl.y, 1.0}}, 0.0, 0.0}, lz{{{sl.z, 1.0}}, 0.0, 0.0};
        Miqp::Row lc{{{sl.c, 1.0}}, 0.0, 0.0}, ls{{{sl.s, 1.0}}, 0.0, 0.0};
        if (m_.hi[sl.t] > 0) {
          lx.terms.push_back({sl.t, -st.p_W.x()});
          ly.terms.push_back({sl.t, -st.p_W.y()});
          lz.terms.push_back({sl.t, -st.p_W.z()});
          lc.terms.push_back({sl.t, -std::cos(st.yaw_rad)});
          ls.terms.push_back({sl.t, -std::sin(st.yaw_rad)});
        }
        for (const auto& [r, var] : sl.regions) {
          const Region& reg = regions[r];
          const double bx[2] = {std::max(reg.lo_xy.x(), m_.lo[sl.x]), std::min(reg.hi_xy.x(), m_.hi[sl.x])};
          const double by[2] = {std::max(reg.lo_xy.y(), m_.lo[sl.y]), std::min(reg.hi_xy.y(), m_.hi[sl.y])};
          const double bc[2] = {m_.lo[sl.c], m_.hi[sl.c]}, bs[2] = {m_.lo[sl.s], m_.hi[sl.s]};
          int share[4];
          const double* box[4] = {bx, by, bc, bs};
          for (int q = 0; q < 4; ++q) {
            share[q] = m_.add_var(std::min(0.0, box[q][0]), std::max(0.0, box[q][1]), false);
            m_.rows.push_back({{{share[q], 1.0}, {var, -box[q][1]}}, -kInf, 0.0});
            m_.rows.push_back({{{share[q], -1.0}, {var, box[q][0]}}, -kInf, 0.0});
          }
          for (size_t ed = 0; ed < reg.normals_xy.size(); ++ed) {
            const Eigen::Vector2d& nv = reg.normals_xy[ed];
            for (const Eigen::Vector2d& k : g.corner) {
              m_.rows.push_back({{{share[0], nv.x()},
                                  {share[1], nv.y()},
                                  {share[2], nv.x() * k.x() + nv.y() * k.y()},
                                  {share[3], -nv.x() * k.y() + nv.y() * k.x()},
                                  {var, -(reg.offsets[ed] - g.e * k.norm())}},
                                 -kInf,
                                 0.0});
            }
          }
          const double nz = reg.plane_W[2];
          lx.terms.push_back({share[0], -1.0});
          ly.terms.push_back({share[1], -1.0});
          lc.terms.push_back({share[2], -1.0});
          ls.terms.push_back({share[3], -1.0});
          lz.terms.push_back({share[0], reg.plane_W[0] / nz});
          lz.terms.push_back({share[1], reg.plane_W[1] / nz});
          lz.terms.push_back({var, reg.plane_W[3] / nz});
        }
        for (Miqp::Row* row : {&lx, &ly, &lz, &lc, &ls}) m_.rows.push_back(std::move(*row));
      }

      // Step j from the previous slot (slot 0: the start foot that stays).
      const double sigma = side_sign(sl.foot);
      const Slot& pv = slots_[j - 1];
      const FootPose& p0 = g.start_of(slots_[0].foot);
      auto prev = [&](Form& f, int quantity, double coef) {
        if (j == 1) {
          const double v[6] = {p0.p_W.x(), p0.p_W.y(), p0.p_W.z(), p0.yaw_rad, std::cos(p0.yaw_rad),
                               std::sin(p0.yaw_rad)};
          f.constant += coef * v[quantity];
        } else {
          const int vars[6] = {pv.x, pv.y, pv.z, pv.yaw, pv.c, pv.s};
          f.add(vars[quantity], coef);
        }
      };
      enum { X = 0, Y, Z, YAW, C, S };
      for (const mi::Geometry::Disc& disc : g.discs) {
        const Eigen::Vector2d o(disc.c.x(), sigma * disc.c.y());
        const double cos_half = std::cos(M_PI / disc.sides);
        const double tighten = g.e * o.norm() * cos_half;
        for (int m = 0; m < disc.sides; ++m) {
          const double phi = 2 * M_PI * m / disc.sides;
          const double nx = std::cos(phi), ny = std::sin(phi);
          Form f;
          f.add(sl.x, nx);
          f.add(sl.y, ny);
          prev(f, X, -nx);
          prev(f, Y, -ny);
          prev(f, C, -(nx * o.x() + ny * o.y()));
          prev(f, S, -(-nx * o.y() + ny * o.x()));
          if (j == 1) {
            f.constant -= disc.r * cos_half;
          } else {  // chord error of the previous foot's rotation, none when it is a start foot
            f.constant -= disc.r * cos_half - tighten;
            f.add(pv.t, -tighten);
          }
          m_.add_le_if(f, sl.t, 0);
        }
      }
      {
        Form up;
        up.add(sl.z, 1);
        prev(up, Z, -1);
        Form down = up;
        for (Term& t : down.terms) t.coef = -t.coef;
        down.constant = -down.constant;
        up.constant -= params.max_step_up_m;
        down.constant -= params.max_step_down_m;
        m_.add_le_if(up, sl.t, 0);
        m_.add_le_if(down, sl.t, 0);
        double dmin, dmax;
        g.yaw_limits(sl.foot, &dmin, &dmax);
        Form dy;
        dy.add(sl.yaw, 1);
        prev(dy, YAW, -1);
        Form dyn = dy;
        for (Term& t : dyn.terms) t.coef = -t.coef;
        dyn.constant = -dyn.constant;
        dy.constant -= dmax;
        dyn.constant += dmin;
        m_.add_le_if(dy, sl.t, 0);
        m_.add_le_if(dyn, sl.t, 0);
      }

      // Cost relative to the previous foot's nominal placement.
      const bool final_step = j == n;
      const double* wt = final_step ? params.final_relative_weights : params.relative_weights;
      const Eigen::Vector2d nom(final_step ? 0.0 : params.nominal_forward_m, sigma * params.nominal_width_m);
      Form rx, ry, rz, ryaw;
      rx.add(sl.x, 1);
      prev(rx, X, -1);
      prev(rx, C, -nom.x());
      prev(rx, S, nom.y());
      ry.add(sl.y, 1);
      prev(ry, Y, -1);
      prev(ry, S, -nom.x());
      prev(ry, C, -nom.y());
      rz.add(sl.z, 1);
      prev(rz, Z, -1);
      ryaw.add(sl.yaw, 1);
      prev(ryaw, YAW, -1);
      m_.add_square(rx, wt[0]);
      m_.add_square(ry, wt[1]);
      m_.add_square(rz, wt[2]);
      m_.add_square(ryaw, wt[5]);
      if (m_.hi[sl.t] > 0) {
        // A trimmed slot and its predecessor sit on the two start poses: cancel that term.
        const FootPose& a = st;
        const FootPose& b = g.start_of(slots_[j - 1].foot);
        const double cb = std::cos(b.yaw_rad), sb = std::sin(b.yaw_rad);
        const double ex = a.p_W.x() - b.p_W.x() - (cb * nom.x() - sb * nom.y());
        const double ey = a.p_W.y() - b.p_W.y() - (sb * nom.x() + cb * nom.y());
        const double ez = a.p_W.z() - b.p_W.z(), eyaw = a.yaw_rad - b.yaw_rad;
        m_.linear[sl.t] -= wt[0] * ex * ex + wt[1] * ey * ey + wt[2] * ez * ez + wt[5] * eyaw * eyaw;
      }
      m_.constant += params.step_cost;
      m_.linear[sl.t] -= params.step_cost;
    }
    // Goal terms on the last two feet (slot 0 is a constant).
    for (int j = std::max(0, n - 1); j <= n; ++j) {
      const Eigen::Vector2d target = g.goal_foot(slots_[j].foot);
      if (j == 0) {
        const FootPose& p0 = g.start_of(slots_[0].foot);
        const double dx = p0.p_W.x() - target.x(), dy = p0.p_W.y() - target.y(), dyaw = p0.yaw_rad - g.goal_yaw;
        m_.constant += params.goal_weights[0] * dx * dx + params.goal_weights[1] * dy * dy +
                       params.goal_weights[5] * dyaw * dyaw;
        continue;
      }
      Form gx, gy, gyaw;
      gx.add(slots_[j].x, 1);
      gx.constant = -target.x();
      gy.add(slots_[j].y, 1);
      gy.constant = -target.y();
      gyaw.add(slots_[j].yaw, 1);
      gyaw.constant = -g.goal_yaw;
      m_.add_square(gx, params.goal_weights[0]);
      m_.add_square(gy, params.goal_weights[1]);
      m_.add_square(gyaw, params.goal_weights[5]);
    }
    return true;
  }

  const Miqp& miqp() const { return m_; }

  /// Steps of an integral solution (binaries rounded). Yaw changes are clamped to their
  /// limits: the solvers' tolerance (~1e-8 rad) exceeds validate_plan's 1e-9.
  std::vector<PlannedStep> extract(const double* x, const std::vector<Region>& regions, const mi::Geometry& g) const {
    std::vector<PlannedStep> steps;
    double prev_yaw = 0.0;
    for (size_t j = 1; j < slots_.size(); ++j) {
      const Slot& sl = slots_[j];
      if (x[sl.t] > 0.5) continue;
      if (steps.empty()) prev_yaw = g.start_of(slots_[j - 1].foot).yaw_rad;
      double dmin, dmax;
      g.yaw_limits(sl.foot, &dmin, &dmax);
      const double yaw = std::clamp(x[sl.yaw], prev_yaw + dmin, prev_yaw + dmax);
      if (std::abs(yaw - x[sl.yaw]) > 1e-6) return {};
      prev_yaw = yaw;
      int best = -1;
      double best_v = -1.0;
      for (const auto& [r, var] : sl.regions)
        if (x[var] > best_v) {
          best_v = x[var];
          best = r;
        }
      if (best < 0) return {};
      const Region& reg = regions[best];
      PlannedStep st;
      st.foot = sl.foot;
      st.p_W = Eigen::Vector3d(x[sl.x], x[sl.y], reg.height(x[sl.x], x[sl.y]));
      st.rpy_rad = foot_rpy(reg.plane_W.head<3>(), wrap_pi(yaw));
      st.region_id = reg.id;
      st.region_index = reg.index;
      steps.push_back(st);
    }
    return steps;
  }

  bool integral(const double* x) const {
    for (size_t i = 0; i < m_.binary.size(); ++i)
      if (m_.binary[i] && std::abs(x[i] - std::round(x[i])) > 1e-5) return false;
    return true;
  }

  /// A start point: every foot at its start pose, nothing trimmed.
  void start_point(double* x) const {
    for (size_t i = 0; i < m_.lo.size(); ++i) x[i] = std::clamp(0.0, m_.lo[i], m_.hi[i]);
  }

 private:
  Miqp m_;
  std::vector<Slot> slots_;
};

/// The best point of a solve that passed both the model's rows and validate_plan.
struct Incumbent {
  double cost = kInf;
  double accept_below = kInf;  // BonminOptions::upper_bound
  std::vector<PlannedStep> steps;
  std::string last_rejection;
};

class FootstepTminlp : public Bonmin::TMINLP {
 public:
  FootstepTminlp(const ParityModel& model, const Problem& problem, const PlannerParams& params,
                 const std::vector<Region>& regions, const mi::Geometry& g, Incumbent* incumbent)
      : model_(model), m_(model.miqp()), problem_(problem), params_(params), regions_(regions), g_(g),
        incumbent_(incumbent) {
    std::map<std::pair<int, int>, int> index;
    for (const auto& sq : m_.squares) {
      std::vector<int> pos;
      for (const Term& a : sq.f.terms)
        for (const Term& b : sq.f.terms) {
          if (a.var < b.var) continue;
          auto [it, inserted] = index.insert({{a.var, b.var}, static_cast<int>(index.size())});
          pos.push_back(it->second);
        }
      hess_pos_.push_back(std::move(pos));
    }
    hess_.resize(index.size());
    for (const auto& [ij, k] : index) hess_[k] = ij;
    for (const auto& row : m_.rows) nnz_jac_ += static_cast<int>(row.terms.size());
    for (const auto& sq : m_.squares) nnz_jac_ += static_cast<int>(sq.f.terms.size()) + 1;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    Ipopt::TNLP::IndexStyleEnum& index_style) override {
    n = static_cast<Ipopt::Index>(m_.lo.size());
    m = static_cast<Ipopt::Index>(m_.rows.size() + m_.squares.size());
    nnz_jac_g = nnz_jac_;
    nnz_h_lag = static_cast<Ipopt::Index>(hess_.size());
    index_style = Ipopt::TNLP::C_STYLE;
    return true;
  }
  bool get_variables_types(Ipopt::Index n, VariableType* types) override {
    for (Ipopt::Index i = 0; i < n; ++i) types[i] = m_.binary[i] ? BINARY : CONTINUOUS;
    return true;
  }
  bool get_variables_linearity(Ipopt::Index n, Ipopt::TNLP::LinearityType* types) override {
    for (Ipopt::Index i = 0; i < n; ++i) types[i] = m_.nonlinear[i] ? Ipopt::TNLP::NON_LINEAR : Ipopt::TNLP::LINEAR;
    return true;
  }
  bool get_constraints_linearity(Ipopt::Index m, Ipopt::TNLP::LinearityType* types) override {
    for (Ipopt::Index i = 0; i < m; ++i)
      types[i] = i < static_cast<Ipopt::Index>(m_.rows.size()) ? Ipopt::TNLP::LINEAR : Ipopt::TNLP::NON_LINEAR;
    return true;
  }
  bool hasLinearObjective() override { return true; }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = m_.lo[i];
      x_u[i] = m_.hi[i];
    }
    const Ipopt::Index lin = static_cast<Ipopt::Index>(m_.rows.size());
    for (Ipopt::Index i = 0; i < m; ++i) {
      if (i >= lin) {  // w r² - e <= 0
        g_l[i] = -1e20;
        g_u[i] = 0.0;
        continue;
      }
      g_l[i] = std::isfinite(m_.rows[i].lo) ? m_.rows[i].lo : -1e20;
      g_u[i] = std::isfinite(m_.rows[i].hi) ? m_.rows[i].hi : 1e20;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (init_x) model_.start_point(x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    obj = m_.objective(x);
    consider(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number* grad) override {
    for (Ipopt::Index i = 0; i < n; ++i) grad[i] = m_.linear[i];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    size_t i = 0;
    for (; i < m_.rows.size(); ++i) {
      double v = 0.0;
      for (const Term& t : m_.rows[i].terms) v += t.coef * x[t.var];
      g[i] = v;
    }
    for (const auto& sq : m_.squares) {
      const double r = m_.residual(sq, x);
      g[i++] = sq.w * r * r - x[sq.epi];
    }
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    int k = 0;
    size_t i = 0;
    for (; i < m_.rows.size(); ++i)
      for (const Term& t : m_.rows[i].terms) {
        if (values) values[k] = t.coef;
        else {
          rows[k] = static_cast<Ipopt::Index>(i);
          cols[k] = t.var;
        }
        ++k;
      }
    for (const auto& sq : m_.squares) {
      const double r = values ? m_.residual(sq, x) : 0.0;
      for (const Term& t : sq.f.terms) {
        if (values) values[k] = 2.0 * sq.w * r * t.coef;
        else {
          rows[k] = static_cast<Ipopt::Index>(i);
          cols[k] = t.var;
        }
        ++k;
      }
      if (values) values[k] = -1.0;
      else {
        rows[k] = static_cast<Ipopt::Index>(i);
        cols[k] = sq.epi;
      }
      ++k;
      ++i;
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number, Ipopt::Index, const Ipopt::Number* lambda,
              bool, Ipopt::Index, Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!values) {
      for (size_t k = 0; k < hess_.size(); ++k) {
        rows[k] = hess_[k].first;
        cols[k] = hess_[k].second;
      }
      return true;
    }
    std::fill(values, values + hess_.size(), 0.0);
    const size_t lin = m_.rows.size();
    for (size_t q = 0; q < m_.squares.size(); ++q) {
      const auto& sq = m_.squares[q];
      const double scale = 2.0 * sq.w * lambda[lin + q];
      size_t p = 0;
      for (const Term& a : sq.f.terms)
        for (const Term& b : sq.f.terms)
          if (a.var >= b.var) values[hess_pos_[q][p++]] += scale * a.coef * b.coef;
    }
    return true;
  }
  void finalize_solution(TMINLP::SolverReturn, Ipopt::Index, const Ipopt::Number* x, Ipopt::Number) override {
    if (x) consider(x);
  }
  const BranchingInfo* branchingInfo() const override { return nullptr; }
  const SosInfo* sosConstraints() const override { return nullptr; }

  /// Records x when it is integral, satisfies the model and passes validate_plan: at its
  /// time limit B-OA may end without returning a solution it has found.
  void consider(const double* x) {
    if (!model_.integral(x)) return;
    const double obj = m_.cost(x);
    if (obj >= std::min(incumbent_->cost, incumbent_->accept_below)) return;
    const double viol = m_.max_violation(x);
    if (viol > 1e-6) return;
    std::vector<PlannedStep> steps = model_.extract(x, regions_, g_);
    const std::string why = steps.empty() ? "no steps" : validate_plan_on(regions_, problem_, params_, steps, 1e-6);
    if (!why.empty()) {
      incumbent_->last_rejection = why;
      return;
    }
    incumbent_->cost = obj;
    incumbent_->steps = std::move(steps);
  }

 private:
  const ParityModel& model_;
  const Miqp& m_;
  const Problem& problem_;
  const PlannerParams& params_;
  const std::vector<Region>& regions_;
  const mi::Geometry& g_;
  Incumbent* incumbent_;
  std::vector<std::pair<int, int>> hess_;
  std::vector<std::vector<int>> hess_pos_;  // per square: Hessian slots of its term pairs
  int nnz_jac_ = 0;
};

struct ParityOutcome {
  bool proven = false;     // optimal or infeasible, as far as Bonmin can tell
  double bound = -kInf;    // lower bound on this parity's cost
  long nodes = 0;
  std::string note;
};

ParityOutcome solve_parity(const ParityModel& model, const Problem& problem, const PlannerParams& params,
                           const std::vector<Region>& regions, const mi::Geometry& g, const BonminOptions& options,
                           double time_limit_s, Incumbent* incumbent) {
  ParityOutcome out;
  Ipopt::SmartPtr<FootstepTminlp> tminlp = new FootstepTminlp(model, problem, params, regions, g, incumbent);
  const double before = std::min(incumbent->cost, options.upper_bound);
  try {
    Bonmin::BonminSetup setup;
    setup.initializeOptionsAndJournalist();
    setup.readOptionsString("");  // never pick up a stray bonmin.opt from the working directory
    Ipopt::SmartPtr<Ipopt::OptionsList> opt = setup.options();
    // allow_clobber = false: B-Hyb's set-up would otherwise replace what we set here.
    auto set_s = [&](const char* k, const std::string& v) {
      if (!opt->SetStringValue(k, v, false, true)) log::warn("bonmin: option ", k, " rejected");
    };
    auto set_n = [&](const char* k, double v) {
      if (!opt->SetNumericValue(k, v, false, true)) log::warn("bonmin: option ", k, " rejected");
    };
    auto set_i = [&](const char* k, int v) {
      if (!opt->SetIntegerValue(k, v, false, true)) log::warn("bonmin: option ", k, " rejected");
    };
    set_s("bonmin.algorithm", options.algorithm);
    set_n("bonmin.time_limit", std::max(0.05, time_limit_s));
    set_n("bonmin.allowable_fraction_gap", options.relative_gap);
    set_n("bonmin.allowable_gap", 1e-9);
    if (std::isfinite(before)) set_n("bonmin.cutoff", before);
    if (!options.verbose) {
      set_i("bonmin.bb_log_level", 0);
      set_i("bonmin.nlp_log_level", 0);
      set_i("bonmin.oa_log_level", 0);
      set_i("bonmin.milp_log_level", 0);
      set_i("bonmin.oa_cuts_log_level", 0);
      set_i("bonmin.fp_log_level", 0);
      set_i("print_level", 0);
      set_s("sb", "yes");
    }
    setup.initialize(Ipopt::GetRawPtr(tminlp));
    Bonmin::Bab bb;
    bb(setup);
    out.nodes = bb.numNodes();
    const double* best = bb.bestSolution();
    if (best) tminlp->consider(best);
    switch (bb.mipStatus()) {
      case Bonmin::Bab::FeasibleOptimal:
        out.proven = true;
        out.bound = std::min(bb.bestObj(), bb.bestBound());
        break;
      case Bonmin::Bab::ProvenInfeasible:  // nothing below the cutoff, if one was given
        out.proven = true;
        out.bound = std::isfinite(before) ? before : kInf;
        break;
      default:
        out.bound = bb.bestBound();
        if (!(out.bound > -1e50)) out.bound = -kInf;
        out.note = "Bonmin stopped at its time limit";
    }
  } catch (const std::exception& e) {
    out.note = std::string("Bonmin failed: ") + e.what();
  } catch (...) {
    out.note = "Bonmin failed (exception)";
  }
  return out;
}

}  // namespace

Plan plan_footsteps_bonmin(const Problem& problem, const PlannerParams& params, const BonminOptions& options) {
  const auto t0 = Clock::now();
  // Bonmin's time limit counts this process's CPU time, and so does the budget here.
  const std::clock_t cpu0 = std::clock();
  auto cpu_s = [&] { return static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC; };
  Plan plan;
  auto finish = [&](PlanStatus status, const std::string& message) {
    plan.status = status;
    if (!message.empty()) plan.message = plan.message.empty() ? message : message + "; " + plan.message;
    plan.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return plan;
  };
  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, &notes);
  if (!notes.empty()) {
    std::ostringstream s;
    s << notes.size() << " region(s) ignored, first: " << notes.front();
    plan.message = s.str();
  }
  const std::string bad = mi::unusable_input(problem, params, regions);
  if (!bad.empty()) return finish(PlanStatus::kInfeasible, bad);

  const mi::Geometry g(problem, params);
  const std::vector<int> depth = mi::steps_to_regions(regions, g, params);
  bool goal_on_region = false;
  for (const Region& r : regions)
    if (r.signed_distance(problem.goal.p_W.head<2>()) <= 0.0) goal_on_region = true;
  int min_steps = params.min_steps;
  if (goal_on_region) {
    // As the fast path: fewer steps than the region graph needs cannot reach the goal.
    const int hops = mi::steps_to_goal_lower_bound(regions, depth, problem, g);
    if (hops < 0) return finish(PlanStatus::kInfeasible, "goal not reachable: no chain of regions within step reach leads from the start to the goal's region");
    if (hops > params.max_steps) {
      std::ostringstream why;
      why << "goal not reachable within max_steps: it needs at least " << hops << " steps";
      return finish(PlanStatus::kInfeasible, why.str());
    }
    min_steps = std::max(min_steps, hops);
  }

  Incumbent incumbent;
  incumbent.accept_below = options.upper_bound;
  double bound = kInf;
  bool proven = true;
  std::string notes_out;
  const Foot parities[2] = {Foot::kLeft, Foot::kRight};
  for (int p = 0; p < 2; ++p) {
    ParityModel model;
    std::string why;
    if (!model.build(problem, params, regions, g, min_steps, parities[p], &why)) continue;
    const double left_s = options.time_limit_s - cpu_s();
    if (left_s <= 0.0) {
      proven = false;
      bound = -kInf;
      notes_out = "time limit before every parity was tried";
      break;
    }
    if (options.verbose) {
      size_t nnz = 0, binaries = 0;
      for (const auto& row : model.miqp().rows) nnz += row.terms.size();
      for (char b : model.miqp().binary) binaries += b;
      log::info("bonmin: parity ", foot_name(parities[p]), ": ", model.miqp().lo.size(), " variables (", binaries,
                " binary), ", model.miqp().rows.size(), " linear rows (", nnz, " non-zeros), ",
                model.miqp().squares.size(), " cost terms");
    }
    const ParityOutcome out =
        solve_parity(model, problem, params, regions, g, options, p == 0 ? 0.5 * left_s : left_s, &incumbent);
    plan.nodes += out.nodes;
    proven = proven && out.proven;
    bound = std::min(bound, out.bound);
    if (!out.note.empty()) notes_out = out.note;
  }

  if (!notes_out.empty()) plan.message = plan.message.empty() ? notes_out : notes_out + "; " + plan.message;
  if (!goal_on_region) plan.message = plan.message.empty() ? "goal is on no walkable region" : "goal is on no walkable region; " + plan.message;
  if (!std::isfinite(incumbent.cost)) {
    if (!incumbent.last_rejection.empty())
      plan.message = "a solution failed validation: " + incumbent.last_rejection + "; " + plan.message;
    if (proven && std::isfinite(options.upper_bound))
      return finish(PlanStatus::kInfeasible, "no plan cheaper than the upper bound");
    if (proven) return finish(PlanStatus::kInfeasible, "no plan reaches any region within the step limits");
    return finish(PlanStatus::kTimeout, "time limit before a valid plan was found");
  }
  plan.steps = incumbent.steps;
  plan.cost = incumbent.cost;
  const double lb = std::min(bound, incumbent.cost);
  plan.gap = std::isfinite(lb) ? std::max(0.0, (incumbent.cost - lb) / std::max(1e-9, std::abs(incumbent.cost))) : 1.0;
  const double miss_m = mi::goal_miss_m(problem, plan.steps);
  if (goal_on_region && miss_m > params.goal_tolerance_m) {
    std::ostringstream why;
    why.precision(3);
    why << "goal not reached: the best plan found ends " << miss_m << " m from it";
    if (proven) return finish(PlanStatus::kInfeasible, why.str() + " (proven: no plan within max_steps reaches it)");
    return finish(PlanStatus::kTimeout, why.str() + " at the time limit");
  }
  return finish(proven ? PlanStatus::kOptimal : PlanStatus::kFeasible, "");
}

}  // namespace foothold::footstep_planner
