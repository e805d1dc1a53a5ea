// The simulation's hal/ implementations. See sim_hal.hpp.
#include "vmnav/sim/sim_hal.hpp"

#include <cmath>
#include <string>

namespace vmnav::sim {

hal::Nanoseconds to_nanoseconds(Real seconds) {
  return static_cast<hal::Nanoseconds>(std::llround(seconds * 1e9));
}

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

hal::CanBusState SimCanBus::bus_state() const {
  if (down) return hal::CanBusState::Down;
  return bus_off ? hal::CanBusState::BusOff : hal::CanBusState::ErrorActive;
}

HalController::HalController(const ImagePath& path, const NavigatorParams& params, Real dt, bool must_load)
    : nav_(std::make_unique<Navigator>()), period_(to_nanoseconds(dt)) {
  const Status s = nav_->load(&path, params);
  if (s != Status::Ok && must_load)
    throw ScenarioError(std::string("Navigator::load failed: ") + vmnav::to_string(s));
  wire::WireConfig wc;
  sink_ = std::make_unique<hal::CanVelocitySink>(bus_, wc);
  hal::NavigationTaskConfig tc;
  task_ = std::make_unique<hal::NavigationTask>(*nav_, camera_, *sink_, tc);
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
  const hal::Nanoseconds now = to_nanoseconds(t);
  clock_.set(now);
  camera_.publish(frame, now);
  hal::TickContext ctx;
  ctx.tick = tick_++;
  ctx.release = now;
  ctx.wake = now;
  ctx.period = period_;
  // read -> update -> write, as the executive runs it on the robot.
  task_->read(ctx);
  task_->update(ctx);
  task_->write(ctx);
  // The robot's side of the bus: every frame through the reference receiver.
  hal::CanFrame f;
  hal::Nanoseconds rx = 0;
  while (bus_.receive(f, rx) == hal::CanReceiveResult::Ok) receiver_.on_frame(f, rx);
  NavOutput out = task_->last_output();
  commanded_ = out.v;
  out.v = receiver_.update(now);
  return out;
}

}  // namespace vmnav::sim
