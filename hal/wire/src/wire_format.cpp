#include "vmnav/wire/wire_format.hpp"

#include "vmnav/wire/crc8.hpp"

namespace vmnav::wire {
namespace {

bool is_valid_limit(Real limit) {
  return is_finite(limit) && limit > 0 && limit <= kVelocityRepresentable;
}

// Round half away from zero to the 0.0001 grid; the caller has range-checked x, the clamp
// only guards the last half-LSB at the representable edge.
std::int16_t quantize(Real x) {
  const Real scaled = x * kVelocityScale;
  std::int32_t raw = static_cast<std::int32_t>(scaled >= 0 ? scaled + Real(0.5) : scaled - Real(0.5));
  if (raw > 32767) raw = 32767;
  if (raw < -32767) raw = -32767;
  return static_cast<std::int16_t>(raw);
}

void put_i16(std::uint8_t* p, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xFFu);
  p[1] = static_cast<std::uint8_t>(u >> 8);
}

std::int16_t get_i16(const std::uint8_t* p) {
  const auto u = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  return static_cast<std::int16_t>(u);
}

void seal(CanFrame& f, std::uint32_t id, std::uint8_t counter) {
  f.id = id;
  f.length = kCanMaxDataLength;
  f.data[1] = counter;
  f.data[0] = frame_crc(id, f.data);
}

void encode_vector(std::uint32_t id, std::uint8_t counter, const std::int16_t raw[3], CanFrame& f) {
  for (int k = 0; k < 3; ++k) put_i16(&f.data[2 + 2 * k], raw[k]);
  seal(f, id, counter);
}

DecodeResult check_frame(const CanFrame& frame, std::uint32_t expected_id) {
  if (frame.id != expected_id) return DecodeResult::WrongId;
  if (frame.length != kCanMaxDataLength) return DecodeResult::WrongLength;
  if (frame.data[0] != frame_crc(frame.id, frame.data)) return DecodeResult::BadCrc;
  return DecodeResult::Ok;
}

}  // namespace

const char* to_string(OutputGuard g) {
  switch (g) {
    case OutputGuard::None: return "none";
    case OutputGuard::NonFinite: return "non-finite velocity";
    case OutputGuard::OutOfRange: return "velocity out of range";
    case OutputGuard::NoInput: return "no input";
    case OutputGuard::Stopped: return "stopped";
  }
  return "unknown";
}

const char* to_string(WireStatus s) {
  switch (s) {
    case WireStatus::Ok: return "ok";
    case WireStatus::InvalidConfig: return "invalid wire configuration";
    case WireStatus::NullArgument: return "null argument";
  }
  return "unknown";
}

const char* to_string(DecodeResult r) {
  switch (r) {
    case DecodeResult::Ok: return "ok";
    case DecodeResult::WrongId: return "wrong id";
    case DecodeResult::WrongLength: return "wrong length";
    case DecodeResult::BadCrc: return "bad crc";
    case DecodeResult::InvalidValue: return "invalid value";
  }
  return "unknown";
}

WireStatus validate(const WireConfig& c) {
  const std::uint32_t ids[3] = {c.linear_id, c.angular_id, c.status_id};
  for (int k = 0; k < 3; ++k)
    if (ids[k] > kCanMaxStandardId) return WireStatus::InvalidConfig;
  if (ids[0] == ids[1] || ids[0] == ids[2] || ids[1] == ids[2]) return WireStatus::InvalidConfig;
  if (!is_valid_limit(c.max_linear) || !is_valid_limit(c.max_angular)) return WireStatus::InvalidConfig;
  return WireStatus::Ok;
}

OutputGuard guard_velocity(const WireConfig& c, Vec6& v) {
  OutputGuard g = OutputGuard::None;
  for (int k = 0; k < 6; ++k) {
    if (!is_finite(v[k])) {
      g = OutputGuard::NonFinite;  // NaN wins over out-of-range: it is the worse bug
      break;
    }
    const Real limit = k < 3 ? c.max_linear : c.max_angular;
    if (v[k] > limit || v[k] < -limit) g = OutputGuard::OutOfRange;
  }
  if (g != OutputGuard::None) v.setZero();
  return g;
}

std::uint8_t frame_crc(std::uint32_t id, const std::uint8_t data[kCanMaxDataLength]) {
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFu),
                                    static_cast<std::uint8_t>((id >> 8) & 0xFFu)};
  std::uint8_t reg = crc8_autosar_update(kCrc8AutosarInit, id_bytes, 2);
  reg = crc8_autosar_update(reg, &data[1], kCanMaxDataLength - 1);
  return static_cast<std::uint8_t>(reg ^ kCrc8AutosarXorOut);
}

std::int16_t max_raw_of_limit(Real limit) {
  if (!is_valid_limit(limit)) return 0;
  return quantize(limit);
}

