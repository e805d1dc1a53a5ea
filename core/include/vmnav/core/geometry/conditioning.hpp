// vmnav/core/geometry/conditioning.hpp -- shared helpers of the geometric estimators:
// input validation, Hartley conditioning of a 2D point set, and the streaming 9-column
// least-squares accumulator (Givens QR R-factor) used by the homography DLT and the
// 8-point fundamental matrix.
//
// Conditioning (Hartley, "In defense of the eight-point algorithm", PAMI 1997):
//     x_hat = T x,   T = [ s 0 -s*m_x ; 0 s -s*m_y ; 0 0 1 ]
// with m the centroid of the points and s = sqrt(2) / (mean distance of the points to m), so
// the conditioned points have centroid 0 and mean distance sqrt(2). T is affine (last row
// 0 0 1): a homogeneous point with third coordinate 1 keeps third coordinate 1.
//
// No heap, no exceptions, bounded loops (n <= kMaxCorrespondences).
#pragma once

#include <Eigen/Core>

#include "vmnav/core/config.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav {

using Vec9 = Eigen::Matrix<Real, 9, 1>;
using Mat9 = Eigen::Matrix<Real, 9, 9>;

/// Largest accepted |coordinate| of an input point (pixel or normalized). Beyond it (e.g. a
/// "point at infinity" written as 1e300) the products of the DLT rows lose every significant
/// digit or overflow: the estimators return Status::InvalidArgument.
constexpr Real kMaxAbsCoordinate = static_cast<Real>(1e15);

/// Relative tolerance of the degeneracy tests (rank, collinearity, coincidence), in the
/// conditioned coordinates (unit scale): 1e-8 for double, 3e-4 for float (about sqrt(eps)).
/// Noise-free degenerate inputs give ~1e-15 (double); generic inputs give O(1e-2 .. 1).
#if defined(VMNAV_REAL_FLOAT) && VMNAV_REAL_FLOAT
constexpr Real kDegeneracyTolerance = static_cast<Real>(3e-4);
#else
constexpr Real kDegeneracyTolerance = static_cast<Real>(1e-8);
#endif

/// Hartley conditioning of one point set: x_hat = scale * (x - centroid).
struct Conditioning {
  Real scale{1};                 ///< s = sqrt(2) / mean distance to the centroid (> 0).
  Vec2 centroid{Vec2::Zero()};   ///< m, the centroid of the input points.
  /// sqrt(lambda_min / lambda_max) of the 2x2 scatter matrix of the points, in [0, 1]:
  /// 0 when all the points are collinear (or coincident), 1 for an isotropic cloud.
  Real spread_ratio{0};

  /// x_hat = s (x - m).
  Vec2 apply(const Vec2& x) const { return Vec2(scale * (x.x() - centroid.x()), scale * (x.y() - centroid.y())); }
  /// T = [ s 0 -s m_x ; 0 s -s m_y ; 0 0 1 ].
  Mat3 T() const;
  /// T^-1 = [ 1/s 0 m_x ; 0 1/s m_y ; 0 0 1 ].
  Mat3 T_inv() const;
};

/// Validates a correspondence set (xa[i] <-> xb[i], i < n). Checks, in this order:
///   - xa or xb null, or n < 0                      -> Status::InvalidArgument
///   - n > kMaxCorrespondences                       -> Status::CapacityExceeded
///   - n < n_min                                     -> Status::TooFewPoints
///   - a coordinate NaN or +-Inf                     -> Status::NonFiniteInput
///   - a coordinate with |v| > kMaxAbsCoordinate     -> Status::InvalidArgument
/// Otherwise Status::Ok. xb may equal xa (a single set is validated then).
Status validate_correspondences(const Vec2* xa, const Vec2* xb, Count n, Count n_min);

