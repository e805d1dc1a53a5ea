// Normalized 8-point fundamental matrix and epipoles (fundamental.hpp). METHOD.md section 2:
// "otherwise 8 correspondences are needed (epipolar geometry: fundamental matrix, epipole ...)".
#include "vmnav/core/geometry/fundamental.hpp"

#include <cmath>
#include <limits>

#include <Eigen/SVD>

namespace vmnav {

namespace {

constexpr Real kEps = std::numeric_limits<Real>::epsilon();

// Unit Frobenius norm, largest-magnitude coefficient positive.
bool normalize_fundamental(Mat3& F) {
  const Real norm = std::sqrt(F.cwiseAbs2().sum());
  if (!(norm > 0) || !is_finite(norm)) return false;
  F /= norm;
  Real best = -1, ref = 0;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      if (std::abs(F(r, c)) > best) {
        best = std::abs(F(r, c));
        ref = F(r, c);
      }
    }
  }
  if (ref < 0) F = -F;
  return true;
}

}  // namespace

bool normalize_epipole(Vec3& v) {
  if (!all_finite(v)) {
    v.setZero();
    return false;
  }
  const Real norm = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  if (!(norm > 0) || !is_finite(norm)) {
    v.setZero();
    return false;
  }
  v /= norm;
  Real ref = v.z();
  if (!(std::abs(v.z()) > 64 * kEps)) {
    ref = v.x();
    if (std::abs(v.y()) > std::abs(ref)) ref = v.y();
  }
  if (ref < 0) v = -v;
  return true;
}

namespace {

// The epipoles from an SVD F = U S V^T of a rank-2 F: c_a = V's last column (F c_a = 0),
// c_b = U's (c_b^T F = 0), in epipoles()' convention. False (both 0) when either is not
// finite or zero.
bool epipoles_of_svd(const Mat3& U, const Mat3& V, Vec3& c_a, Vec3& c_b) {
  c_a = V.col(2);
  c_b = U.col(2);
  if (normalize_epipole(c_a) && normalize_epipole(c_b)) return true;
  c_a.setZero();
  c_b.setZero();
  return false;
}

// hypothesis: a RANSAC sample (n = 8), taken only where solve_minimal() certifies rank 8.
Status fundamental_8pt(const Vec2* xa, const Vec2* xb, Count n, ConditionedFundamental& out,
                       bool hypothesis = false) {
  out = ConditionedFundamental{};
  Status s = validate_correspondences(xa, xb, n, 8);
  if (s != Status::Ok) return s;

  Conditioning ca, cb;
  s = detail::hartley_conditioning_of_valid(xa, n, ca);
  if (s != Status::Ok) return s;
  s = detail::hartley_conditioning_of_valid(xb, n, cb);
  if (s != Status::Ok) return s;
  if (ca.spread_ratio <= kDegeneracyTolerance || cb.spread_ratio <= kDegeneracyTolerance) {
    return Status::Degenerate;
  }
  if (count_distinct_points(xa, n, kDegeneracyTolerance / ca.scale, 8) < 8 ||
      count_distinct_points(xb, n, kDegeneracyTolerance / cb.scale, 8) < 8) {
    return Status::Degenerate;
  }

  // Epipolar constraint x_b^T F x_a = 0, f = F row-major: coefficient of F_ij is xb_i xa_j:
  //   [ u x  u y  u  v x  v y  v  x  y  1 ]
  LeastSquares9 ls;
  for (Count i = 0; i < n; ++i) {
    const Vec2 a = ca.apply(xa[i]);
    const Vec2 b = cb.apply(xb[i]);
    const Real x = a.x(), y = a.y(), u = b.x(), v = b.y();
    Vec9 r;
    r << u * x, u * y, u, v * x, v * y, v, x, y, 1;
    ls.add_row(r);
  }
  // F unique (up to scale) only if the design matrix has rank 8: planar scenes and pure
  // rotations give rank <= 6 (a 3-parameter family F = [c_b]x H). The minimal sample
  // (RANSAC's) by back-substitution, more points by certified inverse iteration.
  Vec9 f;
  s = hypothesis ? ls.solve_minimal(f) : ls.solve_rank8(n == 8, f);
  if (s != Status::Ok) return s;

  Mat3 F;
  F << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  // Rank-2 enforcement: F = U diag(s0, s1, 0) V^T (closest rank-2 matrix in Frobenius norm).
  const Eigen::JacobiSVD<Mat3, Eigen::NoQRPreconditioner> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3& fs = svd.singularValues();
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  if (!all_finite(fs) || !all_finite(U) || !all_finite(V)) return Status::NumericalFailure;
  if (!(fs(0) > 0) || fs(1) <= kDegeneracyTolerance * fs(0)) return Status::Degenerate;
  Mat3 F2;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) F2(r, c) = U(r, 0) * fs(0) * V(c, 0) + U(r, 1) * fs(1) * V(c, 1);
  }
  if (!normalize_fundamental(F2)) return Status::NumericalFailure;
  // Its epipoles, the null vectors of F2 (scaling and the sign of F2 do not change them).
  out.has_epipoles = epipoles_of_svd(U, V, out.c_hat_a, out.c_hat_b);
  out.F_hat = F2;
  out.ca = ca;
  out.cb = cb;
  return Status::Ok;
}

}  // namespace

