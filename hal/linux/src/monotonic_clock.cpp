#include "vmnav/hal/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace vmnav::hal::linux_impl {

Nanoseconds MonotonicClock::now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

SleepResult MonotonicClock::sleep_until(Nanoseconds wake_at) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wake_at / kNanosecondsPerSecond);
  ts.tv_nsec = static_cast<long>(wake_at % kNanosecondsPerSecond);
  // clock_nanosleep returns the error number (it does not set errno).
  const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  if (rc == 0) return SleepResult::Ok;
  if (rc == EINTR) return SleepResult::Interrupted;
  return SleepResult::Error;
}

}  // namespace vmnav::hal::linux_impl
