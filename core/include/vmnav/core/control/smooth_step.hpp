// vmnav/core/control/smooth_step.hpp -- the smooth step h and the one-sided penalty g of the
// qualitative law (eq. 12). Pure functions, no state, no failure.
//
//   h(x)  = 1/2 + atan(k pi x) / pi           (0 < h < 1, h(0) = 1/2, smooth Heaviside)
//   h'(x) = k / (1 + (k pi x)^2)
//   g(x)  = 1/2 x^2 h(x)                      (~0 for x << 0, ~x^2/2 for x >> 0)
//   g'(x) = x h(x) + 1/2 x^2 h'(x)
//
// k > 0 is the curvature, in 1/(unit of x) (k = 20 for normalized coordinates and radians,
// METHOD.md 6.5). Precondition: k > 0 and finite, x finite (callers validate: the objectives
// in objectives.hpp return InvalidArgument otherwise).
// Note (METHOD.md 6.1): g leaks; for x << 0, g'(x) -> -1/(2 k pi^2) (0.0025 at k = 20), not 0.
// Never test "satisfied" on g' -- test the interval arguments themselves.
// atan is vmnav::math::atan (no libm: bit-identical across targets).
#pragma once

#include "vmnav/core/math/elementary.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

/// h(x) = 1/2 + atan(k pi x)/pi, eq. (12). Dimensionless, in (0, 1).
inline Real smooth_step_h(Real x, Real k) {
  return static_cast<Real>(0.5) + math::atan(k * math::kPi * x) / math::kPi;
}

/// h'(x) = dh/dx = k / (1 + (k pi x)^2), eq. (12). Unit 1/(unit of x).
inline Real smooth_step_dh(Real x, Real k) {
  const Real t = k * math::kPi * x;
  return k / (1 + t * t);
}

/// g(x) = 1/2 x^2 h(x), eq. (12). Unit (unit of x)^2.
inline Real smooth_step_g(Real x, Real k) {
  return static_cast<Real>(0.5) * x * x * smooth_step_h(x, k);
}

/// g'(x) = x h(x) + 1/2 x^2 h'(x). Unit (unit of x).
inline Real smooth_step_dg(Real x, Real k) {
  return x * smooth_step_h(x, k) + static_cast<Real>(0.5) * x * x * smooth_step_dh(x, k);
}

}  // namespace vmnav::control
