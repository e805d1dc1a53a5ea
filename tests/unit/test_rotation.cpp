// Tests of geometry/rotation.hpp: skew, theta-u (eq. (23)) on all of [0, pi], Rodrigues,
// exp_se3, input validation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <cstdio>
#include <limits>

#include "synthetic.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using vmnav::geometry::exp_se3;
using vmnav::geometry::rotation_from_theta_u;
using vmnav::geometry::skew;
using vmnav::geometry::theta_u_from_rotation;

namespace {

Real max_abs(const Mat3& A) { return A.cwiseAbs().maxCoeff(); }

// Exact rotation by pi about u: 2 u u^T - I.
Mat3 rotation_pi(const Vec3& u) { return Real(2) * u * u.transpose() - Mat3::Identity(); }

// Matrix exponential of a 4x4 in long double (scaling and squaring + Taylor), test oracle.
using Mat4L = Eigen::Matrix<long double, 4, 4>;
Mat4L expm(const Mat4L& A) {
  int s = 0;
  long double n = A.cwiseAbs().rowwise().sum().maxCoeff();
  while (n > 0.5L) {
    n /= 2;
    ++s;
  }
  const Mat4L B = A / std::ldexp(1.0L, s);
  Mat4L term = Mat4L::Identity(), sum = Mat4L::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * B / static_cast<long double>(k);
    sum += term;
  }
  for (int i = 0; i < s; ++i) sum = sum * sum;
  return sum;
}

}  // namespace

TEST(Rotation, Skew) {
  const Vec3 v(1, -2, 3), w(0.5, 4, -1);
  EXPECT_LE((skew(v) * w - v.cross(w)).norm(), 1e-15);
  EXPECT_EQ(skew(v).transpose(), -skew(v));
}

TEST(Rotation, ThetaURoundTripRandom) {
  test::Rng rng(2024);
  struct Band {
    const char* name;
    double lo, hi;  // angle range (rad)
  };
  const Band bands[] = {{"uniform [0, pi]", 0.0, M_PI},
                        {"near 0 [1e-12, 1e-4]", 1e-12, 1e-4},
                        {"near pi [pi-1e-4, pi-1e-12]", 1e-12, 1e-4}};
  for (int b = 0; b < 3; ++b) {
    double max_rt = 0, max_ang = 0, max_vec = 0;
    for (int i = 0; i < 1000; ++i) {
      const Vec3 u = rng.unit_vector();
      double angle;
      if (b == 0) {
        angle = rng.uniform(0, M_PI);
      } else {
        // log-uniform in [lo, hi]
        const double e = rng.uniform(std::log(bands[b].lo), std::log(bands[b].hi));
        angle = b == 1 ? std::exp(e) : M_PI - std::exp(e);
      }
      const Mat3 R = test::axis_angle(u, angle);
      Vec3 tu;
      ASSERT_EQ(theta_u_from_rotation(R, tu), Status::Ok);
      const Mat3 R2 = rotation_from_theta_u(tu);
      max_rt = std::max(max_rt, static_cast<double>(max_abs(R2 - R)));
      max_ang = std::max(max_ang, std::abs(static_cast<double>(tu.norm()) - angle));
      max_vec = std::max(max_vec, static_cast<double>((tu - angle * u).norm()));
    }
    std::printf("[ rotation ] %-28s round trip |R' - R|max %.3g, angle err %.3g rad, "
                "theta-u vector err %.3g\n",
                bands[b].name, max_rt, max_ang, max_vec);
    EXPECT_LT(max_rt, 1e-12) << bands[b].name;
    EXPECT_LT(max_ang, 1e-9) << bands[b].name;
    EXPECT_LT(max_vec, 1e-9) << bands[b].name;
  }
}

TEST(Rotation, ThetaUExactlyPi) {
  test::Rng rng(7);
  double max_rt = 0, max_ang = 0;
  for (int i = 0; i < 1000; ++i) {
    Vec3 u = rng.unit_vector();
    if (i < 3) u = Vec3::Unit(i);  // axes
    const Mat3 R = rotation_pi(u);
    Vec3 tu;
    ASSERT_EQ(theta_u_from_rotation(R, tu), Status::Ok);
    max_ang = std::max(max_ang, std::abs(static_cast<double>(tu.norm()) - M_PI));
    // u and -u are both valid at pi
    const double e = std::min((tu - M_PI * u).norm(), (tu + M_PI * u).norm());
    ASSERT_LT(e, 1e-9);
    max_rt = std::max(max_rt, static_cast<double>(max_abs(rotation_from_theta_u(tu) - R)));
  }
  std::printf("[ rotation ] exactly pi: round trip %.3g, angle err %.3g\n", max_rt, max_ang);
  EXPECT_LT(max_rt, 1e-12);
  EXPECT_LT(max_ang, 1e-9);
  // M_PI through Rodrigues (libm) too
  Vec3 tu;
  ASSERT_EQ(theta_u_from_rotation(test::axis_angle(Vec3(1, 2, 3), M_PI), tu), Status::Ok);
  EXPECT_NEAR(tu.norm(), M_PI, 1e-9);
}

TEST(Rotation, ThetaUIdentityAndTiny) {
  Vec3 tu(1, 1, 1);
  ASSERT_EQ(theta_u_from_rotation(Mat3::Identity(), tu), Status::Ok);
  EXPECT_EQ(tu, Vec3::Zero());
  // 1e-15 rad: still exact direction
  const Vec3 w(1e-15, -2e-15, 0.5e-15);
  const Mat3 R = rotation_from_theta_u(w);
  ASSERT_EQ(theta_u_from_rotation(R, tu), Status::Ok);
  EXPECT_LE((tu - w).norm(), 1e-28);
}

