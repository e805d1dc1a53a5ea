// The navigation task and the CAN sink driving the real navigator (experiment 1 of the host
// simulation): hold / input timeout / end of stream, frames equal to the navigator's output
// quantized, send failures, the image-path file, and the closed loop through the wire format
// and the reference receiver.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <sstream>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "fakes.hpp"
#ifdef VMNAV_FW_BIN
#include "fw_command.hpp"
#endif
#include "sim_fixture.hpp"
#include "vmnav/hal/can_velocity_sink.hpp"
#include "vmnav/hal/linux/feature_datagram.hpp"
#include "vmnav/hal/linux/image_path_file.hpp"
#include "vmnav/hal/linux/unix_feature_source.hpp"
#include "vmnav/hal/navigation_task.hpp"
#include "vmnav/sim/memory_learning.hpp"
#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/robot.hpp"
#include "vmnav/sim/scene.hpp"
#include "vmnav/sim/se3.hpp"
#include "vmnav/wire/command_receiver.hpp"

using namespace vmnav;
using namespace vmnav::hal;
using vmnav::test::exp1;
using vmnav::test::FakeClock;
using vmnav::test::QueueFeatureSource;
using vmnav::test::RecordingCanPort;

namespace {

constexpr Nanoseconds kPeriod = 40000000;  // 40 ms, the scenario's dt

TickContext tick_at(std::uint64_t k) {
  TickContext t;
  t.tick = k;
  t.release = 1000 + static_cast<Nanoseconds>(k + 1) * kPeriod;
  t.wake = t.release;
  t.period = kPeriod;
  return t;
}

void run_tick(NavigationTask& task, FakeClock& clock, std::uint64_t k) {
  const TickContext t = tick_at(k);
  clock.t = t.release;
  task.read(t);
  task.update(t);
  task.write(t);
}

TrackedFrame initial_frame() {
  const auto& e = exp1();
  auto robot = sim::make_robot(e.scenario);
  sim::Tracker tracker(e.scenario.scene, e.scenario.camera, 0, 0, 1);
  TrackedFrame f;
  tracker.track(robot->camera_pose(), f);
  return f;
}

struct Decoded {
  wire::VectorFrame lin, ang;
  wire::StatusFrame st;
};

Decoded decode_tick(const std::vector<CanFrame>& sent, std::size_t tick) {
  Decoded d;
  EXPECT_GE(sent.size(), 3 * tick + 3);
  EXPECT_EQ(wire::decode_vector_frame(sent[3 * tick], wire::kDefaultLinearId, d.lin), wire::DecodeResult::Ok);
  EXPECT_EQ(wire::decode_vector_frame(sent[3 * tick + 1], wire::kDefaultAngularId, d.ang), wire::DecodeResult::Ok);
  EXPECT_EQ(wire::decode_status_frame(sent[3 * tick + 2], wire::kDefaultStatusId, d.st), wire::DecodeResult::Ok);
  return d;
}

// Experiment 1's navigator, loaded, behind a recording CAN sink and a queue of frames; f0 is
// the initial view.
struct Exp1TaskRig {
  std::unique_ptr<Navigator> nav = std::make_unique<Navigator>();
  bool loaded = nav->load(exp1().path.path.get(), exp1().scenario.nav) == Status::Ok;
  FakeClock clock;
  RecordingCanPort port{clock};
  CanVelocitySink sink{port, wire::WireConfig{}};
  QueueFeatureSource source;
  const TrackedFrame f0 = initial_frame();
};

}  // namespace

TEST(NavigationTask, SendsNavigatorOutputHoldsThenTimesOut) {
  const auto& e = exp1();
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), e.scenario.nav), Status::Ok);
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  QueueFeatureSource source;
  source.items.push_back({FeatureResult::NewFrame, initial_frame(), 5 * kPeriod});
  NavigationTaskConfig cfg;
  cfg.input_timeout_ticks = 3;
  NavigationTask task(*nav, source, sink, cfg);

  run_tick(task, clock, 0);
  const NavOutput out = task.last_output();
  ASSERT_EQ(out.status.state, NavState::Navigating);
  ASSERT_GT(out.v.norm(), 0);
  const Decoded d0 = decode_tick(port.sent, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(d0.lin.value[k], out.v[k], 0.5e-4 + 1e-12);
    EXPECT_NEAR(d0.ang.value[k], out.v[3 + k], 0.5e-4 + 1e-12);
  }
  EXPECT_EQ(d0.st.flags & wire::kFlagStepped, wire::kFlagStepped);
  EXPECT_EQ(d0.st.state, static_cast<int>(NavState::Navigating));
  EXPECT_EQ(d0.st.interest_set, out.status.interest_set);
  EXPECT_EQ(d0.st.visible_count, out.status.visible_count);

  // Ticks 1..3: no new frame -> the same command held (same raw values), flag "stepped" clear.
  for (std::uint64_t k = 1; k <= 3; ++k) {
    run_tick(task, clock, k);
    const Decoded d = decode_tick(port.sent, k);
    EXPECT_EQ(d.lin.counter, static_cast<std::uint8_t>(k));
    EXPECT_EQ(d.st.flags & wire::kFlagStepped, 0);
    EXPECT_EQ(d.st.guard, 0);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(d.lin.raw[c], d0.lin.raw[c]);
      EXPECT_EQ(d.ang.raw[c], d0.ang.raw[c]);
    }
  }
  // Tick 4: a fourth tick without input exceeds the timeout -> zero, guard NoInput.
  run_tick(task, clock, 4);
  const Decoded d4 = decode_tick(port.sent, 4);
  EXPECT_EQ(d4.st.guard, static_cast<int>(wire::OutputGuard::NoInput));
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(d4.lin.raw[c], 0);
    EXPECT_EQ(d4.ang.raw[c], 0);
  }
  EXPECT_EQ(task.counters().frames, 1u);
  EXPECT_EQ(task.counters().input_timeouts, 1u);
  EXPECT_TRUE(task.keep_running());
}

// Issue 7: overruns in a row and the input timeout stop the navigator itself (state Fault,
// its fault code on the wire), so it moves again only by its resume rule, from zero.
TEST(NavigationTask, AnOverrunStreakAndTheInputWatchdogStopTheNavigatorItself) {
  const auto& e = exp1();
  Exp1TaskRig rig;
  ASSERT_TRUE(rig.loaded);
  auto frame_at = [&](int k) {  // a live camera: the image changes a little every frame
    TrackedFrame f = rig.f0;
    for (Count i = 0; i < f.count; ++i) f.points[i].xp.x() += 1e-3 * k;
    return f;
  };
  NavigationTaskConfig cfg;
  cfg.input_timeout_ticks = 2;
  cfg.overrun_streak_to_fault = 3;
  NavigationTask task(*rig.nav, rig.source, rig.sink, cfg);
  auto tick = [&](std::uint64_t k, std::uint64_t overruns, bool with_frame) {
    if (with_frame)
      rig.source.items.push_back({FeatureResult::NewFrame, frame_at(static_cast<int>(k)), tick_at(k).release});
    TickContext t = tick_at(k);
    t.overrun_ticks = overruns;
    rig.clock.t = t.release;
    task.read(t);
    task.update(t);
    task.write(t);
    return decode_tick(rig.port.sent, k);
  };
  // Two overruns in a row: still moving; the third: OverrunStreak, zero, on the wire.
  std::uint64_t k = 0;
  tick(k++, 0, true);
  tick(k++, 1, true);
  Decoded d = tick(k++, 2, true);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::None));
  EXPECT_NE(d.lin.raw[2], 0);
  d = tick(k++, 3, true);
  EXPECT_EQ(task.counters().overrun_faults, 1u);
  EXPECT_EQ(d.st.state, static_cast<int>(NavState::Fault));
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::OverrunStreak));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(d.lin.raw[c], 0);
  // No more overruns: the resume rule (Resuming on the wire), then motion again.
  int resuming = 0;
  for (int n = 0; n < 6; ++n) {
    d = tick(k++, 3, true);
    resuming += d.st.fault == static_cast<int>(FaultReason::Resuming);
  }
  EXPECT_EQ(resuming, static_cast<int>(e.scenario.nav.resume_good_ticks) - 1);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::None));
  EXPECT_NE(d.lin.raw[2], 0);
  // Frames stop: held for input_timeout_ticks, then NoInput and the Watchdog fault (once).
  tick(k++, 3, false);
  tick(k++, 3, false);
  d = tick(k++, 3, false);
  EXPECT_EQ(d.st.guard, static_cast<int>(wire::OutputGuard::NoInput));
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::Watchdog));
  for (int n = 0; n < 5; ++n) tick(k++, 3, false);
  EXPECT_EQ(task.counters().watchdog_faults, 1u);
  EXPECT_EQ(rig.nav->status().fault, FaultReason::Watchdog);
  // Frames back: Resuming first (never the stale command at once).
  d = tick(k++, 3, true);
  EXPECT_EQ(d.st.guard, 0);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::Resuming));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(d.lin.raw[c], 0);
}

