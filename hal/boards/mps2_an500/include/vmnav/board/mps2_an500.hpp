// vmnav/board/mps2_an500.hpp -- the board port for QEMU's mps2-an500 (ARM MPS2 + AN500
// FPGA image: Cortex-M7 with the double-precision FPU, 25 MHz in QEMU).
//
// What the port provides: the startup (startup.cpp: vector table, FPU enable, .data/.bss,
// constructors, the stack painted for a high-water mark), the linker script (mps2_an500.ld,
// whose regions are the image's budgets), the tick source below, and the semihosting console
// (semihosting.hpp).
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/hal/clock.hpp"

/// The image's entry point, called by Reset_Handler after the C++ run-time set-up (ISO C++
/// forbids calling main); its return value becomes the semihosting exit status.
extern "C" int vmnav_main();

namespace vmnav::board {

/// Core clock of the board (QEMU's mps2-an500 runs the SysTick from a 25 MHz clock).
constexpr std::uint32_t kCoreClockHz = 25000000;

/// The tick source: SysTick free-running over its 24 bits, extended to 64 bits in software
/// (its wrap interrupt keeps the extension fresh), so counts() is a 64-bit count of core
/// clock cycles since start(). Under QEMU with
/// -icount the clock follows the executed instructions (see instructions_per_count()).
class SysTickClock final : public hal::Clock {
 public:
  /// Starts the counter (processor clock, interrupt on wrap). Call once, before counts().
  void start();
  /// Core clock cycles since start() (0 before). Monotonic.
  std::uint64_t counts();
  /// counts() in nanoseconds.
  hal::Nanoseconds now() override;
  /// Busy-waits (bounded by the time asked) until now() >= wake_at. Returns Ok, Interrupted
  /// if the bound ran out first, or Error if the clock was not started.
  hal::SleepResult sleep_until(hal::Nanoseconds wake_at) override;

 private:
  bool started_{false};
};

/// Instructions executed per SysTick count, measured on a loop of known length (2 instructions
/// an iteration). Under `qemu -icount shift=0` time advances 1 ns per instruction, so this is
/// 40 at 25 MHz; on silicon it is the cycles-per-count (1) over the CPI of the loop.
double instructions_per_count(SysTickClock& clock);

/// Stack use so far [bytes]: the deepest word below the initial stack pointer that no longer
/// holds the paint pattern written at reset.
std::size_t stack_high_water_bytes();
/// Size of the stack region reserved by the linker script [bytes].
std::size_t stack_size_bytes();

}  // namespace vmnav::board
