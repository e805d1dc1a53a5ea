// Heap probe: proves that the Cortex-M7 image link rejects heap use. Built twice (on request,
// by tests/cross/cortex_m7_noheap.sh): as is it must link; with VMNAV_PROBE_ALLOCATES it calls
// operator new and malloc, and the link must fail on the wrapped, undefined entry points.
#include <cstdint>
#include <cstdlib>

#include "vmnav/board/mps2_an500.hpp"
#include "vmnav/board/semihosting.hpp"

namespace {
volatile std::uint32_t g_n = 8;  // volatile: the compiler cannot fold the allocation away
}

extern "C" int vmnav_main() {
#if defined(VMNAV_PROBE_ALLOCATES)
  std::uint32_t* a = new std::uint32_t[g_n];
  void* b = std::malloc(g_n);
  a[0] = 1;
  const int rc = a[0] == 1 && b != nullptr ? 0 : 1;
  std::free(b);
  delete[] a;
  return rc;
#else
  std::uint32_t a[16] = {};
  a[g_n % 16] = 1;
  vmnav::board::semihosting::write("heap probe: no allocation\n");
  return a[8] == 1 ? 0 : 1;
#endif
}
