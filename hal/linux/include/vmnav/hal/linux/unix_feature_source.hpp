// vmnav/hal/linux/unix_feature_source.hpp -- FeatureSource on a UNIX datagram socket bound
// at a path: each datagram is one frame (feature_datagram.hpp). Non-blocking; poll() drains
// up to 64 pending datagrams and returns the newest valid frame (older ones are counted as
// dropped). Also a sender, for simulators and tests; and the way back, the predictions of each
// step to the tracker's own socket (UnixPredictionSink, UnixPredictionReceiver).
#pragma once

#include <sys/un.h>

#include <cstdint>
#include <string>

#include "vmnav/hal/feature_source.hpp"
#include "vmnav/hal/prediction_sink.hpp"
#include "vmnav/hal/linux/feature_datagram.hpp"

namespace vmnav::hal::linux_impl {

struct FeatureSourceCounters {
  std::uint64_t datagrams{0};
  std::uint64_t frames{0};          ///< frames returned by poll()
  std::uint64_t dropped_older{0};   ///< valid frames superseded by a newer one in one poll
  std::uint64_t malformed{0};       ///< wrong size, magic or reserved field (dropped)
  std::uint64_t errors{0};
  /// Sequence numbers of the valid frames: values skipped between consecutive frames (frames
  /// the sender sent or meant to send that never arrived), and frames whose number is not
  /// ahead of the previous one (a duplicate, a reordering, a restarted sender; the step after
  /// such a frame counts no gap). Counted only.
  std::uint64_t sequence_gaps{0};
  std::uint64_t sequence_not_ahead{0};
  std::uint64_t views{0};               ///< view datagrams taken (wait_for_view(), take_view())
  std::uint64_t frames_before_view{0};  ///< feature datagrams wait_for_view() dropped (no plan yet)
  std::uint64_t views_unexpected{0};    ///< view datagrams poll() dropped (accept_views off)
};

/// What UnixFeatureSource::wait_for_view() found.
enum class ViewWaitResult : std::uint8_t {
  View,         ///< a view datagram, decoded
  Timeout,      ///< none within the time
  EndOfStream,  ///< the sender ended the stream first
  Error,        ///< not open, or recv / poll failed
};
const char* to_string(ViewWaitResult r);

class UnixFeatureSource final : public FeatureSource {
 public:
  ~UnixFeatureSource();
  /// Binds a SOCK_DGRAM socket at `path` (a stale socket file there is removed first).
  bool open(const std::string& path, std::string& message);
  void close();
  FeatureResult poll(TrackedFrame& frame, Nanoseconds& capture_time) override;
  /// Blocks up to timeout_ms for a view datagram (vmnav-fw --memory, before its first tick).
  /// Feature datagrams that come first are dropped and counted (frames_before_view: they
  /// belong to no plan yet), malformed ones counted; end of stream is remembered, as poll()'s.
  ViewWaitResult wait_for_view(memory::KeypointList& view, Nanoseconds& capture_time, int timeout_ms);
  /// On (vmnav-fw --memory): a view datagram poll() meets is kept for a new plan (the tracker
  /// restarted: its ids restart with that view). poll() hands out the frame received before
  /// it, if any, and reads nothing more until take_view(): what follows belongs to the new
  /// plan. Off (default): such a datagram is dropped and counted (views_unexpected).
  void accept_views(bool on) { accept_views_ = on; }
  /// A view kept by poll() waits for take_view().
  bool has_pending_view() const { return has_pending_view_; }
  /// Moves the kept view out (false, nothing written, when there is none).
  bool take_view(memory::KeypointList& view, Nanoseconds& capture_time);
  const FeatureSourceCounters& counters() const { return counters_; }
  std::uint32_t last_sequence() const { return last_sequence_; }

 private:
  int fd_{-1};
  std::string path_;
  FeatureSourceCounters counters_{};
  std::uint32_t last_sequence_{0};
  bool has_sequence_{false};
  bool sequence_continuous_{false};  ///< the last frame was ahead of the one before
  bool ended_{false};
  bool accept_views_{false};
  bool has_pending_view_{false};
  memory::KeypointList pending_view_{};
  Nanoseconds pending_view_time_{0};
};

/// The other end: sends datagrams to a bound UnixFeatureSource.
class UnixFeatureSender {
 public:
  ~UnixFeatureSender();
  bool open(const std::string& path, std::string& message);
  /// Returns false when the datagram could not be sent (peer gone, queue full).
  bool send(const TrackedFrame& frame, std::uint32_t sequence, Nanoseconds capture_time);
  bool send_end_of_stream(std::uint32_t sequence);
  /// The tracker's first view with descriptors (a view datagram).
  bool send_view(const memory::KeypointList& view, std::uint32_t sequence, Nanoseconds capture_time);

 private:
  int fd_{-1};
};

struct PredictionSinkCounters {
  std::uint64_t published{0};    ///< datagrams the kernel took
  std::uint64_t no_listener{0};  ///< no socket bound at the path (ENOENT, ECONNREFUSED)
  std::uint64_t would_block{0};  ///< the tracker's queue full (EAGAIN, ENOBUFS)
  std::uint64_t errors{0};       ///< any other failure, or publish() before open()
};

/// PredictionSink sending each step's predictions as one datagram (feature_datagram.hpp) to
/// the UNIX datagram socket bound at a path: the tracker's. Non-blocking (MSG_DONTWAIT): a
/// slow or absent tracker costs a counted drop, never a late tick. Nobody needs to listen at
/// open(); a tracker may bind the path, go away and come back at any time.
class UnixPredictionSink final : public PredictionSink {
 public:
  ~UnixPredictionSink();
  /// An unbound SOCK_DGRAM socket that sends to `path` (false: path too long, no socket).
  bool open(const std::string& path, std::string& message);
  PredictionResult publish(const Predictions& predictions, Nanoseconds capture_time) override;
  const PredictionSinkCounters& counters() const { return counters_; }

 private:
  int fd_{-1};
  sockaddr_un addr_{};  ///< the tracker's path, built once by open()
  std::uint32_t sequence_{0};
  PredictionSinkCounters counters_{};
};

/// The tracker's end: binds the path and receives prediction datagrams.
class UnixPredictionReceiver {
 public:
  ~UnixPredictionReceiver();
  /// Binds a SOCK_DGRAM socket at `path` (a stale socket file there is removed first).
  bool open(const std::string& path, std::string& message);
  /// Waits up to timeout_ms (0: not at all) for one datagram; true when a valid one was
  /// decoded into `out`. Malformed datagrams are counted and skipped.
  bool receive(PredictionDatagram& out, int timeout_ms);
  std::uint64_t malformed() const { return malformed_; }

 private:
  int fd_{-1};
  std::string path_;
  std::uint64_t malformed_{0};
};

}  // namespace vmnav::hal::linux_impl
