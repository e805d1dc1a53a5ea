// Startup of the mps2-an500 board port: the vector table, Reset_Handler (FPU, stack paint,
// .data/.bss, constructors, vmnav_main, exit through semihosting) and the fault handlers.
#include <cstdint>

#include "vmnav/board/mps2_an500.hpp"
#include "vmnav/board/semihosting.hpp"

extern "C" {
// Linker script symbols (mps2_an500.ld; __init_array_* are GNU ld's names): reserved by design.
// NOLINTBEGIN(bugprone-reserved-identifier)
extern std::uint32_t __data_load[];
extern std::uint32_t __data_start[];
extern std::uint32_t __data_end[];
extern std::uint32_t __bss_start[];
extern std::uint32_t __bss_end[];
extern std::uint32_t __stack_limit[];
extern std::uint32_t __stack_top[];
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
// NOLINTEND(bugprone-reserved-identifier)

int vmnav_main();  // the image's entry point (mps2_an500.hpp)
[[noreturn]] void Reset_Handler();
void HardFault_Handler();
void Default_Handler();
void SysTick_Handler();  // systick_clock.cpp
}

namespace {

constexpr std::uint32_t kStackPaint = 0x5AC3A55Cu;

// The Cortex-M vector table: initial stack pointer, then the 15 system exception handlers.
// (No external interrupt is enabled by this port, so the IRQ entries are not needed.)
struct VectorTable {
  const void* initial_sp;
  void (*handlers[15])();
};

}  // namespace

extern "C" __attribute__((section(".isr_vector"), used)) const VectorTable g_vector_table = {
    __stack_top,
    {
        Reset_Handler,      // Reset
        Default_Handler,    // NMI
        HardFault_Handler,  // HardFault
        HardFault_Handler,  // MemManage
        HardFault_Handler,  // BusFault
        HardFault_Handler,  // UsageFault
        nullptr, nullptr, nullptr, nullptr,
        Default_Handler,    // SVCall
        Default_Handler,    // DebugMonitor
        nullptr,
        Default_Handler,    // PendSV
        SysTick_Handler,    // SysTick
    }};

extern "C" [[noreturn]] void Reset_Handler() {
  // The FPU first (CPACR: CP10 and CP11 full access): any FP instruction before this faults.
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");

  // Paint the stack below the current frame: the high-water mark is the deepest overwritten word.
  std::uint32_t* sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = __stack_limit; p < sp - 16; ++p) *p = kStackPaint;

  for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start; dst < __bss_end;) *dst++ = 0;
  for (void (**ctor)() = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();

  vmnav::board::semihosting::exit(vmnav_main());
}

extern "C" void HardFault_Handler() {
  vmnav::board::semihosting::write("mps2-an500: fault exception (HardFault/MemManage/BusFault/UsageFault)\n");
  vmnav::board::semihosting::exit(3);
}

extern "C" void Default_Handler() {
  vmnav::board::semihosting::write("mps2-an500: unexpected exception\n");
  vmnav::board::semihosting::exit(3);
}

namespace vmnav::board {

std::size_t stack_size_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                  reinterpret_cast<std::uintptr_t>(__stack_limit));
}

std::size_t stack_high_water_bytes() {
  const std::uint32_t* p = __stack_limit;
  while (p < __stack_top && *p == kStackPaint) ++p;  // bounded by the stack region
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                  reinterpret_cast<std::uintptr_t>(p));
}

}  // namespace vmnav::board

// assert() failures (builds without NDEBUG, Eigen's eigen_assert included): reported on the
// semihosting console instead of newlib's __assert_func, whose fiprintf would pull stdio and
// its heap buffers into the image.
// NOLINTNEXTLINE(bugprone-reserved-identifier): newlib's assert hook, the name is fixed by newlib
extern "C" [[noreturn]] void __assert_func(const char* file, int line, const char* /*func*/, const char* expr) {
  vmnav::board::semihosting::Line l;
  l << "mps2-an500: assertion failed: " << expr << " at " << file << ":";
  l.dec(line) << "\n";
  l.flush();
  vmnav::board::semihosting::exit(4);
}
