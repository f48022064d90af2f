// A small primal-dual interior-point solver for the per-node QPs of the branch-and-bound:
//   minimise ½ vᵀHv + qᵀv  subject to  A v <= b,
// with H positive definite and banded (half bandwidth `bandwidth`) and A sparse by rows.
// Written by hand rather than calling Ipopt because a node QP must take tens of
// microseconds (see footstep-planner-bench): the footstep chain makes H + AᵀWA banded, so
// each Newton step is one O(n·bw²) banded Cholesky.
#pragma once

#include <vector>

namespace foothold::footstep_planner {

/// A sparse linear form Σ coef[k]·v[idx[k]] + constant. Holds at most kMaxTerms terms.
struct LinearForm {
  static constexpr int kMaxTerms = 16;
  int size = 0;
  int idx[kMaxTerms];
  double coef[kMaxTerms];
  double constant = 0.0;

  /// Adds coef·v[i], merging with an existing term on i.
  void add(int i, double c);
  double eval(const double* v) const;
};

enum class QpResult { kOptimal, kInfeasible, kCutoff, kNotConverged };

class BandedQp {
 public:
  /// Starts a new problem with n variables and the given half bandwidth.
  void reset(int n, int bandwidth);
  /// cost += weight · (form)².
  void add_square(const LinearForm& form, double weight);
  /// cost += coef · v[i] (linear term).
  void add_linear(int i, double coef);
  /// H[i][i] += value (regularisation and unused variables).
  void add_diagonal(int i, double value);
  /// form <= 0, i.e. Σ coef·v <= -constant.
  void add_constraint(const LinearForm& form);

  /// Solves. Stops early with kCutoff once a proven lower bound reaches `cutoff`.
  /// kInfeasible when the dual bound diverges (a Farkas certificate, within tolerance).
  QpResult solve(double cutoff);

  /// Primal solution (valid after kOptimal).
  const std::vector<double>& solution() const { return v_; }
  /// Objective at the solution, including the constant of the squares.
  double objective() const { return objective_; }
  /// Best proven lower bound on the optimum (weak duality); +inf when infeasible.
  double lower_bound() const { return lower_bound_; }
  int iterations() const { return iterations_; }
  int num_constraints() const { return static_cast<int>(rows_.size()); }

 private:
  double& band(std::vector<double>& m, int i, int k) { return m[i * (bw_ + 1) + (k - i + bw_)]; }
  bool factor(std::vector<double>& m);                        // in place, L Lᵀ
  void back_solve(const std::vector<double>& l, double* x);   // x <- (L Lᵀ)⁻¹ x
  double dual_value(const std::vector<double>& lambda);

  int n_ = 0;
  int bw_ = 0;
  std::vector<double> h_, q_;
  double constant_ = 0.0;
  double q_hinv_q_ = 0.0;
  std::vector<LinearForm> rows_;
  std::vector<double> h_chol_;
  bool h_factored_ = false;

  // workspace, reused between solves
  std::vector<double> v_, s_, lam_, kkt_, kkt_backup_, rhs_, dv_, ds_, dl_, rp_, rd_, w_, tmp_;
  std::vector<double> ds_aff_, dl_aff_, av_, rc_, inv_s_;
  double objective_ = 0.0;
  double lower_bound_ = 0.0;
  int iterations_ = 0;
};

}  // namespace foothold::footstep_planner
