// vmnav/hal/linux/monotonic_clock.hpp -- Clock on CLOCK_MONOTONIC; sleeps with
// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): an absolute wake time, so a late tick
// does not push the schedule.
#pragma once

#include <cstdint>
#include <ctime>

#include "vmnav/hal/clock.hpp"

namespace vmnav::hal::linux_impl {

class MonotonicClock final : public Clock {
 public:
  /// `clock_id` is CLOCK_MONOTONIC in use; a test passes one the kernel rejects.
  explicit MonotonicClock(clockid_t clock_id = CLOCK_MONOTONIC) : clock_id_(clock_id) {}

  /// The clock's time [ns]. Never goes backwards, as Clock promises: a failed
  /// clock_gettime (or a reading before the last one) returns the last good reading (0
  /// before the first) and counts in read_failures().
  Nanoseconds now() override;
  /// Ok after the absolute time; Interrupted on EINTR (a signal); Error otherwise (also
  /// for a clock that cannot be read: the executive stops on it).
  SleepResult sleep_until(Nanoseconds wake_at) override;

  /// now() calls that could not read the clock and returned the held time instead.
  std::uint32_t read_failures() const { return read_failures_; }

 private:
  clockid_t clock_id_;
  Nanoseconds last_{0};
  std::uint32_t read_failures_{0};
};

}  // namespace vmnav::hal::linux_impl
