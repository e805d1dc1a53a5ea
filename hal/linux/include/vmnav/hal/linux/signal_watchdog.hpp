// vmnav/hal/linux/signal_watchdog.hpp -- Watchdog on a POSIX CLOCK_MONOTONIC timer that
// raises SIGALRM when it expires. SIGALRM keeps its default action (terminate), so a
// stalled loop ends the process: the bus goes silent and the receiver's deadman stops the
// robot. The program must not handle or block SIGALRM.
#pragma once

#include <string>

#include "vmnav/hal/watchdog.hpp"

namespace vmnav::hal::linux_impl {

class SignalWatchdog final : public Watchdog {
 public:
  ~SignalWatchdog();
  /// Error when timer_create / timer_settime fails (message() says why).
  WatchdogResult start(Nanoseconds timeout) override;
  WatchdogResult kick() override;
  WatchdogResult stop() override;
  const std::string& message() const { return message_; }

 private:
  void* timer_{nullptr};  // timer_t, kept opaque to keep <time.h> out of the header
  bool armed_{false};
  Nanoseconds timeout_{0};
  std::string message_;
};

}  // namespace vmnav::hal::linux_impl
