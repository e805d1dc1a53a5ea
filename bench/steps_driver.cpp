// vmnav-bench-steps: N navigator steps on the bench's n-point scene, for callgrind
// (scripts/bench.sh): valgrind --tool=callgrind --instr-atstart=no vmnav-bench-steps N STEPS [norobust|first]
// Instrumentation is on around the STEPS steps only (after 10 warm-up steps), so the
// collected instruction count / STEPS = instructions per step. `first`: STEPS times load()
// (not counted) then the first step after it (counted): every structure computed for two
// fresh sets, as at a set change of the bench scene. Links the core only: the ViSP
// and OpenCV libraries pull libhwy, whose start-up code runs rdtscp, which valgrind 3.19
// cannot decode (SIGILL), so the ViSP tick has no callgrind figure.
#include <valgrind/callgrind.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "cases.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s N STEPS [norobust]\n", argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[1]);
  const int steps = std::atoi(argv[2]);
  const bool robust = !(argc > 3 && std::strcmp(argv[3], "norobust") == 0);
  const bool first = argc > 3 && std::strcmp(argv[3], "first") == 0;
  const vmnav::bench::NavInputs nav = vmnav::bench::make_nav(n, 3000 + n, vmnav::bench::kNoisePx);
  if (first) {
    static vmnav::Navigator navigator;  // ~100 kB: static storage, as on the firmware
    const vmnav::NavigatorParams p;
    unsigned ok = 0;
    CALLGRIND_ZERO_STATS;
    for (int i = 0; i < steps; ++i) {
      if (navigator.load(nav.path.get(), p) != vmnav::Status::Ok) return 1;
      CALLGRIND_START_INSTRUMENTATION;
      ok += navigator.step(*nav.frames[0], 0.001 * (i + 1)).status.state == vmnav::NavState::Navigating;
      CALLGRIND_STOP_INSTRUMENTATION;
    }
    std::printf("%d-point first ticks after load: %d, navigating: %u\n", n, steps, ok);
    return ok == static_cast<unsigned>(steps) ? 0 : 1;
  }
  vmnav::bench::OursStep step(nav, robust, true);
  for (int i = 0; i < 10; ++i) step.run();
  unsigned ok = 0;
  CALLGRIND_ZERO_STATS;
  CALLGRIND_START_INSTRUMENTATION;
  for (int i = 0; i < steps; ++i) ok += step.run().status.state == vmnav::NavState::Navigating;
  CALLGRIND_STOP_INSTRUMENTATION;
  std::printf("%d-point steps: %d, navigating: %u\n", n, steps, ok);
  return ok == static_cast<unsigned>(steps) ? 0 : 1;
}
