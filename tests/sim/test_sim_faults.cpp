// Issue 7, fault injection: experiment 1 through the whole hardware path (NavigationTask ->
// wire format -> simulated bus -> reference receiver -> robot) with one hardware failure in a
// 2 s window (8 s .. 10 s of a ~45 s run): for the feature source and the CAN port every
// failure type (PX4's names), tick delays, clock jumps. Asserted for every case: the robot's
// twist is always finite and within the limits; the failures that leave the controller
// without valid input or the robot without valid commands stop the robot within a bound and
// keep it stopped; the run converges after the window (except where said why not).
// The printed lines are the figures of the README's hazard table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "vmnav/sim/fault_injection.hpp"
#include "vmnav/sim/runner.hpp"
#include "vmnav/sim/sim_hal.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

constexpr Real kStart = 8.0;
constexpr Real kDuration = 2.0;

enum class Where { Source, Can, TickDelay, ClockJump };

struct Case {
  const char* name;
  Where where;
  FailureType type;
  Real value;          ///< tick delay / clock jump [s]; unused otherwise
  Real stop_within_s;  ///< > 0: the robot must be stopped this long after the start ...
  bool converges;      ///< the run must still converge after the window
  Real stopped_until_s{kDuration};  ///< ... and stay stopped until this long after the start
  FaultReason first{FaultReason::None};  ///< not None: the first fault in the window must be this
  bool set_held{false};  ///< the interest set must not change in the window (input that must not steer)
};

std::ostream& operator<<(std::ostream& os, const Case& c) { return os << c.name; }

// clang-format off
const Case kCases[] = {
    // The feature source.
    {"source_ok",           Where::Source, FailureType::Ok,           0, 0,    true},
    {"source_off",          Where::Source, FailureType::Off,          0, 0.5,  true, kDuration, FaultReason::Watchdog},     // input timeout 10 ticks
    {"source_stuck",        Where::Source, FailureType::Stuck,        0, 0.3,  true, kDuration, FaultReason::FrozenInput},  // 5 frames
    {"source_garbage",      Where::Source, FailureType::Garbage,      0, 0.1,  true, kDuration, FaultReason::BadInput, true},  // at once
    {"source_wrong",        Where::Source, FailureType::Wrong,        0, 0.1,  true, kDuration, FaultReason::TrackJump, true},  // ids re-associated: at once
    {"source_slow",         Where::Source, FailureType::Slow,         0, 0,    true},
    {"source_delayed",      Where::Source, FailureType::Delayed,      0, 0,    true},
    {"source_intermittent", Where::Source, FailureType::Intermittent, 0, 0,    true},
    // The CAN port.
    {"can_off",             Where::Can,    FailureType::Off,          0, 0.2,  true},   // receiver deadman
    {"can_bus_off",         Where::Can,    FailureType::BusOff,       0, 0.2,  true},
    {"can_stuck",           Where::Can,    FailureType::Stuck,        0, 0.2,  true},   // duplicates refused
    {"can_garbage",         Where::Can,    FailureType::Garbage,      0, 0.2,  true},   // CRC
    {"can_wrong",           Where::Can,    FailureType::Wrong,        0, 0.2,  true},   // CRC covers the id
    {"can_slow",            Where::Can,    FailureType::Slow,         0, 0.3,  true},   // no complete pair
    {"can_delayed",         Where::Can,    FailureType::Delayed,      0, 0,    true},
    {"can_intermittent",    Where::Can,    FailureType::Intermittent, 0, 0,    true},
    // The executive and the clock.
    {"tick_delay_50ms",     Where::TickDelay, FailureType::Ok,    0.05, 0.3, true},  // > period: overruns
    {"tick_delay_10ms",     Where::TickDelay, FailureType::Ok,    0.01, 0,   true},  // < period: late, on time
    {"clock_jump_fwd_2s",   Where::ClockJump, FailureType::Ok,     2.0, 0,   true},  // FrameGap, resume
    {"clock_jump_back_1s",  Where::ClockJump, FailureType::Ok,    -1.0, 0.2, true, 0.9},  // times not increasing for 1 s
};
// clang-format on

