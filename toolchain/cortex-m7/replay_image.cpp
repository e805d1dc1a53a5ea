// vmnav-replay-m7: the golden replay on the Cortex-M7 (board mps2_an500, QEMU). The same
// replay::run as the host's vmnav-replay, reading the file over semihosting, with the board's
// tick source around every navigator step:
//   qemu-system-arm -M mps2-an500 -nographic -icount shift=0 -kernel vmnav-replay-m7.elf
//     -semihosting-config enable=on,target=native,arg=vmnav-replay-m7,arg=FILE.vmrp
// Prints the run hash and MATCH (exit 0) / MISMATCH with the first differing tick (exit 1) /
// a file error (exit 2), then the worst tick's instructions and the stack high-water mark.
// Everything is static: the image links with the heap entry points undefined.
#include <cstdint>

#include "vmnav/board/mps2_an500.hpp"
#include "vmnav/board/semihosting.hpp"
#include "vmnav/core/replay/replay.hpp"

namespace {

using namespace vmnav;
namespace sh = vmnav::board::semihosting;

class SemihostingSource final : public replay::ByteSource {
 public:
  explicit SemihostingSource(int handle) : handle_(handle) {}
  bool read(std::uint8_t* dst, std::size_t n) override { return sh::read(handle_, dst, n); }

 private:
  int handle_;
};

// SysTick counts around every step: the worst and the total.
class TickMeter final : public replay::TickObserver {
 public:
  explicit TickMeter(board::SysTickClock& clock) : clock_(clock) {}
  void before_step(std::uint32_t) override { t0_ = clock_.counts(); }
  void after_step(std::uint32_t tick, const NavOutput&) override {
    const std::uint64_t d = clock_.counts() - t0_;
    total += d;
    if (d > worst) {
      worst = d;
      worst_tick = tick;
    }
  }
  std::uint64_t worst{0};
  std::uint32_t worst_tick{0};
  std::uint64_t total{0};

 private:
  board::SysTickClock& clock_;
  std::uint64_t t0_{0};
};

replay::Workspace g_ws;
board::SysTickClock g_clock;
char g_cmdline[512];

// The second word of the command line ("vmnav-replay-m7 FILE"), NUL-terminated in place.
const char* file_argument(char* cmd) {
  char* p = cmd;
  while (*p != '\0' && *p != ' ') ++p;
  while (*p == ' ') ++p;
  char* end = p;
  while (*end != '\0' && *end != ' ') ++end;
  *end = '\0';
  return p;
}

// Tick source self-check: a 1 ms sleep ends at or after its deadline.
bool tick_source_ok() {
  const hal::Nanoseconds t0 = g_clock.now();
  const hal::SleepResult r = g_clock.sleep_until(t0 + 1000000);
  const hal::Nanoseconds t1 = g_clock.now();
  sh::Line l;
  l << "vmnav-replay-m7: tick source SysTick at 25 MHz: a 1 ms sleep returned "
    << (r == hal::SleepResult::Ok ? "ok" : "not ok") << " after ";
  l.dec((t1 - t0) / 1000) << " us\n";
  return r == hal::SleepResult::Ok && t1 - t0 >= 1000000;
}

}  // namespace

extern "C" int vmnav_main() {
  g_clock.start();
  sh::command_line(g_cmdline, sizeof g_cmdline);
  const char* path = file_argument(g_cmdline);
  if (*path == '\0') {
    sh::write("usage: -semihosting-config enable=on,arg=vmnav-replay-m7,arg=FILE.vmrp\n");
    return 2;
  }
  if (!tick_source_ok()) return 3;
  const double ipc = board::instructions_per_count(g_clock);

  const int handle = sh::open_read(path);
  if (handle < 0) {
    sh::Line() << "vmnav-replay-m7: cannot open " << path << "\n";
    return 2;
  }
  SemihostingSource src(handle);
  TickMeter meter(g_clock);
  const replay::Result r = replay::run(src, g_ws, &meter);
  sh::close(handle);
  if (r.status != replay::ReplayStatus::Ok) {
    sh::Line() << "vmnav-replay-m7: " << r.section << ": " << replay::to_string(r.status) << "\n";
    return 2;
  }
  {
    sh::Line l;
    l << "vmnav-replay-m7: " << path << ", ";
    l.dec(r.ticks) << " ticks, ";
    l.dec(r.path_images) << " path images, load: " << vmnav::to_string(r.load) << "\n";
  }
  {
    sh::Line l;
    l << "vmnav-replay-m7: run hash ";
    l.hex(r.run_hash, 16) << " (recorded ";
    l.hex(r.recorded_run_hash, 16) << "), final state " << to_string(r.final_state) << "\n";
  }
  {
    // Instructions = SysTick counts x instructions per count (calibrated above; exact under
    // -icount shift=0 up to one count, i.e. +-40 instructions).
    const std::uint64_t ipc_milli = static_cast<std::uint64_t>(ipc * 1000.0 + 0.5);
    sh::Line l;
    l << "vmnav-replay-m7: instructions per SysTick count ";
    l.dec(static_cast<std::int64_t>(ipc_milli / 1000)) << ".";
    l.dec(static_cast<std::int64_t>(ipc_milli % 1000 / 100)) << "; worst tick ";
    l.dec(meter.worst_tick) << ": ";
    l.dec(static_cast<std::int64_t>(meter.worst)) << " counts = ";
    l.dec(static_cast<std::int64_t>(static_cast<double>(meter.worst) * ipc + 0.5)) << " instructions; mean ";
    l.dec(r.ticks_run > 0 ? static_cast<std::int64_t>(static_cast<double>(meter.total) * ipc /
                                                         static_cast<double>(r.ticks_run) + 0.5)
                          : 0)
        << " instructions a tick\n";
  }
  {
    sh::Line l;
    l << "vmnav-replay-m7: stack high-water ";
    l.dec(static_cast<std::int64_t>(board::stack_high_water_bytes())) << " of ";
    l.dec(static_cast<std::int64_t>(board::stack_size_bytes())) << " bytes\n";
  }
  if (r.match()) {
    sh::write("vmnav-replay-m7: MATCH\n");
    return 0;
  }
  sh::Line l;
  l << "vmnav-replay-m7: MISMATCH: ";
  l.dec(r.mismatches) << " ticks differ, first at tick ";
  l.dec(r.first_mismatch) << "\n";
  return 1;
}
