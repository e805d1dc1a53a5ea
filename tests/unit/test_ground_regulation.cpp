// The ground robot's final servo (control/ground_regulation.hpp): pose extraction from the
// camera's relative pose, the polar law's convergence and Lyapunov decrease on the exact
// unicycle, the backward mode, saturation, bad input, and the camera twist of the base.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <algorithm>

#include "synthetic.hpp"
#include "vmnav/core/control/ground_regulation.hpp"

using namespace vmnav;
using namespace vmnav::control;

namespace {

struct Frame {
  Mat3 R;  // axes in G (columns)
  Vec3 p;  // origin in G
};

// The level camera of a base at (x, y, heading) in G: z_c forward, x_c right, y_c down.
Frame camera_of_base(Real x, Real y, Real heading, Real offset) {
  const Vec3 f(std::cos(heading), std::sin(heading), 0);
  const Vec3 l(-std::sin(heading), std::cos(heading), 0);
  Frame c;
  c.R.col(0) = -l;
  c.R.col(1) = Vec3(0, 0, -1);
  c.R.col(2) = f;
  c.p = Vec3(x, y, 0) + offset * f;
  return c;
}

// gRc, gtc: the current camera in the goal camera's frame.
void relative(const Frame& goal, const Frame& cur, Mat3& gRc, Vec3& gtc) {
  gRc = goal.R.transpose() * cur.R;
  gtc = goal.R.transpose() * (cur.p - goal.p);
}

Real wrap(Real a) { return std::atan2(std::sin(a), std::cos(a)); }

TEST(GroundRegulation, PlanarPoseRecoversTheBasePose) {
  test::Rng rng(7);
  for (int trial = 0; trial < 1000; ++trial) {
    const Real offset = rng.uniform(0, 0.5);
    const Real x = rng.uniform(-5, 5), y = rng.uniform(-5, 5), h = rng.uniform(-3.1, 3.1);
    Mat3 gRc;
    Vec3 gtc;
    relative(camera_of_base(0, 0, 0, offset), camera_of_base(x, y, h, offset), gRc, gtc);
    PlanarPose pose;
    ASSERT_EQ(planar_pose_from_camera(gRc, gtc, offset, pose), Status::Ok);
    EXPECT_NEAR(pose.x, x, 1e-12);
    EXPECT_NEAR(pose.y, y, 1e-12);
    EXPECT_NEAR(wrap(pose.heading - h), 0, 1e-12);
  }
}

TEST(GroundRegulation, PlanarPoseRejectsBadInput) {
  PlanarPose pose{1, 2, 3};
  Vec3 t(0, 0, NAN);
  EXPECT_EQ(planar_pose_from_camera(Mat3::Identity(), t, 0, pose), Status::NonFiniteInput);
  EXPECT_EQ(pose.x, 0);
  EXPECT_EQ(planar_pose_from_camera(Mat3::Identity(), Vec3::Zero(), -0.1, pose),
            Status::InvalidArgument);
}

// Exact unicycle integration over one step (arc of a circle).
void integrate(PlanarPose& p, Real v, Real w, Real dt) {
  const Real dth = w * dt;
  if (std::fabs(dth) < 1e-12) {
    p.x += v * dt * std::cos(p.heading);
    p.y += v * dt * std::sin(p.heading);
  } else {
    const Real r = v / w;
    p.x += r * (std::sin(p.heading + dth) - std::sin(p.heading));
    p.y -= r * (std::cos(p.heading + dth) - std::cos(p.heading));
  }
  p.heading = wrap(p.heading + dth);
}

TEST(GroundRegulation, ConvergesFromAnyPoseOnTheExactUnicycle) {
  test::Rng rng(11);
  GroundRegulationParams params;
  params.k = 6;
  params.h = 8;
  int converged = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const Real r = rng.uniform(0.1, 3), a = rng.uniform(-3.1, 3.1);
    PlanarPose p{r * std::cos(a), r * std::sin(a), rng.uniform(-3.1, 3.1)};
    bool backward = false;
    for (int k = 0; k < 6000; ++k) {  // 60 s at 100 Hz
      GroundRegulationOutput out;
      ASSERT_EQ(compute_ground_regulation(p, backward, params, out), Status::Ok);
      backward = out.backward;
      integrate(p, out.v, out.omega, 0.01);
    }
    const Real e = std::hypot(p.x, p.y);
    if (e < 1e-4 && std::fabs(p.heading) < 1e-3) {
      ++converged;
    } else {
      std::printf("trial %d: e %.3g heading %.3g\n", trial, e, p.heading);
    }
  }
  EXPECT_EQ(converged, trials);
}

