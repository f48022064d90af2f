// Ipopt refinement of a plan (issue 6, solver (c)): feet, step count and each step's region
// piece fixed; per step x, y and yaw free, z on the region's plane. The model's chords and
// inscribed polygons give way to exact trigonometry and the true reach discs, which
// frees a few centimetres of reach and containment and removes the chord's cost error.
// The residual-based cost below is exact_plan_cost; every residual depends on at most one
// angle (the rotation it applies), which keeps the Hessian a sum of outer products plus
// one diagonal entry per residual.
#include "foothold/footstep_planner/bonmin_solver.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "internal.hpp"
#include "mi_model.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace foothold::footstep_planner {
namespace {

/// r(v) with its gradient over at most 6 variables and its second derivative in `angle`.
struct Res {
  int idx[6] = {};
  double g[6] = {};
  int n = 0;
  double v = 0.0;
  int angle = -1;
  double d2 = 0.0;
  void add(int var, double coef) {
    if (var < 0) return;
    for (int k = 0; k < n; ++k)
      if (idx[k] == var) {
        g[k] += coef;
        return;
      }
    idx[n] = var;
    g[n++] = coef;
  }
};

struct Weighted {
  Res r;
  double w;
};

/// lo <= g <= hi with g = a.v (linear-ish) or g = a.v² + b.v² (a reach disc).
struct Cons {
  Res a, b;
  bool circle = false;
  double lo, hi;
};

/// A foot pose in terms of the variables (index -1: a constant start pose).
struct Pose {
  int ix = -1, iy = -1, ith = -1;
  double x = 0, y = 0, th = 0;
  double za = 0, zb = 0, zc = 0;  // z = za x + zb y + zc
  double z() const { return za * x + zb * y + zc; }
};

// x_cur - X - R(Θ)(a, b) along x (which = 0) or y (which = 1), Θ the previous foot's yaw.
Res offset(const Pose& cur, const Pose& prev, double a, double b, int which) {
  const double c = std::cos(prev.th), s = std::sin(prev.th);
  Res r;
  r.angle = prev.ith;
  if (which == 0) {
    r.v = cur.x - prev.x - (c * a - s * b);
    r.add(cur.ix, 1);
    r.add(prev.ix, -1);
    r.add(prev.ith, s * a + c * b);
    r.d2 = c * a - s * b;
  } else {
    r.v = cur.y - prev.y - (s * a + c * b);
    r.add(cur.iy, 1);
    r.add(prev.iy, -1);
    r.add(prev.ith, -(c * a - s * b));
    r.d2 = s * a + c * b;
  }
  return r;
}

Res height_change(const Pose& cur, const Pose& prev) {
  Res r;
  r.v = cur.z() - prev.z();
  r.add(cur.ix, cur.za);
  r.add(cur.iy, cur.zb);
  r.add(prev.ix, -prev.za);
  r.add(prev.iy, -prev.zb);
  return r;
}

Res yaw_change(const Pose& cur, const Pose& prev) {
  Res r;
  r.v = cur.th - prev.th;
  r.add(cur.ith, 1);
  r.add(prev.ith, -1);
  return r;
}

Res constant_minus(const Pose& p, int which, double target) {
  Res r;
  if (which == 0) {
    r.v = p.x - target;
    r.add(p.ix, 1);
  } else if (which == 1) {
    r.v = p.y - target;
    r.add(p.iy, 1);
  } else {
    r.v = p.th - target;
    r.add(p.ith, 1);
  }
  return r;
}

/// The exact model around a fixed assignment: cost residuals and constraints at a point.
class Model {
 public:
  // Constraint margins: Ipopt's solution may sit a little outside its bounds, validate_plan
  // allows 1e-6 m on lengths and 1e-9 rad on yaw.
  static constexpr double kLengthMargin = 1e-7, kYawMargin = 1e-8;

  Model(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>& steps,
        const std::vector<const Region*>& pieces)
      : params_(params), g_(problem, params), steps_(steps), pieces_(pieces) {}

  int num_vars() const { return 3 * static_cast<int>(steps_.size()); }

  /// The plan's own values, yaw unwrapped along the chain of feet from the start stance.
  std::vector<double> initial_point() const {
    std::vector<double> v(num_vars());
    double prev = steps_.empty() ? 0.0 : g_.start_of(other(steps_.front().foot)).yaw_rad;
    for (size_t i = 0; i < steps_.size(); ++i) {
      v[3 * i] = steps_[i].p_W.x();
      v[3 * i + 1] = steps_[i].p_W.y();
      prev = prev + wrap_pi(steps_[i].rpy_rad.z() - prev);
      v[3 * i + 2] = prev;
    }
    return v;
  }

