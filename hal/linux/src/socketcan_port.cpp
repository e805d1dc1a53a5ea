#include "vmnav/hal/linux/socketcan_port.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace vmnav::hal::linux_impl {
namespace {

constexpr int kMaxFramesPerReceive = 64;  // frames not returned (error frames...) per receive() call, at most

bool is_down_errno(int err) { return err == ENETDOWN || err == ENXIO || err == ENODEV; }

}  // namespace

CanSendResult map_send_errno(int err) {
  if (err == ENOBUFS || err == EAGAIN || err == EWOULDBLOCK) return CanSendResult::WouldBlock;
  if (is_down_errno(err)) return CanSendResult::Down;
  return CanSendResult::Error;
}

CanBusState bus_state_after_error_frame(CanBusState current, std::uint32_t can_id,
                                        const std::uint8_t data[8]) {
  if ((can_id & CAN_ERR_FLAG) == 0) return current;
  if (can_id & CAN_ERR_BUSOFF) return CanBusState::BusOff;
  if (can_id & CAN_ERR_RESTARTED) return CanBusState::ErrorActive;
  if (can_id & CAN_ERR_CRTL) {
    const std::uint8_t crtl = data[1];
    if (crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) return CanBusState::ErrorPassive;
    if (crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) return CanBusState::ErrorWarning;
    if (crtl & CAN_ERR_CRTL_ACTIVE) return CanBusState::ErrorActive;
  }
  return current;
}

SocketCanPort::~SocketCanPort() { close(); }

void SocketCanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  error_frames_ = false;
  degraded_ = false;
}

CanOpenResult SocketCanPort::setup_failed(int fd, std::string& message) {
  message = std::string("SocketCAN setup on '") + name_ + "' failed: " + std::strerror(errno);
  ::close(fd);
  return CanOpenResult::SocketError;
}

CanOpenResult SocketCanPort::open(const char* interface_name, std::string& message, SocketCanReceive receive_what,
                                  std::uint32_t accept_id) {
  close();
  if (receive_what == SocketCanReceive::ErrorFramesAndOneId && accept_id > wire::kCanMaxStandardId) {
    message = "accept id " + std::to_string(accept_id) + " is not an 11-bit id";
    return CanOpenResult::SocketError;
  }
  state_ = CanBusState::ErrorActive;
  counters_ = CanPortCounters{};
  name_ = interface_name != nullptr ? interface_name : "";
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    message = std::string("socket(AF_CAN, SOCK_RAW, CAN_RAW) failed: ") + std::strerror(err);
    if (err == EAFNOSUPPORT) {
      message += " (this kernel has no CAN support; see docs/wire-format.md, vcan tests)";
      return CanOpenResult::NoCanSupport;
    }
    return CanOpenResult::SocketError;
  }
  ifindex_ = static_cast<int>(if_nametoindex(name_.c_str()));
  if (ifindex_ == 0) {
    message = "no CAN interface named '" + name_ + "' (" + std::strerror(errno) + ")";
    ::close(fd);
    return CanOpenResult::NoSuchInterface;
  }
  // Every error class: bus-off, controller state changes, restarts, tx timeouts, ...
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  const int on = 1;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  // ENOPROTOOPT: the socket layer does not implement the option at all. qemu-user (7.2)
  // answers so for every CAN_RAW option and for SO_TIMESTAMPNS; a Linux kernel never does.
  // The port then works without error frames (no bus-off / error-passive detection) or
  // kernel timestamps, and says so; any other failure is an error.
  std::string degraded;
  const auto optional_option = [&](int level, int name, const void* value, socklen_t size, const char* what) {
    if (setsockopt(fd, level, name, value, size) == 0) return true;
    const int err = errno;
    if (err != ENOPROTOOPT) return false;
    degraded += std::string(degraded.empty() ? "" : "; ") + "no " + what + " (setsockopt: " + std::strerror(err) + ")";
    return true;
  };
  if (!optional_option(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask),
                       "error frames: bus-off and error-passive are not detected"))
    return setup_failed(fd, message);
  const bool error_frames = degraded.empty();
  // No data filter at all: only the error frames (above) reach this socket.
  if (receive_what == SocketCanReceive::ErrorFramesOnly &&
      !optional_option(SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0,
                       "data filter: other nodes' frames queue ahead of the error frames"))
    return setup_failed(fd, message);
  // One standard data frame id: the mask compares the id bits and the EFF and RTR flags, so
  // neither an extended nor a remote frame of that number passes.
  can_filter one{};
  one.can_id = accept_id;
  one.can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
  if (receive_what == SocketCanReceive::ErrorFramesAndOneId &&
      !optional_option(SOL_CAN_RAW, CAN_RAW_FILTER, &one, sizeof(one),
                       "data filter: other nodes' frames queue ahead of the error frames"))
    return setup_failed(fd, message);
  if (!optional_option(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on), "count of frames dropped from a full receive queue") ||
      !optional_option(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on), "kernel receive timestamps") ||
      bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
    return setup_failed(fd, message);
  fd_ = fd;
  error_frames_ = error_frames;
  refresh_link_state();
  message = "opened " + name_;
  degraded_ = !degraded.empty();
  if (degraded_) message += ", degraded: " + degraded;
  return CanOpenResult::Ok;
}

