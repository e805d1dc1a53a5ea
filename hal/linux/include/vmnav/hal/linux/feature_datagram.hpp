// vmnav/hal/linux/feature_datagram.hpp -- the feature datagram: one camera frame of tracked
// points, as a simulator (or an external tracker) sends it to vmnav-fw over a UNIX datagram
// socket. Layout (docs/wire-format.md, "Feature datagram"), little-endian:
//   0  u32 magic 0x31464D56 ("VMF1")     4  u32 sequence number
//   8  i64 capture time [ns]             16 u16 point count (0xFFFF: end of stream)
//   18 u16 reserved (0)                  20 count x { i32 id, f64 u [px], f64 v [px] }
// and the prediction datagram, the answer vmnav-fw sends the tracker after each step
// (docs/wire-format.md, "Prediction datagram"), little-endian:
//   0  u32 magic 0x31504D56 ("VMP1")     4  u32 sequence number (+1 per step published)
//   8  i64 capture time [ns] of the frame stepped   16 u16 point count (<= kMaxPredictedPoints)
//   18 u16 predictions dropped that step (saturated at 0xFFFF)
//   20 count x { i32 id, f32 u [px], f32 v [px], i16 set, u8 flags (bit 0: parallax), u8 0 }
// and the view datagram, the tracker's first view with descriptors, from which vmnav-fw
// --memory localizes the robot and plans (docs/wire-format.md, "View datagram"), little-endian:
//   0  u32 magic 0x31564D56 ("VMV1")     4  u32 sequence number
//   8  i64 capture time [ns]             16 u16 keypoint count (<= kMaxKeypointsPerImage)
//   18 u16 reserved (0)                  20 count x { f32 u [px], f32 v [px], 8 x u32 descriptor }
// The plan labels keypoint k of that view k (memory::PathLabeling::ChainFresh): a tracker
// started on those keypoints reports keypoint k as id k in its feature datagrams.
// And the view request, vmnav-fw's ask for such a view when the navigator cannot go on from
// tracking (docs/wire-format.md, "View request datagram"), on the predictions' socket:
//   0  u32 magic 0x31524D56 ("VMR1")     4  u32 sequence number (+1 per request)
//   8  i64 capture time [ns] of the frame stepped   16 u8 state, 17 u8 fault (status codes)
//   18 u16 reserved (0)
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/core/memory/memory_types.hpp"
#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/hal/feature_source.hpp"
#include "vmnav/hal/prediction_sink.hpp"

namespace vmnav::hal::linux_impl {

constexpr std::uint32_t kFeatureMagic = 0x31464D56;
constexpr std::uint16_t kFeatureEndOfStream = 0xFFFF;
constexpr std::size_t kFeatureHeaderBytes = 20;
constexpr std::size_t kFeaturePointBytes = 20;
constexpr std::size_t kFeatureMaxBytes =
    kFeatureHeaderBytes + kFeaturePointBytes * static_cast<std::size_t>(kMaxTrackedPoints);

/// Writes a datagram; returns its size, or 0 if `capacity` is too small or count is out of
/// range. end_of_stream: a header-only datagram that ends the stream.
std::size_t encode_feature_datagram(const TrackedFrame& frame, std::uint32_t sequence,
                                    Nanoseconds capture_time, bool end_of_stream,
                                    std::uint8_t* buffer, std::size_t capacity);

/// Parses a datagram: NewFrame (frame, sequence, capture_time filled), EndOfStream, or
/// Malformed (bad magic, size not matching the count, count > kMaxTrackedPoints).
FeatureResult decode_feature_datagram(const std::uint8_t* buffer, std::size_t size,
                                      TrackedFrame& frame, std::uint32_t& sequence,
                                      Nanoseconds& capture_time);

constexpr std::uint32_t kPredictionMagic = 0x31504D56;
constexpr std::size_t kPredictionHeaderBytes = 20;
constexpr std::size_t kPredictionPointBytes = 16;
constexpr std::size_t kPredictionMaxBytes =
    kPredictionHeaderBytes + kPredictionPointBytes * static_cast<std::size_t>(kMaxPredictedPoints);
constexpr std::uint8_t kPredictionFlagParallax = 0x01;

/// A decoded prediction datagram.
struct PredictionDatagram {
  std::uint32_t sequence{0};
  Nanoseconds capture_time{0};
  Count count{0};
  Count dropped{0};
  PredictedPoint points[kMaxPredictedPoints]{};
};

/// Writes a datagram; returns its size, or 0 if `capacity` is too small, count is outside
/// [0, kMaxPredictedPoints] or points is null with count > 0. dropped is saturated at 0xFFFF.
std::size_t encode_prediction_datagram(const Predictions& predictions, std::uint32_t sequence,
                                       Nanoseconds capture_time, std::uint8_t* buffer, std::size_t capacity);

/// Parses a datagram into `out`; false (out unchanged) when it is malformed: bad magic, size
/// not matching the count, count > kMaxPredictedPoints, a negative id, a pixel that is not
/// finite, or a flag / reserved bit set that version 1 does not define.
bool decode_prediction_datagram(const std::uint8_t* buffer, std::size_t size, PredictionDatagram& out);

constexpr std::uint32_t kViewMagic = 0x31564D56;
constexpr std::size_t kViewHeaderBytes = 20;
constexpr std::size_t kViewKeypointBytes = 8 + 4 * static_cast<std::size_t>(memory::kDescriptorWords);
constexpr std::size_t kViewMaxBytes =
    kViewHeaderBytes + kViewKeypointBytes * static_cast<std::size_t>(memory::kMaxKeypointsPerImage);
static_assert(kViewKeypointBytes == 40, "wire layout");

/// Writes a view datagram; returns its size, or 0 if `buffer` is null, `capacity` too small or
/// view.count outside [0, kMaxKeypointsPerImage]. The debug ids are not sent.
std::size_t encode_view_datagram(const memory::KeypointList& view, std::uint32_t sequence,
                                 Nanoseconds capture_time, std::uint8_t* buffer, std::size_t capacity);

/// Parses a view datagram into `view` (debug ids kNoDebugId); false (view, sequence and
/// capture_time unchanged) when it is malformed: bad magic, size not matching the count,
/// count > kMaxKeypointsPerImage, a pixel that is not finite, the reserved field not 0.
bool decode_view_datagram(const std::uint8_t* buffer, std::size_t size, memory::KeypointList& view,
                          std::uint32_t& sequence, Nanoseconds& capture_time);

constexpr std::uint32_t kViewRequestMagic = 0x31524D56;
constexpr std::size_t kViewRequestBytes = 20;

/// A decoded view request datagram.
struct ViewRequestDatagram {
  std::uint32_t sequence{0};
  ViewRequest request{};
};

/// Writes a view request datagram; returns its size (kViewRequestBytes), or 0 if `buffer` is
/// null or `capacity` too small.
std::size_t encode_view_request_datagram(const ViewRequest& request, std::uint32_t sequence,
                                         std::uint8_t* buffer, std::size_t capacity);

/// Parses a view request datagram into `out`; false (out unchanged) when it is malformed: bad
/// magic, a size other than kViewRequestBytes, a state or fault code that the status frame
/// does not define, the reserved field not 0.
bool decode_view_request_datagram(const std::uint8_t* buffer, std::size_t size, ViewRequestDatagram& out);

}  // namespace vmnav::hal::linux_impl
