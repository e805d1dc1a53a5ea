#include "vmnav/core/control/moments.hpp"

#include <cmath>

namespace vmnav::control {

namespace {

// The first pass of both: the argument checks and the centroid.
Status centroid(const Vec2* points, Count n, Real& xg, Real& yg) {
  if (points == nullptr && n > 0) return Status::InvalidArgument;
  if (n < 3) return Status::TooFewPoints;
  if (n > kMaxTrackedPoints) return Status::CapacityExceeded;
  Real sx = 0;
  Real sy = 0;
  for (Count k = 0; k < n; ++k) {
    if (!is_finite(points[k].x()) || !is_finite(points[k].y())) return Status::NonFiniteInput;
    sx += points[k].x();
    sy += points[k].y();
  }
  xg = sx / static_cast<Real>(n);
  yg = sy / static_cast<Real>(n);
  return Status::Ok;
}

}  // namespace

Status compute_moments(const Vec2* points, Count n, Moments& out) {
  out = Moments{};
  Moments m;
  const Status s = centroid(points, n, m.xg, m.yg);
  if (s != Status::Ok) return s;
  m.n = n;
  for (Count k = 0; k < n; ++k) {
    const Real dx = points[k].x() - m.xg;
    const Real dy = points[k].y() - m.yg;
    const Real dx2 = dx * dx;
    const Real dy2 = dy * dy;
    m.mu20 += dx2;
    m.mu02 += dy2;
    m.mu11 += dx * dy;
    m.mu21 += dx2 * dy;
    m.mu12 += dx * dy2;
    m.mu30 += dx2 * dx;
    m.mu03 += dy2 * dy;
  }
  // eq. (8)
  m.a = m.mu20 + m.mu02;
  if (!is_finite(m.a) || !is_finite(m.mu30) || !is_finite(m.mu03) || !is_finite(m.mu21) ||
      !is_finite(m.mu12)) {
    return Status::NonFiniteInput;  // overflow of huge (but finite) coordinates
  }
  if (!(m.a > kMinArea)) return Status::Degenerate;
  out = m;
  return Status::Ok;
}

Status compute_area(const Vec2* points, Count n, Real& a) {
  a = 0;
  Real xg = 0;
  Real yg = 0;
  const Status s = centroid(points, n, xg, yg);
  if (s != Status::Ok) return s;
  Real mu20 = 0;
  Real mu02 = 0;
  for (Count k = 0; k < n; ++k) {  // the same sums, in the same order, as compute_moments
    const Real dx = points[k].x() - xg;
    const Real dy = points[k].y() - yg;
    mu20 += dx * dx;
    mu02 += dy * dy;
  }
  // eq. (8)
  const Real area = mu20 + mu02;
  if (!is_finite(area)) return Status::NonFiniteInput;
  if (!(area > kMinArea)) return Status::Degenerate;
  a = area;
  return Status::Ok;
}

Status area_eps(const Moments& m, Real& eps_1, Real& eps_2) {
  eps_1 = 0;
  eps_2 = 0;
  if (!is_finite(m.a) || !is_finite(m.xg) || !is_finite(m.yg) || !is_finite(m.mu20) ||
      !is_finite(m.mu02) || !is_finite(m.mu11) || !is_finite(m.mu21) || !is_finite(m.mu12) ||
      !is_finite(m.mu30) || !is_finite(m.mu03)) {
    return Status::NonFiniteInput;
  }
  if (!(m.a > kMinArea)) return Status::Degenerate;
  // eq. (18)
  const Real e1 = m.yg + (m.yg * m.mu02 + m.xg * m.mu11 + m.mu21 + m.mu03) / m.a;
  const Real e2 = m.xg + (m.xg * m.mu20 + m.yg * m.mu11 + m.mu12 + m.mu30) / m.a;
  if (!is_finite(e1) || !is_finite(e2)) return Status::NumericalFailure;
  eps_1 = e1;
  eps_2 = e2;
  return Status::Ok;
}

Status normalized_area(Real a, Real a_star, Real& a_n) {
  a_n = 0;
  if (!is_finite(a) || !is_finite(a_star)) return Status::NonFiniteInput;
  if (!(a > kMinArea) || !(a_star > kMinArea)) return Status::Degenerate;
  // eq. (9)
  const Real r = std::sqrt(a_star / a);
  if (!is_finite(r)) return Status::NumericalFailure;
  a_n = r;
  return Status::Ok;
}

}  // namespace vmnav::control
