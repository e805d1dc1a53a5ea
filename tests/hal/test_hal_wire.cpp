// Wire format: CRC-8/AUTOSAR, frame layout, quantization, guard, decoding and its rejections;
// the operator command frame and its gate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "vmnav/wire/crc8.hpp"
#include "vmnav/wire/operator_command.hpp"
#include "vmnav/wire/wire_format.hpp"

using namespace vmnav;
using namespace vmnav::wire;

namespace {

StatusReport sample_report() {
  StatusReport r;
  r.state = NavState::Navigating;
  r.fault = FaultReason::None;
  r.interest_set = 5;
  r.visible_count = 37;
  r.overrun_count = 513;
  r.flags = kFlagStepped;
  return r;
}

TickFrames encode(const Vec6& v, std::uint8_t counter = 7, OutputGuard forced = OutputGuard::None,
                  const WireConfig& c = WireConfig{}) {
  TickFrames f;
  EXPECT_EQ(encode_tick(c, v, sample_report(), counter, forced, f), WireStatus::Ok);
  return f;
}

}  // namespace

TEST(Crc8Autosar, CheckValueOf123456789) {
  const char* msg = "123456789";
  EXPECT_EQ(crc8_autosar(reinterpret_cast<const std::uint8_t*>(msg), 9), kCrc8AutosarCheck);
  EXPECT_EQ(kCrc8AutosarCheck, 0xDF);
}

TEST(Crc8Autosar, IncrementalEqualsOneShotAndEmptyIsZero) {
  const std::uint8_t data[] = {0x00, 0xFF, 0x55, 0x11, 0x92, 0x3A};
  std::uint8_t reg = crc8_autosar_update(kCrc8AutosarInit, data, 2);
  reg = crc8_autosar_update(reg, data + 2, 4);
  EXPECT_EQ(static_cast<std::uint8_t>(reg ^ kCrc8AutosarXorOut), crc8_autosar(data, 6));
  EXPECT_EQ(crc8_autosar(nullptr, 0), 0x00);  // 0xFF ^ 0xFF
  // AUTOSAR SWS CRC-8/0x2F examples: 00 00 00 00 -> 0x12, F2 01 83 -> 0xC2.
  const std::uint8_t zeros[4] = {0, 0, 0, 0};
  EXPECT_EQ(crc8_autosar(zeros, 4), 0x12);
  const std::uint8_t ex[3] = {0xF2, 0x01, 0x83};
  EXPECT_EQ(crc8_autosar(ex, 3), 0xC2);
}

TEST(WireFormat, LinearAndAngularFramesLayoutLittleEndian) {
  Vec6 v;
  v << 0.25, -0.5, 0.0001, 1.0, -1.2345, 0;
  const TickFrames f = encode(v, 42);
  EXPECT_EQ(f.guard, OutputGuard::None);
  EXPECT_EQ(f.linear.id, kDefaultLinearId);
  EXPECT_EQ(f.angular.id, kDefaultAngularId);
  EXPECT_EQ(f.status.id, kDefaultStatusId);
  EXPECT_EQ(f.linear.length, 8);
  EXPECT_EQ(f.linear.data[1], 42);
  EXPECT_EQ(f.angular.data[1], 42);
  EXPECT_EQ(f.status.data[1], 42);
  // 0.25 m/s = 2500 = 0x09C4 -> C4 09; -0.5 = -5000 = 0xEC78 -> 78 EC; 1 LSB -> 01 00
  const std::uint8_t lin[6] = {0xC4, 0x09, 0x78, 0xEC, 0x01, 0x00};
  EXPECT_EQ(std::memcmp(&f.linear.data[2], lin, 6), 0);
  // 1.0 = 10000 = 0x2710; -1.2345 = -12345 = 0xCFC7
  const std::uint8_t ang[6] = {0x10, 0x27, 0xC7, 0xCF, 0x00, 0x00};
  EXPECT_EQ(std::memcmp(&f.angular.data[2], ang, 6), 0);
}

