// vmnav/core/control/objectives.hpp -- the three objective functions of the qualitative law
// (METHOD.md 3.A-C), their gradients (the "errors" e of eq. 27) and interaction matrices.
//
// Every objective is built from one interval term: for a scalar feature s and an interval
// lower < s < upper, with the interval arguments u_1 = s - upper and u_2 = lower - s,
//   V      = g(u_1) + g(u_2)                     (eq. 11, 20, 25)
//   e      = dV/ds = g'(u_1) - g'(u_2)           (eq. 13; > 0 when s is above the interval)
//   weight = h(u_1) + h(u_2)                     (row activation, METHOD.md 6.2; in (0, 1])
//   satisfied <=> u_1 <= tol * (upper - lower) and u_2 <= tol * (upper - lower)
// "satisfied" is tested on u_1, u_2 (never on e: g' leaks, METHOD.md 6.1); tol is a fraction
// of the interval width (0.05 worked, METHOD.md 6.3), so a feature slightly outside the
// interval, approaching it asymptotically, counts as satisfied.
//
// Twist convention: (v, omega) in the current camera frame, pose updated on the right
// wMc <- wMc exp(dt [v, omega]) (METHOD.md 6.1); ds/dt = L (v, omega).
// Units: image coordinates normalized (x_n = K^-1 x_p); angles rad; depths/distances m.
#pragma once

#include "vmnav/core/control/moments.hpp"
#include "vmnav/core/control/twist_solver.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

using Mat26 = Eigen::Matrix<Real, 2, 6>;
using Mat36 = Eigen::Matrix<Real, 3, 6>;

/// One interval term (see the header comment).
struct IntervalTerm {
  Real value{0};     ///< V = g(u_1) + g(u_2)   [unit of s ^2]
  Real gradient{0};  ///< e = dV/ds             [unit of s]
  Real weight{0};    ///< h(u_1) + h(u_2)       [-]
  Real u1{0};        ///< s - upper
  Real u2{0};        ///< lower - s
  bool satisfied{false};
};

/// Evaluates the interval term of s in (lower, upper) with curvature k [1/unit of s] and
/// tolerance tol [fraction of upper - lower]. Status: Ok; NonFiniteInput if an argument is not
/// finite; InvalidArgument if k <= 0, lower >= upper or tol < 0. On non-Ok out = IntervalTerm{}.
Status interval_term(Real s, Real lower, Real upper, Real k, Real tol, IntervalTerm& out);

// ---------------------------------------------------------------------------------------------
// A. Progress along the path: normalized area.

struct AreaParams {
  Real p{static_cast<Real>(0.2)};    ///< interval a_n* (1 -/+ p), p in (0, 1)   (eq. 10)
  Real k{20};                        ///< smooth-step curvature [1/-]
  bool use_eps{true};                ///< keep the eps_1, eps_2 terms of eq. (17)
  Real Z_star{1};                    ///< depth used in the v_z term [m], > 0 (see L_an)
  Real tolerance{static_cast<Real>(0.05)};  ///< "satisfied" tolerance, fraction of 2p
};

struct AreaObjective {
  Real a_n{0};   ///< sqrt(a*/a) (eq. 9)
  Real a_m{0};   ///< 1 - p (eq. 10)
  Real a_M{0};   ///< 1 + p
  Real eps_1{0}, eps_2{0};  ///< eq. (18) (0 when use_eps is false)
  IntervalTerm term;        ///< V_an (eq. 11), e_an (eq. 13), weight, satisfied
  RowVec6 L{RowVec6::Zero()};  ///< L_an (eq. 17)
};

/// L_an = [0  0  -1/Z*  -a_n eps_1  a_n eps_2  0] (eq. 17); with use_eps false, eps_1 and
/// eps_2 are taken as 0 (the paper's simplification). The rotation terms are exact; the exact
/// v_z term is -a_n / Z_current = -1 / Z_{i+1} (fronto-parallel plane), so Z* is only a gain
/// (METHOD.md 6.1); v_x, v_y terms are 0 only for a plane parallel to the image.
/// Status: Ok; InvalidArgument if Z_star <= 0; NonFiniteInput / Degenerate as area_eps().
/// On non-Ok L = 0.
Status area_interaction_matrix(const Moments& current, Real a_n, bool use_eps, Real Z_star,
                               RowVec6& L);

/// Area objective of the interest set: `current` = moments of its points in the current view,
/// `desired` = moments of the same points in psi_{i+1}. Status: Ok; Degenerate (a or a* ~ 0);
/// NonFiniteInput; InvalidArgument (p not in (0,1), k <= 0, Z* <= 0, tolerance < 0).
/// On non-Ok out = AreaObjective{} (all 0).
Status area_objective(const Moments& current, const Moments& desired, const AreaParams& params,
                      AreaObjective& out);

// ---------------------------------------------------------------------------------------------
// B. Visibility: every point of the interest set inside the image, with a margin.

