// Point transfer with parallax (transfer.hpp). METHOD.md section 2, eq. (1), (3), (4).
#include "vmnav/core/geometry/transfer.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/geometry/homography.hpp"

namespace vmnav {

namespace {

constexpr Real kEps = std::numeric_limits<Real>::epsilon();

Real norm3(const Vec3& v) { return std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z()); }
Real dot3(const Vec3& a, const Vec3& b) { return a.x() * b.x() + a.y() * b.y() + a.z() * b.z(); }

// [c]x F (explicit loops: no GEMM path).
Mat3 skew_times(const Vec3& c, const Mat3& F) {
  Mat3 A;
  for (int j = 0; j < 3; ++j) {
    const Vec3 col(F(0, j), F(1, j), F(2, j));
    const Vec3 r = cross3(c, col);
    A(0, j) = r.x();
    A(1, j) = r.y();
    A(2, j) = r.z();
  }
  return A;
}

Vec3 mul(const Mat3& H, const Vec3& x) {
  return Vec3(H(0, 0) * x.x() + H(0, 1) * x.y() + H(0, 2) * x.z(),
              H(1, 0) * x.x() + H(1, 1) * x.y() + H(1, 2) * x.z(),
              H(2, 0) * x.x() + H(2, 1) * x.y() + H(2, 2) * x.z());
}

bool refs_valid(const Count ref[4], Count n) {
  for (int i = 0; i < 4; ++i) {
    if (ref[i] < 0 || ref[i] >= n) return false;
    for (int j = 0; j < i; ++j) {
      if (ref[i] == ref[j]) return false;
    }
  }
  return true;
}

// The plane homography of the 3 conditioned reference points from the conditioned F.
// Outputs H_hat (unit Frobenius) and c_hat_b (unit).
Status conditioned_plane(const ConditionedFundamental& cf, const Vec2* xa, const Vec2* xb,
                         const Count tri[3], Mat3& H_hat, Vec3& c_hat_b) {
  if (cf.has_epipoles) {
    c_hat_b = cf.c_hat_b;  // the estimate's own (ConditionedFundamental)
  } else {
    Vec3 c_hat_a;
    const Status s = epipoles(cf.F_hat, c_hat_a, c_hat_b);
    if (s != Status::Ok) return s;
  }
  Vec2 pa[3], pb[3];
  for (int i = 0; i < 3; ++i) {
    pa[i] = cf.ca.apply(xa[tri[i]]);
    pb[i] = cf.cb.apply(xb[tri[i]]);
  }
  return plane_homography_from_fundamental(cf.F_hat, c_hat_b, pa, pb, H_hat);
}

// Triangle search over at most this many hull points exhaustively (C(24, 3) = 2024 triplets);
// above it (points in convex position, e.g. a ring of targets) the O(n)-a-round greedy search.
constexpr Count kMaxHullExhaustive = 24;
static_assert(kMaxCorrespondences <= 32767, "hull indices are int16");

// A superset of the vertices of the convex hull of xa[0..n) (Andrew's monotone chain), as
// indices in increasing order; returns their number. A point is dropped only when it is inside
// by more than a relative 1e-12 (area units of the bounding box): near-collinear hull points stay,
// so the triangle search over the result finds the exhaustive search's triangle (the largest
// triangle of a point set has its vertices on the hull: the area is convex in each vertex).
// O(n^2) (insertion sort, n <= kMaxCorrespondences), no heap.
Count convex_hull_superset(const Vec2* xa, Count n, std::int16_t hull[kMaxCorrespondences]) {
  std::int16_t order[kMaxCorrespondences];
  Real x_min = xa[0].x(), x_max = xa[0].x(), y_min = xa[0].y(), y_max = xa[0].y();
  for (Count i = 0; i < n; ++i) {  // sorted by (x, y); equal points keep their index order
    Count pos = i;
    while (pos > 0 && (xa[order[pos - 1]].x() > xa[i].x() ||
                       (xa[order[pos - 1]].x() == xa[i].x() && xa[order[pos - 1]].y() > xa[i].y()))) {
      order[pos] = order[pos - 1];
      --pos;
    }
    order[pos] = static_cast<std::int16_t>(i);
    if (xa[i].x() < x_min) x_min = xa[i].x();
    if (xa[i].x() > x_max) x_max = xa[i].x();
    if (xa[i].y() < y_min) y_min = xa[i].y();
    if (xa[i].y() > y_max) y_max = xa[i].y();
  }
  const Real extent = (x_max - x_min > y_max - y_min) ? x_max - x_min : y_max - y_min;
  const Real tolerance = static_cast<Real>(1e-12) * extent * extent;
  bool on_hull[kMaxCorrespondences] = {};
  std::int16_t chain[kMaxCorrespondences];
  for (int side = 0; side < 2; ++side) {  // lower chain left to right, upper right to left
    Count size = 0;
    for (Count q = 0; q < n; ++q) {
      const std::int16_t i = order[side == 0 ? q : n - 1 - q];
      while (size >= 2 && twice_signed_area(xa[chain[size - 2]], xa[chain[size - 1]], xa[i]) < -tolerance) --size;
      chain[size++] = i;
    }
    for (Count q = 0; q < size; ++q) on_hull[chain[q]] = true;
  }
  Count h = 0;
  for (Count i = 0; i < n; ++i)
    if (on_hull[i]) hull[h++] = static_cast<std::int16_t>(i);
  return h;
}

// Farthest-point seed, then single-vertex swaps (each round O(n)), bounded rounds.
Real largest_triangle_greedy(const Vec2* xa, Count n, const Vec2& centroid, Count tri[3]) {
  Count i0 = 0;
  Real best_d = -1;
  for (Count i = 0; i < n; ++i) {
    const Real d = (xa[i] - centroid).squaredNorm();
    if (d > best_d) {
      best_d = d;
      i0 = i;
    }
  }
  Count i1 = (i0 == 0) ? 1 : 0;
  best_d = -1;
  for (Count i = 0; i < n; ++i) {
    const Real d = (xa[i] - xa[i0]).squaredNorm();
    if (i != i0 && d > best_d) {
      best_d = d;
      i1 = i;
    }
  }
  tri[0] = i0;
  tri[1] = i1;
  tri[2] = -1;
  Real best = -1;
  for (Count i = 0; i < n; ++i) {
    if (i == i0 || i == i1) continue;
    const Real a = std::abs(twice_signed_area(xa[i0], xa[i1], xa[i]));
    if (a > best) {
      best = a;
      tri[2] = i;
    }
  }
  for (int round = 0; round < 8; ++round) {
    bool improved = false;
    for (int v = 0; v < 3; ++v) {
      const Count p = tri[(v + 1) % 3];
      const Count q = tri[(v + 2) % 3];
      for (Count i = 0; i < n; ++i) {
        if (i == p || i == q || i == tri[v]) continue;
        const Real a = std::abs(twice_signed_area(xa[p], xa[q], xa[i]));
        if (a > best) {
          best = a;
          tri[v] = i;
          improved = true;
        }
      }
    }
    if (!improved) break;
  }
  return best;
}

// The largest triangle of xa (twice its area): the exhaustive search over the hull's points,
// in increasing index order with the same area expression, so the same triangle as the
// exhaustive search over all n points (first of the largest in (i, j, k) order) at O(n^2 + h^3)
// instead of O(n^3); above kMaxHullExhaustive hull points, the greedy search (a local maximum).
Real largest_triangle(const Vec2* xa, Count n, const Vec2& centroid, Count tri[3]) {
  std::int16_t hull[kMaxCorrespondences];
  const Count h = convex_hull_superset(xa, n, hull);
  if (h > kMaxHullExhaustive) return largest_triangle_greedy(xa, n, centroid, tri);
  Real best = -1;
  for (Count a = 0; a < h; ++a) {
    for (Count b = a + 1; b < h; ++b) {
      for (Count c = b + 1; c < h; ++c) {
        const Real area = std::abs(twice_signed_area(xa[hull[a]], xa[hull[b]], xa[hull[c]]));
        if (area > best) {
          best = area;
          tri[0] = hull[a];
          tri[1] = hull[b];
          tri[2] = hull[c];
        }
      }
    }
  }
  return best;
}

}  // namespace

