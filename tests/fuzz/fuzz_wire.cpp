// libFuzzer target: the CAN wire format (hal/wire/: encoder, decoders) and the reference
// receiver wire::CommandReceiver fed a fuzzed stream of frames.
//
// Input: one configuration byte (receiver resync_commands, max_counter_step, pair window),
// then records. A record starts with an op byte:
//   bits 0-1  0 linear id, 1 angular id, 2 status id: a raw frame of 8 data bytes follows;
//             3: bit 2 = 1 an encoded tick (see below), bit 2 = 0 a raw frame on another id
//             (2 id bytes, then 8 data bytes)
//   bit 2     (raw frames on the format's ids) replace byte 0 by the right CRC, so that
//             mutations get past the CRC check
//   bit 3     a length byte follows (else DLC 8)
//   bits 4-7  time step before the frame: 0..14 x 5 ms, 15 = 150 ms (trips the deadman)
// An encoded tick: 6 x int16 velocity [1e-4 units] scaled by a shift byte (so values reach
// the limits and beyond), a NaN/Inf selector, the status report fields, a forced guard;
// TickEncoder encodes it and the three frames go to the receiver (bits 4-7 of a last byte
// drop or reorder them).
//
// Invariants checked:
//   - encode -> decode: the velocity frames the encoder produces decode Ok and give back the
//     counter and raw = sent / LSB; the status frame decodes Ok exactly when its state and
//     fault are values of the tables (the enumerators of NavState and FaultReason, any 4-bit
//     value is tried), else InvalidValue, and gives back state, guard, fault, flags, the
//     clamped set and visible count, the saturated overruns; a guarded tick sends exactly
//     zero; the encoder's residual stays within half an LSB (docs/wire-format.md);
//   - a raw status frame with a good CRC is rejected (InvalidValue) only for a value outside
//     the tables;
//   - decode -> encode: a raw frame that decodes Ok re-encodes (encode_tick of the decoded
//     fields) to the same 8 bytes (the interest set in its canonical -1..127 form), and that
//     frame decodes to the same fields;
//   - the receiver's verdict agrees with the decoder (length, CRC, invalid value, ignored
//     ids) and its counters move by exactly one per frame on the format's ids;
//   - the receiver's output is always finite, within +-3.2767, zero when latched, and equal
//     to the last accepted command while active.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "fuzz_check.hpp"
#include "vmnav/wire/command_receiver.hpp"
#include "vmnav/wire/wire_format.hpp"

using namespace vmnav;
using namespace vmnav::wire;

namespace {

struct Input {
  const std::uint8_t* p;
  std::size_t n;
  bool empty() const { return n == 0; }
  std::uint8_t u8() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (static_cast<std::uint32_t>(u16()) << 16); }
};

// Full-range limits: every raw value but -32768 is representable, so a decoded frame can
// always be re-encoded.
WireConfig full_range_config() {
  WireConfig c;
  c.max_linear = kVelocityRepresentable;
  c.max_angular = kVelocityRepresentable;
  c.error_feedback = false;
  return c;
}

// A value in the format's tables (docs/wire-format.md) has a name; the others are "unknown".
bool named(NavState s) { return std::strcmp(to_string(s), "unknown") != 0; }
bool named(FaultReason f) { return std::strcmp(to_string(f), "unknown") != 0; }
bool named(OutputGuard g) { return std::strcmp(to_string(g), "unknown") != 0; }

bool same_bytes(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.length == b.length && std::memcmp(a.data, b.data, kCanMaxDataLength) == 0;
}

bool same_status(const StatusFrame& a, const StatusFrame& b) {
  return a.counter == b.counter && a.state == b.state && a.guard == b.guard && a.fault == b.fault &&
         a.flags == b.flags && a.interest_set == b.interest_set && a.visible_count == b.visible_count &&
         a.overrun_count == b.overrun_count;
}

// decode -> encode for a frame that decoded Ok.
void check_vector_reencodes(const CanFrame& f, bool linear, const VectorFrame& d) {
  const WireConfig c = full_range_config();
  Vec6 v = Vec6::Zero();
  for (int k = 0; k < 3; ++k) {
    VMNAV_FUZZ_CHECK(d.raw[k] != kRawInvalid);
    VMNAV_FUZZ_CHECK(d.value[k] == static_cast<Real>(d.raw[k]) / kVelocityScale);
    v[(linear ? 0 : 3) + k] = d.value[k];
  }
  TickFrames t;
  VMNAV_FUZZ_CHECK(encode_tick(c, v, StatusReport{}, d.counter, OutputGuard::None, t) == WireStatus::Ok);
  VMNAV_FUZZ_CHECK(t.guard == OutputGuard::None);
  const CanFrame& again = linear ? t.linear : t.angular;
  VMNAV_FUZZ_CHECK(same_bytes(again, f));
}

