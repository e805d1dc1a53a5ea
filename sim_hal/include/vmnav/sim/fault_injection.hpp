// vmnav/sim/fault_injection.hpp -- failures of the hardware the simulation stands in for
// (issue 7), as knobs of the scenario file ("faults", docs/scenario-format.md):
//   - the feature source and the CAN port, each with windows of a failure type named as PX4's
//     `failure` command names them: ok, off, stuck, garbage, wrong, slow, delayed, intermittent
//     (and bus_off for the CAN port);
//   - tick delays (the controller's tick starts late: overruns, missed send deadlines);
//   - clock jumps (the controller's clock steps forward or back);
//   - robot bumps (the robot displaced at once: pushed, or moved by hand while stopped) and the
//     operator's re-arm command frames (wire/operator_command.hpp) that lift what they cause.
// They act in HalController (sim_hal.hpp), i.e. on the real NavigationTask, wire format and
// reference receiver. Seeded: the same scenario gives the same run.
#pragma once

#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/clock.hpp"
#include "vmnav/hal/feature_source.hpp"
#include "vmnav/wire/wire_format.hpp"

namespace vmnav::sim {

enum class FailureType : std::uint8_t {
  Ok = 0,        ///< no failure (a window that does nothing: the reference)
  Off,           ///< nothing: no frames / every send refused as interface down
  Stuck,         ///< the last value before the window, again and again (new time stamps)
  Garbage,       ///< random content (frames: random ids and pixels; CAN: random bytes)
  Wrong,         ///< plausible but wrong (frames: every id moved to the next point;
                 ///< CAN: each frame sent under the next frame's id)
  Slow,          ///< one item per `period_s` gets through (a slow camera, a saturated bus)
  Delayed,       ///< everything arrives `delay_s` late, in order
  Intermittent,  ///< each item lost with probability `rate`
  BusOff,        ///< CAN port only: the controller is bus-off (sends refused as BusOff)
};

/// Seconds -> nanoseconds, rounded to the nearest (saturated beyond the int64 range, about
/// 292 years). Every time decision of the injectors is taken on such integers: tick * dt in
/// floating point lands a hair below the boundary (11 * 0.03 = 0.32999999999999996 < 0.33)
/// and a window would start one tick late.
hal::Nanoseconds seconds_to_ns(Real seconds);

/// The window [start, start + duration) in nanoseconds, each rounded by seconds_to_ns();
/// duration 0 (or less): until the end. A tick is in it when its time (tick * dt, rounded to
/// the nanosecond) is: with dt 0.03, start 0.33 and duration 0.06, ticks 11 and 12.
bool in_window(hal::Nanoseconds t, Real start_s, Real duration_s);

const char* to_string(FailureType t);
/// "ok", "off", ... "bus_off" -> type; false if unknown.
bool failure_type_from_string(const char* name, FailureType& out);

struct FailureWindow {
  FailureType type{FailureType::Ok};
  Real start_s{0};       ///< simulation time the failure starts [s]
  Real duration_s{0};    ///< 0: until the end of the run [s]
  Real rate{0.5};        ///< Intermittent: probability an item is lost [0, 1]
  Real delay_s{0.2};     ///< Delayed: latency [s]
  Real period_s{0.2};    ///< Slow: one item per this period [s]
  bool active_ns(hal::Nanoseconds t) const { return in_window(t, start_s, duration_s); }
  bool active(Real t) const { return active_ns(seconds_to_ns(t)); }
};

struct TickDelay {
  Real start_s{0}, duration_s{0};  ///< window (duration 0: until the end)
  Real delay_s{0};                 ///< every tick in the window starts this late [s]
  bool active_ns(hal::Nanoseconds t) const { return in_window(t, start_s, duration_s); }
  bool active(Real t) const { return active_ns(seconds_to_ns(t)); }
};

struct ClockJump {
  Real at_s{0};    ///< simulation time of the jump [s]: the first tick at or after it (ns)
  Real jump_s{0};  ///< the controller's clock steps by this (negative: back) [s]
};

struct RobotBump {
  Real at_s{0};  ///< simulation time: before the frame of the first tick at or after it [s]
  /// The displacement (translation [m], rotation vector [rad], in the current camera frame;
  /// scenario keys translation_m, rotation_rad), applied by the robot model as the twist
  /// displacement / dt over one dt, on top of the commands: what its degrees of freedom make
  /// of it (a ground robot cannot be lifted).
  Vec6 displacement{Vec6::Zero()};
};

struct FaultPlan {
  std::vector<FailureWindow> feature_source;
  std::vector<FailureWindow> can_port;
  std::vector<TickDelay> tick_delays;
  std::vector<ClockJump> clock_jumps;
  std::vector<RobotBump> robot_bumps;
  /// Times [s] the operator sends a Rearm command frame (counter 1, 2, ...) to the controller:
  /// taken by the navigation task at the first tick at or after each.
  std::vector<Real> operator_rearms_s;
  std::uint64_t seed{7};
  bool empty() const {
    return feature_source.empty() && can_port.empty() && tick_delays.empty() && clock_jumps.empty() &&
           robot_bumps.empty() && operator_rearms_s.empty();
  }
};

/// The first window of `windows` active at t [ns] (nullptr if none).
const FailureWindow* active_window_ns(const std::vector<FailureWindow>& windows, hal::Nanoseconds t);

struct InjectionCounters {
  std::uint64_t frames_in{0};        ///< frames the camera produced
  std::uint64_t frames_dropped{0};   ///< not delivered (off, slow, intermittent)
  std::uint64_t frames_altered{0};   ///< delivered changed (stuck, garbage, wrong)
  std::uint64_t frames_delayed{0};
  std::uint64_t can_frames_lost{0};  ///< accepted by the port, never delivered (intermittent)
  std::uint64_t can_frames_altered{0};
  std::uint64_t can_refused{0};      ///< sends refused (off, bus_off, slow)
  std::uint64_t delayed_ticks{0};
  std::uint64_t clock_jumps{0};
  std::uint64_t operator_rearms{0};  ///< Rearm frames handed to the navigation task
};

/// A hal::FeatureSource in front of another one, failing as the plan's feature_source windows
/// say. set_time() before each poll(): the simulation's (true) time (decisions in whole ns).
class FaultyFeatureSource final : public hal::FeatureSource {
 public:
  FaultyFeatureSource(hal::FeatureSource& inner, const std::vector<FailureWindow>& windows, std::uint64_t seed,
                      InjectionCounters& counters)
      : inner_(inner), windows_(windows), rng_(seed), counters_(counters) {}
  void set_time_ns(hal::Nanoseconds t) { t_ = t; }
  void set_time(Real t) { set_time_ns(seconds_to_ns(t)); }
  hal::FeatureResult poll(TrackedFrame& frame, hal::Nanoseconds& capture_time) override;

