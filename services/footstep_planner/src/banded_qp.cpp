#include "foothold/footstep_planner/banded_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace foothold::footstep_planner {

namespace {

// Calls f with the run's term count as a compile-time constant for the common sizes (the
// loops over a run's terms then unroll and their sums stay in registers), as an int
// otherwise.
template <class F>
inline void with_size(int size, F&& f) {
  switch (size) {
    case 1: f(std::integral_constant<int, 1>()); break;
    case 2: f(std::integral_constant<int, 2>()); break;
    case 3: f(std::integral_constant<int, 3>()); break;
    case 4: f(std::integral_constant<int, 4>()); break;
    case 5: f(std::integral_constant<int, 5>()); break;
    case 6: f(std::integral_constant<int, 6>()); break;
    default: f(size); break;
  }
}

}  // namespace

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
  row_ptr_.assign(1, 0);
  ridx_.clear();
  rcoef_.clear();
  rconst_.clear();
  tags_.clear();
  constant_rows_violated_ = false;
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
  // A row without terms (a height limit between two flat regions) holds or not whatever v
  // is: left out when it holds, and when it does not the problem is infeasible.
  if (form.size == 0) {
    if (form.constant > 0.0) constant_rows_violated_ = true;
    return;
  }
  // Ascending indices let the Newton matrix be accumulated without index tests.
  int idx[LinearForm::kMaxTerms];
  double coef[LinearForm::kMaxTerms];
  for (int a = 0; a < form.size; ++a) {
    idx[a] = form.idx[a];
    coef[a] = form.coef[a];
    for (int b = a; b > 0 && idx[b - 1] > idx[b]; --b) {
      std::swap(idx[b - 1], idx[b]);
      std::swap(coef[b - 1], coef[b]);
    }
  }
  if (form.size > 0 && idx[form.size - 1] - idx[0] > bw_) throw std::logic_error("BandedQp: constraint outside the band");
  ridx_.insert(ridx_.end(), idx, idx + form.size);
  rcoef_.insert(rcoef_.end(), coef, coef + form.size);
  row_ptr_.push_back(static_cast<int>(ridx_.size()));
  rconst_.push_back(form.constant);
  tags_.push_back(tag);
}

void BandedQp::compact() {
  // A variable that no row and no off-diagonal of H couples is its own problem:
  // v_i = -q_i / H_ii. The rest keep their order (so the band's arithmetic stays in the
  // same order) and each compact row's envelope starts at its first coupled column.
  std::vector<int>& coupled = compact_of_;
  coupled.assign(n_, 0);
  for (int t : ridx_) coupled[t] = 1;
  for (int i = 0; i < n_; ++i)
    for (int k = std::max(0, i - bw_); k < i; ++k)
      if (h_[i * (bw_ + 1) + (k - i + bw_)] != 0.0) coupled[i] = coupled[k] = 1;
  live_.clear();
  isolated_objective_ = 0.0;
  for (int i = 0; i < n_; ++i) {
    if (coupled[i]) {
      coupled[i] = static_cast<int>(live_.size());
      live_.push_back(i);
    } else {
      coupled[i] = -1;
      const double hii = h_[i * (bw_ + 1) + bw_];
      if (!(hii > 0.0)) throw std::logic_error("BandedQp: H is not positive definite");
      if (q_[i] != 0.0) isolated_objective_ -= 0.5 * q_[i] * q_[i] / hii;
    }
  }
  nc_ = static_cast<int>(live_.size());
  first_.resize(nc_);
  for (int c = 0; c < nc_; ++c) first_[c] = c;
  for (int c = 0; c < nc_; ++c) {
    const int i = live_[c];
    for (int k = std::max(0, i - bw_); k < i; ++k)
      if (h_[i * (bw_ + 1) + (k - i + bw_)] != 0.0) {
        first_[c] = compact_of_[k];
        break;
      }
  }
  cidx_.resize(ridx_.size());
  const int m = static_cast<int>(rconst_.size());
  for (int r = 0; r < m; ++r) {
    const int b = row_ptr_[r], e = row_ptr_[r + 1];
    for (int t = b; t < e; ++t) cidx_[t] = compact_of_[ridx_[t]];
    if (e > b)
      for (int t = b; t < e; ++t) first_[cidx_[t]] = std::min(first_[cidx_[t]], cidx_[b]);
  }
  run_row_.clear();
  run_size_.clear();
  for (int r = 0; r < m; ++r) {
    const int size = row_ptr_[r + 1] - row_ptr_[r];
    bool same = !run_size_.empty() && run_size_.back() == size;
    if (same) {
      const int* a = &cidx_[row_ptr_[run_row_.back()]];
      const int* b = &cidx_[row_ptr_[r]];
      for (int t = 0; t < size && same; ++t) same = a[t] == b[t];
    }
    if (!same) {
      run_row_.push_back(r);
      run_size_.push_back(size);
    }
  }
  run_row_.push_back(m);
  env_ptr_.resize(nc_ + 1);
  env_off_.resize(nc_);
  env_ptr_[0] = 0;
  for (int c = 0; c < nc_; ++c) {
    env_ptr_[c + 1] = env_ptr_[c] + (c - first_[c] + 1);
    env_off_[c] = env_ptr_[c] - first_[c];
  }
  hc_.assign(env_ptr_[nc_], 0.0);
  qc_.resize(nc_);
  for (int c = 0; c < nc_; ++c) {
    const int i = live_[c];
    qc_[c] = q_[i];
    for (int k = std::max(0, i - bw_); k <= i; ++k) {
      const double hik = h_[i * (bw_ + 1) + (k - i + bw_)];
      if (hik != 0.0 || k == i) env(hc_, c, compact_of_[k]) = hik;
    }
  }
}

