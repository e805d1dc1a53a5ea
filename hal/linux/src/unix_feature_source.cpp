#include "vmnav/hal/linux/unix_feature_source.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace vmnav::hal::linux_impl {
namespace {

constexpr int kMaxDatagramsPerPoll = 64;
// Room for the largest datagram the feature socket takes (a frame or a view), and one byte
// more: a longer datagram is truncated to a size no decoder accepts.
constexpr std::size_t kReceiveBytes = (kViewMaxBytes > kFeatureMaxBytes ? kViewMaxBytes : kFeatureMaxBytes) + 1;

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<std::uint8_t>(v >> (8 * k));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) p[k] = static_cast<std::uint8_t>(v >> (8 * k));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(p[k]) << (8 * k);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int k = 0; k < 8; ++k) v |= static_cast<std::uint64_t>(p[k]) << (8 * k);
  return v;
}
std::uint64_t double_bits(double d) {
  std::uint64_t u;
  std::memcpy(&u, &d, sizeof(u));
  return u;
}
double bits_double(std::uint64_t u) {
  double d;
  std::memcpy(&d, &u, sizeof(d));
  return d;
}

std::uint32_t float_bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  return u;
}
float bits_float(std::uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}

bool make_address(const std::string& path, sockaddr_un& addr, std::string& message) {
  addr = sockaddr_un{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    message = "socket path '" + path + "' is empty or longer than " +
              std::to_string(sizeof(addr.sun_path) - 1) + " bytes";
    return false;
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return true;
}

/// socket(AF_UNIX, SOCK_DGRAM | flags | SOCK_CLOEXEC), or -1 with the reason in `message`.
int datagram_socket(int flags, std::string& message) {
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | flags | SOCK_CLOEXEC, 0);
  if (fd < 0) message = std::string("socket(AF_UNIX, SOCK_DGRAM) failed: ") + std::strerror(errno);
  return fd;
}

/// A non-blocking datagram socket bound at `path` (a stale socket file there is removed
/// first: one left by a previous run), or -1 with the reason in `message`.
int bound_datagram_socket(const std::string& path, std::string& message) {
  sockaddr_un addr;
  if (!make_address(path, addr, message)) return -1;
  const int fd = datagram_socket(SOCK_NONBLOCK, message);
  if (fd < 0) return -1;
  ::unlink(path.c_str());
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    message = "bind(" + path + ") failed: " + std::strerror(errno);
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

std::size_t encode_feature_datagram(const TrackedFrame& frame, std::uint32_t sequence,
                                    Nanoseconds capture_time, bool end_of_stream,
                                    std::uint8_t* buffer, std::size_t capacity) {
  const Count count = end_of_stream ? 0 : frame.count;
  if (count < 0 || count > kMaxTrackedPoints || buffer == nullptr) return 0;
  const std::size_t size = kFeatureHeaderBytes + kFeaturePointBytes * static_cast<std::size_t>(count);
  if (capacity < size) return 0;
  put_u32(buffer, kFeatureMagic);
  put_u32(buffer + 4, sequence);
  put_u64(buffer + 8, static_cast<std::uint64_t>(capture_time));
  const std::uint16_t count_field = end_of_stream ? kFeatureEndOfStream : static_cast<std::uint16_t>(count);
  buffer[16] = static_cast<std::uint8_t>(count_field & 0xFF);
  buffer[17] = static_cast<std::uint8_t>(count_field >> 8);
  buffer[18] = 0;
  buffer[19] = 0;
  for (Count k = 0; k < count; ++k) {
    std::uint8_t* p = buffer + kFeatureHeaderBytes + kFeaturePointBytes * static_cast<std::size_t>(k);
    put_u32(p, static_cast<std::uint32_t>(frame.points[k].id));
    put_u64(p + 4, double_bits(static_cast<double>(frame.points[k].xp.x())));
    put_u64(p + 12, double_bits(static_cast<double>(frame.points[k].xp.y())));
  }
  return size;
}

FeatureResult decode_feature_datagram(const std::uint8_t* buffer, std::size_t size,
                                      TrackedFrame& frame, std::uint32_t& sequence,
                                      Nanoseconds& capture_time) {
  if (buffer == nullptr || size < kFeatureHeaderBytes || get_u32(buffer) != kFeatureMagic)
    return FeatureResult::Malformed;
  if (buffer[18] != 0 || buffer[19] != 0) return FeatureResult::Malformed;  // reserved: another format
  const std::uint16_t count = static_cast<std::uint16_t>(buffer[16] | (buffer[17] << 8));
  if (count == kFeatureEndOfStream) {
    if (size != kFeatureHeaderBytes) return FeatureResult::Malformed;
    sequence = get_u32(buffer + 4);
    return FeatureResult::EndOfStream;
  }
  if (count > kMaxTrackedPoints || size != kFeatureHeaderBytes + kFeaturePointBytes * count)
    return FeatureResult::Malformed;
  sequence = get_u32(buffer + 4);
  capture_time = static_cast<Nanoseconds>(get_u64(buffer + 8));
  frame.count = count;
  for (Count k = 0; k < count; ++k) {
    const std::uint8_t* p = buffer + kFeatureHeaderBytes + kFeaturePointBytes * static_cast<std::size_t>(k);
    frame.points[k].id = static_cast<PointId>(get_u32(p));
    frame.points[k].xp = Vec2(static_cast<Real>(bits_double(get_u64(p + 4))),
                              static_cast<Real>(bits_double(get_u64(p + 12))));
  }
  return FeatureResult::NewFrame;
}

UnixFeatureSource::~UnixFeatureSource() { close(); }

void UnixFeatureSource::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  fd_ = -1;
}