  /// Pose of step i (-1: the start foot that stays).
  Pose pose(const double* v, int i) const {
    Pose p;
    if (i < 0) {
      const Foot first = steps_.front().foot;
      const FootPose& f = g_.start_of(other(first));
      p.x = f.p_W.x();
      p.y = f.p_W.y();
      p.th = f.yaw_rad;
      p.zc = f.p_W.z();
      return p;
    }
    p.ix = 3 * i;
    p.iy = 3 * i + 1;
    p.ith = 3 * i + 2;
    p.x = v[p.ix];
    p.y = v[p.iy];
    p.th = v[p.ith];
    const Eigen::Vector4d& pl = pieces_[i]->plane_W;
    p.za = -pl[0] / pl[2];
    p.zb = -pl[1] / pl[2];
    p.zc = -pl[3] / pl[2];
    return p;
  }

  void assemble(const double* v, std::vector<Weighted>* cost, std::vector<Cons>* cons) const {
    cost->clear();
    if (cons) cons->clear();
    const int n = static_cast<int>(steps_.size());
    for (int i = 0; i < n; ++i) {
      const Pose cur = pose(v, i), prev = pose(v, i - 1);
      const Foot foot = steps_[i].foot;
      const double sigma = side_sign(foot);
      const bool final_step = i == n - 1;
      const double* wt = final_step ? params_.final_relative_weights : params_.relative_weights;
      const double na = final_step ? 0.0 : params_.nominal_forward_m, nb = sigma * params_.nominal_width_m;
      cost->push_back({offset(cur, prev, na, nb, 0), wt[0]});
      cost->push_back({offset(cur, prev, na, nb, 1), wt[1]});
      cost->push_back({height_change(cur, prev), wt[2]});
      cost->push_back({yaw_change(cur, prev), wt[5]});
      if (!cons) continue;
      for (const mi::Geometry::Disc& disc : g_.discs) {
        const double r_max = disc.r - kLengthMargin;
        const Eigen::Vector2d o(disc.c.x(), sigma * disc.c.y());
        cons->push_back({offset(cur, prev, o.x(), o.y(), 0), offset(cur, prev, o.x(), o.y(), 1), true, -1e20,
                         r_max * r_max});
      }
      cons->push_back({height_change(cur, prev), Res(), false, -params_.max_step_down_m + kLengthMargin,
                       params_.max_step_up_m - kLengthMargin});
      double dmin, dmax;
      g_.yaw_limits(foot, &dmin, &dmax);
      cons->push_back({yaw_change(cur, prev), Res(), false, dmin + kYawMargin, dmax - kYawMargin});
      const Region& reg = *pieces_[i];
      const double c = std::cos(cur.th), s = std::sin(cur.th);
      for (size_t e = 0; e < reg.normals_xy.size(); ++e) {
        const Eigen::Vector2d& nv = reg.normals_xy[e];
        for (const Eigen::Vector2d& k : g_.corner) {
          Res r;
          r.v = nv.x() * (cur.x + c * k.x() - s * k.y()) + nv.y() * (cur.y + s * k.x() + c * k.y());
          r.add(cur.ix, nv.x());
          r.add(cur.iy, nv.y());
          r.add(cur.ith, nv.x() * (-s * k.x() - c * k.y()) + nv.y() * (c * k.x() - s * k.y()));
          r.angle = cur.ith;
          r.d2 = nv.x() * (-c * k.x() + s * k.y()) + nv.y() * (-s * k.x() - c * k.y());
          cons->push_back({r, Res(), false, -1e20, reg.offsets[e] - kLengthMargin});
        }
      }
    }
    // Goal terms on the last two feet.
    for (int i = std::max(-1, n - 2); i < n; ++i) {
      const Pose p = pose(v, i);
      const Foot foot = i >= 0 ? steps_[i].foot : other(steps_.front().foot);
      const Eigen::Vector2d target = g_.goal_foot(foot);
      cost->push_back({constant_minus(p, 0, target.x()), params_.goal_weights[0]});
      cost->push_back({constant_minus(p, 1, target.y()), params_.goal_weights[1]});
      cost->push_back({constant_minus(p, 2, g_.goal_yaw), params_.goal_weights[5]});
    }
  }

  double cost(const double* v) const {
    std::vector<Weighted> terms;
    assemble(v, &terms, nullptr);
    double f = params_.step_cost * static_cast<double>(steps_.size());
    for (const Weighted& t : terms) f += t.w * t.r.v * t.r.v;
    return f;
  }

  std::vector<PlannedStep> steps_at(const double* v) const {
    std::vector<PlannedStep> out = steps_;
    for (size_t i = 0; i < out.size(); ++i) {
      const Pose p = pose(v, static_cast<int>(i));
      out[i].p_W = Eigen::Vector3d(p.x, p.y, p.z());
      out[i].rpy_rad = foot_rpy(pieces_[i]->plane_W.head<3>(), wrap_pi(p.th));
    }
    return out;
  }