// The operator's re-arm through the task: a latched SetLost stays on the wire until a Rearm
// command frame (on_can_frame, once however often it is repeated) or request_rearm(); the next
// tick then steps the re-armed navigator (Resuming, then motion).
TEST(NavigationTask, ARearmRequestLiftsALatchedSetLostBeforeTheNextStep) {
  const auto& e = exp1();
  Exp1TaskRig rig;
  ASSERT_TRUE(rig.loaded);
  NavigationTaskConfig cfg;
  cfg.command_input = true;
  NavigationTask task(*rig.nav, rig.source, rig.sink, cfg);
  ASSERT_TRUE(task.commands_on());
  NavigationTask no_commands(*rig.nav, rig.source, rig.sink, NavigationTaskConfig{});
  EXPECT_FALSE(no_commands.commands_on());
  CanFrame rearm;
  ASSERT_EQ(wire::encode_command_frame(wire::kDefaultCommandId, 9, wire::OperatorCommand::Rearm, rearm),
            wire::WireStatus::Ok);
  EXPECT_EQ(no_commands.on_can_frame(rearm, 0), wire::CommandVerdict::Ignored);
  std::uint64_t k = 0;
  auto tick = [&](bool empty) {
    TrackedFrame f = rig.f0;
    for (Count i = 0; i < f.count; ++i) f.points[i].xp.x() += 1e-3 * static_cast<double>(k);  // a live camera
    if (empty) f.count = 0;
    rig.source.items.push_back({FeatureResult::NewFrame, f, tick_at(k).release});
    run_tick(task, rig.clock, k);
    return decode_tick(rig.port.sent, k++);
  };
  task.request_rearm();  // nothing held yet: refused, nothing changes
  Decoded d = tick(false);
  EXPECT_EQ(task.counters().rearms_refused, 1u);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::None));
  for (Count n = 0; n < e.scenario.nav.lost_ticks_to_fault; ++n) d = tick(true);
  ASSERT_EQ(d.st.fault, static_cast<int>(FaultReason::SetLost));
  for (int n = 0; n < 5; ++n) EXPECT_EQ(tick(false).st.fault, static_cast<int>(FaultReason::SetLost));
  wire::CommandFrame c;
  EXPECT_EQ(task.on_can_frame(rearm, tick_at(k).release, &c), wire::CommandVerdict::New);
  EXPECT_EQ(c.counter, 9);
  EXPECT_EQ(task.on_can_frame(rearm, tick_at(k).release + 1000, &c), wire::CommandVerdict::Repeat);
  task.request_rearm();  // one request until the next update
  d = tick(false);
  EXPECT_EQ(task.command_counters().accepted, 1u);
  EXPECT_EQ(task.command_counters().repeats, 1u);
  EXPECT_EQ(task.counters().rearms, 1u);
  EXPECT_EQ(task.counters().rearms_refused, 1u);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::Resuming));  // this tick's step, re-armed
  for (Count n = 1; n < e.scenario.nav.resume_good_ticks; ++n) d = tick(false);
  EXPECT_EQ(d.st.fault, static_cast<int>(FaultReason::None));
  EXPECT_NE(d.lin.raw[2], 0);
  // While stopping, a request is not applied (nor counted).
  task.begin_stop();
  task.request_rearm();
  tick(false);
  EXPECT_EQ(task.counters().rearms + task.counters().rearms_refused, 2u);
}

namespace {
/// Records each publish: when (CAN frames already sent), for which frame, what.
class RecordingPredictionSink final : public PredictionSink {
 public:
  explicit RecordingPredictionSink(const RecordingCanPort& port) : port_(port) {}
  struct Call {
    Nanoseconds capture_time;
    std::size_t frames_sent_before;
    std::vector<PredictedPoint> points;
  };
  std::vector<Call> calls;
  PredictionResult result{PredictionResult::Ok};
  PredictionResult publish(const Predictions& p, Nanoseconds capture_time) override {
    calls.push_back({capture_time, port_.sent.size(), std::vector<PredictedPoint>(p.points, p.points + p.count)});
    return result;
  }
  struct Request {
    ViewRequest request;
    std::size_t publishes_before;  ///< calls.size() when it came
  };
  std::vector<Request> requests;
  PredictionResult request_result{PredictionResult::Ok};
  PredictionResult request_view(const ViewRequest& r) override {
    requests.push_back({r, calls.size()});
    return request_result;
  }

 private:
  const RecordingCanPort& port_;
};
}  // namespace

TEST(NavigationTask, EachStepPublishesItsPredictionsAfterTheCommand) {
  Exp1TaskRig rig;
  ASSERT_TRUE(rig.loaded);
  RecordingPredictionSink predictions(rig.port);
  NavigationTask task(*rig.nav, rig.source, rig.sink, NavigationTaskConfig{}, &predictions);
  // Every fourth point of the initial view not tracked.
  TrackedFrame f = rig.f0;
  Count n = 0;
  std::vector<PointId> untracked;
  for (Count i = 0; i < f.count; ++i) {
    if (i % 4 == 0)
      untracked.push_back(f.points[i].id);
    else
      f.points[n++] = f.points[i];
  }
  f.count = n;
  rig.source.items.push_back({FeatureResult::NewFrame, f, 7 * kPeriod});
  run_tick(task, rig.clock, 0);
  ASSERT_EQ(task.last_output().status.state, NavState::Navigating);
  ASSERT_EQ(predictions.calls.size(), 1u);
  const auto& c = predictions.calls[0];
  EXPECT_EQ(c.capture_time, 7 * kPeriod);
  EXPECT_EQ(c.frames_sent_before, 3u);  // the tick's three CAN frames went first
  ASSERT_FALSE(c.points.empty());
  const Predictions direct = rig.nav->predictions();
  ASSERT_EQ(static_cast<std::size_t>(direct.count), c.points.size());
  int some_untracked = 0;
  for (std::size_t q = 0; q < c.points.size(); ++q) {
    EXPECT_EQ(c.points[q].id, direct.points[q].id);
    for (Count i = 0; i < f.count; ++i) EXPECT_NE(c.points[q].id, f.points[i].id);  // none tracked
    some_untracked += std::find(untracked.begin(), untracked.end(), c.points[q].id) != untracked.end();
  }
  EXPECT_GT(some_untracked, 0);  // among them the points taken out of the view
  EXPECT_EQ(task.counters().predictions_published, 1u);
  // No new frame: nothing new to say.
  run_tick(task, rig.clock, 1);
  EXPECT_EQ(predictions.calls.size(), 1u);
  // A refused publish is counted; an empty frame (a lost tick: a fault) publishes none.
  predictions.result = PredictionResult::NoListener;
  TrackedFrame empty = rig.f0;
  empty.count = 0;
  rig.source.items.push_back({FeatureResult::NewFrame, empty, 9 * kPeriod});
  run_tick(task, rig.clock, 2);
  ASSERT_EQ(predictions.calls.size(), 2u);
  EXPECT_TRUE(predictions.calls[1].points.empty());
  EXPECT_EQ(task.last_prediction_result(), PredictionResult::NoListener);
  EXPECT_EQ(task.counters().predictions_published, 1u);
  EXPECT_EQ(task.counters().prediction_failures, 1u);
}

