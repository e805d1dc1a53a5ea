// The ground servo's pose filter (control/ground_pose_filter.hpp): the first measurement taken
// as is, prediction by the command, the gated correction, the restart of a wrong estimate, and
// bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "vmnav/core/control/ground_pose_filter.hpp"

using namespace vmnav;
using namespace vmnav::control;

namespace {

TEST(GroundPoseFilter, TakesTheFirstMeasurementThenPredictsAndCorrects) {
  GroundPoseFilterParams params;
  GroundPoseFilter f;
  PlanarPose out;
  EXPECT_FALSE(f.has_estimate());
  ASSERT_EQ(f.update(PlanarPose{-1, 0.1, 0.05}, 0, 0, 0.04, params, out), Status::Ok);
  EXPECT_TRUE(f.has_estimate());
  EXPECT_EQ(out.x, -1);
  EXPECT_EQ(out.y, static_cast<Real>(0.1));
  EXPECT_EQ(out.heading, static_cast<Real>(0.05));
  // Driving at 0.5 m/s for 0.04 s along the heading, measured exactly there: no correction.
  const Real x1 = -1 + 0.5 * std::cos(static_cast<Real>(0.05)) * 0.04;
  const Real y1 = 0.1 + 0.5 * std::sin(static_cast<Real>(0.05)) * 0.04;
  ASSERT_EQ(f.update(PlanarPose{x1, y1, 0.05}, 0.5, 0, 0.04, params, out), Status::Ok);
  EXPECT_NEAR(out.x, x1, 1e-12);
  EXPECT_NEAR(out.y, y1, 1e-12);
  // A measurement 1 cm off in y: the estimate moves by gain * 1 cm.
  ASSERT_EQ(f.update(PlanarPose{x1, y1 + 0.01, 0.05}, 0, 0, 0.04, params, out), Status::Ok);
  EXPECT_NEAR(out.y, y1 + params.gain * 0.01, 1e-12);
  // A gross heading error moves the heading by at most gain * gate_rad.
  ASSERT_EQ(f.update(PlanarPose{x1, y1, 1.0}, 0, 0, 0.04, params, out), Status::Ok);
  EXPECT_NEAR(out.heading, 0.05 + params.gain * params.gate_rad, 1e-12);
  f.reset();
  EXPECT_FALSE(f.has_estimate());
  EXPECT_EQ(f.restarts(), 0u);
}

// The failure the restart fixes (exp3's Monte Carlo seed 7204): the first measurement 33 m off
// on the wrong side of the goal, every later one at x = -11 m. The gate follows the estimate,
// so without the restart the estimate first shrinks to the goal (down to the least gate) and
// only then grows out to the measurement: dozens of ticks, during which the law, told the
// robot is at the goal, turns it in place. With the restart the estimate is the measurement
// after reset_ticks ticks.
TEST(GroundPoseFilter, AnEstimateOutsideTheGateForResetTicksRestartsFromTheMeasurement) {
  const PlanarPose wild{32.1, -7.6, 2.8};
  const PlanarPose truth{-11.1, 0.02, -0.05};
  for (const Count reset_ticks : {0, 5}) {
    GroundPoseFilterParams params;
    params.reset_ticks = reset_ticks;
    GroundPoseFilter f;
    PlanarPose out;
    ASSERT_EQ(f.update(wild, 0, 0, 0.04, params, out), Status::Ok);
    Real closest_to_goal = std::hypot(out.x, out.y);
    int ticks_to_measurement = -1;  // first tick within 1 m of the measurement
    for (int k = 1; k <= 200; ++k) {
      ASSERT_EQ(f.update(truth, 0, 0, 0.04, params, out), Status::Ok);
      closest_to_goal = std::min(closest_to_goal, std::hypot(out.x, out.y));
      if (ticks_to_measurement < 0 && std::hypot(out.x - truth.x, out.y - truth.y) < 1) ticks_to_measurement = k;
      if (reset_ticks > 0 && k == reset_ticks) {
        EXPECT_EQ(out.x, truth.x);  // restarted: the measurement as is
        EXPECT_EQ(out.heading, truth.heading);
      }
    }
    EXPECT_LT(std::hypot(out.x - truth.x, out.y - truth.y), 1e-6) << reset_ticks;  // in the end
    if (reset_ticks == 0) {
      EXPECT_LT(closest_to_goal, 0.1) << "the estimate passed through the goal";
      EXPECT_GT(ticks_to_measurement, 30);
      EXPECT_EQ(f.restarts(), 0u);
    } else {
      EXPECT_GT(closest_to_goal, 5);  // never near the goal
      EXPECT_EQ(ticks_to_measurement, reset_ticks);
      EXPECT_EQ(f.restarts(), 1u);
    }
    std::printf("reset_ticks %d: within 1 m of the measurement after %d ticks, closest to the goal %.3g m\n",
                static_cast<int>(reset_ticks), ticks_to_measurement, closest_to_goal);
  }
  // Gross measurements every other tick near the goal never restart it (not reset_ticks in a
  // row), and move it by at most gain * gate each.
  GroundPoseFilterParams params;
  GroundPoseFilter f;
  PlanarPose out;
  ASSERT_EQ(f.update(PlanarPose{-0.01, 0, 0}, 0, 0, 0.04, params, out), Status::Ok);
  for (int k = 0; k < 40; ++k) {
    const PlanarPose m = (k % 2 == 0) ? PlanarPose{3, 2, 1} : PlanarPose{-0.01, 0, 0};
    ASSERT_EQ(f.update(m, 0, 0, 0.04, params, out), Status::Ok);
    EXPECT_LT(std::hypot(out.x, out.y), 0.05) << k;
  }
  EXPECT_EQ(f.restarts(), 0u);
}

// forget_estimate() (the navigator's rearm: the base was pushed): the next measurement is
// taken as is, however far, while reset() would also zero the restart count.
TEST(GroundPoseFilter, ForgetEstimateStartsFromTheNextMeasurementAndKeepsTheCount) {
  GroundPoseFilterParams params;
  params.reset_ticks = 2;
  GroundPoseFilter f;
  PlanarPose out;
  ASSERT_EQ(f.update(PlanarPose{-2, 0, 0}, 0, 0, 0.04, params, out), Status::Ok);
  for (int k = 0; k < 2; ++k) ASSERT_EQ(f.update(PlanarPose{-2, 0, 1}, 0, 0, 0.04, params, out), Status::Ok);
  ASSERT_EQ(f.restarts(), 1u);
  // Without it a measurement 0.3 rad off moves the heading by gain * gate_rad only.
  ASSERT_EQ(f.update(PlanarPose{-2, 0, 1.3}, 0, 0, 0.04, params, out), Status::Ok);
  EXPECT_NEAR(out.heading, 1 + params.gain * params.gate_rad, 1e-12);
  f.forget_estimate();
  EXPECT_FALSE(f.has_estimate());
  EXPECT_EQ(f.restarts(), 1u);
  ASSERT_EQ(f.update(PlanarPose{-1.7, 0.2, 1.3}, 0.5, 0.1, 0.04, params, out), Status::Ok);
  EXPECT_EQ(out.x, static_cast<Real>(-1.7));
  EXPECT_EQ(out.y, static_cast<Real>(0.2));
  EXPECT_EQ(out.heading, static_cast<Real>(1.3));
  EXPECT_EQ(f.restarts(), 1u);
  f.reset();
  EXPECT_EQ(f.restarts(), 0u);
}

TEST(GroundPoseFilter, BadInputGivesAStatusAndKeepsTheEstimate) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  GroundPoseFilterParams params;
  GroundPoseFilter f;
  PlanarPose out;
  ASSERT_EQ(f.update(PlanarPose{-1, 0, 0}, 0, 0, 0.04, params, out), Status::Ok);
  EXPECT_EQ(f.update(PlanarPose{nan, 0, 0}, 0, 0, 0.04, params, out), Status::NonFiniteInput);
  EXPECT_EQ(f.update(PlanarPose{-1, 0, 0}, nan, 0, 0.04, params, out), Status::NonFiniteInput);
  EXPECT_EQ(f.update(PlanarPose{-1, 0, 0}, 0, 0, -0.04, params, out), Status::NonFiniteInput);
  EXPECT_EQ(out.x, 0);
  EXPECT_EQ(f.estimate().x, -1);
  GroundPoseFilterParams bad[5] = {params, params, params, params, params};
  bad[0].gain = 0;
  bad[1].gain = 1.5;
  bad[2].gate_m = 0;
  bad[3].gate_rad = nan;
  bad[4].reset_ticks = -1;
  for (const GroundPoseFilterParams& b : bad) {
    EXPECT_FALSE(valid(b));
    EXPECT_EQ(f.update(PlanarPose{-1, 0, 0}, 0, 0, 0.04, b, out), Status::InvalidArgument);
  }
  EXPECT_EQ(f.estimate().x, -1);
}

}  // namespace