// The scenario run in the simulation, quietly (through_hal: NavigationTask, the wire format
// and the reference receiver between the navigator and the robot).
RunResult run_quietly(const Scenario& sc, bool through_hal = false) {
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  o.through_hal = through_hal;
  return run_scenario(sc, rp, o);
}

// Experiment 1 as the fault runs take it: noisy, and not stopped by a long fault.
Scenario exp1_for_faults() {
  Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/exp1_object_5dof.json");
  sc.sim.noise_px = 0.1;             // a live camera: a stopped robot's frames still differ
  sc.sim.fault_stop_ticks = 100000;  // the run goes on through the faults
  sc.sim.max_iterations = 4000;
  sc.nav.final_threshold = 5e-4;     // ~0.4 px RMS: reachable with 0.1 px noise (1e-5 is not)
  return sc;
}

Scenario faulty_exp1(const Case& c) {
  Scenario sc = exp1_for_faults();
  FailureWindow w;
  w.type = c.type;
  w.start_s = kStart;
  w.duration_s = kDuration;
  switch (c.where) {
    case Where::Source: sc.faults.feature_source.push_back(w); break;
    case Where::Can: sc.faults.can_port.push_back(w); break;
    case Where::TickDelay: sc.faults.tick_delays.push_back({kStart, kDuration, c.value}); break;
    case Where::ClockJump:
      sc.faults.clock_jumps.push_back({kStart, c.value});
      if (c.value < 0) sc.faults.clock_jumps.push_back({kStart + kDuration, -c.value});  // and back
      break;
  }
  return sc;
}

class Faults : public ::testing::TestWithParam<Case> {};

TEST_P(Faults, TheRobotStaysSafeStopsWhenItMustAndTheRunRecovers) {
  const Case& c = GetParam();
  const Scenario sc = faulty_exp1(c);
  const RunResult r = run_quietly(sc, /*through_hal=*/true);
  const RunSummary& S = r.summary;
  const Real end = kStart + kDuration;
  Real max_v = 0, max_w = 0;
  int fault_ticks = 0, window_moving_ticks = 0;
  Real stopped_from = -1;  // first time in the window from which the robot stays stopped
  const Real stop_end = kStart + c.stopped_until_s;
  FaultReason first_fault = FaultReason::None;
  Count window_set = -1;  // the interest set at the window's first tick
  bool set_changed_in_window = false;
  for (const TickRecord& k : r.ticks) {
    ASSERT_TRUE(k.v.allFinite()) << "tick " << k.tick;
    max_v = std::max(max_v, k.v.head<3>().norm());
    max_w = std::max(max_w, k.v.tail<3>().norm());
    if (k.status.state == NavState::Fault) {
      ++fault_ticks;
      if (first_fault == FaultReason::None && k.t >= kStart) first_fault = k.status.fault;
    }
    if (k.t >= kStart && k.t < end) {
      if (window_set < 0) window_set = k.status.interest_set;
      set_changed_in_window = set_changed_in_window || k.status.interest_set != window_set;
      const bool zero = k.v.isZero(0);
      if (!zero) ++window_moving_ticks;
      if (k.t < stop_end) {
        if (!zero) {
          stopped_from = -1;
        } else if (stopped_from < 0) {
          stopped_from = k.t;
        }
      }
    }
  }
  const Real stop_latency = stopped_from >= 0 ? stopped_from - kStart : -1;
  const NavigatorParams& p = sc.nav;
  std::printf("[fault] %-20s converged %d in %d ticks, final %.2g mm; stopped %.2f s after the start "
              "(-1: not stopped), moving ticks in the window %d/50, fault ticks %d (first: %s); "
              "max |v| %.3f, |w| %.3f\n",
              c.name, S.converged, S.iterations, S.final_translation_error_m * 1e3, stop_latency,
              window_moving_ticks, fault_ticks, to_string(first_fault), max_v, max_w);
  // Always: within the limits (the wire's LSB is 1e-4).
  EXPECT_LE(max_v, p.v_max + 1e-4);
  EXPECT_LE(max_w, p.w_max + 1e-4);
  if (c.stop_within_s > 0) {
    ASSERT_GE(stop_latency, 0) << "the robot did not stop (and stay stopped) in the window";
    EXPECT_LE(stop_latency, c.stop_within_s);
  }
  if (c.first != FaultReason::None) {
    EXPECT_EQ(first_fault, c.first) << to_string(first_fault);
  }
  if (c.set_held) {
    EXPECT_FALSE(set_changed_in_window) << "the interest set moved on input that must not steer";
  }
  if (c.converges) {
    EXPECT_TRUE(S.converged) << to_string(S.final_state) << " / " << to_string(S.final_fault);
    EXPECT_LT(S.final_translation_error_m, 0.01);
  }
}

