#include "vmnav/core/control/twist_solver.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace vmnav::control {
namespace {
constexpr Real pow2(int e) {
  Real v = 1;
  for (int i = 0; i < (e < 0 ? -e : e); ++i) v = e < 0 ? v / 2 : v * 2;
  return v;
}
// max(|a|, |b|) = m in (kHypotDirectMin, kHypotDirectMax): a^2 + b^2 is a normal number, no
// scaling needed (double: 2^-509 .. 2^511; float: 2^-61 .. 2^63).
constexpr Real kHypotDirectMin = pow2((std::numeric_limits<Real>::min_exponent + 2) / 2);
constexpr Real kHypotDirectMax = pow2((std::numeric_limits<Real>::max_exponent - 2) / 2);
// R^+ z without the SVD, when that is exact: damping 0 and R's condition certified below
// 1 / (2 relative_threshold), so that no singular value is dropped and R^+ = R^-1 (k x k, upper
// triangular). The certificate, with Rs = R / m (m = max |R_ij|, so no square over- or
// underflows):
//   sigma_max(Rs) <= ||Rs||_F,  sigma_min(Rs) >= 1 / ||Rs^-1||_F, hence
//   ||Rs||_F^2 ||Rs^-1||_F^2 < 1 / (2 relative_threshold)^2  =>  sigma_i > 2 relative_threshold sigma_max
// for every i: a factor 2 clear of the threshold, so the rounding of Rs^-1 (relative ~ eps times
// the condition) and of the SVD's own sigma_min cannot decide differently. The Frobenius norms
// overestimate by at most sqrt(k) each: a condition below 1 / (12 relative_threshold) always
// passes (every tick of the recorded runs). Then x = R^-1 z by back substitution. Returns false
// (the caller takes the SVD) when not certified or when anything is not finite.
bool solve_well_conditioned(const Mat6& R, const Vec6& z, Count k, Real relative_threshold, Vec6& xs) {
  Real m = 0;
  for (Count i = 0; i < k; ++i)
    for (Count j = i; j < k; ++j) {
      const Real a = std::abs(R(i, j));
      if (a > m) m = a;
    }
  const Real inv_m = 1 / m;
  if (!(m > 0) || !is_finite(inv_m)) return false;
  // Rs, then Rs^-1 column by column (upper triangular): Rs Y = I.
  Real Rs[6][6] = {};
  Real frob_r = 0;
  for (Count i = 0; i < k; ++i)
    for (Count j = i; j < k; ++j) {
      Rs[i][j] = R(i, j) * inv_m;
      frob_r += Rs[i][j] * Rs[i][j];
    }
  Real frob_inv = 0;
  Real Y[6][6] = {};
  for (Count j = 0; j < k; ++j) {
    if (Rs[j][j] == 0) return false;
    Y[j][j] = 1 / Rs[j][j];
    for (Count i = j - 1; i >= 0; --i) {
      Real acc = 0;
      for (Count l = i + 1; l <= j; ++l) acc += Rs[i][l] * Y[l][j];
      Y[i][j] = -acc / Rs[i][i];
    }
    for (Count i = 0; i <= j; ++i) frob_inv += Y[i][j] * Y[i][j];
  }
  const Real limit = 1 / (4 * relative_threshold * relative_threshold);
  if (!is_finite(frob_inv) || !(frob_r * frob_inv < limit)) return false;
  xs.setZero();
  for (Count j = k - 1; j >= 0; --j) {
    Real acc = z(j);
    for (Count l = j + 1; l < k; ++l) acc -= R(j, l) * xs(l);
    xs(j) = acc / R(j, j);
  }
  return all_finite(xs);
}

}  // namespace

Count dof_indices(DofSelection dof, Count (&indices)[6]) {
  for (Count i = 0; i < 6; ++i) indices[i] = 0;
  switch (dof) {
    case DofSelection::All6:
      for (Count i = 0; i < 6; ++i) indices[i] = i;
      return 6;
    case DofSelection::NoOpticalAxisRotation:
      for (Count i = 0; i < 5; ++i) indices[i] = i;
      return 5;
    case DofSelection::ZAndYaw:
      indices[0] = 2;
      indices[1] = 4;
      return 2;
  }
  return 0;
}

bool valid(const SolverParams& params) {
  return is_finite(params.relative_threshold) && is_finite(params.damping) &&
         params.relative_threshold > 0 && params.relative_threshold < 1 && params.damping >= 0;
}

RowAccumulator::RowAccumulator(DofSelection dof)
    : R_(Mat6::Zero()), z_(Vec6::Zero()), idx_{0, 0, 0, 0, 0, 0}, k_(0), rows_(0),
      non_finite_(false) {
  k_ = dof_indices(dof, idx_);
}

