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
  std::uint64_t view_requests{0};  ///< view request datagrams the kernel took (the three
                                   ///< counters above count these too)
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
  /// A view request datagram to the same socket (its own sequence numbers, +1 per request).
  PredictionResult request_view(const ViewRequest& request) override;
  const PredictionSinkCounters& counters() const { return counters_; }

 private:
  PredictionResult send_datagram(const std::uint8_t* buffer, std::size_t n);
  int fd_{-1};
  sockaddr_un addr_{};  ///< the tracker's path, built once by open()
  std::uint32_t sequence_{0};
  std::uint32_t view_request_sequence_{0};
  PredictionSinkCounters counters_{};
};

/// What UnixPredictionReceiver::receive_any() received.
enum class TrackerMessage : std::uint8_t {
  None,         ///< nothing valid within the time (or not open, or recv / poll failed)
  Predictions,  ///< a prediction datagram
  ViewRequest,  ///< a view request datagram: vmnav-fw asks for a view to plan from
};

/// The tracker's end: binds the path and receives prediction datagrams.
class UnixPredictionReceiver {
 public:
  ~UnixPredictionReceiver();
  /// Binds a SOCK_DGRAM socket at `path` (a stale socket file there is removed first).
  bool open(const std::string& path, std::string& message);
  /// Waits up to timeout_ms (0: not at all) for one valid datagram of either kind, decoded
  /// into `predictions` or `request` (the other left as it was). Malformed datagrams are
  /// counted and skipped (at most 64 read a call).
  TrackerMessage receive_any(PredictionDatagram& predictions, ViewRequestDatagram& request, int timeout_ms);
  /// Waits up to timeout_ms (0: not at all) for a prediction datagram; true when a valid one
  /// was decoded into `out`. A view request met on the way is kept for take_view_request()
  /// (the newest), malformed datagrams are counted and skipped; each wait is timeout_ms.
  bool receive(PredictionDatagram& out, int timeout_ms);
  /// The newest view request receive() met (false, nothing written, when none is kept).
  bool take_view_request(ViewRequestDatagram& out);
  std::uint64_t malformed() const { return malformed_; }
  std::uint64_t view_requests() const { return view_requests_; }  ///< valid ones received

 private:
  int fd_{-1};
  std::string path_;
  std::uint64_t malformed_{0};
  std::uint64_t view_requests_{0};
  bool has_pending_request_{false};
  ViewRequestDatagram pending_request_{};
};

}  // namespace vmnav::hal::linux_impl
