// tests/fuzz/fuzz_check.hpp -- the invariant check of the fuzz targets: independent of NDEBUG,
// it prints the broken condition and aborts, which libFuzzer reports as a crash and saves the
// input (crash-<sha1> in the artifact directory).
#pragma once

#include <cstdio>
#include <cstdlib>

#define VMNAV_FUZZ_CHECK(cond)                                                                \
  do {                                                                                        \
    if (!(cond)) {                                                                            \
      std::fprintf(stderr, "vmnav fuzz: invariant violated: %s (%s:%d)\n", #cond, __FILE__,   \
                   __LINE__);                                                                 \
      std::abort();                                                                           \
    }                                                                                         \
  } while (0)
