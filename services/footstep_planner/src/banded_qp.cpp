#include "foothold/footstep_planner/banded_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace foothold::footstep_planner {

void LinearForm::add(int i, double c) {
  if (c == 0.0) return;
  for (int k = 0; k < size; ++k) {
    if (idx[k] == i) {
      coef[k] += c;
      return;
    }
  }
  if (size == kMaxTerms) throw std::logic_error("LinearForm: too many terms");
  idx[size] = i;
  coef[size] = c;
  ++size;
}

void BandedQp::reset(int n, int bandwidth) {
  n_ = n;
  bw_ = std::min(bandwidth, std::max(n - 1, 0));
  h_.assign(static_cast<size_t>(n) * (bw_ + 1), 0.0);
  q_.assign(n, 0.0);
  constant_ = 0.0;
  rows_.clear();
  tags_.clear();
  h_factored_ = false;
  warm_ = false;
  warm_from_ = nullptr;
}

void BandedQp::warm_start(const std::vector<double>& v0, const QpIterate* from) {
  if (static_cast<int>(v0.size()) != n_) throw std::logic_error("BandedQp: warm start of the wrong size");
  v_start_ = v0;
  warm_ = true;
  warm_from_ = from;
}

void BandedQp::save_iterate(QpIterate* out) const {
  out->tags = tags_;
  out->s = s_;
  out->lam = lam_;
}

void BandedQp::add_square(const LinearForm& f, double weight) {
  if (weight == 0.0) return;
  for (int a = 0; a < f.size; ++a) {
    for (int b = 0; b < f.size; ++b) {
      if (f.idx[b] > f.idx[a]) continue;
      if (f.idx[a] - f.idx[b] > bw_) throw std::logic_error("BandedQp: term outside the band");
      band(h_, f.idx[a], f.idx[b]) += 2.0 * weight * f.coef[a] * f.coef[b];
    }
    q_[f.idx[a]] += 2.0 * weight * f.constant * f.coef[a];
  }
  constant_ += weight * f.constant * f.constant;
}

void BandedQp::add_linear(int i, double coef) { q_[i] += coef; }

void BandedQp::add_diagonal(int i, double value) { band(h_, i, i) += value; }

void BandedQp::add_constraint(const LinearForm& form, int tag) {
  rows_.push_back(form);
  tags_.push_back(tag);
  // Ascending indices let the Newton matrix be accumulated without index tests.
  LinearForm& f = rows_.back();
  for (int a = 1; a < f.size; ++a)
    for (int b = a; b > 0 && f.idx[b - 1] > f.idx[b]; --b) {
      std::swap(f.idx[b - 1], f.idx[b]);
      std::swap(f.coef[b - 1], f.coef[b]);
    }
  if (f.size > 0 && f.idx[f.size - 1] - f.idx[0] > bw_) throw std::logic_error("BandedQp: constraint outside the band");
}

bool BandedQp::factor(std::vector<double>& m) {
  // Row pointers into the band (row[k] = L(i, k)): the same arithmetic in the same order as
  // band(), without its index computation in the inner loops.
  double* base = m.data() + bw_;  // base + i * bw_ is row i
  for (int j = 0; j < n_; ++j) {
    double* rj = base + j * bw_;
    double d = rj[j];
    for (int k = std::max(0, j - bw_); k < j; ++k) d -= rj[k] * rj[k];
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    rj[j] = d;
    const int i1 = std::min(n_ - 1, j + bw_);
    for (int i = j + 1; i <= i1; ++i) {
      double* ri = base + i * bw_;
      double sum = ri[j];
      for (int k = std::max(0, i - bw_); k < j; ++k) sum -= ri[k] * rj[k];
      ri[j] = sum / d;
    }
  }
  return true;
}

void BandedQp::back_solve(const std::vector<double>& l, double* x) {
  const double* base = l.data() + bw_;  // base + i * bw_ is row i: row[k] = L(i, k)
  for (int i = 0; i < n_; ++i) {
    const double* row = base + i * bw_;
    double sum = x[i];
    for (int k = std::max(0, i - bw_); k < i; ++k) sum -= row[k] * x[k];
    x[i] = sum / row[i];
  }
  // Lᵀ by rows of L (contiguous in the band storage) rather than by its strided columns.
  for (int i = n_ - 1; i >= 0; --i) {
    const double* row = base + i * bw_;
    x[i] /= row[i];
    const double xi = x[i];
    for (int k = std::max(0, i - bw_); k < i; ++k) x[k] -= row[k] * xi;
  }
}