Status plane_homography_from_fundamental(const Mat3& bFa, const Vec3& c_b, const Vec2 xa[3],
                                         const Vec2 xb[3], Mat3& bHa) {
  bHa.setZero();
  if (xa == nullptr || xb == nullptr) return Status::InvalidArgument;
  if (!all_finite(bFa) || !all_finite(c_b)) return Status::NonFiniteInput;
  for (int i = 0; i < 3; ++i) {
    if (!all_finite(xa[i]) || !all_finite(xb[i])) return Status::NonFiniteInput;
  }
  const Real cn = norm3(c_b);
  if (!(cn > 0)) return Status::Degenerate;
  // A = [c_b]x bFa: bFa = [c_b]x H for every plane homography H, and A is one of them
  // (up to the c_b v^T term: H = A + c_b v^T).
  const Mat3 A = skew_times(c_b, bFa);
  // s_i = v^T x_ai from x_bi x (A x_ai + c_b s_i) = 0 (least squares over the 3 components).
  Real s[3];
  for (int i = 0; i < 3; ++i) {
    const Vec3 xah = homogeneous(xa[i]);
    const Vec3 xbh = homogeneous(xb[i]);
    const Vec3 bc = cross3(xbh, c_b);
    const Real den = dot3(bc, bc);
    if (!(std::sqrt(den) > kDegeneracyTolerance * cn * norm3(xbh))) return Status::Degenerate;
    const Vec3 ba = cross3(xbh, mul(A, xah));
    s[i] = -dot3(bc, ba) / den;
  }
  // M v = s, M = [x_a0^T; x_a1^T; x_a2^T] (Cramer / adjugate). det M = twice the area.
  Mat3 M;
  for (int i = 0; i < 3; ++i) {
    M(i, 0) = xa[i].x();
    M(i, 1) = xa[i].y();
    M(i, 2) = 1;
  }
  const Real det = twice_signed_area(xa[0], xa[1], xa[2]);
  Real scale = 0;  // magnitude of the points, for a relative collinearity test
  for (int i = 0; i < 3; ++i) {
    const Real d01 = (xa[(i + 1) % 3] - xa[i]).squaredNorm();
    if (d01 > scale) scale = d01;
  }
  if (!(std::abs(det) > kDegeneracyTolerance * scale)) return Status::Degenerate;
  // inverse(M) = adj(M) / det, adj(M)(r, c) = cofactor(c, r).
  Mat3 adj;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const int r0 = (c + 1) % 3, r1 = (c + 2) % 3;
      const int c0 = (r + 1) % 3, c1 = (r + 2) % 3;
      adj(r, c) = M(r0, c0) * M(r1, c1) - M(r0, c1) * M(r1, c0);
    }
  }
  // M's determinant via the same cofactors (consistent with adj).
  const Real detM = M(0, 0) * adj(0, 0) + M(0, 1) * adj(1, 0) + M(0, 2) * adj(2, 0);
  if (!(std::abs(detM) > 0)) return Status::Degenerate;
  Vec3 v;
  for (int r = 0; r < 3; ++r) v(r) = (adj(r, 0) * s[0] + adj(r, 1) * s[1] + adj(r, 2) * s[2]) / detM;
  Mat3 H;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) H(r, c) = A(r, c) + c_b(r) * v(c);
  }
  if (!all_finite(H)) return Status::NumericalFailure;
  const Real hn = std::sqrt(H.cwiseAbs2().sum());
  if (!(hn > 0) || !is_finite(hn)) return Status::Degenerate;
  bHa = H / hn;
  return Status::Ok;
}

