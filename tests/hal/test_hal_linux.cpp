// Linux implementations that run on any Linux host (no CAN needed): errno and error-frame
// mapping, feature datagrams over a UNIX socket, the SIGALRM watchdog, real-time setup
// messages, the monotonic clock, and SocketCAN's behaviour on a kernel without CAN.
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <cstring>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <memory>

#include "vmnav/hal/executive.hpp"
#include "vmnav/hal/linux/monotonic_clock.hpp"
#include "vmnav/hal/linux/realtime.hpp"
#include "vmnav/hal/linux/signal_watchdog.hpp"
#include "vmnav/hal/linux/socketcan_port.hpp"
#include "vmnav/hal/linux/statistics_report.hpp"
#include "vmnav/hal/linux/unix_feature_source.hpp"

using namespace vmnav;
using namespace vmnav::hal;
using namespace vmnav::hal::linux_impl;

namespace {

std::string temp_socket_path(const char* tag) {
  return "/tmp/vmnav-test-" + std::string(tag) + "-" + std::to_string(getpid()) + ".sock";
}

TrackedFrame sample_frame(int n, double base) {
  TrackedFrame f;
  f.count = n;
  for (int k = 0; k < n; ++k) {
    f.points[k].id = 1000 + 7 * k;
    f.points[k].xp = Vec2(base + k * 0.1234567890123, 480 - base - k * 1e-9);
  }
  return f;
}

}  // namespace

TEST(SocketCanMapping, SendErrnoToResult) {
  EXPECT_EQ(map_send_errno(ENOBUFS), CanSendResult::WouldBlock);
  EXPECT_EQ(map_send_errno(EAGAIN), CanSendResult::WouldBlock);
  EXPECT_EQ(map_send_errno(ENETDOWN), CanSendResult::Down);
  EXPECT_EQ(map_send_errno(ENODEV), CanSendResult::Down);
  EXPECT_EQ(map_send_errno(ENXIO), CanSendResult::Down);
  EXPECT_EQ(map_send_errno(EINVAL), CanSendResult::Error);
  EXPECT_EQ(map_send_errno(EBADF), CanSendResult::Error);
}

TEST(SocketCanMapping, ErrorFramesToBusState) {
  std::uint8_t d[8] = {};
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorActive, CAN_ERR_FLAG | CAN_ERR_BUSOFF, d),
            CanBusState::BusOff);
  d[1] = CAN_ERR_CRTL_TX_PASSIVE;
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorActive, CAN_ERR_FLAG | CAN_ERR_CRTL, d),
            CanBusState::ErrorPassive);
  d[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorActive, CAN_ERR_FLAG | CAN_ERR_CRTL, d),
            CanBusState::ErrorWarning);
  d[1] = CAN_ERR_CRTL_ACTIVE;
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorPassive, CAN_ERR_FLAG | CAN_ERR_CRTL, d),
            CanBusState::ErrorActive);
  d[1] = 0;
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::BusOff, CAN_ERR_FLAG | CAN_ERR_RESTARTED, d),
            CanBusState::ErrorActive);
  // A protocol error alone does not change the state; a data frame never does.
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorPassive, CAN_ERR_FLAG | CAN_ERR_PROT, d),
            CanBusState::ErrorPassive);
  EXPECT_EQ(bus_state_after_error_frame(CanBusState::ErrorActive, CAN_ERR_BUSOFF, d), CanBusState::ErrorActive);
}

