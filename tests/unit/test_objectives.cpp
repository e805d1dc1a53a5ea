// Objectives of the qualitative law: gradients vs finite differences of the objectives, and
// every interaction matrix vs finite differences of its feature under small camera motions
// wMc <- wMc exp(dt [v, omega]) (central differences, dt = 1e-6).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "control_sim.hpp"
#include "synthetic.hpp"
#include "vmnav/core/control/moments.hpp"
#include "vmnav/core/control/objectives.hpp"
#include "vmnav/core/control/smooth_step.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using namespace vmnav::control;
using vmnav::test::ctl::Cam;

namespace {
constexpr double kDt = 1e-6;

Vec6 random_twist(test::Rng& rng) {
  Vec6 v;
  for (int i = 0; i < 6; ++i) v(i) = rng.uniform(-1, 1);
  return v;
}

// a_n of the points seen from cam, against a fixed a*
double an_of(const Cam& c, const std::vector<Vec3>& X, double a_star) {
  auto p = test::ctl::project_all(c, X);
  Moments m;
  EXPECT_EQ(compute_moments(p.data(), static_cast<Count>(p.size()), m), Status::Ok);
  Real an = 0;
  EXPECT_EQ(normalized_area(m.a, a_star, an), Status::Ok);
  return an;
}

Vec3 thetau_of(const Cam& cur, const Cam& next) {
  const Mat3 nRc = next.wRc.transpose() * cur.wRc;
  Vec3 tu;
  EXPECT_EQ(geometry::theta_u_from_rotation(nRc, tu), Status::Ok);
  return tu;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
TEST(IntervalTerm, GradientWeightAndSatisfied) {
  const double k = 20;
  for (double s = -1.0; s <= 1.0; s += 0.0625) {
    IntervalTerm t, tp, tm;
    ASSERT_EQ(interval_term(s, -0.2, 0.3, k, 0.05, t), Status::Ok);
    ASSERT_EQ(interval_term(s + kDt, -0.2, 0.3, k, 0.05, tp), Status::Ok);
    ASSERT_EQ(interval_term(s - kDt, -0.2, 0.3, k, 0.05, tm), Status::Ok);
    EXPECT_NEAR(t.gradient, (tp.value - tm.value) / (2 * kDt), 1e-8) << s;
    EXPECT_NEAR(t.weight, smooth_step_h(s - 0.3, k) + smooth_step_h(-0.2 - s, k), 1e-15);
    EXPECT_GT(t.weight, 0.0);
    EXPECT_LE(t.weight, 1.0 + 1e-12);
    const double slack = 0.05 * 0.5;
    EXPECT_EQ(t.satisfied, s >= -0.2 - slack && s <= 0.3 + slack) << s;
  }
  IntervalTerm t;
  ASSERT_EQ(interval_term(0.5, -0.2, 0.3, k, 0.0, t), Status::Ok);
  EXPECT_GT(t.gradient, 0.0);  // above the interval: positive gradient
  ASSERT_EQ(interval_term(-0.5, -0.2, 0.3, k, 0.0, t), Status::Ok);
  EXPECT_LT(t.gradient, 0.0);
  EXPECT_EQ(interval_term(0, 0.3, -0.2, k, 0.05, t), Status::InvalidArgument);
  EXPECT_EQ(interval_term(0, -0.2, 0.3, 0, 0.05, t), Status::InvalidArgument);
  EXPECT_EQ(interval_term(0, -0.2, 0.3, k, -1, t), Status::InvalidArgument);
  EXPECT_EQ(interval_term(std::nan(""), -0.2, 0.3, k, 0.05, t), Status::NonFiniteInput);
  EXPECT_EQ(t.value, 0.0);
  EXPECT_EQ(t.gradient, 0.0);
}

// ---------------------------------------------------------------------------------------------
// L_an (eq. 17): exact for all 6 DOF on a fronto-parallel plane with Z* = Z / a_n; its rotation
// terms exact for any 3D point set.
TEST(AreaObjective, InteractionMatrixFrontoParallelFD) {
  test::Rng rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const double Z0 = rng.uniform(0.8, 3.0);
    std::vector<Vec3> X;
    const Vec2 off = rng.uniform_vec2(-0.3, 0.3, -0.3, 0.3);
    for (int i = 0; i < 12; ++i)
      [&] { const auto r1 = Z0 * (off.y() + rng.uniform(-0.1, 0.15)); const auto r0 = Z0 * (off.x() + rng.uniform(-0.15, 0.2)); return X.emplace_back(r0, r1, Z0); }();
    Cam c;  // identity pose: the plane Z = Z0 is fronto-parallel
    const double a_star = rng.uniform(0.05, 0.3);
    auto p = test::ctl::project_all(c, X);
    Moments m;
    ASSERT_EQ(compute_moments(p.data(), 12, m), Status::Ok);
    Real an = 0;
    ASSERT_EQ(normalized_area(m.a, a_star, an), Status::Ok);
    RowVec6 L;
    ASSERT_EQ(area_interaction_matrix(m, an, true, Z0 / an, L), Status::Ok);
    Real e1, e2;
    ASSERT_EQ(area_eps(m, e1, e2), Status::Ok);
    EXPECT_GT(std::abs(e1) + std::abs(e2), 0.01);  // the eps terms matter in this test
    for (int j = 0; j < 6; ++j) {
      Vec6 v = Vec6::Zero();
      v(j) = 1;
      const double fd = (an_of(c.moved(v, kDt), X, a_star) - an_of(c.moved(v, -kDt), X, a_star)) /
                        (2 * kDt);
      EXPECT_NEAR(L(j), fd, 1e-6 * (1 + std::abs(fd))) << "trial " << trial << " dof " << j;
    }
    const Vec6 v = random_twist(rng);
    const double fd =
        (an_of(c.moved(v, kDt), X, a_star) - an_of(c.moved(v, -kDt), X, a_star)) / (2 * kDt);
    EXPECT_NEAR(L.dot(v), fd, 1e-6 * (1 + std::abs(fd)));
    // use_eps = false: the paper's simplification
    RowVec6 L0;
    ASSERT_EQ(area_interaction_matrix(m, an, false, 1.0, L0), Status::Ok);
    EXPECT_EQ(L0(3), 0.0);
    EXPECT_EQ(L0(4), 0.0);
    EXPECT_DOUBLE_EQ(L0(2), -1.0);
  }
}

TEST(AreaObjective, RotationTermsExactFor3DPoints) {
  test::Rng rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    auto Xb = test::random_points_in_box(rng, 10, 0.3);
    std::vector<Vec3> X;
    const Vec3 shift = [&] { const auto r1 = rng.uniform(-0.4, 0.4); const auto r0 = rng.uniform(-0.4, 0.4); return Vec3(r0, r1, 2.0); }();
    for (auto& q : Xb) X.push_back(q + shift);
    Cam c = test::ctl::look_at(Vec3(0.1, -0.2, 0), Vec3(0.2, 0.1, 2.0), 0.3);
    auto p = test::ctl::project_all(c, X);
    Moments m;
    ASSERT_EQ(compute_moments(p.data(), 10, m), Status::Ok);
    const double a_star = 0.1;
    Real an;
    ASSERT_EQ(normalized_area(m.a, a_star, an), Status::Ok);
    RowVec6 L;
    ASSERT_EQ(area_interaction_matrix(m, an, true, 1.0, L), Status::Ok);
    for (int j = 3; j < 6; ++j) {
      Vec6 v = Vec6::Zero();
      v(j) = 1;
      const double fd = (an_of(c.moved(v, kDt), X, a_star) - an_of(c.moved(v, -kDt), X, a_star)) /
                        (2 * kDt);
      EXPECT_NEAR(L(j), fd, 1e-6 * (1 + std::abs(fd))) << "dof " << j;
    }
  }
}

