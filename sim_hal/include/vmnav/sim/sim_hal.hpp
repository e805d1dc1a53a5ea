// vmnav/sim/sim_hal.hpp -- the host simulation's implementations of the hal/ interfaces, so
// that the controller's tick (hal::NavigationTask, the same as vmnav-fw's) runs unchanged in
// the simulation: the camera is a FeatureSource, the bus a CanPort, time a Clock. The
// simulated robot consumes the velocity through the reference receiver
// (wire::CommandReceiver), as a motor controller would.
//
// Lockstep (ArduPilot SITL / PX4 style): the simulation owns time. SimClock::now() is the
// simulation's time and sleep_until() returns at once after moving it forward: there is no
// wall clock anywhere, so the run is deterministic and as fast as the host allows.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>

#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/can_velocity_sink.hpp"
#include "vmnav/hal/clock.hpp"
#include "vmnav/hal/feature_source.hpp"
#include "vmnav/hal/navigation_task.hpp"
#include "vmnav/sim/fault_injection.hpp"
#include "vmnav/sim/controller.hpp"
#include "vmnav/wire/command_receiver.hpp"

namespace vmnav::sim {

hal::Nanoseconds to_nanoseconds(Real seconds);

/// The simulation's time.
class SimClock final : public hal::Clock {
 public:
  hal::Nanoseconds now() override { return now_; }
  /// Lockstep: time jumps to wake_at (never backwards). Always Ok.
  hal::SleepResult sleep_until(hal::Nanoseconds wake_at) override;
  void set(hal::Nanoseconds t) { now_ = t > now_ ? t : now_; }

 private:
  hal::Nanoseconds now_{0};
};

/// The simulated camera + tracker output: publish() a frame, the next poll() returns it once.
class SimCamera final : public hal::FeatureSource {
 public:
  void publish(const TrackedFrame& frame, hal::Nanoseconds capture_time);
  hal::FeatureResult poll(TrackedFrame& frame, hal::Nanoseconds& capture_time) override;

 private:
  TrackedFrame frame_{};
  hal::Nanoseconds capture_time_{0};
  bool pending_{false};
};

/// The way back to the simulated tracker: keeps the predictions of the last step the task
/// published (a copy: fixed-size, no heap) and counts the view requests. The simulation's
/// tracker takes its new tracks from these, as a real tracker from vmnav-fw's datagrams.
class SimPredictionSink final : public hal::PredictionSink {
 public:
  hal::PredictionResult publish(const Predictions& predictions, hal::Nanoseconds capture_time) override;
  hal::PredictionResult request_view(const hal::ViewRequest& request) override;
  /// The last step's predictions (empty before the first); valid until the next publish().
  Predictions last() const { return Predictions{points_, count_, dropped_}; }
  std::uint64_t published() const { return published_; }
  std::uint64_t view_requests() const { return view_requests_; }

 private:
  PredictedPoint points_[kMaxPredictedPoints]{};
  Count count_{0};
  Count dropped_{0};
  std::uint64_t published_{0};
  std::uint64_t view_requests_{0};
};

/// A CAN bus in memory between the controller and the robot: frames are delivered in order
/// with the sender's clock as receive time. Fault knobs: `down` (every call reports Down),
/// `bus_off`, a bounded queue (WouldBlock when full).
class SimCanBus final : public hal::CanPort {
 public:
  explicit SimCanBus(hal::Clock& clock, std::size_t capacity = 64) : clock_(clock), capacity_(capacity) {}
  hal::CanSendResult send(const hal::CanFrame& frame, hal::Nanoseconds deadline) override;
  hal::CanReceiveResult receive(hal::CanFrame& frame, hal::Nanoseconds& rx_time) override;
  hal::CanBusState bus_state() const override;
  const hal::CanPortCounters& counters() const override { return counters_; }
  bool down{false};
  bool bus_off{false};

 private:
  hal::Clock& clock_;
  std::size_t capacity_;
  std::deque<std::pair<hal::CanFrame, hal::Nanoseconds>> queue_;
  hal::CanPortCounters counters_{};
};

/// The qualitative navigator behind the whole hardware path: camera -> NavigationTask
/// (navigator) -> CanVelocitySink (wire format) -> SimCanBus -> CommandReceiver -> the twist
/// the robot applies. step() is one tick at time t; its NavOutput carries the navigator's
/// status and, as v, the twist the receiver outputs (what the wheels get).
class HalController final : public Controller {
 public:
  /// Throws ScenarioError if the path does not load and must_load, or the wire
  /// configuration is invalid. `faults`: the failures injected between camera, controller
  /// and bus (fault_injection.hpp); empty: the hardware works.
  HalController(const ImagePath& path, const NavigatorParams& params, Real dt, bool must_load = true,
                const FaultPlan& faults = FaultPlan{});
  const char* name() const override { return "qualitative"; }
  NavOutput step(const TrackedFrame& frame, Real t) override;
  /// What the task published to the tracker's side for the last step (SimPredictionSink).
  Predictions predictions() const override { return predictions_.last(); }
  const SimPredictionSink& prediction_sink() const { return predictions_; }

  const hal::NavigationTask& task() const { return *task_; }
  const wire::CommandReceiver& receiver() const { return receiver_; }
  const Vec6& commanded() const { return commanded_; }  ///< the navigator's own twist
  SimCanBus& bus() { return bus_; }
  const InjectionCounters& injection() const { return injection_; }

 private:
  std::unique_ptr<Navigator> nav_;
  SimClock clock_;
  SimCamera camera_;
  SimCanBus bus_{clock_};
  FaultPlan faults_;
  InjectionCounters injection_{};
  std::unique_ptr<FaultyFeatureSource> source_;
  std::unique_ptr<FaultyCanPort> port_;
  Real clock_offset_s_{0};           ///< the controller's clock minus the simulation's (jumps)
  std::size_t next_jump_{0};
  std::size_t next_rearm_{0};
  std::uint64_t overruns_{0};
  std::unique_ptr<hal::CanVelocitySink> sink_;
  SimPredictionSink predictions_;
  std::unique_ptr<hal::NavigationTask> task_;
  wire::CommandReceiver receiver_;
  hal::Nanoseconds period_{0};
  std::uint64_t tick_{0};
  Vec6 commanded_{Vec6::Zero()};
};

}  // namespace vmnav::sim
