#include "vmnav/hal/linux/signal_watchdog.hpp"

#include <csignal>
#include <cstring>
#include <ctime>

#include <cerrno>

namespace vmnav::hal::linux_impl {
namespace {

itimerspec one_shot(Nanoseconds timeout) {
  itimerspec spec{};
  spec.it_value.tv_sec = static_cast<time_t>(timeout / kNanosecondsPerSecond);
  spec.it_value.tv_nsec = static_cast<long>(timeout % kNanosecondsPerSecond);
  return spec;
}

}  // namespace

SignalWatchdog::~SignalWatchdog() { stop(); }

WatchdogResult SignalWatchdog::start(Nanoseconds timeout) {
  if (timeout <= 0) return WatchdogResult::InvalidArgument;
  stop();
  sigevent ev{};
  ev.sigev_notify = SIGEV_SIGNAL;
  ev.sigev_signo = SIGALRM;
  timer_t id{};
  if (timer_create(CLOCK_MONOTONIC, &ev, &id) != 0) {
    message_ = std::string("timer_create failed: ") + std::strerror(errno);
    return WatchdogResult::Error;
  }
  timer_ = id;
  timeout_ = timeout;
  armed_ = true;
  return kick();
}

WatchdogResult SignalWatchdog::kick() {
  if (!armed_) return WatchdogResult::NotStarted;
  const itimerspec spec = one_shot(timeout_);
  if (timer_settime(static_cast<timer_t>(timer_), 0, &spec, nullptr) != 0) {
    message_ = std::string("timer_settime failed: ") + std::strerror(errno);
    return WatchdogResult::Error;
  }
  return WatchdogResult::Ok;
}

WatchdogResult SignalWatchdog::stop() {
  if (!armed_) return WatchdogResult::NotStarted;
  timer_delete(static_cast<timer_t>(timer_));
  timer_ = nullptr;
  armed_ = false;
  return WatchdogResult::Ok;
}

}  // namespace vmnav::hal::linux_impl
