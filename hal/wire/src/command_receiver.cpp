#include "vmnav/wire/command_receiver.hpp"

namespace vmnav::wire {

const char* to_string(RxVerdict v) {
  switch (v) {
    case RxVerdict::Ignored: return "ignored";
    case RxVerdict::HalfStored: return "half stored";
    case RxVerdict::Accepted: return "accepted";
    case RxVerdict::StatusUpdated: return "status updated";
    case RxVerdict::BadLength: return "bad length";
    case RxVerdict::BadCrc: return "bad crc";
    case RxVerdict::InvalidValue: return "invalid value";
    case RxVerdict::Duplicate: return "duplicate";
    case RxVerdict::OutOfOrder: return "out of order";
    case RxVerdict::OutOfRange: return "out of range";
  }
  return "unknown";
}

WireStatus CommandReceiver::configure(const ReceiverConfig& c) {
  *this = CommandReceiver{};
  if (validate(c.wire) != WireStatus::Ok || c.deadman_ns <= 0 || c.pair_window_ns < 0 ||
      c.max_counter_step == 0 || c.max_counter_step > 127 || c.resync_commands == 0)
    return WireStatus::InvalidConfig;
  config_ = c;
  max_raw_linear_ = max_raw_of_limit(c.wire.max_linear);
  max_raw_angular_ = max_raw_of_limit(c.wire.max_angular);
  configured_ = true;
  return WireStatus::Ok;
}

void CommandReceiver::latch() {
  state_ = ReceiverState::Latched;
  output_.setZero();
  resync_run_ = 0;
  // A fresh stream may start at any counter value, except the last one accepted: that is the
  // old command again (a stuck or replaying sender), which must not unlatch the receiver.
  has_stale_ = has_last_;
  stale_counter_ = last_counter_;
  has_last_ = false;
}

RxVerdict CommandReceiver::on_frame(const CanFrame& frame, std::int64_t rx_ns) {
  if (!configured_) return RxVerdict::Ignored;
  const WireConfig& w = config_.wire;
  const bool is_linear = frame.id == w.linear_id;
  const bool is_angular = frame.id == w.angular_id;
  const bool is_status = frame.id == w.status_id;
  if (!is_linear && !is_angular && !is_status) return RxVerdict::Ignored;
  ++counters_.frames;

  DecodeResult r;
  VectorFrame vf;
  StatusFrame sf;
  if (is_status) {
    r = decode_status_frame(frame, frame.id, sf);
  } else {
    r = decode_vector_frame(frame, frame.id, vf);
  }
  switch (r) {
    case DecodeResult::Ok: break;
    case DecodeResult::WrongLength: ++counters_.bad_length; return RxVerdict::BadLength;
    case DecodeResult::BadCrc: ++counters_.bad_crc; return RxVerdict::BadCrc;
    case DecodeResult::InvalidValue:
    case DecodeResult::WrongId: ++counters_.invalid_value; return RxVerdict::InvalidValue;
  }
  if (is_status) {
    status_ = sf;
    has_status_ = true;
    return RxVerdict::StatusUpdated;
  }

  Half& mine = is_linear ? linear_ : angular_;
  Half& other = is_linear ? angular_ : linear_;
  if (mine.valid) ++counters_.stale_halves;  // its partner never came
  mine.valid = true;
  mine.frame = vf;
  mine.rx_ns = rx_ns;
  if (!other.valid) return RxVerdict::HalfStored;
  if (other.frame.counter != vf.counter) {
    // The partner belongs to another tick: the older half cannot complete any more.
    ++counters_.stale_halves;
    other.valid = false;
    return RxVerdict::HalfStored;
  }
  const std::int64_t gap = rx_ns >= other.rx_ns ? rx_ns - other.rx_ns : other.rx_ns - rx_ns;
  if (gap > config_.pair_window_ns) {
    ++counters_.stale_halves;
    other.valid = false;
    return RxVerdict::HalfStored;
  }
  return complete(rx_ns);
}

RxVerdict CommandReceiver::complete(std::int64_t rx_ns) {
  const std::uint8_t c = linear_.frame.counter;
  Vec6 v;
  bool in_range = true;
  const std::int32_t max_linear = max_raw_linear_, max_angular = max_raw_angular_;
  for (int k = 0; k < 3; ++k) {
    v[k] = linear_.frame.value[k];
    v[3 + k] = angular_.frame.value[k];
    const std::int32_t lin = linear_.frame.raw[k], ang = angular_.frame.raw[k];  // never -32768
    in_range = in_range && lin <= max_linear && -lin <= max_linear && ang <= max_angular && -ang <= max_angular;
  }
  linear_.valid = false;
  angular_.valid = false;
  if (!in_range) {
    // Not this motor controller's limits: the sender is configured for another robot (or is
    // not ours). Applying it is unsafe, holding the previous command too: zero, latched.
    ++counters_.out_of_range;
    latch();
    return RxVerdict::OutOfRange;
  }

  if (has_last_) {
    const auto step = static_cast<std::uint8_t>(c - last_counter_);  // modulo 256
    if (step == 0) {
      ++counters_.duplicates;
      return RxVerdict::Duplicate;
    }
    if (state_ == ReceiverState::Active) {
      if (step > config_.max_counter_step) {
        ++counters_.out_of_order;
        return RxVerdict::OutOfOrder;
      }
      counters_.lost += static_cast<std::uint32_t>(step - 1);
    } else {
      // Resynchronising: only an unbroken run of +1 steps counts toward unlatching.
      resync_run_ = step == 1 ? static_cast<std::uint8_t>(resync_run_ + 1) : std::uint8_t{1};
    }
  } else {
    if (has_stale_ && c == stale_counter_) {
      ++counters_.duplicates;
      return RxVerdict::Duplicate;
    }
    resync_run_ = 1;
  }
  has_stale_ = false;
  has_last_ = true;
  last_counter_ = c;
  ++counters_.accepted;
  if (state_ == ReceiverState::Latched) {
    if (resync_run_ < config_.resync_commands) return RxVerdict::Accepted;
    state_ = ReceiverState::Active;
  }
  command_ = v;
  output_ = v;
  last_accept_ns_ = rx_ns;
  return RxVerdict::Accepted;
}

const Vec6& CommandReceiver::update(std::int64_t now_ns) {
  if (state_ == ReceiverState::Active && now_ns - last_accept_ns_ > config_.deadman_ns) {
    ++counters_.deadman_trips;
    latch();
  }
  return output_;
}

}  // namespace vmnav::wire