TEST(Rotation, RodriguesMatchesLibm) {
  test::Rng rng(11);
  double max_e = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 u = rng.unit_vector();
    const double angle = i % 2 ? rng.uniform(0, 2 * M_PI) : std::exp(rng.uniform(-30, 0));
    const Mat3 R = rotation_from_theta_u(angle * u);
    max_e = std::max(max_e, static_cast<double>(max_abs(R - test::axis_angle(u, angle))));
    ASSERT_LE(max_abs(R.transpose() * R - Mat3::Identity()), 4e-15);
    ASSERT_NEAR(R.determinant(), 1.0, 4e-15);
  }
  std::printf("[ rotation ] Rodrigues vs libm max |dR| %.3g\n", max_e);
  EXPECT_LT(max_e, 4e-15);
  EXPECT_EQ(rotation_from_theta_u(Vec3::Zero()), Mat3::Identity());
}

TEST(Rotation, InvalidInputs) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  Vec3 tu(1, 2, 3);
  Mat3 R = Mat3::Identity();
  R(1, 2) = nan;
  EXPECT_EQ(theta_u_from_rotation(R, tu), Status::NonFiniteInput);
  EXPECT_EQ(tu, Vec3::Zero());
  R = Mat3::Identity();
  R(0, 0) = inf;
  tu.setOnes();
  EXPECT_EQ(theta_u_from_rotation(R, tu), Status::NonFiniteInput);
  EXPECT_EQ(tu, Vec3::Zero());
  tu.setOnes();
  EXPECT_EQ(theta_u_from_rotation(Real(2) * Mat3::Identity(), tu), Status::InvalidArgument);
  EXPECT_EQ(tu, Vec3::Zero());
  EXPECT_EQ(theta_u_from_rotation(Mat3::Zero(), tu), Status::InvalidArgument);
  Mat3 refl = Mat3::Identity();
  refl(2, 2) = -1;  // orthogonal, det = -1
  EXPECT_EQ(theta_u_from_rotation(refl, tu), Status::InvalidArgument);
  EXPECT_EQ(tu, Vec3::Zero());
  // slightly non-orthonormal within tolerance: accepted
  R = test::axis_angle(Vec3(0, 0, 1), 0.3);
  R(0, 1) += 1e-9;
  EXPECT_EQ(theta_u_from_rotation(R, tu), Status::Ok);
  EXPECT_NEAR(tu.z(), 0.3, 1e-8);
  // non-finite / huge theta-u -> identity
  EXPECT_EQ(rotation_from_theta_u(Vec3(nan, 0, 0)), Mat3::Identity());
  EXPECT_EQ(rotation_from_theta_u(Vec3(1e30, 0, 0)), Mat3::Identity());
  Mat3 dR;
  Vec3 dt;
  Vec6 v;
  v << 1, 2, 3, inf, 0, 0;
  exp_se3(v, dR, dt);
  EXPECT_EQ(dR, Mat3::Identity());
  EXPECT_EQ(dt, Vec3::Zero());
}

TEST(Rotation, ExpSE3MatchesMatrixExponential) {
  test::Rng rng(99);
  double max_r = 0, max_t = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 rho = [&] { const auto r2 = rng.uniform(-1, 1); const auto r1 = rng.uniform(-1, 1); const auto r0 = rng.uniform(-1, 1); return Vec3(r0, r1, r2); }();
    const double angle = i % 3 == 0 ? std::exp(rng.uniform(-25, -1)) : rng.uniform(0, 3.1);
    const Vec3 phi = angle * rng.unit_vector();
    Vec6 v;
    v << rho, phi;
    Mat3 dR;
    Vec3 dt;
    exp_se3(v, dR, dt);
    Mat4L A = Mat4L::Zero();
    A.block<3, 3>(0, 0) = skew(phi).cast<long double>();
    A.block<3, 1>(0, 3) = rho.cast<long double>();
    const Mat4L E = expm(A);
    max_r = std::max(max_r, static_cast<double>((dR.cast<long double>() - E.block<3, 3>(0, 0)).cwiseAbs().maxCoeff()));
    max_t = std::max(max_t, static_cast<double>((dt.cast<long double>() - E.block<3, 1>(0, 3)).cwiseAbs().maxCoeff()));
  }
  std::printf("[ rotation ] exp_se3 vs expm: |dR| %.3g, |dt| %.3g\n", max_r, max_t);
  EXPECT_LT(max_r, 1e-14);
  EXPECT_LT(max_t, 1e-14);
  // pure translation
  Vec6 v;
  v << 0.1, -0.2, 0.3, 0, 0, 0;
  Mat3 dR;
  Vec3 dt;
  exp_se3(v, dR, dt);
  EXPECT_EQ(dR, Mat3::Identity());
  EXPECT_EQ(dt, Vec3(0.1, -0.2, 0.3));
}

TEST(Rotation, ExpSE3ComposesAsConstantTwist) {
  // Integrating a constant twist in N equal steps equals one step of N*dt.
  Vec6 v;
  v << 0.3, -0.1, 0.5, 0.2, -0.4, 0.1;
  Mat3 R1;
  Vec3 t1;
  exp_se3(v, R1, t1);
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  for (int k = 0; k < 100; ++k) {
    Mat3 dR;
    Vec3 dt;
    exp_se3(v / 100, dR, dt);
    t = t + R * dt;
    R = R * dR;
  }
  EXPECT_LT(max_abs(R - R1), 1e-14);
  EXPECT_LT((t - t1).norm(), 1e-14);
}
