// The simulation's hal/ implementations: the navigator behind the whole hardware path
// (hal::NavigationTask -> CAN wire format -> simulated bus -> reference receiver -> robot)
// reaches the same goal with the same bounds as when called directly; the lockstep clock,
// the camera and the bus behave as their interfaces say; a bus failure stops the robot
// through the receiver's deadman; the predictions go to the tracker through the sink.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "vmnav/sim/runner.hpp"
#include "vmnav/sim/sim_hal.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

Scenario load(const char* file) { return load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file); }

class ThroughHal : public ::testing::TestWithParam<const char*> {};

TEST_P(ThroughHal, ConvergesWithTheSameBoundsAsTheDirectCall) {
  const Scenario sc = load(GetParam());
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  const RunResult direct = run_scenario(sc, rp, o);
  o.through_hal = true;
  const RunResult hal = run_scenario(sc, rp, o);
  const RunSummary& S = hal.summary;
  std::printf("%s through the HAL: converged %d, %d iterations (direct %d), %.3g m, %.3g deg, "
              "margin %.1f px\n", GetParam(), S.converged, S.iterations, direct.summary.iterations,
              S.final_translation_error_m, S.final_rotation_error_deg, S.min_border_margin_px);
  EXPECT_TRUE(S.converged);
  EXPECT_LT(S.final_translation_error_m, 1e-3);
  EXPECT_LT(S.final_rotation_error_deg, 0.1);
  EXPECT_GT(S.min_border_margin_px, 0);
  EXPECT_EQ(S.interest_set_changes, direct.summary.interest_set_changes);
  // Quantization (1e-4 per LSB, with error feedback) changes the end by a few ticks only.
  EXPECT_NEAR(S.iterations, direct.summary.iterations, 0.05 * direct.summary.iterations);
}

INSTANTIATE_TEST_SUITE_P(Paper, ThroughHal,
                         ::testing::Values("exp1_object_5dof.json", "exp3_corridor_2dof.json"));

TEST(SimHal, ClockIsLockstepAndNeverGoesBack) {
  SimClock c;
  EXPECT_EQ(c.now(), 0);
  EXPECT_EQ(c.sleep_until(5000), hal::SleepResult::Ok);
  EXPECT_EQ(c.now(), 5000);
  c.set(100);
  EXPECT_EQ(c.now(), 5000);
}

TEST(SimHal, CameraDeliversEachFrameOnce) {
  SimCamera cam;
  TrackedFrame f;
  hal::Nanoseconds t = -1;
  EXPECT_EQ(cam.poll(f, t), hal::FeatureResult::NoNewFrame);
  TrackedFrame g;
  g.count = 1;
  g.points[0] = TrackedPoint{7, Vec2(1, 2)};
  cam.publish(g, 40);
  ASSERT_EQ(cam.poll(f, t), hal::FeatureResult::NewFrame);
  EXPECT_EQ(f.count, 1);
  EXPECT_EQ(f.points[0].id, 7);
  EXPECT_EQ(t, 40);
  EXPECT_EQ(cam.poll(f, t), hal::FeatureResult::NoNewFrame);
}

TEST(SimHal, BusReportsItsFaultsAndKeepsOrder) {
  SimClock c;
  SimCanBus bus(c, 2);
  hal::CanFrame a{}, b{}, r{};
  a.id = 1;
  b.id = 2;
  EXPECT_EQ(bus.send(a, 10), hal::CanSendResult::Ok);
  EXPECT_EQ(bus.send(b, 10), hal::CanSendResult::Ok);
  EXPECT_EQ(bus.send(a, 10), hal::CanSendResult::WouldBlock);
  hal::Nanoseconds rx = 0;
  ASSERT_EQ(bus.receive(r, rx), hal::CanReceiveResult::Ok);
  EXPECT_EQ(r.id, 1u);
  ASSERT_EQ(bus.receive(r, rx), hal::CanReceiveResult::Ok);
  EXPECT_EQ(r.id, 2u);
  EXPECT_EQ(bus.receive(r, rx), hal::CanReceiveResult::Empty);
  c.set(20);
  EXPECT_EQ(bus.send(a, 10), hal::CanSendResult::DeadlineMissed);
  bus.bus_off = true;
  EXPECT_EQ(bus.send(a, 100), hal::CanSendResult::BusOff);
  EXPECT_EQ(bus.bus_state(), hal::CanBusState::BusOff);
  bus.down = true;
  EXPECT_EQ(bus.send(a, 100), hal::CanSendResult::Down);
  EXPECT_EQ(bus.counters().would_block, 1u);
  EXPECT_EQ(bus.counters().deadline_missed, 1u);
}

