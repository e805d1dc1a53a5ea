// vmnav/hal/can_velocity_sink.hpp -- the velocity sink of the real robot: each tick's twist
// and status encoded in the wire format (vmnav/wire/wire_format.hpp) and sent on a CanPort.
// Portable, no heap.
#pragma once

#include <cstdint>

#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/velocity_sink.hpp"
#include "vmnav/wire/wire_format.hpp"

namespace vmnav::hal {

struct CanSinkCounters {
  std::uint64_t ticks{0};            ///< write() calls
  std::uint64_t complete_ticks{0};   ///< ticks whose three frames were all queued
  std::uint64_t incomplete_ticks{0}; ///< ticks cut short by a send failure
  // Ticks sent as zero by the guard, by reason:
  std::uint64_t guard_non_finite{0};   ///< the navigator's twist had a NaN or Inf
  std::uint64_t guard_out_of_range{0}; ///< a component beyond max_linear / max_angular
  std::uint64_t guard_no_input{0};     ///< forced: no feature frame for too long
  std::uint64_t guard_stopped{0};      ///< forced: the program is stopping
  /// Ticks sent as zero by the guard, any reason.
  std::uint64_t guarded_ticks() const {
    return guard_non_finite + guard_out_of_range + guard_no_input + guard_stopped;
  }
};

class CanVelocitySink final : public VelocitySink {
 public:
  /// The port must outlive the sink. Check validate(config) first: an invalid config makes
  /// every write() return InvalidConfig.
  CanVelocitySink(CanPort& port, const wire::WireConfig& config) : port_(port) {
    encoder_.configure(config);
  }

  /// Encodes (guard included) and sends linear, angular, status in that order with the same
  /// counter; stops at the first failed send (the receiver drops the incomplete tick: a
  /// lone half never becomes a command) and returns its result. The counter advances every
  /// call, so the receiver sees a lost tick as a counter gap. Quantization with error
  /// feedback when config.error_feedback (wire::TickEncoder).
  SinkResult write(const Vec6& v, const wire::StatusReport& report, wire::OutputGuard forced,
                   Nanoseconds deadline) override;

  /// The frames of the last write() (what was, or would have been, sent).
  const wire::TickFrames& last() const { return last_; }
  const CanSinkCounters& counters() const { return counters_; }
  std::uint8_t next_counter() const { return encoder_.next_counter(); }

 private:
  CanPort& port_;
  wire::TickEncoder encoder_{};
  wire::TickFrames last_{};
  CanSinkCounters counters_{};
};

}  // namespace vmnav::hal
