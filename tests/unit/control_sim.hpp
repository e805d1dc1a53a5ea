// Test-side helpers of the control tests: a camera pose wMc updated on the right by the exp of
// a twist (std:: trigonometry, test-side only), projection, scenes. Not part of the core.
#pragma once

#include <cmath>
#include <vector>

#include "vmnav/core/types.hpp"

namespace vmnav::test::ctl {

inline Mat3 skew3(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// exp of a twist xi = (rho, phi) of se(3): X_c = dR X_c' + dt (displacement of c' in c).
inline void exp_twist(const Vec6& xi, Mat3& dR, Vec3& dt) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  const double th = phi.norm();
  const Mat3 W = skew3(phi);
  double A, B, C;
  if (th < 1e-4) {
    A = 1 - th * th / 6;
    B = 0.5 - th * th / 24;
    C = 1.0 / 6 - th * th / 120;
  } else {
    A = std::sin(th) / th;
    B = (1 - std::cos(th)) / (th * th);
    C = (th - std::sin(th)) / (th * th * th);
  }
  dR = Mat3::Identity() + A * W + B * W * W;
  const Mat3 V = Mat3::Identity() + B * W + C * W * W;
  dt = V * rho;
}

inline Mat3 rot(const Vec3& thetau) {
  Mat3 R;
  Vec3 t;
  Vec6 xi;
  xi << 0, 0, 0, thetau;
  exp_twist(xi, R, t);
  return R;
}

/// Camera pose in the world: X_c = wRc^T (X_w - wtc).
struct Cam {
  Mat3 wRc = Mat3::Identity();
  Vec3 wtc = Vec3::Zero();

  Vec3 to_cam(const Vec3& Xw) const { return wRc.transpose() * (Xw - wtc); }
  Vec2 project(const Vec3& Xw) const {
    const Vec3 X = to_cam(Xw);
    return Vec2(X.x() / X.z(), X.y() / X.z());
  }
  /// wMc <- wMc exp(dt [v, omega])
  Cam moved(const Vec6& v, double dt) const {
    Mat3 dR;
    Vec3 dtr;
    exp_twist(dt * v, dR, dtr);
    Cam c;
    c.wRc = wRc * dR;
    c.wtc = wtc + wRc * dtr;
    return c;
  }
};

/// Camera at centre C looking at target (optical axis z towards it), with an extra roll.
inline Cam look_at(const Vec3& C, const Vec3& target, double roll = 0) {
  const Vec3 z = (target - C).normalized();
  Vec3 up(0, -1, 0);
  if (std::abs(z.dot(up)) > 0.95) up = Vec3(1, 0, 0);
  Vec3 x = up.cross(z).normalized();
  // keep image y pointing "down" (y = z x x)
  Vec3 y = z.cross(x);
  Cam c;
  c.wRc.col(0) = x;
  c.wRc.col(1) = y;
  c.wRc.col(2) = z;
  c.wRc = c.wRc * rot(Vec3(0, 0, roll));
  c.wtc = C;
  return c;
}

inline std::vector<Vec2> project_all(const Cam& c, const std::vector<Vec3>& X) {
  std::vector<Vec2> out;
  out.reserve(X.size());
  for (const Vec3& p : X) out.push_back(c.project(p));
  return out;
}

}  // namespace vmnav::test::ctl
