#include "vmnav/wire/operator_command.hpp"

namespace vmnav::wire {

const char* to_string(OperatorCommand c) {
  switch (c) {
    case OperatorCommand::Rearm: return "rearm";
  }
  return "unknown";
}

const char* to_string(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::Ignored: return "ignored";
    case CommandVerdict::New: return "new";
    case CommandVerdict::Repeat: return "repeat";
    case CommandVerdict::Invalid: return "invalid";
  }
  return "unknown";
}

namespace {
bool is_known(std::uint8_t command) {
  return command >= static_cast<std::uint8_t>(OperatorCommand::Rearm) &&
         command <= static_cast<std::uint8_t>(kLastOperatorCommand);
}
}  // namespace

WireStatus encode_command_frame(std::uint32_t id, std::uint8_t counter, OperatorCommand command, CanFrame& out) {
  if (id > kCanMaxStandardId || !is_known(static_cast<std::uint8_t>(command))) return WireStatus::InvalidConfig;
  CanFrame f{};
  f.id = id;
  f.length = kCanMaxDataLength;
  f.data[1] = counter;
  f.data[2] = static_cast<std::uint8_t>(command);
  f.data[0] = frame_crc(id, f.data);
  out = f;
  return WireStatus::Ok;
}

DecodeResult decode_command_frame(const CanFrame& frame, std::uint32_t expected_id, CommandFrame& out) {
  if (frame.id != expected_id) return DecodeResult::WrongId;
  if (frame.length != kCanMaxDataLength) return DecodeResult::WrongLength;
  if (frame.data[0] != frame_crc(frame.id, frame.data)) return DecodeResult::BadCrc;
  if (!is_known(frame.data[2])) return DecodeResult::InvalidValue;
  for (int k = 3; k < kCanMaxDataLength; ++k)
    if (frame.data[k] != 0) return DecodeResult::InvalidValue;
  out.counter = frame.data[1];
  out.command = static_cast<OperatorCommand>(frame.data[2]);
  return DecodeResult::Ok;
}

WireStatus CommandGate::configure(const CommandGateConfig& config) {
  config_ = config;
  has_last_ = false;
  counters_ = CommandGateCounters{};
  valid_ = config.id <= kCanMaxStandardId && config.repeat_window_ns > 0;
  return valid_ ? WireStatus::Ok : WireStatus::InvalidConfig;
}

CommandVerdict CommandGate::on_frame(const CanFrame& frame, std::int64_t rx_time, CommandFrame& out) {
  if (!valid_ || frame.id != config_.id) return CommandVerdict::Ignored;
  CommandFrame c;
  if (decode_command_frame(frame, config_.id, c) != DecodeResult::Ok) {
    ++counters_.invalid;
    return CommandVerdict::Invalid;
  }
  // The time since the last frame of this command, in uint64 (exact for rx_time >= last_time_,
  // any int64 values); a clock that went backwards counts as within the window.
  const bool same = has_last_ && c.counter == last_.counter && c.command == last_.command;
  const bool within =
      same && (rx_time < last_time_ || static_cast<std::uint64_t>(rx_time) - static_cast<std::uint64_t>(last_time_) <=
                                           static_cast<std::uint64_t>(config_.repeat_window_ns));
  if (within) {
    last_time_ = rx_time;  // a frame repeated on and on is one command
    ++counters_.repeats;
    return CommandVerdict::Repeat;
  }
  last_ = c;
  last_time_ = rx_time;
  has_last_ = true;
  ++counters_.accepted;
  out = c;
  return CommandVerdict::New;
}

}  // namespace vmnav::wire
