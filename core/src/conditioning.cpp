// Hartley conditioning, input validation, streaming Givens least squares (conditioning.hpp).
#include "vmnav/core/geometry/conditioning.hpp"

#include <cmath>
#include <limits>

#include <Eigen/SVD>

namespace vmnav {

Mat3 Conditioning::T() const {
  Mat3 t;
  t << scale, 0, -scale * centroid.x(), 0, scale, -scale * centroid.y(), 0, 0, 1;
  return t;
}

Mat3 Conditioning::T_inv() const {
  const Real inv = 1 / scale;
  Mat3 t;
  t << inv, 0, centroid.x(), 0, inv, centroid.y(), 0, 0, 1;
  return t;
}

namespace {

// Every coordinate of x[0, n) finite and within +-kMaxAbsCoordinate: one comparison each (it
// is false for NaN and +-inf too), no early exit. The fast path of the checks below, which run
// their ordered tests (NaN first, then the range) only when it fails: the same status, one
// pass over valid input instead of two or three.
bool all_in_range(const Vec2* x, Count n) {
  unsigned out = 0;
  for (Count i = 0; i < n; ++i)
    out |= static_cast<unsigned>(!(std::abs(x[i].x()) <= kMaxAbsCoordinate)) |
           static_cast<unsigned>(!(std::abs(x[i].y()) <= kMaxAbsCoordinate));
  return out == 0;
}

Status check_points(const Vec2* x, Count n) {
  if (all_in_range(x, n)) return Status::Ok;
  for (Count i = 0; i < n; ++i) {
    if (!is_finite(x[i].x()) || !is_finite(x[i].y())) return Status::NonFiniteInput;
  }
  for (Count i = 0; i < n; ++i) {
    if (std::abs(x[i].x()) > kMaxAbsCoordinate || std::abs(x[i].y()) > kMaxAbsCoordinate) {
      return Status::InvalidArgument;
    }
  }
  return Status::Ok;
}

}  // namespace

Status validate_correspondences(const Vec2* xa, const Vec2* xb, Count n, Count n_min) {
  if (xa == nullptr || xb == nullptr || n < 0) return Status::InvalidArgument;
  if (n > kMaxCorrespondences) return Status::CapacityExceeded;
  if (n < n_min) return Status::TooFewPoints;
  if (all_in_range(xa, n) && all_in_range(xb, n)) return Status::Ok;
  // NaN/Inf anywhere first (in both sets), then the range.
  for (Count i = 0; i < n; ++i) {
    if (!is_finite(xa[i].x()) || !is_finite(xa[i].y()) || !is_finite(xb[i].x()) || !is_finite(xb[i].y())) {
      return Status::NonFiniteInput;
    }
  }
  Status s = check_points(xa, n);
  if (s != Status::Ok) return s;
  s = check_points(xb, n);
  return s;
}

Status hartley_conditioning(const Vec2* x, Count n, Conditioning& out) {
  out = Conditioning{};
  if (x == nullptr || n < 0) return Status::InvalidArgument;
  if (n > kMaxCorrespondences) return Status::CapacityExceeded;
  if (n < 1) return Status::TooFewPoints;
  const Status s = check_points(x, n);
  if (s != Status::Ok) return s;
  return detail::hartley_conditioning_of_valid(x, n, out);
}

Status detail::hartley_conditioning_of_valid(const Vec2* x, Count n, Conditioning& out) {
  out = Conditioning{};
  // Centroid (|x| <= 1e15, n <= kMaxCorrespondences: no overflow).
  Real mx = 0, my = 0, mag = 0;
  for (Count i = 0; i < n; ++i) {
    mx += x[i].x();
    my += x[i].y();
    mag += std::abs(x[i].x()) + std::abs(x[i].y());
  }
  const Real inv_n = 1 / static_cast<Real>(n);
  mx *= inv_n;
  my *= inv_n;
  mag *= inv_n;
  // Mean distance to the centroid and the scatter matrix.
  Real mean_d = 0, sxx = 0, sxy = 0, syy = 0;
  for (Count i = 0; i < n; ++i) {
    const Real dx = x[i].x() - mx;
    const Real dy = x[i].y() - my;
    mean_d += std::sqrt(dx * dx + dy * dy);
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  mean_d *= inv_n;
  // Coincident points: the spread is at rounding level of the coordinates' magnitude.
  if (!(mean_d > kDegeneracyTolerance * kDegeneracyTolerance * mag) || !(mean_d > 0)) {
    return Status::Degenerate;
  }
  const Real scale = static_cast<Real>(1.41421356237309504880168872420969808) / mean_d;
  if (!is_finite(scale)) return Status::Degenerate;
  // Spread: principal axis of the 2x2 scatter (conditioned units, no overflow), then the RMS
  // distance to that axis computed point by point (lambda_min from det / lambda_max would
  // carry the rounding error of the cancellation a d - b^2 and never go below ~sqrt(eps)).
  const Real s2 = scale * scale * inv_n;
  const Real a = sxx * s2, b = sxy * s2, d = syy * s2;
  const Real half_tr = (a + d) / 2;
  const Real disc = std::sqrt((a - d) * (a - d) / 4 + b * b);
  const Real lmax = half_tr + disc;
  // Eigenvector of lmax: (b, lmax - a) or (lmax - d, b), whichever is longer.
  Real ex = b, ey = lmax - a;
  const Real fx = lmax - d, fy = b;
  if (fx * fx + fy * fy > ex * ex + ey * ey) {
    ex = fx;
    ey = fy;
  }
  Real en = std::sqrt(ex * ex + ey * ey);
  if (!(en > 64 * std::numeric_limits<Real>::epsilon() * lmax)) {
    // Isotropic scatter (a = d, b = 0): every direction is principal.
    ex = 1;
    ey = 0;
    en = 1;
  }
  Real ratio = 0;
  if (lmax > 0 && en > 0) {
    ex /= en;
    ey /= en;
    Real perp = 0;
    for (Count i = 0; i < n; ++i) {
      const Real dx = (x[i].x() - mx) * scale;
      const Real dy = (x[i].y() - my) * scale;
      const Real r = dx * ey - dy * ex;  // distance to the principal axis
      perp += r * r;
    }
    const Real lmin = perp * inv_n;
    ratio = std::sqrt(lmin / lmax);
    if (ratio > 1) ratio = 1;
  }
  out.scale = scale;
  out.centroid = Vec2(mx, my);
  out.spread_ratio = ratio;
  return Status::Ok;
}

Status hartley_normalize(const Vec2* x, Count n, Mat3& T) {
  Conditioning c;
  const Status s = hartley_conditioning(x, n, c);
  T = (s == Status::Ok) ? c.T() : Mat3::Identity();
  return s;
}

Count count_distinct_points(const Vec2* x, Count n, Real tol, Count stop_at) {
  if (x == nullptr || n <= 0) return 0;
  if (n > kMaxCorrespondences) n = kMaxCorrespondences;
  const Real tol2 = tol * tol;
  Count distinct = 0;
  for (Count i = 0; i < n; ++i) {
    bool seen = false;
    for (Count j = 0; j < i && !seen; ++j) {
      const Real dx = x[i].x() - x[j].x();
      const Real dy = x[i].y() - x[j].y();
      seen = (dx * dx + dy * dy) <= tol2;
    }
    if (!seen) {
      ++distinct;
      if (distinct >= stop_at) return distinct;
    }
  }
  return distinct;
}

namespace {

// ||T^-1||_F^2 of the upper-triangular T restricted to the rows and columns [0, size) other
// than `skip` (-1: none), column by column: T x = e_c by back-substitution. 0 when a diagonal
// entry is 0 (T singular: no finite norm). Both bounds on a smallest singular value use it.
template <class Matrix>
Real triangular_inverse_norm2(const Matrix& T, int size, int skip) {
  Real sum = 0;
  for (int c = 0; c < size; ++c) {
    if (c == skip) continue;
    Real x[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = c; i >= 0; --i) {
      if (i == skip) continue;
      if (!(T(i, i) != 0)) return 0;
      Real s = (i == c) ? 1 : 0;
      for (int j = i + 1; j <= c; ++j) s -= T(i, j) * x[j];
      x[i] = s / T(i, i);
    }
    for (int i = 0; i <= c; ++i) sum += x[i] * x[i];
  }
  return sum;
}

}  // namespace

void LeastSquares9::add_row(const Vec9& row) {
  // Square-root-free Givens (Gentleman 1973): R = D^1/2 U, U unit upper triangular. The row
  // (x, weight w = 1) is rotated into row k of (D, U) for each nonzero x_k:
  //   d' = d + w x_k^2,  c = d / d',  s = w x_k / d',  w <- c w,
  //   x_j <- x_j - x_k u_kj,  u_kj <- c u_kj + s x_j (the old x_j),   j > k,
  // the same R as rotations with square roots, to rounding, without a square root and with
  // 4 instead of 6 flops an entry. Written with q = 1/w and D^-1 kept (inv_d_), so that the
  // chain from one k to the next is one multiply-add and the division waits for nobody:
  //   t = x_k / d = x_k inv_d,  q' = q + x_k t,  c = q / q',  s = t / q',  inv_d' = c inv_d
  // (the same c, s, d' as above, to rounding; the division by d' of the form above was on the
  // chain: ~20 % of a 64-point tick's time went to this function).
  Real x[9];
  for (int k = 0; k < 9; ++k) x[k] = row(k);
  Real q = 1;
#pragma GCC unroll 9
  for (int k = 0; k < 9; ++k) {
    const Real xk = x[k];
    if (xk == 0) continue;
    Real* u = u_[k];
    if (!placed_[k]) {  // an empty row of R (d = 0): c = 0, the row lands here whole, w' = 0
      placed_[k] = true;
      inv_d_[k] = q / (xk * xk);  // d' = w x_k^2
      const Real inv_xk = 1 / xk;  // s = w x_k / d' = 1 / x_k
#pragma GCC unroll 8
      for (int j = k + 1; j < 9; ++j) u[j] = x[j] * inv_xk;
      return;  // nothing of the row is left
    }
    const Real inv_dk = inv_d_[k];
    const Real t = xk * inv_dk;
    const Real q_next = q + xk * t;
    const Real r = 1 / q_next;
    const Real c = q * r;
    const Real s = t * r;
    inv_d_[k] = inv_dk * c;
    q = q_next;
#pragma GCC unroll 8
    for (int j = k + 1; j < 9; ++j) {
      const Real tj = x[j];
      x[j] = tj - xk * u[j];
      u[j] = c * u[j] + s * tj;
    }
  }
}

Mat9 LeastSquares9::R() const {
  Mat9 R = Mat9::Zero();
  for (int k = 0; k < 9; ++k) {
    if (!placed_[k]) continue;  // an empty row
    const Real sk = std::sqrt(1 / inv_d_[k]);  // inv_d_ = 0 (d overflowed): inf, not finite
    R(k, k) = sk;
    for (int j = k + 1; j < 9; ++j) R(k, j) = sk * u_[k][j];
  }
  return R;
}

namespace {

// Columns (p, q) of M times the plane rotation [c s; -s c]: m_p <- c m_p - s m_q,
// m_q <- s m_p + c m_q.
inline void rotate_columns(Mat9& M, int p, int q, Real c, Real s) {
#pragma GCC unroll 9
  for (int i = 0; i < 9; ++i) {
    const Real mp = M(i, p);
    const Real mq = M(i, q);
    M(i, p) = c * mp - s * mq;
    M(i, q) = s * mp + c * mq;
  }
}

}  // namespace

Status LeastSquares9::solve(Vec9& f, Vec9& singular_values) const {
  // One-sided Jacobi (Hestenes): plane rotations J of column pairs (p, q) of G = R, G <- G J,
  // V <- V J, until every pair is orthogonal to working precision; then G = U Sigma, the
  // singular values are the column norms and V holds the right singular vectors. Each
  // rotation zeroes g_p . g_q: with alpha = |g_p|^2, beta = |g_q|^2, gamma = g_p . g_q,
  // zeta = (beta - alpha) / (2 gamma), t = sign(zeta) / (|zeta| + sqrt(1 + zeta^2)) (the smaller
  // root of t^2 + 2 zeta t - 1 = 0), c = 1 / sqrt(1 + t^2), s = c t. About two thirds of the
  // instructions of Eigen's two-sided JacobiSVD<Mat9> (~90 k), as accurate (column by column).
  Mat9 G = R();  // R, formed from (D, U)
  f.setZero();
  singular_values.setZero();
  if (!all_finite(G)) return Status::NumericalFailure;
  Mat9 V = Mat9::Identity();
  const Real tol = 9 * std::numeric_limits<Real>::epsilon();
  const Real tiny = std::numeric_limits<Real>::min();  // the smallest normal number
  bool orthogonal = false;
  for (int sweep = 0; sweep < kSvdMaxSweeps && !orthogonal; ++sweep) {
    orthogonal = true;
    // The squared column norms, formed again each sweep and updated by each rotation between
    // (alpha' = alpha - t gamma, beta' = beta + t gamma): one dot product a pair, not three.
    Real norm2[9];
    for (int j = 0; j < 9; ++j) norm2[j] = G.col(j).squaredNorm();
    for (int p = 0; p < 8; ++p) {
      for (int q = p + 1; q < 9; ++q) {
        const Real alpha = norm2[p];
        const Real beta = norm2[q];
        // A column whose squared norm underflows (an exact null direction) is left as it is:
        // its products are denormal rounding, which no rotation would reduce.
        if (!(alpha >= tiny && beta >= tiny)) continue;
        Real gamma = 0;
#pragma GCC unroll 9
        for (int i = 0; i < 9; ++i) gamma += G(i, p) * G(i, q);
        if (!(std::abs(gamma) > tol * std::sqrt(alpha) * std::sqrt(beta))) continue;
        orthogonal = false;
        const Real zeta = (beta - alpha) / (2 * gamma);
        const Real abs_zeta = std::abs(zeta);
        // Beyond 1e100 zeta^2 could overflow: t = 1 / (2 zeta) to working precision there.
        const Real t_abs = abs_zeta > static_cast<Real>(1e100) ? 1 / (2 * abs_zeta)
                                                                : 1 / (abs_zeta + std::sqrt(1 + zeta * zeta));
        const Real t = zeta >= 0 ? t_abs : -t_abs;
        const Real c = 1 / std::sqrt(1 + t * t);
        const Real s = c * t;
        norm2[p] = alpha - t * gamma;
        norm2[q] = beta + t * gamma;
        rotate_columns(G, p, q, c, s);
        rotate_columns(V, p, q, c, s);
      }
    }
  }
  if (!orthogonal || !all_finite(G) || !all_finite(V)) return Status::NumericalFailure;
  // Column norms, sorted descending (insertion sort of 9 indices; ties keep column order).
  Real norms[9];
  int order[9];
  for (int j = 0; j < 9; ++j) {
    norms[j] = std::sqrt(G.col(j).squaredNorm());
    order[j] = j;
  }
  for (int i = 1; i < 9; ++i) {
    const int o = order[i];
    int k = i;
    for (; k > 0 && norms[order[k - 1]] < norms[o]; --k) order[k] = order[k - 1];
    order[k] = o;
  }
  Vec9 sv;
  for (int k = 0; k < 9; ++k) sv(k) = norms[order[k]];
  const Vec9 v = V.col(order[8]);
  if (!all_finite(sv) || !all_finite(v)) return Status::NumericalFailure;
  f = v / std::sqrt(v.squaredNorm());
  singular_values = sv;
  return Status::Ok;
}

namespace {

// R x for an upper-triangular R (the entries below the diagonal are not read).
Vec9 upper_triangular_times(const Mat9& R, const Vec9& x) {
  Vec9 y;
  for (int i = 0; i < 9; ++i) {
    Real s = 0;
    for (int j = i; j < 9; ++j) s += R(i, j) * x(j);
    y(i) = s;
  }
  return y;
}

// Index of the component of largest magnitude (the first of equals).
int largest_magnitude_index(const Vec9& v) {
  int c = 0;
  for (int k = 1; k < 9; ++k)
    if (std::abs(v(k)) > std::abs(v(c))) c = k;
  return c;
}

// Lower bound of sigma_min(A) for a 9x8 A whose columns before `first_column` are already
// triangular: Givens rotations of rows (i - 1, i), from the bottom up, zero each column below
// its diagonal (from row k + 1 only where A is upper Hessenberg: one rotation a column); then
// with T the triangle, 1 / ||T^-1||_F <= sigma_min(T) = sigma_min(A).
// Returns 0 when T is singular or the result is not finite (no bound).
Real sigma_min_lower_bound_triangularized(Eigen::Matrix<Real, 9, 8>& A, int first_column, bool hessenberg) {
  for (int k = first_column; k < 8; ++k) {
    for (int i = hessenberg ? k + 1 : 8; i > k; --i) {
      const Real a = A(i - 1, k);
      const Real b = A(i, k);
      if (b == 0) continue;
      const Real rho = std::sqrt(a * a + b * b);
      const Real co = a / rho;
      const Real si = b / rho;
      for (int j = k; j < 8; ++j) {
        const Real top = A(i - 1, j);
        const Real bottom = A(i, j);
        A(i - 1, j) = co * top + si * bottom;
        A(i, j) = co * bottom - si * top;
      }
    }
  }
  const Real inv_norm2 = triangular_inverse_norm2(A, 8, -1);  // ||T^-1||_F^2 (0: T singular)
  if (!is_finite(inv_norm2) || !(inv_norm2 > 0)) return 0;
  const Real bound = 1 / std::sqrt(inv_norm2);
  return is_finite(bound) ? bound : 0;
}

// Lower bound of sigma_min(A'), A' = R (upper triangular) without column c (singular values
// interlace when a column is removed): A' is upper Hessenberg from column c on.
Real sigma_min_lower_bound_without_column(const Mat9& R, int c) {
  Eigen::Matrix<Real, 9, 8> A;
  for (int j = 0, k = 0; j < 9; ++j) {
    if (j == c) continue;
    A.col(k++) = R.col(j);
  }
  return sigma_min_lower_bound_triangularized(A, c, true);
}

// Lower bound of sigma_7(R) from the directions orthogonal to the unit vector x. By
// Courant-Fischer, sigma_7 = max over 8-dimensional subspaces S of min over unit y in S of
// ||R y||, so every S gives a lower bound. Removing a column (above) is S = e_c^perp, loose
// unless the null direction v_8 is close to e_c; S = x^perp is close to v_8^perp, where the
// bound is sigma_7 itself, when x is close to v_8 (the iterate of solve_certified()).
// With the Householder reflection P = I - 2 w w^T / (w^T w), w = x + sign(x_c) e_c (c where
// |x_c| is largest, so w^T w >= 2), P e_c = -sign(x_c) x and the other columns of P are an
// orthonormal basis of x^perp: A' = R P without column c, triangularized by Givens rotations
// (T, 8x8 in its first 8 rows), has sigma_min(A') = sigma_min(T) >= 1 / ||T^-1||_F.
// Returns 0 when T is singular or the result is not finite (no bound).
Real sigma_min_lower_bound_orthogonal_to(const Mat9& R, const Vec9& x) {
  const int c = largest_magnitude_index(x);
  Vec9 w = x;
  w(c) += (x(c) >= 0) ? 1 : -1;
  const Real two_over_ww = 2 / w.squaredNorm();
  const Vec9 Rw = upper_triangular_times(R, w);
  Eigen::Matrix<Real, 9, 8> A;  // (R P) e_j = R e_j - (2 w_j / w^T w) R w, j != c
  for (int j = 0, k = 0; j < 9; ++j) {
    if (j == c) continue;
    A.col(k++) = R.col(j) - (two_over_ww * w(j)) * Rw;
  }
  return sigma_min_lower_bound_triangularized(A, 0, false);
}

}  // namespace

Status LeastSquares9::solve_minimal(Vec9& f) const {
  const Mat9 Rm = R();  // R, formed from (D, U)
  f.setZero();
  if (!all_finite(Rm)) return Status::NumericalFailure;
  int empty = -1;
  for (int k = 0; k < 9; ++k) {
    if (Rm(k, k) != 0) continue;
    if (empty >= 0) return Status::Degenerate;  // two empty rows: rank < 8, or fewer rows
    empty = k;
  }
  if (empty < 0) return Status::Degenerate;  // more than 8 rows folded: not minimal
  // ||B^-1||_F over the rows/cols != z (their diagonal entries are not 0: checked above).
  const Real inv_norm2 = triangular_inverse_norm2(Rm, 9, empty);
  const Real r_norm2 = Rm.squaredNorm();
  const bool certified_without_z = is_finite(inv_norm2) && inv_norm2 > 0 &&
                                   inv_norm2 * r_norm2 * kDegeneracyTolerance * kDegeneracyTolerance < 1;
  // The null vector: f(z) = 1, f(j > z) = 0, rows above z by back-substitution.
  Vec9 v = Vec9::Zero();
  v(empty) = 1;
  for (int i = empty - 1; i >= 0; --i) {
    Real s = 0;
    for (int j = i + 1; j <= empty; ++j) s -= Rm(i, j) * v(j);
    v(i) = s / Rm(i, i);
  }
  const Real n = std::sqrt(v.squaredNorm());
  if (!is_finite(n) || !(n > 0)) return certified_without_z ? Status::NumericalFailure : Status::Degenerate;
  if (!certified_without_z) {
    // Removing column z bounds sigma_7 loosely when f(z) is small (B nearly holds the null
    // direction): the same bound without the column of f's largest component instead.
    const int c = largest_magnitude_index(v);
    if (c == empty) return Status::Degenerate;  // that was the bound just failed
    const Real lb = sigma_min_lower_bound_without_column(Rm, c);
    if (!(lb > kDegeneracyTolerance * std::sqrt(r_norm2))) return Status::Degenerate;
  }
  f = v / n;
  return Status::Ok;
}

namespace {

// R^T R of the upper-triangular R: entry (i, j), i <= j, sums rows 0..i of R.
Mat9 normal_matrix(const Mat9& R) {
  Mat9 M;
  for (int i = 0; i < 9; ++i) {
    for (int j = i; j < 9; ++j) {
      Real s = 0;
      for (int k = 0; k <= i; ++k) s += R(k, i) * R(k, j);
      M(i, j) = s;
      M(j, i) = s;
    }
  }
  return M;
}

// T = Q^T A Q, tridiagonal, for the symmetric A (Householder): Q = P_0 P_1 ... P_6 with
// P_k = I - beta_k v_k v_k^T acting on indices k+1..8, v_k left in A(k+1..8, k).
struct Tridiagonal {
  Real d[9];     // diagonal
  Real e[8];     // off-diagonal: T(k+1, k) = T(k, k+1) = e[k]
  Real beta[7];  // 0: no reflection at k
};

void tridiagonalize(Mat9& A, Tridiagonal& t) {
  for (int k = 0; k < 7; ++k) {
    t.d[k] = A(k, k);
    const Real x0 = A(k + 1, k);
    Real tail2 = 0;
    for (int i = k + 2; i < 9; ++i) tail2 += A(i, k) * A(i, k);
    if (tail2 == 0) {  // already tridiagonal in this column
      t.e[k] = x0;
      t.beta[k] = 0;
      continue;
    }
    // P x = alpha e_1 with alpha = -sign(x0) ||x|| (no cancellation in v0 = x0 - alpha).
    const Real norm = std::sqrt(x0 * x0 + tail2);
    const Real alpha = x0 >= 0 ? -norm : norm;
    const Real v0 = x0 - alpha;
    const Real beta = 2 / (v0 * v0 + tail2);
    A(k + 1, k) = v0;
    t.e[k] = alpha;
    t.beta[k] = beta;
    // B <- P B P on the trailing block B = A(k+1.., k+1..): p = beta B v, w = p - (beta/2)(v^T p) v,
    // B <- B - v w^T - w v^T.
    Real p[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    Real vp = 0;
    for (int i = k + 1; i < 9; ++i) {
      Real s = 0;
      for (int j = k + 1; j < 9; ++j) s += A(i, j) * A(j, k);
      p[i] = beta * s;
      vp += A(i, k) * p[i];
    }
    const Real half_beta_vp = beta * vp / 2;
    for (int i = k + 1; i < 9; ++i) p[i] -= half_beta_vp * A(i, k);  // p is w now
    for (int i = k + 1; i < 9; ++i)
      for (int j = k + 1; j < 9; ++j) A(i, j) -= A(i, k) * p[j] + p[i] * A(j, k);
  }
  t.d[7] = A(7, 7);
  t.d[8] = A(8, 8);
  t.e[7] = A(8, 7);
}

// Eigenvalues of T below x (Sturm: the negative pivots of T - x I = L D L^T; exact for a T
// perturbed by a few ulps, Kahan). A pivot smaller than pivmin is taken as -pivmin.
int eigenvalues_below(const Tridiagonal& t, Real x, Real pivmin) {
  int count = 0;
  Real q = t.d[0] - x;
  for (int i = 0;; ++i) {
    if (std::abs(q) < pivmin) q = -pivmin;
    if (q < 0) ++count;
    if (i == 8) return count;
    q = (t.d[i + 1] - x) - t.e[i] * t.e[i] / q;
  }
}

// Gershgorin's interval [lo, hi] of T's eigenvalues (widened by rounding: eigenvalues_below
// is 0 at lo and 9 at hi).
void gershgorin_interval(const Tridiagonal& t, Real pivmin, Real& lo, Real& hi) {
  lo = t.d[0];
  hi = t.d[0];
  for (int i = 0; i < 9; ++i) {
    const Real radius = (i > 0 ? std::abs(t.e[i - 1]) : 0) + (i < 8 ? std::abs(t.e[i]) : 0);
    if (t.d[i] - radius < lo) lo = t.d[i] - radius;
    if (t.d[i] + radius > hi) hi = t.d[i] + radius;
  }
  const Real mag = std::abs(lo) > std::abs(hi) ? std::abs(lo) : std::abs(hi);
  const Real widen = 2 * std::numeric_limits<Real>::epsilon() * mag + pivmin;
  lo -= widen;
  hi += widen;
}

// Narrows [lo, hi], with eigenvalues_below(lo) <= j < eigenvalues_below(hi), around T's j-th
// smallest eigenvalue by bisection, until its width is at most `fraction` of next - hi (next:
// a lower bound of the (j+1)-th eigenvalue above hi) or, without one (next <= hi), of lo (> 0);
// or at rounding level (2 eps |x| + pivmin); or after LeastSquares9::kNormalEquationsBisections
// halvings (bounded).
void bisect_eigenvalue(const Tridiagonal& t, int j, Real pivmin, Real fraction, Real next, Real& lo, Real& hi) {
  const Real eps = std::numeric_limits<Real>::epsilon();
  for (int step = 0; step < LeastSquares9::kNormalEquationsBisections; ++step) {
    const Real width = hi - lo;
    const Real reference = next > hi ? next - hi : lo;
    if (reference > 0 && width <= fraction * reference) return;
    const Real mag = std::abs(lo) > std::abs(hi) ? std::abs(lo) : std::abs(hi);
    const Real mid = lo + width / 2;
    if (!(width > 2 * eps * mag + pivmin) || !(mid > lo && mid < hi)) return;
    if (eigenvalues_below(t, mid, pivmin) > j) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
}

// ||E||, the rounding of the normal matrix and its tridiagonal form (solve_normal_equations()).
Real normal_equations_error(Real r_norm2) {
  return LeastSquares9::kNormalEquationsErrorFactor * std::numeric_limits<Real>::epsilon() * r_norm2;
}

}  // namespace

Status LeastSquares9::solve_normal_equations(Vec9& f) const {
  f.setZero();
  const Mat9 Rm = R();
  if (!all_finite(Rm)) return Status::NumericalFailure;
  const Real r_norm2 = Rm.squaredNorm();  // >= lambda_0 of R^T R
  if (!(r_norm2 > 0) || !is_finite(r_norm2)) return Status::Degenerate;
  Mat9 A = normal_matrix(Rm);
  Tridiagonal t;
  tridiagonalize(A, t);
  Real e2_max = 1;
  for (int i = 0; i < 8; ++i)
    if (t.e[i] * t.e[i] > e2_max) e2_max = t.e[i] * t.e[i];
  const Real pivmin = std::numeric_limits<Real>::min() * e2_max;
  // The computed M and T are R^T R + E: ||E|| <= 9 eps ||R||_F^2 from forming the products,
  // a few n eps ||M|| from the reflections; kNormalEquationsErrorFactor eps ||R||_F^2 bounds
  // both. Then sin angle(f, v_8) <= ||E|| / (lambda_7 - lambda_8 - 2 ||E||) (Davis-Kahan).
  const Real err = normal_equations_error(r_norm2);
  // The bound needs lambda_7 > 2 ||E|| + ||E|| / kNormalEquationsMaxAngle: one Sturm count
  // refuses the rank-deficient and ill-conditioned systems (planar views) before any bisection.
  if (eigenvalues_below(t, 2 * err + err / kNormalEquationsMaxAngle, pivmin) > 1) return Status::Degenerate;
  // lambda_7 in [lo7, hi7] to 1/64 of itself (the gap's bound needs no more), then lambda_8 in
  // [lo8, hi8] below it, to 2^-20 of its distance lo7 - hi8: the shift of the inverse
  // iteration below then contracts by 2^-20 or less a step.
  Real all_lo, all_hi;  // every eigenvalue of T
  gershgorin_interval(t, pivmin, all_lo, all_hi);
  Real lo7 = all_lo, hi7 = all_hi;
  bisect_eigenvalue(t, 1, pivmin, static_cast<Real>(1.0 / 64), lo7, lo7, hi7);
  Real lo8 = all_lo, hi8 = hi7;
  bisect_eigenvalue(t, 0, pivmin, static_cast<Real>(1.0 / 1048576), lo7, lo8, hi8);
  const Real gap = lo7 - hi8 - 2 * err;
  if (!(gap > 0) || !(err <= kNormalEquationsMaxAngle * gap)) return Status::Degenerate;
  // That gap passes the rank test too: lambda_7 > gap >= err / kNormalEquationsMaxAngle, above
  // kDegeneracyTolerance^2 ||R||_F^2 (>= (kDegeneracyTolerance sigma_0)^2) for every Real.
  static_assert(kNormalEquationsErrorFactor * std::numeric_limits<Real>::epsilon() / kNormalEquationsMaxAngle >
                    kDegeneracyTolerance * kDegeneracyTolerance,
                "the angle bound no longer implies the rank test");
  // Inverse iteration on T - s I, s = lo8 <= lambda_8 (no eigenvalue below it: positive
  // semidefinite, L D L^T without pivoting): it contracts by (lambda_8 - s) / (lambda_7 - s)
  // <= (hi8 - lo8) / (lo7 - hi8) <= 2^-20 a step, so 3 steps from (1, ..., 1) end at v_8 to
  // rounding. A pivot at rounding level (s at lambda_8) is lifted to floor: the solve then
  // grows along v_8 only.
  const Real floor = std::numeric_limits<Real>::epsilon() * r_norm2;
  Real dd[9], l[8];
  dd[0] = t.d[0] - lo8;
  for (int i = 0; i < 8; ++i) {
    if (!(dd[i] > floor)) dd[i] = floor;
    l[i] = t.e[i] / dd[i];
    dd[i + 1] = (t.d[i + 1] - lo8) - l[i] * t.e[i];
  }
  if (!(dd[8] > floor)) dd[8] = floor;
  Real y[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  for (int step = 0; step < 3; ++step) {
    for (int i = 1; i < 9; ++i) y[i] -= l[i - 1] * y[i - 1];  // L z = y
    for (int i = 0; i < 9; ++i) y[i] /= dd[i];               // D w = z
    for (int i = 7; i >= 0; --i) y[i] -= l[i] * y[i + 1];    // L^T y = w
    Real n2 = 0;
    for (int i = 0; i < 9; ++i) n2 += y[i] * y[i];
    const Real inv = 1 / std::sqrt(n2);
    if (!is_finite(inv) || !(inv > 0)) return Status::NumericalFailure;
    for (int i = 0; i < 9; ++i) y[i] *= inv;
  }
  // f = Q y = P_0 (P_1 (... P_6 y)).
  Vec9 v;
  for (int i = 0; i < 9; ++i) v(i) = y[i];
  for (int k = 6; k >= 0; --k) {
    if (t.beta[k] == 0) continue;
    Real s = 0;
    for (int i = k + 1; i < 9; ++i) s += A(i, k) * v(i);
    s *= t.beta[k];
    for (int i = k + 1; i < 9; ++i) v(i) -= s * A(i, k);
  }
  const Real vn = std::sqrt(v.squaredNorm());
  if (!is_finite(vn) || !(vn > 0)) return Status::NumericalFailure;
  v /= vn;
  // Checked on R itself: ||R f||^2 within the error of lambda_8 (a vector of another
  // eigenvalue would be off by the gap).
  const Real mu = upper_triangular_times(Rm, v).squaredNorm();
  if (!(mu <= hi8 + 4 * err)) return Status::Degenerate;
  f = v;
  return Status::Ok;
}

Status LeastSquares9::solve_rank8(bool minimal, Vec9& f) const {
  // Each fast solver's certificate implies the rank test below; otherwise the SVD decides.
  if ((minimal ? solve_minimal(f) : solve_certified(f)) == Status::Ok) return Status::Ok;
  if (solve_normal_equations(f) == Status::Ok) return Status::Ok;
  Vec9 sv = Vec9::Zero();
  const Status s = solve(f, sv);
  if (s != Status::Ok) return s;
  if (!(sv(0) > 0) || sv(7) <= kDegeneracyTolerance * sv(0)) return Status::Degenerate;
  return Status::Ok;
}

Status LeastSquares9::solve_certified(Vec9& f) const {
  const Mat9 Rm = R();  // R, formed from (D, U)
  f.setZero();
  if (!all_finite(Rm)) return Status::NumericalFailure;
  Real inv_d[9];
  for (int k = 0; k < 9; ++k) {
    if (!(Rm(k, k) != 0)) return Status::Degenerate;  // R singular: the SVD decides
    inv_d[k] = 1 / Rm(k, k);
  }
  const Real r_norm2 = Rm.squaredNorm();
  const Real r_norm = std::sqrt(r_norm2);  // ||R||_F >= sigma_0
  // Start: R^-1 e_8 (one step of inverse iteration on R from e_8).
  Vec9 x = Vec9::Zero();
  x(8) = inv_d[8];
  for (int i = 7; i >= 0; --i) {
    Real s = 0;
    for (int j = i + 1; j < 9; ++j) s -= Rm(i, j) * x(j);
    x(i) = s * inv_d[i];
  }
  Real gap_bound2 = -1;  // g, once computed
  int extra = -1;        // iterations still to run after the angle bound passed (-1: not yet)
  for (int it = 0; it < kCertifiedMaxIterations; ++it) {
    const Real xn = std::sqrt(x.squaredNorm());
    if (!is_finite(xn) || !(xn > 0)) return Status::Degenerate;
    x /= xn;
    if (extra == 0) {
      f = x;
      return Status::Ok;
    }
    if (extra < 0 && it >= 2) {
      // mu and the residual r = R^T R x - mu x.
      const Vec9 Rx = upper_triangular_times(Rm, x);
      const Real mu = Rx.squaredNorm();
      Real r2 = 0;
      for (int j = 0; j < 9; ++j) {
        Real s = 0;
        for (int i = 0; i <= j; ++i) s += Rm(i, j) * Rx(i);
        const Real rj = s - mu * x(j);
        r2 += rj * rj;
      }
      if (gap_bound2 < 0) {
        Real lb = sigma_min_lower_bound_without_column(Rm, largest_magnitude_index(x));
        // Where removing a column bounds sigma_7 loosely (the rank test fails, or q > 1/4: slow
        // or past kCertifiedMaxContraction), the bound on x^perp, ~3 k instructions. Both are
        // lower bounds of sigma_7: the larger is taken.
        if (!(lb > kDegeneracyTolerance * r_norm) || !(mu / (lb * lb) <= static_cast<Real>(0.25))) {
          const Real lb_perp = sigma_min_lower_bound_orthogonal_to(Rm, x);
          if (lb_perp > lb) lb = lb_perp;
        }
        if (!(lb > kDegeneracyTolerance * r_norm)) return Status::Degenerate;  // rank not certified
        gap_bound2 = lb * lb;
      }
      const Real q = mu / gap_bound2;
      if (!is_finite(q) || !is_finite(r2)) return Status::NumericalFailure;
      if (!(q <= kCertifiedMaxContraction)) return Status::Degenerate;  // too slow: near a double root
      const Real sin_bound = std::sqrt(r2) / (gap_bound2 - mu);
      // The steps left: k more steps contract the tangent by q^k, down to 1e-17 (once sin <
      // 1e-3, tan <= sin / sqrt(1 - sin^2) < 1.000001 sin). Where solve_normal_equations()'s
      // angle bound is met with a factor 2 to spare (its gap lambda_7 - lambda_8 >= g - mu),
      // more than kCertifiedHandOverSteps left hand the system over to it: cheaper than the
      // steps. (Before sin < 1e-3 the steps are counted from sin itself: fewer than are left.)
      const bool tan_bounded = sin_bound < static_cast<Real>(1e-3);
      const bool hand_over =
          normal_equations_error(r_norm2) <= static_cast<Real>(0.5) * kNormalEquationsMaxAngle * (gap_bound2 - mu);
      if (tan_bounded || hand_over) {
        Real tan_k = tan_bounded ? static_cast<Real>(1.000001) * sin_bound : sin_bound;
        const int limit = tan_bounded ? kCertifiedMaxIterations : kCertifiedHandOverSteps + 1;
        int steps = 0;
        while (tan_k > static_cast<Real>(1e-17) && steps < limit) {
          tan_k *= q;
          steps += 1;
        }
        if (hand_over && steps > kCertifiedHandOverSteps) return Status::Degenerate;
        if (tan_bounded) extra = steps;
      }
      if (extra >= 0) {
        if (it + extra >= kCertifiedMaxIterations) return Status::Degenerate;
        if (extra == 0) {
          f = x;
          return Status::Ok;
        }
      }
    }
    // x <- (R^T R)^-1 x: R^T y = x (forward), R z = y (back).
    Vec9 y;
    for (int i = 0; i < 9; ++i) {
      Real s = x(i);
      for (int j = 0; j < i; ++j) s -= Rm(j, i) * y(j);
      y(i) = s * inv_d[i];
    }
    for (int i = 8; i >= 0; --i) {
      Real s = y(i);
      for (int j = i + 1; j < 9; ++j) s -= Rm(i, j) * x(j);
      x(i) = s * inv_d[i];
    }
    if (extra > 0) extra -= 1;
  }
  return Status::Degenerate;
}

}  // namespace vmnav
