// vmnav/core/geometry/rotation.hpp -- rotations: skew, theta-u (eq. (23)), Rodrigues, SE(3) exp.
//
// Conventions (types.hpp, METHOD.md 6.1): bRa maps coordinates of frame a into frame b,
// X_b = bRa X_a + bta. theta-u of R is the rotation vector: R = exp([theta u]x), theta in
// [0, pi], |u| = 1. All trigonometry is vmnav::math (deterministic, no libm). No heap.
#pragma once

#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::geometry {

/// Tolerance of theta_u_from_rotation's validity check: max |(R^T R - I)_ij| and |det R - 1|.
constexpr Real kRotationTolerance = sizeof(Real) == 8 ? static_cast<Real>(1e-6)
                                                      : static_cast<Real>(1e-3);

/// [v]x, the skew-symmetric matrix with [v]x w = v x w.
Mat3 skew(const Vec3& v);

/// theta-u of a rotation matrix, eq. (23):
///   theta = acos((r11 + r22 + r33 - 1) / 2),
///   theta u = (1 / (2 sinc theta)) (r32 - r23, r13 - r31, r21 - r12).
/// Computed robustly on all of [0, pi]:
///   - theta = atan2(sin, cos) with cos = (trace - 1)/2 and sin = |antisymmetric vector|/2
///     (same value as the acos form on an exact rotation, but full precision near 0 and pi);
///   - theta <= pi/2: the antisymmetric form above, with the core's sinc (exact near 0: the
///     result tends to the antisymmetric vector / 2, no division by a small number);
///   - theta > pi/2: u from the symmetric part (R + R^T)/2 - cos(theta) I = (1 - cos) u u^T,
///     using its column of largest diagonal, then its sign chosen so that u . (r32 - r23, ...)
///     >= 0. At theta = pi exactly (antisymmetric part zero) both u and -u are valid; the one
///     whose largest-magnitude component is positive is returned.
/// Statuses: Ok; NonFiniteInput if R has a NaN/Inf; InvalidArgument if R is not a rotation
/// within kRotationTolerance (orthonormality or det != +1). On non-Ok thetau = 0.
Status theta_u_from_rotation(const Mat3& R, Vec3& thetau);

/// Rodrigues: R = I + sinc(theta) [theta u]x + (1/2) sinc^2(theta/2) [theta u]x^2
/// (the (1 - cos theta)/theta^2 term written without cancellation: exact near theta = 0).
/// Any finite thetau with |thetau| <= math::kTrigMaxArgument; otherwise returns the identity.
Mat3 rotation_from_theta_u(const Vec3& thetau);

/// Alias of rotation_from_theta_u: the exponential map of so(3), exp([w]x).
inline Mat3 exp_so3(const Vec3& w) { return rotation_from_theta_u(w); }

/// Exponential of a twist over one step: v_dt = (v dt, omega dt) (translation first, then
/// rotation; both in the CURRENT frame c). Returns the displacement of the moved frame c' in c:
///   X_c = dR X_c' + dt,  i.e. dR = cRc', dt = ctc',
/// dR = exp([phi]x), dt = V rho, V = I + ((1 - cos)/theta^2) [phi]x + ((theta - sin)/theta^3) [phi]x^2,
/// phi = omega dt, rho = v dt, theta = |phi|. Exact for small angles (series for theta < 0.25).
/// Pose update of a camera moving with constant (v, omega) for dt (METHOD.md 6.1):
///   wRc <- wRc dR,  wtc <- wtc + wRc dt.
/// Non-finite input or |phi| > math::kTrigMaxArgument: dR = I, dt = 0.
void exp_se3(const Vec6& v_dt, Mat3& dR, Vec3& dt);

}  // namespace vmnav::geometry