WireStatus encode_tick(const WireConfig& c, const Vec6& v_in, const StatusReport& report,
                       std::uint8_t counter, OutputGuard forced_guard, TickFrames& out) {
  if (validate(c) != WireStatus::Ok) return WireStatus::InvalidConfig;

  Vec6 v = v_in;
  OutputGuard guard = forced_guard;
  if (guard != OutputGuard::None) {
    v.setZero();
  } else {
    guard = guard_velocity(c, v);
  }

  std::int16_t raw[6];
  for (int k = 0; k < 6; ++k) {
    raw[k] = quantize(v[k]);
    out.sent[k] = static_cast<Real>(raw[k]) / kVelocityScale;
  }
  out.linear = CanFrame{};
  out.angular = CanFrame{};
  out.status = CanFrame{};
  encode_vector(c.linear_id, counter, &raw[0], out.linear);
  encode_vector(c.angular_id, counter, &raw[3], out.angular);

  std::int32_t set = report.interest_set;
  if (set < -1) set = -1;
  if (set > 127) set = 127;
  std::int32_t visible = report.visible_count;
  if (visible < 0) visible = 0;
  if (visible > 255) visible = 255;
  const std::uint32_t overruns = report.overrun_count > 0xFFFFu ? 0xFFFFu : report.overrun_count;

  std::uint8_t* d = out.status.data;
  d[2] = static_cast<std::uint8_t>((static_cast<std::uint8_t>(report.state) & 0x0Fu) |
                                   ((static_cast<std::uint8_t>(guard) & 0x0Fu) << 4));
  d[3] = static_cast<std::uint8_t>((static_cast<std::uint8_t>(report.fault) & 0x0Fu) |
                                   ((report.flags & 0x0Fu) << 4));
  d[4] = static_cast<std::uint8_t>(static_cast<std::int8_t>(set));
  d[5] = static_cast<std::uint8_t>(visible);
  d[6] = static_cast<std::uint8_t>(overruns & 0xFFu);
  d[7] = static_cast<std::uint8_t>(overruns >> 8);
  seal(out.status, c.status_id, counter);
  out.guard = guard;
  return WireStatus::Ok;
}

WireStatus TickEncoder::configure(const WireConfig& config) {
  config_ = config;
  counter_ = 0;
  residual_.setZero();
  has_previous_ = false;
  valid_ = validate(config) == WireStatus::Ok;
  return valid_ ? WireStatus::Ok : WireStatus::InvalidConfig;
}

WireStatus TickEncoder::encode(const Vec6& v, const StatusReport& report, OutputGuard forced,
                               TickFrames& out) {
  if (!valid_) return WireStatus::InvalidConfig;
  Vec6 want = v;
  bool shaped = false;
  bool repeated = false;
  if (config_.error_feedback && forced == OutputGuard::None && !v.isZero(0)) {
    Vec6 guarded = v;
    if (guard_velocity(config_, guarded) == OutputGuard::None) {
      shaped = true;
      // Exact comparison on purpose: a held tick must carry the very command it repeats.
      repeated = report.held && has_previous_ && (v.array() == previous_in_.array()).all();
      if (repeated) {
        want = previous_want_;
      } else {
        for (int k = 0; k < 6; ++k) {
          const Real limit = k < 3 ? config_.max_linear : config_.max_angular;
          Real w = v[k] + residual_[k];
          if (w > limit) w = limit;
          if (w < -limit) w = -limit;
          want[k] = w;
        }
      }
    }
  }
  const WireStatus st = encode_tick(config_, want, report, counter_, forced, out);
  if (st != WireStatus::Ok) return st;
  counter_ = static_cast<std::uint8_t>(counter_ + 1);
  if (shaped && out.guard == OutputGuard::None) {
    if (!repeated) {
      residual_ = want - out.sent;
      previous_in_ = v;
      previous_want_ = want;
      has_previous_ = true;
    }
  } else {
    residual_.setZero();
    has_previous_ = false;
  }
  return WireStatus::Ok;
}

DecodeResult decode_vector_frame(const CanFrame& frame, std::uint32_t expected_id, VectorFrame& out) {
  const DecodeResult r = check_frame(frame, expected_id);
  if (r != DecodeResult::Ok) return r;
  VectorFrame f;
  f.counter = frame.data[1];
  for (int k = 0; k < 3; ++k) {
    f.raw[k] = get_i16(&frame.data[2 + 2 * k]);
    if (f.raw[k] == kRawInvalid) return DecodeResult::InvalidValue;
    f.value[k] = static_cast<Real>(f.raw[k]) / kVelocityScale;
  }
  out = f;
  return DecodeResult::Ok;
}

// The fault code travels in 4 bits (byte 3, bits 0-3): every FaultReason must fit.
static_assert(static_cast<unsigned>(kLastFaultReason) <= 0x0Fu, "FaultReason outgrew its 4-bit field");

DecodeResult decode_status_frame(const CanFrame& frame, std::uint32_t expected_id, StatusFrame& out) {
  const DecodeResult r = check_frame(frame, expected_id);
  if (r != DecodeResult::Ok) return r;
  StatusFrame s;
  s.counter = frame.data[1];
  s.state = static_cast<std::uint8_t>(frame.data[2] & 0x0Fu);
  s.guard = static_cast<std::uint8_t>(frame.data[2] >> 4);
  s.fault = static_cast<std::uint8_t>(frame.data[3] & 0x0Fu);
  s.flags = static_cast<std::uint8_t>(frame.data[3] >> 4);
  s.interest_set = static_cast<std::int8_t>(frame.data[4]);
  s.visible_count = frame.data[5];
  s.overrun_count = static_cast<std::uint16_t>(frame.data[6] | (frame.data[7] << 8));
  if (s.state > static_cast<std::uint8_t>(NavState::Fault) ||
      s.guard > static_cast<std::uint8_t>(OutputGuard::Stopped) ||
      s.fault > static_cast<std::uint8_t>(kLastFaultReason) ||
      s.interest_set < -1)  // the encoder clamps to -1..127: below -1 is never sent
    return DecodeResult::InvalidValue;
  out = s;
  return DecodeResult::Ok;
}

}  // namespace vmnav::wire
