// vmnav/core/geometry/decomposition.hpp -- Euclidean homography -> (R, t/d, n), depth ratios.
//
// Model and frames (types.hpp naming). Two cameras a and b, X_b = bRa X_a + bta. A plane pi
// with unit normal n_a and distance d > 0 in frame a: n_a^T X_a = d for X_a on pi; n_a points
// from camera a's centre towards the plane (so n_a^T m_a > 0 for every point of pi seen in
// front of a, m_a = (x_a, 1)). Its Euclidean homography (normalized coordinates), defined up
// to scale:
//     bHa_n ~ bRa + (bta / d) n_a^T,       m_b ~ bHa_n m_a    for points on pi.
//
// Method (documented choice): Faugeras-Lustman in the SVD form of Ma, Soatto, Kosecka and
// Sastry ("An Invitation to 3-D Vision", 2004, sec. 5.3.3), with Eigen's JacobiSVD<Mat3>
// (fixed size, no heap; its sweeps converge quadratically for the finite 3x3 input accepted).
//   1. Scale: H <- H / sigma_2 (middle singular value = 1, the only scale where
//      H = R + t n^T/d holds exactly).
//   2. Sign: H <- -H if sum_j sign(m_b,j^T H m_a,j) < 0 (m_b^T H m_a = (Z_b/Z_a)|m_b|^2 > 0
//      for points in front of both cameras); with no points, det H > 0 (det H = d_b/d_a).
//   3. H^T H = V diag(s1^2, 1, s3^2) V^T; u_{1,2} = (sqrt(1-s3^2) v1 +- sqrt(s1^2-1) v3) /
//      sqrt(s1^2-s3^2); for u in {u1, u2}: U = [v2, u, v2 x u], W = [H v2, H u, H v2 x H u],
//      R = W U^T, n = v2 x u, t/d = (H - R) n; and the twin (R, -t/d, -n). 4 candidates.
// Accuracy: ~1e-14 for well separated singular values; when t is nearly parallel to n
// (s1 or s3 -> 1: two candidate pairs merge) the problem itself is ill-conditioned and the
// error grows towards ~sqrt(eps) ~ 1e-8; s1 - 1 or 1 - s3 below 8 eps is snapped to 0 (the
// exactly parallel case, e.g. moving along the optical axis towards a fronto-parallel plane,
// is then exact to ~1e-13).
//
// Physical selection rule (decompose_homography):
//   (1) visibility: every given point must be in front of both cameras. In front of b:
//       m_b^T H m_a > 0 for every point after the sign normalization (the same for all
//       candidates: they share H). In front of a: n_a^T m_a > 0 for every point. This
//       eliminates one candidate of each twin pair (R, t, n) / (R, -t, -n): 2 of 4 remain.
//   (2) of the remaining candidates, the one whose normal n_a is closest (largest dot
//       product) to the prior normal: *normal_prior if given (e.g. the normal found at the
//       previous tick), otherwise (0, 0, 1) (a plane facing camera a). Ties: lowest index.
//       With a wrong or default prior the twin solution can be chosen: pass the best prior
//       you have.
#pragma once

#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::geometry {

/// Pure rotation threshold on s1 - s3 (normalized singular values): below it t/d = 0.
constexpr Real kPureRotationTolerance = sizeof(Real) == 8 ? static_cast<Real>(1e-9)
                                                          : static_cast<Real>(1e-5);
/// Rank threshold: sigma_2 <= kHomographyRankTolerance * sigma_1 or
/// sigma_3 <= kHomographyRankTolerance * sigma_2 -> Degenerate.
constexpr Real kHomographyRankTolerance = sizeof(Real) == 8 ? static_cast<Real>(1e-9)
                                                            : static_cast<Real>(1e-5);

