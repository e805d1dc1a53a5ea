#include "vmnav/hal/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace vmnav::hal::linux_impl {

Nanoseconds MonotonicClock::now() {
  timespec ts{};
  const bool read = clock_gettime(clock_id_, &ts) == 0;
  const Nanoseconds t = static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
  if (!read || t < last_) {
    // No usable time: hold the last one rather than jump to 0 (a schedule computed from 0
    // would release every tick at once), and count it so the exit report says so.
    if (read_failures_ != UINT32_MAX) ++read_failures_;
    return last_;
  }
  last_ = t;
  return t;
}

SleepResult MonotonicClock::sleep_until(Nanoseconds wake_at) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wake_at / kNanosecondsPerSecond);
  ts.tv_nsec = static_cast<long>(wake_at % kNanosecondsPerSecond);
  // clock_nanosleep returns the error number (it does not set errno).
  const int rc = clock_nanosleep(clock_id_, TIMER_ABSTIME, &ts, nullptr);
  if (rc == 0) return SleepResult::Ok;
  if (rc == EINTR) return SleepResult::Interrupted;
  return SleepResult::Error;
}

}  // namespace vmnav::hal::linux_impl
