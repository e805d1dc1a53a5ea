// The stacked qualitative law (eq. 27-28): equals the dense weighted pseudo-inverse, drives a
// simulated camera into the satisfied region, saturation, DOF selection, degenerate inputs.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <vector>

#include "control_sim.hpp"
#include "synthetic.hpp"
#include "vmnav/core/control/qualitative_law.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using namespace vmnav::control;
using vmnav::test::ctl::Cam;

namespace {

struct Scene {
  std::vector<Vec3> X;  // world points
  Cam next;             // psi_{i+1}
  double d_next = 1.0;  // distance of psi_{i+1} to the plane Z_w = 0
};

// 16 points on two planes (Z_w = 0 and a step at Z_w = 0.15), psi_{i+1} 1 m in front.
Scene make_scene(std::uint64_t seed = 1) {
  Scene s;
  test::Rng rng(seed);
  for (int i = 0; i < 16; ++i) {
    const double z = (i % 2 == 0) ? 0.0 : 0.15;
    [&] { const auto r1 = rng.uniform(-0.15, 0.15); const auto r0 = rng.uniform(-0.22, 0.22); return s.X.emplace_back(r0, r1, z); }();
  }
  s.next = test::ctl::look_at(Vec3(0, 0, -1.0), Vec3(0, 0, 0));
  s.d_next = 1.0;
  return s;
}

struct Frame {
  std::vector<Vec2> cur, nxt;
  std::vector<Real> rho;
  QualitativeLawInput in;
};

void make_frame(const Scene& s, const Cam& cam, Frame& f) {
  f.cur = test::ctl::project_all(cam, s.X);
  f.nxt = test::ctl::project_all(s.next, s.X);
  f.rho.clear();
  for (const Vec3& X : s.X) f.rho.push_back(cam.to_cam(X).z() / s.d_next);  // eq. (6)
  f.in.points = f.cur.data();
  f.in.points_next = f.nxt.data();
  f.in.rho = f.rho.data();
  f.in.n = static_cast<Count>(s.X.size());
  const Mat3 nRc = s.next.wRc.transpose() * cam.wRc;
  EXPECT_EQ(geometry::theta_u_from_rotation(nRc, f.in.thetau), Status::Ok);
  f.in.bounds = ImageBounds{};
}

bool inside_image(const std::vector<Vec2>& p, const ImageBounds& b) {
  for (const Vec2& q : p)
    if (q.x() < b.x_min || q.x() > b.x_max || q.y() < b.y_min || q.y() > b.y_max) return false;
  return true;
}

// Dense reference: -lambda pinv(W L_S) (W e), test side (heap allowed).
Vec6 dense_reference(const QualitativeLawInput& in, const QualitativeLawParams& q) {
  Count idx[6];
  const Count k = dof_indices(q.dof, idx);
  std::vector<RowVec6> rows;
  std::vector<double> es, ws;
  Moments mc, mn;
  EXPECT_EQ(compute_moments(in.points, in.n, mc), Status::Ok);
  EXPECT_EQ(compute_moments(in.points_next, in.n, mn), Status::Ok);
  AreaParams ap;
  ap.p = q.p;
  ap.k = q.k;
  ap.use_eps = q.use_eps;
  ap.Z_star = q.Z_star;
  AreaObjective ao;
  EXPECT_EQ(area_objective(mc, mn, ap, ao), Status::Ok);
  rows.push_back(ao.L);
  es.push_back(ao.term.gradient);
  ws.push_back(ao.term.weight);
  VisibilityParams vp;
  vp.alpha = q.alpha;
  vp.k = q.k;
  for (Count j = 0; j < in.n; ++j) {
    PointVisibilityObjective pv;
    EXPECT_EQ(point_visibility_objective(in.points[j], in.rho[j], q.d_next, in.bounds, vp, pv),
              Status::Ok);
    rows.push_back(pv.L.row(0));
    es.push_back(pv.term_x.gradient);
    ws.push_back(pv.term_x.weight);
    rows.push_back(pv.L.row(1));
    es.push_back(pv.term_y.gradient);
    ws.push_back(pv.term_y.weight);
  }
  OrientationParams op;
  op.p_theta = q.p_theta;
  op.k = q.k;
  OrientationObjective oo;
  EXPECT_EQ(orientation_objective(in.thetau, op, oo), Status::Ok);
  for (int i = 0; i < (q.use_thetau_z ? 3 : 2); ++i) {
    rows.push_back(oo.L.row(i));
    es.push_back(oo.term[i].gradient);
    ws.push_back(oo.term[i].weight);
  }
  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd A(m, k);
  Eigen::VectorXd y(m);
  for (int r = 0; r < m; ++r) {
    const double w = q.row_weighting ? ws[r] : 1.0;
    for (int c = 0; c < k; ++c) A(r, c) = w * rows[r](idx[c]);
    y(r) = w * es[r];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd xs = svd.solve(y);
  Vec6 v = Vec6::Zero();
  for (int c = 0; c < k; ++c) v(idx[c]) = -q.lambda * xs(c);
  return v;
}

void expect_zero_output(const QualitativeLawOutput& o) {
  EXPECT_TRUE(o.v.isZero(0));
  EXPECT_TRUE(all_finite(o.v));
  EXPECT_EQ(o.V_an, 0.0);
  EXPECT_EQ(o.V_s, 0.0);
  EXPECT_EQ(o.V_theta, 0.0);
  EXPECT_FALSE(o.all_satisfied);
}

}  // namespace

TEST(QualitativeLaw, MatchesDensePseudoInverse) {
  const Scene s = make_scene(3);
  Cam cam = test::ctl::look_at(Vec3(0.12, -0.1, -1.8), Vec3(0.05, 0.02, 0), 0.1);
  Frame f;
  make_frame(s, cam, f);
  for (DofSelection dof :
       {DofSelection::All6, DofSelection::NoOpticalAxisRotation, DofSelection::ZAndYaw}) {
    for (bool weighting : {true, false}) {
      QualitativeLawParams q;
      q.dof = dof;
      q.row_weighting = weighting;
      q.v_max = 1e9;
      q.w_max = 1e9;
      q.use_thetau_z = dof == DofSelection::All6;
      QualitativeLawOutput o;
      ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
      EXPECT_EQ(o.status, Status::Ok);
      const Vec6 ref = dense_reference(f.in, q);
      EXPECT_LT((o.v - ref).norm(), 1e-10 * (1 + ref.norm()))
          << "v   = " << o.v.transpose() << "\nref = " << ref.transpose();
      EXPECT_EQ(o.rows, 1 + 2 * 16 + (q.use_thetau_z ? 3 : 2));
      EXPECT_EQ(o.saturation_scale, 1.0);
    }
  }
}

TEST(QualitativeLaw, TooFarMovesForward) {
  const Scene s = make_scene(4);
  Cam cam = test::ctl::look_at(Vec3(0, 0, -2.5), Vec3(0, 0, 0));
  Frame f;
  make_frame(s, cam, f);
  QualitativeLawOutput o;
  ASSERT_EQ(compute_qualitative_law(f.in, QualitativeLawParams{}, o), Status::Ok);
  EXPECT_GT(o.a_n, 1.2);
  EXPECT_FALSE(o.area_satisfied);
  EXPECT_GT(o.v(2), 0.0);  // forward along the optical axis
}

TEST(QualitativeLaw, SatisfiedAtNextView) {
  const Scene s = make_scene(5);
  Frame f;
  make_frame(s, s.next, f);
  QualitativeLawOutput o;
  ASSERT_EQ(compute_qualitative_law(f.in, QualitativeLawParams{}, o), Status::Ok);
  EXPECT_NEAR(o.a_n, 1.0, 1e-12);
  EXPECT_TRUE(o.area_satisfied);
  EXPECT_TRUE(o.visibility_satisfied);
  EXPECT_TRUE(o.orientation_satisfied);
  EXPECT_TRUE(o.all_satisfied);
  EXPECT_EQ(o.points_unsatisfied, 0);
  EXPECT_LT(o.v.norm(), 0.05);  // only the leak of g' (METHOD.md 6.1)
}

// Closed loop, 5 DOF (the paper's camera): from 2.2 m with a tilt, the law brings the camera
// into the satisfied region of the interest set, keeping every point in the image.
TEST(QualitativeLaw, ClosedLoopReachesSatisfiedRegion) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Scene s = make_scene(seed);
    Cam cam = test::ctl::look_at(Vec3(0.25, -0.15, -2.2), Vec3(0.1, 0.05, 0), 0.0);
    cam.wRc = cam.wRc * test::ctl::rot(Vec3(0.1, -0.12, 0));
    QualitativeLawParams q;
    const double dt = 0.04;
    Frame f;
    make_frame(s, cam, f);
    QualitativeLawOutput o;
    ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
    const double V0 = o.V_an + o.V_s + o.V_theta;
    const double V_an0 = o.V_an;
    const double V_theta0 = o.V_theta;
    ASSERT_GT(V_an0, 0.1);
    EXPECT_FALSE(o.all_satisfied);
    int satisfied_at = -1;
    for (int it = 0; it < 3000; ++it) {
      make_frame(s, cam, f);
      ASSERT_TRUE(inside_image(f.cur, f.in.bounds)) << "seed " << seed << " it " << it;
      ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
      EXPECT_LE(o.v.head<3>().norm(), q.v_max * (1 + 1e-12));
      EXPECT_LE(o.v.tail<3>().norm(), q.w_max * (1 + 1e-12));
      EXPECT_EQ(o.v(5), 0.0);
      if (o.all_satisfied) {
        satisfied_at = it;
        break;
      }
      cam = cam.moved(o.v, dt);
    }
    EXPECT_GE(satisfied_at, 0) << "seed " << seed << " V_an " << o.V_an << " V_s " << o.V_s
                               << " V_theta " << o.V_theta << " a_n " << o.a_n;
    // V_s keeps a floor: g leaks inside the interval (METHOD.md 6.1), ~3e-3 per point here
    EXPECT_LT(o.V_an, 0.01 * V_an0);
    EXPECT_LT(o.V_theta, V_theta0);
    EXPECT_LT(o.V_an + o.V_s + o.V_theta, 0.2 * V0)
        << "it " << satisfied_at << " V_an " << o.V_an << " V_s " << o.V_s << " V_theta " << o.V_theta;
  }
}