TEST(AreaObjective, GradientAndStatuses) {
  // a_n from points, e_an = dV_an/da_n against the FD of V_an along a_n (scale the points)
  const Vec2 base[5] = {Vec2(-0.1, -0.1), Vec2(0.12, -0.08), Vec2(0.1, 0.1), Vec2(-0.1, 0.13),
                        Vec2(0.01, 0.02)};
  Moments md;
  ASSERT_EQ(compute_moments(base, 5, md), Status::Ok);
  AreaParams ap;
  for (double scale = 0.5; scale < 1.6; scale += 0.05) {
    Vec2 cur[5];
    for (int i = 0; i < 5; ++i) cur[i] = scale * base[i];
    Moments mc;
    ASSERT_EQ(compute_moments(cur, 5, mc), Status::Ok);
    AreaObjective o;
    ASSERT_EQ(area_objective(mc, md, ap, o), Status::Ok);
    EXPECT_NEAR(o.a_n, 1 / scale, 1e-12);
    IntervalTerm tp, tm;
    ASSERT_EQ(interval_term(o.a_n + kDt, o.a_m, o.a_M, ap.k, ap.tolerance, tp), Status::Ok);
    ASSERT_EQ(interval_term(o.a_n - kDt, o.a_m, o.a_M, ap.k, ap.tolerance, tm), Status::Ok);
    EXPECT_NEAR(o.term.gradient, (tp.value - tm.value) / (2 * kDt), 1e-8);
    // too far (small image, a_n > 1 + p): e_an > 0 -> v = -lambda L^+ e has v_z > 0 (L_vz < 0)
    if (o.a_n > o.a_M) {
      EXPECT_GT(o.term.gradient, 0.0);
    }
    if (o.a_n < o.a_m) {
      EXPECT_LT(o.term.gradient, 0.0);
    }
    EXPECT_EQ(o.term.satisfied, o.a_n >= 0.8 - 0.02 && o.a_n <= 1.2 + 0.02);
  }
  AreaObjective o;
  AreaParams bad;
  bad.p = 1.5;
  EXPECT_EQ(area_objective(md, md, bad, o), Status::InvalidArgument);
  EXPECT_EQ(area_objective(Moments{}, md, ap, o), Status::Degenerate);
  EXPECT_TRUE(o.L.isZero(0));
  EXPECT_EQ(o.a_n, 0.0);
}

