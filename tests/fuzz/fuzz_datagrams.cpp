// libFuzzer target: the four datagrams of the tracker's sockets (hal/linux/feature_datagram.hpp):
// the feature and view datagrams vmnav-fw reads (untrusted inputs of the firmware) and the
// prediction and view request datagrams it answers with (untrusted inputs of the tracker).
//
// Input: one mode byte, then the datagram's bytes.
//   bit 0     0: decode_feature_datagram, 1: decode_prediction_datagram (bit 3 clear)
//   bit 3     1: decode_view_datagram (bit 0 clear), decode_view_request_datagram (bit 0 set)
//   bit 1     the right magic is written over bytes 0-3, so that mutations reach the fields
//   bit 2     the count field is set from the size (feature: (size - 20) / 20, prediction:
//             (size - 20) / 16, view: (size - 20) / 40), so that the size check passes more often
//
// Invariants checked:
//   - feature: NewFrame means a count <= kMaxTrackedPoints, the size 20 + 20 count, and a
//     bit-exact round trip (encode_feature_datagram of the decoded frame, sequence and time
//     gives the input back); EndOfStream means the header alone, and re-encodes to it but for
//     the capture time (not part of an end of stream); Malformed leaves the frame untouched;
//   - prediction: true means count <= kMaxPredictedPoints, ids >= 0, finite pixels, and a
//     bit-exact round trip; false leaves the output untouched;
//   - view: true means count <= kMaxKeypointsPerImage, finite pixels, no debug ids, and a
//     bit-exact round trip; false leaves the output untouched;
//   - view request: true means the size 20, a defined state and fault, and a bit-exact round
//     trip; false leaves the output untouched.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "fuzz_check.hpp"
#include "vmnav/hal/linux/feature_datagram.hpp"

using namespace vmnav;
using namespace vmnav::hal;
using namespace vmnav::hal::linux_impl;

