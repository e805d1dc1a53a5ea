// The board's tick source: SysTick over its 24 bits, extended to 64 bits (mps2_an500.hpp).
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

// The 64-bit count, extended from the 24-bit counter: its low 24 bits are the counter's, and
// a value below the previous one means the counter wrapped in between. Sound as long as two
// extensions are less than a wrap apart: the wrap interrupt guarantees it, whatever the order
// in which the reload and its interrupt become visible (on silicon the interrupt is pending
// after the reload; QEMU delivers it at the end of a translation block).
std::uint64_t g_count = 0;

std::uint64_t extend_masked() {  // call with interrupts masked
  const std::uint64_t low = kReload - systick().cvr;
  std::uint64_t c = (g_count & ~static_cast<std::uint64_t>(kReload)) | low;
  if (c < g_count) c += static_cast<std::uint64_t>(kReload) + 1u;
  g_count = c;
  return c;
}

std::uint64_t extend() {
  std::uint32_t primask;
  __asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
  const std::uint64_t c = extend_masked();
  __asm volatile("msr primask, %0" ::"r"(primask) : "memory");
  return c;
}

}  // namespace

extern "C" void SysTick_Handler() { extend(); }

namespace vmnav::board {

void SysTickClock::start() {
  systick().csr = 0;
  systick().rvr = kReload;
  systick().cvr = 0;  // any write clears it: counting starts from the reload value
  g_count = 0;
  systick().csr = kEnable | kTickInt | kProcessorClock;
  started_ = true;
}

std::uint64_t SysTickClock::counts() { return started_ ? extend() : 0; }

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
