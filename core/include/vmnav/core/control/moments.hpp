// vmnav/core/control/moments.hpp -- centered moments of a point set, normalized area (the
// progress feature of the qualitative law, METHOD.md 3.A).
//
// Moments here are DISCRETE sums over the n points (Tahri & Chaumette style), not averages:
//   x_g = (1/n) sum_k x_k,  y_g = (1/n) sum_k y_k
//   mu_ij = sum_k (x_k - x_g)^i (y_k - y_g)^j
// Coordinates are normalized (x_n = K^-1 x_p); mu_ij are in normalized^(i+j) units.
#pragma once

#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

/// Areas a <= kMinArea (normalized^2, i.e. all points within ~1e-6 of their centroid) are
/// degenerate (coincident points): the normalized area and L_an are undefined there.
constexpr Real kMinArea = static_cast<Real>(1e-12);

/// Centered moments up to order 3 and the "area" a = mu_20 + mu_02 (eq. 8).
struct Moments {
  Count n{0};
  Real xg{0}, yg{0};
  Real mu20{0}, mu02{0}, mu11{0};
  Real mu21{0}, mu12{0}, mu30{0}, mu03{0};
  Real a{0};
};

/// Computes the moments of points[0..n-1] (two passes: centroid, then centered sums).
/// Status: Ok; InvalidArgument if points == nullptr and n > 0; TooFewPoints if n < 3;
/// CapacityExceeded if n > kMaxTrackedPoints; NonFiniteInput if a coordinate is NaN/Inf;
/// Degenerate if a <= kMinArea (coincident points). On non-Ok, out = Moments{} (all 0).
/// Collinear (but distinct) points are accepted: a > 0 even though the shape is flat.
Status compute_moments(const Vec2* points, Count n, Moments& out);

/// The area a of eq. (8) alone, for a caller that needs no other moment (about a third of
/// compute_moments' work): where both are Ok, a is compute_moments' a bit for bit (the same
/// sums in the same order). The same statuses, except that only a is checked for overflow:
/// coordinates so large (|x| > ~1e100) that a third-order sum overflows are Ok here and
/// NonFiniteInput there. On non-Ok, a = 0.
Status compute_area(const Vec2* points, Count n, Real& a);

/// eps_1, eps_2 of eq. (18) (dimensionless, normalized units):
///   eps_1 = y_g + (y_g mu_02 + x_g mu_11 + mu_21 + mu_03) / a
///   eps_2 = x_g + (x_g mu_20 + y_g mu_11 + mu_12 + mu_30) / a
/// Status: Ok; Degenerate if m.a <= kMinArea; NonFiniteInput if a moment is not finite.
/// On non-Ok eps_1 = eps_2 = 0.
Status area_eps(const Moments& m, Real& eps_1, Real& eps_2);

/// Normalized area a_n = sqrt(a* / a) (eq. 9), a = current area, a* = area of the same points
/// in psi_{i+1} (so a_n* = 1 there). Dimensionless; equals Z/Z* for a fronto-parallel plane.
/// Status: Ok; Degenerate if a <= kMinArea or a* <= kMinArea; NonFiniteInput if either is
/// not finite. On non-Ok a_n = 0.
Status normalized_area(Real a, Real a_star, Real& a_n);

}  // namespace vmnav::control
