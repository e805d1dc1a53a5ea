#include "vmnav/hal/executive.hpp"

namespace vmnav::hal {

const char* to_string(ExecutiveStatus s) {
  switch (s) {
    case ExecutiveStatus::StopRequested: return "stop requested";
    case ExecutiveStatus::TaskFinished: return "task finished";
    case ExecutiveStatus::TickLimit: return "tick limit reached";
    case ExecutiveStatus::InvalidPeriod: return "invalid period";
    case ExecutiveStatus::ClockError: return "clock error";
  }
  return "unknown";
}

ExecutiveStatus PeriodicExecutive::run(PeriodicTask& task, const ExecutiveConfig& config,
                                       TickObserver* observer) {
  stats_ = TickStatistics{};
  if (config.period <= 0) return ExecutiveStatus::InvalidPeriod;
  const Nanoseconds period = config.period;
  Nanoseconds release = clock_.now() + period;
  Nanoseconds previous_wake = 0;

  for (std::uint64_t tick = 0; config.max_ticks == 0 || tick < config.max_ticks; ++tick) {
    // Sleep to the absolute release time; a signal only shortens the sleep (retry), unless
    // it asked us to stop.
    for (;;) {
      if (stop_.load(std::memory_order_relaxed)) return ExecutiveStatus::StopRequested;
      const SleepResult s = clock_.sleep_until(release);
      if (s == SleepResult::Ok) break;
      if (s == SleepResult::Error) return ExecutiveStatus::ClockError;
    }
    TickContext ctx;
    ctx.tick = tick;
    ctx.release = release;
    ctx.wake = clock_.now();
    ctx.period = period;
    ctx.overrun_ticks = stats_.overrun_ticks;

    task.read(ctx);
    task.update(ctx);
    task.write(ctx);
    const Nanoseconds end = clock_.now();

    stats_.latency.record(ctx.wake - release);
    if (tick > 0) stats_.period.record(ctx.wake - previous_wake);
    stats_.execution.record(end - ctx.wake);
    ++stats_.ticks;
    previous_wake = ctx.wake;

    release += period;
    if (end > release) {
      // Overrun: skip every release already past (r < end), staying on the start + k * period
      // grid. A release equal to end is not past: the next tick starts on it, on time.
      const Nanoseconds missed = (end - release + period - 1) / period;
      ++stats_.overrun_ticks;
      stats_.skipped_releases += static_cast<std::uint64_t>(missed);
      release += missed * period;
    }
    if (observer != nullptr) observer->after_tick(ctx, stats_);
    if (!task.keep_running()) return ExecutiveStatus::TaskFinished;
  }
  return ExecutiveStatus::TickLimit;
}

}  // namespace vmnav::hal
