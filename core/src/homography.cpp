// Normalized DLT homography (homography.hpp). METHOD.md section 2, plane-induced homography.
#include "vmnav/core/geometry/homography.hpp"

#include <cmath>
#include <limits>

#include "vmnav/core/geometry/conditioning.hpp"

namespace vmnav {

namespace {

constexpr Real kEps = std::numeric_limits<Real>::epsilon();

// Sign convention of homography.hpp, then unit Frobenius norm.
Status normalize_homography(const Vec2& centroid_a, Mat3& H) {
  const Real norm = std::sqrt(H.cwiseAbs2().sum());
  if (!(norm > 0) || !is_finite(norm)) return Status::NumericalFailure;
  H /= norm;
  const Real w = H(2, 0) * centroid_a.x() + H(2, 1) * centroid_a.y() + H(2, 2);
  const Real w_mag = std::abs(H(2, 0) * centroid_a.x()) + std::abs(H(2, 1) * centroid_a.y()) + std::abs(H(2, 2));
  Real sign_ref = w;
  if (!(std::abs(w) > 64 * kEps * w_mag) || w_mag == 0) {
    // Centroid on the line at infinity: make the largest coefficient positive.
    Real best = -1;
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) {
        if (std::abs(H(r, c)) > best) {
          best = std::abs(H(r, c));
          sign_ref = H(r, c);
        }
      }
    }
  }
  if (sign_ref < 0) H = -H;
  return Status::Ok;
}

// The DLT's and the closed form's last steps on H_hat (||Hn||_F = 1, conditioned frames):
// refuse a singular H (rank < 3: maps the plane onto a line or a point), de-condition
// bHa = Tb^-1 Hn Ta, then the output convention.
Status decondition_homography(const Mat3& Hn, const Conditioning& ca, const Conditioning& cb, Mat3& bHa) {
  const Real det = Hn(0, 0) * (Hn(1, 1) * Hn(2, 2) - Hn(1, 2) * Hn(2, 1)) -
                   Hn(0, 1) * (Hn(1, 0) * Hn(2, 2) - Hn(1, 2) * Hn(2, 0)) +
                   Hn(0, 2) * (Hn(1, 0) * Hn(2, 1) - Hn(1, 1) * Hn(2, 0));
  if (std::abs(det) <= kDegeneracyTolerance * kDegeneracyTolerance) return Status::Degenerate;
  Mat3 H = cb.T_inv().lazyProduct(Hn).eval().lazyProduct(ca.T()).eval();
  if (!all_finite(H)) return Status::NumericalFailure;
  const Status s = normalize_homography(ca.centroid, H);
  if (s != Status::Ok) return s;
  if (!all_finite(H)) return Status::NumericalFailure;
  bHa = H;
  return Status::Ok;
}

}  // namespace

Status estimate_homography_dlt(const Vec2* xa, const Vec2* xb, Count n, Mat3& bHa) {
  bHa.setZero();
  Status s = validate_correspondences(xa, xb, n, 4);
  if (s != Status::Ok) return s;

  Conditioning ca, cb;
  s = detail::hartley_conditioning_of_valid(xa, n, ca);
  if (s != Status::Ok) return s;
  s = detail::hartley_conditioning_of_valid(xb, n, cb);
  if (s != Status::Ok) return s;

  // All points collinear in a or in b: H is not determined.
  if (ca.spread_ratio <= kDegeneracyTolerance || cb.spread_ratio <= kDegeneracyTolerance) {
    return Status::Degenerate;
  }

  // Duplicates: at least 4 distinct points in each view (conditioned coordinates).
  {
    // Distinctness is invariant under the similarity T: count on the raw points with the
    // conditioned tolerance mapped back (no n-sized buffer of conditioned points needed).
    const Real tol_a = kDegeneracyTolerance / ca.scale;
    const Real tol_b = kDegeneracyTolerance / cb.scale;
    if (count_distinct_points(xa, n, tol_a, 4) < 4 || count_distinct_points(xb, n, tol_b, 4) < 4) {
      return Status::Degenerate;
    }
  }

  // Minimal case: no three of the four points may be collinear (in a nor in b).
  if (n == 4) {
    for (int skip = 0; skip < 4; ++skip) {
      Vec2 pa[3], pb[3];
      int k = 0;
      for (int i = 0; i < 4; ++i) {
        if (i == skip) continue;
        pa[k] = ca.apply(xa[i]);
        pb[k] = cb.apply(xb[i]);
        ++k;
      }
      if (std::abs(twice_signed_area(pa[0], pa[1], pa[2])) <= kDegeneracyTolerance ||
          std::abs(twice_signed_area(pb[0], pb[1], pb[2])) <= kDegeneracyTolerance) {
        return Status::Degenerate;
      }
    }
  }

  // DLT rows of x_b x (H x_a) = 0 in conditioned coordinates, h = H row-major:
  //   [ 0 0 0  -x -y -1   v x  v y  v ]
  //   [ x y 1   0  0  0  -u x -u y -u ]
  LeastSquares9 ls;
  for (Count i = 0; i < n; ++i) {
    const Vec2 a = ca.apply(xa[i]);
    const Vec2 b = cb.apply(xb[i]);
    const Real x = a.x(), y = a.y(), u = b.x(), v = b.y();
    Vec9 r1, r2;
    r1 << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
    r2 << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    ls.add_row(r1);
    ls.add_row(r2);
  }
  // A unique solution needs rank 8. The minimal sample (4 points: 8 rows) by
  // back-substitution, more points by certified inverse iteration.
  Vec9 h;
  s = ls.solve_rank8(n == 4, h);
  if (s != Status::Ok) return s;

  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return decondition_homography(Hn, ca, cb, bHa);
}

