// vmnav-replay-m7: the golden replay on the Cortex-M7 (board mps2_an500, QEMU). The same
// replay::run as the host's vmnav-replay, reading the file over semihosting, with the board's
// tick source around every navigator step:
//   qemu-system-arm -M mps2-an500 -nographic -icount shift=0 -kernel vmnav-replay-m7.elf
//     -semihosting-config enable=on,target=native,arg=vmnav-replay-m7,arg=FILE.vmrp
// Prints the run hash and MATCH (exit 0) / MISMATCH with the first differing tick (exit 1) /
// a file error (exit 2), then the worst tick's instructions and the stack high-water mark.
// Then the board's fixed-rate loop: hal::PeriodicExecutive on the SysTick clock steps the
// navigator on the recording's first frame at 100 Hz for 50 ticks and reports its timing and
// overruns (exit 5 if it does not run clean).
// Everything is static: the image links with the heap entry points undefined.
#include <cstdint>

#include "vmnav/board/mps2_an500.hpp"
#include "vmnav/board/semihosting.hpp"
#include "vmnav/core/replay/replay.hpp"
#include "vmnav/hal/executive.hpp"

namespace {

using namespace vmnav;
namespace sh = vmnav::board::semihosting;

replay::Workspace g_ws;

class SemihostingSource final : public replay::ByteSource {
 public:
  explicit SemihostingSource(int handle) : handle_(handle) {}
  bool read(std::uint8_t* dst, std::size_t n) override { return sh::read(handle_, dst, n); }

 private:
  int handle_;
};

TrackedFrame g_first_frame;  // tick 0's input, kept for the fixed-rate loop

// SysTick counts around every step: the worst and the total.
class TickMeter final : public replay::TickObserver {
 public:
  explicit TickMeter(board::SysTickClock& clock) : clock_(clock) {}
  void before_step(std::uint32_t tick, const TrackedFrame& frame, double) override {
    if (tick == 0) g_first_frame = frame;
    t0_ = clock_.counts();
  }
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

board::SysTickClock g_clock;
char g_cmdline[512];

// True when a later word of the command line (after `from`'s terminating NUL) is `word`.
bool has_word(const char* from, const char* word) {
  const char* p = from;
  while (*p != '\0') ++p;
  if (p + 1 >= g_cmdline + sizeof g_cmdline) return false;
  ++p;
  while (*p == ' ') ++p;
  for (std::size_t k = 0;; ++k) {
    if (word[k] == '\0') return p[k] == '\0' || p[k] == ' ';
    if (p[k] != word[k]) return false;
  }
}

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

// read -> update -> write on the board: the navigator stepped on one frame, time from the tick.
class NavigatorTask final : public hal::PeriodicTask {
 public:
  void read(const hal::TickContext&) override {}
  void update(const hal::TickContext& tick) override {
    const Real t = static_cast<Real>(tick.release) * static_cast<Real>(1e-9);
    last = g_ws.navigator.step(g_first_frame, t);
  }
  void write(const hal::TickContext&) override {}
  NavOutput last{};
};

void print_series(const char* name, const hal::TimingSeries& s) {
  sh::Line l;
  l << "vmnav-replay-m7: executive " << name << " min / mean / max ";
  l.dec(s.min / 1000) << " / ";
  l.dec(s.mean() / 1000) << " / ";
  l.dec(s.max / 1000) << " us\n";
}

// 100 Hz for 50 ticks on the SysTick clock; true when every tick ran on time.
bool fixed_rate_loop() {
  // The recorded parameters are in the navigator: reload it on the same path (a fresh state).
  // The loop hands out the same frame every tick on purpose: the stuck-source check is off.
  NavigatorParams params = g_ws.navigator.params();
  params.frozen_frames_to_fault = 0;
  if (g_ws.navigator.load(&g_ws.path, params) != Status::Ok) return false;
  NavigatorTask task;
  hal::PeriodicExecutive exec(g_clock);
  hal::ExecutiveConfig cfg;
  cfg.period = 10000000;
  cfg.max_ticks = 50;
  const hal::ExecutiveStatus st = exec.run(task, cfg);
  const hal::TickStatistics& s = exec.statistics();
  {
    sh::Line l;
    l << "vmnav-replay-m7: executive at 100 Hz on SysTick: " << hal::to_string(st) << ", ";
    l.dec(static_cast<std::int64_t>(s.ticks)) << " ticks, ";
    l.dec(static_cast<std::int64_t>(s.overrun_ticks)) << " overruns, navigator state "
      << to_string(task.last.status.state) << "\n";
  }
  print_series("latency", s.latency);
  print_series("period", s.period);
  print_series("execution", s.execution);
  return st == hal::ExecutiveStatus::TickLimit && s.ticks == 50 && s.overrun_ticks == 0;
}

// The tick source never goes backwards across a 24-bit wrap (2^24 counts = 0.67 s): about
// 700 M instructions, so only on request (a third argument "clock-check").
bool clock_monotonic() {
  std::uint64_t prev = g_clock.counts();
  std::uint32_t backwards = 0;
  const std::uint64_t end = prev + (1u << 24) + (1u << 22);
  for (std::uint32_t k = 0; k < 200000000u && prev < end; ++k) {
    const std::uint64_t c = g_clock.counts();
    if (c < prev) ++backwards;
    prev = c;
  }
  sh::Line l;
  l << "vmnav-replay-m7: tick source read across a 24-bit wrap: ";
  l.dec(backwards) << " backward steps\n";
  return backwards == 0 && prev >= end;
}

}  // namespace

extern "C" int vmnav_main() {
  g_clock.start();
  sh::command_line(g_cmdline, sizeof g_cmdline);
  const char* path = file_argument(g_cmdline);
  const bool clock_check = has_word(path, "clock-check");
  if (*path == '\0') {
    sh::write("usage: -semihosting-config enable=on,arg=vmnav-replay-m7,arg=FILE.vmrp\n");
    return 2;
  }
  if (!tick_source_ok()) return 3;
  if (clock_check && !clock_monotonic()) return 3;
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
    return fixed_rate_loop() ? 0 : 5;
  }
  sh::Line l;
  l << "vmnav-replay-m7: MISMATCH: ";
  l.dec(r.mismatches) << " ticks differ, first at tick ";
  l.dec(r.first_mismatch) << "\n";
  return 1;
}
