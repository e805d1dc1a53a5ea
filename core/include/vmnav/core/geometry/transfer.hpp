// vmnav/core/geometry/transfer.hpp -- point transfer with parallax (relative affine structure,
// Shashua & Navab), METHOD.md section 2, eq. (1), (3), (4). The general (non-planar) case.
//
// For views a and b, a reference plane pi through 3 reference points and a 4th reference point
// X0 off pi, the pair (bHa, c_b) is scaled so that, for every 3D point X_j,
//
//     x_bj ~ bHa x_aj + beta_j c_b                               eq. (1)
//
// with beta_0 = 1 for X0 and beta_j = 0 for the points of pi. beta_j then depends only on
// view a (and on pi, X0), not on b: with the pair (cHa, c_c) estimated between a and a third
// view c with the SAME four reference points, any point matched between a and b is predicted
// in c, even when it is not visible there:
//
//     x_cj ~ cHa x_aj + beta_j c_c                                eq. (4)
//
// Typical use:
//     Count ref[4];
//     choose_reference_points(xa, xb, n, ref, min_offplane);   // once, on the a-b set
//     estimate_affine_structure(xa, xb, n, ref, bSa);          // a-b
//     parallax(bSa, xa[j], xb[j], beta_j);                     // eq. (3), each point j
//     estimate_affine_structure(xa2, xc, m, ref2, cSa);        // a-c, same 4 physical points
//     transfer_point(cSa, xa[j], beta_j, xc_j);                // eq. (4)
// If choose_reference_points() (or estimate_affine_structure()) reports Status::Degenerate
// because all the points lie on one plane (or the baseline is zero), use the planar case:
// estimate_planar_structure() (DLT homography, c = 0, planar = true) gives beta = 0 and
// transfer_point() becomes x_c ~ cHa x_a.
//
// Coordinates: any consistent 2D coordinates (pixel or normalized); every computation of the
// estimators is done in Hartley-conditioned frames and mapped back, so the noise-free transfer
// error is at rounding level in both. No heap, no exceptions, bounded loops.
#pragma once

#include "vmnav/core/config.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav {

/// Relative affine structure of a view b with respect to a (or c w.r.t. a: then read bHa as
/// cHa and c_b as c_c).
struct AffineStructure {
  /// Homography of the reference plane, scaled with X0 so that x_b0 ~ bHa x_a0 + c_b (eq. 1,
  /// beta_0 = 1). Joint scale of (bHa, c_b): ||bHa||_F = 1, sign such that the third
  /// coordinate of bHa x_a0 + c_b is > 0. Planar case: the DLT homography (homography.hpp).
  Mat3 bHa{Mat3::Zero()};
  /// Epipole in b (c_b^T bFa = 0), scaled with bHa as above. Planar case: 0.
  Vec3 c_b{Vec3::Zero()};
  /// True for the planar case (estimate_planar_structure()): parallax() gives beta = 0.
  bool planar{false};
};

/// Default threshold of choose_reference_points(): minimum off-plane displacement of X0, in
/// units of the Hartley-conditioned coordinates of b (the points of b have mean distance
/// sqrt(2) to their centroid; 1e-6 of that is rounding-level for noise-free data). With noisy
/// measurements pass a few times the noise in those units (e.g. 3 * sigma_px * scale_b).
constexpr Real kDefaultMinOffPlane = static_cast<Real>(1e-6);

/// Homography of the plane through three points, compatible with bFa (HZ, result 13.6):
///     bHa = [c_b]x bFa + c_b v^T,  v solved from x_bi ~ bHa x_ai, i = 0, 1, 2
/// (for each point, v^T x_ai = -((x_bi x c_b)^T (x_bi x [c_b]x bFa x_ai)) / ||x_bi x c_b||^2,
/// then the 3x3 system with rows x_ai^T). Works in the coordinates of bFa (any); output scaled
/// to ||bHa||_F = 1 (arbitrary sign). Exact for noise-free inputs.
/// Returns:
///   - Status::Ok
///   - Status::InvalidArgument  xa or xb null.
///   - Status::NonFiniteInput   any input NaN/Inf.
///   - Status::Degenerate       the three points of a are collinear (or coincide); a point of b
///                              is at the epipole c_b; the result is 0.
///   - Status::NumericalFailure an intermediate result became non-finite.
/// On failure bHa = 0.
Status plane_homography_from_fundamental(const Mat3& bFa, const Vec3& c_b, const Vec2 xa[3],
                                         const Vec2 xb[3], Mat3& bHa);

/// General case: the relative affine structure (bHa scaled with X0, c_b) of view b w.r.t. a.
/// Uses all n >= 8 correspondences for the fundamental matrix (normalized 8-point), ref[0..2]
/// (indices into xa/xb) for the plane pi, ref[3] for X0. Everything is computed in the
/// conditioned frames of a and b, then mapped back.
/// Returns:
///   - Status::Ok               out valid, planar = false.
///   - Status::InvalidArgument  null pointer, a ref index outside [0, n) or two equal indices,
///                              n < 0, or a |coordinate| > kMaxAbsCoordinate.
///   - Status::CapacityExceeded n > kMaxCorrespondences.
///   - Status::TooFewPoints     n < 8.
///   - Status::NonFiniteInput   a coordinate is NaN or Inf.
///   - Status::Degenerate       F not unique (all points on one plane, pure rotation, collinear:
///                              see estimate_fundamental_8pt()); ref[0..2] collinear in a; a
///                              reference point at the epipole; X0 (ref[3]) on the plane of
///                              ref[0..2] (no parallax to fix the scale). Use the planar case.
///   - Status::NumericalFailure an intermediate result became non-finite.
/// On failure out = AffineStructure{} (zero bHa and c_b, planar = false).
Status estimate_affine_structure(const Vec2* xa, const Vec2* xb, Count n, const Count ref[4],
                                 AffineStructure& out);