TEST(WireFormat, CrcCoversTheCanIdAsDataId) {
  const TickFrames f = encode(Vec6::Constant(0.1));
  std::uint8_t bytes[9] = {static_cast<std::uint8_t>(kDefaultLinearId & 0xFF),
                           static_cast<std::uint8_t>(kDefaultLinearId >> 8)};
  std::memcpy(&bytes[2], &f.linear.data[1], 7);
  EXPECT_EQ(f.linear.data[0], crc8_autosar(bytes, 9));
  // The same payload presented under the angular id fails the check.
  CanFrame moved = f.linear;
  moved.id = kDefaultAngularId;
  VectorFrame out;
  EXPECT_EQ(decode_vector_frame(moved, kDefaultAngularId, out), DecodeResult::BadCrc);
}

TEST(WireFormat, QuantizationRoundsHalfAwayFromZeroAndDecodesBack) {
  Vec6 v;
  v << 0.00005, -0.00005, 0.00004999, 1.99995, -1.99995, 0.123456;
  const TickFrames f = encode(v);
  VectorFrame lin, ang;
  ASSERT_EQ(decode_vector_frame(f.linear, kDefaultLinearId, lin), DecodeResult::Ok);
  ASSERT_EQ(decode_vector_frame(f.angular, kDefaultAngularId, ang), DecodeResult::Ok);
  EXPECT_EQ(lin.raw[0], 1);
  EXPECT_EQ(lin.raw[1], -1);
  EXPECT_EQ(lin.raw[2], 0);
  EXPECT_EQ(ang.raw[0], 20000);
  EXPECT_EQ(ang.raw[1], -20000);
  EXPECT_EQ(ang.raw[2], 1235);
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(lin.value[k], f.sent[k]);
    EXPECT_DOUBLE_EQ(ang.value[k], f.sent[3 + k]);
    EXPECT_LE(std::abs(f.sent[k] - v[k]), 0.5 * kVelocityLsb + 1e-12);
  }
}

TEST(WireFormat, NonFiniteIsNeverEncodedAndStatusSaysWhy) {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    for (int k = 0; k < 6; ++k) {
      Vec6 v = Vec6::Constant(0.1);
      v[k] = bad;
      const TickFrames f = encode(v);
      EXPECT_EQ(f.guard, OutputGuard::NonFinite);
      EXPECT_TRUE(f.sent.isZero(0));
      for (int b = 2; b < 8; ++b) {
        EXPECT_EQ(f.linear.data[b], 0);
        EXPECT_EQ(f.angular.data[b], 0);
      }
      StatusFrame s;
      ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok);
      EXPECT_EQ(s.guard, static_cast<std::uint8_t>(OutputGuard::NonFinite));
    }
  }
}

TEST(WireFormat, OutOfRangeIsZeroedAndLimitsAreConfigurable) {
  WireConfig c;
  c.max_linear = 0.5;
  c.max_angular = 1.0;
  Vec6 ok_v;
  ok_v << 0.5, -0.5, 0, 1.0, -1.0, 0;
  EXPECT_EQ(encode(ok_v, 0, OutputGuard::None, c).guard, OutputGuard::None);
  Vec6 over = ok_v;
  over[1] = -0.50001;
  TickFrames f = encode(over, 0, OutputGuard::None, c);
  EXPECT_EQ(f.guard, OutputGuard::OutOfRange);
  EXPECT_TRUE(f.sent.isZero(0));
  over = ok_v;
  over[5] = 1.1;
  EXPECT_EQ(encode(over, 0, OutputGuard::None, c).guard, OutputGuard::OutOfRange);
}

TEST(WireFormat, ForcedGuardSendsZero) {
  const TickFrames f = encode(Vec6::Constant(0.3), 9, OutputGuard::NoInput);
  EXPECT_EQ(f.guard, OutputGuard::NoInput);
  EXPECT_TRUE(f.sent.isZero(0));
}

