// vmnav/core/control/qualitative_law.hpp -- the qualitative visual servoing law (eq. 27-28).
//
//   e = ( e_an ; e_x1 e_y1 ... e_xn e_yn ; e_theta_x e_theta_y [e_theta_z] )   (stacked gradients)
//   L = ( L_an ; L_x1 ... L_xn ; L_thetau rows )                                (eq. 27)
//   v = -lambda (W L_S)^+ (W e)                                                 (eq. 28)
//
// W = diag(h(u_1) + h(u_2)) per row (METHOD.md 6.2; row_weighting = false -> W = I, the
// literal law, which stalls), L_S = the columns of the selected DOF, ^+ = the pseudo-inverse of
// twist_solver.hpp (singular values <= relative_threshold * sigma_max dropped, optional
// damping; rank 0 -> Degenerate). Then the twist is saturated keeping its direction:
// scaled by min(1, v_max/|v|, w_max/|omega|).
//
// Rows: 1 area row, 2 visibility rows per point (normalized units: their unit is a hidden
// weight, METHOD.md 6.2), 2 orientation rows (theta u_x, theta u_y; the paper's experiments)
// or 3 with use_thetau_z. At most 1 + 2 * kMaxPointsPerSet + 3 rows; they are streamed, never
// stored (stack use ~1.5 KB, independent of n).
//
// Twist: (v [m/s], omega [rad/s]) in the CURRENT camera frame; wMc <- wMc exp(dt [v, omega]).
#pragma once

#include "vmnav/core/control/objectives.hpp"
#include "vmnav/core/control/twist_solver.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

/// Minimum interest-set size accepted by the law (the paper: "at least 4 points").
constexpr Count kMinLawPoints = 4;

/// Parameters (defaults = METHOD.md 6.5, normalized coordinates, 640x480, f = 800 px).
struct QualitativeLawParams {
  Real lambda{1};                           ///< gain [1/s], > 0
  Real p{static_cast<Real>(0.2)};           ///< area interval (1 -/+ p), p in (0, 1)
  Real alpha{static_cast<Real>(0.05)};      ///< border margin, NORMALIZED (alpha_px / f; 40/800)
  Real k{20};                               ///< smooth-step curvature [1/normalized, 1/rad]
  Real p_theta{static_cast<Real>(0.1)};     ///< orientation interval (-p_theta, p_theta) [rad]
  bool use_eps{true};                       ///< eps_1, eps_2 terms in L_an (eq. 17)
  Real Z_star{1};                           ///< v_z gain depth of L_an [m]
  Real d_next{1};                           ///< d_{i+1}: psi_{i+1} to plane distance [m]
  bool row_weighting{true};                 ///< W = diag(h(u1)+h(u2)) (METHOD.md 6.2)
  bool use_area{true};                      ///< include the area row
  bool use_visibility{true};                ///< include the 2n visibility rows
  bool use_orientation{true};               ///< include the orientation rows
  bool use_thetau_z{false};                 ///< also the theta u_z row (paper: x, y only)
  DofSelection dof{DofSelection::NoOpticalAxisRotation};  ///< the paper's 5-DOF camera
  Real v_max{static_cast<Real>(0.5)};       ///< |v| saturation [m/s], > 0
  Real w_max{static_cast<Real>(0.5)};       ///< |omega| saturation [rad/s], > 0
  Real tolerance{static_cast<Real>(0.05)};  ///< "satisfied" slack, fraction of each interval
  SolverParams solver{};                    ///< pseudo-inverse threshold / damping
};

/// The interest set M_i seen from the current camera. All arrays have n entries, index-aligned.
struct QualitativeLawInput {
  const Vec2* points{nullptr};       ///< the points in the current view (normalized)
  const Vec2* points_next{nullptr};  ///< the same points in psi_{i+1} (normalized), for a*
  const Real* rho{nullptr};          ///< depth ratios rho_j = Z_j / d (eq. 6); nullptr -> all 1
  Count n{0};
  Vec3 thetau{Vec3::Zero()};         ///< theta-u of nRc (current -> psi_{i+1}), see objectives.hpp
  ImageBounds bounds{};              ///< image borders, normalized
};

struct QualitativeLawOutput {
  Vec6 v{Vec6::Zero()};   ///< the saturated twist (v, omega), current camera frame
  Real V_an{0};           ///< area objective (eq. 11)
  Real V_s{0};            ///< visibility objective, sum over the points (eq. 20)
  Real V_theta{0};        ///< orientation objective, sum over the used components (eq. 25)
  Real a_n{0};            ///< normalized area (eq. 9)
  bool area_satisfied{false};
  bool visibility_satisfied{false};  ///< every point within tolerance of the margin
  bool orientation_satisfied{false}; ///< every used component within tolerance
  bool all_satisfied{false};         ///< all the enabled constraints within tolerance
  Count points_unsatisfied{0};       ///< points with x or y not satisfied
  Count rows{0};                     ///< rows stacked
  Count rank{0};                     ///< rank of W L_S kept by the pseudo-inverse
  Real saturation_scale{0};          ///< factor applied by the saturation (1 = none)
  Status status{Status::InvalidArgument};
};

/// True when every parameter is finite and within its documented range.
bool valid(const QualitativeLawParams& params);

/// One tick of the qualitative law. Returns (and stores in out.status):
/// Ok; InvalidArgument (params, null arrays); TooFewPoints (n < kMinLawPoints);
/// CapacityExceeded (n > kMaxPointsPerSet); NonFiniteInput (NaN/Inf in points, rho, thetau,
/// bounds); Degenerate (coincident points: a or a* ~ 0; rank 0); NumericalFailure.
/// A rho_j <= 0 is InvalidArgument. No enabled term -> InvalidArgument.
/// On non-Ok: out.v = 0 exactly, objective values 0, flags false.
Status compute_qualitative_law(const QualitativeLawInput& in, const QualitativeLawParams& params,
                               QualitativeLawOutput& out);

}  // namespace vmnav::control