// ---------------------------------------------------------------------------------------------
TEST(PointObjective, InteractionMatrixFD) {
  test::Rng rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    // Draws in g++'s (right-to-left) order, on every compiler (see Rng::uniform_vec2).
    const Real roll = rng.uniform(-1, 1);
    const Vec2 target = rng.uniform_vec2(-0.2, 0.2, -0.2, 0.2);
    const Vec2 centre = rng.uniform_vec2(-1, 1, -1, 1);
    Cam c = test::ctl::look_at(Vec3(centre.x(), centre.y(), -2), Vec3(target.x(), target.y(), 0), roll);
    const Vec3 X = [&] { const auto r2 = rng.uniform(-0.5, 0.5); const auto r1 = rng.uniform(-0.5, 0.5); const auto r0 = rng.uniform(-0.5, 0.5); return Vec3(r0, r1, r2); }();
    const Vec3 Xc = c.to_cam(X);
    ASSERT_GT(Xc.z(), 0.5);
    const Vec2 x = c.project(X);
    // eq. (21)-(22) with 1/(d rho), rho = Z / d (eq. 6)
    const double d = rng.uniform(0.5, 3);
    const double rho = Xc.z() / d;
    PointVisibilityObjective pv;
    ASSERT_EQ(point_visibility_objective(x, rho, d, ImageBounds{}, VisibilityParams{}, pv),
              Status::Ok);
    Mat26 L;
    ASSERT_EQ(point_interaction_matrix(x, 1 / Xc.z(), L), Status::Ok);
    EXPECT_LT((L - pv.L).norm(), 1e-12);
    for (int j = 0; j < 7; ++j) {
      Vec6 v = Vec6::Zero();
      if (j < 6) v(j) = 1; else v = random_twist(rng);
      const Vec2 fd = (c.moved(v, kDt).project(X) - c.moved(v, -kDt).project(X)) / (2 * kDt);
      EXPECT_LT((L * v - fd).norm(), 1e-6 * (1 + fd.norm())) << "trial " << trial << " j " << j;
    }
  }
}