 private:
  const PlannerParams& params_;
  mi::Geometry g_;
  const std::vector<PlannedStep>& steps_;
  std::vector<const Region*> pieces_;
};

class RefineNlp : public Ipopt::TNLP {
 public:
  RefineNlp(const Model& model, std::vector<double> start) : model_(model), start_(std::move(start)) {
    model_.assemble(start_.data(), &cost_, &cons_);
    for (const Cons& c : cons_) {
      std::vector<int> cols;
      for (const Res* r : {&c.a, &c.b})
        for (int k = 0; k < r->n; ++k)
          if (std::find(cols.begin(), cols.end(), r->idx[k]) == cols.end()) cols.push_back(r->idx[k]);
      jac_cols_.push_back(cols);
      nnz_jac_ += static_cast<int>(cols.size());
    }
    auto pairs = [&](const Res& r) {
      for (int a = 0; a < r.n; ++a)
        for (int b = 0; b < r.n; ++b)
          if (r.idx[a] >= r.idx[b]) hess_index(r.idx[a], r.idx[b]);
      if (r.angle >= 0) hess_index(r.angle, r.angle);
    };
    for (const Weighted& t : cost_) pairs(t.r);
    for (const Cons& c : cons_) {
      pairs(c.a);
      if (c.circle) pairs(c.b);
    }
    solution_ = start_;
  }

