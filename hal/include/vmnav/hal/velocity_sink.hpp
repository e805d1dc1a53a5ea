// vmnav/hal/velocity_sink.hpp -- where each tick's velocity and status go (CAN frames on a
// robot, the simulated robot in the host simulation).
#pragma once

#include <cstdint>

#include "vmnav/core/types.hpp"
#include "vmnav/hal/clock.hpp"
#include "vmnav/wire/wire_format.hpp"

namespace vmnav::hal {

enum class SinkResult : std::uint8_t {
  Ok = 0,          ///< the whole tick (velocity + status) went out
  WouldBlock,      ///< the transport queue was full: the rest of this tick dropped, counted
  DeadlineMissed,  ///< the tick's deadline passed: the rest of this tick dropped, counted
  BusOff,          ///< the bus is off: nothing more sent this tick
  Down,            ///< the transport is down
  Error,           ///< any other transport failure
  InvalidConfig,   ///< the sink's configuration is invalid: nothing sent
};

const char* to_string(SinkResult r);

/// Called exactly once per tick, zero velocity included (the output is a heartbeat).
class VelocitySink {
 public:
  /// v: the navigator's camera twist. forced: OutputGuard::None, or a reason to send zero
  /// (NoInput, Stopped). The sink applies the wire guard (NaN / out of range -> zero).
  virtual SinkResult write(const Vec6& v, const wire::StatusReport& report,
                           wire::OutputGuard forced, Nanoseconds deadline) = 0;

 protected:
  ~VelocitySink() = default;
};

}  // namespace vmnav::hal