/// The same with the 8-point estimate given: cf must be estimate_fundamental_8pt_conditioned()
/// of these n correspondences (e.g. RANSAC's refit on exactly its inliers:
/// geometry::RobustFit::cf), then the result equals the overload above bit for bit, without
/// the fit (~70 k instructions at 64 points). The same statuses, and Status::InvalidArgument
/// for an F_hat that is zero or not finite.
Status estimate_affine_structure(const ConditionedFundamental& cf, const Vec2* xa, const Vec2* xb, Count n,
                                 const Count ref[4], AffineStructure& out);

/// Planar case: out.bHa = estimate_homography_dlt(xa, xb, n), out.c_b = 0, out.planar = true.
/// Same statuses as estimate_homography_dlt() (n >= 4); on failure out = AffineStructure{}.
Status estimate_planar_structure(const Vec2* xa, const Vec2* xb, Count n, AffineStructure& out);

/// Parallax of one point, eq. (3):
///     beta = -((c_b x x_b)^T (bHa x_a x x_b)) / ||c_b x x_b||^2
/// (the least-squares beta of x_b ~ bHa x_a + beta c_b). Independent of b for a structure from
/// estimate_affine_structure(): beta(X0) = 1, beta = 0 on the reference plane. Planar
/// structure: beta = 0 for every point (Status::Ok).
/// Returns:
///   - Status::Ok
///   - Status::NonFiniteInput  bSa, xa or xb contains NaN/Inf.
///   - Status::Degenerate      bSa is not a valid structure (bHa = 0, or c_b = 0 while not
///                             planar), or x_b is at the epipole (||c_b x x_b|| <=
///                             kDegeneracyTolerance ||c_b|| ||x_b||): beta undetermined.
///   - Status::NumericalFailure the quotient overflowed.
/// On failure beta = 0.
Status parallax(const AffineStructure& bSa, const Vec2& xa, const Vec2& xb, Real& beta);

/// Transfer into a third view c, eq. (4): x_c ~ cHa x_a + beta c_c, with cSa estimated between
/// a and c with the same 4 reference points as the structure beta came from (for a planar cSa,
/// c_c = 0 and this is x_c ~ cHa x_a).
/// Returns:
///   - Status::Ok              xc finite.
///   - Status::NonFiniteInput  cSa, xa or beta NaN/Inf.
///   - Status::Degenerate      cSa.bHa = 0, or the point maps to the line at infinity of c
///                             (|w| at rounding level, or the quotient overflows).
/// On failure xc = (0, 0).
Status transfer_point(const AffineStructure& cSa, const Vec2& xa, Real beta, Vec2& xc);

/// Chooses the 4 reference points for estimate_affine_structure():
///   ref[0..2]: the 3 points spanning the largest triangle in a: the exhaustive search over
///              the points of a's convex hull (the largest triangle's vertices are on it), the
///              first largest in index order, as an exhaustive search over all n points would
///              find it, in O(n^2 + h^3) for h hull points; when h > 24 (points in convex
///              position), a farthest-point seed refined by single-vertex swaps until no swap
///              enlarges it, at most 8 rounds, O(n) each: a local maximum;
///   ref[3]:    the other point with the largest parallax w.r.t. the plane of ref[0..2]: the
///              largest displacement |x_hat_bj - (H_hat x_hat_aj)| in the conditioned
///              coordinates of b, with H_hat the plane's homography from the 8-point F.
/// min_offplane: the displacement below which X0 is considered on the plane (see
/// kDefaultMinOffPlane; must be finite and >= 0).
/// Returns:
///   - Status::Ok               ref[0..3] distinct indices in [0, n).
///   - Status::InvalidArgument  null pointer, n < 0, min_offplane negative or not finite, a
///                              |coordinate| > kMaxAbsCoordinate.
///   - Status::CapacityExceeded n > kMaxCorrespondences.
///   - Status::TooFewPoints     n < 8.
///   - Status::NonFiniteInput   a coordinate is NaN or Inf.
///   - Status::Degenerate       all points on one plane (F not unique, or no point displaced by
///                              more than min_offplane), pure rotation, or all collinear in a:
///                              the caller must use the planar case (beta = 0).
///   - Status::NumericalFailure an intermediate result became non-finite.
/// On failure ref = {0, 0, 0, 0} (rejected by estimate_affine_structure()).
Status choose_reference_points(const Vec2* xa, const Vec2* xb, Count n, Count ref[4],
                               Real min_offplane = kDefaultMinOffPlane);

/// The same with the epipolar geometry of the two views given: cf, an 8-point estimate
/// (estimate_fundamental_8pt_conditioned()) of these views on these points or on a superset
/// of them (the navigator's: on every correspondence of psi_{j+1} with the current view, of
/// which the set's points are a subset). X0's displacement and min_offplane are then in the
/// units of cf.cb's conditioned coordinates. Without the fit (~70 k instructions at 64
/// points). The same statuses, and Status::InvalidArgument for an F_hat zero or not finite.
Status choose_reference_points(const ConditionedFundamental& cf, const Vec2* xa, const Vec2* xb, Count n,
                               Count ref[4], Real min_offplane = kDefaultMinOffPlane);

}  // namespace vmnav
