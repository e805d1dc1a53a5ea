// Failure injection of the simulated hardware. See fault_injection.hpp.
#include "vmnav/sim/fault_injection.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "vmnav/wire/wire_format.hpp"

namespace vmnav::sim {

namespace {

struct TypeName {
  FailureType type;
  const char* name;
};
constexpr TypeName kTypeNames[] = {
    {FailureType::Ok, "ok"},           {FailureType::Off, "off"},
    {FailureType::Stuck, "stuck"},     {FailureType::Garbage, "garbage"},
    {FailureType::Wrong, "wrong"},     {FailureType::Slow, "slow"},
    {FailureType::Delayed, "delayed"}, {FailureType::Intermittent, "intermittent"},
    {FailureType::BusOff, "bus_off"},
};

Real uniform01(std::mt19937_64& rng) {
  return static_cast<Real>(rng() >> 11) * (1.0 / 9007199254740992.0);  // 53 bits
}

// a + b for a time and a non-negative latency, saturated (a delay of 1e300 s: never due).
hal::Nanoseconds add_ns(hal::Nanoseconds a, hal::Nanoseconds b) {
  return b > std::numeric_limits<hal::Nanoseconds>::max() - a ? std::numeric_limits<hal::Nanoseconds>::max() : a + b;
}

}  // namespace

hal::Nanoseconds seconds_to_ns(Real seconds) {
  const Real ns = seconds * 1e9;
  // llround is undefined beyond the int64 range (9.22e18 ns): saturate first.
  if (!(ns < 9.2e18)) return std::numeric_limits<hal::Nanoseconds>::max();
  if (ns <= -9.2e18) return std::numeric_limits<hal::Nanoseconds>::min();
  return static_cast<hal::Nanoseconds>(std::llround(ns));
}

bool in_window(hal::Nanoseconds t, Real start_s, Real duration_s) {
  const hal::Nanoseconds start = seconds_to_ns(start_s);
  if (t < start) return false;
  if (duration_s <= 0) return true;  // until the end
  // t - start in unsigned: exact for t >= start, whatever their signs.
  return static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(start) <
         static_cast<std::uint64_t>(seconds_to_ns(duration_s));
}

const char* to_string(FailureType t) {
  for (const TypeName& n : kTypeNames)
    if (n.type == t) return n.name;
  return "unknown";
}

bool failure_type_from_string(const char* name, FailureType& out) {
  for (const TypeName& n : kTypeNames) {
    if (std::strcmp(n.name, name) == 0) {
      out = n.type;
      return true;
    }
  }
  return false;
}

const FailureWindow* active_window_ns(const std::vector<FailureWindow>& windows, hal::Nanoseconds t) {
  for (const FailureWindow& w : windows)
    if (w.active_ns(t)) return &w;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
hal::FeatureResult FaultyFeatureSource::poll(TrackedFrame& frame, hal::Nanoseconds& capture_time) {
  TrackedFrame f;
  hal::Nanoseconds c = 0;
  const hal::FeatureResult r = inner_.poll(f, c);
  const bool got = r == hal::FeatureResult::NewFrame;
  if (got) ++counters_.frames_in;
  const FailureWindow* w = active_window_ns(windows_, t_);
  const FailureType type = w != nullptr ? w->type : FailureType::Ok;
  if (type == FailureType::Delayed) {
    if (got) {
      ++counters_.frames_delayed;
      delayed_.push_back({f, c, add_ns(t_, seconds_to_ns(w->delay_s))});
    }
    // The newest frame that is due (FeatureSource: older pending frames are dropped).
    bool due = false;
    while (!delayed_.empty() && delayed_.front().deliver_at <= t_) {
      if (due) ++counters_.frames_dropped;
      frame = delayed_.front().frame;
      capture_time = delayed_.front().capture_time;
      delayed_.pop_front();
      due = true;
    }
    return due ? hal::FeatureResult::NewFrame : hal::FeatureResult::NoNewFrame;
  }
  if (!delayed_.empty()) {
    // The delay is over: the newest frame wins, the backlog is dropped (not a lasting lag).
    if (!got) {
      frame = delayed_.back().frame;
      capture_time = delayed_.back().capture_time;
      counters_.frames_dropped += delayed_.size() - 1;
      delayed_.clear();
      return hal::FeatureResult::NewFrame;
    }
    counters_.frames_dropped += delayed_.size();
    delayed_.clear();
  }
  if (!got) return r;
  switch (type) {
    case FailureType::Ok:
    case FailureType::BusOff:  // not a camera failure
      break;
    case FailureType::Off:
      ++counters_.frames_dropped;
      return hal::FeatureResult::NoNewFrame;
    case FailureType::Stuck:
      if (has_last_good_) {
        f = last_good_;  // the driver hands out its last buffer again, newly stamped
        ++counters_.frames_altered;
      }
      frame = f;
      capture_time = c;
      return hal::FeatureResult::NewFrame;
    case FailureType::Garbage: {
      // Random ids (duplicates likely) and pixels anywhere, some absurd.
      for (Count k = 0; k < f.count; ++k) {
        f.points[k].id = static_cast<PointId>(rng_() % 512);
        f.points[k].xp = Vec2(uniform01(rng_) * 4000 - 1000, uniform01(rng_) * 4000 - 1000);
      }
      ++counters_.frames_altered;
      break;
    }
    case FailureType::Wrong: {
      // Every point keeps its pixels but takes the next point's id: plausible, all wrong.
      if (f.count > 1) {
        const PointId first = f.points[0].id;
        for (Count k = 0; k + 1 < f.count; ++k) f.points[k].id = f.points[k + 1].id;
        f.points[f.count - 1].id = first;
      }
      ++counters_.frames_altered;
      break;
    }
    case FailureType::Slow:
      if (has_slow_delivery_ && t_ - last_slow_delivery_ < seconds_to_ns(w->period_s)) {
        ++counters_.frames_dropped;
        return hal::FeatureResult::NoNewFrame;
      }
      has_slow_delivery_ = true;
      last_slow_delivery_ = t_;
      break;
    case FailureType::Delayed:  // handled above
      break;
    case FailureType::Intermittent:
      if (uniform01(rng_) < w->rate) {
        ++counters_.frames_dropped;
        return hal::FeatureResult::NoNewFrame;
      }
      break;
  }
  if (type == FailureType::Ok || type == FailureType::BusOff) {
    last_good_ = f;
    has_last_good_ = true;
  }
  frame = f;
  capture_time = c;
  return hal::FeatureResult::NewFrame;
}

// ---------------------------------------------------------------------------------------------
void FaultyCanPort::set_time_ns(hal::Nanoseconds t) {
  t_ = t;
  // Delayed frames reach the bus when due (the deadline was checked when they were sent).
  while (!delayed_.empty() && delayed_.front().deliver_at <= t_) {
    (void)inner_.send(delayed_.front().frame, std::numeric_limits<hal::Nanoseconds>::max());
    delayed_.pop_front();
  }
}

std::uint32_t FaultyCanPort::slot_of(std::uint32_t id) const {
  for (std::uint32_t k = 0; k < 3; ++k)
    if (ids_[k] == id) return k;
  return 3;
}

hal::CanSendResult FaultyCanPort::send(const hal::CanFrame& frame, hal::Nanoseconds deadline) {
  const FailureWindow* w = active_window_ns(windows_, t_);
  const FailureType type = w != nullptr ? w->type : FailureType::Ok;
  const std::uint32_t slot = slot_of(frame.id);
  const bool ours = slot < 3;
  hal::CanFrame f = frame;
  switch (type) {
    case FailureType::Ok:
      if (ours) {
        stuck_[slot] = frame;
        has_stuck_[slot] = true;
      }
      break;
    case FailureType::Off:
      ++counters_.can_refused;
      return hal::CanSendResult::Down;
    case FailureType::BusOff:
      ++counters_.can_refused;
      return hal::CanSendResult::BusOff;
    case FailureType::Stuck:
      if (ours && has_stuck_[slot]) {
        f = stuck_[slot];
        ++counters_.can_frames_altered;
      }
      break;
    case FailureType::Garbage:
      for (std::uint8_t& b : f.data) b = static_cast<std::uint8_t>(rng_());
      ++counters_.can_frames_altered;
      break;
    case FailureType::Wrong:
      if (ours) {
        f.id = ids_[(slot + 1) % 3];
        ++counters_.can_frames_altered;
      }
      break;
    case FailureType::Slow:
      if (has_slow_send_ && t_ - last_slow_send_ < seconds_to_ns(w->period_s)) {
        ++counters_.can_refused;
        return hal::CanSendResult::WouldBlock;
      }
      has_slow_send_ = true;
      last_slow_send_ = t_;
      break;
    case FailureType::Delayed:
      delayed_.push_back({f, deadline, add_ns(t_, seconds_to_ns(w->delay_s))});
      return hal::CanSendResult::Ok;
    case FailureType::Intermittent:
      if (uniform01(rng_) < w->rate) {
        ++counters_.can_frames_lost;
        return hal::CanSendResult::Ok;  // the port queued it; the bus lost it
      }
      break;
  }
  return inner_.send(f, deadline);
}

hal::CanReceiveResult FaultyCanPort::receive(hal::CanFrame& frame, hal::Nanoseconds& rx_time) {
  return inner_.receive(frame, rx_time);
}

hal::CanBusState FaultyCanPort::bus_state() const {
  const FailureWindow* w = active_window_ns(windows_, t_);
  if (w != nullptr && w->type == FailureType::Off) return hal::CanBusState::Down;
  if (w != nullptr && w->type == FailureType::BusOff) return hal::CanBusState::BusOff;
  return inner_.bus_state();
}

}  // namespace vmnav::sim