// While the navigator cannot go on from tracking (the interest set lost: SetLost, latched; no
// path: Unloaded), the task asks the tracker for a view to plan from: with the first such step,
// before that step's predictions, then every view_request_every_steps steps; ticks without a
// frame do not count. Never while navigating, never with the option off.
TEST(NavigationTask, AsksForAViewWhileTheSetIsLostOrThereIsNoPath) {
  Exp1TaskRig rig;
  ASSERT_TRUE(rig.loaded);
  RecordingPredictionSink predictions(rig.port);
  NavigationTaskConfig cfg;
  cfg.view_request_every_steps = 3;
  cfg.input_timeout_ticks = 1000;
  NavigationTask task(*rig.nav, rig.source, rig.sink, cfg, &predictions);
  std::uint64_t k = 0;
  Nanoseconds t = kPeriod;
  const auto step = [&](const TrackedFrame& f) {
    rig.source.items.push_back({FeatureResult::NewFrame, f, t});
    t += kPeriod;
    run_tick(task, rig.clock, k++);
  };
  step(rig.f0);
  ASSERT_EQ(task.last_output().status.state, NavState::Navigating);
  TrackedFrame empty = rig.f0;
  empty.count = 0;
  // Lost ticks: TooFewPoints, no request, until the latch.
  int lost_steps = 0;
  while (task.last_output().status.fault != FaultReason::SetLost && lost_steps < 1000) {
    step(empty);
    ++lost_steps;
    if (task.last_output().status.fault != FaultReason::SetLost) {
      EXPECT_EQ(task.last_output().status.fault, FaultReason::TooFewPoints);
      EXPECT_TRUE(predictions.requests.empty()) << "at lost step " << lost_steps;
    }
  }
  ASSERT_EQ(lost_steps, exp1().scenario.nav.lost_ticks_to_fault);
  ASSERT_EQ(predictions.requests.size(), 1u);
  const auto& r0 = predictions.requests[0];
  EXPECT_EQ(r0.request.state, NavState::Fault);
  EXPECT_EQ(r0.request.fault, FaultReason::SetLost);
  EXPECT_EQ(r0.request.capture_time, t - kPeriod);  // the step that asked
  EXPECT_EQ(r0.publishes_before, predictions.calls.size() - 1);  // before that step's predictions
  EXPECT_TRUE(task.needs_view());
  // Ticks without a frame neither ask nor count; the latch holds with the points back: every
  // third step asks.
  for (int q = 0; q < 5; ++q) run_tick(task, rig.clock, k++);
  EXPECT_EQ(predictions.requests.size(), 1u);
  for (int q = 0; q < 6; ++q) step(rig.f0);
  ASSERT_EQ(task.last_output().status.fault, FaultReason::SetLost);
  EXPECT_EQ(predictions.requests.size(), 3u);  // steps 1, 4, 7 of the episode
  EXPECT_EQ(task.counters().view_requests, 3u);
  // Re-armed: the latch is lifted, the episode ends (resuming is not a lost set).
  task.request_rearm();
  step(rig.f0);
  EXPECT_NE(task.last_output().status.fault, FaultReason::SetLost);
  EXPECT_FALSE(task.needs_view());
  for (int q = 0; q < 5; ++q) step(rig.f0);
  EXPECT_EQ(predictions.requests.size(), 3u);
  // No path (a re-plan that failed): Unloaded asks at once, and a refusal is counted.
  ASSERT_EQ(rig.nav->load(nullptr, exp1().scenario.nav), Status::InvalidArgument);
  predictions.request_result = PredictionResult::NoListener;
  step(rig.f0);
  EXPECT_EQ(task.last_output().status.state, NavState::Unloaded);
  ASSERT_EQ(predictions.requests.size(), 4u);
  EXPECT_EQ(predictions.requests[3].request.state, NavState::Unloaded);
  EXPECT_EQ(predictions.requests[3].request.fault, FaultReason::PathNotLoaded);
  EXPECT_EQ(task.last_view_request_result(), PredictionResult::NoListener);
  EXPECT_EQ(task.counters().view_request_failures, 1u);
  step(rig.f0);
  EXPECT_EQ(predictions.requests.size(), 4u);
  // restart() (a new plan was loaded) ends the episode: the next step that needs a view asks.
  task.restart();
  step(rig.f0);
  EXPECT_EQ(predictions.requests.size(), 5u);
  EXPECT_EQ(task.counters().view_requests, 3u);
  EXPECT_EQ(task.counters().view_request_failures, 2u);

  // Off (the default): never.
  Exp1TaskRig rig_off;
  ASSERT_TRUE(rig_off.loaded);
  RecordingPredictionSink none(rig_off.port);
  NavigationTask off(*rig_off.nav, rig_off.source, rig_off.sink, NavigationTaskConfig{}, &none);
  ASSERT_EQ(rig_off.nav->load(nullptr, exp1().scenario.nav), Status::InvalidArgument);
  rig_off.source.items.push_back({FeatureResult::NewFrame, rig_off.f0, kPeriod});
  run_tick(off, rig_off.clock, 0);
  EXPECT_TRUE(off.needs_view());
  EXPECT_TRUE(none.requests.empty());
  EXPECT_EQ(none.calls.size(), 1u);
}

TEST(NavigationTask, NoInputBeforeTheFirstFrameAndStopAtEndOfStream) {
  Navigator nav;  // unloaded: steps report Unloaded, zero velocity
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  QueueFeatureSource source;
  source.items.push_back({FeatureResult::NoNewFrame, {}, 0});
  source.items.push_back({FeatureResult::Malformed, {}, 0});
  source.items.push_back({FeatureResult::NewFrame, TrackedFrame{}, 1});
  source.end_when_empty = true;
  NavigationTask task(nav, source, sink, NavigationTaskConfig{});
  run_tick(task, clock, 0);
  EXPECT_EQ(decode_tick(port.sent, 0).st.guard, static_cast<int>(wire::OutputGuard::NoInput));
  run_tick(task, clock, 1);
  EXPECT_EQ(task.counters().malformed_frames, 1u);
  run_tick(task, clock, 2);
  const Decoded d2 = decode_tick(port.sent, 2);
  EXPECT_EQ(d2.st.guard, 0);
  EXPECT_EQ(d2.st.state, static_cast<int>(NavState::Unloaded));
  EXPECT_EQ(d2.st.fault, static_cast<int>(FaultReason::PathNotLoaded));
  EXPECT_TRUE(task.keep_running());
  run_tick(task, clock, 3);  // end of stream: a last Stopped tick, then the run ends
  EXPECT_EQ(decode_tick(port.sent, 3).st.guard, static_cast<int>(wire::OutputGuard::Stopped));
  EXPECT_FALSE(task.keep_running());
}

TEST(CanVelocitySink, StopsATickAtTheFirstFailureAndKeepsCounting) {
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  wire::StatusReport r;
  port.script = {CanSendResult::Ok, CanSendResult::WouldBlock};
  EXPECT_EQ(sink.write(Vec6::Constant(0.1), r, wire::OutputGuard::None, clock.t + 10), SinkResult::WouldBlock);
  EXPECT_EQ(port.sent.size(), 1u);  // the angular and status frames were not attempted
  EXPECT_EQ(sink.write(Vec6::Constant(0.1), r, wire::OutputGuard::None, clock.t + 10), SinkResult::Ok);
  ASSERT_EQ(port.sent.size(), 4u);
  EXPECT_EQ(port.sent[1].data[1], 1);  // the counter advanced past the incomplete tick
  port.script = {CanSendResult::BusOff};
  EXPECT_EQ(sink.write(Vec6::Zero(), r, wire::OutputGuard::None, clock.t + 10), SinkResult::BusOff);
  port.script = {CanSendResult::Down};
  EXPECT_EQ(sink.write(Vec6::Zero(), r, wire::OutputGuard::None, clock.t + 10), SinkResult::Down);
  EXPECT_EQ(sink.write(Vec6::Zero(), r, wire::OutputGuard::None, clock.t - 1), SinkResult::DeadlineMissed);
  EXPECT_EQ(sink.counters().incomplete_ticks, 4u);
  EXPECT_EQ(sink.counters().complete_ticks, 1u);
  wire::WireConfig bad;
  bad.max_angular = -1;
  CanVelocitySink bad_sink(port, bad);
  EXPECT_EQ(bad_sink.write(Vec6::Zero(), r, wire::OutputGuard::None, clock.t + 10), SinkResult::InvalidConfig);
}

