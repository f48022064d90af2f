// A small primal-dual interior-point solver for the per-node QPs of the branch-and-bound:
//   minimise ½ vᵀHv + qᵀv  subject to  A v <= b,
// with H positive definite and banded (half bandwidth `bandwidth`) and A sparse by rows.
// Written by hand rather than calling Ipopt because a node QP must take tens of
// microseconds (see footstep-planner-bench): the footstep chain makes H + AᵀWA banded, so
// each Newton step is one banded Cholesky. The solve works on a compact copy: variables no
// row and no off-diagonal of H touch (a node's z on a chosen plane, its (c, s) on a chosen
// sector's chord) are solved in closed form and left out, and the factorisation keeps only
// each row's envelope (from its first coupled column), so a step whose region and sector
// are chosen costs its three live variables, not six.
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
  double eval(const double* v) const {
    double sum = constant;
    for (int k = 0; k < size; ++k) sum += coef[k] * v[idx[k]];
    return sum;
  }
};

/// The final iterate of a solve (slacks and multipliers per row, rows named by their tags),
/// kept to start a related problem from.
struct QpIterate {
  std::vector<int> tags;
  std::vector<double> s, lam;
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
  /// form <= 0, i.e. Σ coef·v <= -constant. `tag` names the row for warm starts (rows
  /// added in increasing tag order match a QpIterate's rows in one pass).
  void add_constraint(const LinearForm& form, int tag = -1);

  /// Starts the next solve() from the primal point v0 (n values; it need not be feasible)
  /// and, where a row's tag is in `from` (may be null), that row's slack and multiplier,
  /// instead of the unconstrained minimiser: a child node from its parent's iterate.
  void warm_start(const std::vector<double>& v0, const QpIterate* from);
  /// The last solve's final slacks and multipliers.
  void save_iterate(QpIterate* out) const;

  /// Solves. Stops early with kCutoff once a proven lower bound reaches `cutoff`.
  /// kInfeasible when the dual bound diverges (a Farkas certificate, within tolerance).
  /// With stop_gap > 0 it may also end kOptimal at a point within 1e-6 of feasibility
  /// whose objective is within stop_gap (relative) of lower_bound(): then lower_bound(),
  /// not objective(), is the proven value.
  QpResult solve(double cutoff, double stop_gap = 0.0);

  /// Primal solution (valid after kOptimal).
  const std::vector<double>& solution() const { return v_; }
  /// Objective at the solution, including the constant of the squares.
  double objective() const { return objective_; }
  /// Best proven lower bound on the optimum (weak duality); +inf when infeasible.
  double lower_bound() const { return lower_bound_; }
  int iterations() const { return iterations_; }
  int num_constraints() const { return static_cast<int>(rconst_.size()); }

 private:
  double& band(std::vector<double>& m, int i, int k) { return m[i * (bw_ + 1) + (k - i + bw_)]; }
  // Envelope storage of a symmetric matrix over the compact variables: row k holds
  // columns first_[k]..k at env_ptr_[k].
  double& env(std::vector<double>& m, int k, int j) { return m[env_off_[k] + j]; }
  void compact();                                            // builds the compact problem
  bool factor(std::vector<double>& m);                       // in place, L Lᵀ (envelope)
  void back_solve(const std::vector<double>& l, double* x);  // x <- (L Lᵀ)⁻¹ x (compact)
  double dual_value(const std::vector<double>& lambda);
  void add_transpose(const double* y, double sign, double* out) const;  // out += sign · Aᵀ y
  double row_eval(int r, const double* v) const {          // a_r·v + constant, compact v
    double sum = rconst_[r];
    for (int t = row_ptr_[r]; t < row_ptr_[r + 1]; ++t) sum += rcoef_[t] * v[cidx_[t]];
    return sum;
  }

  int n_ = 0;
  int bw_ = 0;
  std::vector<double> h_, q_;
  double constant_ = 0.0;
  double q_hinv_q_ = 0.0;
  // Rows, compressed: terms row_ptr_[r]..row_ptr_[r+1] of ridx_/rcoef_ (ascending
  // variables), constants rconst_ (the row is a·v + constant <= 0).
  std::vector<int> row_ptr_{0}, ridx_;
  std::vector<double> rcoef_, rconst_;
  std::vector<int> tags_;
  bool constant_rows_violated_ = false;  // a row without terms that cannot hold
  const QpIterate* warm_from_ = nullptr;
  bool warm_ = false;
  std::vector<double> v_start_;

  // The compact problem of the current solve.
  int nc_ = 0;
  std::vector<int> live_;              // compact index -> variable
  std::vector<int> compact_of_;        // variable -> compact index, -1 when solved apart
  std::vector<int> first_, env_ptr_;   // envelope per compact row
  std::vector<int> env_off_;          // env_ptr_[k] - first_[k]: row k's column j at env_off_[k] + j
  std::vector<int> cidx_;              // ridx_ in compact indices
  // Runs of consecutive rows on the same variables (a disc's sides, a step's containment
  // rows): rows run_row_[k]..run_row_[k+1]-1, each with run_size_[k] terms, on the compact
  // variables at cidx_[row_ptr_[run_row_[k]]...]. Per run the Newton matrix and the
  // products with A and Aᵀ are summed in registers and scattered once.
  std::vector<int> run_row_, run_size_;
  std::vector<double> hc_, h_chol_, qc_;
  double isolated_objective_ = 0.0;    // the variables solved apart, at their minimiser

  // workspace, reused between solves (compact sizes)
  std::vector<double> v_, vc_, s_, lam_, kkt_, rhs_, dv_, ds_, dl_, rp_, rd_, w_, tmp_;
  std::vector<double> ds_aff_, dl_aff_, av_, rc_, inv_s_, lam_full_, t_;
  double objective_ = 0.0;
  double lower_bound_ = 0.0;
  int iterations_ = 0;
};

}  // namespace foothold::footstep_planner
