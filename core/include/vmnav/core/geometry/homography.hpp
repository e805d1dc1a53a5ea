// vmnav/core/geometry/homography.hpp -- planar case: homography from point correspondences.
//
// bHa maps the points of view a into view b: x_b ~ bHa x_a (homogeneous, x = (u, v, 1)),
// METHOD.md section 2, "plane-induced homography" (H_p(2<-1) = K_2 H_n K_1^-1). The estimator
// works in whatever consistent 2D coordinates it is given: pixel (then bHa is the projective
// homography H_p) or normalized (then bHa ~ H_n = bRa + bta n^T / d, up to scale).
//
// Output convention of estimate_homography_dlt():
//   - ||bHa||_F = 1 (unit Frobenius norm),
//   - sign: the third homogeneous coordinate w = (bHa [m_a; 1])_3 at the centroid m_a of the
//     input points of a is > 0 (points in front of both cameras map with w > 0). If that w is
//     at rounding level (the centroid maps to the line at infinity), the coefficient of largest
//     magnitude (first in column-major order among ties) is made positive instead.
//   - on any failure bHa = 0 (the zero matrix: never a usable homography).
//
// No heap, no exceptions; the DLT rows are folded into a 9x9 R factor (LeastSquares9), so
// the stack use does not grow with n.
#pragma once

#include "vmnav/core/config.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav {

/// Normalized DLT (Hartley conditioning of each point set, then the homogeneous least squares
/// of the 2n DLT equations x_b x (bHa x_a) = 0, then de-conditioning bHa = Tb^-1 H_hat Ta).
/// n >= 4 correspondences xa[i] <-> xb[i]; exact (to rounding) for n = 4 in general position
/// and for noise-free data; the algebraic least-squares estimate for noisy data.
///
/// Returns:
///   - Status::Ok               bHa valid (see the convention above), finite.
///   - Status::InvalidArgument  xa or xb null, n < 0, or a |coordinate| > kMaxAbsCoordinate
///                              (conditioning.hpp; e.g. points "at infinity" given as 1e300).
///   - Status::CapacityExceeded n > kMaxCorrespondences.
///   - Status::TooFewPoints     n < 4.
///   - Status::NonFiniteInput   a coordinate is NaN or Inf.
///   - Status::Degenerate       fewer than 4 distinct points in a or in b (duplicates); all the
///                              points collinear in a or in b; for n = 4, three of the four
///                              collinear in a or in b; the DLT system has a null space of
///                              dimension >= 2 (second smallest singular value
///                              <= kDegeneracyTolerance x the largest, e.g. n-1 collinear
///                              points); or the estimated H is singular.
///   - Status::NumericalFailure an intermediate result became non-finite.
/// On failure bHa = 0.
Status estimate_homography_dlt(const Vec2* xa, const Vec2* xb, Count n, Mat3& bHa);

/// The homography of exactly 4 correspondences in closed form (RANSAC's minimal sample): in
/// Hartley-conditioned coordinates, the projective bases P_a diag(mu_a), P_b diag(mu_b) of the
/// two views (mu = adj(P) p_3) give H_hat ~ P_b diag(mu_b / mu_a) adj(P_a); then the DLT's
/// de-conditioning and output convention. ~10x fewer instructions than
/// estimate_homography_dlt(xa, xb, 4, ...) (no 8x9 system), the same H to rounding, the
/// same degeneracy tests (three of the four points collinear in a or in b, a singular H).
/// Returns the statuses of estimate_homography_dlt() for n = 4; on failure bHa = 0.
Status estimate_homography_4pt(const Vec2 xa[4], const Vec2 xb[4], Mat3& bHa);

/// x_b = dehomogenized bHa (xa, 1).
/// Returns:
///   - Status::Ok              xb finite.
///   - Status::NonFiniteInput  bHa or xa contains NaN/Inf.
///   - Status::Degenerate      xa maps to the line at infinity of b: |w| <= 64 eps (|h31 x| +
///                             |h32 y| + |h33|), or the quotient overflows (bHa = 0 included).
/// On failure xb = (0, 0).
Status transfer_homography(const Mat3& bHa, const Vec2& xa, Vec2& xb);

}  // namespace vmnav