TEST(PointObjective, VisibilityGradientFD) {
  const ImageBounds b;
  VisibilityParams vp;
  for (double x = -0.6; x <= 0.6; x += 0.05)
    for (double y = -0.45; y <= 0.45; y += 0.09) {
      PointVisibilityObjective o, px, mx, py, my;
      ASSERT_EQ(point_visibility_objective(Vec2(x, y), 1, 1, b, vp, o), Status::Ok);
      ASSERT_EQ(point_visibility_objective(Vec2(x + kDt, y), 1, 1, b, vp, px), Status::Ok);
      ASSERT_EQ(point_visibility_objective(Vec2(x - kDt, y), 1, 1, b, vp, mx), Status::Ok);
      ASSERT_EQ(point_visibility_objective(Vec2(x, y + kDt), 1, 1, b, vp, py), Status::Ok);
      ASSERT_EQ(point_visibility_objective(Vec2(x, y - kDt), 1, 1, b, vp, my), Status::Ok);
      EXPECT_NEAR(o.term_x.gradient, (px.value - mx.value) / (2 * kDt), 1e-8);
      EXPECT_NEAR(o.term_y.gradient, (py.value - my.value) / (2 * kDt), 1e-8);
      EXPECT_NEAR(o.value, o.term_x.value + o.term_y.value, 1e-15);
      const bool in_x = x >= -0.35 - 0.035 && x <= 0.35 + 0.035;
      const bool in_y = y >= -0.25 - 0.025 && y <= 0.25 + 0.025;
      EXPECT_EQ(o.term_x.satisfied, in_x) << x;
      EXPECT_EQ(o.term_y.satisfied, in_y) << y;
      // e_x > 0 when x is past the right margin (METHOD.md 6.1)
      if (x > 0.35) {
      EXPECT_GT(o.term_x.gradient, 0.0);
    }
      if (x < -0.35) {
      EXPECT_LT(o.term_x.gradient, 0.0);
    }
    }
  PointVisibilityObjective o;
  EXPECT_EQ(point_visibility_objective(Vec2(0, 0), 0, 1, b, vp, o), Status::InvalidArgument);
  EXPECT_EQ(point_visibility_objective(Vec2(0, 0), 1, -1, b, vp, o), Status::InvalidArgument);
  vp.alpha = 0.35;  // empty interval in y
  EXPECT_EQ(point_visibility_objective(Vec2(0, 0), 1, 1, b, vp, o), Status::InvalidArgument);
  vp.alpha = 0.05;
  EXPECT_EQ(point_visibility_objective(Vec2(std::nan(""), 0), 1, 1, b, vp, o),
            Status::NonFiniteInput);
  EXPECT_TRUE(o.L.isZero(0));
  Mat26 L;
  EXPECT_EQ(point_interaction_matrix(Vec2(0, 0), -1, L), Status::InvalidArgument);
  EXPECT_TRUE(L.isZero(0));
}