// Visibility term: points near the right border are pulled back inside the margin.
TEST(QualitativeLaw, PointsNearBorderArePulledIn) {
  const Scene s = make_scene(6);
  // camera at the right distance but looking to the left of the target: image shifted right
  Cam cam = s.next;
  cam.wRc = cam.wRc * test::ctl::rot(Vec3(0, -0.2, 0));
  QualitativeLawParams q;
  Frame f;
  make_frame(s, cam, f);
  QualitativeLawOutput o;
  QualitativeLawParams strict = q;
  strict.tolerance = 0;
  ASSERT_EQ(compute_qualitative_law(f.in, strict, o), Status::Ok);
  ASSERT_FALSE(o.visibility_satisfied) << o.points_unsatisfied;  // some x > x_M - alpha
  bool ok_vis = false;
  for (int it = 0; it < 1000 && !ok_vis; ++it) {
    make_frame(s, cam, f);
    ASSERT_TRUE(inside_image(f.cur, f.in.bounds));
    ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
    QualitativeLawOutput os;
    ASSERT_EQ(compute_qualitative_law(f.in, strict, os), Status::Ok);
    ok_vis = os.visibility_satisfied;
    cam = cam.moved(o.v, 0.04);
  }
  EXPECT_TRUE(ok_vis);
}

