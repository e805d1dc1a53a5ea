// Test doubles of the hal interfaces: a fake clock that only moves when told, a scripted
// task, a recording CAN port.
#pragma once

#include <cstdint>
#include <vector>

#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/clock.hpp"
#include "vmnav/hal/executive.hpp"
#include "vmnav/hal/feature_source.hpp"

namespace vmnav::test {

/// Time stands still except when sleep_until jumps to the wake time (plus wake_latency) or a
/// test advances it (a task "executing").
class FakeClock final : public hal::Clock {
 public:
  hal::Nanoseconds t{1000};
  hal::Nanoseconds wake_latency{0};
  int interrupts_before_sleep{0};  ///< the next sleeps return Interrupted this many times
  std::vector<hal::Nanoseconds> sleeps;  ///< requested wake times
  hal::Nanoseconds now() override { return t; }
  hal::SleepResult sleep_until(hal::Nanoseconds wake_at) override {
    if (interrupts_before_sleep > 0) {
      --interrupts_before_sleep;
      return hal::SleepResult::Interrupted;
    }
    sleeps.push_back(wake_at);
    if (t < wake_at) t = wake_at;
    t += wake_latency;
    return hal::SleepResult::Ok;
  }
};

/// A task whose update "takes" durations[tick] of fake time.
class ScriptedTask final : public hal::PeriodicTask {
 public:
  ScriptedTask(FakeClock& clock, std::vector<hal::Nanoseconds> durations)
      : clock_(clock), durations_(std::move(durations)) {}
  std::vector<hal::TickContext> ticks;
  std::vector<char> phases;
  std::uint64_t stop_after{0};  ///< keep_running false after this many ticks (0: never)
  void read(const hal::TickContext&) override { phases.push_back('r'); }
  void update(const hal::TickContext& t) override {
    phases.push_back('u');
    if (t.tick < durations_.size()) clock_.t += durations_[t.tick];
  }
  void write(const hal::TickContext& t) override {
    phases.push_back('w');
    ticks.push_back(t);
  }
  bool keep_running() const override { return stop_after == 0 || ticks.size() < stop_after; }

 private:
  FakeClock& clock_;
  std::vector<hal::Nanoseconds> durations_;
};

/// Records sent frames; results can be scripted per send.
class RecordingCanPort final : public hal::CanPort {
 public:
  explicit RecordingCanPort(hal::Clock& clock) : clock_(clock) {}
  std::vector<hal::CanFrame> sent;
  std::vector<hal::CanSendResult> script;  ///< consumed front to back; empty: Ok
  hal::CanSendResult send(const hal::CanFrame& f, hal::Nanoseconds deadline) override {
    if (clock_.now() > deadline) {
      ++counters_.deadline_missed;
      return hal::CanSendResult::DeadlineMissed;
    }
    hal::CanSendResult r = hal::CanSendResult::Ok;
    if (!script.empty()) {
      r = script.front();
      script.erase(script.begin());
    }
    if (r == hal::CanSendResult::Ok) {
      sent.push_back(f);
      ++counters_.sent;
    }
    return r;
  }
  hal::CanReceiveResult receive(hal::CanFrame&, hal::Nanoseconds&) override { return hal::CanReceiveResult::Empty; }
  hal::CanBusState bus_state() const override { return hal::CanBusState::ErrorActive; }
  const hal::CanPortCounters& counters() const override { return counters_; }

 private:
  hal::Clock& clock_;
  hal::CanPortCounters counters_{};
};

/// Hands out queued frames, one per poll; then NoNewFrame (or EndOfStream when set).
class QueueFeatureSource final : public hal::FeatureSource {
 public:
  struct Item {
    hal::FeatureResult result;
    TrackedFrame frame;
    hal::Nanoseconds t;
  };
  std::vector<Item> items;
  bool end_when_empty{false};
  hal::FeatureResult poll(TrackedFrame& frame, hal::Nanoseconds& t) override {
    if (items.empty()) return end_when_empty ? hal::FeatureResult::EndOfStream : hal::FeatureResult::NoNewFrame;
    Item it = items.front();
    items.erase(items.begin());
    if (it.result == hal::FeatureResult::NewFrame) {
      frame = it.frame;
      t = it.t;
    }
    return it.result;
  }
};

}  // namespace vmnav::test