// ---------------------------------------------------------------------------------------------
// theta-u of nRc = wRn^T wRc; d(theta u)/dt = L_w omega with the plus sign (METHOD.md 6.1).
TEST(OrientationObjective, InteractionMatrixFD) {
  test::Rng rng(31);
  const double angles[] = {0.0, 1e-7, 1e-4, 5e-3, 0.0099, 0.0101, 0.05, 0.3, 1.0, 2.0, 2.8};
  for (double ang : angles) {
    for (int trial = 0; trial < 4; ++trial) {
      Cam next = test::ctl::look_at(Vec3(0, 0, -2), Vec3(0, 0, 0), rng.uniform(-1, 1));
      Cam cur = next;
      cur.wRc = next.wRc * test::ctl::rot(ang * rng.unit_vector());
      cur.wtc = next.wtc + [&] { const auto r2 = rng.uniform(-1, 1); const auto r1 = rng.uniform(-1, 1); const auto r0 = rng.uniform(-1, 1); return Vec3(r0, r1, r2); }();
      const Vec3 tu = thetau_of(cur, next);
      EXPECT_NEAR(tu.norm(), ang, 1e-9);
      OrientationObjective o;
      ASSERT_EQ(orientation_objective(tu, OrientationParams{}, o), Status::Ok);
      EXPECT_TRUE(o.L.leftCols<3>().isZero(0));
      for (int j = 0; j < 7; ++j) {
        Vec6 v = Vec6::Zero();
        if (j < 6) v(j) = 1; else v = random_twist(rng);
        const Vec3 fd = (thetau_of(cur.moved(v, kDt), next) - thetau_of(cur.moved(v, -kDt), next)) /
                        (2 * kDt);
        EXPECT_LT((o.L * v - fd).norm(), 2e-6 * (1 + fd.norm()))
            << "angle " << ang << " j " << j << "\nL v = " << (o.L * v).transpose()
            << "\nfd  = " << fd.transpose();
      }
    }
  }
}

TEST(OrientationObjective, LwContinuityAndLimits) {
  Mat3 L;
  ASSERT_EQ(thetau_interaction_matrix(Vec3::Zero(), L), Status::Ok);
  EXPECT_TRUE(L.isApprox(Mat3::Identity(), 1e-15));
  const Vec3 u = Vec3(1, -2, 0.5).normalized();
  Mat3 La, Lb;
  ASSERT_EQ(thetau_interaction_matrix(u * (1e-2 - 1e-12), La), Status::Ok);
  ASSERT_EQ(thetau_interaction_matrix(u * (1e-2 + 1e-12), Lb), Status::Ok);
  EXPECT_LT((La - Lb).norm(), 1e-11);
  ASSERT_EQ(thetau_interaction_matrix(u * M_PI, L), Status::Ok);
  EXPECT_TRUE(all_finite(L));
  EXPECT_EQ(thetau_interaction_matrix(u * 3.2, L), Status::InvalidArgument);
  EXPECT_TRUE(L.isZero(0));
  EXPECT_EQ(thetau_interaction_matrix(Vec3(std::nan(""), 0, 0), L), Status::NonFiniteInput);
}

TEST(OrientationObjective, GradientFD) {
  OrientationParams op;
  for (double t = -0.4; t <= 0.4; t += 0.0237) {
    const Vec3 tu(t, -0.5 * t, 0.3 * t);
    OrientationObjective o;
    ASSERT_EQ(orientation_objective(tu, op, o), Status::Ok);
    double sumv = 0;
    for (int i = 0; i < 3; ++i) {
      Vec3 tp = tu, tm = tu;
      tp(i) += kDt;
      tm(i) -= kDt;
      OrientationObjective op_, om_;
      ASSERT_EQ(orientation_objective(tp, op, op_), Status::Ok);
      ASSERT_EQ(orientation_objective(tm, op, om_), Status::Ok);
      EXPECT_NEAR(o.term[i].gradient, (op_.value - om_.value) / (2 * kDt), 1e-8);
      EXPECT_EQ(o.term[i].satisfied, std::abs(tu(i)) <= 0.1 + 0.01 + 1e-15);
      sumv += o.term[i].value;
    }
    EXPECT_NEAR(o.value, sumv, 1e-15);
  }
  OrientationObjective o;
  op.p_theta = 0;
  EXPECT_EQ(orientation_objective(Vec3::Zero(), op, o), Status::InvalidArgument);
}