namespace {

void put_magic(std::vector<std::uint8_t>& b, std::uint32_t magic) {
  for (std::size_t k = 0; k < 4 && k < b.size(); ++k) b[k] = static_cast<std::uint8_t>(magic >> (8 * k));
}

void put_count(std::vector<std::uint8_t>& b, std::size_t point_bytes) {
  if (b.size() < 18) return;
  const std::size_t count = b.size() >= 20 ? (b.size() - 20) / point_bytes : 0;
  b[16] = static_cast<std::uint8_t>(count & 0xFF);
  b[17] = static_cast<std::uint8_t>((count >> 8) & 0xFF);
}

void check_feature(const std::vector<std::uint8_t>& b) {
  static auto frame = std::make_unique<TrackedFrame>();
  static auto again = std::make_unique<std::uint8_t[]>(kFeatureMaxBytes);
  frame->count = -7;  // a sentinel: Malformed must not touch it
  std::uint32_t seq = 0xDEADBEEF;
  Nanoseconds t = -3;
  const FeatureResult r = decode_feature_datagram(b.data(), b.size(), *frame, seq, t);
  if (r == FeatureResult::NewFrame) {
    VMNAV_FUZZ_CHECK(frame->count >= 0 && frame->count <= kMaxTrackedPoints);
    VMNAV_FUZZ_CHECK(b.size() == kFeatureHeaderBytes + kFeaturePointBytes * static_cast<std::size_t>(frame->count));
    const std::size_t n = encode_feature_datagram(*frame, seq, t, false, again.get(), kFeatureMaxBytes);
    VMNAV_FUZZ_CHECK(n == b.size());
    VMNAV_FUZZ_CHECK(std::memcmp(again.get(), b.data(), n) == 0);
  } else if (r == FeatureResult::EndOfStream) {
    VMNAV_FUZZ_CHECK(b.size() == kFeatureHeaderBytes);
    const std::size_t n = encode_feature_datagram(*frame, seq, 0, true, again.get(), kFeatureMaxBytes);
    VMNAV_FUZZ_CHECK(n == kFeatureHeaderBytes);
    VMNAV_FUZZ_CHECK(std::memcmp(again.get(), b.data(), 8) == 0);
    VMNAV_FUZZ_CHECK(std::memcmp(again.get() + 16, b.data() + 16, 4) == 0);
  } else {
    VMNAV_FUZZ_CHECK(r == FeatureResult::Malformed);
    VMNAV_FUZZ_CHECK(frame->count == -7 && seq == 0xDEADBEEF && t == -3);
  }
}

void check_prediction(const std::vector<std::uint8_t>& b) {
  static auto d = std::make_unique<PredictionDatagram>();
  static auto again = std::make_unique<std::uint8_t[]>(kPredictionMaxBytes);
  d->sequence = 0xDEADBEEF;
  d->count = -7;
  if (!decode_prediction_datagram(b.data(), b.size(), *d)) {
    VMNAV_FUZZ_CHECK(d->sequence == 0xDEADBEEF && d->count == -7);
    return;
  }
  VMNAV_FUZZ_CHECK(d->count >= 0 && d->count <= kMaxPredictedPoints);
  for (Count k = 0; k < d->count; ++k) {
    VMNAV_FUZZ_CHECK(d->points[k].id >= 0);
    VMNAV_FUZZ_CHECK(std::isfinite(d->points[k].u) && std::isfinite(d->points[k].v));
  }
  const std::size_t n = encode_prediction_datagram(Predictions{d->points, d->count, d->dropped}, d->sequence,
                                                   d->capture_time, again.get(), kPredictionMaxBytes);
  VMNAV_FUZZ_CHECK(n == b.size());
  VMNAV_FUZZ_CHECK(std::memcmp(again.get(), b.data(), n) == 0);
}

void check_view(const std::vector<std::uint8_t>& b) {
  static auto v = std::make_unique<memory::KeypointList>();
  static auto again = std::make_unique<std::uint8_t[]>(kViewMaxBytes);
  v->count = -7;
  std::uint32_t seq = 0xDEADBEEF;
  Nanoseconds t = -3;
  if (!decode_view_datagram(b.data(), b.size(), *v, seq, t)) {
    VMNAV_FUZZ_CHECK(v->count == -7 && seq == 0xDEADBEEF && t == -3);
    return;
  }
  VMNAV_FUZZ_CHECK(v->count >= 0 && v->count <= memory::kMaxKeypointsPerImage);
  for (Count k = 0; k < v->count; ++k) {
    VMNAV_FUZZ_CHECK(std::isfinite(v->points[k].u) && std::isfinite(v->points[k].v));
    VMNAV_FUZZ_CHECK(v->points[k].debug_id == memory::kNoDebugId);
  }
  const std::size_t n = encode_view_datagram(*v, seq, t, again.get(), kViewMaxBytes);
  VMNAV_FUZZ_CHECK(n == b.size());
  VMNAV_FUZZ_CHECK(std::memcmp(again.get(), b.data(), n) == 0);
}

void check_view_request(const std::vector<std::uint8_t>& b) {
  ViewRequestDatagram d;
  d.sequence = 0xDEADBEEF;
  d.request.capture_time = -3;
  if (!decode_view_request_datagram(b.data(), b.size(), d)) {
    VMNAV_FUZZ_CHECK(d.sequence == 0xDEADBEEF && d.request.capture_time == -3);
    return;
  }
  VMNAV_FUZZ_CHECK(b.size() == kViewRequestBytes);
  VMNAV_FUZZ_CHECK(static_cast<int>(d.request.state) <= static_cast<int>(NavState::Fault));
  VMNAV_FUZZ_CHECK(static_cast<int>(d.request.fault) <= static_cast<int>(kLastFaultReason));
  std::uint8_t again[kViewRequestBytes];
  const std::size_t n = encode_view_request_datagram(d.request, d.sequence, again, sizeof again);
  VMNAV_FUZZ_CHECK(n == b.size());
  VMNAV_FUZZ_CHECK(std::memcmp(again, b.data(), n) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0];
  std::vector<std::uint8_t> b(data + 1, data + size);
  const bool view = (mode & 9) == 8;
  const bool view_request = (mode & 9) == 9;
  const bool prediction = (mode & 9) == 1;
  if (mode & 2)
    put_magic(b, view_request ? kViewRequestMagic : view ? kViewMagic : prediction ? kPredictionMagic : kFeatureMagic);
  // (a view request has no count: bit 2 leaves it as it is)
  if ((mode & 4) && !view_request)
    put_count(b, view ? kViewKeypointBytes : prediction ? kPredictionPointBytes : kFeaturePointBytes);
  if (view_request)
    check_view_request(b);
  else if (view)
    check_view(b);
  else if (prediction)
    check_prediction(b);
  else
    check_feature(b);
  return 0;
}