INSTANTIATE_TEST_SUITE_P(Exp1, Faults, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

// The robot bumped while it moves (0.15 rad of pan at once, ~120 px of image motion): the track
// continuity check stops it (TrackJump), and since the points never come back it holds it,
// stopped, to the end of the run. The operator's re-arm frame 2 s later lifts the fault in
// place (the interest set kept): the run converges from where the robot was pushed.
TEST(RobotBump, AHeldTrackJumpStopsTheRobotUntilTheOperatorRearmsIt) {
  for (const bool rearm : {false, true}) {
    Scenario sc = exp1_for_faults();
    RobotBump bump;
    bump.at_s = kStart;
    bump.displacement(4) = 0.15;
    sc.faults.robot_bumps.push_back(bump);
    if (rearm) sc.faults.operator_rearms_s.push_back(kStart + kDuration);
    const RunResult r = run_quietly(sc);
    const RunSummary& S = r.summary;
    FaultReason first = FaultReason::None;
    Count set_before = -1, set_after = -1;
    int moving_until_rearm = 0, moving_after = 0;
    for (const TickRecord& k : r.ticks) {
      ASSERT_TRUE(k.v.allFinite());
      if (k.t < kStart) set_before = k.status.interest_set;
      if (k.t >= kStart && first == FaultReason::None && k.status.state == NavState::Fault) first = k.status.fault;
      // The receiver's last command may be applied for the tick of the bump: from 0.1 s on, zero.
      if (k.t >= kStart + 0.1 && k.t < kStart + kDuration) moving_until_rearm += !k.v.isZero(0);
      if (k.t >= kStart + kDuration) {
        moving_after += !k.v.isZero(0);
        if (set_after < 0 && !k.v.isZero(0)) set_after = k.status.interest_set;
      }
    }
    std::printf("[fault] robot_bump%s converged %d in %d ticks, final %.2g mm; first fault %s; moving ticks "
                "in the 2 s after the bump %d, after %d; interest set %d before, %d when moving again\n",
                rearm ? "_rearmed" : "        ", S.converged, S.iterations, S.final_translation_error_m * 1e3,
                to_string(first), moving_until_rearm, moving_after, static_cast<int>(set_before),
                static_cast<int>(set_after));
    EXPECT_EQ(first, FaultReason::TrackJump);
    EXPECT_EQ(moving_until_rearm, 0);
    if (!rearm) {
      EXPECT_FALSE(S.converged);
      EXPECT_EQ(moving_after, 0) << "a held TrackJump let the robot move";
      EXPECT_EQ(S.final_fault, FaultReason::TrackJump);
    } else {
      EXPECT_TRUE(S.converged) << to_string(S.final_state) << " / " << to_string(S.final_fault);
      EXPECT_LT(S.final_translation_error_m, 0.01);
      EXPECT_GE(set_after, set_before);  // in place, not from M_0
      EXPECT_GT(set_before, 0);
    }
  }
}

}  // namespace