void check_status_reencodes(const CanFrame& f, const StatusFrame& d) {
  const WireConfig c = full_range_config();
  StatusReport r;
  r.state = static_cast<NavState>(d.state);
  r.fault = static_cast<FaultReason>(d.fault);
  r.interest_set = d.interest_set;
  r.visible_count = d.visible_count;
  r.overrun_count = d.overrun_count;
  r.flags = d.flags;
  TickFrames t;
  VMNAV_FUZZ_CHECK(encode_tick(c, Vec6::Zero(), r, d.counter, static_cast<OutputGuard>(d.guard), t) ==
                   WireStatus::Ok);
  VMNAV_FUZZ_CHECK(static_cast<std::uint8_t>(t.guard) == d.guard);
  StatusFrame again;
  VMNAV_FUZZ_CHECK(decode_status_frame(t.status, c.status_id, again) == DecodeResult::Ok);
  StatusFrame canonical = d;
  if (canonical.interest_set < -1) canonical.interest_set = -1;  // never sent, decoded as is
  VMNAV_FUZZ_CHECK(same_status(again, canonical));
  if (d.interest_set >= -1) VMNAV_FUZZ_CHECK(same_bytes(t.status, f));
}

struct Stream {
  CommandReceiver rx;
  ReceiverConfig config;
  TickEncoder encoder;
  std::int64_t t_ns{0};
  bool has_command{false};
  Vec6 last_command{Vec6::Zero()};

  void feed(const CanFrame& f) {
    const ReceiverCounters before = rx.counters();
    const WireConfig& w = config.wire;
    const bool lin = f.id == w.linear_id, ang = f.id == w.angular_id, st = f.id == w.status_id;
    const RxVerdict v = rx.on_frame(f, t_ns);
    const ReceiverCounters& after = rx.counters();
    if (!lin && !ang && !st) {
      VMNAV_FUZZ_CHECK(v == RxVerdict::Ignored);
      VMNAV_FUZZ_CHECK(after.frames == before.frames);
      return;
    }
    VMNAV_FUZZ_CHECK(after.frames == before.frames + 1);
    DecodeResult d;
    VectorFrame vf;
    StatusFrame sf;
    d = st ? decode_status_frame(f, f.id, sf) : decode_vector_frame(f, f.id, vf);
    switch (d) {
      case DecodeResult::WrongLength:
        VMNAV_FUZZ_CHECK(v == RxVerdict::BadLength && after.bad_length == before.bad_length + 1);
        return;
      case DecodeResult::BadCrc:
        VMNAV_FUZZ_CHECK(v == RxVerdict::BadCrc && after.bad_crc == before.bad_crc + 1);
        return;
      case DecodeResult::InvalidValue:
      case DecodeResult::WrongId:
        VMNAV_FUZZ_CHECK(v == RxVerdict::InvalidValue && after.invalid_value == before.invalid_value + 1);
        if (st) {  // rejected only for a value outside the tables, or an interest set below -1
          const std::uint8_t* b = f.data;
          VMNAV_FUZZ_CHECK(!named(static_cast<NavState>(b[2] & 0x0Fu)) || !named(static_cast<OutputGuard>(b[2] >> 4)) ||
                           !named(static_cast<FaultReason>(b[3] & 0x0Fu)) || static_cast<std::int8_t>(b[4]) < -1);
        }
        return;
      case DecodeResult::Ok: break;
    }
    if (st) {
      VMNAV_FUZZ_CHECK(named(static_cast<NavState>(sf.state)) && named(static_cast<OutputGuard>(sf.guard)) &&
                       named(static_cast<FaultReason>(sf.fault)) && sf.interest_set >= -1);
      VMNAV_FUZZ_CHECK(v == RxVerdict::StatusUpdated && rx.has_status() && same_status(rx.last_status(), sf));
      check_status_reencodes(f, sf);
      return;
    }
    check_vector_reencodes(f, lin, vf);
    VMNAV_FUZZ_CHECK(v == RxVerdict::HalfStored || v == RxVerdict::Accepted || v == RxVerdict::Duplicate ||
                     v == RxVerdict::OutOfOrder || v == RxVerdict::OutOfRange);
    VMNAV_FUZZ_CHECK(after.out_of_range == before.out_of_range + (v == RxVerdict::OutOfRange ? 1u : 0u));
    // Beyond the receiver's own limits: refused, and nothing moves until a fresh stream.
    if (v == RxVerdict::OutOfRange) VMNAV_FUZZ_CHECK(rx.state() == ReceiverState::Latched && rx.update(t_ns).isZero(0));
    VMNAV_FUZZ_CHECK(after.accepted == before.accepted + (v == RxVerdict::Accepted ? 1u : 0u));
    VMNAV_FUZZ_CHECK(after.duplicates == before.duplicates + (v == RxVerdict::Duplicate ? 1u : 0u));
    VMNAV_FUZZ_CHECK(after.out_of_order == before.out_of_order + (v == RxVerdict::OutOfOrder ? 1u : 0u));
    if (v == RxVerdict::Accepted) VMNAV_FUZZ_CHECK(rx.last_counter() == vf.counter);
    if (v == RxVerdict::Accepted && rx.state() == ReceiverState::Active) {
      VMNAV_FUZZ_CHECK(rx.last_accept_ns() == t_ns);  // (while resyncing it is not updated)
      has_command = true;
      // The command is the pair just completed; this half is one of its two.
      for (int k = 0; k < 3; ++k) VMNAV_FUZZ_CHECK(rx.update(t_ns)[(lin ? 0 : 3) + k] == vf.value[k]);
      last_command = rx.update(t_ns);
    }
  }

