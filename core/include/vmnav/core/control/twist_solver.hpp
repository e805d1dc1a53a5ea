// vmnav/core/control/twist_solver.hpp -- the weighted least-squares solve shared by the
// qualitative law (eq. 27-28) and the final IBVS (eq. 7): degrees-of-freedom selection, a
// streaming (row by row) pseudo-inverse, and twist saturation.
//
// Twist convention (whole core/control): v = (v_x, v_y, v_z, omega_x, omega_y, omega_z),
// translation in m/s and rotation in rad/s, expressed in the CURRENT camera frame; the camera
// pose is updated on the right: wMc <- wMc * exp(dt [v, omega]) (METHOD.md 6.1).
//
// Why streaming: the stacked law has up to 1 + 2*kMaxPointsPerSet + 3 = 132 rows; a 132x6
// matrix of doubles is 6.3 KB, too much for a 16 KiB stack with copies. Rows are folded one at a
// time into an upper-triangular 6x6 factor R (Givens QR update, A = Q [R; 0]) and the 6-vector
// z = (Q^T y)_{1..k}. The singular values of R are those of A = W L (no squaring of the
// condition number, unlike the normal matrix A^T A), and A^+ y = R^+ z exactly.
//
// Singularity policy (SolverParams): singular values sigma_i <= relative_threshold * sigma_max
// are dropped (rank reduced). When damping > 0 the kept singular values are inverted as
// sigma / (sigma^2 + damping^2) (damped least squares). Rank 0 (sigma_max == 0, i.e. every
// selected column is zero, or no row added) -> Degenerate. R^+ is computed with
// JacobiSVD<Mat6>, except where that is R^-1 for certain: damping 0 and a condition bound
// ||R||_F ||R^-1||_F < 1 / (2 relative_threshold) (no singular value dropped), then by back
// substitution, ~10x fewer instructions (twist_solver.cpp, solve_well_conditioned).
#pragma once

#include <cstdint>

#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

using RowVec6 = Eigen::Matrix<Real, 1, 6>;

/// Controlled degrees of freedom. Unselected twist components are exactly 0 in every output.
enum class DofSelection : std::uint8_t {
  All6,                   ///< (vx vy vz wx wy wz)
  NoOpticalAxisRotation,  ///< 5 DOF (vx vy vz wx wy): the paper's experiments 1-2
  ZAndYaw,                ///< 2 DOF (vz, wy): holonomic mobile robot on a plane (experiment 3)
};

/// Number of selected components (6, 5 or 2) and their indices into the twist, ascending.
/// Unknown enum values select nothing (count 0). Never fails otherwise.
Count dof_indices(DofSelection dof, Count (&indices)[6]);

/// Pseudo-inverse policy (see the header comment). relative_threshold in (0, 1), damping >= 0
/// (same unit as the singular values of W L: feature unit per twist unit).
struct SolverParams {
  Real relative_threshold{static_cast<Real>(1e-6)};
  Real damping{0};
};

/// True when params are finite, 0 < relative_threshold < 1 and damping >= 0.
bool valid(const SolverParams& params);

/// Streaming solver of x = (W L)^+ (W e) restricted to the selected columns of L.
/// Memory: 6x6 + 6 reals; add_row() costs O(k^2); no heap.
class RowAccumulator {
 public:
  explicit RowAccumulator(DofSelection dof);

  /// Folds one row: weight * L_row (1x6, full twist; unselected columns ignored) against the
  /// right-hand side weight * e. Non-finite inputs are ignored and latch non_finite().
  void add_row(const RowVec6& L_row, Real e, Real weight);

  /// x (full 6-vector, unselected components exactly 0) = (W L_S)^+ (W e); rank = number of
  /// singular values kept. Ok; Degenerate when the rank is 0; NonFiniteInput when a non-finite
  /// row was added; InvalidArgument for invalid params; NumericalFailure if x is not finite.
  /// On any non-Ok status x = 0, rank = 0.
  Status solve(const SolverParams& params, Vec6& x, Count& rank) const;

  Count rows() const { return rows_; }
  Count dof_count() const { return k_; }
  bool non_finite() const { return non_finite_; }

 private:
  Mat6 R_;        // upper-triangular factor, top-left k x k used, rest 0
  Vec6 z_;        // (Q^T W e)_{1..k}
  Count idx_[6];  // selected twist indices
  Count k_;
  Count rows_;
  bool non_finite_;
};

/// Saturation, keeping the direction of the twist: the whole 6-vector is scaled by
/// s = min(1, v_max / |v|, w_max / |omega|) (|.| = Euclidean norm of the 3-vector), so
/// |v| <= v_max and |omega| <= w_max afterwards. v_max [m/s], w_max [rad/s] must be finite and
/// > 0 (InvalidArgument otherwise, twist set to 0); non-finite twist -> NonFiniteInput, twist 0.
/// scale (optional) receives s (0 on failure).
Status saturate_twist(Vec6& twist, Real v_max, Real w_max, Real* scale = nullptr);

}  // namespace vmnav::control
