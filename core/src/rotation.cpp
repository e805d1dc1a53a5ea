// rotation.cpp -- see geometry/rotation.hpp.
#include "vmnav/core/geometry/rotation.hpp"

#include <cmath>

#include "vmnav/core/math/elementary.hpp"

namespace vmnav::geometry {
namespace {

Real det3(const Mat3& m) {
  return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
         m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
         m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

}  // namespace

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << Real(0), -v.z(), v.y(),  //
      v.z(), Real(0), -v.x(),   //
      -v.y(), v.x(), Real(0);
  return S;
}

Status theta_u_from_rotation(const Mat3& R, Vec3& thetau) {
  thetau.setZero();
  if (!all_finite(R)) return Status::NonFiniteInput;
  const Mat3 E = R.transpose() * R - Mat3::Identity();
  for (Eigen::Index c = 0; c < 3; ++c) {
    for (Eigen::Index r = 0; r < 3; ++r) {
      if (!(std::abs(E(r, c)) <= kRotationTolerance)) return Status::InvalidArgument;
    }
  }
  if (!(std::abs(det3(R) - Real(1)) <= kRotationTolerance)) return Status::InvalidArgument;

  // eq. (23): antisymmetric vector a = (r32 - r23, r13 - r31, r21 - r12) = 2 sin(theta) u
  const Vec3 a(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  // eq. (23): cos(theta) = (trace - 1) / 2, clamped to [-1, 1] (R is only approximately a rotation)
  Real c = (R(0, 0) + R(1, 1) + R(2, 2) - Real(1)) / Real(2);
  if (c > Real(1)) c = Real(1);
  if (c < Real(-1)) c = Real(-1);
  const Real s = a.norm() / Real(2);
  // eq. (23): theta = acos(c), evaluated as atan2(sin, cos) (accurate near 0 and pi)
  const Real theta = math::atan2(s, c);

  if (c >= Real(0)) {
    // eq. (23): theta u = a / (2 sinc theta); sinc(theta) >= 2/pi here, no small divisor.
    thetau = a / (Real(2) * math::sinc(theta));
    return Status::Ok;
  }
  // theta > pi/2: symmetric part B = (R + R^T)/2 - c I = (1 - c) u u^T, 1 - c in (1, 2].
  Mat3 B = (R + R.transpose()) / Real(2);
  B.diagonal().array() -= c;
  Eigen::Index k = 0;
  if (B(1, 1) > B(k, k)) k = 1;
  if (B(2, 2) > B(k, k)) k = 2;
  // B(k,k) = (1 - c) u_k^2 >= (1 - c)/3 > 1/3
  Vec3 u = B.col(k);
  const Real nu = u.norm();
  if (!(nu > Real(0))) return Status::InvalidArgument;  // unreachable for a valid rotation
  u /= nu;
  // sign from the antisymmetric part (a = 2 sin(theta) u); at theta = pi a = 0 and u_k > 0 stays.
  if (u.dot(a) < Real(0)) u = -u;
  thetau = theta * u;
  return Status::Ok;
}

Mat3 rotation_from_theta_u(const Vec3& thetau) {
  if (!all_finite(thetau)) return Mat3::Identity();
  const Real theta = thetau.norm();
  if (!(theta <= math::kTrigMaxArgument)) return Mat3::Identity();
  const Mat3 S = skew(thetau);
  const Real sh = math::sinc(theta / Real(2));
  // Rodrigues: R = I + sinc(theta) [theta u]x + ((1 - cos theta)/theta^2) [theta u]x^2,
  // (1 - cos theta)/theta^2 = sinc^2(theta/2)/2
  return Mat3::Identity() + math::sinc(theta) * S + (sh * sh / Real(2)) * (S * S);
}

void exp_se3(const Vec6& v_dt, Mat3& dR, Vec3& dt) {
  dR.setIdentity();
  dt.setZero();
  if (!all_finite(v_dt)) return;
  const Vec3 rho = v_dt.head<3>();
  const Vec3 phi = v_dt.tail<3>();
  const Real theta = phi.norm();
  if (!(theta <= math::kTrigMaxArgument)) return;
  const Mat3 S = skew(phi);
  const Mat3 S2 = S * S;
  const Real sh = math::sinc(theta / Real(2));
  const Real a = math::sinc(theta);       // sin(theta)/theta
  const Real b = sh * sh / Real(2);       // (1 - cos theta)/theta^2
  Real c;                                 // (theta - sin theta)/theta^3
  const Real t2 = theta * theta;
  if (theta < static_cast<Real>(0.25)) {
    // series: sum_k (-1)^k theta^(2k) / (2k+3)!, truncation < theta^12/15! < 5e-20
    c = Real(1) / Real(6) -
        t2 * (Real(1) / Real(120) -
              t2 * (Real(1) / Real(5040) -
                    t2 * (Real(1) / Real(362880) -
                          t2 * (Real(1) / Real(39916800) - t2 * (Real(1) / Real(6227020800.0))))));
  } else {
    c = (Real(1) - a) / t2;
  }
  dR = Mat3::Identity() + a * S + b * S2;
  const Mat3 V = Mat3::Identity() + b * S + c * S2;
  dt = V * rho;
}

}  // namespace vmnav::geometry