TEST(WireFormat, InvalidConfigsAreRefused) {
  TickFrames f;
  WireConfig c;
  c.status_id = c.linear_id;
  EXPECT_EQ(encode_tick(c, Vec6::Zero(), StatusReport{}, 0, OutputGuard::None, f), WireStatus::InvalidConfig);
  c = WireConfig{};
  c.angular_id = 0x800;
  EXPECT_EQ(validate(c), WireStatus::InvalidConfig);
  c = WireConfig{};
  c.max_linear = 3.3;
  EXPECT_EQ(validate(c), WireStatus::InvalidConfig);
  c.max_linear = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validate(c), WireStatus::InvalidConfig);
  c.max_linear = 0;
  EXPECT_EQ(validate(c), WireStatus::InvalidConfig);
  c = WireConfig{};
  c.linear_id = 0x7FF;
  c.angular_id = 0x000;
  c.status_id = 0x10;
  EXPECT_EQ(validate(c), WireStatus::Ok);
}

TEST(WireFormat, StatusFramePacksEveryField) {
  const TickFrames f = encode(Vec6::Zero(), 200);
  StatusFrame s;
  ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok);
  EXPECT_EQ(s.counter, 200);
  EXPECT_EQ(s.state, static_cast<std::uint8_t>(NavState::Navigating));
  EXPECT_EQ(s.fault, static_cast<std::uint8_t>(FaultReason::None));
  EXPECT_EQ(s.guard, 0);
  EXPECT_EQ(s.flags, kFlagStepped);
  EXPECT_EQ(s.interest_set, 5);
  EXPECT_EQ(s.visible_count, 37);
  EXPECT_EQ(s.overrun_count, 513);
}

TEST(WireFormat, StatusFieldsSaturate) {
  StatusReport r;
  r.state = NavState::Fault;
  r.fault = FaultReason::LawFailure;
  r.interest_set = 1000;
  r.visible_count = 999;
  r.overrun_count = 70000;
  TickFrames f;
  ASSERT_EQ(encode_tick(WireConfig{}, Vec6::Zero(), r, 1, OutputGuard::None, f), WireStatus::Ok);
  StatusFrame s;
  ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok);
  EXPECT_EQ(s.interest_set, 127);
  EXPECT_EQ(s.visible_count, 255);
  EXPECT_EQ(s.overrun_count, 65535);
  r.interest_set = -5;
  r.visible_count = -3;
  ASSERT_EQ(encode_tick(WireConfig{}, Vec6::Zero(), r, 1, OutputGuard::None, f), WireStatus::Ok);
  ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok);
  EXPECT_EQ(s.interest_set, -1);
  EXPECT_EQ(s.visible_count, 0);
}

// Every state and every fault code the navigator can report reaches the receiver (the bound
// once stopped at LawFailure and dropped the Resuming heartbeats); the next code is refused.
TEST(WireFormat, EveryNavStateAndFaultReasonRoundTrips) {
  int checked = 0;
  for (unsigned st = 0; st <= static_cast<unsigned>(NavState::Fault); ++st) {
    for (unsigned fr = 0; fr <= static_cast<unsigned>(kLastFaultReason); ++fr) {
      StatusReport r;
      r.state = static_cast<NavState>(st);
      r.fault = static_cast<FaultReason>(fr);
      TickFrames f;
      ASSERT_EQ(encode_tick(WireConfig{}, Vec6::Zero(), r, 1, OutputGuard::None, f), WireStatus::Ok);
      StatusFrame s;
      ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok)
          << "state " << st << " fault " << fr << " (" << to_string(r.fault) << ")";
      EXPECT_EQ(s.state, st);
      EXPECT_EQ(s.fault, fr);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5 * (static_cast<int>(kLastFaultReason) + 1));
  StatusReport r;
  TickFrames f;
  ASSERT_EQ(encode_tick(WireConfig{}, Vec6::Zero(), r, 1, OutputGuard::None, f), WireStatus::Ok);
  CanFrame beyond = f.status;
  beyond.data[3] = static_cast<std::uint8_t>((beyond.data[3] & 0xF0u) |
                                             (static_cast<unsigned>(kLastFaultReason) + 1u));
  beyond.data[0] = frame_crc(beyond.id, beyond.data);
  StatusFrame s;
  EXPECT_EQ(decode_status_frame(beyond, kDefaultStatusId, s), DecodeResult::InvalidValue);
  // The interest set: -1 (none) .. 127 as encoded (clamped), anything below -1 refused.
  for (int set : {-1000, -2, -1, 0, 5, 127, 128, 1000}) {
    r.interest_set = set;
    ASSERT_EQ(encode_tick(WireConfig{}, Vec6::Zero(), r, 1, OutputGuard::None, f), WireStatus::Ok);
    ASSERT_EQ(decode_status_frame(f.status, kDefaultStatusId, s), DecodeResult::Ok) << set;
    EXPECT_EQ(s.interest_set, set < -1 ? -1 : (set > 127 ? 127 : set)) << set;
  }
  for (int raw = -128; raw <= -2; ++raw) {
    CanFrame below = f.status;
    below.data[4] = static_cast<std::uint8_t>(static_cast<std::int8_t>(raw));
    below.data[0] = frame_crc(below.id, below.data);
    EXPECT_EQ(decode_status_frame(below, kDefaultStatusId, s), DecodeResult::InvalidValue) << raw;
  }
}

