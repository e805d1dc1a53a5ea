// The board's tick source: SysTick over its 24 bits plus a wrap counter (mps2_an500.hpp).
#include <cstdint>

#include "vmnav/board/mps2_an500.hpp"

namespace {

struct SysTickRegs {
  volatile std::uint32_t csr;  // control and status
  volatile std::uint32_t rvr;  // reload value
  volatile std::uint32_t cvr;  // current value (counts down)
};
SysTickRegs& systick() { return *reinterpret_cast<SysTickRegs*>(0xE000E010u); }
constexpr std::uint32_t kReload = 0x00FFFFFFu;
constexpr std::uint32_t kEnable = 1u, kTickInt = 2u, kProcessorClock = 4u;

volatile std::uint32_t g_wraps = 0;

}  // namespace

extern "C" void SysTick_Handler() { g_wraps = g_wraps + 1; }

namespace vmnav::board {

void SysTickClock::start() {
  systick().csr = 0;
  systick().rvr = kReload;
  systick().cvr = 0;  // any write clears it: counting starts from the reload value
  g_wraps = 0;
  systick().csr = kEnable | kTickInt | kProcessorClock;
  started_ = true;
}

std::uint64_t SysTickClock::counts() const {
  // A wrap between the two reads of g_wraps (its interrupt runs at once) means retry.
  for (int tries = 0; tries < 4; ++tries) {
    const std::uint32_t w1 = g_wraps;
    const std::uint32_t v = systick().cvr;
    if (g_wraps == w1) return static_cast<std::uint64_t>(w1) * (kReload + 1u) + (kReload - v);
  }
  return static_cast<std::uint64_t>(g_wraps) * (kReload + 1u);
}

hal::Nanoseconds SysTickClock::now() {
  // 40 ns a count at 25 MHz; exact in integers for any kCoreClockHz dividing 1e9.
  return static_cast<hal::Nanoseconds>(counts() * (1000000000u / kCoreClockHz));
}

hal::SleepResult SysTickClock::sleep_until(hal::Nanoseconds wake_at) {
  if (!started_) return hal::SleepResult::Error;
  // SysTick wraps every 2^24 counts (0.67 s), each wrap an interrupt that ends a wfi; spin
  // (bounded) for the last part instead of enabling a compare interrupt.
  const hal::Nanoseconds start = now();
  if (wake_at <= start) return hal::SleepResult::Ok;
  const std::uint64_t wraps_needed = static_cast<std::uint64_t>(wake_at - start) / 671088640u + 2u;
  for (std::uint64_t w = 0; w < wraps_needed; ++w) {
    for (std::uint32_t spin = 0; spin < 0x01000000u; ++spin)
      if (now() >= wake_at) return hal::SleepResult::Ok;
  }
  return now() >= wake_at ? hal::SleepResult::Ok : hal::SleepResult::Interrupted;
}

double instructions_per_count(SysTickClock& clock) {
  constexpr std::uint32_t kIterations = 1000000;
  const std::uint64_t c0 = clock.counts();
  std::uint32_t n = kIterations;
  __asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
  const std::uint64_t c1 = clock.counts();
  return c1 > c0 ? 2.0 * kIterations / static_cast<double>(c1 - c0) : 0.0;
}

}  // namespace vmnav::board