// A file in /tmp for one test, removed when the test ends (also on a failed ASSERT).
struct TempFile {
  std::string path;
  TempFile() {
    char name[] = "/tmp/vmnav-path-XXXXXX";
    const int fd = mkstemp(name);
    if (fd >= 0) {
      close(fd);
      path = name;
    }
  }
  ~TempFile() {
    if (!path.empty()) std::remove(path.c_str());
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  bool ok() const { return !path.empty(); }
};

TEST(ImagePathFile, RoundTripGivesTheSamePathAndParams) {
  const auto& e = exp1();
  const TempFile tmp;
  ASSERT_TRUE(tmp.ok());
  const char* name = tmp.path.c_str();
  std::string msg;
  NavigatorParams p = e.scenario.nav;
  p.lambda = 0.75;
  p.dof = DofSelection::ZAndYaw;
  ASSERT_TRUE(linux_impl::save_image_path_file(name, *e.path.path, e.scenario.nav.alpha_px, p, msg)) << msg;
  auto loaded = std::make_unique<ImagePath>();
  NavigatorParams q;
  ASSERT_TRUE(linux_impl::load_image_path_file(name, *loaded, q, msg)) << msg;
  const ImagePath& a = *e.path.path;
  const ImagePath& b = *loaded;
  ASSERT_EQ(a.image_count, b.image_count);
  EXPECT_EQ(a.K.fx, b.K.fx);
  EXPECT_EQ(a.width, b.width);
  for (Count i = 0; i < a.image_count; ++i) {
    ASSERT_EQ(a.images[i].count, b.images[i].count);
    for (Count k = 0; k < a.images[i].count; ++k) {
      EXPECT_EQ(a.images[i].points[k].id, b.images[i].points[k].id);
      EXPECT_EQ(a.images[i].points[k].xp(), b.images[i].points[k].xp());  // %.17g: exact
    }
  }
  for (Count s = 0; s < a.set_count(); ++s) {
    ASSERT_EQ(a.sets[s].count, b.sets[s].count);
    for (Count k = 0; k < a.sets[s].count; ++k) EXPECT_EQ(a.sets[s].ids[k], b.sets[s].ids[k]);
  }
  EXPECT_EQ(q.lambda, 0.75);
  EXPECT_EQ(q.dof, DofSelection::ZAndYaw);
  EXPECT_EQ(q.v_max, p.v_max);
}

// The bytes of NavigatorParams that are fields, told from padding by default-constructing it
// over two fill patterns (as Replay.EveryByteOfTheParametersIsRecorded does).
struct ParamBytes {
  static constexpr std::size_t n = sizeof(NavigatorParams);
  alignas(NavigatorParams) unsigned char fill_a[n];
  std::vector<std::size_t> fields;
  ParamBytes() {
    static_assert(std::is_trivially_copyable<NavigatorParams>::value, "compared byte by byte");
    alignas(NavigatorParams) unsigned char fill_b[n];
    std::memset(fill_a, 0xAA, n);
    std::memset(fill_b, 0x55, n);
    new (fill_a) NavigatorParams;
    new (fill_b) NavigatorParams;
    for (std::size_t i = 0; i < n; ++i)
      if (fill_a[i] == fill_b[i]) fields.push_back(i);
  }
  // The defaults with the lowest bit of byte i flipped.
  NavigatorParams flipped(std::size_t i) const {
    unsigned char bytes[n];
    std::memcpy(bytes, fill_a, n);
    bytes[i] ^= 1u;
    NavigatorParams q;
    std::memcpy(&q, bytes, n);
    return q;
  }
  // The first field byte where a and b differ, or n.
  std::size_t first_difference(const NavigatorParams& a, const NavigatorParams& b) const {
    unsigned char x[n], y[n];
    std::memcpy(x, &a, n);
    std::memcpy(y, &b, n);
    for (const std::size_t k : fields)
      if (x[k] != y[k]) return k;
    return n;
  }
};

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every byte of NavigatorParams travels through the image-path file (save -> load), without a
// list of fields to keep in step with the struct: each field byte in turn has its lowest bit
// flipped, is written and read back: it must come back flipped, or be refused by the writer
// (an enum outside its values) or the reader (a count above kMaxParamCount): then each looked
// at it. A field the file format forgets fails here (7 of them did: skip_needs_progress,
// skip_scale_margin, final_servo and the ground servo's 4 gains, so a ground robot's file
// loaded with the image-based final servo).
TEST(ImagePathFile, EveryByteOfTheParametersIsWritten) {
  const ParamBytes pb;
  ASSERT_GT(pb.fields.size(), pb.n / 2);
  const auto& e = exp1();
  const TempFile tmp;
  ASSERT_TRUE(tmp.ok());
  const char* name = tmp.path.c_str();
  auto loaded = std::make_unique<ImagePath>();
  int refused = 0;
  for (const std::size_t i : pb.fields) {
    const NavigatorParams flipped = pb.flipped(i);
    std::string msg;
    if (!linux_impl::save_image_path_file(name, *e.path.path, e.scenario.nav.alpha_px, flipped, msg)) {
      EXPECT_NE(msg.find("not written"), std::string::npos) << msg;
      ++refused;
      continue;
    }
    NavigatorParams q;  // the defaults: a field the file does not name stays unflipped
    if (!linux_impl::load_image_path_file(name, *loaded, q, msg)) {
      // Not a number of its kind, or out of the navigator's range (check_params, named).
      EXPECT_TRUE(msg.find("bad value") != std::string::npos || msg.find(": param ") != std::string::npos) << msg;
      ++refused;
      continue;
    }
    const std::size_t k = pb.first_difference(q, flipped);
    ASSERT_EQ(k, pb.n) << "byte " << k << " of NavigatorParams (flipped: byte " << i
                       << ") does not survive the image-path file: a field save or load misses";
  }
  std::printf("NavigatorParams: %zu field bytes through the image-path file (%d flips refused)\n", pb.fields.size(),
              refused);
  EXPECT_LT(refused, static_cast<int>(pb.fields.size()) / 2);
}

// The scenario's "controller" object names the same parameters as the image-path file (and
// so, by the test above, every field): each flipped parameter set is written as a path file,
// its param lines become the controller object of experiment 1's scenario, and the parsed
// scenario's parameters must be the flipped ones (or the parser refuses the value by name).
TEST(ImagePathFile, TheScenarioControllerReadsEveryParameter) {
  const ParamBytes pb;
  const auto& e = exp1();
  const nlohmann::json base =
      nlohmann::json::parse(read_text(std::string(VMNAV_SCENARIO_DIR) + "/exp1_object_5dof.json"));
  const TempFile tmp;
  ASSERT_TRUE(tmp.ok());
  const char* name = tmp.path.c_str();
  int refused = 0, checked = 0;
  for (const std::size_t i : pb.fields) {
    const NavigatorParams flipped = pb.flipped(i);
    std::string msg;
    if (!linux_impl::save_image_path_file(name, *e.path.path, e.scenario.nav.alpha_px, flipped, msg)) continue;
    nlohmann::json controller = nlohmann::json::object();
    std::istringstream lines(read_text(name));
    std::string line;
    while (std::getline(lines, line)) {
      std::istringstream w(line);
      std::string key, pname, value;
      if (!(w >> key >> pname >> value) || key != "param") continue;
      const linux_impl::ParamName* pn = nullptr;
      for (std::size_t k = 0; (pn = linux_impl::param_name(k)) != nullptr; ++k)
        if (pname == pn->name) break;
      ASSERT_NE(pn, nullptr) << pname;
      switch (pn->kind) {
        case linux_impl::ParamKind::Real: controller[pname] = std::strtod(value.c_str(), nullptr); break;
        case linux_impl::ParamKind::Count: controller[pname] = std::strtol(value.c_str(), nullptr, 10); break;
        case linux_impl::ParamKind::Bool: controller[pname] = value == "1"; break;
        case linux_impl::ParamKind::Dof:
        case linux_impl::ParamKind::FinalServo: controller[pname] = value; break;
      }
    }
    nlohmann::json j = base;
    j["controller"] = controller;
    sim::Scenario sc;
    try {
      sc = sim::parse_scenario(j.dump(), "flipped");
    } catch (const std::exception& ex) {  // a value out of the parser's range, named
      const std::string what = ex.what();
      ASSERT_EQ(what.find("unknown key"), std::string::npos) << "the scenario parser does not read a parameter: " << what;
      EXPECT_NE(what.find("controller"), std::string::npos) << what;
      ++refused;
      continue;
    }
    ++checked;
    const std::size_t k = pb.first_difference(sc.nav, flipped);
    ASSERT_EQ(k, pb.n) << "byte " << k << " of NavigatorParams (flipped: byte " << i
                       << ") does not survive the scenario's controller object";
  }
  std::printf("NavigatorParams: %d flipped sets through the scenario parser (%d refused)\n", checked, refused);
  EXPECT_GT(checked, static_cast<int>(pb.fields.size()) / 2);
}

// A file without the camera, the image size or the margin is refused (a default camera would
// skew every normalized coordinate silently), and so is a keyword or a param given twice (the
// last one winning silently is how a ground robot's final_servo got lost).
TEST(ImagePathFile, RequiredLinesAndNothingTwice) {
  const auto& e = exp1();
  const TempFile tmp;
  ASSERT_TRUE(tmp.ok());
  const char* name = tmp.path.c_str();
  std::string msg;
  ASSERT_TRUE(linux_impl::save_image_path_file(name, *e.path.path, e.scenario.nav.alpha_px, e.scenario.nav, msg));
  const std::string good = read_text(name);
  auto edited = [&](const std::string& drop_prefix, const std::string& add_after_header) {
    std::istringstream in(good);
    std::string line, out;
    bool first = true;
    while (std::getline(in, line)) {
      if (!drop_prefix.empty() && line.rfind(drop_prefix, 0) == 0) continue;
      out += line + "\n";
      if (first) out += add_after_header;
      first = false;
    }
    return out;
  };
  auto load_text = [&](const std::string& text, std::string& message) {
    std::ofstream(name) << text;
    auto path = std::make_unique<ImagePath>();
    NavigatorParams q;
    return linux_impl::load_image_path_file(name, *path, q, message);
  };
  ASSERT_TRUE(load_text(good, msg)) << msg;
  for (const char* required : {"intrinsics", "image_size", "set_margin_px"}) {
    EXPECT_FALSE(load_text(edited(std::string(required) + " ", ""), msg)) << required;
    EXPECT_NE(msg.find(std::string("missing '") + required + "'"), std::string::npos) << msg;
  }
  EXPECT_FALSE(load_text(edited("", "intrinsics 500 500 320 240\n"), msg));
  EXPECT_NE(msg.find("'intrinsics' given twice"), std::string::npos) << msg;
  EXPECT_FALSE(load_text(edited("", "image_size 640 480\n"), msg));
  EXPECT_NE(msg.find("'image_size' given twice"), std::string::npos) << msg;
  EXPECT_FALSE(load_text(good + "param final_servo ground_robot\n", msg));
  EXPECT_NE(msg.find("param final_servo given twice"), std::string::npos) << msg;
}

TEST(ImagePathFile, ErrorsNameTheLine) {
  char name[] = "/tmp/vmnav-path-XXXXXX";
  const int fd = mkstemp(name);
  ASSERT_GE(fd, 0);
  const char* text = "vmnav-image-path 1\nintrinsics 800 800 320 240\nparam lambdaa 1\n";
  ASSERT_EQ(write(fd, text, std::strlen(text)), static_cast<ssize_t>(std::strlen(text)));
  close(fd);
  auto path = std::make_unique<ImagePath>();
  NavigatorParams p;
  std::string msg;
  EXPECT_FALSE(linux_impl::load_image_path_file(name, *path, p, msg));
  EXPECT_NE(msg.find(":3: unknown param 'lambdaa'"), std::string::npos) << msg;
  std::remove(name);
  EXPECT_FALSE(linux_impl::load_image_path_file("/nonexistent/file", *path, p, msg));
}

// A value of the right kind outside the navigator's range (what Navigator::load refuses) is
// named with its rule at the line that gave it, instead of vmnav-fw's "the navigator refused
// the path: invalid argument".
TEST(ImagePathFile, AParameterOutOfTheNavigatorsRangeIsNamedAtItsLine) {
  const auto& e = exp1();
  const TempFile tmp;
  ASSERT_TRUE(tmp.ok());
  std::string msg;
  NavigatorParams p = e.scenario.nav;
  p.min_visible_points = 2;
  ASSERT_TRUE(linux_impl::save_image_path_file(tmp.path, *e.path.path, e.scenario.nav.alpha_px, p, msg)) << msg;
  auto loaded = std::make_unique<ImagePath>();
  NavigatorParams q;
  EXPECT_FALSE(linux_impl::load_image_path_file(tmp.path, *loaded, q, msg));
  EXPECT_NE(msg.find(": param min_visible_points must be in [4, kMaxPointsPerSet]"), std::string::npos) << msg;
  EXPECT_EQ(msg.find(":0:"), std::string::npos) << "the line of the param: " << msg;
}

// vmnav-fw --params: the image-path file's 'param' lines alone, with its checks; and its writer.
TEST(NavigatorParamsFile, ReadsEveryParamOfTheImagePathFileAndNamesErrorsAtTheirLine) {
  const auto& e = exp1();
  const TempFile path_file, tmp;
  ASSERT_TRUE(path_file.ok() && tmp.ok());
  std::string msg;
  NavigatorParams written = e.scenario.nav;
  written.lambda = 0.75;  // not a default: each field must come from the file
  ASSERT_TRUE(linux_impl::save_image_path_file(path_file.path, *e.path.path, written.alpha_px, written, msg)) << msg;
  std::string params_text = "vmnav-params 1\n# exp1\n\n";
  {
    std::istringstream in(read_text(path_file.path.c_str()));
    for (std::string line; std::getline(in, line);)
      if (line.rfind("param ", 0) == 0) params_text += line + "\n";
  }
  const auto load = [&](const std::string& text, NavigatorParams& p) {
    std::ofstream(tmp.path) << text;
    return linux_impl::load_navigator_params_file(tmp.path, p, msg);
  };
  // Two parameter sets compared as the image-path file writes them (every field, %.17g).
  const auto as_text = [&](const NavigatorParams& q) {
    const TempFile f;
    std::string m;
    EXPECT_TRUE(linux_impl::save_image_path_file(f.path, *e.path.path, written.alpha_px, q, m)) << m;
    return read_text(f.path);
  };
  NavigatorParams p;
  ASSERT_TRUE(load(params_text, p)) << msg;
  EXPECT_EQ(as_text(p), as_text(written)) << "a field not read back";
  EXPECT_EQ(p.lambda, 0.75);
  // Errors: the header, another keyword, an unknown or repeated param, a value out of range;
  // each leaves the output as it was.
  const std::string before = as_text(p);
  for (const auto& bad : std::vector<std::pair<std::string, std::string>>{
           {"param lambda 1\n", ":1: the first line must be 'vmnav-params 1'"},
           {"vmnav-params 2\n", ":1: the first line must be 'vmnav-params 1'"},
           {"vmnav-params 1\nimages 2\n", ":2: unknown keyword 'images'"},
           {"vmnav-params 1\nparam lambdaa 1\n", ":2: unknown param 'lambdaa'"},
           {"vmnav-params 1\nparam lambda\n", ":2: 'param NAME VALUE'"},
           {"vmnav-params 1\nparam lambda 1\nparam lambda 2\n", ":3: param lambda given twice"},
           {"vmnav-params 1\nparam lambda x\n", ":2: bad value 'x' for param lambda"},
           {"vmnav-params 1\nparam min_visible_points 2\n", ":2: param min_visible_points must be in"},
           {"", ":0: empty file"}}) {
    EXPECT_FALSE(load(bad.first, p)) << bad.first;
    EXPECT_NE(msg.find(bad.second), std::string::npos) << msg;
    EXPECT_EQ(as_text(p), before) << bad.first;
  }
  EXPECT_FALSE(linux_impl::load_navigator_params_file("/nonexistent/params", p, msg));
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
  // The writer: what it writes reads back to the same parameters; what the reader could not
  // read back is refused before the file is touched.
  ASSERT_TRUE(linux_impl::save_navigator_params_file(tmp.path, written, msg)) << msg;
  EXPECT_EQ(read_text(tmp.path).rfind("vmnav-params 1\n", 0), 0u);
  NavigatorParams q;
  ASSERT_TRUE(linux_impl::load_navigator_params_file(tmp.path, q, msg)) << msg;
  EXPECT_EQ(as_text(q), as_text(written));
  NavigatorParams nan_lambda = written;
  nan_lambda.lambda = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_FALSE(linux_impl::save_navigator_params_file(tmp.path, nan_lambda, msg));
  EXPECT_NE(msg.find("not written: param lambda"), std::string::npos) << msg;
  EXPECT_FALSE(linux_impl::save_navigator_params_file("/nonexistent/dir/params", written, msg));
  EXPECT_NE(msg.find("cannot write"), std::string::npos) << msg;
}

// Experiment 1 closed through the wire: navigator -> CanVelocitySink (quantized frames) ->
// CommandReceiver -> simulated robot. Converges with the in-process bounds (< 1 mm, < 0.1 deg).
TEST(WireClosedLoop, Exp1ConvergesThroughEncoderAndReceiver) {
  const auto& e = exp1();
  const sim::Scenario& sc = e.scenario;
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), sc.nav), Status::Ok);
  auto robot = sim::make_robot(sc);
  sim::Tracker tracker(sc.scene, sc.camera, sc.sim.noise_px, sc.sim.loss_rate, sc.sim.seed);
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  wire::CommandReceiver rx;
  wire::ReceiverConfig rc;
  rc.resync_commands = 1;
  ASSERT_EQ(rx.configure(rc), wire::WireStatus::Ok);
  auto frame = std::make_unique<TrackedFrame>();
  const auto dt_ns = static_cast<Nanoseconds>(sc.sim.dt * 1e9 + 0.5);
  NavState state = NavState::Unloaded;
  int tick = 0;
  for (; tick < sc.sim.max_iterations; ++tick) {
    const Nanoseconds t = static_cast<Nanoseconds>(tick) * dt_ns;
    clock.t = t;
    tracker.track(robot->camera_pose(), *frame);
    const NavOutput out = nav->step(*frame, static_cast<Real>(tick) * sc.sim.dt);
    state = out.status.state;
    wire::StatusReport r;
    r.state = out.status.state;
    r.fault = out.status.fault;
    ASSERT_EQ(sink.write(out.v, r, wire::OutputGuard::None, t + dt_ns), SinkResult::Ok);
    for (const CanFrame& f : port.sent) rx.on_frame(f, t);
    port.sent.clear();
    const Vec6 applied = rx.update(t);
    if (state == NavState::Converged || state == NavState::Fault) break;
    robot->step(applied, sc.sim.dt);
  }
  const sim::Pose rel = sim::relative(sc.key_poses.back(), robot->camera_pose());
  const double err_m = rel.t.norm();
  const double err_deg = sim::log_so3(rel.R).norm() * 180 / M_PI;
  std::printf("exp1 through the wire: state %s after %d ticks, %.3g m, %.3g deg; receiver lost %u, rejected %u\n",
              to_string(state), tick + 1, err_m, err_deg, rx.counters().lost,
              rx.counters().bad_crc + rx.counters().duplicates + rx.counters().out_of_order);
  EXPECT_EQ(state, NavState::Converged);
  EXPECT_LT(err_m, 1e-3);
  EXPECT_LT(err_deg, 0.1);
  EXPECT_EQ(rx.counters().lost, 0u);
}