/// One solution of the decomposition. Default value = the documented safe state:
/// bRa = I, bta_over_d = 0, n_a = (0, 0, 1), pure_rotation = false.
struct HomographyDecomposition {
  Mat3 bRa = Mat3::Identity();            ///< rotation a -> b
  Vec3 bta_over_d = Vec3::Zero();         ///< bta / d (expressed in frame b)
  Vec3 n_a = Vec3(Real(0), Real(0), Real(1));  ///< unit plane normal in frame a
  /// true when H is a rotation (|t/d| below kPureRotationTolerance): bRa valid, bta_over_d = 0,
  /// n_a undefined by the data and set to the (normalized) prior normal, or (0, 0, 1).
  bool pure_rotation = false;
};

/// All candidates of a homography, after scale and sign normalization.
struct HomographyCandidates {
  HomographyDecomposition solution[4];
  /// Candidates filled: 4 in general (twin pairs (0,1) and (2,3) share bRa; when t is parallel
  /// to n the pairs coincide), 1 for a pure rotation, 0 on failure.
  Count count = 0;
  /// Visibility test (1) per candidate (all false when no point was given).
  bool visible[4] = {false, false, false, false};
  /// The scale- and sign-normalized homography actually decomposed (zero on failure).
  Mat3 bHa_normalized = Mat3::Zero();
};

/// Computes the 4 candidates (or 1 for a pure rotation) and their visibility flags.
/// xa_n, xb_n: n >= 0 correspondences (normalized coordinates) of points on the plane, used
/// for the sign normalization and the visibility test; may be null when n == 0.
/// Statuses: Ok; NonFiniteInput (H or a point non-finite); InvalidArgument (n < 0 or null
/// pointers with n > 0); CapacityExceeded (n > kMaxCorrespondences); Degenerate (H zero or of
/// rank < 3 within kHomographyRankTolerance); NumericalFailure (a candidate non-finite).
/// On non-Ok: out = HomographyCandidates{} (count 0).
Status homography_candidates(const Mat3& bHa_n, const Vec2* xa_n, const Vec2* xb_n, Count n,
                             HomographyCandidates& out);

/// Decomposes bHa_n and selects the physical solution (rule above).
/// normal_prior: optional (may be null), need not be unit; a zero or non-finite prior is
/// ignored (the default (0, 0, 1) is used).
/// n_solutions (optional): number of candidates passing the visibility test (2 in general,
/// 1 for a pure rotation, 0 on failure).
/// Statuses: Ok (also for a pure rotation: out.pure_rotation = true, see the struct);
/// TooFewPoints (n < 1); NoValidSolution (no candidate has every point in front of both
/// cameras); plus every status of homography_candidates. On non-Ok out = the safe state
/// HomographyDecomposition{} and *n_solutions = 0.
Status decompose_homography(const Mat3& bHa_n, const Vec2* xa_n, const Vec2* xb_n, Count n,
                            const Vec3* normal_prior, HomographyDecomposition& out,
                            Count* n_solutions = nullptr);

/// Depth ratios of one point j (eq. (5)-(6), METHOD.md sec. 2), for the motion
/// X_b = bRa X_a + bta (R = bRa, t = bta_over_d, any positive scale of bta works for tau):
///   tau = Z_b / Z_a = ||[t]x R m_a|| / ||[t]x m_b||                          eq. (5)
///   t/Z_a = tau m_b - R m_a    (= bta / Z_a, expressed in frame b)
///   rho = Z_b / d = tau ||t/d|| / ||t/Z_a||   (d = distance of camera a to the plane)  eq. (6)
/// m_a = (xa_n, 1), m_b = (xb_n, 1) normalized coordinates of the point in a and b.
/// Statuses: Ok; NonFiniteInput; Degenerate when |bta_over_d| <= 1e-12 (no translation: depth
/// ratios unobservable) or when the point lies on the epipolar direction (sin of the angle
/// between t and m_b, or between t and R m_a, below 1e-9: the ratio is 0/0). On non-Ok
/// tau = 1, rho = 1 (neutral values; check the status).
Status depth_ratios(const Mat3& bRa, const Vec3& bta_over_d, const Vec2& xa_n, const Vec2& xb_n,
                    Real& tau, Real& rho);

}  // namespace vmnav::geometry