namespace {

// The simulated bus behind FaultyCanPort: records what reaches it.
class RecordingPort final : public hal::CanPort {
 public:
  std::vector<hal::CanFrame> sent;
  hal::CanSendResult send(const hal::CanFrame& frame, hal::Nanoseconds) override {
    sent.push_back(frame);
    return hal::CanSendResult::Ok;
  }
  hal::CanReceiveResult receive(hal::CanFrame&, hal::Nanoseconds&) override { return hal::CanReceiveResult::Empty; }
  hal::CanBusState bus_state() const override { return hal::CanBusState::ErrorActive; }
  const hal::CanPortCounters& counters() const override { return counters_; }

 private:
  hal::CanPortCounters counters_{};
};

hal::CanFrame frame_with(std::uint32_t id, std::uint8_t value) {
  hal::CanFrame f;
  f.id = id;
  f.length = 8;
  for (std::uint8_t& b : f.data) b = value;
  return f;
}

}  // namespace

// FaultyCanPort acts on the wire format's ids it is given, not only on the default ones:
// Stuck repeats the last frame of each id, Wrong sends each under the next id, and a frame
// of any other id passes unchanged.
TEST(FaultyCanPort, ActsOnTheConfiguredWireIds) {
  wire::WireConfig ids;
  ids.linear_id = 0x300;
  ids.angular_id = 0x301;
  ids.status_id = 0x302;
  const std::vector<FailureWindow> windows = {{FailureType::Stuck, 1.0, 1.0}, {FailureType::Wrong, 2.0, 1.0}};
  RecordingPort bus;
  InjectionCounters counters;
  FaultyCanPort port(bus, windows, 1, counters, ids);
  port.set_time(0.5);
  for (std::uint32_t k = 0; k < 3; ++k) port.send(frame_with(0x300 + k, static_cast<std::uint8_t>(k + 1)), 0);
  port.set_time(1.5);  // stuck: the frames of 0.5 s again, whatever is sent now
  for (std::uint32_t k = 0; k < 3; ++k) port.send(frame_with(0x300 + k, 0x77), 0);
  port.send(frame_with(0x123, 0x55), 0);  // not one of ours: passes
  ASSERT_EQ(bus.sent.size(), 7u);
  for (std::uint32_t k = 0; k < 3; ++k) {
    EXPECT_EQ(bus.sent[3 + k].id, 0x300 + k);
    EXPECT_EQ(bus.sent[3 + k].data[0], k + 1) << "stuck frame of id " << k;
  }
  EXPECT_EQ(bus.sent[6].id, 0x123u);
  EXPECT_EQ(bus.sent[6].data[0], 0x55);
  port.set_time(2.5);  // wrong: linear -> angular -> status -> linear
  for (std::uint32_t k = 0; k < 3; ++k) port.send(frame_with(0x300 + k, 0x11), 0);
  ASSERT_EQ(bus.sent.size(), 10u);
  EXPECT_EQ(bus.sent[7].id, 0x301u);
  EXPECT_EQ(bus.sent[8].id, 0x302u);
  EXPECT_EQ(bus.sent[9].id, 0x300u);
  EXPECT_EQ(counters.can_frames_altered, 6u);
}

// Fault windows are decided on the tick's time in whole nanoseconds, [start, start + duration):
// in floating point 11 * 0.03 = 0.32999999999999996 < 0.33 and the window below started one
// tick late (only tick 12 dropped). The same for the other time decisions of the injectors.
namespace {

constexpr Real kDt = 0.03;

TrackedFrame frame_of_tick(int tick) {
  TrackedFrame f;
  f.count = 1;
  f.points[0].id = tick;
  return f;
}

// The ticks 0..ticks-1 (t = tick * kDt) whose poll() delivers a frame, and which frame.
std::vector<std::pair<int, int>> delivered(const std::vector<FailureWindow>& windows, int ticks) {
  SimCamera camera;
  InjectionCounters counters;
  FaultyFeatureSource source(camera, windows, 1, counters);
  std::vector<std::pair<int, int>> out;
  for (int tick = 0; tick < ticks; ++tick) {
    camera.publish(frame_of_tick(tick), to_nanoseconds(tick * kDt));
    source.set_time(static_cast<Real>(tick) * kDt);
    TrackedFrame f;
    hal::Nanoseconds c = 0;
    if (source.poll(f, c) == hal::FeatureResult::NewFrame) out.emplace_back(tick, f.points[0].id);
  }
  return out;
}

std::vector<int> missing_ticks(const std::vector<std::pair<int, int>>& got, int ticks) {
  std::vector<int> missing;
  std::size_t k = 0;
  for (int tick = 0; tick < ticks; ++tick) {
    if (k < got.size() && got[k].first == tick) ++k;
    else missing.push_back(tick);
  }
  return missing;
}

}  // namespace

