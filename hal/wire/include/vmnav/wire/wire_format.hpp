// vmnav/wire/wire_format.hpp -- the velocity / status wire format on CAN (docs/wire-format.md,
// hal/can/vmnav.dbc). Portable: no heap, no exceptions, no OS headers; runs on the M7 image.
//
// Every tick the controller sends three classic 8-byte frames sharing one rolling counter:
//   linear  (default id 0x120): vx vy vz [m/s]     int16 LE, 0.0001 m/s per LSB
//   angular (default id 0x121): wx wy wz [rad/s]   int16 LE, 0.0001 rad/s per LSB
//   status  (default id 0x122): navigator state, output guard, fault, interest set, visible
//                               points, flags, tick overrun count (the heartbeat)
// Byte 0 of each frame is CRC-8/AUTOSAR over the 2 bytes of the CAN id (little-endian, the
// "data id": a frame copied to another id fails the check) then bytes 1..7. Byte 1 is the
// counter (0..255, +1 per tick, wraps). Raw -32768 is never sent (reserved: invalid).
#pragma once

#include <cstdint>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/core/types.hpp"
#include "vmnav/wire/can_frame.hpp"

namespace vmnav::wire {

/// Velocity scaling: physical = raw * kVelocityLsb (both frames, SI units).
constexpr Real kVelocityLsb = 0.0001;
constexpr Real kVelocityScale = 10000;  ///< 1 / kVelocityLsb, exact in binary
constexpr std::int16_t kRawInvalid = -32768;  ///< reserved, never encoded
/// Largest magnitude a component can carry: 32767 * 0.0001 = 3.2767 [m/s or rad/s].
constexpr Real kVelocityRepresentable = 3.2767;

constexpr std::uint32_t kDefaultLinearId = 0x120;
constexpr std::uint32_t kDefaultAngularId = 0x121;
constexpr std::uint32_t kDefaultStatusId = 0x122;

struct WireConfig {
  std::uint32_t linear_id{kDefaultLinearId};
  std::uint32_t angular_id{kDefaultAngularId};
  std::uint32_t status_id{kDefaultStatusId};
  /// Hard limits checked before encoding, per component [m/s], [rad/s]; a command beyond
  /// them is not encoded (zero is sent, guard OutOfRange). 0 < limit <= kVelocityRepresentable.
  Real max_linear{2.0};
  Real max_angular{2.0};
  /// TickEncoder only: carry each tick's quantization error into the next tick (first-order
  /// error feedback), so the time average of the sent velocity equals the command even below
  /// one LSB (the final servo's last micrometres). Off: plain rounding every tick.
  bool error_feedback{true};
};

enum class WireStatus : std::uint8_t {
  Ok = 0,
  InvalidConfig,   ///< an id above 0x7FF, two equal ids, a limit <= 0 / > representable / NaN
  NullArgument,    ///< a required pointer argument was null
};

/// Why the velocity sent this tick is zero although the navigator may have asked otherwise
/// (the status frame's 4-bit "guard" field). Values are part of the wire format.
enum class OutputGuard : std::uint8_t {
  None = 0,           ///< the navigator's velocity was sent as is
  NonFinite = 1,      ///< a component was NaN or Inf: zero sent
  OutOfRange = 2,     ///< a component beyond max_linear / max_angular: zero sent
  NoInput = 3,        ///< no feature frame for too long (input timeout): zero sent
  Stopped = 4,        ///< the program is stopping (last frames of a run): zero sent
};

const char* to_string(OutputGuard g);
const char* to_string(WireStatus s);

/// Status-frame flag bits (byte 3, bits 4..7).
/// A new navigator output (computed on a new feature frame) goes out in this tick for the
/// first time: the step's own tick, or the next complete tick if that one was dropped.
constexpr std::uint8_t kFlagStepped = 0x1;
constexpr std::uint8_t kFlagSetChanged = 0x2;  ///< the interest set changed this tick

/// What the heartbeat carries besides the counter.
struct StatusReport {
  NavState state{NavState::Unloaded};
  FaultReason fault{FaultReason::PathNotLoaded};
  std::int32_t interest_set{-1};     ///< sent as int8 (clamped to -1..127)
  std::int32_t visible_count{0};     ///< sent as uint8 (clamped to 0..255)
  std::uint32_t overrun_count{0};    ///< sent as uint16 (saturates at 65535)
  std::uint8_t flags{0};             ///< kFlag* bits (4 bits)
  /// TickEncoder only (not sent): this tick repeats the previous tick's command (no new
  /// navigator output); the encoder resends the same raw values, without a feedback step.
  bool held{false};
};

/// The three frames of one tick and the guard decision that produced them.
struct TickFrames {
  CanFrame linear{};
  CanFrame angular{};
  CanFrame status{};
  OutputGuard guard{OutputGuard::None};
  Vec6 sent{Vec6::Zero()};   ///< the velocity actually encoded (after the guard, quantized)
};

/// Checks a configuration (see WireStatus::InvalidConfig).
WireStatus validate(const WireConfig& config);

/// Applies the output guard: returns None and leaves v alone when every component is finite
/// and within the limits, else sets v to zero and returns NonFinite or OutOfRange.
OutputGuard guard_velocity(const WireConfig& config, Vec6& v);

/// The largest raw value (|raw|, in LSB) an encoder with this limit can send: the limit
/// rounded to the 0.0001 grid as the encoder rounds (half away from zero), so a command
/// clamped to the limit never exceeds it. The receiver refuses anything larger.
std::int16_t max_raw_of_limit(Real limit);

/// Encodes one tick: guard (unless `forced_guard` is not None, which forces zero and is
/// reported as such), then the linear, angular and status frames with `counter`.
/// Returns InvalidConfig (out untouched) or Ok (out filled, always three valid frames).
WireStatus encode_tick(const WireConfig& config, const Vec6& v, const StatusReport& report,
                       std::uint8_t counter, OutputGuard forced_guard, TickFrames& out);

/// The sender's stateful encoder: the rolling counter (+1 per encode, wraps) and, with
/// config.error_feedback, the quantization residual r (|r_k| <= LSB/2 per component):
///   want = v + r;  sent = quantize(want);  r = want - sent
/// A zero command, a guarded tick (NaN, out of range, forced) or an invalid config reset r:
/// zero is always sent as exactly zero. want is clamped to the hard limits, so the residual
/// never makes a valid command out of range. A held tick (report.held, the same v as the
/// previous tick) is sent with the previous raw values and leaves r alone: the feedback runs
/// once per new navigator output, so a receiver that applies one command per camera frame
/// gets the averaging too.
class TickEncoder {
 public:
  /// Returns InvalidConfig (and every encode() then fails) when validate(config) fails.
  WireStatus configure(const WireConfig& config);
  /// As encode_tick with the encoder's counter; the counter advances on every call that
  /// returns Ok.
  WireStatus encode(const Vec6& v, const StatusReport& report, OutputGuard forced, TickFrames& out);
  std::uint8_t next_counter() const { return counter_; }
  const Vec6& residual() const { return residual_; }
  const WireConfig& config() const { return config_; }

