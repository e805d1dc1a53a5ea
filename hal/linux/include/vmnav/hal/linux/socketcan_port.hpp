// vmnav/hal/linux/socketcan_port.hpp -- CanPort on a Linux SocketCAN raw socket.
//
// Non-blocking socket (SOCK_NONBLOCK). send():
//   - now > deadline                -> DeadlineMissed (frame not written, counted)
//   - bus-off (from error frames)   -> BusOff (not written, counted)
//   - write() ENOBUFS / EAGAIN      -> WouldBlock (counted; never retried here)
//   - write() ENETDOWN / ENXIO / ENODEV -> Down (state Down, counted)
//   - any other failure             -> Error (counted)
// receive(): data frames; rx_time is the port's clock (monotonic) when the frame was read,
// so a deadman built on it can never be fooled by a realtime clock step; the kernel's
// software receive timestamp (SO_TIMESTAMPNS, CLOCK_REALTIME) of the same frame is kept in
// last_kernel_timestamp() for logs and latency measurements. Error frames
// (subscribed with CAN_RAW_ERR_FILTER) are consumed on the way and set the bus state:
// CAN_ERR_BUSOFF -> BusOff; controller warning / passive bits -> ErrorWarning / ErrorPassive;
// CAN_ERR_RESTARTED or "back to error active" -> ErrorActive. ENETDOWN -> Down. A
// successful write or read after Down sets ErrorActive again. One receive() call skips at
// most 64 error frames; it then returns Empty (call again: the rest is still queued).
#pragma once

#include <cstdint>
#include <string>

#include "vmnav/hal/can_port.hpp"

namespace vmnav::hal::linux_impl {

/// The send-side errno mapping (also used by the fault-injection hook).
CanSendResult map_send_errno(int err);

/// Bus state after one error frame (can_id and data as in linux/can/error.h), given the
/// current state. Exposed for tests: the rules above.
CanBusState bus_state_after_error_frame(CanBusState current, std::uint32_t can_id,
                                        const std::uint8_t data[8]);

enum class CanOpenResult : std::uint8_t {
  Ok = 0,
  NoCanSupport,    ///< socket(AF_CAN) failed: the kernel has no CAN (EAFNOSUPPORT)
  NoSuchInterface, ///< if_nametoindex failed
  SocketError,     ///< socket / bind / setsockopt failed
};

/// What the port's socket receives besides the controller's error frames.
enum class SocketCanReceive : std::uint8_t {
  DataAndErrorFrames = 0,  ///< every data frame on the bus (a listener, a receiver)
  ErrorFramesOnly,         ///< none (CAN_RAW_FILTER with no filter): a sender that reads only the
                           ///< bus state, whose error frames must not queue behind others' traffic
  ErrorFramesAndOneId,     ///< the standard data frames of one id (open()'s accept_id; one
                           ///< CAN_RAW_FILTER): a sender that also listens to one command frame
};

class SocketCanPort final : public CanPort {
 public:
  /// The clock gives the deadline time base and rx_time; it must outlive the port.
  explicit SocketCanPort(Clock& clock) : clock_(clock) {}
  ~SocketCanPort();
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;

  /// Opens and binds a raw socket on `interface_name`, subscribes to every error class, and
  /// asks the kernel to count what it drops from the full receive queue (SO_RXQ_OVFL:
  /// counters().receive_overflows). On failure `message` says why (errno text included). A
  /// socket layer that does not implement CAN_RAW_ERR_FILTER, CAN_RAW_FILTER, SO_RXQ_OVFL or
  /// SO_TIMESTAMPNS (ENOPROTOOPT: qemu-user) still opens, degraded: without error frames /
  /// the data filter / the drop count / kernel timestamps; `message` then says what is
  /// missing (the caller should warn: degraded()). accept_id: the id of ErrorFramesAndOneId
  /// (<= 0x7FF, else SocketError and nothing opened); ignored otherwise.
  CanOpenResult open(const char* interface_name, std::string& message,
                     SocketCanReceive what = SocketCanReceive::DataAndErrorFrames, std::uint32_t accept_id = 0);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  /// Error frames subscribed (CAN_RAW_ERR_FILTER): bus-off / error-passive are detected.
  bool error_frames() const { return error_frames_; }
  /// Opened without an option (see open()).
  bool degraded() const { return degraded_; }

  CanSendResult send(const CanFrame& frame, Nanoseconds deadline) override;
  /// Also More, after 64 frames in a row that were not returned (error frames, short reads,
  /// extended / remote frames): the caller drains by calling again.
  CanReceiveResult receive(CanFrame& frame, Nanoseconds& rx_time) override;
  CanBusState bus_state() const override { return state_; }
  const CanPortCounters& counters() const override { return counters_; }

  /// CLOCK_REALTIME [ns] at which the kernel received the last frame returned by receive()
  /// (0 if the kernel gave none).
  Nanoseconds last_kernel_timestamp() const { return kernel_timestamp_; }

  /// Re-reads the interface flags (SIOCGIFFLAGS): not IFF_UP -> Down; up again while Down ->
  /// ErrorActive. One ioctl; the firmware calls it once per tick.
  CanBusState refresh_link_state();

  /// Fault injection (tests, and --inject-enobufs of vmnav-fw): the next `count` sends fail
  /// as if write() had returned -1 with `err` (the frame is not written).
  void inject_send_errno(int err, std::uint32_t count) {
    injected_errno_ = err;
    injected_count_ = count;
  }

 private:
  CanOpenResult setup_failed(int fd, std::string& message);

  Clock& clock_;
  int fd_{-1};
  int ifindex_{0};
  std::string name_;
  bool error_frames_{false};
  bool degraded_{false};
  CanBusState state_{CanBusState::ErrorActive};
  CanPortCounters counters_{};
  Nanoseconds kernel_timestamp_{0};
  int injected_errno_{0};
  std::uint32_t injected_count_{0};
};

}  // namespace vmnav::hal::linux_impl