bool UnixFeatureSource::open(const std::string& path, std::string& message) {
  close();
  const int fd = bound_datagram_socket(path, message);
  if (fd < 0) return false;
  // Room for a few full frames: the sender never blocks on a slow controller.
  const int buffer_bytes = static_cast<int>(8 * kFeatureMaxBytes);
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof(buffer_bytes));
  fd_ = fd;
  path_ = path;
  ended_ = false;
  message = "listening on " + path;
  return true;
}

FeatureResult UnixFeatureSource::poll(TrackedFrame& frame, Nanoseconds& capture_time) {
  if (fd_ < 0) return FeatureResult::Error;
  if (ended_) return FeatureResult::EndOfStream;
  if (has_pending_view_) return FeatureResult::NoNewFrame;  // the rest waits for the new plan
  static thread_local std::uint8_t buffer[kReceiveBytes];
  FeatureResult result = FeatureResult::NoNewFrame;
  for (int k = 0; k < kMaxDatagramsPerPoll; ++k) {
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      ++counters_.errors;
      if (result != FeatureResult::NewFrame) return FeatureResult::Error;
      break;  // hand out this poll's frame first (counted below, as any frame handed out)
    }
    ++counters_.datagrams;
    std::uint32_t seq = 0;
    Nanoseconds t = 0;
    // decode_feature_datagram validates before writing, so a malformed datagram leaves an
    // earlier good frame of this poll intact in `frame`.
    const FeatureResult r = decode_feature_datagram(buffer, static_cast<std::size_t>(n), frame, seq, t);
    if (r == FeatureResult::NewFrame) {
      if (result == FeatureResult::NewFrame) ++counters_.dropped_older;
      result = FeatureResult::NewFrame;
      capture_time = t;
      // Counted, not acted on: the navigator checks the capture times (a frame not after the
      // last one is its BadInput), and a restarted camera may start its sequence anew.
      // After a frame not ahead, the next step spans a discontinuity: its skipped values are
      // not known to be missing (they may have arrived before), so they are not counted.
      const std::uint32_t step = seq - last_sequence_;  // modulo 2^32
      const bool ahead = step != 0 && step <= 0x7FFFFFFFu;
      if (has_sequence_ && !ahead) ++counters_.sequence_not_ahead;
      if (has_sequence_ && ahead && sequence_continuous_) counters_.sequence_gaps += step - 1;
      sequence_continuous_ = !has_sequence_ || ahead;
      has_sequence_ = true;
      last_sequence_ = seq;
    } else if (r == FeatureResult::EndOfStream) {
      ended_ = true;
      if (result == FeatureResult::NewFrame) break;  // hand out the last frame first
      return FeatureResult::EndOfStream;
    } else if (n >= 4 && get_u32(buffer) == kViewMagic) {
      std::uint32_t vseq = 0;
      if (!accept_views_) {
        ++counters_.views_unexpected;
        if (result != FeatureResult::NewFrame) result = FeatureResult::Malformed;
      } else if (decode_view_datagram(buffer, static_cast<std::size_t>(n), pending_view_, vseq, pending_view_time_)) {
        has_pending_view_ = true;
        break;  // the datagrams after it belong to the plan from it
      } else {
        ++counters_.malformed;
        if (result != FeatureResult::NewFrame) result = FeatureResult::Malformed;
      }
    } else {
      ++counters_.malformed;
      if (result != FeatureResult::NewFrame) result = FeatureResult::Malformed;
    }
  }
  if (result == FeatureResult::NewFrame) ++counters_.frames;
  return result;
}