bool BandedQp::factor(std::vector<double>& m) {
  // Row by row (L(i, j) for j < i, then L(i, i)); each entry's sum runs over the columns
  // both rows' envelopes hold, in ascending order: the banded Cholesky's arithmetic on its
  // non-zero entries, in the same order.
  double* base = m.data();
  for (int i = 0; i < nc_; ++i) {
    double* li = base + env_off_[i];
    const int fi = first_[i];
    for (int j = fi; j < i; ++j) {
      const double* lj = base + env_off_[j];
      double sum = li[j];
      for (int k = std::max(fi, first_[j]); k < j; ++k) sum -= li[k] * lj[k];
      li[j] = sum / lj[j];
    }
    double d = li[i];
    for (int k = fi; k < i; ++k) d -= li[k] * li[k];
    if (!(d > 0.0)) return false;
    li[i] = std::sqrt(d);
  }
  return true;
}

void BandedQp::back_solve(const std::vector<double>& l, double* x) {
  const double* base = l.data();
  for (int i = 0; i < nc_; ++i) {
    const double* row = base + env_off_[i];
    double sum = x[i];
    for (int k = first_[i]; k < i; ++k) sum -= row[k] * x[k];
    x[i] = sum / row[i];
  }
  // Lᵀ by rows of L (contiguous in the envelope) rather than by its strided columns.
  for (int i = nc_ - 1; i >= 0; --i) {
    const double* row = base + env_off_[i];
    x[i] /= row[i];
    const double xi = x[i];
    for (int k = first_[i]; k < i; ++k) x[k] -= row[k] * xi;
  }
}

// out += sign · Aᵀ y over the working rows: per run of rows on the same variables the
// sum is kept in registers and scattered once.
void BandedQp::add_transpose(const double* y, double sign, double* out) const {
  const int runs = static_cast<int>(run_size_.size());
  for (int k = 0; k < runs; ++k) {
    const int r0 = run_row_[k], r1 = run_row_[k + 1];
    const int* idx = &cidx_[row_ptr_[r0]];
    with_size(run_size_[k], [&](auto sz) {
      const int size = sz;
      double acc[LinearForm::kMaxTerms];
      for (int t = 0; t < size; ++t) acc[t] = 0.0;
      for (int r = r0; r < r1; ++r) {
        const double* c = &rcoef_[row_ptr_[r]];
        for (int t = 0; t < size; ++t) acc[t] += y[r] * c[t];
      }
      for (int t = 0; t < size; ++t) out[idx[t]] += sign * acc[t];
    });
  }
}