void RowAccumulator::add_row(const RowVec6& L_row, Real e, Real weight) {
  if (!all_finite(L_row) || !is_finite(e) || !is_finite(weight)) {
    non_finite_ = true;
    return;
  }
  // Compact the selected columns, weighted (the row of W L and of W e).
  Real r[6] = {0, 0, 0, 0, 0, 0};
  for (Count j = 0; j < k_; ++j) r[j] = weight * L_row(idx_[j]);
  Real y = weight * e;
  ++rows_;
  // Givens QR update: rotate (R_jj, r_j) so that r_j becomes 0, for j = 0..k-1.
  for (Count j = 0; j < k_; ++j) {
    if (r[j] == 0) continue;
    const Real a = R_(j, j);
    const Real b = r[j];
    const Real m = std::abs(a) > std::abs(b) ? std::abs(a) : std::abs(b);
    // rr = hypot(a, b): directly where a^2 + b^2 can neither overflow nor underflow (every
    // row of the law), scaled by m otherwise; then one division (c, s share 1 / rr).
    Real rr;
    if (m > kHypotDirectMin && m < kHypotDirectMax) {
      rr = std::sqrt(a * a + b * b);
    } else {
      const Real an = a / m;
      const Real bn = b / m;
      rr = m * std::sqrt(an * an + bn * bn);
    }
    const Real inv_rr = 1 / rr;
    const Real c = a * inv_rr;
    const Real s = b * inv_rr;
    R_(j, j) = rr;
    for (Count l = j + 1; l < k_; ++l) {
      const Real t = R_(j, l);
      R_(j, l) = c * t + s * r[l];
      r[l] = c * r[l] - s * t;
    }
    const Real t = z_(j);
    z_(j) = c * t + s * y;
    y = c * y - s * t;
    r[j] = 0;
  }
}

Status RowAccumulator::solve(const SolverParams& params, Vec6& x, Count& rank) const {
  x.setZero();
  rank = 0;
  if (!valid(params)) return Status::InvalidArgument;
  if (non_finite_) return Status::NonFiniteInput;
  if (k_ <= 0 || rows_ <= 0) return Status::Degenerate;
  // eq. (28): x = R^+ z. Without damping and with R certified well conditioned, R^+ = R^-1.
  Vec6 xw;
  if (params.damping == 0 && solve_well_conditioned(R_, z_, k_, params.relative_threshold, xw)) {
    rank = k_;
    for (Count j = 0; j < k_; ++j) x(idx_[j]) = xw(j);
    return Status::Ok;
  }
  // Otherwise R^+ by SVD with the documented threshold / damping.
  Eigen::JacobiSVD<Mat6> svd(R_, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec6& sigma = svd.singularValues();
  const Real sigma_max = sigma(0);
  if (!is_finite(sigma_max)) return Status::NumericalFailure;
  if (!(sigma_max > std::numeric_limits<Real>::min())) return Status::Degenerate;
  const Mat6& U = svd.matrixU();
  const Mat6& V = svd.matrixV();
  Vec6 xs = Vec6::Zero();
  const Real d2 = params.damping * params.damping;
  for (Count i = 0; i < 6; ++i) {
    const Real si = sigma(i);
    if (!(si > params.relative_threshold * sigma_max)) continue;
    ++rank;
    Real uz = 0;
    for (Count r = 0; r < 6; ++r) uz += U(r, i) * z_(r);
    // si / (si^2 + d^2), written so that no square of si is formed: no overflow or underflow
    // for any row scale (the rows' weights are the caller's).
    const Real inv = 1 / (si + d2 / si);
    for (Count r = 0; r < 6; ++r) xs(r) += V(r, i) * (inv * uz);
  }
  if (rank == 0) return Status::Degenerate;
  if (!all_finite(xs)) {
    rank = 0;
    return Status::NumericalFailure;
  }
  for (Count j = 0; j < k_; ++j) x(idx_[j]) = xs(j);
  return Status::Ok;
}

Status saturate_twist(Vec6& twist, Real v_max, Real w_max, Real* scale) {
  if (scale != nullptr) *scale = 0;
  if (!is_finite(v_max) || !is_finite(w_max) || !(v_max > 0) || !(w_max > 0)) {
    twist.setZero();
    return Status::InvalidArgument;
  }
  if (!all_finite(twist)) {
    twist.setZero();
    return Status::NonFiniteInput;
  }
  const Real nv = twist.head<3>().norm();
  const Real nw = twist.tail<3>().norm();
  Real s = 1;
  if (nv > v_max) s = v_max / nv;
  if (nw > w_max && w_max / nw < s) s = w_max / nw;
  if (s < 1) twist *= s;
  if (scale != nullptr) *scale = s;
  return Status::Ok;
}

}  // namespace vmnav::control
