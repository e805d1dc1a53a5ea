// Reference receiver: pairing, CRC, duplicates, losses, out-of-order / replay, stale halves,
// deadman (latched until a fresh stream).
#include <gtest/gtest.h>

#include "vmnav/wire/command_receiver.hpp"

using namespace vmnav;
using namespace vmnav::wire;

namespace {

constexpr std::int64_t kMs = 1000000;

struct Stream {
  std::uint8_t counter{0};
  TickFrames next(const Vec6& v) {
    TickFrames f;
    StatusReport r;
    r.state = NavState::Navigating;
    r.fault = FaultReason::None;
    EXPECT_EQ(encode_tick(WireConfig{}, v, r, counter++, OutputGuard::None, f), WireStatus::Ok);
    return f;
  }
};

ReceiverConfig config() {
  ReceiverConfig c;
  c.deadman_ns = 100 * kMs;
  c.pair_window_ns = 10 * kMs;
  c.max_counter_step = 8;
  c.resync_commands = 3;
  return c;
}

Vec6 twist(double s) {
  Vec6 v;
  v << s, -s, 0.5 * s, 0.1 * s, -0.2 * s, 0;
  return v;
}

// Feeds a tick's three frames at time t and returns the verdict of the angular frame.
RxVerdict feed(CommandReceiver& rx, const TickFrames& f, std::int64_t t) {
  EXPECT_EQ(rx.on_frame(f.linear, t), RxVerdict::HalfStored);
  const RxVerdict v = rx.on_frame(f.angular, t);
  EXPECT_EQ(rx.on_frame(f.status, t), RxVerdict::StatusUpdated);
  return v;
}

}  // namespace

TEST(CommandReceiver, RejectsInvalidConfig) {
  CommandReceiver rx;
  ReceiverConfig c = config();
  c.resync_commands = 0;
  EXPECT_EQ(rx.configure(c), WireStatus::InvalidConfig);
  c = config();
  c.max_counter_step = 200;
  EXPECT_EQ(rx.configure(c), WireStatus::InvalidConfig);
  c = config();
  c.deadman_ns = 0;
  EXPECT_EQ(rx.configure(c), WireStatus::InvalidConfig);
  // An unconfigured receiver ignores everything and outputs zero.
  Stream s;
  EXPECT_EQ(rx.on_frame(s.next(twist(0.1)).linear, 0), RxVerdict::Ignored);
  EXPECT_TRUE(rx.update(0).isZero(0));
}

TEST(CommandReceiver, StartsLatchedAndActivatesAfterResyncRun) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  std::int64_t t = 0;
  for (int k = 0; k < 2; ++k, t += 40 * kMs) {
    EXPECT_EQ(feed(rx, s.next(twist(0.1)), t), RxVerdict::Accepted);
    EXPECT_EQ(rx.state(), ReceiverState::Latched);
    EXPECT_TRUE(rx.update(t).isZero(0));
  }
  EXPECT_EQ(feed(rx, s.next(twist(0.2)), t), RxVerdict::Accepted);
  EXPECT_EQ(rx.state(), ReceiverState::Active);
  const Vec6 out = rx.update(t);
  EXPECT_NEAR(out[0], 0.2, 1e-12);
  EXPECT_NEAR(out[4], -0.04, 1e-12);
  EXPECT_TRUE(rx.has_status());
}

TEST(CommandReceiver, DuplicatesReplaysAndBadCrcAreRejectedAndCounted) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  std::int64_t t = 0;
  TickFrames old;
  for (int k = 0; k < 5; ++k, t += 40 * kMs) {
    const TickFrames f = s.next(twist(0.1 * (k + 1)));
    if (k == 1) old = f;
    feed(rx, f, t);
  }
  const Vec6 before = rx.update(t);
  // Same tick again (duplicate).
  TickFrames again = s.next(twist(0.9));
  feed(rx, again, t);
  EXPECT_EQ(rx.on_frame(again.linear, t), RxVerdict::HalfStored);
  EXPECT_EQ(rx.on_frame(again.angular, t), RxVerdict::Duplicate);
  EXPECT_EQ(rx.counters().duplicates, 1u);
  // A replayed old tick (counter behind).
  EXPECT_EQ(rx.on_frame(old.linear, t), RxVerdict::HalfStored);
  EXPECT_EQ(rx.on_frame(old.angular, t), RxVerdict::OutOfOrder);
  EXPECT_EQ(rx.counters().out_of_order, 1u);
  // Corrupted frame.
  TickFrames next = s.next(twist(-0.3));
  CanFrame bad = next.linear;
  bad.data[3] ^= 0x10;
  EXPECT_EQ(rx.on_frame(bad, t), RxVerdict::BadCrc);
  EXPECT_EQ(rx.counters().bad_crc, 1u);
  CanFrame short_frame = next.angular;
  short_frame.length = 6;
  EXPECT_EQ(rx.on_frame(short_frame, t), RxVerdict::BadLength);
  // Output still the command accepted before the rejected ones... (0.9 was accepted once).
  EXPECT_NEAR(rx.update(t)[0], 0.9, 1e-12);
  (void)before;
  EXPECT_EQ(rx.state(), ReceiverState::Active);
}