TEST(WireFormat, DecoderRejectsWrongIdLengthCrcAndReservedValues) {
  const TickFrames f = encode(Vec6::Constant(0.2));
  VectorFrame out;
  EXPECT_EQ(decode_vector_frame(f.linear, kDefaultAngularId, out), DecodeResult::WrongId);
  CanFrame shorter = f.linear;
  shorter.length = 7;
  EXPECT_EQ(decode_vector_frame(shorter, kDefaultLinearId, out), DecodeResult::WrongLength);
  CanFrame reserved = f.linear;
  reserved.data[2] = 0x00;
  reserved.data[3] = 0x80;  // -32768
  reserved.data[0] = frame_crc(reserved.id, reserved.data);
  EXPECT_EQ(decode_vector_frame(reserved, kDefaultLinearId, out), DecodeResult::InvalidValue);
  CanFrame bad_state = f.status;
  bad_state.data[2] = 0x05;  // NavState 5 does not exist
  bad_state.data[0] = frame_crc(bad_state.id, bad_state.data);
  StatusFrame s;
  EXPECT_EQ(decode_status_frame(bad_state, kDefaultStatusId, s), DecodeResult::InvalidValue);
}

// Every 1-, 2- and 3-bit error in the 64 bits of a frame is detected (PLATFORM.md: the
// polynomial 0x2F has Hamming distance 4 at this length).
TEST(WireFormat, CrcDetectsEveryOneTwoAndThreeBitError) {
  Vec6 v;
  v << 0.1234, -0.4321, 0.05, 0.3, -0.2, 0.01;
  const CanFrame good = encode(v, 77).linear;
  auto corrupted_detected = [&](int a, int b, int c) {
    CanFrame x = good;
    for (int bit : {a, b, c})
      if (bit >= 0) x.data[bit / 8] = static_cast<std::uint8_t>(x.data[bit / 8] ^ (1u << (bit % 8)));
    VectorFrame out;
    return decode_vector_frame(x, kDefaultLinearId, out) != DecodeResult::Ok;
  };
  int undetected = 0;
  for (int a = 0; a < 64; ++a) {
    if (!corrupted_detected(a, -1, -1)) ++undetected;
    for (int b = a + 1; b < 64; ++b) {
      if (!corrupted_detected(a, b, -1)) ++undetected;
      for (int c = b + 1; c < 64; ++c)
        if (!corrupted_detected(a, b, c)) ++undetected;
    }
  }
  EXPECT_EQ(undetected, 0);
}

