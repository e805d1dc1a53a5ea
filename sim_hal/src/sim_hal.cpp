// The simulation's hal/ implementations. See sim_hal.hpp.
#include "vmnav/sim/sim_hal.hpp"

#include <cmath>
#include <string>

namespace vmnav::sim {

// One rounding rule for the clock and the fault windows (fault_injection.hpp).
hal::Nanoseconds to_nanoseconds(Real seconds) { return seconds_to_ns(seconds); }

hal::SleepResult SimClock::sleep_until(hal::Nanoseconds wake_at) {
  set(wake_at);
  return hal::SleepResult::Ok;
}

void SimCamera::publish(const TrackedFrame& frame, hal::Nanoseconds capture_time) {
  frame_ = frame;
  capture_time_ = capture_time;
  pending_ = true;
}

hal::FeatureResult SimCamera::poll(TrackedFrame& frame, hal::Nanoseconds& capture_time) {
  if (!pending_) return hal::FeatureResult::NoNewFrame;
  frame = frame_;
  capture_time = capture_time_;
  pending_ = false;
  return hal::FeatureResult::NewFrame;
}

hal::CanSendResult SimCanBus::send(const hal::CanFrame& frame, hal::Nanoseconds deadline) {
  if (down) {
    ++counters_.rejected_down;
    return hal::CanSendResult::Down;
  }
  if (bus_off) {
    ++counters_.rejected_bus_off;
    return hal::CanSendResult::BusOff;
  }
  const hal::Nanoseconds now = clock_.now();
  if (now > deadline) {
    ++counters_.deadline_missed;
    return hal::CanSendResult::DeadlineMissed;
  }
  if (queue_.size() >= capacity_) {
    ++counters_.would_block;
    return hal::CanSendResult::WouldBlock;
  }
  queue_.emplace_back(frame, now);
  ++counters_.sent;
  return hal::CanSendResult::Ok;
}

hal::CanReceiveResult SimCanBus::receive(hal::CanFrame& frame, hal::Nanoseconds& rx_time) {
  if (down) return hal::CanReceiveResult::Down;
  if (queue_.empty()) return hal::CanReceiveResult::Empty;
  frame = queue_.front().first;
  rx_time = queue_.front().second;
  queue_.pop_front();
  ++counters_.received;
  return hal::CanReceiveResult::Ok;
}

hal::PredictionResult SimPredictionSink::publish(const Predictions& predictions, hal::Nanoseconds) {
  const Count n = predictions.points == nullptr || predictions.count < 0 ? 0 : predictions.count;
  if (n > kMaxPredictedPoints) return hal::PredictionResult::Error;  // the navigator's own bound
  for (Count q = 0; q < n; ++q) points_[q] = predictions.points[q];
  count_ = n;
  dropped_ = predictions.dropped;
  ++published_;
  return hal::PredictionResult::Ok;
}

hal::PredictionResult SimPredictionSink::request_view(const hal::ViewRequest&) {
  ++view_requests_;
  return hal::PredictionResult::Ok;
}

hal::CanBusState SimCanBus::bus_state() const {
  if (down) return hal::CanBusState::Down;
  return bus_off ? hal::CanBusState::BusOff : hal::CanBusState::ErrorActive;
}

HalController::HalController(const ImagePath& path, const NavigatorParams& params, Real dt, bool must_load,
                             const FaultPlan& faults)
    : nav_(std::make_unique<Navigator>()), faults_(faults), period_(to_nanoseconds(dt)) {
  const Status s = nav_->load(&path, params);
  if (s != Status::Ok && must_load) throw ScenarioError(load_failure(s, params));
  wire::WireConfig wc;
  // The camera and the bus behind their failure injectors (pass-through without windows).
  source_ = std::make_unique<FaultyFeatureSource>(camera_, faults_.feature_source, faults_.seed, injection_);
  port_ = std::make_unique<FaultyCanPort>(bus_, faults_.can_port, faults_.seed ^ 0xC0FFEEull, injection_, wc);
  sink_ = std::make_unique<hal::CanVelocitySink>(*port_, wc);
  hal::NavigationTaskConfig tc;
  tc.command_input = true;  // the operator's command frame, as vmnav-fw's default
  task_ = std::make_unique<hal::NavigationTask>(*nav_, *source_, *sink_, tc, &predictions_);
  wire::ReceiverConfig rc;
  rc.wire = wc;
  // The deadman: a few ticks of the simulation's rate (a real motor controller: 100 ms).
  rc.deadman_ns = 3 * period_ > rc.deadman_ns ? 3 * period_ : rc.deadman_ns;
  rc.pair_window_ns = period_;
  rc.resync_commands = 1;  // the stream starts at tick 0: no start-up latch to wait out
  if (receiver_.configure(rc) != wire::WireStatus::Ok)
    throw ScenarioError("HalController: invalid wire / receiver configuration");
}

NavOutput HalController::step(const TrackedFrame& frame, Real t) {
  // Every fault decision on the tick's time in whole nanoseconds (fault_injection.hpp:
  // tick * dt in floating point can fall just short of a window's start).
  const hal::Nanoseconds now = to_nanoseconds(t);
  // Clock jumps: the controller's clock (the camera's stamps, the release times) steps; the
  // robot's receiver keeps the simulation's time.
  while (next_jump_ < faults_.clock_jumps.size() && to_nanoseconds(faults_.clock_jumps[next_jump_].at_s) <= now) {
    clock_offset_s_ += faults_.clock_jumps[next_jump_].jump_s;
    ++next_jump_;
    ++injection_.clock_jumps;
  }
  // The operator's re-arm: a command frame received before this tick's read (counter k + 1).
  while (next_rearm_ < faults_.operator_rearms_s.size() &&
         to_nanoseconds(faults_.operator_rearms_s[next_rearm_]) <= now) {
    hal::CanFrame cmd;
    const auto counter = static_cast<std::uint8_t>(next_rearm_ + 1);
    if (wire::encode_command_frame(wire::kDefaultCommandId, counter, wire::OperatorCommand::Rearm, cmd) ==
        wire::WireStatus::Ok)
      (void)task_->on_can_frame(cmd, to_nanoseconds(t + clock_offset_s_));
    ++next_rearm_;
    ++injection_.operator_rearms;
  }
  // Tick delays: this tick starts late (the frame was taken on time).
  Real delay = 0;
  for (const TickDelay& d : faults_.tick_delays)
    if (d.active_ns(now) && d.delay_s > delay) delay = d.delay_s;
  if (delay > 0) ++injection_.delayed_ticks;
  const hal::Nanoseconds release = to_nanoseconds(t + clock_offset_s_);
  clock_.set(release);
  camera_.publish(frame, release);
  source_->set_time_ns(now);
  port_->set_time_ns(now);
  hal::TickContext ctx;
  ctx.tick = tick_++;
  ctx.release = release;
  ctx.wake = release + to_nanoseconds(delay);
  ctx.period = period_;
  ctx.overrun_ticks = overruns_;
  clock_.set(ctx.wake);
  // read -> update -> write, as the executive runs it on the robot.
  task_->read(ctx);
  task_->update(ctx);
  task_->write(ctx);
  // The executive's rule: a tick still running at the next release is an overrun.
  if (to_nanoseconds(delay) >= period_) ++overruns_;  // in ns: as the executive compares
  // The robot's side of the bus: every frame through the reference receiver, on its own clock.
  hal::CanFrame f;
  hal::Nanoseconds rx = 0;
  while (bus_.receive(f, rx) == hal::CanReceiveResult::Ok) receiver_.on_frame(f, now);
  NavOutput out = task_->last_output();
  commanded_ = out.v;
  out.v = receiver_.update(now);
  return out;
}

}  // namespace vmnav::sim