Status estimate_fundamental_8pt_conditioned(const Vec2* xa, const Vec2* xb, Count n,
                                            ConditionedFundamental& out) {
  return fundamental_8pt(xa, xb, n, out);
}

namespace {
Status fundamental_8pt_deconditioned(const Vec2* xa, const Vec2* xb, Count n, bool hypothesis, Mat3& bFa) {
  bFa.setZero();
  ConditionedFundamental cf;
  const Status s = fundamental_8pt(xa, xb, n, cf, hypothesis);
  if (s != Status::Ok) return s;
  return decondition_fundamental(cf, bFa);
}
}  // namespace

Status estimate_fundamental_8pt(const Vec2* xa, const Vec2* xb, Count n, Mat3& bFa) {
  return fundamental_8pt_deconditioned(xa, xb, n, false, bFa);
}

Status estimate_fundamental_hypothesis(const Vec2* xa, const Vec2* xb, Mat3& bFa) {
  return fundamental_8pt_deconditioned(xa, xb, 8, true, bFa);
}

Status decondition_fundamental(const ConditionedFundamental& cf, Mat3& bFa) {
  bFa.setZero();
  // De-conditioning: x_hat_b^T F_hat x_hat_a = x_b^T (Tb^T F_hat Ta) x_a.
  Mat3 F = cf.cb.T().transpose().lazyProduct(cf.F_hat).eval().lazyProduct(cf.ca.T()).eval();
  if (!all_finite(F)) return Status::NumericalFailure;
  if (!normalize_fundamental(F)) return Status::NumericalFailure;
  bFa = F;
  return Status::Ok;
}

Status epipoles(const Mat3& bFa, Vec3& c_a, Vec3& c_b) {
  c_a.setZero();
  c_b.setZero();
  if (!all_finite(bFa)) return Status::NonFiniteInput;
  const Real norm = std::sqrt(bFa.cwiseAbs2().sum());
  if (!(norm > 0) || !is_finite(norm)) return Status::Degenerate;
  const Mat3 F = bFa / norm;
  const Eigen::JacobiSVD<Mat3, Eigen::NoQRPreconditioner> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3& fs = svd.singularValues();
  if (!all_finite(fs)) return Status::NumericalFailure;
  if (!(fs(0) > 0) || fs(1) <= kDegeneracyTolerance * fs(0)) return Status::Degenerate;
  return epipoles_of_svd(svd.matrixU(), svd.matrixV(), c_a, c_b) ? Status::Ok : Status::NumericalFailure;
}

}  // namespace vmnav
