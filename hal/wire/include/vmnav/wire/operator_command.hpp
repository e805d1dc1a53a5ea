// vmnav/wire/operator_command.hpp -- the one frame the controller listens to: an operator's
// command (docs/wire-format.md, "Operator command frame"; hal/can/vmnav.dbc). Portable: no heap,
// no exceptions, no OS headers.
//
//   command (default id 0x123), DLC 8:
//     byte 0   CRC-8/AUTOSAR over the id (2 bytes, little-endian) then bytes 1..7, as the
//              controller's own frames (frame_crc)
//     byte 1   the sender's counter (any value; see CommandGate for what it is used for)
//     byte 2   OperatorCommand
//     bytes 3-7  reserved, 0
// A command acts once however often its frame is repeated: a sender repeats it (a lost frame
// would lose the command), the CommandGate drops the repeats.
#pragma once

#include <cstdint>

#include "vmnav/core/types.hpp"
#include "vmnav/wire/can_frame.hpp"
#include "vmnav/wire/wire_format.hpp"

namespace vmnav::wire {

constexpr std::uint32_t kDefaultCommandId = 0x123;

/// Byte 2 of the command frame. Values are part of the wire format; others are refused.
enum class OperatorCommand : std::uint8_t {
  Rearm = 1,  ///< lift a fault that holds until re-load (SetLost, a held TrackJump) in place:
              ///< Navigator::rearm(); the motion restarts by the resume rule
};
constexpr OperatorCommand kLastOperatorCommand = OperatorCommand::Rearm;

const char* to_string(OperatorCommand c);

struct CommandFrame {
  std::uint8_t counter{0};
  OperatorCommand command{OperatorCommand::Rearm};
};

/// The sender's side (a supervisor, a test, `cansend`): the frame of `command` with `counter`
/// on `id`. Returns InvalidConfig (out untouched) for an id above 0x7FF or a command outside
/// OperatorCommand, else Ok.
WireStatus encode_command_frame(std::uint32_t id, std::uint8_t counter, OperatorCommand command, CanFrame& out);

/// Checks id, length 8, CRC, then the command (a known OperatorCommand) and bytes 3-7 (zero):
/// InvalidValue otherwise. out is written only on Ok.
DecodeResult decode_command_frame(const CanFrame& frame, std::uint32_t expected_id, CommandFrame& out);

struct CommandGateConfig {
  std::uint32_t id{kDefaultCommandId};
  /// A frame with the counter and command of the last accepted one, received within this
  /// time of the last frame of it (accepted or repeat), is a repeat: a frame sent on and on
  /// is one command. After that much silence the same frame is a new command (a sender that
  /// restarts its counter at each press). > 0 [ns].
  std::int64_t repeat_window_ns{1000000000};
};

/// What CommandGate::on_frame did with one frame.
enum class CommandVerdict : std::uint8_t {
  Ignored = 0,  ///< another id: not for the gate
  New,          ///< a valid command to act on (out filled)
  Repeat,       ///< the last accepted command again, within repeat_window_ns: dropped
  Invalid,      ///< the command id with a bad length, CRC or value: dropped
};

const char* to_string(CommandVerdict v);

struct CommandGateCounters {
  std::uint64_t accepted{0};  ///< New
  std::uint64_t repeats{0};
  std::uint64_t invalid{0};
};

/// The controller's side: decodes the frames of config.id and lets each command through once.
class CommandGate {
 public:
  /// Returns InvalidConfig (and every frame is then Ignored) for an id above 0x7FF or a
  /// window <= 0.
  WireStatus configure(const CommandGateConfig& config);
  /// rx_time [ns]: when the frame was received (the port's clock).
  CommandVerdict on_frame(const CanFrame& frame, std::int64_t rx_time, CommandFrame& out);
  /// configure() succeeded: frames of the id are taken (else every frame is Ignored).
  bool configured() const { return valid_; }
  const CommandGateCounters& counters() const { return counters_; }

 private:
  CommandGateConfig config_{};
  bool valid_{false};
  bool has_last_{false};
  CommandFrame last_{};
  std::int64_t last_time_{0};
  CommandGateCounters counters_{};
};

}  // namespace vmnav::wire
