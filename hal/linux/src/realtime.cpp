#include "vmnav/hal/linux/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace vmnav::hal::linux_impl {

RealtimeOutcome apply_realtime(const RealtimeRequest& request) {
  RealtimeOutcome out;
  if (request.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = request.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
      out.fifo_applied = true;
      out.message += "real-time: SCHED_FIFO priority " + std::to_string(request.fifo_priority) + " applied\n";
    } else {
      const int err = errno;
      out.message += "real-time: SCHED_FIFO priority " + std::to_string(request.fifo_priority) +
                     " not applied (" + std::strerror(err) + ")";
      if (err == EPERM)
        out.message += ": needs root, CAP_SYS_NICE, or an rtprio limit (ulimit -r / limits.conf)";
      else if (err == EINVAL)
        out.message += ": the priority must be 1..99";
      out.message += "; running with normal scheduling\n";
    }
  }
  if (request.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      out.memory_locked = true;
      out.message += "real-time: memory locked (mlockall)\n";
    } else {
      const int err = errno;
      out.message += std::string("real-time: mlockall failed (") + std::strerror(err) + ")";
      if (err == EPERM || err == ENOMEM)
        out.message += ": needs root, CAP_IPC_LOCK, or a larger memlock limit (ulimit -l)";
      out.message += "; pages may fault during the run\n";
    }
  }
  return out;
}

}  // namespace vmnav::hal::linux_impl