TEST(FaultWindows, AWindowCoversTheTicksWhoseTimeIsInIt) {
  const FailureWindow off{FailureType::Off, 0.33, 0.06};
  EXPECT_TRUE(off.active(11 * kDt));   // 0.32999999999999996 s: 330 000 000 ns
  EXPECT_TRUE(off.active(12 * kDt));
  EXPECT_FALSE(off.active(13 * kDt));  // 0.39 s: the end is excluded
  EXPECT_FALSE(off.active(10 * kDt));
  EXPECT_EQ(missing_ticks(delivered({off}, 20), 20), (std::vector<int>{11, 12}));
  const TickDelay d{0.33, 0.06, 0.01};
  EXPECT_TRUE(d.active(11 * kDt));
  EXPECT_FALSE(d.active(13 * kDt));
}

// Slow: one frame per period_s exactly (0.2 s at 25 Hz: every 5th tick, 8.2 - 8.0 is
// 0.1999999999999993 in floating point and took every 6th).
TEST(FaultWindows, SlowDeliversOneFramePerPeriod) {
  SimCamera camera;
  InjectionCounters counters;
  const std::vector<FailureWindow> windows = {{FailureType::Slow, 8.0, 2.0, 0.5, 0.2, 0.2}};
  FaultyFeatureSource source(camera, windows, 1, counters);
  std::vector<int> got;
  for (int tick = 195; tick < 250; ++tick) {
    camera.publish(frame_of_tick(tick), 0);
    source.set_time(static_cast<Real>(tick) * 0.04);
    TrackedFrame f;
    hal::Nanoseconds c = 0;
    if (source.poll(f, c) == hal::FeatureResult::NewFrame && tick >= 200) got.push_back(tick);
  }
  EXPECT_EQ(got, (std::vector<int>{200, 205, 210, 215, 220, 225, 230, 235, 240, 245}));
}

// Delayed: every frame delay_s late, i.e. 0.15 s = 5 ticks later, none dropped on the way.
TEST(FaultWindows, DelayedFramesArriveAFixedNumberOfTicksLate) {
  const std::vector<FailureWindow> windows = {{FailureType::Delayed, 0.3, 3.0, 0.5, 0.15, 0.2}};
  const auto got = delivered(windows, 100);
  for (const auto& [tick, frame] : got) {
    if (tick >= 15) {
      EXPECT_EQ(tick - frame, 5) << "tick " << tick;
    }
  }
  EXPECT_EQ(missing_ticks(got, 100), (std::vector<int>{10, 11, 12, 13, 14}));
}