bool UnixFeatureSource::take_view(memory::KeypointList& view, Nanoseconds& capture_time) {
  if (!has_pending_view_) return false;
  view = pending_view_;
  capture_time = pending_view_time_;
  has_pending_view_ = false;
  ++counters_.views;
  return true;
}

const char* to_string(ViewWaitResult r) {
  switch (r) {
    case ViewWaitResult::View: return "view";
    case ViewWaitResult::Timeout: return "no view datagram in time";
    case ViewWaitResult::EndOfStream: return "end of stream before a view datagram";
    case ViewWaitResult::Error: return "receive error";
  }
  return "?";
}

ViewWaitResult UnixFeatureSource::wait_for_view(memory::KeypointList& view, Nanoseconds& capture_time,
                                                int timeout_ms) {
  if (fd_ < 0) return ViewWaitResult::Error;
  if (ended_) return ViewWaitResult::EndOfStream;
  static thread_local std::uint8_t buffer[kReceiveBytes];
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  for (;;) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const long long elapsed_ms = (now.tv_sec - start.tv_sec) * 1000LL + (now.tv_nsec - start.tv_nsec) / 1000000LL;
    const long long left = timeout_ms - elapsed_ms;
    if (left <= 0) return ViewWaitResult::Timeout;
    pollfd pfd{fd_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(left));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) {
      ++counters_.errors;
      return ViewWaitResult::Error;
    }
    if (ready == 0) return ViewWaitResult::Timeout;
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
      ++counters_.errors;
      return ViewWaitResult::Error;
    }
    ++counters_.datagrams;
    const auto size = static_cast<std::size_t>(n);
    std::uint32_t seq = 0;
    if (decode_view_datagram(buffer, size, view, seq, capture_time)) {
      ++counters_.views;
      return ViewWaitResult::View;
    }
    static thread_local TrackedFrame scratch;
    Nanoseconds t = 0;
    const FeatureResult r = decode_feature_datagram(buffer, size, scratch, seq, t);
    if (r == FeatureResult::NewFrame) {
      ++counters_.frames_before_view;
    } else if (r == FeatureResult::EndOfStream) {
      ended_ = true;
      return ViewWaitResult::EndOfStream;
    } else {
      ++counters_.malformed;
    }
  }
}

UnixFeatureSender::~UnixFeatureSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool UnixFeatureSender::open(const std::string& path, std::string& message) {
  sockaddr_un addr;
  if (!make_address(path, addr, message)) return false;
  fd_ = datagram_socket(0, message);
  if (fd_ < 0) return false;
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    message = "connect(" + path + ") failed: " + std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  return true;
}

bool UnixFeatureSender::send(const TrackedFrame& frame, std::uint32_t sequence, Nanoseconds capture_time) {
  static thread_local std::uint8_t buffer[kFeatureMaxBytes];
  const std::size_t n = encode_feature_datagram(frame, sequence, capture_time, false, buffer, sizeof(buffer));
  return n > 0 && fd_ >= 0 && ::send(fd_, buffer, n, MSG_DONTWAIT) == static_cast<ssize_t>(n);
}

bool UnixFeatureSender::send_view(const memory::KeypointList& view, std::uint32_t sequence, Nanoseconds capture_time) {
  static thread_local std::uint8_t buffer[kViewMaxBytes];
  const std::size_t n = encode_view_datagram(view, sequence, capture_time, buffer, sizeof(buffer));
  return n > 0 && fd_ >= 0 && ::send(fd_, buffer, n, MSG_DONTWAIT) == static_cast<ssize_t>(n);
}

