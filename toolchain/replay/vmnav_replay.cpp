// vmnav-replay: re-runs a golden replay file (core/include/vmnav/core/replay/replay.hpp)
// through the navigator and checks every tick's output hash. The same source runs on the
// host (any compiler, any -O), on aarch64 Linux and on the Cortex-M7 image (newlib's stdio
// over semihosting): only <cstdio> file reads, static buffers, no heap of its own.
//   vmnav-replay FILE   -> prints ticks, the run hash, MATCH or the first differing tick;
//                          exit 0 on a match, 1 on a mismatch, 2 on a bad file.
#include <cinttypes>
#include <cstdint>
#include <cstdio>

#include "vmnav/core/replay/replay.hpp"

namespace {

using namespace vmnav;

constexpr std::size_t kMaxSetupBytes = 256 * 1024;
constexpr std::size_t kMaxTickBytes = 16 + 20 * kMaxTrackedPoints;
std::uint8_t g_setup[kMaxSetupBytes];
std::uint8_t g_tick[kMaxTickBytes];
ImagePath g_path;
Navigator g_navigator;
TrackedFrame g_frame;

bool read_exact(std::FILE* f, std::uint8_t* p, std::size_t n) { return std::fread(p, 1, n, f) == n; }

int bad(const char* what, replay::ReplayStatus s) {
  std::printf("vmnav-replay: %s: %s\n", what, replay::to_string(s));
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::printf("usage: vmnav-replay FILE\n");
    return 2;
  }
  std::FILE* f = std::fopen(argv[1], "rb");
  if (f == nullptr) {
    std::printf("vmnav-replay: cannot open %s\n", argv[1]);
    return 2;
  }
  std::uint8_t head[replay::kHeaderBytes];
  replay::Header h;
  if (!read_exact(f, head, sizeof head)) return bad("header", replay::ReplayStatus::Truncated);
  replay::ReplayStatus st = replay::read_header(head, sizeof head, h);
  if (st != replay::ReplayStatus::Ok) return bad("header", st);
  if (h.setup_bytes > kMaxSetupBytes) return bad("setup", replay::ReplayStatus::CapacityExceeded);
  if (!read_exact(f, g_setup, h.setup_bytes)) return bad("setup", replay::ReplayStatus::Truncated);
  NavigatorParams params;
  st = replay::read_setup(g_setup, h.setup_bytes, params, g_path);
  if (st != replay::ReplayStatus::Ok) return bad("setup", st);
  const Status ls = g_navigator.load(&g_path, params);
  std::printf("vmnav-replay: %s, %" PRIu32 " ticks, %d path images, load: %s\n", argv[1], h.tick_count,
              static_cast<int>(g_path.image_count), vmnav::to_string(ls));

  replay::Fnv1a64 run;
  std::int64_t first_mismatch = -1;
  std::uint32_t mismatches = 0;
  NavState last_state = NavState::Unloaded;
  for (std::uint32_t k = 0; k < h.tick_count; ++k) {
    std::uint8_t len[4];
    if (!read_exact(f, len, 4)) return bad("tick", replay::ReplayStatus::Truncated);
    const std::uint32_t n = replay::load_u32(len);
    if (n > kMaxTickBytes) return bad("tick", replay::ReplayStatus::CapacityExceeded);
    if (!read_exact(f, g_tick, n)) return bad("tick", replay::ReplayStatus::Truncated);
    double t = 0;
    std::uint64_t expected = 0;
    st = replay::read_tick(g_tick, n, g_frame, t, expected);
    if (st != replay::ReplayStatus::Ok) return bad("tick", st);
    const NavOutput out = g_navigator.step(g_frame, static_cast<Real>(t));
    const std::uint64_t got = replay::hash_output(out);
    run.u64(got);
    last_state = out.status.state;
    if (got != expected) {
      if (first_mismatch < 0) first_mismatch = k;
      ++mismatches;
    }
  }
  std::uint8_t tail[8];
  if (!read_exact(f, tail, 8)) return bad("trailer", replay::ReplayStatus::Truncated);
  std::fclose(f);
  const std::uint64_t expected_run = replay::load_u64(tail);
  std::printf("vmnav-replay: run hash %016" PRIx64 " (recorded %016" PRIx64 "), final state %s\n", run.h,
              expected_run, to_string(last_state));
  if (mismatches == 0 && run.h == expected_run) {
    std::printf("vmnav-replay: MATCH\n");
    return 0;
  }
  std::printf("vmnav-replay: MISMATCH: %" PRIu32 " ticks differ, first at tick %" PRId64 "\n", mismatches,
              first_mismatch);
  return 1;
}
