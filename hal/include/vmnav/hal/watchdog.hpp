// vmnav/hal/watchdog.hpp -- a watchdog the executive kicks every tick; if the loop stops
// kicking for longer than the timeout, the implementation takes the process (or board)
// down, so the bus goes silent and the motor controller's deadman stops the robot.
#pragma once

#include <cstdint>

#include "vmnav/hal/clock.hpp"

namespace vmnav::hal {

enum class WatchdogResult : std::uint8_t {
  Ok = 0,
  InvalidArgument,  ///< timeout <= 0
  NotStarted,       ///< kick() / stop() before start()
  Error,            ///< the platform refused (the message says why)
};

const char* to_string(WatchdogResult r);

class Watchdog {
 public:
  /// Arms the watchdog: it fires `timeout` [ns] after the last start() or kick().
  virtual WatchdogResult start(Nanoseconds timeout) = 0;
  virtual WatchdogResult kick() = 0;
  /// Disarms (clean shutdown).
  virtual WatchdogResult stop() = 0;

 protected:
  ~Watchdog() = default;
};

}  // namespace vmnav::hal