bool UnixFeatureSender::send_end_of_stream(std::uint32_t sequence) {
  std::uint8_t buffer[kFeatureHeaderBytes];
  static const TrackedFrame empty{};
  const std::size_t n = encode_feature_datagram(empty, sequence, 0, true, buffer, sizeof(buffer));
  return n > 0 && fd_ >= 0 && ::send(fd_, buffer, n, MSG_DONTWAIT) == static_cast<ssize_t>(n);
}

std::size_t encode_prediction_datagram(const Predictions& predictions, std::uint32_t sequence,
                                       Nanoseconds capture_time, std::uint8_t* buffer, std::size_t capacity) {
  const Count count = predictions.count;
  if (count < 0 || count > kMaxPredictedPoints || buffer == nullptr || (count > 0 && predictions.points == nullptr))
    return 0;
  const std::size_t size = kPredictionHeaderBytes + kPredictionPointBytes * static_cast<std::size_t>(count);
  if (capacity < size) return 0;
  put_u32(buffer, kPredictionMagic);
  put_u32(buffer + 4, sequence);
  put_u64(buffer + 8, static_cast<std::uint64_t>(capture_time));
  const Count dropped = predictions.dropped < 0 ? 0 : (predictions.dropped > 0xFFFF ? 0xFFFF : predictions.dropped);
  buffer[16] = static_cast<std::uint8_t>(count & 0xFF);
  buffer[17] = static_cast<std::uint8_t>(count >> 8);
  buffer[18] = static_cast<std::uint8_t>(dropped & 0xFF);
  buffer[19] = static_cast<std::uint8_t>(dropped >> 8);
  for (Count k = 0; k < count; ++k) {
    const PredictedPoint& pp = predictions.points[k];
    std::uint8_t* p = buffer + kPredictionHeaderBytes + kPredictionPointBytes * static_cast<std::size_t>(k);
    put_u32(p, static_cast<std::uint32_t>(pp.id));
    put_u32(p + 4, float_bits(pp.u));
    put_u32(p + 8, float_bits(pp.v));
    const auto set = static_cast<std::uint16_t>(pp.set);
    p[12] = static_cast<std::uint8_t>(set & 0xFF);
    p[13] = static_cast<std::uint8_t>(set >> 8);
    p[14] = pp.parallax ? kPredictionFlagParallax : 0;
    p[15] = 0;
  }
  return size;
}

bool decode_prediction_datagram(const std::uint8_t* buffer, std::size_t size, PredictionDatagram& out) {
  if (buffer == nullptr || size < kPredictionHeaderBytes || get_u32(buffer) != kPredictionMagic) return false;
  const std::size_t count = static_cast<std::size_t>(buffer[16] | (buffer[17] << 8));
  if (count > static_cast<std::size_t>(kMaxPredictedPoints) || size != kPredictionHeaderBytes + kPredictionPointBytes * count)
    return false;
  // Everything checked before anything is written: a malformed datagram leaves `out` as it was.
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint8_t* p = buffer + kPredictionHeaderBytes + kPredictionPointBytes * k;
    if (static_cast<std::int32_t>(get_u32(p)) < 0) return false;
    if (!std::isfinite(bits_float(get_u32(p + 4))) || !std::isfinite(bits_float(get_u32(p + 8)))) return false;
    if ((p[14] & ~kPredictionFlagParallax) != 0 || p[15] != 0) return false;
  }
  out.sequence = get_u32(buffer + 4);
  out.capture_time = static_cast<Nanoseconds>(get_u64(buffer + 8));
  out.count = static_cast<Count>(count);
  out.dropped = static_cast<Count>(buffer[18] | (buffer[19] << 8));
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint8_t* p = buffer + kPredictionHeaderBytes + kPredictionPointBytes * k;
    PredictedPoint& pp = out.points[k];
    pp.id = static_cast<PointId>(get_u32(p));
    pp.u = bits_float(get_u32(p + 4));
    pp.v = bits_float(get_u32(p + 8));
    pp.set = static_cast<std::int16_t>(static_cast<std::uint16_t>(p[12] | (p[13] << 8)));
    pp.parallax = (p[14] & kPredictionFlagParallax) != 0;
  }
  return true;
}