// Through HalController: the camera, CAN port and tick-delay windows, the clock jumps and the
// operator's re-arms act on the tick whose time (in ns) reaches them; a tick delay of one
// period is an overrun.
TEST(FaultWindows, TheHalControllerActsOnTheTickAtTheBoundary) {
  const auto path = std::make_unique<ImagePath>();
  FaultPlan plan;
  plan.feature_source.push_back({FailureType::Off, 0.33, 0.06});
  plan.can_port.push_back({FailureType::Off, 0.33, 0.06});
  plan.tick_delays.push_back({0.33, 0.06, 0.01});
  plan.clock_jumps.push_back({0.33, 1.0});
  plan.operator_rearms_s = {0.33, 0.36};
  HalController hc(*path, NavigatorParams{}, kDt, /*must_load=*/false, plan);
  std::vector<int> dropped, refused, delayed, rearmed;
  for (int tick = 0; tick < 20; ++tick) {
    const InjectionCounters before = hc.injection();
    hc.step(frame_of_tick(tick), static_cast<Real>(tick) * kDt);
    const InjectionCounters& after = hc.injection();
    if (after.frames_dropped > before.frames_dropped) dropped.push_back(tick);
    if (after.can_refused > before.can_refused) refused.push_back(tick);
    if (after.delayed_ticks > before.delayed_ticks) delayed.push_back(tick);
    if (after.operator_rearms > before.operator_rearms) rearmed.push_back(tick);
    if (after.clock_jumps > before.clock_jumps) {
      EXPECT_EQ(tick, 11);
    }
  }
  EXPECT_EQ(dropped, (std::vector<int>{11, 12}));
  EXPECT_EQ(refused, (std::vector<int>{11, 12}));
  EXPECT_EQ(delayed, (std::vector<int>{11, 12}));
  EXPECT_EQ(hc.injection().clock_jumps, 1u);
  // Each re-arm frame (counters 1 and 2) reached the task: a new command each, with nothing to
  // lift (the navigator is unloaded here).
  EXPECT_EQ(rearmed, (std::vector<int>{11, 12}));
  EXPECT_EQ(hc.task().command_counters().accepted, 2u);
  EXPECT_EQ(hc.task().counters().rearms_refused, 2u);

  // delay_s = dt: each tick of the window overruns, a streak of 3 reports OverrunStreak.
  FaultPlan late;
  late.tick_delays.push_back({0.3, 0.3, kDt});
  HalController hl(*path, NavigatorParams{}, kDt, false, late);
  for (int tick = 0; tick < 30; ++tick) hl.step(frame_of_tick(tick), static_cast<Real>(tick) * kDt);
  EXPECT_GE(hl.task().counters().overrun_faults, 1u);
}

namespace {

// Experiment 3 (the corridor, 2 dof) pushed 2.6 s into its ground servo (94.4 s .. 103.9 s,
// 1.9 m from the goal), the run not stopped by a long fault.
constexpr Real kGroundBumpS = 97.0;

Scenario exp3_bumped(Real back_m, Real yaw_rad) {
  Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/exp3_corridor_2dof.json");
  sc.sim.fault_stop_ticks = 100000;
  RobotBump bump;
  bump.at_s = kGroundBumpS;
  bump.displacement(2) = -back_m;  // along the optical axis: back
  bump.displacement(4) = yaw_rad;  // about the camera's y: a turn of the base
  sc.faults.robot_bumps.push_back(bump);
  return sc;
}

// The camera's distance to psi_N's in the ground plane: the base's, base_offset_m = 0 in exp3.
Real true_goal_distance(const Scenario& sc, const TickRecord& k) {
  const Vec3 d = k.pose.t - sc.key_poses.back().t;
  return std::sqrt(d.x() * d.x() + d.y() * d.y());
}

}  // namespace