// V = (e^2 + alpha^2 + h theta^2) / 2 (unsaturated law, forward mode, small steps).
TEST(GroundRegulation, LyapunovFunctionDecreases) {
  test::Rng rng(3);
  GroundRegulationParams params;
  params.v_max = params.w_max = 1e9;
  for (int trial = 0; trial < 100; ++trial) {
    const Real r = rng.uniform(0.2, 2), a = rng.uniform(-0.5, 0.5);
    PlanarPose p{-r * std::cos(a), -r * std::sin(a), rng.uniform(-0.5, 0.5)};  // goal ahead
    Real V_prev = -1;
    for (int k = 0; k < 2000; ++k) {
      GroundRegulationOutput out;
      ASSERT_EQ(compute_ground_regulation(p, false, params, out), Status::Ok);
      ASSERT_FALSE(out.backward);
      const Real V = (out.e * out.e + out.alpha * out.alpha + params.h * out.theta * out.theta) / 2;
      if (V_prev >= 0) {
        ASSERT_LE(V, V_prev + 1e-12) << "trial " << trial << " tick " << k;
      }
      V_prev = V;
      integrate(p, out.v, out.omega, 1e-3);
    }
  }
}

TEST(GroundRegulation, BacksUpToAGoalBehind) {
  GroundRegulationParams params;
  GroundRegulationOutput out;
  // The goal 1 m straight behind, same heading: reverse, no turn.
  ASSERT_EQ(compute_ground_regulation(PlanarPose{1, 0, 0}, false, params, out), Status::Ok);
  EXPECT_TRUE(out.backward);
  EXPECT_LT(out.v, 0);
  EXPECT_NEAR(out.omega, 0, 1e-15);
  // Goal ahead: forward; the hysteresis keeps the backward mode up to 3 pi / 4.
  ASSERT_EQ(compute_ground_regulation(PlanarPose{-1, 0, 0}, false, params, out), Status::Ok);
  EXPECT_FALSE(out.backward);
  EXPECT_GT(out.v, 0);
  const Real side = std::tan(0.6 * 3.14159265358979);  // bearing ~ 0.6 pi in forward mode
  ASSERT_EQ(compute_ground_regulation(PlanarPose{1, side, 0}, false, params, out), Status::Ok);
  EXPECT_FALSE(out.backward);
}

TEST(GroundRegulation, SaturationKeepsTheCurvature) {
  GroundRegulationParams params;
  params.v_max = 0.1;
  params.w_max = 0.05;
  GroundRegulationParams free = params;
  free.v_max = free.w_max = 1e9;
  const PlanarPose p{-3, 1, 0.4};
  GroundRegulationOutput sat, ref;
  ASSERT_EQ(compute_ground_regulation(p, false, params, sat), Status::Ok);
  ASSERT_EQ(compute_ground_regulation(p, false, free, ref), Status::Ok);
  EXPECT_LE(std::fabs(sat.v), params.v_max + 1e-15);
  EXPECT_LE(std::fabs(sat.omega), params.w_max + 1e-15);
  EXPECT_NEAR(sat.v * ref.omega - sat.omega * ref.v, 0, 1e-12);
  EXPECT_GT(sat.v * ref.v, 0);
}

TEST(GroundRegulation, BadInputGivesZeroAndAStatus) {
  GroundRegulationParams params;
  GroundRegulationOutput out;
  EXPECT_EQ(compute_ground_regulation(PlanarPose{NAN, 0, 0}, false, params, out),
            Status::NonFiniteInput);
  EXPECT_EQ(out.v, 0);
  EXPECT_EQ(out.omega, 0);
  params.k = 0;
  EXPECT_EQ(compute_ground_regulation(PlanarPose{-1, 0, 0}, false, params, out),
            Status::InvalidArgument);
  EXPECT_EQ(out.v, 0);
  params = GroundRegulationParams{};
  params.gamma = INFINITY;
  EXPECT_EQ(compute_ground_regulation(PlanarPose{-1, 0, 0}, false, params, out),
            Status::InvalidArgument);
}

