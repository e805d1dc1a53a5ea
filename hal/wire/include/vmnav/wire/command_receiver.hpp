// vmnav/wire/command_receiver.hpp -- the reference receiver: what a motor controller runs on
// the velocity stream (docs/wire-format.md, "Receiver rules"). Portable, no heap.
//
// Feed it every received frame (on_frame) and call update(now) once per control cycle; it
// returns the twist to apply, which is zero unless a fresh valid stream is active:
//   - a frame is checked: length, CRC (over id + bytes 1..7), reserved values;
//   - the linear and angular frames of one counter value form a command; they must both
//     arrive within pair_window_ns of each other (else the older half is "stale");
//   - command counters must advance: same counter again = duplicate (rejected); a step of
//     1..max_counter_step is accepted (step - 1 commands counted as lost); anything else is
//     out of order / replayed (rejected);
//   - limits: a command with a component beyond the receiver's own wire.max_linear /
//     max_angular (as the encoder rounds the limit: max_raw_of_limit) is refused and latches
//     the receiver (zero): the sender is not configured like this motor controller;
//   - deadman: no accepted command for deadman_ns -> zero velocity, latched; it unlatches
//     only after resync_commands consecutive commands (counter steps of exactly 1).
// The CRC and counter protect against corruption and stale data, not against an attacker.
#pragma once

#include <cstdint>

#include "vmnav/core/types.hpp"
#include "vmnav/wire/wire_format.hpp"

namespace vmnav::wire {

struct ReceiverConfig {
  WireConfig wire{};
  std::int64_t deadman_ns{100000000};     ///< 100 ms without an accepted command -> zero
  std::int64_t pair_window_ns{20000000};  ///< max time between the two halves of a command
  std::uint8_t max_counter_step{8};       ///< larger forward jumps are rejected (1..127)
  std::uint8_t resync_commands{3};        ///< consecutive commands needed to unlatch (>= 1)
};

/// What on_frame did with one frame.
enum class RxVerdict : std::uint8_t {
  Ignored = 0,     ///< not one of the format's ids
  HalfStored,      ///< a valid linear/angular half waiting for its partner
  Accepted,        ///< completed a command that was accepted (or counted toward resync)
  StatusUpdated,   ///< a valid status frame
  BadLength,
  BadCrc,
  InvalidValue,
  Duplicate,       ///< command counter equal to the last accepted one
  OutOfOrder,      ///< counter behind the last accepted one, or too far ahead
  OutOfRange,      ///< a component beyond the receiver's limits: refused, receiver latched
};

const char* to_string(RxVerdict v);

struct ReceiverCounters {
  std::uint32_t frames{0};          ///< frames with one of the format's ids
  std::uint32_t accepted{0};        ///< commands accepted (active or resyncing)
  std::uint32_t bad_length{0};
  std::uint32_t bad_crc{0};
  std::uint32_t invalid_value{0};
  std::uint32_t duplicates{0};
  std::uint32_t out_of_order{0};
  std::uint32_t out_of_range{0};    ///< commands beyond the limits (each latched the receiver)
  std::uint32_t lost{0};            ///< counter values skipped by accepted commands
  std::uint32_t stale_halves{0};    ///< halves dropped: partner missing or too late
  std::uint32_t deadman_trips{0};
};

enum class ReceiverState : std::uint8_t {
  Latched = 0,  ///< zero output: start-up or deadman; waiting for a fresh valid stream
  Active,       ///< applying the last accepted command
};

class CommandReceiver {
 public:
  /// Returns InvalidConfig (and keeps the receiver latched, rejecting everything) when the
  /// configuration is invalid (wire config, deadman_ns <= 0, pair_window_ns < 0,
  /// max_counter_step 0 or > 127, resync_commands 0).
  WireStatus configure(const ReceiverConfig& config);

  /// One received frame with its receive time [ns, the caller's monotonic clock].
  RxVerdict on_frame(const CanFrame& frame, std::int64_t rx_time_ns);

  /// Advances the deadman to `now_ns` and returns the twist to apply (zero when latched).
  const Vec6& update(std::int64_t now_ns);

  ReceiverState state() const { return state_; }
  const ReceiverCounters& counters() const { return counters_; }
  bool has_status() const { return has_status_; }
  const StatusFrame& last_status() const { return status_; }
  std::uint8_t last_counter() const { return last_counter_; }
  /// Receive time of the last accepted command.
  std::int64_t last_accept_ns() const { return last_accept_ns_; }

 private:
  struct Half {
    bool valid{false};
    VectorFrame frame{};
    std::int64_t rx_ns{0};
  };
  RxVerdict complete(std::int64_t rx_ns);
  void latch();

  ReceiverConfig config_{};
  std::int16_t max_raw_linear_{0};   ///< max_raw_of_limit(config_.wire.max_linear), set by configure()
  std::int16_t max_raw_angular_{0};  ///< ... of max_angular
  bool configured_{false};
  ReceiverState state_{ReceiverState::Latched};
  ReceiverCounters counters_{};
  Half linear_{}, angular_{};
  Vec6 command_{Vec6::Zero()};
  Vec6 output_{Vec6::Zero()};
  bool has_last_{false};            ///< last_counter_ is meaningful (stream or candidate)
  std::uint8_t last_counter_{0};
  std::uint8_t resync_run_{0};      ///< consecutive commands seen while latched
  bool has_stale_{false};           ///< latched: stale_counter_ is the last command accepted
  std::uint8_t stale_counter_{0};   ///< ... which may not unlatch (it is the old command)
  std::int64_t last_accept_ns_{0};
  bool has_status_{false};
  StatusFrame status_{};
};

}  // namespace vmnav::wire
