// vmnav/hal/linux/monotonic_clock.hpp -- Clock on CLOCK_MONOTONIC; sleeps with
// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): an absolute wake time, so a late tick
// does not push the schedule.
#pragma once

#include "vmnav/hal/clock.hpp"

namespace vmnav::hal::linux_impl {

class MonotonicClock final : public Clock {
 public:
  Nanoseconds now() override;
  /// Ok after the absolute time; Interrupted on EINTR (a signal); Error otherwise.
  SleepResult sleep_until(Nanoseconds wake_at) override;
};

}  // namespace vmnav::hal::linux_impl
