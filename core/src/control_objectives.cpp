#include "vmnav/core/control/objectives.hpp"

#include <cmath>

#include "vmnav/core/control/smooth_step.hpp"
#include "vmnav/core/geometry/rotation.hpp"
#include "vmnav/core/math/elementary.hpp"

namespace vmnav::control {

Status interval_term(Real s, Real lower, Real upper, Real k, Real tol, IntervalTerm& out) {
  out = IntervalTerm{};
  if (!is_finite(s) || !is_finite(lower) || !is_finite(upper) || !is_finite(k) ||
      !is_finite(tol)) {
    return Status::NonFiniteInput;
  }
  if (!(k > 0) || !(lower < upper) || !(tol >= 0)) return Status::InvalidArgument;
  IntervalTerm t;
  t.u1 = s - upper;
  t.u2 = lower - s;
  // h(u) once per side (one atan), then g and g' from it as smooth_step_g / _dg compute them.
  const Real h1 = smooth_step_h(t.u1, k);
  const Real h2 = smooth_step_h(t.u2, k);
  // eq. (11)/(20)/(25): V = g(u1) + g(u2), g(u) = 1/2 u^2 h(u)
  t.value = static_cast<Real>(0.5) * t.u1 * t.u1 * h1 + static_cast<Real>(0.5) * t.u2 * t.u2 * h2;
  // eq. (13): e = dV/ds = g'(u1) - g'(u2), g'(u) = u h(u) + 1/2 u^2 h'(u)
  t.gradient = (t.u1 * h1 + static_cast<Real>(0.5) * t.u1 * t.u1 * smooth_step_dh(t.u1, k)) -
               (t.u2 * h2 + static_cast<Real>(0.5) * t.u2 * t.u2 * smooth_step_dh(t.u2, k));
  // METHOD.md 6.2: row activation weight
  t.weight = h1 + h2;
  const Real slack = tol * (upper - lower);
  t.satisfied = t.u1 <= slack && t.u2 <= slack;
  if (!is_finite(t.value) || !is_finite(t.gradient) || !is_finite(t.weight)) {
    return Status::NumericalFailure;
  }
  out = t;
  return Status::Ok;
}

Status area_interaction_matrix(const Moments& current, Real a_n, bool use_eps, Real Z_star,
                               RowVec6& L) {
  L.setZero();
  if (!is_finite(a_n) || !is_finite(Z_star)) return Status::NonFiniteInput;
  if (!(Z_star > 0)) return Status::InvalidArgument;
  Real eps_1 = 0;
  Real eps_2 = 0;
  const Status st = area_eps(current, eps_1, eps_2);
  if (!ok(st)) return st;
  if (!use_eps) {
    eps_1 = 0;
    eps_2 = 0;
  }
  // eq. (17)
  L << 0, 0, -1 / Z_star, -a_n * eps_1, a_n * eps_2, 0;
  return Status::Ok;
}

Status area_objective(const Moments& current, const Moments& desired, const AreaParams& params,
                      AreaObjective& out) {
  out = AreaObjective{};
  if (!is_finite(params.p) || !is_finite(params.k) || !is_finite(params.Z_star) ||
      !is_finite(params.tolerance)) {
    return Status::NonFiniteInput;
  }
  if (!(params.p > 0) || !(params.p < 1) || !(params.k > 0) || !(params.Z_star > 0) ||
      !(params.tolerance >= 0)) {
    return Status::InvalidArgument;
  }
  AreaObjective o;
  Status st = normalized_area(current.a, desired.a, o.a_n);  // eq. (9)
  if (!ok(st)) return st;
  // eq. (10): a_n* = 1
  o.a_m = 1 - params.p;
  o.a_M = 1 + params.p;
  // eq. (11), (13)
  st = interval_term(o.a_n, o.a_m, o.a_M, params.k, params.tolerance, o.term);
  if (!ok(st)) return st;
  // eq. (18)
  st = area_eps(current, o.eps_1, o.eps_2);
  if (!ok(st)) return st;
  if (!params.use_eps) {
    o.eps_1 = 0;
    o.eps_2 = 0;
  }
  // eq. (17)
  st = area_interaction_matrix(current, o.a_n, params.use_eps, params.Z_star, o.L);
  if (!ok(st)) return st;
  out = o;
  return Status::Ok;
}

Status point_interaction_matrix(const Vec2& x, Real inv_depth, Mat26& L) {
  L.setZero();
  if (!all_finite(x) || !is_finite(inv_depth)) return Status::NonFiniteInput;
  if (!(inv_depth > 0)) return Status::InvalidArgument;
  const Real xx = x.x();
  const Real yy = x.y();
  // eq. (21)-(22): L_x = [ inv_depth S  Q ]
  L << -inv_depth, 0, inv_depth * xx, xx * yy, -(1 + xx * xx), yy,  //
      0, -inv_depth, inv_depth * yy, 1 + yy * yy, -xx * yy, -xx;
  if (!all_finite(L)) {
    L.setZero();
    return Status::NumericalFailure;
  }
  return Status::Ok;
}

Status point_visibility_objective(const Vec2& x, Real rho, Real d_next, const ImageBounds& bounds,
                                  const VisibilityParams& params, PointVisibilityObjective& out) {
  out = PointVisibilityObjective{};
  if (!all_finite(x) || !is_finite(rho) || !is_finite(d_next) || !is_finite(bounds.x_min) ||
      !is_finite(bounds.x_max) || !is_finite(bounds.y_min) || !is_finite(bounds.y_max) ||
      !is_finite(params.alpha) || !is_finite(params.k) || !is_finite(params.tolerance)) {
    return Status::NonFiniteInput;
  }
  if (!(rho > 0) || !(d_next > 0) || !(params.alpha >= 0) || !(params.k > 0) ||
      !(params.tolerance >= 0)) {
    return Status::InvalidArgument;
  }
  const Real x_lo = bounds.x_min + params.alpha;
  const Real x_hi = bounds.x_max - params.alpha;
  const Real y_lo = bounds.y_min + params.alpha;
  const Real y_hi = bounds.y_max - params.alpha;
  if (!(x_lo < x_hi) || !(y_lo < y_hi)) return Status::InvalidArgument;
  PointVisibilityObjective o;
  // eq. (19)-(20), margin inside g ([choice], METHOD.md 3.B)
  Status st = interval_term(x.x(), x_lo, x_hi, params.k, params.tolerance, o.term_x);
  if (!ok(st)) return st;
  st = interval_term(x.y(), y_lo, y_hi, params.k, params.tolerance, o.term_y);
  if (!ok(st)) return st;
  o.value = o.term_x.value + o.term_y.value;
  // eq. (21)-(22) with the depth term 1/(d_{i+1} rho_j)
  const Real inv_depth = 1 / (d_next * rho);
  st = point_interaction_matrix(x, inv_depth, o.L);
  if (!ok(st)) return st;
  out = o;
  return Status::Ok;
}

Status thetau_interaction_matrix(const Vec3& thetau, Mat3& L_w) {
  L_w.setZero();
  if (!all_finite(thetau)) return Status::NonFiniteInput;
  const Real theta = thetau.norm();
  if (!(theta <= math::kPi + static_cast<Real>(1e-6))) return Status::InvalidArgument;
  // eq. (26): L_w = I + (theta/2)[u]x + (1 - sinc(theta)/sinc^2(theta/2)) [u]x^2
  //               = I + 1/2 [tu]x + c [tu]x^2,  c = (1 - sinc theta / sinc^2(theta/2)) / theta^2
  Real c = 0;
  if (theta < static_cast<Real>(1e-2)) {
    const Real t2 = theta * theta;
    c = static_cast<Real>(1.0 / 12.0) + t2 * (static_cast<Real>(1.0 / 720.0) +
                                              t2 * static_cast<Real>(1.0 / 30240.0));
  } else {
    const Real sh = math::sinc(theta / 2);
    c = (1 - math::sinc(theta) / (sh * sh)) / (theta * theta);
  }
  const Mat3 S = geometry::skew(thetau);
  const Mat3 S2 = S.lazyProduct(S);
  L_w = Mat3::Identity() + static_cast<Real>(0.5) * S + c * S2;
  if (!all_finite(L_w)) {
    L_w.setZero();
    return Status::NumericalFailure;
  }
  return Status::Ok;
}

Status orientation_objective(const Vec3& thetau, const OrientationParams& params,
                             OrientationObjective& out) {
  out = OrientationObjective{};
  if (!all_finite(thetau) || !is_finite(params.p_theta) || !is_finite(params.k) ||
      !is_finite(params.tolerance)) {
    return Status::NonFiniteInput;
  }
  if (!(params.p_theta > 0) || !(params.k > 0) || !(params.tolerance >= 0)) {
    return Status::InvalidArgument;
  }
  OrientationObjective o;
  for (Count i = 0; i < 3; ++i) {
    // eq. (24)-(25)
    const Status st =
        interval_term(thetau(i), -params.p_theta, params.p_theta, params.k, params.tolerance,
                      o.term[i]);
    if (!ok(st)) return st;
    o.value += o.term[i].value;
  }
  // eq. (26): L_thetau = [0_3  L_w]
  Mat3 L_w;
  const Status st = thetau_interaction_matrix(thetau, L_w);
  if (!ok(st)) return st;
  o.L.setZero();
  o.L.block<3, 3>(0, 3) = L_w;
  out = o;
  return Status::Ok;
}

}  // namespace vmnav::control