TEST(CommandReceiver, CountsLossesAndRejectsLargeJumps) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  std::int64_t t = 0;
  for (int k = 0; k < 3; ++k, t += 10 * kMs) feed(rx, s.next(twist(0.1)), t);
  ASSERT_EQ(rx.state(), ReceiverState::Active);
  s.counter = static_cast<std::uint8_t>(s.counter + 3);  // three ticks lost
  EXPECT_EQ(feed(rx, s.next(twist(0.2)), t), RxVerdict::Accepted);
  EXPECT_EQ(rx.counters().lost, 3u);
  s.counter = static_cast<std::uint8_t>(s.counter + 50);  // beyond max_counter_step
  EXPECT_EQ(feed(rx, s.next(twist(0.3)), t), RxVerdict::OutOfOrder);
  EXPECT_NEAR(rx.update(t)[0], 0.2, 1e-12);
}

TEST(CommandReceiver, CounterWrapsAround) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  s.counter = 250;
  std::int64_t t = 0;
  for (int k = 0; k < 12; ++k, t += 10 * kMs) {
    const RxVerdict v = feed(rx, s.next(twist(0.01 * k)), t);
    EXPECT_EQ(v, RxVerdict::Accepted) << "tick " << k;
  }
  EXPECT_EQ(rx.counters().lost, 0u);
  EXPECT_EQ(rx.last_counter(), 5);
}

TEST(CommandReceiver, HalvesMustPairWithinWindowAndSameCounter) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  const TickFrames a = s.next(twist(0.1));
  const TickFrames b = s.next(twist(0.2));
  EXPECT_EQ(rx.on_frame(a.linear, 0), RxVerdict::HalfStored);
  EXPECT_EQ(rx.on_frame(b.angular, 1 * kMs), RxVerdict::HalfStored);  // other counter
  EXPECT_EQ(rx.counters().stale_halves, 1u);
  EXPECT_EQ(rx.on_frame(b.linear, 50 * kMs), RxVerdict::HalfStored);  // 49 ms later: too late
  EXPECT_EQ(rx.counters().stale_halves, 2u);
  EXPECT_EQ(rx.counters().accepted, 0u);
}

TEST(CommandReceiver, DeadmanZeroesLatchesAndNeedsFreshStream) {
  CommandReceiver rx;
  ASSERT_EQ(rx.configure(config()), WireStatus::Ok);
  Stream s;
  std::int64_t t = 0;
  for (int k = 0; k < 4; ++k, t += 40 * kMs) feed(rx, s.next(twist(0.3)), t);
  const std::int64_t last = t - 40 * kMs;
  ASSERT_EQ(rx.state(), ReceiverState::Active);
  EXPECT_FALSE(rx.update(last + 100 * kMs).isZero(0));  // exactly T: still valid
  EXPECT_TRUE(rx.update(last + 100 * kMs + 1).isZero(0));
  EXPECT_EQ(rx.state(), ReceiverState::Latched);
  EXPECT_EQ(rx.counters().deadman_trips, 1u);
  // The old stream resumes with one command: not enough to unlatch.
  t = last + 200 * kMs;
  EXPECT_EQ(feed(rx, s.next(twist(0.3)), t), RxVerdict::Accepted);
  EXPECT_TRUE(rx.update(t).isZero(0));
  // A restarted controller (counter from 0): needs resync_commands in a row.
  Stream fresh;
  for (int k = 0; k < 2; ++k, t += 40 * kMs) {
    feed(rx, fresh.next(twist(0.05)), t);
    EXPECT_TRUE(rx.update(t).isZero(0)) << k;
  }
  feed(rx, fresh.next(twist(0.05)), t);
  EXPECT_EQ(rx.state(), ReceiverState::Active);
  EXPECT_NEAR(rx.update(t)[0], 0.05, 1e-12);
}