  void check_output() {
    const Vec6& out = rx.update(t_ns);
    for (int k = 0; k < 6; ++k) {
      VMNAV_FUZZ_CHECK(std::isfinite(static_cast<double>(out[k])));
      VMNAV_FUZZ_CHECK(std::fabs(static_cast<double>(out[k])) <= static_cast<double>(kVelocityRepresentable));
      // Never beyond the receiver's limits, whatever was sent (the limit as the encoder rounds it).
      const Real limit = k < 3 ? config.wire.max_linear : config.wire.max_angular;
      VMNAV_FUZZ_CHECK(std::fabs(static_cast<double>(out[k])) * kVelocityScale <= max_raw_of_limit(limit));
    }
    if (rx.state() == ReceiverState::Latched) VMNAV_FUZZ_CHECK(out.isZero(0));
    else VMNAV_FUZZ_CHECK(has_command && (out.array() == last_command.array()).all());
  }

  void encoded_tick(Input& in) {
    Vec6 v;
    const int shift = in.u8() & 7;  // x1 .. x128: from sub-LSB values to far beyond the limits
    for (int k = 0; k < 6; ++k)
      v[k] = static_cast<Real>(static_cast<std::int16_t>(in.u16())) * kVelocityLsb * static_cast<Real>(1 << shift) /
             Real(16);
    const std::uint8_t special = in.u8();
    if (special & 0x80u) {
      const Real bad[3] = {std::numeric_limits<Real>::quiet_NaN(), std::numeric_limits<Real>::infinity(),
                           -std::numeric_limits<Real>::infinity()};
      v[special % 6] = bad[(special >> 3) % 3];
    }
    StatusReport r;
    // Any 4-bit state and fault: the named ones must decode, the others must be rejected.
    r.state = static_cast<NavState>(in.u8() & 0x0Fu);
    r.fault = static_cast<FaultReason>(in.u8() & 0x0Fu);
    const bool in_tables = named(r.state) && named(r.fault);
    r.interest_set = static_cast<std::int32_t>(in.u32());
    r.visible_count = static_cast<std::int32_t>(in.u32());
    r.overrun_count = in.u32();
    const std::uint8_t misc = in.u8();
    r.flags = static_cast<std::uint8_t>(misc & 0x0Fu);
    r.held = (misc & 0x10u) != 0;
    const auto forced = static_cast<OutputGuard>((misc >> 5) % 5);
    const std::uint8_t order = in.u8();

    const std::uint8_t counter = encoder.next_counter();
    TickFrames t;
    VMNAV_FUZZ_CHECK(encoder.encode(v, r, forced, t) == WireStatus::Ok);
    VMNAV_FUZZ_CHECK(encoder.next_counter() == static_cast<std::uint8_t>(counter + 1));
    const WireConfig& w = config.wire;
    if (forced != OutputGuard::None) VMNAV_FUZZ_CHECK(t.guard == forced);
    if (t.guard != OutputGuard::None) VMNAV_FUZZ_CHECK(t.sent.isZero(0));
    for (int k = 0; k < 6; ++k) {
      const Real limit = k < 3 ? w.max_linear : w.max_angular;
      VMNAV_FUZZ_CHECK(std::fabs(static_cast<double>(t.sent[k])) <= static_cast<double>(limit) + 1e-12);
      VMNAV_FUZZ_CHECK(std::fabs(static_cast<double>(encoder.residual()[k])) <= 0.5e-4 + 1e-12);
    }

    // encode -> decode.
    VectorFrame lin, ang;
    StatusFrame st;
    VMNAV_FUZZ_CHECK(decode_vector_frame(t.linear, w.linear_id, lin) == DecodeResult::Ok);
    VMNAV_FUZZ_CHECK(decode_vector_frame(t.angular, w.angular_id, ang) == DecodeResult::Ok);
    const DecodeResult status_result = decode_status_frame(t.status, w.status_id, st);
    VMNAV_FUZZ_CHECK(status_result == (in_tables ? DecodeResult::Ok : DecodeResult::InvalidValue));
    VMNAV_FUZZ_CHECK(lin.counter == counter && ang.counter == counter);
    for (int k = 0; k < 3; ++k) {
      VMNAV_FUZZ_CHECK(lin.value[k] == t.sent[k] && ang.value[k] == t.sent[3 + k]);
      VMNAV_FUZZ_CHECK(static_cast<Real>(lin.raw[k]) / kVelocityScale == t.sent[k]);
    }
    if (in_tables) check_status_fields(st, r, t.guard, counter);

    // On the bus: bits 4-7 drop or reorder the frames.
    const bool drop_linear = (order & 0x10u) != 0, drop_angular = (order & 0x20u) != 0;
    const bool angular_first = (order & 0x40u) != 0, drop_status = (order & 0x80u) != 0;
    if (angular_first && !drop_angular) feed(t.angular);
    if (!drop_linear) feed(t.linear);
    if (!angular_first && !drop_angular) feed(t.angular);
    if (!drop_status) feed(t.status);
  }

