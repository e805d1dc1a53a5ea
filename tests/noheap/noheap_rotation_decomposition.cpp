// No heap at run time: every function of math/elementary.hpp, geometry/rotation.hpp and
// geometry/decomposition.hpp under the allocation counter (inputs prepared outside the scope).
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.hpp"
#include "synthetic.hpp"
#include "vmnav/core/geometry/decomposition.hpp"
#include "vmnav/core/geometry/rotation.hpp"
#include "vmnav/core/math/elementary.hpp"

using namespace vmnav;

TEST(NoHeapRotationDecomposition, Elementary) {
  volatile Real x = static_cast<Real>(0.7);
  Real acc = 0;
  Real s = 0, c = 0;
  vmnav::test::AllocScope scope;
  acc += math::atan(x) + math::atan2(x, -x) + math::sin(x) + math::cos(x) + math::asin(x) +
         math::acos(x) + math::sinc(x) + math::sin(static_cast<Real>(1e5) * x);
  math::sincos(x, s, c);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(is_finite(acc + s + c));
}

TEST(NoHeapRotationDecomposition, Rotation) {
  const Vec3 w(0.3, -0.2, 2.9);
  Vec6 twist;
  twist << 0.1, 0.2, -0.3, 0.01, 0.02, -0.03;
  Vec3 tu, tu_pi, dt;
  Mat3 R, dR, S;
  const Mat3 Rpi = Real(2) * Vec3(0, 0.6, 0.8) * Vec3(0, 0.6, 0.8).transpose() - Mat3::Identity();
  Status s1, s2;
  vmnav::test::AllocScope scope;
  S = geometry::skew(w);
  R = geometry::rotation_from_theta_u(w);
  R = geometry::exp_so3(w);
  s1 = geometry::theta_u_from_rotation(R, tu);
  s2 = geometry::theta_u_from_rotation(Rpi, tu_pi);
  geometry::exp_se3(twist, dR, dt);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(s1, Status::Ok);
  EXPECT_EQ(s2, Status::Ok);
  EXPECT_TRUE(all_finite(S) && all_finite(dR) && all_finite(dt));
}

TEST(NoHeapRotationDecomposition, Decomposition) {
  // one noise-free planar scene, prepared outside the scope
  vmnav::test::Rng rng(3);
  const Mat3 bRa = rng.rotation(0.3);
  const Vec3 bta(0.2, -0.1, 0.3);
  const Vec3 n_a = Vec3(0.1, -0.2, 1).normalized();
  const Real d = 2;
  const Mat3 H = bRa + bta * n_a.transpose() / d;
  std::vector<Vec2> xa, xb;
  for (int j = 0; j < 10; ++j) {
    const Vec2 p(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4));
    const Vec3 m = H * Vec3(p.x(), p.y(), 1);
    xa.push_back(p);
    xb.push_back(Vec2(m.x() / m.z(), m.y() / m.z()));
  }
  const Count n = static_cast<Count>(xa.size());
  geometry::HomographyDecomposition out, out_rot, out_bad;
  geometry::HomographyCandidates cand;
  Count ns = 0;
  Real tau = 0, rho = 0;
  Status s1, s2, s3, s4, s5;
  vmnav::test::AllocScope scope;
  s1 = geometry::homography_candidates(H, xa.data(), xb.data(), n, cand);
  s2 = geometry::decompose_homography(H, xa.data(), xb.data(), n, &n_a, out, &ns);
  s3 = geometry::depth_ratios(out.bRa, out.bta_over_d, xa[0], xb[0], tau, rho);
  s4 = geometry::decompose_homography(bRa, xa.data(), xa.data(), 1, nullptr, out_rot);
  s5 = geometry::decompose_homography(Mat3::Zero(), xa.data(), xb.data(), n, nullptr, out_bad);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(s1, Status::Ok);
  EXPECT_EQ(s2, Status::Ok);
  EXPECT_EQ(s3, Status::Ok);
  (void)s4;
  EXPECT_EQ(s5, Status::Degenerate);
}
