#include "synthetic.hpp"

#include <cmath>

namespace vmnav::test {

void relative_motion(const Pose& a, const Pose& b, Mat3& bRa, Vec3& bta) {
  // X_a = aRw X_w + atw  =>  X_w = aRw^T (X_a - atw);  X_b = bRw X_w + btw
  bRa = b.cRw * a.cRw.transpose();
  bta = b.ctw - bRa * a.ctw;
}

Mat3 axis_angle(const Vec3& axis, Real angle) {
  const Vec3 u = axis.normalized();
  Mat3 ux;
  ux << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return Mat3::Identity() + std::sin(angle) * ux + (1 - std::cos(angle)) * ux * ux;
}

Vec3 Rng::unit_vector() {
  Vec3 v = [&] { const auto r2 = gauss(1); const auto r1 = gauss(1); const auto r0 = gauss(1); return Vec3(r0, r1, r2); }();
  while (v.norm() < 1e-6) v = [&] { const auto r2 = gauss(1); const auto r1 = gauss(1); const auto r0 = gauss(1); return Vec3(r0, r1, r2); }();
  return v.normalized();
}

Mat3 Rng::rotation(Real max_angle) { return [&] { const auto r1 = uniform(0, max_angle); const auto r0 = unit_vector(); return axis_angle(r0, r1); }(); }

Pose random_camera_looking_at_origin(Rng& rng, Real dmin, Real dmax, Real max_tilt) {
  // Camera centre C on a sphere cap in front of the origin (z < 0 side), optical axis towards
  // the origin, then a random extra rotation of at most max_tilt.
  const Real dist = rng.uniform(dmin, dmax);
  Vec3 dir = rng.unit_vector();
  if (dir.z() > -0.3) dir = Vec3(dir.x() * 0.5, dir.y() * 0.5, -1).normalized();
  const Vec3 C = dist * dir;
  const Vec3 z = (-C).normalized();
  Vec3 up(0, 1, 0);
  if (std::abs(z.dot(up)) > 0.9) up = Vec3(1, 0, 0);
  const Vec3 x = up.cross(z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 wRc;
  wRc.col(0) = x;
  wRc.col(1) = y;
  wRc.col(2) = z;
  wRc = wRc * rng.rotation(max_tilt);
  Pose p;
  p.cRw = wRc.transpose();
  p.ctw = -p.cRw * C;
  return p;
}

std::vector<Vec3> random_points_on_plane(Rng& rng, const Vec3& n, Real d, int count, Real radius) {
  const Vec3 nn = n.normalized();
  Vec3 a = std::abs(nn.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 u = nn.cross(a).normalized();
  const Vec3 v = nn.cross(u);
  std::vector<Vec3> pts;
  pts.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const Real r = radius * std::sqrt(rng.uniform(0, 1));
    const Real t = rng.uniform(0, 2 * M_PI);
    pts.push_back(d * nn + r * std::cos(t) * u + r * std::sin(t) * v);
  }
  return pts;
}

std::vector<Vec3> random_points_in_box(Rng& rng, int count, Real half_size) {
  std::vector<Vec3> pts;
  pts.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i)
    [&] { const auto r2 = rng.uniform(-half_size, half_size); const auto r1 = rng.uniform(-half_size, half_size); const auto r0 = rng.uniform(-half_size, half_size); return pts.emplace_back(r0, r1, r2); }();
  return pts;
}

bool project(const Pose& pose, const Vec3& Xw, Vec2& xn) {
  const Vec3 Xc = pose.to_camera(Xw);
  if (Xc.z() <= 1e-6) return false;
  xn = Vec2(Xc.x() / Xc.z(), Xc.y() / Xc.z());
  return true;
}

}  // namespace vmnav::test