// Inputs for timing runs of vmnav-fw (docs/wire-format.md, "Measured"): the exp1 image path
// and the initial camera frame as a feature datagram, written next to the test binary's
// build directory and read back through the same loaders vmnav-fw uses.
TEST(BenchmarkInputs, Exp1PathAndInitialFrameWrittenAndReadBack) {
  const auto& e = exp1();
  const std::string dir = VMNAV_HAL_TEST_BINARY_DIR;
  const std::string path_file = dir + "/exp1.path";
  const std::string feature_file = dir + "/exp1_initial.features";
  std::string msg;
  ASSERT_TRUE(linux_impl::save_image_path_file(path_file, *e.path.path, e.scenario.nav.alpha_px, e.scenario.nav, msg))
      << msg;
  const TrackedFrame frame = initial_frame();
  std::vector<std::uint8_t> buf(linux_impl::kFeatureMaxBytes);
  const std::size_t n = linux_impl::encode_feature_datagram(frame, 1, 0, false, buf.data(), buf.size());
  ASSERT_GT(n, 0u);
  std::FILE* f = std::fopen(feature_file.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fwrite(buf.data(), 1, n, f), n);
  std::fclose(f);
  auto loaded = std::make_unique<ImagePath>();
  NavigatorParams p;
  ASSERT_TRUE(linux_impl::load_image_path_file(path_file, *loaded, p, msg)) << msg;
  auto back = std::make_unique<TrackedFrame>();
  std::uint32_t seq = 0;
  Nanoseconds t = 0;
  EXPECT_EQ(linux_impl::decode_feature_datagram(buf.data(), n, *back, seq, t), FeatureResult::NewFrame);
  EXPECT_EQ(back->count, frame.count);
}

