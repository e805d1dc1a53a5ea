// Fixed-rate executive on a fake clock: absolute schedule (no drift), phase order, overruns
// counted and skipped on the grid, statistics, stop conditions.
#include <gtest/gtest.h>

#include "fakes.hpp"
#include "vmnav/hal/executive.hpp"

using namespace vmnav;
using namespace vmnav::hal;
using vmnav::test::FakeClock;
using vmnav::test::ScriptedTask;

namespace {
constexpr Nanoseconds kPeriod = 1000000;  // 1 ms
}

TEST(PeriodicExecutive, RunsPhasesInOrderOnAnAbsoluteSchedule) {
  FakeClock clock;
  clock.wake_latency = 7000;  // every wake-up is 7 us late: must not accumulate
  ScriptedTask task(clock, std::vector<Nanoseconds>(100, 300000));
  PeriodicExecutive exec(clock);
  ASSERT_EQ(exec.run(task, {kPeriod, 100}), ExecutiveStatus::TickLimit);
  ASSERT_EQ(task.ticks.size(), 100u);
  const Nanoseconds start = 1000;
  for (std::size_t k = 0; k < clock.sleeps.size(); ++k)
    EXPECT_EQ(clock.sleeps[k], start + static_cast<Nanoseconds>(k + 1) * kPeriod) << k;
  for (std::size_t k = 0; k < 6; k += 3) {
    EXPECT_EQ(task.phases[k], 'r');
    EXPECT_EQ(task.phases[k + 1], 'u');
    EXPECT_EQ(task.phases[k + 2], 'w');
  }
  const TickStatistics& s = exec.statistics();
  EXPECT_EQ(s.ticks, 100u);
  EXPECT_EQ(s.overrun_ticks, 0u);
  EXPECT_EQ(s.latency.min, 7000);
  EXPECT_EQ(s.latency.max, 7000);
  EXPECT_EQ(s.execution.mean(), 300000);
  EXPECT_EQ(s.period.count, 99u);
  EXPECT_EQ(s.period.min, kPeriod);
  EXPECT_EQ(s.period.max, kPeriod);
  // 7 us latency -> bucket [5, 10) us; 300 us execution -> [200, 500) us.
  EXPECT_EQ(s.latency.histogram[3], 100u);
  EXPECT_EQ(s.execution.histogram[8], 100u);
}

TEST(PeriodicExecutive, OverrunsAreCountedAndSkippedWithoutDrift) {
  FakeClock clock;
  // Tick 3 takes 2.5 periods: releases 5 and 6 are missed (ends at 4 + 2.5 = 6.5 periods
  // after start... the next release on the grid is 7). Tick 6 takes exactly 1 period + 1 ns.
  std::vector<Nanoseconds> d(10, 100000);
  d[3] = 2 * kPeriod + kPeriod / 2;
  d[6] = kPeriod + 1;
  ScriptedTask task(clock, d);
  PeriodicExecutive exec(clock);
  ASSERT_EQ(exec.run(task, {kPeriod, 10}), ExecutiveStatus::TickLimit);
  const Nanoseconds start = 1000;
  std::vector<Nanoseconds> expected_release;
  for (const auto& t : task.ticks) expected_release.push_back(t.release);
  // Releases: 1,2,3,4 then (tick 3 ran 4 -> 6.5) 7, 8, 9 then (tick 6 ran 9 -> 10+1ns) 11, 12, 13.
  const int grid[10] = {1, 2, 3, 4, 7, 8, 9, 11, 12, 13};
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(task.ticks[k].release, start + grid[k] * kPeriod) << "tick " << k;
    EXPECT_EQ((task.ticks[k].release - start) % kPeriod, 0) << "off the grid at tick " << k;
  }
  EXPECT_EQ(exec.statistics().overrun_ticks, 2u);
  EXPECT_EQ(exec.statistics().skipped_releases, 3u);  // 5, 6 and 10
  EXPECT_EQ(task.ticks[9].overrun_ticks, 2u);         // the task sees the count
  EXPECT_EQ(exec.statistics().execution.max, 2 * kPeriod + kPeriod / 2);
}

// A tick that ends exactly on a later release has not missed that release: the next tick
// starts on it (on time), and only the releases strictly before the end are skipped.
TEST(PeriodicExecutive, AReleaseEqualToTheEndOfAnOverrunIsNotSkipped) {
  FakeClock clock;
  std::vector<Nanoseconds> d(4, 100000);
  d[1] = 2 * kPeriod;  // runs from release 2 to release 4 exactly: release 3 is missed
  ScriptedTask task(clock, d);
  PeriodicExecutive exec(clock);
  ASSERT_EQ(exec.run(task, {kPeriod, 4}), ExecutiveStatus::TickLimit);
  const Nanoseconds start = 1000;
  const int grid[4] = {1, 2, 4, 5};
  for (int k = 0; k < 4; ++k) EXPECT_EQ(task.ticks[k].release, start + grid[k] * kPeriod) << "tick " << k;
  EXPECT_EQ(exec.statistics().overrun_ticks, 1u);
  EXPECT_EQ(exec.statistics().skipped_releases, 1u);  // 3 only
  EXPECT_EQ(exec.statistics().latency.max, 0);        // tick 2 woke on its release
}

TEST(PeriodicExecutive, InterruptedSleepsAreResumedNotCountedAsTicks) {
  FakeClock clock;
  clock.interrupts_before_sleep = 3;
  ScriptedTask task(clock, {});
  PeriodicExecutive exec(clock);
  ASSERT_EQ(exec.run(task, {kPeriod, 2}), ExecutiveStatus::TickLimit);
  EXPECT_EQ(task.ticks.size(), 2u);
  EXPECT_EQ(task.ticks[0].release, 1000 + kPeriod);
}

TEST(PeriodicExecutive, StopConditions) {
  FakeClock clock;
  ScriptedTask task(clock, {});
  PeriodicExecutive exec(clock);
  EXPECT_EQ(exec.run(task, {0, 5}), ExecutiveStatus::InvalidPeriod);
  EXPECT_TRUE(task.ticks.empty());
  task.stop_after = 4;
  EXPECT_EQ(exec.run(task, {kPeriod, 0}), ExecutiveStatus::TaskFinished);
  EXPECT_EQ(task.ticks.size(), 4u);
  exec.request_stop();
  EXPECT_EQ(exec.run(task, {kPeriod, 0}), ExecutiveStatus::StopRequested);
  EXPECT_EQ(task.ticks.size(), 4u);
}

TEST(TimingSeries, MinMeanMaxAndBucketEdges) {
  TimingSeries s;
  s.record(999);      // < 1 us
  s.record(1000);     // [1, 2) us
  s.record(4999);     // [2, 5)
  s.record(5000000);  // >= 5000 us
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(s.min, 999);
  EXPECT_EQ(s.max, 5000000);
  EXPECT_EQ(s.mean(), (999 + 1000 + 4999 + 5000000) / 4);
  EXPECT_EQ(s.histogram[0], 1u);
  EXPECT_EQ(s.histogram[1], 1u);
  EXPECT_EQ(s.histogram[2], 1u);
  EXPECT_EQ(s.histogram[kHistogramBuckets - 1], 1u);
}
