// vmnav-replay: re-runs a golden replay file (core/include/vmnav/core/replay/replay.hpp)
// through the navigator and checks every tick's output hash (replay::run). This is the host
// and Linux-target front end (stdio); the Cortex-M7 image (toolchain/cortex-m7/) runs the same
// replay::run over semihosting.
//   vmnav-replay FILE   -> prints ticks, the run hash, MATCH or the first differing tick;
//                          exit 0 on a match, 1 on a mismatch, 2 on a bad file.
#include <cinttypes>
#include <cstdint>
#include <cstdio>

#include "vmnav/core/replay/replay.hpp"

namespace {

using namespace vmnav;

class FileSource final : public replay::ByteSource {
 public:
  explicit FileSource(std::FILE* f) : f_(f) {}
  bool read(std::uint8_t* dst, std::size_t n) override { return std::fread(dst, 1, n, f_) == n; }

 private:
  std::FILE* f_;
};

replay::Workspace g_ws;  // ~90 kB: static, like on the board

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
  FileSource src(f);
  const replay::Result r = replay::run(src, g_ws, nullptr);
  std::fclose(f);
  if (r.status != replay::ReplayStatus::Ok) {
    std::printf("vmnav-replay: %s: %s (after %" PRIu32 " ticks)\n", r.section, replay::to_string(r.status),
                r.ticks_run);
    return 2;
  }
  std::printf("vmnav-replay: %s, %" PRIu32 " ticks, %d path images, load: %s\n", argv[1], r.ticks,
              static_cast<int>(r.path_images), vmnav::to_string(r.load));
  std::printf("vmnav-replay: run hash %016" PRIx64 " (recorded %016" PRIx64 "), final state %s\n", r.run_hash,
              r.recorded_run_hash, to_string(r.final_state));
  if (r.match()) {
    std::printf("vmnav-replay: MATCH\n");
    return 0;
  }
  std::printf("vmnav-replay: MISMATCH: %" PRIu32 " ticks differ, first at tick %" PRId64 "\n", r.mismatches,
              r.first_mismatch);
  return 1;
}