TEST(NavigationTask, StoppingTicksSendZeroWithoutStepping) {
  const auto& e = exp1();
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), e.scenario.nav), Status::Ok);
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  QueueFeatureSource source;
  source.items.push_back({FeatureResult::NewFrame, initial_frame(), 0});
  source.items.push_back({FeatureResult::NewFrame, initial_frame(), 0});  // same time again
  NavigationTask task(*nav, source, sink, NavigationTaskConfig{});
  run_tick(task, clock, 0);
  ASSERT_EQ(task.counters().frames, 1u);
  task.begin_stop();
  run_tick(task, clock, 1);
  EXPECT_EQ(task.counters().frames, 1u);  // not stepped: no "time going backwards" fault
  EXPECT_EQ(nav->status().state, NavState::Navigating);
  const Decoded d = decode_tick(port.sent, 1);
  EXPECT_EQ(d.st.guard, static_cast<int>(wire::OutputGuard::Stopped));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(d.lin.raw[c], 0);
}

// vmnav-fw --memory's re-plan: a stop, the navigator loaded again, restart(). The command held
// from before is never sent again; the task waits for a first frame (zero, guard NoInput), and
// the step times count from it.
TEST(NavigationTask, RestartAfterAReloadForgetsTheHeldCommandAndTheStop) {
  Exp1TaskRig rig;
  ASSERT_TRUE(rig.loaded);
  rig.source.items.push_back({FeatureResult::NewFrame, rig.f0, 7 * kPeriod});
  NavigationTask task(*rig.nav, rig.source, rig.sink, NavigationTaskConfig{});
  run_tick(task, rig.clock, 0);
  ASSERT_GT(task.last_output().v.norm(), 0);
  task.begin_stop();
  run_tick(task, rig.clock, 1);
  EXPECT_EQ(decode_tick(rig.port.sent, 1).st.guard, static_cast<int>(wire::OutputGuard::Stopped));
  ASSERT_EQ(rig.nav->load(exp1().path.path.get(), exp1().scenario.nav), Status::Ok);
  task.restart();
  EXPECT_TRUE(task.keep_running());
  // No frame yet: zero with NoInput (before the restart this tick held the old command).
  rig.source.items.push_back({FeatureResult::NoNewFrame, TrackedFrame{}, 0});
  rig.source.items.push_back({FeatureResult::NewFrame, rig.f0, 2 * kPeriod});
  run_tick(task, rig.clock, 2);
  const Decoded waiting = decode_tick(rig.port.sent, 2);
  EXPECT_EQ(waiting.st.guard, static_cast<int>(wire::OutputGuard::NoInput));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(waiting.lin.raw[c], 0);
  EXPECT_TRUE(task.last_output().v.isZero(0));
  // The first frame after it steps at 0 (an earlier capture time than before the restart:
  // the new first frame), and the navigator runs again from its resume rule.
  run_tick(task, rig.clock, 3);
  EXPECT_EQ(task.counters().frames, 2u);
  EXPECT_EQ(task.last_step_time(), 0);
  EXPECT_EQ(rig.nav->status().state, NavState::Navigating);
  EXPECT_EQ(decode_tick(rig.port.sent, 3).st.guard, 0);
}

// The last tick of a run is retried while the transmit queue is full, and reported when it
// never went out; a permanent refusal (Down) is not retried.
TEST(NavigationTask, TheStopTickIsRetriedWhileTheQueueIsFullThenReported) {
  const auto& e = exp1();
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), e.scenario.nav), Status::Ok);
  TickContext base;
  base.period = kPeriod;
  {  // full twice (the first frame of each attempt refused), then free: the third attempt
    FakeClock clock;
    RecordingCanPort port(clock);
    CanVelocitySink sink(port, wire::WireConfig{});
    QueueFeatureSource source;
    NavigationTask task(*nav, source, sink, NavigationTaskConfig{});
    port.script = {CanSendResult::WouldBlock, CanSendResult::WouldBlock};
    const StopResult r = send_stop(task, clock, base, 1000000, clock.t + 20000000);
    EXPECT_EQ(r.sink, SinkResult::Ok);
    EXPECT_EQ(r.attempts, 3u);
    ASSERT_EQ(port.sent.size(), 3u);  // one whole tick: linear, angular, status
    const Decoded d = decode_tick(port.sent, 0);
    EXPECT_EQ(d.st.guard, static_cast<int>(wire::OutputGuard::Stopped));
    for (int c = 0; c < 3; ++c) EXPECT_EQ(d.lin.raw[c], 0);
    EXPECT_EQ(d.lin.counter, 2);  // each attempt was a tick of its own
    ASSERT_EQ(clock.sleeps.size(), 2u);
    EXPECT_EQ(clock.sleeps[1] - clock.sleeps[0], 1000000);
    EXPECT_EQ(sink.counters().guard_stopped, 3u);
  }
  {  // never free: gives up at the window's end, says so
    FakeClock clock;
    RecordingCanPort port(clock);
    CanVelocitySink sink(port, wire::WireConfig{});
    QueueFeatureSource source;
    NavigationTask task(*nav, source, sink, NavigationTaskConfig{});
    port.script = std::vector<CanSendResult>(100, CanSendResult::WouldBlock);
    const StopResult r = send_stop(task, clock, base, 1000000, clock.t + 20000000);
    EXPECT_EQ(r.sink, SinkResult::WouldBlock);
    EXPECT_EQ(r.attempts, 21u);  // at 0, 1, ..., 20 ms
    EXPECT_TRUE(port.sent.empty());
  }
  {  // the interface is down: one attempt
    FakeClock clock;
    RecordingCanPort port(clock);
    CanVelocitySink sink(port, wire::WireConfig{});
    QueueFeatureSource source;
    NavigationTask task(*nav, source, sink, NavigationTaskConfig{});
    port.script = {CanSendResult::Down};
    const StopResult r = send_stop(task, clock, base, 1000000, clock.t + 20000000);
    EXPECT_EQ(r.sink, SinkResult::Down);
    EXPECT_EQ(r.attempts, 1u);
    EXPECT_TRUE(clock.sleeps.empty());
  }
}

// Every tick the guard sent as zero is counted under its reason (the total alone hid an
// out-of-range stream behind "output guard none" in vmnav-fw's progress lines).
TEST(CanVelocitySink, GuardedTicksAreCountedByReason) {
  FakeClock clock;
  RecordingCanPort port(clock);
  wire::WireConfig cfg;
  cfg.max_linear = 0.3;
  CanVelocitySink sink(port, cfg);
  const wire::StatusReport r;
  Vec6 nan = Vec6::Zero();
  nan(4) = std::nan("");
  Vec6 fast = Vec6::Zero();
  fast(0) = 0.4;
  EXPECT_EQ(sink.write(Vec6::Constant(0.1), r, wire::OutputGuard::None, clock.t + 10), SinkResult::Ok);
  EXPECT_EQ(sink.write(nan, r, wire::OutputGuard::None, clock.t + 10), SinkResult::Ok);
  EXPECT_EQ(sink.last().guard, wire::OutputGuard::NonFinite);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(sink.write(fast, r, wire::OutputGuard::None, clock.t + 10), SinkResult::Ok);
  EXPECT_EQ(sink.last().guard, wire::OutputGuard::OutOfRange);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(sink.write(Vec6::Constant(0.1), r, wire::OutputGuard::NoInput, clock.t + 10), SinkResult::Ok);
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(sink.write(Vec6::Constant(0.1), r, wire::OutputGuard::Stopped, clock.t + 10), SinkResult::Ok);
  const CanSinkCounters& c = sink.counters();
  EXPECT_EQ(c.ticks, 11u);
  EXPECT_EQ(c.guard_non_finite, 1u);
  EXPECT_EQ(c.guard_out_of_range, 2u);
  EXPECT_EQ(c.guard_no_input, 3u);
  EXPECT_EQ(c.guard_stopped, 4u);
  EXPECT_EQ(c.guarded_ticks(), 10u);
}

#ifdef VMNAV_FW_BIN
// vmnav-fw says at start when the path lets the navigator command more than the bus limits
// (the wire guard then sends zero: the robot stops at speed), and counts those ticks.
namespace {
/// exp1's image path written to `file` for vmnav-fw; false (with the reason) when it is not.
::testing::AssertionResult save_exp1_path(const TempFile& file) {
  if (!file.ok()) return ::testing::AssertionFailure() << "no temporary file";
  const auto& e = exp1();
  std::string msg;
  if (!linux_impl::save_image_path_file(file.path, *e.path.path, e.scenario.nav.alpha_px, e.scenario.nav, msg))
    return ::testing::AssertionFailure() << msg;
  return ::testing::AssertionSuccess();
}

// vmnav-fw in a child process, its stdout and stderr into `log`; the test talks to it meanwhile.
pid_t spawn_fw(const TempFile& log, const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.path.c_str(), O_WRONLY | O_TRUNC);
    dup2(fd, 2);
    dup2(fd, 1);
    vmnav::test::exec_fw(args);
    _exit(127);
  }
  return pid;
}