TEST(GroundRegulation, AtTheGoalPositionOnlyTurns) {
  GroundRegulationParams params;
  GroundRegulationOutput out;
  ASSERT_EQ(compute_ground_regulation(PlanarPose{0, 0, 0.2}, false, params, out), Status::Ok);
  EXPECT_EQ(out.v, 0);
  EXPECT_LT(out.omega, 0);
}

// heading_max: no turn further out than the bound, any turn back; 0 turns it off. Close to the
// goal a lateral offset of 2 cm puts the goal abeam (alpha = pi / 2): the law alone turns the
// robot by more than a radian on its way (psi_N's points long out of view), the bounded law
// stays within the bound and gets no further from the goal.
TEST(GroundRegulation, TheHeadingBoundBlocksOnlyTurnsFurtherOut) {
  GroundRegulationParams params;
  params.heading_max = 0.2;
  GroundRegulationOutput out;
  const PlanarPose right_of_goal{0, -0.02, 0.25};  // goal to the left, heading beyond the bound
  ASSERT_EQ(compute_ground_regulation(right_of_goal, false, params, out), Status::Ok);
  EXPECT_EQ(out.omega, 0);
  EXPECT_TRUE(out.heading_bound);
  ASSERT_EQ(compute_ground_regulation(PlanarPose{0, -0.02, 0.1}, false, params, out), Status::Ok);
  EXPECT_GT(out.omega, 0);  // inside the bound: the law as is
  EXPECT_FALSE(out.heading_bound);
  ASSERT_EQ(compute_ground_regulation(PlanarPose{0, -0.02, -0.25}, false, params, out), Status::Ok);
  EXPECT_GT(out.omega, 0);  // beyond on the other side: turning back is allowed
  EXPECT_FALSE(out.heading_bound);
  GroundRegulationParams off = params;
  off.heading_max = 0;
  ASSERT_EQ(compute_ground_regulation(right_of_goal, false, off, out), Status::Ok);
  EXPECT_GT(out.omega, 0);
  for (const Real bad : {static_cast<Real>(-0.1), std::numeric_limits<Real>::quiet_NaN()}) {
    GroundRegulationParams b = params;
    b.heading_max = bad;
    EXPECT_EQ(compute_ground_regulation(right_of_goal, false, b, out), Status::InvalidArgument);
    EXPECT_EQ(out.omega, 0);
  }
  // Closed loop on the exact unicycle, 2 cm to either side of the goal.
  for (const Real side : {static_cast<Real>(-0.02), static_cast<Real>(0.02)}) {
    Real max_heading[2] = {0, 0};
    Real final_e[2] = {0, 0};
    for (int bounded = 0; bounded < 2; ++bounded) {
      PlanarPose p{0, side, 0};
      bool backward = false;
      for (int k = 0; k < 3000; ++k) {  // 30 s at 100 Hz
        ASSERT_EQ(compute_ground_regulation(p, backward, bounded ? params : off, out), Status::Ok);
        backward = out.backward;
        integrate(p, out.v, out.omega, 0.01);
        max_heading[bounded] = std::max(max_heading[bounded], std::fabs(p.heading));
      }
      final_e[bounded] = std::hypot(p.x, p.y);
    }
    EXPECT_GT(max_heading[0], 1.0) << side;
    EXPECT_LE(max_heading[1], params.heading_max + params.w_max * 0.01 + 1e-12) << side;
    EXPECT_LE(final_e[1], 0.02 + 1e-12) << side;
  }
}