/// Hartley conditioning of the n points x[0..n-1] (see the file comment).
/// Returns:
///   - Status::InvalidArgument   x null, n < 0, or a |coordinate| > kMaxAbsCoordinate
///   - Status::CapacityExceeded  n > kMaxCorrespondences
///   - Status::TooFewPoints      n < 1
///   - Status::NonFiniteInput    a coordinate is NaN/Inf
///   - Status::Degenerate        all the points coincide (mean distance 0 relative to the
///                               coordinates' magnitude)
/// On failure `out` is the identity conditioning (scale 1, centroid 0, spread_ratio 0).
Status hartley_conditioning(const Vec2* x, Count n, Conditioning& out);

namespace detail {
/// hartley_conditioning() without its argument checks, for points that validate_correspondences()
/// has just accepted (x non-null, 1 <= n <= kMaxCorrespondences, every coordinate finite and
/// within kMaxAbsCoordinate): the estimators check their inputs once, not three times. Then the
/// same result and statuses (Ok or Degenerate); on other inputs the behaviour is unspecified.
Status hartley_conditioning_of_valid(const Vec2* x, Count n, Conditioning& out);
}  // namespace detail

/// Same as hartley_conditioning(), returning the 3x3 matrix T (x_hat ~ T x).
/// On failure T = identity. Same statuses.
Status hartley_normalize(const Vec2* x, Count n, Mat3& T);

/// Number of distinct points among x[0..n-1]: two points are the same when their distance is
/// <= tol (the caller's units; use conditioned points and kDegeneracyTolerance). O(n^2),
/// bounded by kMaxCorrespondences^2 / 2. Returns 0 if x is null or n <= 0; it stops counting
/// at `stop_at` (pass the number you need, e.g. 4, to make it cheap).
Count count_distinct_points(const Vec2* x, Count n, Real tol, Count stop_at);

/// Twice the signed area of the triangle (p, q, r): (q - p) x (r - p).
inline Real twice_signed_area(const Vec2& p, const Vec2& q, const Vec2& r) {
  return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
}