// Waits for spawn_fw's child: its exit code (-1: killed by a signal) and what it printed.
std::pair<int, std::string> wait_fw(pid_t pid, const TempFile& log) {
  int status = 0;
  waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(log.path)};
}
}  // namespace

TEST(VmnavFwCli, APathFasterThanTheBusLimitsIsWarnedAbout) {
  const auto& e = exp1();
  TempFile path;
  ASSERT_TRUE(save_exp1_path(path));
  ASSERT_GT(e.scenario.nav.v_max, 0.1);
  TempFile log;
  ASSERT_TRUE(log.ok());
  const auto run = [&](const char* max_linear) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int fd = open(log.path.c_str(), O_WRONLY | O_TRUNC);
      dup2(fd, 2);
      dup2(fd, 1);
      vmnav::test::exec_fw({"--can", "null", "--path", path.path, "--rate", "500", "--ticks", "3", "--quiet",
                            "--max-linear", max_linear});
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    std::ifstream in(log.path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string slow_bus = run("0.1");
  EXPECT_NE(slow_bus.find("warning: the path's v_max"), std::string::npos) << slow_bus;
  const std::string fast_bus = run("3");
  EXPECT_EQ(fast_bus.find("warning"), std::string::npos) << fast_bus;
}

// The tracker's loop with the real program: frames in on one UNIX socket, each step's
// predictions back on the tracker's own (--predictions), with no CAN needed (--can null).
TEST(VmnavFwCli, EachStepsPredictionsReachTheTrackersSocket) {
  TempFile path;
  ASSERT_TRUE(save_exp1_path(path));
  std::string msg;
  const std::string base = "/tmp/vmnav-pred-fw-" + std::to_string(getpid());
  const std::string features = base + "-features.sock", tracker_sock = base + "-tracker.sock";
  unlink(features.c_str());
  linux_impl::UnixPredictionReceiver tracker;
  ASSERT_TRUE(tracker.open(tracker_sock, msg)) << msg;
  TempFile log;
  ASSERT_TRUE(log.ok());
  const pid_t pid = spawn_fw(log, {"--can", "null", "--path", path.path, "--features", "unix:" + features,
                                   "--predictions", "unix:" + tracker_sock, "--rate", "200",
                                   "--input-timeout-ticks", "100000", "--overrun-streak", "0"});
  for (int k = 0; k < 500 && access(features.c_str(), F_OK) != 0; ++k) usleep(10000);
  linux_impl::UnixFeatureSender camera;
  ASSERT_TRUE(camera.open(features, msg)) << msg;
  // The initial view with every fourth point not tracked, three frames 40 ms apart.
  TrackedFrame f = initial_frame();
  Count n = 0;
  for (Count i = 0; i < f.count; ++i)
    if (i % 4 != 0) f.points[n++] = f.points[i];
  f.count = n;
  auto d = std::make_unique<linux_impl::PredictionDatagram>();
  int received = 0;
  for (std::uint32_t k = 0; k < 3; ++k) {
    const Nanoseconds t = 5000000000LL + static_cast<Nanoseconds>(k) * kPeriod;
    ASSERT_TRUE(camera.send(f, k + 1, t));
    ASSERT_TRUE(tracker.receive(*d, 5000)) << "no prediction datagram for frame " << k;
    ++received;
    EXPECT_EQ(d->capture_time, t);  // the answer names the frame it is for
    EXPECT_GT(d->count, 0);
    for (Count q = 0; q < d->count; ++q)
      for (Count i = 0; i < f.count; ++i) ASSERT_NE(d->points[q].id, f.points[i].id);  // none tracked
  }
  ASSERT_TRUE(camera.send_end_of_stream(4));
  const auto [code, out] = wait_fw(pid, log);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("predictions: 3 published, 0 without a listener"), std::string::npos) << out;
  EXPECT_NE(out.find("3 predictions published (0 refused)"), std::string::npos) << out;
  EXPECT_EQ(received, 3);
}

// A robot's boot from the visual memory with the real program: the tracker's first view with
// descriptors (a view datagram), the plan from it to the goal, then frames whose ids are that
// view's keypoint indices, and each step's predictions back (--can null: no CAN needed); then
// the tracker restarts and sends its view again: the plan is made again from it; then the
// tracker loses every point, and once the interest set is lost vmnav-fw asks it for a view
// (a view request datagram) and plans again from the one it sends.
TEST(VmnavFwCli, FromTheMemoryItPlansFromTheTrackersFirstViewAgainAfterARestartAndWhenLost) {
  const auto& e = exp1();
  const sim::BuiltMemory bm = sim::build_memory(e.scenario);
  TempFile memory_file, params_file, log;
  ASSERT_TRUE(memory_file.ok() && params_file.ok() && log.ok());
  sim::save_memory_file(*bm.memory, memory_file.path);
  {
    std::string msg;
    ASSERT_TRUE(linux_impl::save_navigator_params_file(params_file.path, e.scenario.nav, msg)) << msg;
  }
  auto view = std::make_unique<memory::KeypointList>();
  sim::render_keypoints(e.scenario.scene, e.scenario.camera, e.scenario.initial_pose,
                        e.scenario.camera.max_incidence_deg, e.scenario.memory.query,
                        e.scenario.memory.query.seed, *view);
  ASSERT_GT(view->count, 20);
  const std::string base = "/tmp/vmnav-memory-fw-" + std::to_string(getpid());
  const std::string features = base + "-features.sock", tracker_sock = base + "-tracker.sock";
  unlink(features.c_str());
  std::string msg;
  linux_impl::UnixPredictionReceiver tracker;
  ASSERT_TRUE(tracker.open(tracker_sock, msg)) << msg;
  const pid_t pid = spawn_fw(log, {"--can", "null", "--memory", memory_file.path, "--goal",
                                   std::to_string(bm.goal_node), "--params", params_file.path, "--features",
                                   "unix:" + features, "--predictions", "unix:" + tracker_sock, "--rate", "200",
                                   "--input-timeout-ticks", "100000", "--overrun-streak", "0", "--quiet"});
  for (int k = 0; k < 500 && access(features.c_str(), F_OK) != 0; ++k) usleep(10000);
  linux_impl::UnixFeatureSender camera;
  ASSERT_TRUE(camera.open(features, msg)) << msg;
  // The tracker starts on every keypoint of its first view and reports keypoint k as id k;
  // every fourth one it loses at once. A frame sent before the view belongs to no plan.
  auto f = std::make_unique<TrackedFrame>();
  for (Count k = 0; k < view->count; ++k) {
    if (k % 4 == 0) continue;
    f->points[f->count].id = k;
    f->points[f->count].xp = Vec2(view->points[k].u, view->points[k].v);
    ++f->count;
  }
  ASSERT_TRUE(camera.send(*f, 1, 4000000000LL));
  ASSERT_TRUE(camera.send_view(*view, 2, 4000000000LL));
  auto d = std::make_unique<linux_impl::PredictionDatagram>();
  int received = 0, near = 0, far = 0, rejected = 0;
  for (std::uint32_t k = 0; k < 3; ++k) {
    const Nanoseconds t = 5000000000LL + static_cast<Nanoseconds>(k) * kPeriod;
    ASSERT_TRUE(camera.send(*f, k + 3, t));
    // The plan runs before the first tick: the first answer may take a while.
    ASSERT_TRUE(tracker.receive(*d, 20000)) << "no prediction datagram for frame " << k;
    ++received;
    EXPECT_EQ(d->capture_time, t);
    EXPECT_GT(d->count, 0);
    for (Count q = 0; q < d->count; ++q) {
      const PointId id = d->points[q].id;
      // A tracked keypoint is predicted only when the outlier rejection took it off its track.
      if (id < view->count && id % 4 != 0) {
        ++rejected;
        continue;
      }
      // A lost keypoint of the first view is predicted where the view saw it (the transfer
      // from psi_1, a memory image with its own keypoint noise).
      if (id < view->count) {
        const double err = std::hypot(d->points[q].u - view->points[id].u, d->points[q].v - view->points[id].v);
        (err < 3.0 ? near : far) += 1;
      }
    }
  }
  // The tracker restarts: the same first view again, its ids restarting with it. vmnav-fw
  // stops, plans again from it between two runs, and steps the frames that follow.
  ASSERT_TRUE(camera.send_view(*view, 1, 9000000000LL));
  for (std::uint32_t k = 0; k < 2; ++k) {
    const Nanoseconds t = 1000000000LL + static_cast<Nanoseconds>(k) * kPeriod;  // its own clock
    ASSERT_TRUE(camera.send(*f, k + 2, t));
    ASSERT_TRUE(tracker.receive(*d, 20000)) << "no prediction datagram after the re-plan, frame " << k;
    EXPECT_EQ(d->capture_time, t);
    EXPECT_GT(d->count, 0);
  }
  // The tracker loses every point: after lost_ticks_to_fault steps the interest set is lost
  // (latched), and vmnav-fw asks for a view, before that step's predictions.
  linux_impl::ViewRequestDatagram request;
  EXPECT_FALSE(tracker.take_view_request(request));
  auto empty = std::make_unique<TrackedFrame>();
  const int lost = e.scenario.nav.lost_ticks_to_fault;
  int asked_at = -1;
  for (int k = 0; k < lost + 3 && asked_at < 0; ++k) {
    const Nanoseconds t = 1000000000LL + static_cast<Nanoseconds>(k + 2) * kPeriod;  // no frame gap
    ASSERT_TRUE(camera.send(*empty, static_cast<std::uint32_t>(k + 4), t));
    ASSERT_TRUE(tracker.receive(*d, 20000)) << "no prediction datagram for empty frame " << k;
    EXPECT_EQ(d->capture_time, t);
    EXPECT_EQ(d->count, 0);
    if (!tracker.take_view_request(request)) continue;
    asked_at = k + 1;
    EXPECT_EQ(request.request.state, NavState::Fault);
    EXPECT_EQ(request.request.fault, FaultReason::SetLost);
    EXPECT_EQ(request.request.capture_time, t);
    EXPECT_EQ(request.sequence, 1u);
  }
  EXPECT_EQ(asked_at, lost);
  // The tracker answers with a view: vmnav-fw plans again from it and goes on.
  ASSERT_TRUE(camera.send_view(*view, 1, 3000000000LL));
  for (std::uint32_t k = 0; k < 2; ++k) {
    const Nanoseconds t = 3000000000LL + static_cast<Nanoseconds>(k + 1) * kPeriod;
    ASSERT_TRUE(camera.send(*f, k + 2, t));
    ASSERT_TRUE(tracker.receive(*d, 20000)) << "no prediction datagram after the requested view, frame " << k;
    EXPECT_EQ(d->capture_time, t);
    EXPECT_GT(d->count, 0);
  }
  EXPECT_FALSE(tracker.take_view_request(request));
  ASSERT_TRUE(camera.send_end_of_stream(7));
  const auto [code, out] = wait_fw(pid, log);
  std::printf("%s", out.substr(0, out.find('\n') + 1).c_str());
  std::printf("lost keypoints of the first view predicted: %d within 3 px of where it saw them, %d further; "
              "%d tracked ones predicted (rejected as outliers)\n", near, far, rejected);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("[vmnav-fw] planned: view of " + std::to_string(view->count) + " keypoints localized at memory node"),
            std::string::npos) << out;
  EXPECT_NE(out.find("to " + std::to_string(bm.goal_node) + "\n"), std::string::npos) << out;
  EXPECT_NE(out.find("[vmnav-fw] re-planned: view of " + std::to_string(view->count) + " keypoints localized"),
            std::string::npos) << out;
  EXPECT_NE(out.find("3 view datagrams planned from, 1 frames before the view, 0 views while navigating"),
            std::string::npos) << out;
  const std::string steps = std::to_string(7 + lost);
  EXPECT_NE(out.find(steps + " frames stepped"), std::string::npos) << out;
  EXPECT_NE(out.find("predictions: " + steps + " published, 0 without a listener, 0 queue full, 0 errors; 1 view "
                     "requests sent"), std::string::npos) << out;
  EXPECT_NE(out.find("1 view requests (0 refused)"), std::string::npos) << out;
  EXPECT_NE(out.find("stop tick sent"), std::string::npos) << out;
  EXPECT_EQ(received, 3);
  EXPECT_GT(near, 0);
  EXPECT_EQ(far, 0);
  EXPECT_LT(rejected, near);  // the outlier rejection's exceptions, not the rule
}