// At the bound the heading is held, and the law's v = gamma cos(alpha) e alone stops the base
// where its line passes closest to the goal (alpha = pi/2, the turn still blocked): for good.
// The bounded law closes the lateral offset along the held heading instead. Closed loop on the
// exact unicycle from starts 0.5-2 m behind and 0.1-0.3 m beside the goal, every one inside
// the bound: each gets within 2 cm (where the navigator hands over to eq. 7) with the heading
// never beyond the bound, going past the goal along x by no more than |y0| / tan(bound).
TEST(GroundRegulation, AtTheHeadingBoundTheBaseClosesItsLateralOffsetInsteadOfStopping) {
  GroundRegulationParams params;
  params.heading_max = 0.2;
  GroundRegulationOutput out;
  // The stall pose of the law without the lateral term: heading at the bound, goal abeam.
  const PlanarPose abeam{0.02, -0.1, 0.2};
  ASSERT_EQ(compute_ground_regulation(abeam, false, params, out), Status::Ok);
  EXPECT_TRUE(out.heading_bound);
  EXPECT_EQ(out.omega, 0);
  EXPECT_NEAR(std::cos(std::atan2(-abeam.y, -abeam.x) - abeam.heading), 0, 0.25);  // ~abeam
  EXPECT_GT(out.v, 0.05);  // forward: sin(heading) > 0 brings y = -0.1 towards 0
  EXPECT_LE(std::fabs(out.v), params.gamma * std::hypot(abeam.x, abeam.y) + 1e-12);
  ASSERT_EQ(compute_ground_regulation(PlanarPose{0.02, 0.1, -0.2}, false, params, out), Status::Ok);
  EXPECT_TRUE(out.heading_bound);
  EXPECT_GT(out.v, 0.05);  // the mirror image
  int runs = 0;
  for (const Real x0 : {static_cast<Real>(-2), static_cast<Real>(-1), static_cast<Real>(-0.5)})
    for (const Real y0 : {static_cast<Real>(-0.3), static_cast<Real>(-0.1), static_cast<Real>(0.1),
                          static_cast<Real>(0.3)})
      for (const Real h0 : {static_cast<Real>(-0.1), static_cast<Real>(0), static_cast<Real>(0.1)}) {
        PlanarPose p{x0, y0, h0};
        bool backward = false;
        Real max_heading = 0;
        Real max_x = x0;
        int bounded_ticks = 0;
        int k = 0;
        for (; k < 6000 && std::hypot(p.x, p.y) >= 0.02; ++k) {  // 60 s at 100 Hz
          ASSERT_EQ(compute_ground_regulation(p, backward, params, out), Status::Ok);
          backward = out.backward;
          bounded_ticks += out.heading_bound ? 1 : 0;
          integrate(p, out.v, out.omega, 0.01);
          max_heading = std::max(max_heading, std::fabs(p.heading));
          max_x = std::max(max_x, p.x);
        }
        const std::string where = std::to_string(x0) + ", " + std::to_string(y0) + ", " + std::to_string(h0);
        EXPECT_LT(std::hypot(p.x, p.y), 0.02) << where;
        EXPECT_LE(max_heading, params.heading_max + params.w_max * 0.01 + 1e-12) << where;
        EXPECT_LE(max_x, std::fabs(y0) / std::tan(params.heading_max)) << where;
        runs += bounded_ticks > 0 ? 1 : 0;
      }
  EXPECT_GE(runs, 18);  // the bound acted in most of the 36 runs: they test the bounded law
}

// camera_twist_from_base against finite differences of the camera's motion.
TEST(GroundRegulation, CameraTwistMatchesTheBaseMotion) {
  test::Rng rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const Real offset = rng.uniform(0, 0.5), v = rng.uniform(-1, 1), w = rng.uniform(-1, 1);
    PlanarPose b{rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3)};
    const Frame c0 = camera_of_base(b.x, b.y, b.heading, offset);
    const Real dt = 1e-6;
    integrate(b, v, w, dt);
    const Frame c1 = camera_of_base(b.x, b.y, b.heading, offset);
    const Vec3 v_fd = c0.R.transpose() * (c1.p - c0.p) / dt;
    const Mat3 dR = c0.R.transpose() * c1.R;  // ~ I + [w]x dt
    const Vec3 w_fd(dR(2, 1) / dt, dR(0, 2) / dt, dR(1, 0) / dt);
    const Vec6 xi = camera_twist_from_base(v, w, offset);
    EXPECT_NEAR((xi.head<3>() - v_fd).norm(), 0, 1e-5);
    EXPECT_NEAR((xi.tail<3>() - w_fd).norm(), 0, 1e-5);
  }
}

}  // namespace
