// vmnav/hal/clock.hpp -- the time source of the executive (monotonic, nanoseconds).
#pragma once

#include <cstdint>

namespace vmnav::hal {

/// Time and durations in nanoseconds of a monotonic clock (origin unspecified).
using Nanoseconds = std::int64_t;
constexpr Nanoseconds kNanosecondsPerSecond = 1000000000;

enum class SleepResult : std::uint8_t {
  Ok = 0,        ///< now() >= the requested time
  Interrupted,   ///< woken early (e.g. by a signal); now() may be before the requested time
  Error,         ///< the clock cannot sleep (the caller should stop)
};

/// A monotonic clock the executive sleeps on. Implementations: MonotonicClock (Linux,
/// CLOCK_MONOTONIC + clock_nanosleep TIMER_ABSTIME), board timers, fake clocks in tests.
class Clock {
 public:
  /// Current time [ns]. Never goes backwards.
  virtual Nanoseconds now() = 0;
  /// Sleeps until the absolute time `wake_at` [ns] (returns Ok at once if it has passed).
  /// Returns Ok, Interrupted or Error as described on SleepResult.
  virtual SleepResult sleep_until(Nanoseconds wake_at) = 0;

 protected:
  ~Clock() = default;
};

}  // namespace vmnav::hal