// --memory's failures before any tick, each saying why: no view in time (exit 4), a goal the
// memory does not have (exit 2), a view it does not know (exit 7); and its warning of bus
// limits below the navigator's v_max.
TEST(VmnavFwCli, FromTheMemoryNoViewOrAnUnknownViewStopsBeforeTheFirstTick) {
  const auto& e = exp1();
  const sim::BuiltMemory bm = sim::build_memory(e.scenario);
  TempFile memory_file, log;
  ASSERT_TRUE(memory_file.ok() && log.ok());
  sim::save_memory_file(*bm.memory, memory_file.path);
  const std::string features = "/tmp/vmnav-memory-fail-" + std::to_string(getpid()) + ".sock";
  const auto run = [&](const memory::KeypointList* view) {
    unlink(features.c_str());
    const pid_t pid = spawn_fw(log, {"--can", "null", "--memory", memory_file.path, "--goal",
                                     std::to_string(bm.goal_node), "--features", "unix:" + features,
                                     "--view-timeout-ms", "300", "--quiet"});
    if (view != nullptr) {
      for (int k = 0; k < 500 && access(features.c_str(), F_OK) != 0; ++k) usleep(10000);
      linux_impl::UnixFeatureSender camera;
      std::string msg;
      EXPECT_TRUE(camera.open(features, msg)) << msg;
      EXPECT_TRUE(camera.send_view(*view, 1, 0));
    }
    return wait_fw(pid, log);
  };
  const auto none = run(nullptr);
  EXPECT_EQ(none.first, 4) << none.second;
  // A goal the memory does not have (in range of the option, beyond the file's images): exit 2.
  const std::string beyond = std::to_string(bm.memory->image_count);
  const auto no_goal = wait_fw(spawn_fw(log, {"--can", "null", "--memory", memory_file.path, "--goal", beyond,
                                              "--features", "unix:" + features}), log);
  EXPECT_EQ(no_goal.first, 2) << no_goal.second;
  EXPECT_NE(no_goal.second.find("--goal " + beyond + ": " + memory_file.path + " has images 0.."), std::string::npos)
      << no_goal.second;
  EXPECT_NE(none.second.find("--memory: no view datagram in time (300 ms)"), std::string::npos) << none.second;
  // Keypoints whose descriptors match nothing the memory has seen.
  auto stranger = std::make_unique<memory::KeypointList>();
  stranger->count = 60;
  for (Count k = 0; k < stranger->count; ++k) {
    stranger->points[k].u = static_cast<float>(10 + 10 * (k % 60));
    stranger->points[k].v = static_cast<float>(20 + 7 * k);
    for (Count w = 0; w < memory::kDescriptorWords; ++w)
      stranger->points[k].descriptor.words[w] = 0x2545F491u * static_cast<std::uint32_t>(k * 8 + w + 7);
  }
  // The bus limits below the navigator's v_max are said before the run, as with --path.
  const auto slow_bus = wait_fw(spawn_fw(log, {"--can", "null", "--memory", memory_file.path, "--goal",
                                               std::to_string(bm.goal_node), "--features", "unix:" + features,
                                               "--view-timeout-ms", "50", "--max-linear", "0.01"}), log);
  EXPECT_NE(slow_bus.second.find("warning: the navigator's v_max"), std::string::npos) << slow_bus.second;
  const auto unknown = run(stranger.get());
  EXPECT_EQ(unknown.first, 7) << unknown.second;
  EXPECT_NE(unknown.second.find("vmnav-fw: --memory: no plan from the view of 60 keypoints"), std::string::npos)
      << unknown.second;
}
#endif

// The navigator's time starts at the first frame, whatever the clock's epoch: frames a week
// after boot (CLOCK_MONOTONIC) step at 0, 0.04, 0.08 s... (in seconds since boot a float
// Real resolves 62.5 ms there: frames 40 ms apart at one t, each a BadInput fault).
TEST(NavigationTask, StepTimesCountFromTheFirstFrame) {
  const auto& e = exp1();
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), e.scenario.nav), Status::Ok);
  FakeClock clock;
  RecordingCanPort port(clock);
  CanVelocitySink sink(port, wire::WireConfig{});
  QueueFeatureSource source;
  const Nanoseconds week = 7LL * 24 * 3600 * kNanosecondsPerSecond;
  for (int k = 0; k < 5; ++k) source.items.push_back({FeatureResult::NewFrame, initial_frame(), week + k * kPeriod});
  NavigationTask task(*nav, source, sink, NavigationTaskConfig{});
  for (int k = 0; k < 5; ++k) {
    run_tick(task, clock, static_cast<std::uint64_t>(k));
    EXPECT_EQ(task.last_step_time(), static_cast<Real>(static_cast<double>(k * kPeriod) / 1e9)) << k;
    EXPECT_NE(nav->status().fault, FaultReason::BadInput) << k;
  }
  // Any two int64 times, no overflow.
  EXPECT_EQ(NavigationTask::seconds_since(0, 1500000000), static_cast<Real>(1.5));
  EXPECT_EQ(NavigationTask::seconds_since(-1000000000, 1000000000), static_cast<Real>(2));
  EXPECT_GT(NavigationTask::seconds_since(INT64_MIN, INT64_MAX), static_cast<Real>(1.8e10));
  EXPECT_LT(NavigationTask::seconds_since(INT64_MAX, INT64_MIN), static_cast<Real>(-1.8e10));
}