namespace {
// A given 8-point estimate the overloads below can use: finite and not zero.
bool usable(const ConditionedFundamental& cf) {
  return all_finite(cf.F_hat) && cf.F_hat.cwiseAbs().maxCoeff() > 0;
}
}  // namespace

Status estimate_affine_structure(const Vec2* xa, const Vec2* xb, Count n, const Count ref[4],
                                 AffineStructure& out) {
  out = AffineStructure{};
  if (ref == nullptr) return Status::InvalidArgument;
  Status s = validate_correspondences(xa, xb, n, 8);
  if (s != Status::Ok) return s;
  if (!refs_valid(ref, n)) return Status::InvalidArgument;
  ConditionedFundamental cf;
  s = estimate_fundamental_8pt_conditioned(xa, xb, n, cf);
  if (s != Status::Ok) return s;
  return estimate_affine_structure(cf, xa, xb, n, ref, out);
}

Status estimate_affine_structure(const ConditionedFundamental& cf, const Vec2* xa, const Vec2* xb, Count n,
                                 const Count ref[4], AffineStructure& out) {
  out = AffineStructure{};
  if (ref == nullptr) return Status::InvalidArgument;
  Status s = validate_correspondences(xa, xb, n, 8);
  if (s != Status::Ok) return s;
  if (!refs_valid(ref, n) || !usable(cf)) return Status::InvalidArgument;
  Mat3 H_hat;
  Vec3 c_hat;
  s = conditioned_plane(cf, xa, xb, ref, H_hat, c_hat);
  if (s != Status::Ok) return s;

  // eq. (1) with beta_0 = 1: scale H so that x_b0 ~ lambda H x_a0 + c_b:
  //   lambda (x_b0 x H x_a0) = -(x_b0 x c_b)  =>  lambda = -((x_b0 x H x_a0)^T (x_b0 x c_b)) / ||x_b0 x H x_a0||^2
  const Vec3 xa0 = homogeneous(cf.ca.apply(xa[ref[3]]));
  const Vec3 xb0 = homogeneous(cf.cb.apply(xb[ref[3]]));
  const Vec3 p = mul(H_hat, xa0);
  const Vec3 bp = cross3(xb0, p);
  const Vec3 bc = cross3(xb0, c_hat);
  const Real bpn = norm3(bp);
  const Real xbn = norm3(xb0);
  // X0 on the plane (no parallax) or at the epipole: the scale is undetermined.
  if (!(bpn > kDegeneracyTolerance * xbn * norm3(p))) return Status::Degenerate;
  if (!(norm3(bc) > kDegeneracyTolerance * xbn)) return Status::Degenerate;
  const Real lambda = -dot3(bp, bc) / (bpn * bpn);
  if (!is_finite(lambda) || !(std::abs(lambda) > 0)) return Status::Degenerate;

  // Back to the input coordinates: bHa = Tb^-1 (lambda H_hat) Ta, c_b = Tb^-1 c_hat.
  const Mat3 Tb_inv = cf.cb.T_inv();
  Mat3 H = Tb_inv.lazyProduct(lambda * H_hat).eval().lazyProduct(cf.ca.T()).eval();
  Vec3 c = mul(Tb_inv, c_hat);
  if (!all_finite(H) || !all_finite(c)) return Status::NumericalFailure;
  // Joint scale: ||bHa||_F = 1, sign so that (bHa x_a0 + c_b)_3 > 0 (the same as in the
  // conditioned frame: Tb^-1 keeps the third coordinate).
  const Real hn = std::sqrt(H.cwiseAbs2().sum());
  if (!(hn > 0) || !is_finite(hn)) return Status::NumericalFailure;
  Real mu = 1 / hn;
  const Real w0 = lambda * p.z() + c_hat.z();
  if (w0 < 0) mu = -mu;
  H *= mu;
  c *= mu;
  if (!all_finite(H) || !all_finite(c)) return Status::NumericalFailure;
  out.bHa = H;
  out.c_b = c;
  out.planar = false;
  return Status::Ok;
}