// A push small enough for the track continuity check (0.045 rad of yaw) but outside the
// ground pose filter's heading gate (narrowed here to 0.02 rad): the measurements disagree
// with the estimate predicted by the commands, and after final_pose_reset_ticks of them the
// estimate restarts from the measurement. NavStatus::final_pose_restarts and the run summary
// count it; with the restart off nothing is counted. Both runs converge.
TEST(RobotBump, AGroundPushOutsideThePoseGateRestartsTheEstimateAndIsCounted) {
  for (const Count reset_ticks : {5, 0}) {
    Scenario sc = exp3_bumped(0, 0.045);
    sc.nav.final_pose_gate_rad = 0.02;
    sc.nav.final_pose_reset_ticks = reset_ticks;
    const RunResult r = run_quietly(sc);
    const RunSummary& S = r.summary;
    int bump_tick = -1, restart_tick = -1;
    bool faulted = false;
    for (const TickRecord& k : r.ticks) {
      if (bump_tick < 0 && k.t >= kGroundBumpS - 1e-9) bump_tick = k.tick;
      if (restart_tick < 0 && k.status.final_pose_restarts > 0) restart_tick = k.tick;
      faulted = faulted || (k.t >= kGroundBumpS - 1e-9 && k.status.state == NavState::Fault);
    }
    std::printf("[fault] ground push, reset_ticks %d: converged %d in %d ticks, %.2g mm; restarts %d, "
                "the first %d ticks after the push\n",
                static_cast<int>(reset_ticks), S.converged, S.iterations, S.final_translation_error_m * 1e3,
                S.final_pose_restarts, restart_tick - bump_tick);
    EXPECT_FALSE(faulted) << "the push was meant to pass the track continuity check";
    EXPECT_TRUE(S.converged) << to_string(S.final_state) << " / " << to_string(S.final_fault);
    EXPECT_LT(S.final_translation_error_m, 0.01);
    if (reset_ticks > 0) {
      EXPECT_EQ(S.final_pose_restarts, 1);
      // The push's tick is the first measurement outside the gate: the fifth restarts.
      EXPECT_EQ(restart_tick - bump_tick, reset_ticks - 1);
      EXPECT_EQ(r.ticks.back().status.final_pose_restarts, 1u);
    } else {
      EXPECT_EQ(S.final_pose_restarts, 0);
      EXPECT_EQ(restart_tick, -1);
    }
  }
}

// Pushed hard in its ground servo (0.3 m back and 0.12 rad): a TrackJump, held; the operator's
// re-arm 2 s later lifts it, and the pose estimate starts again from the first measurement
// after it. (Before, the estimate, predicted by zero commands, still held the pose before the
// push: the law steered by a pose 0.1 m and 0.1 rad off until the gate restarted it.) The run
// converges, with no restart counted.
TEST(RobotBump, TheRearmAfterAGroundPushStartsThePoseEstimateAgain) {
  Scenario sc = exp3_bumped(0.3, 0.12);
  sc.faults.operator_rearms_s.push_back(kGroundBumpS + 2);
  const RunResult r = run_quietly(sc);
  const RunSummary& S = r.summary;
  FaultReason first = FaultReason::None;
  // final_distance is in d_plane units (exp3: 4 m for a plane ~1.35x nearer): the estimate's
  // scale against the true distance, the last tick before the push and the first moving again.
  Real scale_before = -1, scale_after = -1;
  for (const TickRecord& k : r.ticks) {
    const bool servo = k.status.state == NavState::FinalServo;
    if (k.t < kGroundBumpS && servo) scale_before = k.status.final_distance / true_goal_distance(sc, k);
    if (k.t >= kGroundBumpS && first == FaultReason::None && k.status.state == NavState::Fault) first = k.status.fault;
    if (k.t >= kGroundBumpS + 2 && servo && scale_after < 0)
      scale_after = k.status.final_distance / true_goal_distance(sc, k);
  }
  std::printf("[fault] ground push 0.3 m / 0.12 rad, re-armed: converged %d in %d ticks, %.2g mm; first fault %s; "
              "estimated / true distance %.4f before the push, %.4f at the first tick moving again; restarts %d\n",
              S.converged, S.iterations, S.final_translation_error_m * 1e3, to_string(first), scale_before,
              scale_after, S.final_pose_restarts);
  EXPECT_EQ(first, FaultReason::TrackJump);
  EXPECT_TRUE(S.converged) << to_string(S.final_state) << " / " << to_string(S.final_fault);
  EXPECT_LT(S.final_translation_error_m, 0.01);
  ASSERT_GT(scale_before, 0);
  ASSERT_GT(scale_after, 0) << "the ground servo never resumed";
  EXPECT_NEAR(scale_after / scale_before, 1, 0.02);
  EXPECT_EQ(S.final_pose_restarts, 0);
}