// A stuck sender (or a replay) repeats the last command accepted before the deadman: that
// command never unlatches the receiver, even with resync_commands = 1 (the simulation's
// setting); a new counter does. (Found by the simulation's CAN "stuck" failure: the robot
// moved one tick in four on the old command.)
TEST(CommandReceiver, TheLastCommandBeforeTheDeadmanNeverUnlatches) {
  CommandReceiver rx;
  ReceiverConfig c = config();
  c.resync_commands = 1;
  ASSERT_EQ(rx.configure(c), WireStatus::Ok);
  Stream s;
  std::int64_t t = 0;
  TickFrames last;
  for (int k = 0; k < 4; ++k, t += 40 * kMs) feed(rx, last = s.next(twist(0.3)), t);
  ASSERT_EQ(rx.state(), ReceiverState::Active);
  for (int k = 0; k < 20; ++k, t += 40 * kMs) {
    const RxVerdict v = feed(rx, last, t);  // the same frames again and again
    EXPECT_EQ(v, RxVerdict::Duplicate) << k;
    const bool zero = rx.update(t).isZero(0);
    if (k >= 3) {
      EXPECT_TRUE(zero) << "tick " << k << ": the stuck command moved the robot";
    }
  }
  EXPECT_EQ(rx.state(), ReceiverState::Latched);
  EXPECT_EQ(rx.counters().deadman_trips, 1u);
  EXPECT_GE(rx.counters().duplicates, 20u);
  EXPECT_EQ(feed(rx, s.next(twist(0.2)), t), RxVerdict::Accepted);  // the stream moves on
  EXPECT_EQ(rx.state(), ReceiverState::Active);
  EXPECT_NEAR(rx.update(t)[0], 0.2, 1e-12);
}

// The receiver's own limits hold whatever the sender was configured with: a command beyond
// them is refused and latches the receiver (zero), until a fresh in-range stream resyncs it.
// A command at the limit (the encoder clamps to it, then rounds) passes.
TEST(CommandReceiver, ACommandBeyondTheReceiversLimitsLatchesIt) {
  CommandReceiver rx;
  ReceiverConfig c = config();
  c.wire.max_linear = 0.5;
  c.wire.max_angular = 0.33335;  // not on the 0.0001 grid: the encoder rounds it to 0.3334
  ASSERT_EQ(rx.configure(c), WireStatus::Ok);
  WireConfig sender;  // another robot's limits (2 m/s, 2 rad/s)
  StatusReport r;
  r.state = NavState::Navigating;
  r.fault = FaultReason::None;
  std::uint8_t counter = 0;
  auto send = [&](const Vec6& v, std::int64_t t) {
    TickFrames f;
    EXPECT_EQ(encode_tick(sender, v, r, counter++, OutputGuard::None, f), WireStatus::Ok);
    return feed(rx, f, t);
  };
  Vec6 at_limit;
  at_limit << 0.5, -0.5, 0, 0, 0, -0.33335;
  std::int64_t t = 0;
  for (int k = 0; k < 4; ++k, t += kMs) EXPECT_EQ(send(at_limit, t), RxVerdict::Accepted) << k;
  ASSERT_EQ(rx.state(), ReceiverState::Active);
  EXPECT_EQ(rx.update(t)[0], 0.5);
  EXPECT_EQ(rx.update(t)[5], -0.3334);

  Vec6 fast = at_limit;
  fast[0] = 0.5001;  // one LSB beyond
  EXPECT_EQ(send(fast, t), RxVerdict::OutOfRange);
  EXPECT_EQ(rx.counters().out_of_range, 1u);
  EXPECT_EQ(rx.state(), ReceiverState::Latched);
  EXPECT_TRUE(rx.update(t).isZero(0));
  Vec6 spin = Vec6::Zero();
  spin[4] = -0.3335;
  t += kMs;
  EXPECT_EQ(send(spin, t), RxVerdict::OutOfRange);
  EXPECT_EQ(rx.counters().out_of_range, 2u);

  // In range again: resync_commands (3) consecutive commands unlatch it.
  for (int k = 0; k < 3; ++k) {
    t += kMs;
    EXPECT_EQ(send(twist(0.1), t), RxVerdict::Accepted) << k;
    EXPECT_EQ(rx.state(), k < 2 ? ReceiverState::Latched : ReceiverState::Active) << k;
  }
  EXPECT_EQ(rx.update(t)[0], 0.1);
  EXPECT_EQ(max_raw_of_limit(0.33335), 3334);
  EXPECT_EQ(max_raw_of_limit(0.5), 5000);
  EXPECT_EQ(max_raw_of_limit(-1), 0);
}