// Weak duality: for any λ >= 0, min_v L(v, λ) = -½ (q+u)ᵀH⁻¹(q+u) + Σ λ_i c_i + constant
// with u = Aᵀλ is a lower bound on the QP's optimum, whether or not the iterate converged.
// The bound is also maximised along the ray t·λ (closed form): on an infeasible node λ
// grows along a Farkas direction and that maximum diverges, which certifies infeasibility.
double BandedQp::dual_value(const std::vector<double>& lambda) {
  tmp_.assign(nc_, 0.0);
  add_transpose(lambda.data(), 1.0, tmp_.data());
  double c_lambda = 0.0;
  const int m = static_cast<int>(rconst_.size());
  for (int r = 0; r < m; ++r) c_lambda += lambda[r] * rconst_[r];
  std::vector<double>& z = rhs_;
  z.assign(tmp_.begin(), tmp_.end());
  back_solve(h_chol_, z.data());
  double a = 0.0, qz = 0.0;
  for (int i = 0; i < nc_; ++i) {
    a += tmp_[i] * z[i];
    qz += qc_[i] * z[i];
  }
  const double base = constant_ - 0.5 * q_hinv_q_;
  const double at_lambda = base - qz - 0.5 * a + c_lambda;
  const double beta = c_lambda - qz;
  if (beta <= 0.0) return std::max(at_lambda, base);
  if (a <= 1e-300) return std::numeric_limits<double>::infinity();
  return std::max(at_lambda, base + beta * beta / (2.0 * a));
}