Status estimate_planar_structure(const Vec2* xa, const Vec2* xb, Count n, AffineStructure& out) {
  out = AffineStructure{};
  Mat3 H;
  const Status s = estimate_homography_dlt(xa, xb, n, H);
  if (s != Status::Ok) return s;
  out.bHa = H;
  out.c_b.setZero();
  out.planar = true;
  return Status::Ok;
}

Status parallax(const AffineStructure& bSa, const Vec2& xa, const Vec2& xb, Real& beta) {
  beta = 0;
  if (!all_finite(bSa.bHa) || !all_finite(bSa.c_b) || !all_finite(xa) || !all_finite(xb)) {
    return Status::NonFiniteInput;
  }
  if (!(bSa.bHa.cwiseAbs().maxCoeff() > 0)) return Status::Degenerate;
  if (bSa.planar) return Status::Ok;  // every point on the plane: beta = 0
  const Real cn = norm3(bSa.c_b);
  if (!(cn > 0)) return Status::Degenerate;
  const Vec3 xah = homogeneous(xa);
  const Vec3 xbh = homogeneous(xb);
  // eq. (3): beta = -((c_b x x_b)^T (bHa x_a x x_b)) / ||c_b x x_b||^2
  const Vec3 cx = cross3(bSa.c_b, xbh);
  const Vec3 hx = cross3(mul(bSa.bHa, xah), xbh);
  const Real den = dot3(cx, cx);
  if (!(std::sqrt(den) > kDegeneracyTolerance * cn * norm3(xbh))) return Status::Degenerate;
  const Real b = -dot3(cx, hx) / den;
  if (!is_finite(b)) return Status::NumericalFailure;
  beta = b;
  return Status::Ok;
}