TEST(TickEncoder, CounterAdvancesAndWraps) {
  TickEncoder enc;
  ASSERT_EQ(enc.configure(WireConfig{}), WireStatus::Ok);
  TickFrames f;
  for (int k = 0; k < 300; ++k) {
    ASSERT_EQ(enc.encode(Vec6::Zero(), StatusReport{}, OutputGuard::None, f), WireStatus::Ok);
    EXPECT_EQ(f.linear.data[1], static_cast<std::uint8_t>(k));
  }
  WireConfig bad;
  bad.linear_id = bad.angular_id;
  EXPECT_EQ(enc.configure(bad), WireStatus::InvalidConfig);
  EXPECT_EQ(enc.encode(Vec6::Zero(), StatusReport{}, OutputGuard::None, f), WireStatus::InvalidConfig);
}

TEST(TickEncoder, ErrorFeedbackAveragesSubLsbCommands) {
  TickEncoder enc;
  ASSERT_EQ(enc.configure(WireConfig{}), WireStatus::Ok);
  Vec6 v;
  v << 0.00003, -0.000071, 0.12345678, 0, 0.0000049, -1.23456789;
  Vec6 sum = Vec6::Zero();
  TickFrames f;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(enc.encode(v, StatusReport{}, OutputGuard::None, f), WireStatus::Ok);
    ASSERT_EQ(f.guard, OutputGuard::None);
    sum += f.sent;
    for (int c = 0; c < 6; ++c) EXPECT_LE(std::abs(enc.residual()[c]), 0.5 * kVelocityLsb + 1e-12);
  }
  // Mean within LSB/2 / n of the command (plain rounding would send 0 for the first one).
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(sum[c] / n, v[c], 0.5 * kVelocityLsb / n + 1e-12) << c;
}

TEST(TickEncoder, ZeroAndGuardedTicksAreExactZeroAndResetTheResidual) {
  TickEncoder enc;
  WireConfig c;
  c.max_linear = 0.5;
  ASSERT_EQ(enc.configure(c), WireStatus::Ok);
  TickFrames f;
  Vec6 v = Vec6::Constant(0.00004);
  ASSERT_EQ(enc.encode(v, StatusReport{}, OutputGuard::None, f), WireStatus::Ok);
  EXPECT_FALSE(enc.residual().isZero(0));
  ASSERT_EQ(enc.encode(Vec6::Zero(), StatusReport{}, OutputGuard::None, f), WireStatus::Ok);
  EXPECT_TRUE(f.sent.isZero(0));
  EXPECT_TRUE(enc.residual().isZero(0));
  enc.encode(v, StatusReport{}, OutputGuard::None, f);
  ASSERT_EQ(enc.encode(v, StatusReport{}, OutputGuard::NoInput, f), WireStatus::Ok);
  EXPECT_TRUE(f.sent.isZero(0));
  EXPECT_TRUE(enc.residual().isZero(0));
  // At the limit, the residual never pushes the command out of range.
  Vec6 edge = Vec6::Zero();
  edge[0] = 0.5;
  edge[1] = 0.49996;
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(enc.encode(edge, StatusReport{}, OutputGuard::None, f), WireStatus::Ok);
    EXPECT_EQ(f.guard, OutputGuard::None);
    EXPECT_LE(f.sent[0], 0.5);
    EXPECT_LE(f.sent[1], 0.5);
  }
  // Plain rounding when error feedback is off.
  c.error_feedback = false;
  ASSERT_EQ(enc.configure(c), WireStatus::Ok);
  enc.encode(v, StatusReport{}, OutputGuard::None, f);
  EXPECT_TRUE(f.sent.isZero(0));  // 0.00004 rounds to 0
}

