#include "vmnav/hal/can_velocity_sink.hpp"

namespace vmnav::hal {

SinkResult CanVelocitySink::write(const Vec6& v, const wire::StatusReport& report,
                                  wire::OutputGuard forced, Nanoseconds deadline) {
  ++counters_.ticks;
  // The counter advances even if a send below fails: the receiver sees the gap.
  if (encoder_.encode(v, report, forced, last_) != wire::WireStatus::Ok) return SinkResult::InvalidConfig;
  switch (last_.guard) {
    case wire::OutputGuard::None: break;
    case wire::OutputGuard::NonFinite: ++counters_.guard_non_finite; break;
    case wire::OutputGuard::OutOfRange: ++counters_.guard_out_of_range; break;
    case wire::OutputGuard::NoInput: ++counters_.guard_no_input; break;
    case wire::OutputGuard::Stopped: ++counters_.guard_stopped; break;
  }

  const CanFrame* frames[3] = {&last_.linear, &last_.angular, &last_.status};
  for (int k = 0; k < 3; ++k) {
    const CanSendResult r = port_.send(*frames[k], deadline);
    if (r == CanSendResult::Ok) continue;
    ++counters_.incomplete_ticks;
    switch (r) {
      case CanSendResult::WouldBlock: return SinkResult::WouldBlock;
      case CanSendResult::DeadlineMissed: return SinkResult::DeadlineMissed;
      case CanSendResult::BusOff: return SinkResult::BusOff;
      case CanSendResult::Down: return SinkResult::Down;
      case CanSendResult::Ok:
      case CanSendResult::Error: return SinkResult::Error;
    }
    return SinkResult::Error;
  }
  ++counters_.complete_ticks;
  return SinkResult::Ok;
}

}  // namespace vmnav::hal