// Every counter of the port reaches the exit summary (receive errors were counted and never
// printed): each one set to a distinct value must appear, with its name.
TEST(StatisticsReport, EveryCanCounterIsPrinted) {
  CanPortCounters c;
  c.sent = 101;
  c.would_block = 102;
  c.deadline_missed = 103;
  c.rejected_bus_off = 104;
  c.rejected_down = 105;
  c.send_errors = 106;
  c.received = 107;
  c.receive_errors = 108;
  c.error_frames = 109;
  c.bus_off_events = 110;
  c.error_passive_events = 111;
  c.receive_overflows = 112;
  static_assert(sizeof(CanPortCounters) == 12 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  char text[1024] = {};
  std::FILE* f = fmemopen(text, sizeof text - 1, "w");
  ASSERT_NE(f, nullptr);
  print_can_counters(f, c, CanBusState::ErrorActive);
  std::fclose(f);
  const std::string s(text);
  for (const char* field : {"sent 101", "would-block 102", "deadline-missed 103", "rejected bus-off 104",
                            "rejected down 105", "send errors 106", "received 107", "receive errors 108",
                            "error frames 109", "bus-off 110", "error-passive 111", "dropped by the kernel 112"})
    EXPECT_NE(s.find(field), std::string::npos) << field << " missing from: " << s;
}

// vmnav-fw's other exit lines: every counter of the feature source, the CAN sink and the
// navigation task, each with its own value (the navigation line lacked the malformed frames and
// the source errors until they moved here).
std::string printed(void (*print)(std::FILE*)) {
  char text[1024] = {};
  std::FILE* f = fmemopen(text, sizeof text - 1, "w");
  if (f == nullptr) return "fmemopen failed";
  print(f);
  std::fclose(f);
  return text;
}

TEST(StatisticsReport, EveryFeatureSinkAndNavigationCounterIsPrinted) {
  static_assert(sizeof(FeatureSourceCounters) == 10 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  static_assert(sizeof(CanSinkCounters) == 7 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  static_assert(sizeof(NavigationTaskCounters) == 14 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  static_assert(sizeof(PredictionSinkCounters) == 5 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  static_assert(sizeof(wire::CommandGateCounters) == 3 * sizeof(std::uint64_t), "a counter added: print it, test it here");
  const std::string features = printed([](std::FILE* f) {
    FeatureSourceCounters c;
    c.datagrams = 201, c.frames = 202, c.dropped_older = 203, c.malformed = 204, c.errors = 205;
    c.sequence_gaps = 206, c.sequence_not_ahead = 207, c.views = 208, c.frames_before_view = 209;
    c.views_unexpected = 210;
    print_feature_counters(f, c);
  });
  for (const char* field : {"201 datagrams", "202 frames handed out", "203 superseded", "204 malformed",
                            "206 missing by sequence", "207 not ahead", "205 receive errors",
                            "208 view datagrams planned from", "209 frames before the view",
                            "210 views while navigating"})
    EXPECT_NE(features.find(field), std::string::npos) << field << " missing from: " << features;
  const std::string output = printed([](std::FILE* f) {
    CanSinkCounters c;
    c.ticks = 301, c.complete_ticks = 302, c.incomplete_ticks = 303;
    c.guard_non_finite = 304, c.guard_out_of_range = 305, c.guard_no_input = 306, c.guard_stopped = 307;
    print_sink_counters(f, c);
  });
  for (const char* field : {"301 ticks", "302 complete", "303 cut short", "1222 sent as zero", "non-finite 304",
                            "out-of-range 305", "no-input 306", "stopped 307"})
    EXPECT_NE(output.find(field), std::string::npos) << field << " missing from: " << output;
  const std::string navigation = printed([](std::FILE* f) {
    NavigationTaskCounters c;
    c.frames = 401, c.no_frame_ticks = 402, c.malformed_frames = 403, c.source_errors = 404;
    c.input_timeouts = 405, c.sink_failures = 406, c.overrun_faults = 407, c.watchdog_faults = 408;
    c.rearms = 409, c.rearms_refused = 410, c.predictions_published = 411, c.prediction_failures = 412;
    c.view_requests = 413, c.view_request_failures = 414;
    NavStatus st;
    st.state = NavState::Fault;
    st.fault = FaultReason::TrackJump;
    st.final_pose_restarts = 415;
    st.deferred_set_changes = 416;
    st.final_pose_refits = 417;
    print_navigation_counters(f, c, st);
  });
  for (const char* field : {"401 frames stepped", "402 ticks without a frame", "403 malformed frames",
                            "404 source errors", "405 input-timeout", "406 sink failures", "407 overrun-streak",
                            "408 watchdog", "409 re-arms", "410 with nothing to lift", "411 predictions published",
                            "412 refused", "413 view requests", "414 refused",
                            "final state fault (fault: tracked points jumped)",
                            "ground pose restarts since the last load 415, refits from the last pose 417",
                            "deferred set changes since the last load 416"})
    EXPECT_NE(navigation.find(field), std::string::npos) << field << " missing from: " << navigation;
  const std::string commands = printed([](std::FILE* f) {
    wire::CommandGateCounters c;
    c.accepted = 501, c.repeats = 502, c.invalid = 503;
    print_command_counters(f, c);
  });
  for (const char* field : {"501 accepted", "502 repeats", "503 invalid"})
    EXPECT_NE(commands.find(field), std::string::npos) << field << " missing from: " << commands;
}

TEST(SocketCanPort, OpenOnAKernelWithoutCanSaysSo) {
  const int probe = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe >= 0) {
    close(probe);
    GTEST_SKIP() << "this kernel has CAN: the no-CAN message is not reachable (the vcan tests cover the port)";
  }
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  EXPECT_EQ(port.open("vcan0", msg), CanOpenResult::NoCanSupport);
  EXPECT_NE(msg.find("no CAN support"), std::string::npos) << msg;
  EXPECT_FALSE(port.is_open());
  CanFrame f;
  EXPECT_EQ(port.send(f, clock.now() + 1000000000), CanSendResult::Error);
  EXPECT_EQ(port.send(f, clock.now() - 1), CanSendResult::DeadlineMissed);
  EXPECT_EQ(port.counters().deadline_missed, 1u);
}

TEST(StatisticsReport, EveryPredictionSinkCounterIsPrinted) {
  const std::string text = printed([](std::FILE* f) {
    PredictionSinkCounters c;
    c.published = 601, c.no_listener = 602, c.would_block = 603, c.errors = 604, c.view_requests = 605;
    print_prediction_counters(f, c);
  });
  for (const char* field : {"601 published", "602 without a listener", "603 queue full", "604 errors",
                            "605 view requests sent"})
    EXPECT_NE(text.find(field), std::string::npos) << field << " missing from: " << text;
}

Predictions sample_predictions(std::vector<PredictedPoint>& pts, Count n) {
  pts.assign(static_cast<std::size_t>(n), PredictedPoint{});
  for (Count k = 0; k < n; ++k) {
    pts[k].id = 1000 + 7 * k;
    pts[k].u = 0.5f + 3.25f * static_cast<float>(k);
    pts[k].v = 479.875f - 1.5f * static_cast<float>(k);
    pts[k].set = static_cast<std::int16_t>(k % 5);
    pts[k].parallax = k % 3 != 0;
  }
  return Predictions{pts.data(), n, 70000};
}

TEST(PredictionDatagram, RoundTripIsExactAndMalformedOnesLeaveTheOutputAlone) {
  std::vector<PredictedPoint> pts;
  const Predictions p = sample_predictions(pts, kMaxPredictedPoints);
  std::vector<std::uint8_t> buf(kPredictionMaxBytes);
  const std::size_t n = encode_prediction_datagram(p, 41, -123456789012345LL, buf.data(), buf.size());
  ASSERT_EQ(n, kPredictionMaxBytes);
  auto d = std::make_unique<PredictionDatagram>();
  ASSERT_TRUE(decode_prediction_datagram(buf.data(), n, *d));
  EXPECT_EQ(d->sequence, 41u);
  EXPECT_EQ(d->capture_time, -123456789012345LL);
  EXPECT_EQ(d->dropped, 0xFFFF);  // saturated
  ASSERT_EQ(d->count, p.count);
  for (Count k = 0; k < p.count; ++k) {
    EXPECT_EQ(d->points[k].id, pts[k].id);
    EXPECT_EQ(d->points[k].u, pts[k].u);  // f32 bits
    EXPECT_EQ(d->points[k].v, pts[k].v);
    EXPECT_EQ(d->points[k].set, pts[k].set);
    EXPECT_EQ(d->points[k].parallax, pts[k].parallax);
  }
  // Header only: no prediction this step (every point tracked, or a fault).
  EXPECT_EQ(encode_prediction_datagram(Predictions{}, 42, 5, buf.data(), buf.size()), kPredictionHeaderBytes);
  ASSERT_TRUE(decode_prediction_datagram(buf.data(), kPredictionHeaderBytes, *d));
  EXPECT_EQ(d->count, 0);
  EXPECT_EQ(d->sequence, 42u);
  // Refused on encode: too small a buffer, a count beyond the capacity, no points.
  EXPECT_EQ(encode_prediction_datagram(p, 1, 0, buf.data(), 100), 0u);
  EXPECT_EQ(encode_prediction_datagram(Predictions{pts.data(), kMaxPredictedPoints + 1, 0}, 1, 0, buf.data(),
                                       buf.size()), 0u);
  EXPECT_EQ(encode_prediction_datagram(Predictions{nullptr, 1, 0}, 1, 0, buf.data(), buf.size()), 0u);
  // Refused on decode, each alone, and the output keeps the last good datagram.
  const std::size_t m = encode_prediction_datagram(sample_predictions(pts, 3), 43, 6, buf.data(), buf.size());
  ASSERT_TRUE(decode_prediction_datagram(buf.data(), m, *d));
  const auto refused = [&](std::size_t offset, std::uint8_t value, std::size_t size) {
    std::vector<std::uint8_t> b(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
    if (offset < b.size()) b[offset] = value;
    const bool ok = decode_prediction_datagram(b.data(), size, *d);
    return !ok && d->sequence == 43u && d->count == 3;
  };
  EXPECT_TRUE(refused(0, 0x00, m));                            // magic
  EXPECT_TRUE(refused(m, 0, m - 1));                           // size short of the count
  EXPECT_TRUE(refused(16, 4, m));                              // count says 4
  EXPECT_TRUE(refused(kPredictionHeaderBytes + 3, 0x80, m));   // a negative id
  {
    std::vector<std::uint8_t> b(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
    b[kPredictionHeaderBytes + 6] = 0x80;  // u of point 0: exponent all ones, a NaN
    b[kPredictionHeaderBytes + 7] = 0x7F;
    EXPECT_FALSE(decode_prediction_datagram(b.data(), m, *d));
    EXPECT_EQ(d->count, 3);
  }
  EXPECT_TRUE(refused(kPredictionHeaderBytes + 14, 0x02, m));  // an undefined flag
  EXPECT_TRUE(refused(kPredictionHeaderBytes + 15, 0x01, m));  // the reserved byte
  EXPECT_FALSE(decode_prediction_datagram(nullptr, m, *d));
}

memory::KeypointList sample_view(int n) {
  memory::KeypointList v;
  v.count = n;
  for (int k = 0; k < n; ++k) {
    v.points[k].u = 0.5f + 3.25f * static_cast<float>(k);
    v.points[k].v = 479.75f - 1.5f * static_cast<float>(k);
    for (Count w = 0; w < memory::kDescriptorWords; ++w)
      v.points[k].descriptor.words[w] = 0x9E3779B9u * static_cast<std::uint32_t>(k * 8 + w + 1);
    v.points[k].debug_id = 5 + k;  // not sent
  }
  return v;
}

TEST(ViewDatagram, RoundTripIsExactAndMalformedOnesLeaveTheOutputAlone) {
  auto v = std::make_unique<memory::KeypointList>(sample_view(memory::kMaxKeypointsPerImage));
  std::vector<std::uint8_t> buf(kViewMaxBytes);
  const std::size_t n = encode_view_datagram(*v, 9, 123456789012LL, buf.data(), buf.size());
  ASSERT_EQ(n, kViewMaxBytes);
  auto d = std::make_unique<memory::KeypointList>();
  std::uint32_t seq = 0;
  Nanoseconds t = 0;
  ASSERT_TRUE(decode_view_datagram(buf.data(), n, *d, seq, t));
  EXPECT_EQ(seq, 9u);
  EXPECT_EQ(t, 123456789012LL);
  ASSERT_EQ(d->count, v->count);
  for (Count k = 0; k < v->count; ++k) {
    EXPECT_EQ(d->points[k].u, v->points[k].u);  // f32 bits
    EXPECT_EQ(d->points[k].v, v->points[k].v);
    for (Count w = 0; w < memory::kDescriptorWords; ++w)
      EXPECT_EQ(d->points[k].descriptor.words[w], v->points[k].descriptor.words[w]);
    EXPECT_EQ(d->points[k].debug_id, memory::kNoDebugId);
  }
  // Refused on encode: too small a buffer, a count beyond the capacity, no buffer.
  EXPECT_EQ(encode_view_datagram(*v, 1, 0, buf.data(), kViewMaxBytes - 1), 0u);
  v->count = memory::kMaxKeypointsPerImage + 1;
  EXPECT_EQ(encode_view_datagram(*v, 1, 0, buf.data(), buf.size()), 0u);
  EXPECT_EQ(encode_view_datagram(sample_view(1), 1, 0, nullptr, buf.size()), 0u);
  // Refused on decode, each alone: the output keeps the last good datagram.
  const std::size_t m = encode_view_datagram(sample_view(3), 10, 6, buf.data(), buf.size());
  ASSERT_EQ(m, kViewHeaderBytes + 3 * kViewKeypointBytes);
  ASSERT_TRUE(decode_view_datagram(buf.data(), m, *d, seq, t));
  const auto refused = [&](std::size_t offset, std::uint8_t value, std::size_t size) {
    std::vector<std::uint8_t> b(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
    if (offset < b.size()) b[offset] = value;
    const bool ok = decode_view_datagram(b.data(), size, *d, seq, t);
    return !ok && seq == 10u && t == 6 && d->count == 3;
  };
  EXPECT_TRUE(refused(0, 0x00, m));       // magic
  EXPECT_TRUE(refused(m, 0, m - 1));      // size short of the count
  EXPECT_TRUE(refused(16, 4, m));         // count says 4
  EXPECT_TRUE(refused(17, 0x01, m));      // count 259 > the capacity
  EXPECT_TRUE(refused(18, 0x01, m));      // the reserved field
  EXPECT_TRUE(refused(kViewHeaderBytes + kViewKeypointBytes + 7, 0xFF, m));  // v of keypoint 1: NaN
  {
    std::vector<std::uint8_t> b(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
    b[kViewHeaderBytes + 2] = 0x80;  // u of keypoint 0: exponent all ones, mantissa 0: inf
    b[kViewHeaderBytes + 3] = 0x7F;
    EXPECT_FALSE(decode_view_datagram(b.data(), m, *d, seq, t));
    EXPECT_EQ(d->count, 3);
  }
  EXPECT_FALSE(decode_view_datagram(nullptr, m, *d, seq, t));
  // A feature datagram is not a view datagram (nor the other way round).
  const std::size_t f = encode_feature_datagram(sample_frame(3, 10), 1, 0, false, buf.data(), buf.size());
  EXPECT_FALSE(decode_view_datagram(buf.data(), f, *d, seq, t));
}

TEST(ViewRequestDatagram, RoundTripIsExactAndMalformedOnesLeaveTheOutputAlone) {
  ViewRequest r;
  r.state = NavState::Fault;
  r.fault = FaultReason::SetLost;
  r.capture_time = -123456789012LL;  // any i64: the tracker's clock
  std::uint8_t buf[kViewRequestBytes + 4] = {};
  ASSERT_EQ(encode_view_request_datagram(r, 0xFFFFFFF0u, buf, sizeof buf), kViewRequestBytes);
  ViewRequestDatagram d;
  ASSERT_TRUE(decode_view_request_datagram(buf, kViewRequestBytes, d));
  EXPECT_EQ(d.sequence, 0xFFFFFFF0u);
  EXPECT_EQ(d.request.state, NavState::Fault);
  EXPECT_EQ(d.request.fault, FaultReason::SetLost);
  EXPECT_EQ(d.request.capture_time, -123456789012LL);
  // Every state and fault code goes through.
  for (int st = 0; st <= static_cast<int>(NavState::Fault); ++st)
    for (int fr = 0; fr <= static_cast<int>(kLastFaultReason); ++fr) {
      ViewRequest q;
      q.state = static_cast<NavState>(st);
      q.fault = static_cast<FaultReason>(fr);
      ViewRequestDatagram e;
      ASSERT_EQ(encode_view_request_datagram(q, 1, buf, sizeof buf), kViewRequestBytes);
      ASSERT_TRUE(decode_view_request_datagram(buf, kViewRequestBytes, e));
      EXPECT_EQ(e.request.state, q.state);
      EXPECT_EQ(e.request.fault, q.fault);
    }
  EXPECT_EQ(encode_view_request_datagram(r, 1, buf, kViewRequestBytes - 1), 0u);
  EXPECT_EQ(encode_view_request_datagram(r, 1, nullptr, sizeof buf), 0u);
  // Refused on decode, each alone: the output keeps the last good datagram.
  ASSERT_EQ(encode_view_request_datagram(r, 10, buf, sizeof buf), kViewRequestBytes);
  ASSERT_TRUE(decode_view_request_datagram(buf, kViewRequestBytes, d));
  const auto refused = [&](std::size_t offset, std::uint8_t value, std::size_t size) {
    std::uint8_t b[kViewRequestBytes + 4] = {};
    std::memcpy(b, buf, sizeof b);
    if (offset < sizeof b) b[offset] = value;
    const bool ok = decode_view_request_datagram(b, size, d);
    return !ok && d.sequence == 10u && d.request.fault == FaultReason::SetLost;
  };
  EXPECT_TRUE(refused(0, 0x00, kViewRequestBytes));   // magic
  EXPECT_TRUE(refused(99, 0, kViewRequestBytes - 1));  // short
  EXPECT_TRUE(refused(99, 0, kViewRequestBytes + 1));  // long
  EXPECT_TRUE(refused(16, static_cast<std::uint8_t>(NavState::Fault) + 1, kViewRequestBytes));  // no such state
  EXPECT_TRUE(refused(17, static_cast<std::uint8_t>(kLastFaultReason) + 1, kViewRequestBytes));  // no such fault
  EXPECT_TRUE(refused(18, 0x01, kViewRequestBytes));  // reserved
  EXPECT_TRUE(refused(19, 0x80, kViewRequestBytes));
  EXPECT_FALSE(decode_view_request_datagram(nullptr, kViewRequestBytes, d));
  // An empty prediction datagram has the same size: the magic tells them apart.
  std::uint8_t p[kPredictionHeaderBytes];
  ASSERT_EQ(encode_prediction_datagram(Predictions{}, 10, 0, p, sizeof p), kViewRequestBytes);
  EXPECT_FALSE(decode_view_request_datagram(p, sizeof p, d));
  auto pd = std::make_unique<PredictionDatagram>();
  EXPECT_FALSE(decode_prediction_datagram(buf, kViewRequestBytes, *pd));
}

TEST(FeatureDatagram, RoundTripIsExact) {
  auto f = std::make_unique<TrackedFrame>(sample_frame(kMaxTrackedPoints, 12.5));
  std::vector<std::uint8_t> buf(kFeatureMaxBytes);
  const std::size_t n = encode_feature_datagram(*f, 77, 123456789012345LL, false, buf.data(), buf.size());
  ASSERT_EQ(n, kFeatureMaxBytes);
  auto g = std::make_unique<TrackedFrame>();
  std::uint32_t seq = 0;
  Nanoseconds t = 0;
  ASSERT_EQ(decode_feature_datagram(buf.data(), n, *g, seq, t), FeatureResult::NewFrame);
  EXPECT_EQ(seq, 77u);
  EXPECT_EQ(t, 123456789012345LL);
  ASSERT_EQ(g->count, f->count);
  for (int k = 0; k < f->count; ++k) {
    EXPECT_EQ(g->points[k].id, f->points[k].id);
    EXPECT_EQ(g->points[k].xp, f->points[k].xp);
  }
  EXPECT_EQ(decode_feature_datagram(buf.data(), n - 1, *g, seq, t), FeatureResult::Malformed);
  buf[0] ^= 1;
  EXPECT_EQ(decode_feature_datagram(buf.data(), n, *g, seq, t), FeatureResult::Malformed);
  EXPECT_EQ(encode_feature_datagram(*f, 1, 0, false, buf.data(), 100), 0u);  // too small
  const std::size_t e = encode_feature_datagram(*f, 9, 0, true, buf.data(), buf.size());
  EXPECT_EQ(e, kFeatureHeaderBytes);
  EXPECT_EQ(decode_feature_datagram(buf.data(), e, *g, seq, t), FeatureResult::EndOfStream);
}

// Bytes sent as one datagram to the source bound at `path`, past UnixFeatureSender's encoder.
bool send_raw_datagram(const std::string& path, const std::uint8_t* data, std::size_t size) {
  const int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
  const bool ok = sendto(fd, data, size, 0, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == static_cast<ssize_t>(size);
  close(fd);
  return ok;
}

TEST(UnixFeatureSource, NewestFrameWinsMalformedCountedEndOfStream) {
  const std::string path = temp_socket_path("features");
  UnixFeatureSource source;
  std::string msg;
  ASSERT_TRUE(source.open(path, msg)) << msg;
  UnixFeatureSender sender;
  ASSERT_TRUE(sender.open(path, msg)) << msg;
  auto frame = std::make_unique<TrackedFrame>();
  Nanoseconds t = 0;
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::NoNewFrame);
  ASSERT_TRUE(sender.send(sample_frame(10, 1), 1, 100));
  ASSERT_TRUE(sender.send(sample_frame(20, 2), 2, 200));
  ASSERT_EQ(source.poll(*frame, t), FeatureResult::NewFrame);
  EXPECT_EQ(frame->count, 20);
  EXPECT_EQ(t, 200);
  EXPECT_EQ(source.last_sequence(), 2u);
  EXPECT_EQ(source.counters().dropped_older, 1u);
  // A garbage datagram: Malformed, counted, the frame untouched.
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  ASSERT_TRUE(send_raw_datagram(path, junk, sizeof(junk)));
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::Malformed);
  EXPECT_EQ(frame->count, 20);
  EXPECT_EQ(source.counters().malformed, 1u);
  ASSERT_TRUE(sender.send(sample_frame(3, 3), 3, 300));
  ASSERT_TRUE(sender.send_end_of_stream(4));
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::NewFrame);  // the last frame first
  EXPECT_EQ(frame->count, 3);
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::EndOfStream);
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::EndOfStream);
}

// vmnav-fw --memory's views: before the first, the feature datagrams belong to no plan; a later
// one (a restarted tracker) is kept, and what follows it waits for the plan from it.
TEST(UnixFeatureSource, TheFirstViewIsWaitedForAndALaterOneWaitsForItsPlan) {
  const std::string path = temp_socket_path("view");
  UnixFeatureSource src;
  std::string msg;
  ASSERT_TRUE(src.open(path, msg)) << msg;
  UnixFeatureSender tx;
  ASSERT_TRUE(tx.open(path, msg)) << msg;
  auto view = std::make_unique<memory::KeypointList>();
  Nanoseconds t = 0;
  EXPECT_EQ(src.wait_for_view(*view, t, 30), ViewWaitResult::Timeout);  // nothing sent
  ASSERT_TRUE(tx.send(sample_frame(4, 1), 1, 10));
  const std::uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  ASSERT_TRUE(send_raw_datagram(path, junk, sizeof(junk)));
  const memory::KeypointList sent = sample_view(memory::kMaxKeypointsPerImage);
  ASSERT_TRUE(tx.send_view(sent, 2, 20));
  ASSERT_TRUE(tx.send(sample_frame(5, 2), 3, 30));
  ASSERT_EQ(src.wait_for_view(*view, t, 1000), ViewWaitResult::View);
  EXPECT_EQ(t, 20);
  ASSERT_EQ(view->count, sent.count);
  EXPECT_EQ(view->points[7].descriptor.words[3], sent.points[7].descriptor.words[3]);
  EXPECT_EQ(src.counters().views, 1u);
  EXPECT_EQ(src.counters().frames_before_view, 1u);
  EXPECT_EQ(src.counters().malformed, 1u);  // the junk
  // The frame after the view is the first the navigator gets.
  auto frame = std::make_unique<TrackedFrame>();
  ASSERT_EQ(src.poll(*frame, t), FeatureResult::NewFrame);
  EXPECT_EQ(frame->count, 5);
  EXPECT_EQ(t, 30);
  // A second view while navigating is dropped and counted (no re-planning), not a frame.
  ASSERT_TRUE(tx.send_view(sent, 4, 40));
  EXPECT_EQ(src.poll(*frame, t), FeatureResult::Malformed);
  EXPECT_EQ(src.counters().views_unexpected, 1u);
  EXPECT_EQ(src.counters().malformed, 1u);
  // With views accepted (a tracker restarts): the frame before the view is handed out, the
  // view is kept, and what follows waits until the new plan took the view.
  src.accept_views(true);
  ASSERT_TRUE(tx.send(sample_frame(6, 3), 5, 50));
  ASSERT_TRUE(tx.send_view(sample_view(9), 6, 60));
  ASSERT_TRUE(tx.send(sample_frame(7, 4), 1, 70));  // the restarted tracker's first frame
  ASSERT_EQ(src.poll(*frame, t), FeatureResult::NewFrame);
  EXPECT_EQ(frame->count, 6);
  EXPECT_TRUE(src.has_pending_view());
  EXPECT_EQ(src.poll(*frame, t), FeatureResult::NoNewFrame);  // held back for the new plan
  ASSERT_TRUE(src.take_view(*view, t));
  EXPECT_EQ(view->count, 9);
  EXPECT_EQ(t, 60);
  EXPECT_FALSE(src.has_pending_view());
  EXPECT_FALSE(src.take_view(*view, t));
  EXPECT_EQ(src.counters().views, 2u);
  ASSERT_EQ(src.poll(*frame, t), FeatureResult::NewFrame);
  EXPECT_EQ(frame->count, 7);
  EXPECT_EQ(t, 70);
  // End of stream before any view.
  UnixFeatureSource src2;
  ASSERT_TRUE(src2.open(path + "2", msg)) << msg;
  UnixFeatureSender tx2;
  ASSERT_TRUE(tx2.open(path + "2", msg)) << msg;
  ASSERT_TRUE(tx2.send_end_of_stream(1));
  EXPECT_EQ(src2.wait_for_view(*view, t, 1000), ViewWaitResult::EndOfStream);
  EXPECT_EQ(src2.wait_for_view(*view, t, 1000), ViewWaitResult::EndOfStream);  // remembered
  UnixFeatureSource closed;
  EXPECT_EQ(closed.wait_for_view(*view, t, 10), ViewWaitResult::Error);
}

// A nonzero reserved field is another format: Malformed. Sequence numbers are counted: the
// values skipped between frames, and frames not ahead of the previous one.
TEST(UnixFeatureSource, ReservedFieldRefusedSequenceGapsCounted) {
  const std::string path = temp_socket_path("features-seq");
  UnixFeatureSource source;
  std::string msg;
  ASSERT_TRUE(source.open(path, msg)) << msg;
  UnixFeatureSender sender;
  ASSERT_TRUE(sender.open(path, msg)) << msg;
  auto frame = std::make_unique<TrackedFrame>();
  Nanoseconds t = 0;
  std::uint8_t buf[kFeatureMaxBytes];
  const std::size_t n = encode_feature_datagram(sample_frame(4, 1), 7, 700, false, buf, sizeof(buf));
  ASSERT_GT(n, 0u);
  buf[18] = 0xEF;
  buf[19] = 0xBE;
  std::uint32_t seq_out = 0;
  EXPECT_EQ(decode_feature_datagram(buf, n, *frame, seq_out, t), FeatureResult::Malformed);
  ASSERT_TRUE(send_raw_datagram(path, buf, n));
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::Malformed);
  EXPECT_EQ(source.counters().malformed, 1u);
  // 10, 11, then 15 (12, 13, 14 missing: 3), then 15 again and 9 (not ahead), then 16 (after
  // a frame not ahead: no gap counted, 10..15 did arrive).
  for (const std::uint32_t seq : {10u, 11u, 15u, 15u, 9u, 16u}) {
    ASSERT_TRUE(sender.send(sample_frame(4, static_cast<double>(seq)), seq, 1000 + seq));
    EXPECT_EQ(source.poll(*frame, t), FeatureResult::NewFrame) << seq;
  }
  EXPECT_EQ(source.counters().sequence_gaps, 3u);
  EXPECT_EQ(source.counters().sequence_not_ahead, 2u);
  EXPECT_EQ(source.counters().frames, 6u);
  // Across the 32-bit wrap: 0xFFFFFFFE is behind 16 (a restart), 0xFFFFFFFF is ahead of it,
  // and 0xFFFFFFFF -> 1 skips one value (0).
  for (const std::uint32_t seq : {0xFFFFFFFEu, 0xFFFFFFFFu}) {
    ASSERT_TRUE(sender.send(sample_frame(4, 1), seq, 5000));
    EXPECT_EQ(source.poll(*frame, t), FeatureResult::NewFrame);
  }
  EXPECT_EQ(source.counters().sequence_not_ahead, 3u);
  EXPECT_EQ(source.counters().sequence_gaps, 3u);
  ASSERT_TRUE(sender.send(sample_frame(4, 1), 1u, 5001));
  EXPECT_EQ(source.poll(*frame, t), FeatureResult::NewFrame);
  EXPECT_EQ(source.counters().sequence_gaps, 4u);
}

TEST(SignalWatchdog, KillsAStalledProcessAndSparesAKickedOne) {
  SignalWatchdog unused;
  EXPECT_EQ(unused.kick(), WatchdogResult::NotStarted);
  EXPECT_EQ(unused.start(0), WatchdogResult::InvalidArgument);
  auto child = [](bool kick) {
    const pid_t pid = fork();
    if (pid == 0) {
      SignalWatchdog wd;
      if (wd.start(50000000) != WatchdogResult::Ok) _exit(3);  // 50 ms
      for (int k = 0; k < 20; ++k) {  // 20 x 10 ms = 200 ms of "ticks"
        usleep(10000);
        if (kick) wd.kick();
      }
      wd.stop();
      _exit(0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return status;
  };
  const int stalled = child(false);
  EXPECT_TRUE(WIFSIGNALED(stalled));
  if (WIFSIGNALED(stalled)) {
    EXPECT_EQ(WTERMSIG(stalled), SIGALRM);
  }
  const int kicked = child(true);
  // Kicks every ~10 ms against a 50 ms timeout: a 40 ms scheduling stall would be needed to
  // fire it (possible but rare on a loaded machine; the stalled case above is the real check).
  EXPECT_TRUE(WIFEXITED(kicked) && WEXITSTATUS(kicked) == 0);
}

TEST(Realtime, RefusalIsReportedNotFatal) {
  // Priority 0 and no mlock: nothing requested, nothing said.
  EXPECT_TRUE(apply_realtime({0, false}).message.empty());
  // In a child (SCHED_FIFO must not leak into the test process): the outcome is either
  // applied or refused with a reason.
  const pid_t pid = fork();
  if (pid == 0) {
    const RealtimeOutcome o = apply_realtime({10, false});
    const bool explained = o.fifo_applied ? o.message.find("applied") != std::string::npos
                                          : o.message.find("not applied") != std::string::npos;
    _exit(explained ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST(MonotonicClock, SleepsToAnAbsoluteTime) {
  MonotonicClock clock;
  const Nanoseconds t0 = clock.now();
  EXPECT_EQ(clock.sleep_until(t0 + 2000000), SleepResult::Ok);
  EXPECT_GE(clock.now(), t0 + 2000000);  // never early (no upper bound: noisy machine)
  EXPECT_EQ(clock.sleep_until(t0), SleepResult::Ok);  // the past: returns at once
}

TEST(MonotonicClock, NeverGoesBackwardsAndCountsNoFailureOnARealClock) {
  MonotonicClock clock;
  Nanoseconds last = clock.now();
  for (int i = 0; i < 1000; ++i) {
    const Nanoseconds t = clock.now();
    EXPECT_GE(t, last);
    last = t;
  }
  EXPECT_GT(last, 0);
  EXPECT_EQ(clock.read_failures(), 0u);
}

// A clock that worked and then cannot be read: the CPU-time clock of a child process, which
// the kernel rejects once the child is reaped. now() returns the last good reading.
TEST(MonotonicClock, AClockThatStopsWorkingHoldsItsLastGoodTime) {
  const pid_t pid = fork();
  if (pid == 0) {
    for (volatile int i = 0; i < 1000000; ++i) {
    }
    for (;;) pause();
  }
  ASSERT_GT(pid, 0);
  clockid_t child_cpu{};
  ASSERT_EQ(clock_getcpuclockid(pid, &child_cpu), 0);
  MonotonicClock clock(child_cpu);
  Nanoseconds alive = clock.now();
  for (int i = 0; i < 2000 && alive == 0; ++i) {  // until the child has run (a held 0 proves nothing)
    usleep(1000);
    alive = clock.now();
  }
  ASSERT_GT(alive, 0);
  EXPECT_EQ(clock.read_failures(), 0u);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_EQ(clock.now(), alive);
  EXPECT_EQ(clock.read_failures(), 1u);
}

// A clock id the kernel rejects (EINVAL): now() holds its last good time (none yet: 0)
// instead of returning an uninitialised or zeroed timespec, counts each failure, and the
// sleep says Error, which stops the executive (ExecutiveStatus::ClockError).
TEST(MonotonicClock, AClockThatCannotBeReadHoldsItsTimeCountsAndRefusesToSleep) {
  MonotonicClock clock(static_cast<clockid_t>(4000));
  EXPECT_EQ(clock.now(), 0);
  EXPECT_EQ(clock.now(), 0);
  EXPECT_EQ(clock.read_failures(), 2u);
  EXPECT_EQ(clock.sleep_until(1000), SleepResult::Error);
  struct CountingTask final : PeriodicTask {
    int ticks{0};
    void read(const TickContext&) override {}
    void update(const TickContext&) override { ++ticks; }
    void write(const TickContext&) override {}
  } task;
  PeriodicExecutive executive(clock);
  EXPECT_EQ(executive.run(task, {1000000, 3}), ExecutiveStatus::ClockError);
  EXPECT_EQ(task.ticks, 0);  // the first sleep fails: nothing runs on a clock it cannot read
}

TEST(UnixPredictionSink, ReachesTheTrackersSocketAndCountsWhenNobodyListens) {
  const std::string path = "/tmp/vmnav-pred-" + std::to_string(getpid()) + ".sock";
  unlink(path.c_str());
  UnixPredictionSink sink;
  std::string msg;
  EXPECT_EQ(sink.publish(Predictions{}, 0), PredictionResult::Error);  // not open
  EXPECT_FALSE(sink.open(std::string(200, 'x'), msg));                 // too long for sun_path
  ASSERT_TRUE(sink.open(path, msg)) << msg;
  std::vector<PredictedPoint> pts;
  EXPECT_EQ(sink.publish(sample_predictions(pts, 5), 10), PredictionResult::NoListener);  // no tracker yet
  {
    UnixPredictionReceiver tracker;
    ASSERT_TRUE(tracker.open(path, msg)) << msg;
    auto d = std::make_unique<PredictionDatagram>();
    EXPECT_FALSE(tracker.receive(*d, 0));  // nothing sent while nobody listened is queued
    EXPECT_EQ(sink.publish(sample_predictions(pts, 5), 20), PredictionResult::Ok);
    ASSERT_TRUE(tracker.receive(*d, 1000));
    EXPECT_EQ(d->sequence, 3u);  // the two steps not delivered used 1 and 2: a gap the tracker sees
    EXPECT_EQ(d->capture_time, 20);
    ASSERT_EQ(d->count, 5);
    EXPECT_EQ(d->points[4].id, pts[4].id);
    EXPECT_TRUE(send_raw_datagram(path, reinterpret_cast<const std::uint8_t*>("junk"), 4));
    EXPECT_EQ(sink.publish(Predictions{}, 30), PredictionResult::Ok);
    ASSERT_TRUE(tracker.receive(*d, 1000));  // the junk is skipped, counted
    EXPECT_EQ(tracker.malformed(), 1u);
    EXPECT_EQ(d->count, 0);
    EXPECT_EQ(d->capture_time, 30);
    // A tracker that does not read: its queue fills, the sink never blocks.
    int full = 0;
    for (int k = 0; k < 100000 && full == 0; ++k)
      full += sink.publish(sample_predictions(pts, kMaxPredictedPoints), 40 + k) == PredictionResult::WouldBlock;
    EXPECT_EQ(full, 1);
  }
  // The tracker went away (its socket file removed): no listener again.
  EXPECT_EQ(sink.publish(Predictions{}, 50), PredictionResult::NoListener);
  EXPECT_EQ(sink.request_view(ViewRequest{}), PredictionResult::NoListener);
  const PredictionSinkCounters& c = sink.counters();
  EXPECT_EQ(c.no_listener, 3u);
  EXPECT_EQ(c.view_requests, 0u);
  EXPECT_EQ(c.would_block, 1u);
  EXPECT_EQ(c.errors, 1u);
  EXPECT_GE(c.published, 3u);
}

// The view requests share the predictions' socket: receive() keeps the newest one it meets on
// its way to a prediction datagram, receive_any() hands out either kind in the order sent.
TEST(UnixPredictionReceiver, ViewRequestsComeInOrderWithThePredictions) {
  const std::string path = "/tmp/vmnav-vreq-" + std::to_string(getpid()) + ".sock";
  unlink(path.c_str());
  UnixPredictionSink sink;
  std::string msg;
  ViewRequest r;
  EXPECT_EQ(sink.request_view(r), PredictionResult::Error);  // not open
  ASSERT_TRUE(sink.open(path, msg)) << msg;
  UnixPredictionReceiver tracker;
  ASSERT_TRUE(tracker.open(path, msg)) << msg;
  auto d = std::make_unique<PredictionDatagram>();
  ViewRequestDatagram q;
  EXPECT_FALSE(tracker.take_view_request(q));
  r.state = NavState::Fault;
  r.fault = FaultReason::SetLost;
  r.capture_time = 70;
  std::vector<PredictedPoint> pts;
  ASSERT_EQ(sink.request_view(r), PredictionResult::Ok);
  r.capture_time = 80;
  ASSERT_EQ(sink.request_view(r), PredictionResult::Ok);
  ASSERT_EQ(sink.publish(sample_predictions(pts, 2), 80), PredictionResult::Ok);
  ASSERT_TRUE(tracker.receive(*d, 1000));
  EXPECT_EQ(d->capture_time, 80);
  ASSERT_TRUE(tracker.take_view_request(q));  // the newest of the two
  EXPECT_EQ(q.sequence, 3u);                 // its own numbers: 2 (the refusal used 1), then 3
  EXPECT_EQ(q.request.capture_time, 80);
  EXPECT_EQ(q.request.fault, FaultReason::SetLost);
  EXPECT_FALSE(tracker.take_view_request(q));  // taken
  EXPECT_EQ(tracker.view_requests(), 2u);
  // receive_any: each kind as it comes; the other output untouched.
  r.state = NavState::Unloaded;
  r.fault = FaultReason::PathNotLoaded;
  r.capture_time = 90;
  ASSERT_EQ(sink.publish(sample_predictions(pts, 3), 90), PredictionResult::Ok);
  ASSERT_EQ(sink.request_view(r), PredictionResult::Ok);
  ViewRequestDatagram any;
  ASSERT_EQ(tracker.receive_any(*d, any, 1000), TrackerMessage::Predictions);
  EXPECT_EQ(d->count, 3);
  EXPECT_EQ(any.sequence, 0u);
  ASSERT_EQ(tracker.receive_any(*d, any, 1000), TrackerMessage::ViewRequest);
  EXPECT_EQ(any.request.state, NavState::Unloaded);
  EXPECT_EQ(any.request.capture_time, 90);
  EXPECT_EQ(d->capture_time, 90);
  EXPECT_EQ(tracker.receive_any(*d, any, 0), TrackerMessage::None);
  EXPECT_EQ(sink.counters().view_requests, 3u);
  EXPECT_EQ(sink.counters().published, 2u);
  EXPECT_EQ(tracker.malformed(), 0u);
}