 private:
  struct Pending {
    TrackedFrame frame;
    hal::Nanoseconds capture_time;
    hal::Nanoseconds deliver_at;
  };
  hal::FeatureSource& inner_;
  const std::vector<FailureWindow>& windows_;
  std::mt19937_64 rng_;
  InjectionCounters& counters_;
  hal::Nanoseconds t_{0};
  TrackedFrame last_good_{};
  bool has_last_good_{false};
  bool has_slow_delivery_{false};  ///< Slow: a frame was delivered (at last_slow_delivery_)
  hal::Nanoseconds last_slow_delivery_{0};
  std::deque<Pending> delayed_;
};

/// A hal::CanPort in front of another one (the simulated bus), failing as the plan's can_port
/// windows say. `ids` are the wire format's three ids (linear, angular, status): Stuck repeats
/// the last frame of each, Wrong sends each under the next one's id. set_time() before each tick.
class FaultyCanPort final : public hal::CanPort {
 public:
  FaultyCanPort(hal::CanPort& inner, const std::vector<FailureWindow>& windows, std::uint64_t seed,
                InjectionCounters& counters, const wire::WireConfig& ids = wire::WireConfig{})
      : inner_(inner), windows_(windows), rng_(seed), counters_(counters),
        ids_{ids.linear_id, ids.angular_id, ids.status_id} {}
  void set_time_ns(hal::Nanoseconds t);
  void set_time(Real t) { set_time_ns(seconds_to_ns(t)); }
  hal::CanSendResult send(const hal::CanFrame& frame, hal::Nanoseconds deadline) override;
  hal::CanReceiveResult receive(hal::CanFrame& frame, hal::Nanoseconds& rx_time) override;
  hal::CanBusState bus_state() const override;
  const hal::CanPortCounters& counters() const override { return inner_.counters(); }

 private:
  struct Pending {
    hal::CanFrame frame;
    hal::Nanoseconds deadline;
    hal::Nanoseconds deliver_at;
  };
  hal::CanPort& inner_;
  const std::vector<FailureWindow>& windows_;
  std::mt19937_64 rng_;
  InjectionCounters& counters_;
  hal::Nanoseconds t_{0};
  /// 0, 1, 2 for the linear, angular and status ids; 3 for any other frame.
  std::uint32_t slot_of(std::uint32_t id) const;
  std::uint32_t ids_[3];
  hal::CanFrame stuck_[3]{};          ///< the last frame of each of the three ids before Stuck
  bool has_stuck_[3]{false, false, false};
  bool has_slow_send_{false};  ///< Slow: a frame was sent (at last_slow_send_)
  hal::Nanoseconds last_slow_send_{0};
  std::deque<Pending> delayed_;
};

}  // namespace vmnav::sim