 private:
  WireConfig config_{};
  bool valid_{false};
  std::uint8_t counter_{0};
  Vec6 residual_{Vec6::Zero()};
  bool has_previous_{false};   ///< previous_in_ / previous_want_ are meaningful
  Vec6 previous_in_{Vec6::Zero()};
  Vec6 previous_want_{Vec6::Zero()};
};

/// One decoded linear or angular frame.
struct VectorFrame {
  std::uint8_t counter{0};
  std::int16_t raw[3]{0, 0, 0};
  Real value[3]{0, 0, 0};   ///< raw * kVelocityLsb [m/s or rad/s]
};

/// One decoded status frame.
struct StatusFrame {
  std::uint8_t counter{0};
  std::uint8_t state{0};        ///< NavState value (4 bits)
  std::uint8_t guard{0};        ///< OutputGuard value (4 bits)
  std::uint8_t fault{0};        ///< FaultReason value (4 bits)
  std::uint8_t flags{0};        ///< kFlag* bits (4 bits)
  std::int8_t interest_set{-1};
  std::uint8_t visible_count{0};
  std::uint16_t overrun_count{0};
};

enum class DecodeResult : std::uint8_t {
  Ok = 0,
  WrongId,       ///< the frame's id is not the expected one (not an error for a bus listener)
  WrongLength,   ///< DLC is not 8
  BadCrc,        ///< byte 0 does not match CRC-8/AUTOSAR of id + bytes 1..7
  InvalidValue,  ///< a reserved raw value (-32768), an out-of-range enum field, an interest set < -1
};

const char* to_string(DecodeResult r);

/// CRC of a frame as the format defines it (over the id, little-endian, then bytes 1..7).
std::uint8_t frame_crc(std::uint32_t id, const std::uint8_t data[kCanMaxDataLength]);

DecodeResult decode_vector_frame(const CanFrame& frame, std::uint32_t expected_id, VectorFrame& out);
DecodeResult decode_status_frame(const CanFrame& frame, std::uint32_t expected_id, StatusFrame& out);

}  // namespace vmnav::wire
