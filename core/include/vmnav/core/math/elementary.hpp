// vmnav/core/math/elementary.hpp -- the core's own elementary functions.
//
// Why: libm (glibc, newlib, vendor libs) gives different bits for atan/sin/cos/acos on
// different targets (../shared/notes/PLATFORM.md, "Determinism"). These use only + - * /,
// std::sqrt (correctly rounded IEEE) and exact bit operations, in a fixed order, so with
// -ffp-contract=off they return the same bits on every IEEE-754 target.
//
// Algorithms: the public-domain fdlibm/FreeBSD msun kernels (Sun Microsystems, 1993):
// Cody-Waite argument reduction by pi/2 in three parts, minimax polynomials for the sine and
// cosine kernels on [-pi/4, pi/4], the 4-interval atan reduction with an 11-term polynomial,
// and the rational asin/acos approximation with the sqrt reduction for |x| >= 1/2.
//
// Precision: every function computes in double internally. With Real = double (default) the
// measured error against glibc over the tested ranges is <= 1 ulp (tests/unit/test_elementary.cpp
// prints the maxima). With Real = float (-DVMNAV_REAL_FLOAT=1) the argument is widened to
// double and the result rounded once to float (error <= ~0.5 ulp of float; double arithmetic is
// emulated in software on single-precision FPUs, still deterministic).
//
// Non-finite / out-of-range policy (never NaN or Inf from any input):
//   - NaN argument: sin -> 0, cos -> 1, atan -> 0, atan2 -> 0, asin -> 0, acos -> pi/2, sinc -> 1.
//   - sin/cos/sincos: |x| > kTrigMaxArgument (incl. +-Inf): sin -> 0, cos -> 1 (a unit vector).
//   - atan(+-Inf) = +-pi/2 (the exact limit); atan2 follows C99 Annex F for infinities and
//     signed zeros (atan2(+-0, -0) = +-pi, atan2(+-0, +0) = +-0, ...).
//   - asin/acos: the argument is clamped to [-1, 1] first (so acos(1 + 1e-15) = 0).
//   - sinc(+-Inf) = 0, sinc(x) for |x| > kTrigMaxArgument = 0 (|sinc| < 1.3e-6 there anyway).
#pragma once

#include "vmnav/core/config.hpp"

namespace vmnav::math {

/// pi rounded to Real.
constexpr Real kPi = static_cast<Real>(3.14159265358979323846264338327950288);
/// pi / 2 rounded to Real.
constexpr Real kHalfPi = static_cast<Real>(1.57079632679489661923132169163975144);

/// Largest |x| accepted by sin/cos/sincos/sinc: 2^19 * (pi/2) rounded down. Within it the
/// three-part Cody-Waite reduction is exact enough for <= 1 ulp results; beyond it the
/// functions return the documented safe values (sin 0, cos 1).
constexpr Real kTrigMaxArgument = static_cast<Real>(823549.0);

/// Arc tangent, result in [-pi/2, pi/2]. Any finite x; +-Inf -> +-pi/2; NaN -> 0.
/// atan(-0) = -0.
Real atan(Real x);

/// Arc tangent of y/x using the signs of both arguments, result in [-pi, pi].
/// Quadrants and signed zeros as C99 Annex F: atan2(+-0, +0) = +-0, atan2(+-0, -0) = +-pi,
/// atan2(y>0, +-0) = pi/2, atan2(y<0, +-0) = -pi/2, infinities give the limit angles.
/// Either argument NaN -> 0.
Real atan2(Real y, Real x);

/// Sine. |x| <= kTrigMaxArgument; otherwise (incl. +-Inf, NaN) returns 0. sin(-0) = -0.
Real sin(Real x);

/// Cosine. |x| <= kTrigMaxArgument; otherwise (incl. +-Inf, NaN) returns 1.
Real cos(Real x);

/// Sine and cosine with one argument reduction; bit-identical to sin(x) and cos(x).
/// Out-of-range / non-finite x: s = 0, c = 1.
void sincos(Real x, Real& s, Real& c);

/// Arc sine, result in [-pi/2, pi/2]. x is clamped to [-1, 1]; NaN -> 0. asin(-0) = -0.
Real asin(Real x);

/// Arc cosine, result in [0, pi]. x is clamped to [-1, 1]; NaN -> pi/2.
Real acos(Real x);

/// sinc(x) = sin(x)/x, sinc(0) = 1; even. |x| < 2^-10 uses the series
/// 1 - x^2/6 + x^4/120 (truncation error < x^6/5040 < 2e-22). NaN -> 1; |x| beyond
/// kTrigMaxArgument (incl. Inf) -> 0.
Real sinc(Real x);

/// a clamped to [-c, c] (c >= 0): exact, no rounding. NaN a -> NaN (callers check inputs).
constexpr Real clamp_abs(Real a, Real c) { return a > c ? c : (a < -c ? -c : a); }

}  // namespace vmnav::math