namespace {

// adj(P) for P = [p0 p1 p2] (columns): P adj(P) = det(P) I. Row i of adj(P) is p_j x p_k
// ((i, j, k) cyclic), so adj(P) x = (det[x p1 p2], det[p0 x p2], det[p0 p1 x]).
Mat3 adjugate_of_columns(const Vec3 p[3]) {
  Mat3 A;
  for (int i = 0; i < 3; ++i) {
    const Vec3 r = cross3(p[(i + 1) % 3], p[(i + 2) % 3]);
    A(i, 0) = r.x();
    A(i, 1) = r.y();
    A(i, 2) = r.z();
  }
  return A;
}

}  // namespace

Status estimate_homography_4pt(const Vec2 xa[4], const Vec2 xb[4], Mat3& bHa) {
  bHa.setZero();
  Status s = validate_correspondences(xa, xb, 4, 4);
  if (s != Status::Ok) return s;
  Conditioning ca, cb;
  s = detail::hartley_conditioning_of_valid(xa, 4, ca);
  if (s != Status::Ok) return s;
  s = detail::hartley_conditioning_of_valid(xb, 4, cb);
  if (s != Status::Ok) return s;
  // The projective basis of each view: P = [p0 p1 p2] maps e_i to p_i, and
  // mu = adj(P) p3 = (twice the signed areas of the triples with p3 in place of p_i) gives
  // P diag(mu) (1, 1, 1)^T = det(P) p3. The triple areas are the DLT's minimal-case test: no
  // three of the four points collinear (in conditioned coordinates), in a nor in b.
  Vec3 pa[3], pb[3];
  for (int i = 0; i < 3; ++i) {
    pa[i] = homogeneous(ca.apply(xa[i]));
    pb[i] = homogeneous(cb.apply(xb[i]));
  }
  const Vec3 pa3 = homogeneous(ca.apply(xa[3]));
  const Vec3 pb3 = homogeneous(cb.apply(xb[3]));
  const Mat3 adj_a = adjugate_of_columns(pa);
  const Mat3 adj_b = adjugate_of_columns(pb);
  const Vec3 mu_a = adj_a * pa3;
  const Vec3 mu_b = adj_b * pb3;
  const Real det_a = adj_a.row(0).dot(pa[0].transpose());
  const Real det_b = adj_b.row(0).dot(pb[0].transpose());
  if (std::abs(det_a) <= kDegeneracyTolerance || std::abs(det_b) <= kDegeneracyTolerance) return Status::Degenerate;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(mu_a(i)) <= kDegeneracyTolerance || std::abs(mu_b(i)) <= kDegeneracyTolerance) {
      return Status::Degenerate;
    }
  }
  // A = P_a diag(mu_a) and B = P_b diag(mu_b) map the basis (e_0, e_1, e_2, (1, 1, 1)) onto
  // each view's points (up to scale), so H_hat = B A^-1 ~ P_b diag(mu_b / mu_a) adj(P_a).
  Mat3 Hn;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      Real h = 0;
      for (int i = 0; i < 3; ++i) h += pb[i](r) * (mu_b(i) / mu_a(i)) * adj_a(i, c);
      Hn(r, c) = h;
    }
  }
  const Real hn = std::sqrt(Hn.cwiseAbs2().sum());
  if (!(hn > 0) || !is_finite(hn)) return Status::NumericalFailure;
  Hn /= hn;
  return decondition_homography(Hn, ca, cb, bHa);
}

Status transfer_homography(const Mat3& bHa, const Vec2& xa, Vec2& xb) {
  xb.setZero();
  if (!all_finite(bHa) || !all_finite(xa)) return Status::NonFiniteInput;
  const Real x = xa.x(), y = xa.y();
  const Real w = bHa(2, 0) * x + bHa(2, 1) * y + bHa(2, 2);
  const Real w_mag = std::abs(bHa(2, 0) * x) + std::abs(bHa(2, 1) * y) + std::abs(bHa(2, 2));
  if (!(std::abs(w) > 64 * kEps * w_mag) || !(w_mag > 0)) return Status::Degenerate;
  const Real u = (bHa(0, 0) * x + bHa(0, 1) * y + bHa(0, 2)) / w;
  const Real v = (bHa(1, 0) * x + bHa(1, 1) * y + bHa(1, 2)) / w;
  if (!is_finite(u) || !is_finite(v)) return Status::Degenerate;
  xb = Vec2(u, v);
  return Status::Ok;
}

}  // namespace vmnav