// exp1 behind the HAL with a noise-free tracker and the robot at its start.
struct Exp1HalRig {
  const Scenario sc = load("exp1_object_5dof.json");
  const RenderedPath rp = render_path(sc);
  std::unique_ptr<HalController> ctrl = std::make_unique<HalController>(*rp.path, sc.nav, sc.sim.dt);
  Tracker tracker{sc.scene, sc.camera, 0, 0, 1};
  std::unique_ptr<RobotModel> robot = make_robot(sc);
};

// The bus goes down mid-run: the robot's receiver gets nothing and its deadman zeroes the
// twist within deadman + one tick; the navigator itself keeps running.
TEST(SimHal, BusDownStopsTheRobotThroughTheDeadman) {
  Exp1HalRig rig;
  const Scenario& sc = rig.sc;
  HalController& ctrl = *rig.ctrl;
  Tracker& tracker = rig.tracker;
  auto& robot = rig.robot;
  TrackedFrame frame;
  int zero_after = -1;
  const int down_at = 100;
  for (int k = 0; k < 200; ++k) {
    if (k == down_at) ctrl.bus().down = true;
    tracker.track(robot->camera_pose(), frame);
    const NavOutput out = ctrl.step(frame, k * sc.sim.dt);
    if (k == down_at - 1) {
      EXPECT_GT(out.v.norm(), 0);
    }
    if (k >= down_at && zero_after < 0 && out.v.isZero(0)) zero_after = k - down_at;
    robot->step(out.v, sc.sim.dt);
  }
  std::printf("bus down at tick %d: robot twist zero after %d ticks; deadman trips %u\n", down_at,
              zero_after, ctrl.receiver().counters().deadman_trips);
  ASSERT_GE(zero_after, 0);
  // deadman = max(100 ms, 3 ticks) = 0.12 s at dt = 0.04 s: 3 ticks, + one tick.
  EXPECT_LE(zero_after, 4);
  EXPECT_EQ(ctrl.receiver().state(), wire::ReceiverState::Latched);
  EXPECT_GE(ctrl.receiver().counters().deadman_trips, 1u);
}

// The HAL path hands the tracker the predictions through the task's PredictionSink, as
// vmnav-fw does (after the command, once a step): the untracked path points in view.
TEST(SimHal, ThePredictionsReachTheTrackerThroughTheSink) {
  Exp1HalRig rig;
  HalController& ctrl = *rig.ctrl;
  TrackedFrame frame;
  rig.tracker.track(rig.robot->camera_pose(), frame);
  // Every fourth point not tracked: they are among the predictions.
  TrackedFrame partial = frame;
  Count n = 0;
  for (Count i = 0; i < frame.count; ++i)
    if (i % 4 != 0) partial.points[n++] = frame.points[i];
  partial.count = n;
  EXPECT_EQ(ctrl.predictions().count, 0);  // nothing before the first step
  ASSERT_EQ(ctrl.step(partial, 0).status.state, NavState::Navigating);
  const Predictions p = ctrl.predictions();
  EXPECT_EQ(ctrl.prediction_sink().published(), 1u);
  EXPECT_EQ(ctrl.task().counters().predictions_published, 1u);
  ASSERT_GT(p.count, 0);
  int untracked = 0;
  for (Count q = 0; q < p.count; ++q) {
    for (Count i = 0; i < partial.count; ++i) EXPECT_NE(p.points[q].id, partial.points[i].id);
    for (Count i = 0; i < frame.count; i += 4) untracked += p.points[q].id == frame.points[i].id;
  }
  EXPECT_GT(untracked, 0);
  // A fault (no point tracked): an empty list goes out, and no view is asked for (the
  // simulation re-plans by itself).
  TrackedFrame empty = frame;
  empty.count = 0;
  EXPECT_EQ(ctrl.step(empty, rig.sc.sim.dt).status.state, NavState::Fault);
  EXPECT_EQ(ctrl.predictions().count, 0);
  EXPECT_EQ(ctrl.prediction_sink().published(), 2u);
  EXPECT_EQ(ctrl.prediction_sink().view_requests(), 0u);
}

}  // namespace
