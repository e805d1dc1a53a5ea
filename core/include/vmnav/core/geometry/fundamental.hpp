// vmnav/core/geometry/fundamental.hpp -- epipolar geometry of two views (general case).
//
// bFa: x_b^T bFa x_a = 0 for every correspondence (homogeneous, x = (u, v, 1)).
// Epipoles: c_a = right null vector (bFa c_a = 0), the image in a of b's centre;
//           c_b = left null vector (c_b^T bFa = 0), the image in b of a's centre
//           (the "c_2" of METHOD.md eq. (1), (3)).
//
// Output conventions:
//   - estimate_fundamental_8pt(): rank 2 (smallest singular value set to exactly 0 in the
//     conditioned frame), ||bFa||_F = 1, and the coefficient of largest magnitude (first in
//     column-major order among ties) is > 0. On failure bFa = 0.
//   - epipoles(): ||c_a|| = ||c_b|| = 1 and the third coordinate >= 0; when the third coordinate
//     is at rounding level (epipole at infinity: |z| <= 64 eps) the coordinate of largest
//     magnitude is made > 0 instead. On failure c_a = c_b = 0.
//
// No heap, no exceptions; the 8-point design rows are folded into a 9x9 R factor.
#pragma once

#include "vmnav/core/config.hpp"
#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav {

/// The 8-point result in the conditioned frames, for callers that keep working there
/// (transfer.cpp): x_hat_b^T F_hat x_hat_a = 0 with x_hat = cond.apply(x), and
/// bFa = Tb^T F_hat Ta.
struct ConditionedFundamental {
  Mat3 F_hat{Mat3::Zero()};     ///< rank 2, ||F_hat||_F = 1, sign as bFa's convention.
  Conditioning ca;              ///< Hartley conditioning of the points of a.
  Conditioning cb;              ///< Hartley conditioning of the points of b.
  /// The epipoles of F_hat (F_hat c_hat_a = 0, c_hat_b^T F_hat = 0; epipoles()' scale and
  /// sign), from the SVD of the rank-2 enforcement: F_hat = U diag(s0, s1, 0) V^T has them as
  /// V's and U's last columns, so no second SVD is needed. Set by the 8-point estimate; where
  /// has_epipoles is false (a hand-made value) users compute epipoles(F_hat).
  Vec3 c_hat_a{Vec3::Zero()};
  Vec3 c_hat_b{Vec3::Zero()};
  bool has_epipoles{false};
};

/// Normalized 8-point algorithm (Hartley 1997): conditioning, homogeneous least squares of the
/// n equations x_hat_b^T F x_hat_a = 0, rank-2 enforcement by SVD, de-conditioning.
/// n >= 8 correspondences xa[i] <-> xb[i].
///
/// Returns:
///   - Status::Ok               bFa valid, finite, rank 2 (see conventions above).
///   - Status::InvalidArgument  xa or xb null, n < 0, or a |coordinate| > kMaxAbsCoordinate.
///   - Status::CapacityExceeded n > kMaxCorrespondences.
///   - Status::TooFewPoints     n < 8.
///   - Status::NonFiniteInput   a coordinate is NaN or Inf.
///   - Status::Degenerate       fewer than 8 distinct points in a or b; all points collinear in
///                              a or in b; F is not unique: the design matrix has a null space
///                              of dimension >= 2 (sigma_7 <= kDegeneracyTolerance sigma_0).
///                              That is the case, noise-free, when ALL the points lie on one
///                              plane (a homography explains them: F = [c_b]x H for any c_b)
///                              and for a pure rotation / zero baseline (x_b ~ K R K^-1 x_a).
///                              Also when the rank-2 F has rank < 2.
///                              Note: with noisy data, a near-planar scene or a tiny baseline
///                              gives sigma_7 at the noise level and is NOT detected here; the
///                              transfer module's choose_reference_points() then reports the
///                              lack of parallax.
///   - Status::NumericalFailure an intermediate result became non-finite.
/// On failure bFa = 0.
Status estimate_fundamental_8pt(const Vec2* xa, const Vec2* xb, Count n, Mat3& bFa);

/// RANSAC's hypothesis from a minimal sample of exactly 8 correspondences xa[0..7] <-> xb[0..7]:
/// estimate_fundamental_8pt(), except that rank 8 of the design matrix is taken only where
/// LeastSquares9::solve_minimal() certifies it (a bound, ~2 k instructions); where the bound
/// cannot, the sample is reported Degenerate instead of being decided by the 9x9 SVD (~80 k
/// instructions). A fixed cost a sample, whatever the scene: noise-free, samples with 7 of
/// their 8 points on one plane have sigma_7 / sigma_0 ~ 1e-8, at the tolerance, and each took
/// the SVD (exp1: ~200 in a run, up to 3 in one tick, 27 % of it). The bound fails only near
/// the tolerance (sigma_7 / sigma_0 below ~1e-7 in exp1 and exp3), where the sample's F is
/// determined by rounding, not by the scene: RANSAC draws the next one.
/// Same statuses as estimate_fundamental_8pt() (TooFewPoints cannot occur); bFa = 0 on failure.
Status estimate_fundamental_hypothesis(const Vec2* xa, const Vec2* xb, Mat3& bFa);

/// Same algorithm, result left in the conditioned frames (see ConditionedFundamental).
/// Same statuses; on failure out = ConditionedFundamental{} (F_hat = 0).
Status estimate_fundamental_8pt_conditioned(const Vec2* xa, const Vec2* xb, Count n,
                                            ConditionedFundamental& out);

/// bFa = Tb^T F_hat Ta with bFa's convention: what estimate_fundamental_8pt() returns for
/// the points cf was estimated on, bit for bit.
/// Returns Status::Ok, or Status::NumericalFailure (non-finite or zero; then bFa = 0).
Status decondition_fundamental(const ConditionedFundamental& cf, Mat3& bFa);

/// Both epipoles of a (rank-2) fundamental matrix: bFa c_a = 0, c_b^T bFa = 0, from the SVD of
/// bFa (right/left singular vectors of the smallest singular value). Scale and sign: see the
/// file comment (unit norm, z >= 0). If bFa has full rank (not enforced), the vectors of the
/// smallest singular value are returned (least-squares null vectors).
/// Returns:
///   - Status::Ok              c_a, c_b unit, finite.
///   - Status::NonFiniteInput  bFa contains NaN/Inf.
///   - Status::Degenerate      bFa = 0 or rank(bFa) < 2 (sigma_1 <= kDegeneracyTolerance
///                             sigma_0): the null spaces are not one-dimensional.
///   - Status::NumericalFailure the SVD produced non-finite values.
/// On failure c_a = c_b = 0.
Status epipoles(const Mat3& bFa, Vec3& c_a, Vec3& c_b);

/// Normalizes a homogeneous 3-vector with the epipole convention above (unit norm, z >= 0, or
/// largest coordinate > 0 when z is at rounding level). Returns false (v = 0) if v = 0 or is
/// not finite.
bool normalize_epipole(Vec3& v);

}  // namespace vmnav