QpResult BandedQp::solve(double cutoff, double stop_gap) {
  const int m = static_cast<int>(rconst_.size());
  const double inf = std::numeric_limits<double>::infinity();
  iterations_ = 0;
  lower_bound_ = -inf;
  objective_ = inf;
  compact();
  const int n = nc_;
  h_chol_ = hc_;
  if (!factor(h_chol_)) throw std::logic_error("BandedQp: H is not positive definite");
  // The full solution: compact variables from the iterate, the others at their minimiser.
  auto expand = [&](QpResult result) {
    v_.resize(n_);
    for (int i = 0; i < n_; ++i) {
      const int c = compact_of_[i];
      v_[i] = c >= 0 ? vc_[c] : -q_[i] / h_[i * (bw_ + 1) + bw_];
    }
    return result;
  };
  if (constant_rows_violated_) {
    lower_bound_ = inf;
    vc_.assign(n, 0.0);
    s_.assign(m, 1.0);
    lam_.assign(m, 0.0);
    return expand(std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible);
  }
  // Start from the unconstrained minimiser with slacks pushed away from zero.
  vc_.assign(qc_.begin(), qc_.end());
  for (double& x : vc_) x = -x;
  back_solve(h_chol_, vc_.data());
  q_hinv_q_ = 0.0;
  for (int i = 0; i < n_; ++i) {
    const int c = compact_of_[i];
    q_hinv_q_ -= c >= 0 ? q_[i] * vc_[c] : q_[i] * (-q_[i] / h_[i * (bw_ + 1) + bw_]);
  }
  const double constant = constant_ + isolated_objective_;
  if (warm_)
    for (int c = 0; c < n; ++c) vc_[c] = v_start_[live_[c]];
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
    const double slack = -row_eval(r, vc_.data());
    s_[r] = std::max(slack, 0.0) + 0.1;
    if (from && tags_[r] >= 0) {
      while (p < from->tags.size() && from->tags[p] < tags_[r]) ++p;
      if (p < from->tags.size() && from->tags[p] == tags_[r]) {
        s_[r] = std::max(from->s[p], 0.3);
        lam_[r] = std::max(from->lam[p], 0.1);
        ++p;
      }
    }
    b_norm = std::max(b_norm, std::abs(rconst_[r]));
  }
  double q_norm = 1.0;
  for (double x : q_) q_norm = std::max(q_norm, std::abs(x));

  rp_.resize(m);
  rd_.resize(n);
  w_.resize(m);
  dv_.resize(n);
  ds_.resize(m);
  dl_.resize(m);
  ds_aff_.resize(m);
  dl_aff_.resize(m);
  av_.resize(m);
  rc_.resize(m);
  inv_s_.resize(m);
  t_.resize(m);
  tmp_.resize(n);
  std::vector<double>& ds_aff = ds_aff_;
  std::vector<double>& dl_aff = dl_aff_;
  std::vector<double>& av = av_;
  std::vector<double>& rc = rc_;
  std::vector<double>& v = vc_;
  const double* hc = hc_.data();
  const int runs = static_cast<int>(run_size_.size());

  const int kMaxIterations = 60;
  const double huge = std::isfinite(cutoff) ? cutoff : 1e10;
  for (int it = 0; it < kMaxIterations; ++it) {
    iterations_ = it + 1;
    // Residuals. H v by the envelope's rows (the lower part and the diagonal) and then
    // its columns (the upper part), so each entry's sum runs in ascending column order.
    double vhv = 0.0, qv = 0.0;
    for (int i = 0; i < n; ++i) {
      const double* row = hc + env_off_[i];
      double sum = 0.0;
      for (int k = first_[i]; k <= i; ++k) sum += row[k] * v[k];
      rd_[i] = sum;
    }
    for (int i = 0; i < n; ++i) {
      const double* row = hc + env_off_[i];
      const double vi = v[i];
      for (int k = first_[i]; k < i; ++k) rd_[k] += row[k] * vi;
    }
    for (int i = 0; i < n; ++i) {
      vhv += v[i] * rd_[i];
      qv += qc_[i] * v[i];
      rd_[i] += qc_[i];
    }
    double rp_max = 0.0, mu = 0.0;
    for (int k = 0; k < runs; ++k) {
      const int r0 = run_row_[k], r1 = run_row_[k + 1];
      const int* idx = &cidx_[row_ptr_[r0]];
      with_size(run_size_[k], [&](auto sz) {
      const int size = sz;
      double vl[LinearForm::kMaxTerms], acc[LinearForm::kMaxTerms];
      for (int t = 0; t < size; ++t) {
        vl[t] = v[idx[t]];
        acc[t] = 0.0;
      }
      for (int r = r0; r < r1; ++r) {
        const double* c = &rcoef_[row_ptr_[r]];
        const double lr = lam_[r];
        double eval = rconst_[r];
        for (int t = 0; t < size; ++t) {
          acc[t] += lr * c[t];
          eval += c[t] * vl[t];
        }
        av[r] = eval - rconst_[r];                // a·v
        rp_[r] = av[r] + rconst_[r] + s_[r];      // a·v + s - b with b = -constant
        rp_max = std::max(rp_max, std::abs(rp_[r]));
        mu += s_[r] * lam_[r];
      }
      for (int t = 0; t < size; ++t) rd_[idx[t]] += acc[t];
      });
    }
    mu = m > 0 ? mu / m : 0.0;
    // lower_bound_ is proven; a point this close to feasible with an objective this close
    // to it says the bound is within stop_gap of the optimum (a node's bound needs no more).
    if (stop_gap > 0.0 && it >= 2 && rp_max <= 1e-6 * b_norm) {
      const double obj = constant + qv + 0.5 * vhv;
      if (obj - lower_bound_ <= stop_gap * std::max(1.0, std::abs(obj))) {
        objective_ = obj;
        return expand(QpResult::kOptimal);
      }
    }
    double rd_max = 0.0;
    for (int i = 0; i < n; ++i) rd_max = std::max(rd_max, std::abs(rd_[i]));
    if (rp_max <= 1e-8 * b_norm && rd_max <= 1e-8 * q_norm && mu <= 1e-10) {
      double obj = constant;
      for (int i = 0; i < n; ++i) {
        const double* row = hc + env_off_[i];
        obj += qc_[i] * v[i];
        for (int k = first_[i]; k < i; ++k) obj += row[k] * v[i] * v[k];
        obj += 0.5 * row[i] * v[i] * v[i];
      }
      objective_ = obj;
      lower_bound_ = std::max(lower_bound_, std::min(obj, dual_value(lam_)));
      return expand(QpResult::kOptimal);
    }

    // Newton matrix H + Aᵀ W A, W = λ / s.
    for (int r = 0; r < m; ++r) {
      inv_s_[r] = 1.0 / s_[r];
      w_[r] = lam_[r] * inv_s_[r];
    }
    // Assembled again rather than copied when the factorisation fails (rarely): the copy
    // cost every iteration a pass over the envelope.
    auto assemble = [&] {
      kkt_.assign(hc_.begin(), hc_.end());
      double* kkt = kkt_.data();
      for (int k = 0; k < runs; ++k) {
        const int r0 = run_row_[k], r1 = run_row_[k + 1];
        const int* idx = &cidx_[row_ptr_[r0]];
        with_size(run_size_[k], [&](auto sz) {
        const int size = sz;
        double acc[LinearForm::kMaxTerms * (LinearForm::kMaxTerms + 1) / 2];
        for (int t = 0; t < size * (size + 1) / 2; ++t) acc[t] = 0.0;
        for (int r = r0; r < r1; ++r) {
          const double* c = &rcoef_[row_ptr_[r]];
          const double wr = w_[r];
          double* out = acc;
          for (int a = 0; a < size; ++a) {
            const double wa = wr * c[a];
            for (int b = 0; b <= a; ++b) *out++ += wa * c[b];
          }
        }
        const double* in = acc;
        for (int a = 0; a < size; ++a) {
          double* row = kkt + env_off_[idx[a]];
          for (int b = 0; b <= a; ++b) row[idx[b]] += *in++;
        }
        });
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
        for (int i = 0; i < n; ++i) env(kkt_, i, i) += shift;
        factored = factor(kkt_);
      }
      if (!factored) {
        lower_bound_ = std::max(lower_bound_, dual_value(lam_));
        if (lower_bound_ >= huge) return expand(std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible);
        return expand(QpResult::kNotConverged);
      }
    }

    auto direction = [&](const std::vector<double>& rcomp, std::vector<double>& ds,
                         std::vector<double>& dl) {
      for (int i = 0; i < n; ++i) dv_[i] = -rd_[i];
      for (int r = 0; r < m; ++r) t_[r] = w_[r] * rp_[r] - rcomp[r] * inv_s_[r];
      add_transpose(t_.data(), -1.0, dv_.data());
      back_solve(kkt_, dv_.data());
      for (int k = 0; k < runs; ++k) {
        const int r0 = run_row_[k], r1 = run_row_[k + 1];
        const int* idx = &cidx_[row_ptr_[r0]];
        with_size(run_size_[k], [&](auto sz) {
          const int size = sz;
          double dvl[LinearForm::kMaxTerms];
          for (int a = 0; a < size; ++a) dvl[a] = dv_[idx[a]];
          for (int r = r0; r < r1; ++r) {
            const double* c = &rcoef_[row_ptr_[r]];
            double adv = 0.0;
            for (int a = 0; a < size; ++a) adv += c[a] * dvl[a];
            dl[r] = w_[r] * (adv + rp_[r]) - rcomp[r] * inv_s_[r];
            ds[r] = -rp_[r] - adv;
          }
        });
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
    // Not on the first iteration: its multipliers are the start's, and 0.4 % of the bench's
    // pruned node QPs ended there (a histogram over the rounded bench: 207 of 46 k), so the
    // back-solve it costs on every QP was not worth it (stairs up and its re-plans: the same
    // nodes, 2.70 G -> 2.67 G instructions).
    if (it > 0) {
      lam_full_.resize(m);
      for (int r = 0; r < m; ++r) lam_full_[r] = std::max(0.0, lam_[r] + dl_[r]);
      lower_bound_ = std::max(lower_bound_, dual_value(lam_full_));
      if (lower_bound_ >= huge) return expand(std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible);
    }
    const double alpha = std::min(1.0, 0.99 * max_step(ds_, dl_));
    for (int i = 0; i < n; ++i) v[i] += alpha * dv_[i];
    for (int r = 0; r < m; ++r) {
      s_[r] = std::max(s_[r] + alpha * ds_[r], 1e-300);
      lam_[r] = std::max(lam_[r] + alpha * dl_[r], 1e-300);
    }
  }
  lower_bound_ = std::max(lower_bound_, dual_value(lam_));
  if (lower_bound_ >= huge) return expand(std::isfinite(cutoff) ? QpResult::kCutoff : QpResult::kInfeasible);
  return expand(QpResult::kNotConverged);
}

}  // namespace foothold::footstep_planner
