// vmnav/hal/can_port.hpp -- a CAN controller, non-blocking in both directions.
//
// Style of libcanard / Zephyr's CAN API: every call returns at once with an explicit
// result; nothing is retried behind the caller's back (the caller decides: the velocity sink
// drops the frame, the next tick sends fresh data).
#pragma once

#include <cstdint>

#include "vmnav/hal/clock.hpp"
#include "vmnav/wire/can_frame.hpp"

namespace vmnav::hal {

using wire::CanFrame;

enum class CanSendResult : std::uint8_t {
  Ok = 0,          ///< queued for transmission
  WouldBlock,      ///< the transmit queue is full (ENOBUFS / EAGAIN): frame dropped, counted
  DeadlineMissed,  ///< now > deadline before queueing: frame dropped, counted
  BusOff,          ///< the controller is bus-off: frame not queued
  Down,            ///< the interface is down: frame not queued
  Error,           ///< any other failure (invalid frame, socket error): frame dropped
};

enum class CanReceiveResult : std::uint8_t {
  Ok = 0,   ///< `frame` and `rx_time` hold a received data frame
  Empty,    ///< nothing pending
  Down,     ///< the interface is down
  Error,    ///< receive failed
  More,     ///< no data frame: the call's bound of error frames was consumed (bus_state()
            ///< updated) and more frames may be pending; call again to drain them
};

/// Fault-confinement state, from the controller's error frames (or Down).
enum class CanBusState : std::uint8_t {
  ErrorActive = 0,
  ErrorWarning,
  ErrorPassive,
  BusOff,
  Down,
};

const char* to_string(CanSendResult r);
const char* to_string(CanReceiveResult r);
const char* to_string(CanBusState s);

struct CanPortCounters {
  std::uint64_t sent{0};
  std::uint64_t would_block{0};
  std::uint64_t deadline_missed{0};
  std::uint64_t rejected_bus_off{0};
  std::uint64_t rejected_down{0};
  std::uint64_t send_errors{0};
  std::uint64_t received{0};
  std::uint64_t error_frames{0};     ///< controller error frames seen
  std::uint64_t bus_off_events{0};
  std::uint64_t error_passive_events{0};
  std::uint64_t receive_errors{0};
  std::uint64_t receive_overflows{0};  ///< frames the kernel dropped from a full receive queue
};

class CanPort {
 public:
  /// Queues one frame unless `deadline` [ns, the port's clock] has passed.
  /// Returns one of CanSendResult; never blocks, never retries.
  virtual CanSendResult send(const CanFrame& frame, Nanoseconds deadline) = 0;
  /// Takes the oldest pending data frame. rx_time: when it was received [ns, the port's
  /// clock]. Error frames met on the way update bus_state() and are not returned.
  virtual CanReceiveResult receive(CanFrame& frame, Nanoseconds& rx_time) = 0;
  virtual CanBusState bus_state() const = 0;
  virtual const CanPortCounters& counters() const = 0;

 protected:
  ~CanPort() = default;
};

}  // namespace vmnav::hal