std::size_t encode_view_datagram(const memory::KeypointList& view, std::uint32_t sequence,
                                 Nanoseconds capture_time, std::uint8_t* buffer, std::size_t capacity) {
  const Count count = view.count;
  if (buffer == nullptr || count < 0 || count > memory::kMaxKeypointsPerImage) return 0;
  const std::size_t size = kViewHeaderBytes + kViewKeypointBytes * static_cast<std::size_t>(count);
  if (capacity < size) return 0;
  put_u32(buffer, kViewMagic);
  put_u32(buffer + 4, sequence);
  put_u64(buffer + 8, static_cast<std::uint64_t>(capture_time));
  buffer[16] = static_cast<std::uint8_t>(count & 0xFF);
  buffer[17] = static_cast<std::uint8_t>(count >> 8);
  buffer[18] = buffer[19] = 0;
  for (Count k = 0; k < count; ++k) {
    const memory::Keypoint& kp = view.points[k];
    std::uint8_t* p = buffer + kViewHeaderBytes + kViewKeypointBytes * static_cast<std::size_t>(k);
    put_u32(p, float_bits(kp.u));
    put_u32(p + 4, float_bits(kp.v));
    for (Count w = 0; w < memory::kDescriptorWords; ++w) put_u32(p + 8 + 4 * static_cast<std::size_t>(w), kp.descriptor.words[w]);
  }
  return size;
}

bool decode_view_datagram(const std::uint8_t* buffer, std::size_t size, memory::KeypointList& view,
                          std::uint32_t& sequence, Nanoseconds& capture_time) {
  if (buffer == nullptr || size < kViewHeaderBytes || get_u32(buffer) != kViewMagic) return false;
  const std::size_t count = static_cast<std::size_t>(buffer[16] | (buffer[17] << 8));
  if (count > static_cast<std::size_t>(memory::kMaxKeypointsPerImage) ||
      size != kViewHeaderBytes + kViewKeypointBytes * count || buffer[18] != 0 || buffer[19] != 0)
    return false;
  // Everything checked before anything is written: a malformed datagram leaves `view` as it was.
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint8_t* p = buffer + kViewHeaderBytes + kViewKeypointBytes * k;
    if (!std::isfinite(bits_float(get_u32(p))) || !std::isfinite(bits_float(get_u32(p + 4)))) return false;
  }
  sequence = get_u32(buffer + 4);
  capture_time = static_cast<Nanoseconds>(get_u64(buffer + 8));
  view.count = static_cast<Count>(count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint8_t* p = buffer + kViewHeaderBytes + kViewKeypointBytes * k;
    memory::Keypoint& kp = view.points[k];
    kp.u = bits_float(get_u32(p));
    kp.v = bits_float(get_u32(p + 4));
    for (Count w = 0; w < memory::kDescriptorWords; ++w) kp.descriptor.words[w] = get_u32(p + 8 + 4 * static_cast<std::size_t>(w));
    kp.debug_id = memory::kNoDebugId;
  }
  return true;
}

std::size_t encode_view_request_datagram(const ViewRequest& request, std::uint32_t sequence,
                                         std::uint8_t* buffer, std::size_t capacity) {
  if (buffer == nullptr || capacity < kViewRequestBytes) return 0;
  put_u32(buffer, kViewRequestMagic);
  put_u32(buffer + 4, sequence);
  put_u64(buffer + 8, static_cast<std::uint64_t>(request.capture_time));
  buffer[16] = static_cast<std::uint8_t>(request.state);
  buffer[17] = static_cast<std::uint8_t>(request.fault);
  buffer[18] = buffer[19] = 0;
  return kViewRequestBytes;
}

bool decode_view_request_datagram(const std::uint8_t* buffer, std::size_t size, ViewRequestDatagram& out) {
  if (buffer == nullptr || size != kViewRequestBytes || get_u32(buffer) != kViewRequestMagic) return false;
  if (buffer[16] > static_cast<std::uint8_t>(NavState::Fault) ||
      buffer[17] > static_cast<std::uint8_t>(kLastFaultReason) || buffer[18] != 0 || buffer[19] != 0)
    return false;
  out.sequence = get_u32(buffer + 4);
  out.request.capture_time = static_cast<Nanoseconds>(get_u64(buffer + 8));
  out.request.state = static_cast<NavState>(buffer[16]);
  out.request.fault = static_cast<FaultReason>(buffer[17]);
  return true;
}