  const std::vector<double>& solution() const { return solution_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = model_.num_vars();
    m = static_cast<Ipopt::Index>(cons_.size());
    nnz_jac_g = nnz_jac_;
    nnz_h_lag = static_cast<Ipopt::Index>(hess_.size());
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = -1e20;
      x_u[i] = 1e20;
    }
    for (Ipopt::Index i = 0; i < m; ++i) {
      g_l[i] = cons_[i].lo;
      g_u[i] = cons_[i].hi;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    std::copy(start_.begin(), start_.begin() + n, x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = model_.cost(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    model_.assemble(x, &cost_, nullptr);
    std::fill(grad, grad + n, 0.0);
    for (const Weighted& t : cost_)
      for (int k = 0; k < t.r.n; ++k) grad[t.r.idx[k]] += 2.0 * t.w * t.r.v * t.r.g[k];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    model_.assemble(x, &cost_, &cons_);
    for (Ipopt::Index i = 0; i < m; ++i) {
      const Cons& c = cons_[i];
      g[i] = c.circle ? c.a.v * c.a.v + c.b.v * c.b.v : c.a.v;
    }
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!values) {
      int k = 0;
      for (size_t i = 0; i < jac_cols_.size(); ++i)
        for (int col : jac_cols_[i]) {
          rows[k] = static_cast<Ipopt::Index>(i);
          cols[k++] = col;
        }
      return true;
    }
    model_.assemble(x, &cost_, &cons_);
    int k = 0;
    for (size_t i = 0; i < cons_.size(); ++i) {
      const Cons& c = cons_[i];
      for (int col : jac_cols_[i]) {
        double d = 0.0;
        for (int q = 0; q < c.a.n; ++q)
          if (c.a.idx[q] == col) d += c.circle ? 2.0 * c.a.v * c.a.g[q] : c.a.g[q];
        if (c.circle)
          for (int q = 0; q < c.b.n; ++q)
            if (c.b.idx[q] == col) d += 2.0 * c.b.v * c.b.g[q];
        values[k++] = d;
      }
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* rows, Ipopt::Index* cols,
              Ipopt::Number* values) override {
    if (!values) {
      for (const auto& [ij, k] : hess_) {
        rows[k] = ij.first;
        cols[k] = ij.second;
      }
      return true;
    }
    std::fill(values, values + hess_.size(), 0.0);
    model_.assemble(x, &cost_, &cons_);
    // scale·r² contributes 2·scale·(∇r∇rᵀ + r·d2 at the angle).
    auto add_square = [&](const Res& r, double scale) {
      for (int a = 0; a < r.n; ++a)
        for (int b = 0; b < r.n; ++b)
          if (r.idx[a] >= r.idx[b]) values[hess_.at({r.idx[a], r.idx[b]})] += 2.0 * scale * r.g[a] * r.g[b];
      if (r.angle >= 0) values[hess_.at({r.angle, r.angle})] += 2.0 * scale * r.v * r.d2;
    };
    for (const Weighted& t : cost_) add_square(t.r, obj_factor * t.w);
    for (size_t i = 0; i < cons_.size(); ++i) {
      const Cons& c = cons_[i];
      if (c.circle) {
        add_square(c.a, lambda[i]);
        add_square(c.b, lambda[i]);
      } else if (c.a.angle >= 0) {
        values[hess_.at({c.a.angle, c.a.angle})] += lambda[i] * c.a.d2;
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_.assign(x, x + n);
  }

 private:
  int hess_index(int i, int j) {
    auto [it, inserted] = hess_.insert({{i, j}, static_cast<int>(hess_.size())});
    return it->second;
  }

  const Model& model_;
  std::vector<double> start_, solution_;
  std::vector<Weighted> cost_;
  std::vector<Cons> cons_;
  std::vector<std::vector<int>> jac_cols_;
  int nnz_jac_ = 0;
  std::map<std::pair<int, int>, int> hess_;
};

/// The preprocessed piece of the step's region that holds its whole foot, or nullptr.
const Region* holding_piece(const std::vector<Region>& regions, const PlannerParams& params, const PlannedStep& step) {
  const double hl = 0.5 * params.foot_length_m, hw = 0.5 * params.foot_width_m;
  const double c = std::cos(step.rpy_rad.z()), s = std::sin(step.rpy_rad.z());
  for (const Region& r : regions) {
    if (step.region_index >= 0 ? r.index != step.region_index : r.id != step.region_id) continue;
    bool inside = std::abs(r.height(step.p_W.x(), step.p_W.y()) - step.p_W.z()) <= 1e-6;
    for (double kx : {-hl, hl})
      for (double ky : {-hw, hw}) {
        const Eigen::Vector2d q(step.p_W.x() + c * kx - s * ky, step.p_W.y() + s * kx + c * ky);
        for (size_t e = 0; e < r.normals_xy.size(); ++e) inside = inside && r.normals_xy[e].dot(q) <= r.offsets[e] + 1e-6;
      }
    if (inside) return &r;
  }
  return nullptr;
}

}  // namespace

double exact_plan_cost(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>& steps) {
  if (steps.empty()) return 0.0;
  // The cost sees a step's plane only through its z, so level stand-ins at each step's
  // height give the same value at the plan's own point.
  std::vector<Region> level(steps.size());
  std::vector<const Region*> pieces;
  for (size_t i = 0; i < steps.size(); ++i) {
    level[i].plane_W = Eigen::Vector4d(0, 0, 1, -steps[i].p_W.z());
    pieces.push_back(&level[i]);
  }
  const Model model(problem, params, steps, pieces);
  const std::vector<double> v = model.initial_point();
  return model.cost(v.data());
}

Refinement refine_plan_ipopt(const Problem& problem, const PlannerParams& params, const Plan& plan,
                             double time_limit_s) {
  Refinement out;
  out.plan = plan;
  if (plan.steps.empty()) {
    out.ipopt_status = "nothing to refine";
    return out;
  }
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, nullptr);
  std::vector<const Region*> pieces;
  for (const PlannedStep& st : plan.steps) {
    const Region* r = holding_piece(regions, params, st);
    if (!r) {
      out.ipopt_status = "a step is in none of its region's pieces";
      out.cost_before = out.cost_after = exact_plan_cost(problem, params, plan.steps);
      return out;
    }
    pieces.push_back(r);
  }
  const Model model(problem, params, plan.steps, pieces);
  const std::vector<double> x0 = model.initial_point();
  out.cost_before = out.cost_after = model.cost(x0.data());
  out.plan.cost = out.cost_before;
  if (!validate_plan_on(regions, problem, params, plan.steps, 1e-6).empty()) {
    out.ipopt_status = "input plan is not valid";
    return out;
  }

  Ipopt::SmartPtr<RefineNlp> nlp = new RefineNlp(model, x0);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetNumericValue("tol", 1e-9);
  app->Options()->SetNumericValue("bound_relax_factor", 1e-10);
  app->Options()->SetNumericValue("max_cpu_time", std::max(0.01, time_limit_s));
  app->Options()->SetIntegerValue("max_iter", 500);
  std::istringstream no_file;  // never read a stray ipopt.opt
  if (app->Initialize(no_file) != Ipopt::Solve_Succeeded) {
    out.ipopt_status = "Ipopt failed to initialise";
    return out;
  }
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  std::ostringstream s;
  s << "ipopt status " << static_cast<int>(status);
  out.ipopt_status = s.str();

  const std::vector<double>& x = nlp->solution();
  const std::vector<PlannedStep> steps = model.steps_at(x.data());
  const double after = model.cost(x.data());
  const std::string why = validate_plan_on(regions, problem, params, steps, 1e-6);
  if (!why.empty()) {
    out.ipopt_status += ", result rejected: " + why;
    return out;
  }
  if (!(after < out.cost_before)) return out;
  out.plan.steps = steps;
  out.plan.cost = after;
  out.cost_after = after;
  out.improved = true;
  return out;
}

}  // namespace foothold::footstep_planner
