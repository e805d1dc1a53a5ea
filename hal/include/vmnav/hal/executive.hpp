// vmnav/hal/executive.hpp -- the fixed-rate executive: read -> update -> write every period.
//
// Absolute schedule: release k is at start + (k+1) * period, whatever the tick durations, so
// the rate never drifts. A tick that ends after the next release is an overrun: it is counted
// and the missed releases are skipped (the next tick runs at the next release still in the
// future, on the same grid), as ros2_control's loop does. Portable (any Clock), no heap.
#pragma once

#include <atomic>
#include <cstdint>

#include "vmnav/hal/clock.hpp"
#include "vmnav/hal/tick_statistics.hpp"

namespace vmnav::hal {

/// What the executive tells the task about the current tick.
struct TickContext {
  std::uint64_t tick{0};          ///< 0, 1, 2, ... (ticks actually run)
  Nanoseconds release{0};         ///< scheduled start of this tick [ns]
  Nanoseconds wake{0};            ///< actual start [ns]
  Nanoseconds period{0};          ///< the configured period [ns]
  std::uint64_t overrun_ticks{0}; ///< overruns before this tick
};

/// The work of one tick, split in the three phases of the loop. The executive calls
/// read, update, write in that order, once per tick, and keep_running after write.
class PeriodicTask {
 public:
  virtual void read(const TickContext& tick) = 0;
  virtual void update(const TickContext& tick) = 0;
  virtual void write(const TickContext& tick) = 0;
  /// false ends the run after this tick (e.g. the feature source ended).
  virtual bool keep_running() const { return true; }

 protected:
  ~PeriodicTask() = default;
};

struct ExecutiveConfig {
  Nanoseconds period{0};          ///< > 0
  std::uint64_t max_ticks{0};     ///< 0: until request_stop() or the task stops
};

enum class ExecutiveStatus : std::uint8_t {
  StopRequested = 0,  ///< request_stop() was called
  TaskFinished,       ///< the task's keep_running() returned false
  TickLimit,          ///< max_ticks ticks ran
  InvalidPeriod,      ///< period <= 0: nothing ran
  ClockError,         ///< the clock failed to sleep: the run stopped
};

const char* to_string(ExecutiveStatus s);

/// Optional hook called between ticks (after the statistics are updated), e.g. to print
/// statistics on a signal. Must not block.
class TickObserver {
 public:
  virtual void after_tick(const TickContext& tick, const TickStatistics& stats) = 0;

 protected:
  ~TickObserver() = default;
};

class PeriodicExecutive {
 public:
  explicit PeriodicExecutive(Clock& clock) : clock_(clock) {}

  /// Runs the task until a stop condition (see ExecutiveStatus). Statistics are reset at
  /// the start of each run and stay readable afterwards.
  ExecutiveStatus run(PeriodicTask& task, const ExecutiveConfig& config,
                      TickObserver* observer = nullptr);

  /// Async-signal-safe (a lock-free atomic store): the run ends before the next tick.
  void request_stop() { stop_.store(true, std::memory_order_relaxed); }

  const TickStatistics& statistics() const { return stats_; }

 private:
  Clock& clock_;
  std::atomic<bool> stop_{false};
  TickStatistics stats_{};
};

}  // namespace vmnav::hal