UnixPredictionSink::~UnixPredictionSink() {
  if (fd_ >= 0) ::close(fd_);
}

bool UnixPredictionSink::open(const std::string& path, std::string& message) {
  if (!make_address(path, addr_, message)) return false;
  if (fd_ >= 0) ::close(fd_);
  fd_ = datagram_socket(SOCK_NONBLOCK, message);
  if (fd_ < 0) return false;
  message = "predictions to " + path;
  return true;
}

PredictionResult UnixPredictionSink::publish(const Predictions& predictions, Nanoseconds capture_time) {
  ++sequence_;  // every step's number is used, sent or not: the tracker sees the gaps
  static thread_local std::uint8_t buffer[kPredictionMaxBytes];
  const std::size_t n = encode_prediction_datagram(predictions, sequence_, capture_time, buffer, sizeof(buffer));
  const PredictionResult r = send_datagram(buffer, n);
  if (r == PredictionResult::Ok) ++counters_.published;
  return r;
}

PredictionResult UnixPredictionSink::request_view(const ViewRequest& request) {
  ++view_request_sequence_;  // as the predictions': every request's number is used
  std::uint8_t buffer[kViewRequestBytes];
  const std::size_t n = encode_view_request_datagram(request, view_request_sequence_, buffer, sizeof(buffer));
  const PredictionResult r = send_datagram(buffer, n);
  if (r == PredictionResult::Ok) ++counters_.view_requests;
  return r;
}

PredictionResult UnixPredictionSink::send_datagram(const std::uint8_t* buffer, std::size_t n) {
  if (fd_ < 0 || n == 0) {
    ++counters_.errors;
    return PredictionResult::Error;
  }
  // Not connected: a connected datagram socket would not reach a tracker that binds the path
  // again after going away.
  const ssize_t sent = ::sendto(fd_, buffer, n, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr_),
                                sizeof(addr_));
  if (sent == static_cast<ssize_t>(n)) return PredictionResult::Ok;
  if (sent < 0 && (errno == ENOENT || errno == ECONNREFUSED)) {
    ++counters_.no_listener;
    return PredictionResult::NoListener;
  }
  if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++counters_.would_block;
    return PredictionResult::WouldBlock;
  }
  ++counters_.errors;
  return PredictionResult::Error;
}

UnixPredictionReceiver::~UnixPredictionReceiver() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
}

bool UnixPredictionReceiver::open(const std::string& path, std::string& message) {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  const int fd = bound_datagram_socket(path, message);
  if (fd < 0) return false;
  fd_ = fd;
  path_ = path;
  return true;
}

TrackerMessage UnixPredictionReceiver::receive_any(PredictionDatagram& predictions, ViewRequestDatagram& request,
                                                   int timeout_ms) {
  if (fd_ < 0) return TrackerMessage::None;
  static thread_local std::uint8_t buffer[kPredictionMaxBytes + 1];
  for (int k = 0; k < kMaxDatagramsPerPoll; ++k) {
    pollfd pfd{fd_, POLLIN, 0};
    if (::poll(&pfd, 1, timeout_ms) <= 0) return TrackerMessage::None;
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n < 0) return TrackerMessage::None;
    const auto size = static_cast<std::size_t>(n);
    if (decode_prediction_datagram(buffer, size, predictions)) return TrackerMessage::Predictions;
    if (decode_view_request_datagram(buffer, size, request)) {
      ++view_requests_;
      return TrackerMessage::ViewRequest;
    }
    ++malformed_;
  }
  return TrackerMessage::None;
}

bool UnixPredictionReceiver::receive(PredictionDatagram& out, int timeout_ms) {
  for (int k = 0; k < kMaxDatagramsPerPoll; ++k) {
    ViewRequestDatagram request;
    const TrackerMessage m = receive_any(out, request, timeout_ms);
    if (m == TrackerMessage::Predictions) return true;
    if (m == TrackerMessage::None) return false;
    pending_request_ = request;  // kept for take_view_request()
    has_pending_request_ = true;
  }
  return false;
}

bool UnixPredictionReceiver::take_view_request(ViewRequestDatagram& out) {
  if (!has_pending_request_) return false;
  out = pending_request_;
  has_pending_request_ = false;
  return true;
}

}  // namespace vmnav::hal::linux_impl