// Mobile robot (2 DOF: v_z, omega_y): forward motion and yaw correction.
TEST(QualitativeLaw, ZAndYawClosedLoop) {
  Scene s;
  test::Rng rng(9);
  for (int i = 0; i < 12; ++i)
    [&] { const auto r2 = rng.uniform(0, 0.3); const auto r1 = rng.uniform(-0.12, 0.12); const auto r0 = rng.uniform(-0.25, 0.25); return s.X.emplace_back(r0, r1, r2); }();
  s.next = test::ctl::look_at(Vec3(0, 0, -1.2), Vec3(0, 0, 0));
  s.d_next = 1.2;
  Cam cam = s.next.moved((Vec6() << 0, 0, -1.3, 0, 0.15, 0).finished(), 1.0);
  QualitativeLawParams q;
  q.dof = DofSelection::ZAndYaw;
  q.d_next = s.d_next;
  Frame f;
  QualitativeLawOutput o;
  bool done = false;
  for (int it = 0; it < 3000 && !done; ++it) {
    make_frame(s, cam, f);
    ASSERT_TRUE(inside_image(f.cur, f.in.bounds));
    ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
    for (int i : {0, 1, 3, 5}) ASSERT_EQ(o.v(i), 0.0) << i;
    if (it == 0) {
      EXPECT_GT(o.v(2), 0.0);
    }
    done = o.all_satisfied;
    cam = cam.moved(o.v, 0.04);
  }
  EXPECT_TRUE(done) << "a_n " << o.a_n << " V_theta " << o.V_theta;
}

