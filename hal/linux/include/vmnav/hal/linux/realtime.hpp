// vmnav/hal/linux/realtime.hpp -- optional real-time setup of the firmware process.
#pragma once

#include <string>

namespace vmnav::hal::linux_impl {

struct RealtimeRequest {
  int fifo_priority{0};     ///< 1..99: SCHED_FIFO at this priority; 0: keep SCHED_OTHER
  bool lock_memory{false};  ///< mlockall(MCL_CURRENT | MCL_FUTURE): no page faults later
};

struct RealtimeOutcome {
  bool fifo_applied{false};
  bool memory_locked{false};
  /// One line per request: what was applied, or why not and how to permit it.
  std::string message;
};

/// Applies what it can; a refusal (EPERM, ENOMEM, RLIMIT) is reported, never fatal.
RealtimeOutcome apply_realtime(const RealtimeRequest& request);

}  // namespace vmnav::hal::linux_impl