TEST(TickEncoder, AHeldCommandRepeatsTheSameRawValues) {
  TickEncoder enc;
  ASSERT_EQ(enc.configure(WireConfig{}), WireStatus::Ok);
  Vec6 v = Vec6::Constant(0.000033);
  TickFrames first, again;
  ASSERT_EQ(enc.encode(v, StatusReport{}, OutputGuard::None, first), WireStatus::Ok);
  const Vec6 r = enc.residual();
  StatusReport held;
  held.held = true;
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(enc.encode(v, held, OutputGuard::None, again), WireStatus::Ok);
    EXPECT_EQ(again.sent, first.sent);
    EXPECT_EQ(std::memcmp(&again.linear.data[2], &first.linear.data[2], 6), 0);
    EXPECT_EQ(enc.residual(), r);
  }
  // Not held: the same value is a new command, the feedback steps (no dead band).
  ASSERT_EQ(enc.encode(v, StatusReport{}, OutputGuard::None, again), WireStatus::Ok);
  EXPECT_NE(enc.residual(), r);
  // The next new command continues the feedback from the residual.
  const Vec6 r2 = enc.residual();
  Vec6 w = v;
  w[0] = 0.000034;
  ASSERT_EQ(enc.encode(w, StatusReport{}, OutputGuard::None, again), WireStatus::Ok);
  EXPECT_NEAR(again.sent[0] + enc.residual()[0], w[0] + r2[0], 1e-15);
}

TEST(OperatorCommandFrame, LayoutCrcOverTheIdAndRoundTrip) {
  CanFrame f;
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 42, OperatorCommand::Rearm, f), WireStatus::Ok);
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(f.data[1], 42);
  EXPECT_EQ(f.data[2], 1);
  for (int k = 3; k < 8; ++k) EXPECT_EQ(f.data[k], 0) << k;
  // CRC-8/AUTOSAR of 23 01 2A 01 00 00 00 00 00 (id LE, bytes 1..7), computed independently.
  const std::uint8_t bytes[] = {0x23, 0x01, 42, 1, 0, 0, 0, 0, 0};
  EXPECT_EQ(f.data[0], static_cast<std::uint8_t>(crc8_autosar_update(kCrc8AutosarInit, bytes, 9) ^ kCrc8AutosarXorOut));
  // The example of docs/wire-format.md: cansend vcan0 123#ED01010000000000.
  CanFrame doc;
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 1, OperatorCommand::Rearm, doc), WireStatus::Ok);
  const std::uint8_t doc_bytes[8] = {0xED, 0x01, 0x01, 0, 0, 0, 0, 0};
  EXPECT_EQ(std::memcmp(doc.data, doc_bytes, 8), 0);
  CommandFrame c;
  ASSERT_EQ(decode_command_frame(f, kDefaultCommandId, c), DecodeResult::Ok);
  EXPECT_EQ(c.counter, 42);
  EXPECT_EQ(c.command, OperatorCommand::Rearm);
  EXPECT_STREQ(to_string(c.command), "rearm");
  // The same payload under another id fails the CRC (the data id): a status frame copied or
  // a frame of another node is never a command.
  CanFrame moved = f;
  moved.id = 0x124;
  EXPECT_EQ(decode_command_frame(moved, 0x124, c), DecodeResult::BadCrc);
  EXPECT_EQ(encode_command_frame(0x800, 0, OperatorCommand::Rearm, f), WireStatus::InvalidConfig);
  EXPECT_EQ(encode_command_frame(0x123, 0, static_cast<OperatorCommand>(0), f), WireStatus::InvalidConfig);
  EXPECT_EQ(encode_command_frame(0x123, 0, static_cast<OperatorCommand>(2), f), WireStatus::InvalidConfig);
}

