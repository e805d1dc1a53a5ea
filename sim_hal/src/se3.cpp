#include "vmnav/sim/se3.hpp"

#include <cmath>
#include <stdexcept>

namespace vmnav::sim {

Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

namespace {
// Coefficients A = sin(t)/t, B = (1-cos t)/t^2, C = (t - sin t)/t^3, with series near 0.
void coeffs(Real th, Real& A, Real& B, Real& C) {
  const Real t2 = th * th;
  if (th < Real(1e-4)) {
    A = 1 - t2 / 6 + t2 * t2 / 120;
    B = Real(0.5) - t2 / 24 + t2 * t2 / 720;
    C = Real(1) / 6 - t2 / 120 + t2 * t2 / 5040;
  } else {
    A = std::sin(th) / th;
    B = (1 - std::cos(th)) / t2;
    C = (th - std::sin(th)) / (t2 * th);
  }
}
}  // namespace

Mat3 exp_so3(const Vec3& w) {
  Real A, B, C;
  coeffs(w.norm(), A, B, C);
  const Mat3 W = skew(w);
  return Mat3::Identity() + A * W + B * W * W;
}

Vec3 log_so3(const Mat3& R) {
  const Eigen::AngleAxis<Real> aa(R);
  return aa.axis() * aa.angle();
}

Pose exp_se3(const Vec6& xi) {
  const Vec3 v = xi.head<3>();
  const Vec3 w = xi.tail<3>();
  Real A, B, C;
  coeffs(w.norm(), A, B, C);
  const Mat3 W = skew(w);
  const Mat3 W2 = W * W;
  Pose p;
  p.R = Mat3::Identity() + A * W + B * W2;
  p.t = (Mat3::Identity() + B * W + C * W2) * v;
  return p;
}

Mat3 orthonormalize(const Mat3& R) {
  Eigen::Quaternion<Real> q(R);
  q.normalize();
  return q.toRotationMatrix();
}

Pose integrate(const Pose& T, const Vec6& xi, Real dt) {
  Pose out = T * exp_se3(dt * xi);
  out.R = orthonormalize(out.R);
  return out;
}

Pose look_at(const Vec3& position, const Vec3& target, const Vec3& up) {
  const Vec3 d = target - position;
  if (d.norm() < 1e-12) throw std::invalid_argument("look_at: target equals position");
  const Vec3 z = d.normalized();
  Vec3 y = -(up - up.dot(z) * z);
  if (y.norm() < 1e-9) throw std::invalid_argument("look_at: 'up' is parallel to the optical axis");
  y.normalize();
  const Vec3 x = y.cross(z);
  Pose p;
  p.R.col(0) = x;
  p.R.col(1) = y;
  p.R.col(2) = z;
  p.t = position;
  return p;
}

Pose from_rpy(const Vec3& position, Real roll, Real pitch, Real yaw) {
  Mat3 base;
  base.col(0) = Vec3(0, -1, 0);
  base.col(1) = Vec3(0, 0, -1);
  base.col(2) = Vec3(1, 0, 0);
  const Mat3 Rz = exp_so3(Vec3(0, 0, yaw));
  const Mat3 Ry = exp_so3(Vec3(0, pitch, 0));
  const Mat3 Rx = exp_so3(Vec3(roll, 0, 0));
  return Pose{Rz * Ry * Rx * base, position};
}

Real rotation_angle_between(const Pose& a, const Pose& b) {
  return log_so3(a.R.transpose() * b.R).norm();
}

}  // namespace vmnav::sim
