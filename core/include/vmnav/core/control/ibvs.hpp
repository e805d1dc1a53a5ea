// vmnav/core/control/ibvs.hpp -- the final classical image-based visual servo (eq. 7),
// towards the last image psi_N of the path (METHOD.md 4).
//
//   e = s - s*  (2n, normalized coordinates, point j -> rows (x_j - x*_j, y_j - y*_j))
//   v = -lambda L_S^+ e       (L_S = the selected DOF columns of the stacked L_xj, eq. 21-22)
//
// Interaction matrix (IbvsParams::interaction), ViSP's vpServo names:
//   Current : L = L_x(s, Z)                 Z = current depths (caller), exact local model
//   Desired : L = L_x(s*, Z*)               the desired-view approximation (constant L)
//   Mean    : L = (L_x(s, Z) + L_x(s*, Z*)) / 2
// Depths: Z (current, per point) and Z_star (in psi_N, per point) are provided by the caller
// (e.g. Z_j = d rho_j from eq. 6); a nullptr array means "every depth = default_depth".
// Pseudo-inverse and saturation: twist_solver.hpp (same policy as the qualitative law).
// Convergence: error_rms = sqrt( sum_j |s_j - s*_j|^2 / n ) (normalized units, per point)
// below convergence_threshold; the caller decides to stop (the twist is still output).
// Twist: (v [m/s], omega [rad/s]) in the current camera frame.
#pragma once

#include <cstdint>

#include "vmnav/core/control/twist_solver.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

/// Minimum number of points of the final servo (4: a unique pose for 6 DOF).
constexpr Count kMinIbvsPoints = 4;

enum class InteractionMatrixType : std::uint8_t { Current, Desired, Mean };

struct IbvsParams {
  Real lambda{static_cast<Real>(0.5)};  ///< gain [1/s], > 0
  DofSelection dof{DofSelection::NoOpticalAxisRotation};
  InteractionMatrixType interaction{InteractionMatrixType::Current};
  Real default_depth{1};                ///< depth used where Z / Z_star is nullptr [m], > 0
  Real v_max{static_cast<Real>(0.5)};   ///< |v| saturation [m/s], > 0
  Real w_max{static_cast<Real>(0.5)};   ///< |omega| saturation [rad/s], > 0
  Real convergence_threshold{static_cast<Real>(1e-4)};  ///< RMS [normalized] (0.08 px @ 800)
  SolverParams solver{};
};

struct IbvsInput {
  const Vec2* s{nullptr};       ///< current points (normalized)
  const Vec2* s_star{nullptr};  ///< desired points in psi_N (normalized)
  const Real* Z{nullptr};       ///< current depths [m] or nullptr
  const Real* Z_star{nullptr};  ///< desired depths [m] or nullptr
  Count n{0};
};

struct IbvsOutput {
  Vec6 v{Vec6::Zero()};
  Real error_rms{0};       ///< see the header comment
  bool converged{false};   ///< error_rms < convergence_threshold
  Count rank{0};
  Real saturation_scale{0};
  Status status{Status::InvalidArgument};
};

bool valid(const IbvsParams& params);

/// One tick of the final IBVS. Status: Ok; InvalidArgument (params, nullptr s/s_star, a depth
/// <= 0); TooFewPoints (n < kMinIbvsPoints); CapacityExceeded (n > kMaxTrackedPoints);
/// NonFiniteInput; Degenerate (coincident current or desired points, rank 0); NumericalFailure.
/// On non-Ok: out.v = 0 exactly, converged = false, error_rms = 0.
Status compute_ibvs(const IbvsInput& in, const IbvsParams& params, IbvsOutput& out);

}  // namespace vmnav::control