  static void check_status_fields(const StatusFrame& st, const StatusReport& r, OutputGuard guard,
                                  std::uint8_t counter) {
    VMNAV_FUZZ_CHECK(st.counter == counter);
    VMNAV_FUZZ_CHECK(st.state == static_cast<std::uint8_t>(r.state));
    VMNAV_FUZZ_CHECK(st.guard == static_cast<std::uint8_t>(guard));
    VMNAV_FUZZ_CHECK(st.fault == static_cast<std::uint8_t>(r.fault));
    VMNAV_FUZZ_CHECK(st.flags == r.flags);
    const std::int32_t set = r.interest_set < -1 ? -1 : (r.interest_set > 127 ? 127 : r.interest_set);
    const std::int32_t vis = r.visible_count < 0 ? 0 : (r.visible_count > 255 ? 255 : r.visible_count);
    VMNAV_FUZZ_CHECK(st.interest_set == set && st.visible_count == vis);
    VMNAV_FUZZ_CHECK(st.overrun_count == (r.overrun_count > 0xFFFFu ? 0xFFFFu : r.overrun_count));
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in{data, size};
  Stream s;
  const std::uint8_t cfg = in.u8();
  s.config.resync_commands = static_cast<std::uint8_t>(1 + (cfg & 3u));
  s.config.max_counter_step = static_cast<std::uint8_t>(1 + ((cfg >> 2) & 7u));
  s.config.pair_window_ns = (cfg & 0x20u) ? 0 : 20000000;
  s.config.wire.error_feedback = (cfg & 0x40u) == 0;
  VMNAV_FUZZ_CHECK(s.rx.configure(s.config) == WireStatus::Ok);
  VMNAV_FUZZ_CHECK(s.encoder.configure(s.config.wire) == WireStatus::Ok);
  s.check_output();

  const WireConfig& w = s.config.wire;
  int records = 0;
  while (!in.empty() && records++ < 4096) {
    const std::uint8_t op = in.u8();
    const int step = op >> 4;
    s.t_ns += step == 15 ? 150000000 : step * 5000000;
    const int kind = op & 3;
    if (kind == 3 && (op & 4u)) {
      s.encoded_tick(in);
    } else {
      CanFrame f;
      f.id = kind == 0 ? w.linear_id : kind == 1 ? w.angular_id : kind == 2 ? w.status_id : in.u16();
      f.length = (op & 8u) ? in.u8() : kCanMaxDataLength;
      for (auto& b : f.data) b = in.u8();
      if (kind != 3 && (op & 4u)) f.data[0] = frame_crc(f.id, f.data);
      s.feed(f);
    }
    s.check_output();
  }
  return 0;
}