// Weak duality: for any λ >= 0, min_v L(v, λ) = -½ (q+u)ᵀH⁻¹(q+u) + Σ λ_i c_i + constant
// with u = Aᵀλ is a lower bound on the QP's optimum, whether or not the iterate converged.
// The bound is also maximised along the ray t·λ (closed form): on an infeasible node λ
// grows along a Farkas direction and that maximum diverges, which certifies infeasibility.
double BandedQp::dual_value(const std::vector<double>& lambda) {
  tmp_.assign(n_, 0.0);
  double c_lambda = 0.0;
  for (size_t r = 0; r < rows_.size(); ++r) {
    const LinearForm& f = rows_[r];
    for (int k = 0; k < f.size; ++k) tmp_[f.idx[k]] += lambda[r] * f.coef[k];
    c_lambda += lambda[r] * f.constant;
  }
  std::vector<double>& z = rhs_;
  z.assign(tmp_.begin(), tmp_.end());
  back_solve(h_chol_, z.data());
  double a = 0.0, qz = 0.0;
  for (int i = 0; i < n_; ++i) {
    a += tmp_[i] * z[i];
    qz += q_[i] * z[i];
  }
  const double base = constant_ - 0.5 * q_hinv_q_;
  const double at_lambda = base - qz - 0.5 * a + c_lambda;
  const double beta = c_lambda - qz;
  if (beta <= 0.0) return std::max(at_lambda, base);
  if (a <= 1e-300) return std::numeric_limits<double>::infinity();
  return std::max(at_lambda, base + beta * beta / (2.0 * a));
}