/// a x b for 3-vectors (explicit, no Eigen/Geometry).
inline Vec3 cross3(const Vec3& a, const Vec3& b) {
  return Vec3(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
}

/// Homogeneous (x, y, 1).
inline Vec3 homogeneous(const Vec2& x) { return Vec3(x.x(), x.y(), 1); }

/// Streaming least squares for A f = 0 with 9 unknowns: the rows of A are folded one at a time
/// into the upper-triangular R of A = Q R by square-root-free Givens rotations (R = D^1/2 U), so
/// A (2n x 9 for the DLT) is never stored: R^T R = A^T A, and R has the singular values and
/// right singular vectors of A, without the squared condition number of A^T A. 90 Reals of
/// state.
class LeastSquares9 {
 public:
  LeastSquares9() = default;
  /// Folds one row of A into R. O(81) flops, no square root, no allocation.
  void add_row(const Vec9& row);
  /// The 9x9 upper-triangular factor R = D^1/2 U (diagonal >= 0), formed from the state.
  Mat9 R() const;

  /// Unit right singular vector of the smallest singular value of A (the least-squares
  /// solution of A f = 0, ||f|| = 1), and the singular values of A, descending.
  /// One-sided Jacobi on R (column rotations until every pair is orthogonal to 9 eps;
  /// bounded: kSvdMaxSweeps sweeps of the 36 pairs, quadratic convergence takes far fewer):
  /// ~60 k instructions a call, against ~90 k for Eigen's two-sided JacobiSVD<Mat9> (measured
  /// on a noisy exp1 run). Fixed size, no heap.
  /// Returns Status::NumericalFailure if R or the result is not finite, or the sweeps did not
  /// converge (f = 0, sv = 0 then).
  Status solve(Vec9& f, Vec9& singular_values) const;
  static constexpr int kSvdMaxSweeps = 30;

  /// The exactly determined case (8 rows folded, as a RANSAC minimal sample: 4 points for a
  /// homography, 8 for F): the null vector of A by back-substitution in R, ~40 flops instead
  /// of the 9x9 SVD (~60 k instructions). Folding 8 rows leaves exactly one row of R empty
  /// (R(z,z) = 0, a row is only ever placed on an empty diagonal), so f(z) = 1, f(j > z) = 0
  /// and the rows above z give the rest. Unit norm, sign as it comes.
  /// Accepted only when a guaranteed bound passes solve()'s rank test: with B the 8x8
  /// triangle of R without row and column z, sigma_7(A) >= sigma_min(B) >= 1 / ||B^-1||_F
  /// (removing a column never raises a singular value) and sigma_0(A) <= ||R||_F, so
  /// ||B^-1||_F ||R||_F < 1 / kDegeneracyTolerance implies sigma_7 > kDegeneracyTolerance
  /// sigma_0. B^-1 costs 8 more back-substitutions (~300 flops).
  /// That bound is loose when f(z) is small (B then nearly holds the null direction); where it
  /// fails, the same test with A' = R without the column c of f's largest component instead
  /// (as solve_certified(): R' re-triangularized by <= 8 Givens rotations, 1 / ||R'^-1||_F >
  /// kDegeneracyTolerance ||R||_F). exp1 and exp3 noise-free: every sample this no longer
  /// sends to the SVD had sigma_7 / sigma_0 <= ~1e-7 (at the tolerance) or was now certified.
  /// Returns Degenerate when not exactly one row is empty or neither bound passes (the
  /// caller then decides with solve() and its singular values, or skips the sample),
  /// NumericalFailure if not finite. f = 0 on failure.
  Status solve_minimal(Vec9& f) const;

  /// The overdetermined case (the refits, every tick's estimates): the same null vector as
  /// solve() by inverse iteration on R^T R (two triangular solves an iteration, ~250 flops,
  /// instead of the ~60 k instructions of the SVD), accepted only when certified:
  ///   - gap: sigma_7(A) >= sigma_min(A'), A' = R without the column c where |f(c)| is
  ///     largest (singular values interlace when a column is removed), and
  ///     sigma_min(A') >= 1 / ||R'^-1||_F with R' the re-triangularized A' (8 Givens rotations
  ///     at most, 8 back-substitutions); so lambda_8 of R^T R >= g = 1 / ||R'^-1||_F^2.
  ///     Where that bound is loose (its rank test fails, or it gives q > 1/4), also the bound on the
  ///     directions orthogonal to the iterate (Courant-Fischer: sigma_7 >= min over unit y
  ///     orthogonal to f of ||R y||, R times a Householder basis of f^perp, triangularized:
  ///     ~3 k instructions), close to sigma_7 itself once f is close to v_8; the larger bound
  ///     is g.
  ///   - angle: for the unit iterate f with mu = ||R f||^2 and r = R^T R f - mu f,
  ///     sin angle(f, v_8) <= ||r|| / (g - mu) (Davis-Kahan); the iteration then contracts
  ///     the tangent by q = mu / g (>= (sigma_8 / sigma_7)^2) each step, so it runs until the
  ///     tangent bound times q^k is below 1e-17 (bounded: kCertifiedMaxIterations).
  ///   - rank: 1 / ||R'^-1||_F > kDegeneracyTolerance ||R||_F (>= sigma_0) implies solve()'s
  ///     rank test sigma_7 > kDegeneracyTolerance sigma_0.
  /// In noisy views sigma_8 (the residual) is often within a factor 2 of sigma_7: q up to
  /// kCertifiedMaxContraction is iterated (~110 iterations at 0.7; a solve so certified took
  /// ~35 k instructions on average in a noisy exp1 run, against ~60 k for solve()).
  /// Unit norm, sign as it comes. Returns Ok; Degenerate when a zero diagonal entry of R,
  /// the rank bound, a slow contraction (q > kCertifiedMaxContraction) or the iteration bound
  /// leaves it uncertified, or when the hand-over below applies (the caller then decides with
  /// solve_normal_equations() or solve()); NumericalFailure if not finite. f = 0 unless Ok.
  /// Hand-over: where more than kCertifiedHandOverSteps steps are left and the normal
  /// equations' angle bound (below) holds with a factor 2 to spare on g - mu, it returns
  /// Degenerate at once: solve_normal_equations() (~10-16 k instructions) is cheaper than those
  /// steps. Noisy exp1 recordings: 2.1-2.5 % fewer instructions in all, p99 tick 7-9 % fewer,
  /// every output bit for bit the same (the two solves' vectors differ by rounding, which
  /// reached no output there); 20 steps measured best of 10 to 60. The noise-free runs are
  /// not handed over (pinned hashes unchanged).
  Status solve_certified(Vec9& f) const;
  static constexpr int kCertifiedMaxIterations = 128;
  static constexpr int kCertifiedHandOverSteps = 20;
  static constexpr Real kCertifiedMaxContraction = static_cast<Real>(0.7);

  /// Where solve_certified() cannot certify (noisy views: sigma_8 within a factor ~1.2-2 of
  /// sigma_7, which its gap bound cannot separate), but the 8 largest directions are well
  /// conditioned (noisy 8-point fits: sigma_7 / sigma_0 ~ 0.1): the eigenvector of the
  /// smallest eigenvalue of the normal matrix M = R^T R, ~10 k instructions against solve()'s
  /// ~57 k. M is tridiagonalized (Householder, T = Q^T M Q), lambda_8 and lambda_7 of T
  /// bracketed by Sturm bisection (at most kNormalEquationsBisections halvings each), the vector found by
  /// inverse iteration on T - lo_8 I (positive semidefinite: lo_8 <= lambda_8; 3 steps) and
  /// taken back by Q. Forming M squares R's condition, so it is accepted only where the
  /// angle bound ||E|| / (lambda_7 - lambda_8 - 2 ||E||), ||E|| = kNormalEquationsErrorFactor
  /// eps ||R||_F^2 (M's and T's rounding), is at most kNormalEquationsMaxAngle (1e-10 for
  /// double: such a gap is far above the rank test's tolerance, which it therefore passes),
  /// and ||R f||^2 is within 4 ||E|| of lambda_8 (checked on R). solve()'s answer differs from
  /// it by that angle at most (~1e-13 for solve() itself). Unit norm, sign as it comes.
  /// Returns Ok; Degenerate (the bound or the check fails: the caller then decides with
  /// solve()); NumericalFailure if not finite. f = 0 unless Ok. Fixed size, no heap.
  Status solve_normal_equations(Vec9& f) const;
  static constexpr Real kNormalEquationsErrorFactor = 81;
  static constexpr int kNormalEquationsBisections = 128;
#if defined(VMNAV_REAL_FLOAT) && VMNAV_REAL_FLOAT
  static constexpr Real kNormalEquationsMaxAngle = static_cast<Real>(1e-3);
#else
  static constexpr Real kNormalEquationsMaxAngle = static_cast<Real>(1e-10);
#endif

  /// The null vector of a system that must have rank 8 (the 8-point F, the homography DLT):
  /// solve_minimal() when `minimal` (exactly 8 rows folded: RANSAC's samples), else
  /// solve_certified(); when that cannot certify its answer, solve_normal_equations(), and
  /// where that refuses, solve() (the SVD) and its rank test sigma_7 > kDegeneracyTolerance
  /// sigma_0 decide. Returns Ok; Degenerate (rank below 8: a planar scene or a pure rotation
  /// for F, collinear points for H); NumericalFailure.
  Status solve_rank8(bool minimal, Vec9& f) const;

 private:
  Real inv_d_[9]{};      ///< D^-1: 1 / R(k, k)^2 where placed_[k]
  bool placed_[9]{};     ///< a row of A has been placed on row k of R (else R's row k is 0)
  Real u_[9][9]{};       ///< U above its unit diagonal, row by row (square-root-free Givens)
};

}  // namespace vmnav