Status transfer_point(const AffineStructure& cSa, const Vec2& xa, Real beta, Vec2& xc) {
  xc.setZero();
  if (!all_finite(cSa.bHa) || !all_finite(cSa.c_b) || !all_finite(xa) || !is_finite(beta)) {
    return Status::NonFiniteInput;
  }
  if (!(cSa.bHa.cwiseAbs().maxCoeff() > 0)) return Status::Degenerate;
  const Vec3 xah = homogeneous(xa);
  // eq. (4): x_c ~ cHa x_a + beta c_c
  const Vec3 hx = mul(cSa.bHa, xah);
  const Vec3 p = hx + beta * cSa.c_b;
  const Real w_mag = std::abs(cSa.bHa(2, 0) * xa.x()) + std::abs(cSa.bHa(2, 1) * xa.y()) +
                     std::abs(cSa.bHa(2, 2)) + std::abs(beta * cSa.c_b.z());
  if (!(std::abs(p.z()) > 64 * kEps * w_mag)) return Status::Degenerate;
  const Real u = p.x() / p.z();
  const Real v = p.y() / p.z();
  if (!is_finite(u) || !is_finite(v)) return Status::Degenerate;
  xc = Vec2(u, v);
  return Status::Ok;
}

Status choose_reference_points(const Vec2* xa, const Vec2* xb, Count n, Count ref[4],
                               Real min_offplane) {
  if (ref == nullptr) return Status::InvalidArgument;
  for (int i = 0; i < 4; ++i) ref[i] = 0;
  if (!is_finite(min_offplane) || min_offplane < 0) return Status::InvalidArgument;
  Status s = validate_correspondences(xa, xb, n, 8);
  if (s != Status::Ok) return s;
  ConditionedFundamental cf;
  s = estimate_fundamental_8pt_conditioned(xa, xb, n, cf);
  if (s != Status::Ok) return s;
  return choose_reference_points(cf, xa, xb, n, ref, min_offplane);
}

Status choose_reference_points(const ConditionedFundamental& cf, const Vec2* xa, const Vec2* xb, Count n,
                               Count ref[4], Real min_offplane) {
  if (ref == nullptr) return Status::InvalidArgument;
  for (int i = 0; i < 4; ++i) ref[i] = 0;
  if (!is_finite(min_offplane) || min_offplane < 0) return Status::InvalidArgument;
  Status s = validate_correspondences(xa, xb, n, 8);
  if (s != Status::Ok) return s;
  if (!usable(cf)) return Status::InvalidArgument;
  // 3 points spanning the largest triangle in a (areas compared on the raw points: the
  // conditioning is a similarity, it scales every area by the same s^2).
  Count tri[3] = {0, 1, 2};
  const Real area2 = largest_triangle(xa, n, cf.ca.centroid, tri);
  if (!(area2 * cf.ca.scale * cf.ca.scale > kDegeneracyTolerance)) return Status::Degenerate;

  Mat3 H_hat;
  Vec3 c_hat;
  s = conditioned_plane(cf, xa, xb, tri, H_hat, c_hat);
  if (s != Status::Ok) return s;

  // X0: the largest displacement |x_hat_b - H_hat x_hat_a| (conditioned b units).
  Count best = -1;
  Real best_d = -1;
  for (Count j = 0; j < n; ++j) {
    if (j == tri[0] || j == tri[1] || j == tri[2]) continue;
    const Vec2 a = cf.ca.apply(xa[j]);
    const Vec2 b = cf.cb.apply(xb[j]);
    const Vec3 p = mul(H_hat, homogeneous(a));
    const Real w_mag = std::abs(H_hat(2, 0) * a.x()) + std::abs(H_hat(2, 1) * a.y()) + std::abs(H_hat(2, 2));
    if (!(std::abs(p.z()) > 64 * kEps * w_mag)) continue;  // maps to infinity: skip
    const Real du = b.x() - p.x() / p.z();
    const Real dv = b.y() - p.y() / p.z();
    const Real d = std::sqrt(du * du + dv * dv);
    if (is_finite(d) && d > best_d) {
      best_d = d;
      best = j;
    }
  }
  if (best < 0 || !(best_d > min_offplane)) return Status::Degenerate;
  ref[0] = tri[0];
  ref[1] = tri[1];
  ref[2] = tri[2];
  ref[3] = best;
  return Status::Ok;
}

}  // namespace vmnav