QpResult BandedQp::solve(double cutoff, double stop_gap) {
  const int m = static_cast<int>(rows_.size());
  const double inf = std::numeric_limits<double>::infinity();
  iterations_ = 0;
  lower_bound_ = -inf;
  objective_ = inf;
  if (!h_factored_) {
    h_chol_ = h_;
    if (!factor(h_chol_)) throw std::logic_error("BandedQp: H is not positive definite");
    h_factored_ = true;
  }
  // Start from the unconstrained minimiser with slacks pushed away from zero.
  v_.assign(q_.begin(), q_.end());
  for (double& x : v_) x = -x;
  back_solve(h_chol_, v_.data());
  q_hinv_q_ = 0.0;
  for (int i = 0; i < n_; ++i) q_hinv_q_ -= q_[i] * v_[i];
  if (warm_) v_ = v_start_;
  const QpIterate* from = warm_ ? warm_from_ : nullptr;
  warm_ = false;
  warm_from_ = nullptr;
  s_.assign(m, 0.0);
  lam_.assign(m, 1.0);
  double b_norm = 1.0;
  // A row the warm start knows keeps its slack and multiplier, floored: a parent's final
  // iterate sits on the boundary (s·λ near 0), and from there the child's first steps are
  // tiny. Measured on the stairs, iterations per node QP: floors 0.3 / 0.1 (slack /
  // multiplier) 6.1, 0.1 / 0.1 6.3, the parent's point with cold slacks and multipliers
  // 6.5, a cold start 6.8; floors of 1e-3 stalled (13 per node).
  size_t p = 0;
  for (int r = 0; r < m; ++r) {
    const double slack = -rows_[r].eval(v_.data());
    s_[r] = std::max(slack, 0.0) + 0.1;
    if (from && tags_[r] >= 0) {
      while (p < from->tags.size() && from->tags[p] < tags_[r]) ++p;
      if (p < from->tags.size() && from->tags[p] == tags_[r]) {
        s_[r] = std::max(from->s[p], 0.3);
        lam_[r] = std::max(from->lam[p], 0.1);
        ++p;
      }
    }
    b_norm = std::max(b_norm, std::abs(rows_[r].constant));
  }
  double q_norm = 1.0;
  for (double x : q_) q_norm = std::max(q_norm, std::abs(x));

  rp_.resize(m);
  rd_.resize(n_);
  w_.resize(m);
  dv_.resize(n_);
  ds_.resize(m);
  dl_.resize(m);
  ds_aff_.resize(m);
  dl_aff_.resize(m);
  av_.resize(m);
  rc_.resize(m);
  inv_s_.resize(m);
  std::vector<double>& ds_aff = ds_aff_;
  std::vector<double>& dl_aff = dl_aff_;
  std::vector<double>& av = av_;
  std::vector<double>& rc = rc_;

  const int kMaxIterations = 60;
  const double huge = std::isfinite(cutoff) ? cutoff : 1e10;
  for (int it = 0; it < kMaxIterations; ++it) {
    iterations_ = it + 1;
    // Residuals.
    double vhv = 0.0, qv = 0.0;
    for (int i = 0; i < n_; ++i) {
      double sum = 0.0;
      for (int k = std::max(0, i - bw_); k <= std::min(n_ - 1, i + bw_); ++k) {
        const double hik = k <= i ? h_[i * (bw_ + 1) + (k - i + bw_)] : h_[k * (bw_ + 1) + (i - k + bw_)];
        sum += hik * v_[k];
      }
      vhv += v_[i] * sum;
      qv += q_[i] * v_[i];
      rd_[i] = sum + q_[i];
    }
    double rp_max = 0.0, mu = 0.0;
    for (int r = 0; r < m; ++r) {
      const LinearForm& f = rows_[r];
      for (int k = 0; k < f.size; ++k) rd_[f.idx[k]] += lam_[r] * f.coef[k];
      av[r] = f.eval(v_.data()) - f.constant;  // a·v
      rp_[r] = av[r] + f.constant + s_[r];      // a·v + s - b with b = -constant
      rp_max = std::max(rp_max, std::abs(rp_[r]));
      mu += s_[r] * lam_[r];
    }
    mu = m > 0 ? mu / m : 0.0;
    // lower_bound_ is proven; a point this close to feasible with an objective this close
    // to it says the bound is within stop_gap of the optimum (a node's bound needs no more).
    if (stop_gap > 0.0 && it >= 2 && rp_max <= 1e-6 * b_norm) {
      const double obj = constant_ + qv + 0.5 * vhv;
      if (obj - lower_bound_ <= stop_gap * std::max(1.0, std::abs(obj))) {
        objective_ = obj;
        return QpResult::kOptimal;
      }
    }
    double rd_max = 0.0;
    for (double x : rd_) rd_max = std::max(rd_max, std::abs(x));
    if (rp_max <= 1e-8 * b_norm && rd_max <= 1e-8 * q_norm && mu <= 1e-10) {
      double obj = constant_;
      for (int i = 0; i < n_; ++i) {
        obj += q_[i] * v_[i];
        for (int k = std::max(0, i - bw_); k < i; ++k) obj += h_[i * (bw_ + 1) + (k - i + bw_)] * v_[i] * v_[k];
        obj += 0.5 * h_[i * (bw_ + 1) + bw_] * v_[i] * v_[i];
      }
      objective_ = obj;
      lower_bound_ = std::max(lower_bound_, std::min(obj, dual_value(lam_)));
      return QpResult::kOptimal;
    }

    // Newton matrix H + Aᵀ W A, W = λ / s.
    for (int r = 0; r < m; ++r) {
      inv_s_[r] = 1.0 / s_[r];
      w_[r] = lam_[r] * inv_s_[r];
    }
    // Assembled again rather than copied when the factorisation fails (rarely): the copy
    // cost every iteration a pass over the band.
    auto assemble = [&] {
      kkt_ = h_;
      double* kkt = kkt_.data();
      for (int r = 0; r < m; ++r) {
        const LinearForm& f = rows_[r];
        for (int a = 0; a < f.size; ++a) {
          double* row = kkt + f.idx[a] * bw_ + bw_;  // band(i, k) = kkt[i*(bw+1) + k - i + bw]
          const double wa = w_[r] * f.coef[a];
          for (int b = 0; b <= a; ++b) row[f.idx[b]] += wa * f.coef[b];
        }
      }
    };
    assemble();
    if (!factor(kkt_)) {
      // Late iterations can make W span 1e-12..1e12, and rounding then breaks the
      // factorisation of a matrix that is positive definite in exact arithmetic. A small
      // diagonal shift, grown until the factorisation holds, keeps the Newton step a
      // descent direction instead of giving the node up.
      double diag_max = 0.0;
      for (int i = 0; i < n_; ++i) diag_max = std::max(diag_max, std::abs(band(h_, i, i)));
      bool factored = false;
      for (double shift = 1e-10 * std::max(1.0, diag_max); shift < 1e-2 * std::max(1.0, diag_max) && !factored; shift *= 100.0) {
        assemble();
        for (int i = 0; i < n_; ++i) band(kkt_, i, i) += shift;
        factored = factor(kkt_);
      }
      if (!factored) {
        lower_bound_ = std::max(lower_bound_, dual_value(lam_));
        if (lower_bound_ >= huge) return std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible;
        return QpResult::kNotConverged;
      }
    }

    auto direction = [&](const std::vector<double>& rcomp, std::vector<double>& ds,
                         std::vector<double>& dl) {
      for (int i = 0; i < n_; ++i) dv_[i] = -rd_[i];
      for (int r = 0; r < m; ++r) {
        const double t = w_[r] * rp_[r] - rcomp[r] * inv_s_[r];
        const LinearForm& f = rows_[r];
        for (int k = 0; k < f.size; ++k) dv_[f.idx[k]] -= t * f.coef[k];
      }
      back_solve(kkt_, dv_.data());
      for (int r = 0; r < m; ++r) {
        const LinearForm& f = rows_[r];
        double adv = 0.0;
        for (int k = 0; k < f.size; ++k) adv += f.coef[k] * dv_[f.idx[k]];
        dl[r] = w_[r] * (adv + rp_[r]) - rcomp[r] * inv_s_[r];
        ds[r] = -rp_[r] - adv;
      }
    };
    auto max_step = [&](const std::vector<double>& ds, const std::vector<double>& dl) {
      double alpha = 1.0;
      // Divides only where the current step would cross zero (few rows do).
      for (int r = 0; r < m; ++r) {
        if (s_[r] + alpha * ds[r] < 0.0) alpha = -s_[r] / ds[r];
        if (lam_[r] + alpha * dl[r] < 0.0) alpha = -lam_[r] / dl[r];
      }
      return alpha;
    };

    for (int r = 0; r < m; ++r) rc[r] = s_[r] * lam_[r];
    direction(rc, ds_aff, dl_aff);
    const double a_aff = max_step(ds_aff, dl_aff);
    double mu_aff = 0.0;
    for (int r = 0; r < m; ++r) mu_aff += (s_[r] + a_aff * ds_aff[r]) * (lam_[r] + a_aff * dl_aff[r]);
    mu_aff = m > 0 ? mu_aff / m : 0.0;
    const double sigma = mu > 0.0 ? std::pow(mu_aff / mu, 3) : 0.0;
    for (int r = 0; r < m; ++r) rc[r] = s_[r] * lam_[r] + ds_aff[r] * dl_aff[r] - sigma * mu;
    direction(rc, ds_, dl_);
    // The weak-duality bound holds for any λ >= 0. Most nodes of a search end pruned by it,
    // so it is taken on every iteration, at the full Newton step's multipliers (clipped at
    // 0) rather than at the damped iterate: they are nearer the dual optimum. On the stairs
    // the pruned nodes end after 5.9 iterations, against 8.5 with the bound at the iterate
    // from the third iteration on (the code before); the affine predictor's multipliers
    // prune later (8.3 per node QP), both together no sooner than the full step alone.
    lam_full_.resize(m);
    for (int r = 0; r < m; ++r) lam_full_[r] = std::max(0.0, lam_[r] + dl_[r]);
    lower_bound_ = std::max(lower_bound_, dual_value(lam_full_));
    if (lower_bound_ >= huge) return std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible;
    const double alpha = std::min(1.0, 0.99 * max_step(ds_, dl_));
    for (int i = 0; i < n_; ++i) v_[i] += alpha * dv_[i];
    for (int r = 0; r < m; ++r) {
      s_[r] = std::max(s_[r] + alpha * ds_[r], 1e-300);
      lam_[r] = std::max(lam_[r] + alpha * dl_[r], 1e-300);
    }
  }
  lower_bound_ = std::max(lower_bound_, dual_value(lam_));
  if (lower_bound_ >= huge) return std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible;
  return QpResult::kNotConverged;
}

}  // namespace foothold::footstep_planner