TEST(OperatorCommandFrame, DecoderRejectsWrongIdLengthCrcUnknownCommandAndReservedBytes) {
  CanFrame f;
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 7, OperatorCommand::Rearm, f), WireStatus::Ok);
  CommandFrame c;
  c.counter = 99;
  EXPECT_EQ(decode_command_frame(f, 0x122, c), DecodeResult::WrongId);
  CanFrame shorter = f;
  shorter.length = 3;
  EXPECT_EQ(decode_command_frame(shorter, kDefaultCommandId, c), DecodeResult::WrongLength);
  CanFrame flipped = f;
  flipped.data[2] ^= 0x04;
  EXPECT_EQ(decode_command_frame(flipped, kDefaultCommandId, c), DecodeResult::BadCrc);
  for (const std::uint8_t command : {0, 2, 0xFF}) {
    CanFrame unknown = f;
    unknown.data[2] = command;
    unknown.data[0] = frame_crc(unknown.id, unknown.data);
    EXPECT_EQ(decode_command_frame(unknown, kDefaultCommandId, c), DecodeResult::InvalidValue) << int(command);
  }
  for (int k = 3; k < 8; ++k) {
    CanFrame reserved = f;
    reserved.data[k] = 1;
    reserved.data[0] = frame_crc(reserved.id, reserved.data);
    EXPECT_EQ(decode_command_frame(reserved, kDefaultCommandId, c), DecodeResult::InvalidValue) << k;
  }
  EXPECT_EQ(c.counter, 99);  // untouched by every refusal
}

TEST(CommandGate, EachCommandActsOnceHoweverOftenItIsRepeated) {
  CommandGate gate;
  ASSERT_EQ(gate.configure({kDefaultCommandId, 1000}), WireStatus::Ok);
  CanFrame a, b, other;
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 5, OperatorCommand::Rearm, a), WireStatus::Ok);
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 6, OperatorCommand::Rearm, b), WireStatus::Ok);
  ASSERT_EQ(encode_command_frame(0x124, 5, OperatorCommand::Rearm, other), WireStatus::Ok);
  CommandFrame out;
  EXPECT_EQ(gate.on_frame(other, 0, out), CommandVerdict::Ignored);
  EXPECT_EQ(gate.on_frame(a, 0, out), CommandVerdict::New);
  EXPECT_EQ(out.counter, 5);
  // Repeated every 600 ns (within the window of the frame before) for 6000 ns: one command.
  for (int k = 1; k <= 10; ++k) EXPECT_EQ(gate.on_frame(a, 600 * k, out), CommandVerdict::Repeat) << k;
  EXPECT_EQ(gate.on_frame(b, 6100, out), CommandVerdict::New);  // another counter
  EXPECT_EQ(out.counter, 6);
  EXPECT_EQ(gate.on_frame(a, 6200, out), CommandVerdict::New);  // not the last one: new
  EXPECT_EQ(gate.on_frame(a, 7200, out), CommandVerdict::Repeat);  // exactly the window: repeat
  EXPECT_EQ(gate.on_frame(a, 8201, out), CommandVerdict::New);  // after more than the window
  EXPECT_EQ(gate.on_frame(a, 100, out), CommandVerdict::Repeat);  // the clock went back: within
  CanFrame bad = a;
  bad.data[0] ^= 1;
  EXPECT_EQ(gate.on_frame(bad, 9000, out), CommandVerdict::Invalid);
  EXPECT_EQ(gate.counters().accepted, 4u);
  EXPECT_EQ(gate.counters().repeats, 12u);
  EXPECT_EQ(gate.counters().invalid, 1u);
  // Extreme times: no overflow (INT64_MIN then INT64_MAX is far more than the window).
  ASSERT_EQ(gate.configure({kDefaultCommandId, 1000}), WireStatus::Ok);
  EXPECT_EQ(gate.on_frame(a, INT64_MIN, out), CommandVerdict::New);
  EXPECT_EQ(gate.on_frame(a, INT64_MAX, out), CommandVerdict::New);
  EXPECT_EQ(gate.counters().accepted, 2u);  // configure() cleared the counters
  // Invalid configurations: every frame is ignored.
  EXPECT_EQ(gate.configure({0x800, 1000}), WireStatus::InvalidConfig);
  EXPECT_EQ(gate.on_frame(a, 0, out), CommandVerdict::Ignored);
  EXPECT_EQ(gate.configure({kDefaultCommandId, 0}), WireStatus::InvalidConfig);
  EXPECT_EQ(gate.on_frame(a, 0, out), CommandVerdict::Ignored);
  EXPECT_STREQ(to_string(CommandVerdict::Repeat), "repeat");
}