TEST(QualitativeLaw, SaturationKeepsDirection) {
  const Scene s = make_scene(7);
  Cam cam = test::ctl::look_at(Vec3(0.3, 0.2, -3.5), Vec3(0, 0, 0), 0.0);
  cam.wRc = cam.wRc * test::ctl::rot(Vec3(0.05, 0.06, 0));
  Frame f;
  make_frame(s, cam, f);
  QualitativeLawParams q;
  q.lambda = 20;
  q.dof = DofSelection::All6;
  QualitativeLawParams qfree = q;
  qfree.v_max = 1e9;
  qfree.w_max = 1e9;
  QualitativeLawOutput o, ofree;
  ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
  ASSERT_EQ(compute_qualitative_law(f.in, qfree, ofree), Status::Ok);
  ASSERT_GT(ofree.v.head<3>().norm(), q.v_max);
  EXPECT_LE(o.v.head<3>().norm(), q.v_max * (1 + 1e-12));
  EXPECT_LE(o.v.tail<3>().norm(), q.w_max * (1 + 1e-12));
  EXPECT_LT(o.saturation_scale, 1.0);
  EXPECT_LT((o.v - o.saturation_scale * ofree.v).norm(), 1e-12);
  const double cosang = o.v.dot(ofree.v) / (o.v.norm() * ofree.v.norm());
  EXPECT_NEAR(cosang, 1.0, 1e-12);
}

TEST(QualitativeLaw, DofSelectionLeavesOthersExactlyZero) {
  const Scene s = make_scene(8);
  Cam cam = test::ctl::look_at(Vec3(0.2, -0.1, -2.0), Vec3(0, 0, 0), 0.3);
  Frame f;
  make_frame(s, cam, f);
  struct Case { DofSelection dof; std::vector<int> off; };
  for (const Case& c : {Case{DofSelection::All6, {}}, Case{DofSelection::NoOpticalAxisRotation, {5}},
                        Case{DofSelection::ZAndYaw, {0, 1, 3, 5}}}) {
    QualitativeLawParams q;
    q.dof = c.dof;
    q.use_thetau_z = true;
    QualitativeLawOutput o;
    ASSERT_EQ(compute_qualitative_law(f.in, q, o), Status::Ok);
    for (int i : c.off) EXPECT_EQ(o.v(i), 0.0);
    EXPECT_GT(o.v.norm(), 0.0);
    EXPECT_EQ(o.rank, 6 - static_cast<Count>(c.off.size()));
  }
}