/// Image borders in NORMALIZED coordinates (x_min < x_max, y_min < y_max). Defaults: a 640x480
/// image with f = 800 px and the principal point at the centre.
struct ImageBounds {
  Real x_min{static_cast<Real>(-0.4)}, x_max{static_cast<Real>(0.4)};
  Real y_min{static_cast<Real>(-0.3)}, y_max{static_cast<Real>(0.3)};

  /// Bounds of a width x height pixel image (pixels 0..width, 0..height) through K^-1.
  static ImageBounds from_pixels(const Intrinsics& K, Real width, Real height) {
    ImageBounds b;
    b.x_min = -K.cx / K.fx;
    b.x_max = (width - K.cx) / K.fx;
    b.y_min = -K.cy / K.fy;
    b.y_max = (height - K.cy) / K.fy;
    return b;
  }
};

struct VisibilityParams {
  Real alpha{static_cast<Real>(0.05)};  ///< margin, NORMALIZED units (40 px / f = 800 px)
  Real k{20};                           ///< smooth-step curvature [1/normalized unit]
  Real tolerance{static_cast<Real>(0.05)};  ///< fraction of (x_M - x_m - 2 alpha)
};

struct PointVisibilityObjective {
  IntervalTerm term_x;  ///< x in (x_m + alpha, x_M - alpha)  (eq. 19)
  IntervalTerm term_y;  ///< y in (y_m + alpha, y_M - alpha)
  Real value{0};        ///< V_s(x_j) = term_x.value + term_y.value  (eq. 20)
  Mat26 L{Mat26::Zero()};  ///< L_xj (eq. 21-22), rows (x, y)
};

/// Point interaction matrix in normalized coordinates (eq. 21-22):
///   L_x = [ inv_depth * S   Q ],  S = [-1 0 x; 0 -1 y],
///   Q = [ x y  -(1 + x^2)  y ;  1 + y^2  -x y  -x ]
/// inv_depth [1/m] = 1/Z (exact: Z = current depth) or 1/(d_{i+1} rho_j) in the law.
/// Status: Ok; NonFiniteInput if x or inv_depth is not finite; InvalidArgument if
/// inv_depth <= 0 (point behind/at the camera). On non-Ok L = 0.
Status point_interaction_matrix(const Vec2& x, Real inv_depth, Mat26& L);

/// Visibility objective of one point x (normalized) with depth ratio rho (eq. 6, > 0) and the
/// distance d_next = d_{i+1} [m, > 0] of psi_{i+1} to the reference plane: the translation
/// part of L uses 1/(d_next rho). Status: Ok; NonFiniteInput; InvalidArgument (rho, d_next,
/// k <= 0, alpha < 0, tolerance < 0, or the margin leaves an empty interval).
/// On non-Ok out = PointVisibilityObjective{}.
Status point_visibility_objective(const Vec2& x, Real rho, Real d_next, const ImageBounds& bounds,
                                  const VisibilityParams& params, PointVisibilityObjective& out);

// ---------------------------------------------------------------------------------------------
// C. Orientation: theta-u between the current camera and psi_{i+1}.
//
// Convention (METHOD.md 6.1, checked by finite differences in test_objectives): thetau is the
// theta-u of R = nRc = wRn^T wRc, the rotation mapping CURRENT camera coordinates into
// psi_{i+1}'s frame (X_n = nRc X_c + ntc). Then d(theta u)/dt = L_w omega with the PLUS sign.

struct OrientationParams {
  Real p_theta{static_cast<Real>(0.1)};  ///< interval (-p_theta, p_theta) per component [rad]
  Real k{20};                            ///< smooth-step curvature [1/rad]
  Real tolerance{static_cast<Real>(0.05)};  ///< fraction of 2 p_theta
};

struct OrientationObjective {
  IntervalTerm term[3];  ///< per component of theta u (eq. 24-25)
  Real value{0};         ///< V_theta = sum of the three term values
  Mat36 L{Mat36::Zero()};  ///< L_thetau = [0_3  L_w]  (eq. 26)
};

/// L_w = I_3 + (theta/2) [u]x + (1 - sinc(theta) / sinc^2(theta/2)) [u]x^2 (eq. 26, plus sign
/// for theta-u of nRc, see above). Computed as I + 1/2 [tu]x + c(theta) [tu]x^2 with
/// c = (1 - sinc theta / sinc^2(theta/2)) / theta^2, by its series 1/12 + theta^2/720 for
/// theta < 1e-2 (exact limit at theta = 0). Valid for |theta u| <= pi (+1e-6).
/// Status: Ok; NonFiniteInput; InvalidArgument if |theta u| > pi + 1e-6. On non-Ok L_w = 0.
Status thetau_interaction_matrix(const Vec3& thetau, Mat3& L_w);

/// Orientation objective of thetau (see the convention above). Status: Ok; NonFiniteInput;
/// InvalidArgument (p_theta <= 0, k <= 0, tolerance < 0, |theta u| > pi).
/// On non-Ok out = OrientationObjective{}.
Status orientation_objective(const Vec3& thetau, const OrientationParams& params,
                             OrientationObjective& out);

}  // namespace vmnav::control