CanBusState SocketCanPort::refresh_link_state() {
  if (fd_ < 0) return state_;
  ifreq req{};
  std::strncpy(req.ifr_name, name_.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd_, SIOCGIFFLAGS, &req) != 0) {
    state_ = CanBusState::Down;  // the interface vanished
    return state_;
  }
  const bool up = (req.ifr_flags & IFF_UP) != 0;
  if (!up) {
    state_ = CanBusState::Down;
  } else if (state_ == CanBusState::Down) {
    state_ = CanBusState::ErrorActive;
  }
  return state_;
}

CanSendResult SocketCanPort::send(const CanFrame& frame, Nanoseconds deadline) {
  if (clock_.now() > deadline) {
    ++counters_.deadline_missed;
    return CanSendResult::DeadlineMissed;
  }
  if (state_ == CanBusState::BusOff) {
    ++counters_.rejected_bus_off;
    return CanSendResult::BusOff;
  }
  if (fd_ < 0 || frame.length > wire::kCanMaxDataLength || frame.id > wire::kCanMaxStandardId) {
    ++counters_.send_errors;
    return CanSendResult::Error;
  }
  int err = 0;
  if (injected_count_ > 0) {
    --injected_count_;
    err = injected_errno_;
  } else {
    can_frame out{};
    out.can_id = frame.id;
    out.can_dlc = frame.length;
    std::memcpy(out.data, frame.data, frame.length);
    const ssize_t n = ::write(fd_, &out, sizeof(out));
    if (n == static_cast<ssize_t>(sizeof(out))) {
      ++counters_.sent;
      if (state_ == CanBusState::Down) state_ = CanBusState::ErrorActive;
      return CanSendResult::Ok;
    }
    err = n < 0 ? errno : EIO;  // a short write of a CAN frame is not expected: error
  }
  const CanSendResult r = map_send_errno(err);
  switch (r) {
    case CanSendResult::WouldBlock: ++counters_.would_block; break;
    case CanSendResult::Down:
      ++counters_.rejected_down;
      state_ = CanBusState::Down;
      break;
    default: ++counters_.send_errors; break;
  }
  return r;
}

CanReceiveResult SocketCanPort::receive(CanFrame& frame, Nanoseconds& rx_time) {
  if (fd_ < 0) return CanReceiveResult::Error;
  for (int k = 0; k < kMaxFramesPerReceive; ++k) {
    can_frame in{};
    iovec iov{&in, sizeof(in)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int err = errno;
      if (err == EAGAIN || err == EWOULDBLOCK) return CanReceiveResult::Empty;
      if (is_down_errno(err)) {
        state_ = CanBusState::Down;
        return CanReceiveResult::Down;
      }
      ++counters_.receive_errors;
      return CanReceiveResult::Error;
    }
    // The kernel's count of frames it dropped for this socket (cumulative, SO_RXQ_OVFL), on
    // every frame that follows a drop; and the receive time of this one.
    Nanoseconds kernel_stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
        if (dropped > counters_.receive_overflows) counters_.receive_overflows = dropped;
      } else if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        kernel_stamp = static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
      }
    }
    if (n != static_cast<ssize_t>(sizeof(in))) {
      ++counters_.receive_errors;
      continue;
    }
    if (in.can_id & CAN_ERR_FLAG) {
      ++counters_.error_frames;
      const CanBusState before = state_;
      state_ = bus_state_after_error_frame(state_, in.can_id, in.data);
      if (state_ == CanBusState::BusOff && before != CanBusState::BusOff) ++counters_.bus_off_events;
      if (state_ == CanBusState::ErrorPassive && before != CanBusState::ErrorPassive)
        ++counters_.error_passive_events;
      continue;
    }
    if (in.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) continue;  // not part of this format
    kernel_timestamp_ = kernel_stamp;
    const Nanoseconds stamp = clock_.now();
    frame = CanFrame{};
    frame.id = in.can_id & CAN_SFF_MASK;
    frame.length = in.can_dlc > wire::kCanMaxDataLength ? wire::kCanMaxDataLength : in.can_dlc;
    std::memcpy(frame.data, in.data, frame.length);
    rx_time = stamp;
    ++counters_.received;
    if (state_ == CanBusState::Down) state_ = CanBusState::ErrorActive;
    return CanReceiveResult::Ok;
  }
  return CanReceiveResult::More;  // the call's bound reached without a data frame: call again
}

}  // namespace vmnav::hal::linux_impl