TEST(QualitativeLaw, DegenerateInputsGiveZeroVelocity) {
  const Scene s = make_scene(10);
  Cam cam = test::ctl::look_at(Vec3(0.1, 0, -2.0), Vec3(0, 0, 0));
  Frame f;
  make_frame(s, cam, f);
  QualitativeLawParams q;
  QualitativeLawOutput o;
  // 0..3 points
  for (Count n = 0; n < 4; ++n) {
    QualitativeLawInput in = f.in;
    in.n = n;
    EXPECT_EQ(compute_qualitative_law(in, q, o), Status::TooFewPoints);
    EXPECT_EQ(o.status, Status::TooFewPoints);
    expect_zero_output(o);
  }
  // capacity
  {
    QualitativeLawInput in = f.in;
    in.n = kMaxPointsPerSet + 1;
    EXPECT_EQ(compute_qualitative_law(in, q, o), Status::CapacityExceeded);
    expect_zero_output(o);
  }
  // null arrays
  {
    QualitativeLawInput in = f.in;
    in.points_next = nullptr;
    EXPECT_EQ(compute_qualitative_law(in, q, o), Status::InvalidArgument);
    expect_zero_output(o);
  }
  // NaN / Inf
  {
    Frame g = f;
    g.cur[3].x() = std::numeric_limits<double>::quiet_NaN();
    g.in.points = g.cur.data();
    g.in.points_next = g.nxt.data();
    g.in.rho = g.rho.data();
    EXPECT_EQ(compute_qualitative_law(g.in, q, o), Status::NonFiniteInput);
    expect_zero_output(o);
    g.cur[3].x() = 0.1;
    g.rho[2] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(compute_qualitative_law(g.in, q, o), Status::NonFiniteInput);
    expect_zero_output(o);
    g.rho[2] = -1;
    EXPECT_EQ(compute_qualitative_law(g.in, q, o), Status::InvalidArgument);
    expect_zero_output(o);
    g.rho[2] = 1;
    g.in.thetau(1) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(compute_qualitative_law(g.in, q, o), Status::NonFiniteInput);
    expect_zero_output(o);
    g.in.thetau = Vec3(4, 0, 0);  // |theta u| > pi
    EXPECT_EQ(compute_qualitative_law(g.in, q, o), Status::InvalidArgument);
    expect_zero_output(o);
  }
  // coincident points (current or next view)
  {
    std::vector<Vec2> same(8, Vec2(0.05, -0.02));
    std::vector<Vec2> good(f.nxt.begin(), f.nxt.begin() + 8);
    QualitativeLawInput in;
    in.points = same.data();
    in.points_next = good.data();
    in.n = 8;
    EXPECT_EQ(compute_qualitative_law(in, q, o), Status::Degenerate);
    expect_zero_output(o);
    in.points = good.data();
    in.points_next = same.data();
    EXPECT_EQ(compute_qualitative_law(in, q, o), Status::Degenerate);
    expect_zero_output(o);
  }
  // invalid parameters
  {
    QualitativeLawParams bad = q;
    bad.lambda = 0;
    EXPECT_EQ(compute_qualitative_law(f.in, bad, o), Status::InvalidArgument);
    expect_zero_output(o);
    bad = q;
    bad.k = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(compute_qualitative_law(f.in, bad, o), Status::InvalidArgument);
    bad = q;
    bad.use_area = bad.use_visibility = bad.use_orientation = false;
    EXPECT_EQ(compute_qualitative_law(f.in, bad, o), Status::InvalidArgument);
    bad = q;
    bad.alpha = 0.4;  // empty free area
    EXPECT_EQ(compute_qualitative_law(f.in, bad, o), Status::InvalidArgument);
    expect_zero_output(o);
  }
  // rank 0 of the solver (Degenerate) is tested in test_ibvs (TwistSolver.RankZeroAndDamping).
}
