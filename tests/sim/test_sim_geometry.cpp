// Simulation geometry: projection, visibility, seeded tracker, SE(3) integration, robot models.
#include <gtest/gtest.h>

#include <cmath>

#include "vmnav/sim/robot.hpp"
#include "vmnav/sim/scene.hpp"
#include "vmnav/sim/se3.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

Scene one_plane_scene(const Vec3& normal) {
  Scene s;
  Plane p;
  p.centre = Vec3(0, 0, 0);
  p.normal = normal;
  p.axis_u = Vec3(1, 0, 0);
  p.axis_v = normal.cross(p.axis_u);
  p.half_u = p.half_v = 1;
  s.planes.push_back(p);
  s.points.push_back(ScenePoint{7, Vec3(0.5, 0, 0.25), 0});
  return s;
}

// Camera at (0,-2,0) looking at the origin, world z up: camera x = world x, y = -world z.
Pose front_camera() { return look_at(Vec3(0, -2, 0), Vec3(0, 0, 0), Vec3(0, 0, 1)); }

}  // namespace

TEST(SimProjection, MatchesHandComputedPixels) {
  const Pose T = front_camera();
  EXPECT_NEAR((T.R.col(0) - Vec3(1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((T.R.col(1) - Vec3(0, 0, -1)).norm(), 0, 1e-15);
  EXPECT_NEAR((T.R.col(2) - Vec3(0, 1, 0)).norm(), 0, 1e-15);
  const Scene s = one_plane_scene(Vec3(0, -1, 0));
  Camera cam;
  const Projection pr = project_point(s, cam, T, 0, cam.max_incidence_deg);
  ASSERT_TRUE(pr.visible);
  // X_c = (0.5, -0.25, 2): u = 320 + 800 * 0.25 = 520, v = 240 + 800 * (-0.125) = 140.
  EXPECT_DOUBLE_EQ(pr.Z, 2.0);
  EXPECT_NEAR(pr.xp.x(), 520.0, 1e-12);
  EXPECT_NEAR(pr.xp.y(), 140.0, 1e-12);
  // Identity pose, non-square intrinsics.
  Camera c2;
  c2.K = Intrinsics{500, 400, 300, 200};
  Scene s2;
  s2.points.push_back(ScenePoint{1, Vec3(0.1, -0.2, 2), -1});
  const Projection p2 = project_point(s2, c2, Pose{}, 0, 80);
  ASSERT_TRUE(p2.visible);
  EXPECT_NEAR(p2.xp.x(), 300 + 500 * 0.05, 1e-12);
  EXPECT_NEAR(p2.xp.y(), 200 + 400 * (-0.1), 1e-12);
  // rpy: zero angles look along +X with +Z up.
  const Pose R0 = from_rpy(Vec3(1, 2, 3), 0, 0, 0);
  EXPECT_NEAR((R0.R.col(2) - Vec3(1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((R0.R.col(1) - Vec3(0, 0, -1)).norm(), 0, 1e-15);
  const Pose Rp = from_rpy(Vec3(0, 0, 0), 0, 0.3, 0);  // positive pitch looks down
  EXPECT_LT(Rp.R.col(2).z(), 0);
  const Pose Ry = from_rpy(Vec3(0, 0, 0), 0, 0, 0.3);  // positive yaw turns left (+Y)
  EXPECT_GT(Ry.R.col(2).y(), 0);
}

TEST(SimProjection, BackFacingBehindOutsideAndOccludedAreNotTracked) {
  Camera cam;
  const Pose T = front_camera();
  // Back face: the plane's normal points away from the camera.
  const Scene back = one_plane_scene(Vec3(0, 1, 0));
  EXPECT_FALSE(project_point(back, cam, T, 0, 80).visible);
  // Behind the camera.
  Scene s = one_plane_scene(Vec3(0, -1, 0));
  s.points.push_back(ScenePoint{8, Vec3(0, -3, 0), -1});
  // Outside the image (in front, far to the side).
  s.points.push_back(ScenePoint{9, Vec3(5, 0, 0), -1});
  // Too close (Z < z_min).
  s.points.push_back(ScenePoint{10, Vec3(0, -1.99, 0), -1});
  EXPECT_TRUE(project_point(s, cam, T, 0, 80).visible);
  const Projection behind = project_point(s, cam, T, 1, 80);
  EXPECT_FALSE(behind.in_front);
  EXPECT_FALSE(behind.visible);
  const Projection outside = project_point(s, cam, T, 2, 80);
  EXPECT_TRUE(outside.in_front);
  EXPECT_FALSE(outside.visible);
  EXPECT_FALSE(project_point(s, cam, T, 3, 80).visible);
  TrackedFrame f;
  Tracker tr(s, cam, 0, 0, 1);
  tr.track(T, f);
  ASSERT_EQ(f.count, 1);
  EXPECT_EQ(f.points[0].id, 7);
  // Occlusion: a plane between the camera and the point hides it.
  Plane wall;
  wall.centre = Vec3(0, -1, 0);
  wall.normal = Vec3(0, -1, 0);
  wall.axis_u = Vec3(1, 0, 0);
  wall.axis_v = Vec3(0, 0, 1);
  wall.half_u = wall.half_v = 2;
  s.planes.push_back(wall);
  EXPECT_FALSE(project_point(s, cam, T, 0, 80).visible);
  cam.occlusion = false;
  EXPECT_TRUE(project_point(s, cam, T, 0, 80).visible);
  // Grazing incidence: a plane almost edge-on is culled by max_incidence_deg.
  const Scene graze = one_plane_scene(Vec3(1, -0.3, 0).normalized());
  EXPECT_FALSE(project_point(graze, cam, T, 0, 80).visible);
  EXPECT_TRUE(project_point(graze, cam, T, 0, 89).visible);
}

TEST(SimProjection, FeatureScaleLimitsTheDetectionDistance) {
  Scene s;
  s.points.push_back(ScenePoint{1, Vec3(0, 0, 0), -1, 0.02});  // 2 cm feature
  s.points.push_back(ScenePoint{2, Vec3(0.01, 0, 0), -1, 0});  // unsized: always detectable
  Camera cam;
  cam.min_feature_px = 5;  // 800 * 0.02 / Z >= 5  <=>  Z <= 3.2 m
  cam.max_feature_px = 40; //                        <=>  Z >= 0.4 m
  auto at = [&](Real z, int k) {
    return project_point(s, cam, look_at(Vec3(0, -z, 0), Vec3(0, 0, 0), Vec3(0, 0, 1)), k, 80).visible;
  };
  EXPECT_TRUE(at(3.1, 0));
  EXPECT_FALSE(at(3.3, 0));
  EXPECT_TRUE(at(0.5, 0));
  EXPECT_FALSE(at(0.3, 0));
  EXPECT_TRUE(at(3.3, 1));
  EXPECT_TRUE(at(0.3, 1));
}

TEST(SimTracker, NoiseAndLossAreSeededAndDeterministic) {
  Scene s;
  Plane p;
  p.centre = Vec3(0, 0, 3);
  p.normal = Vec3(0, 0, -1);
  p.axis_u = Vec3(1, 0, 0);
  p.axis_v = Vec3(0, -1, 0);
  p.half_u = p.half_v = 0.5;  // all 100 points well inside the image from every pose below
  s.planes.push_back(p);
  PointId id = 0;
  add_grid_points(s, 0, 10, 10, 0.9, 0.1, 5, id);
  Camera cam;
  Scene exact = s;
  auto run = [&](std::uint64_t seed, Real noise, Real loss, std::vector<TrackedFrame>& out) {
    Tracker tr(s, cam, noise, loss, seed);
    out.assign(20, TrackedFrame{});
    for (int k = 0; k < 20; ++k) tr.track(Pose{Mat3::Identity(), Vec3(0.01 * k, 0, 0)}, out[k]);
  };
  std::vector<TrackedFrame> a, b, c;
  run(42, 0.5, 0.1, a);
  run(42, 0.5, 0.1, b);
  run(43, 0.5, 0.1, c);
  bool differ = false;
  double sum2 = 0;
  int n = 0, total_lost = 0;
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(a[k].count, b[k].count);
    for (Count m = 0; m < a[k].count; ++m) {
      EXPECT_EQ(a[k].points[m].id, b[k].points[m].id);
      EXPECT_EQ(a[k].points[m].xp.x(), b[k].points[m].xp.x());  // bit-identical
      EXPECT_EQ(a[k].points[m].xp.y(), b[k].points[m].xp.y());
      const Projection pr = project_point(s, cam, Pose{Mat3::Identity(), Vec3(0.01 * k, 0, 0)},
                                          s.find(a[k].points[m].id), cam.max_incidence_deg);
      sum2 += (a[k].points[m].xp - pr.xp).squaredNorm();
      n += 2;
    }
    total_lost += 100 - a[k].count;
    if (a[k].count != c[k].count || (a[k].count > 0 && a[k].points[0].xp != c[k].points[0].xp)) differ = true;
  }
  EXPECT_TRUE(differ) << "another seed must give another noise";
  const double sigma = std::sqrt(sum2 / n);
  EXPECT_NEAR(sigma, 0.5, 0.05);
  EXPECT_NEAR(total_lost / 2000.0, 0.1, 0.03);
  // No noise, no loss: exact projections.
  std::vector<TrackedFrame> d;
  run(1, 0, 0, d);
  EXPECT_EQ(d[0].count, 100);
}

TEST(SimSe3, ExpOfConstantTwistMatchesClosedForm) {
  // v = (1, 0, 0), omega = (0, 0, w): the centre moves on a circle: (sin wt / w, (1 - cos wt)/w, 0).
  const Real w = 0.7, dt = 0.04;
  Vec6 xi;
  xi << 1, 0, 0, 0, 0, w;
  Pose T;
  for (int k = 0; k < 250; ++k) T = integrate(T, xi, dt);
  const Real t = 250 * dt;
  EXPECT_NEAR(T.t.x(), std::sin(w * t) / w, 1e-12);
  EXPECT_NEAR(T.t.y(), (1 - std::cos(w * t)) / w, 1e-12);
  EXPECT_NEAR(T.t.z(), 0, 1e-12);
  const Mat3 Rz = Eigen::AngleAxis<Real>(w * t, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_NEAR((T.R - Rz).norm(), 0, 1e-12);
  // General screw: N small steps == one exp of the whole twist (one-parameter subgroup).
  Vec6 g;
  g << 0.3, -0.2, 0.5, 0.4, -0.3, 0.2;
  Pose A;
  for (int k = 0; k < 100; ++k) A = integrate(A, g, 0.01);
  const Pose B = exp_se3(g);
  EXPECT_NEAR((A.R - B.R).norm(), 0, 1e-12);
  EXPECT_NEAR((A.t - B.t).norm(), 0, 1e-12);
  // Closed form of a screw along/about the same axis: rotation angle |w|, advance along the axis.
  Vec6 s;
  s << 0, 0, 0.5, 0, 0, 1.2;
  const Pose S = exp_se3(s);
  EXPECT_NEAR((S.t - Vec3(0, 0, 0.5)).norm(), 0, 1e-15);
  // exp/log round trip, small angles included.
  for (Real a : {1e-9, 1e-5, 0.3, 3.0}) {
    const Vec3 wv = a * Vec3(1, -2, 0.5).normalized();
    EXPECT_NEAR((log_so3(exp_so3(wv)) - wv).norm(), 0, 1e-12) << a;
  }
}

TEST(SimRobot, FreeFlyingIgnoresComponentsOutsideTheDofSelection) {
  FreeFlyingCamera r(Pose{}, DofSelection::ZAndYaw);
  Vec6 xi;
  xi << 0.1, 0.2, 0.3, 0.1, 0.2, 0.9;
  const Vec6 applied = r.step(xi, 0.04);
  Vec6 ex = Vec6::Zero();
  ex(2) = xi(2);
  ex(4) = xi(4);
  EXPECT_EQ(applied, ex);
  const Pose expect = exp_se3(0.04 * ex);
  EXPECT_NEAR((r.camera_pose().t - expect.t).norm(), 0, 1e-15);
}

TEST(SimRobot, FiveDofCameraPansAndTiltsButNeverRolls) {
  const Pose start = from_rpy(Vec3(0, -3, 0.5), 0, 0.2, 0.3);
  FreeFlyingCamera r(start, DofSelection::NoOpticalAxisRotation);
  std::mt19937_64 g(5);
  std::uniform_real_distribution<Real> u(-0.5, 0.5);
  for (int k = 0; k < 2000; ++k) {
    Vec6 xi;
    for (int c = 0; c < 6; ++c) xi(c) = u(g);
    const Vec6 applied = r.step(xi, 0.04);
    EXPECT_EQ(applied.head<3>(), xi.head<3>());  // translations as commanded
    EXPECT_NEAR(applied(3), xi(3), 1e-12);       // tilt as commanded
    EXPECT_NEAR(applied(4), xi(4), 1e-12);       // omega_y realised by the pan
    EXPECT_NEAR(r.camera_pose().R.col(0).z(), 0, 1e-12) << "camera x left the horizontal";
    const Mat3& R = r.camera_pose().R;
    EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-12);
  }
}

TEST(SimRobot, PlaneRobotStaysOnItsPlaneAndOnlyUsesVzWy) {
  const Pose start = from_rpy(Vec3(1, 2, 0.5), 0, 0, 0.4);
  PlaneCamera r(start, Vec3(0, 0, -1));
  // Only vz / wy act: other components do nothing.
  Vec6 other;
  other << 0.3, 0.3, 0, 0.3, 0, 0.3;
  const Vec6 a0 = r.step(other, 0.04);
  EXPECT_EQ(a0.norm(), 0);
  EXPECT_NEAR((r.camera_pose().t - start.t).norm(), 0, 0);
  EXPECT_NEAR((r.camera_pose().R - start.R).norm(), 0, 1e-15);
  // Random commands with every component: y axis and height are invariant.
  std::mt19937_64 g(3);
  std::uniform_real_distribution<Real> u(-0.5, 0.5);
  FreeFlyingCamera ref(start, DofSelection::ZAndYaw);
  for (int k = 0; k < 2000; ++k) {
    Vec6 xi;
    for (int c = 0; c < 6; ++c) xi(c) = u(g);
    const Vec6 a = r.step(xi, 0.04);
    ref.step(xi, 0.04);
    EXPECT_EQ(a(0), 0);
    EXPECT_EQ(a(1), 0);
    EXPECT_EQ(a(3), 0);
    EXPECT_EQ(a(5), 0);
  }
  EXPECT_NEAR(r.camera_pose().t.z(), 0.5, 1e-12);
  EXPECT_NEAR((r.camera_pose().R.col(1) - Vec3(0, 0, -1)).norm(), 0, 1e-12);
  // Same motion as the exp-map integration of the masked twist.
  EXPECT_NEAR((r.camera_pose().t - ref.camera_pose().t).norm(), 0, 1e-9);
  EXPECT_THROW(PlaneCamera(from_rpy(Vec3(0, 0, 1), 0, 0.2, 0), Vec3(0, 0, -1)), std::invalid_argument);
}

TEST(SimRobot, UnicycleCameraMovesConsistentlyWithItsOffset) {
  const Real d = 0.3;
  const Pose start = from_rpy(Vec3(2, 1, 0.5), 0, 0, 0.3);
  UnicycleRobot r(start, d, 1.0, DofSelection::ZAndYaw);
  EXPECT_NEAR((r.camera_pose().t - start.t).norm(), 0, 1e-12);
  EXPECT_NEAR((r.camera_pose().R - start.R).norm(), 0, 1e-12);
  const Vec3 wheel(r.x(), r.y(), 0.5);
  EXPECT_NEAR((start.t - wheel).norm(), d, 1e-12);
  // Pure rotation: the wheel axis stays, the camera swings on a circle of radius d around it.
  Vec6 turn;
  turn << 0, 0, 0, 0, 0.4, 0;
  for (int k = 0; k < 50; ++k) {
    const Vec6 a = r.step(turn, 0.04);
    EXPECT_NEAR(a(0), d * 0.4, 1e-15);  // side-slip vx = d * wy
    EXPECT_NEAR(a(4), 0.4, 1e-15);
  }
  EXPECT_NEAR(r.x(), wheel.x(), 1e-12);
  EXPECT_NEAR(r.y(), wheel.y(), 1e-12);
  EXPECT_NEAR((r.camera_pose().t - wheel).norm(), d, 1e-12);
  EXPECT_NEAR(r.heading(), 0.3 - 50 * 0.04 * 0.4, 1e-12);  // wy > 0 turns right (camera y down)
  // Arbitrary commands: the camera motion equals the exp-map integration of the applied
  // camera twist [d wy, 0, v, 0, wy, 0].
  UnicycleRobot u(start, d, 1.0, DofSelection::All6);
  Pose T = u.camera_pose();
  std::mt19937_64 g(9);
  std::uniform_real_distribution<Real> un(-0.5, 0.5);
  for (int k = 0; k < 500; ++k) {
    Vec6 xi;
    for (int c = 0; c < 6; ++c) xi(c) = un(g);
    const Vec6 a = u.step(xi, 0.04);
    // least squares: v = vz, wy = (d vx + rho^2 wy_c) / (d^2 + rho^2), rho = 1
    EXPECT_NEAR(a(2), xi(2), 1e-15);
    EXPECT_NEAR(a(4), (d * xi(0) + xi(4)) / (d * d + 1), 1e-15);
    EXPECT_NEAR(a(0), d * a(4), 1e-15);
    T = integrate(T, a, 0.04);
  }
  EXPECT_NEAR((u.camera_pose().t - T.t).norm(), 0, 1e-9);
  EXPECT_NEAR((u.camera_pose().R - T.R).norm(), 0, 1e-9);
  EXPECT_NEAR(u.camera_pose().t.z(), 0.5, 1e-12);
}
