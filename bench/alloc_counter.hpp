// Allocation counter of vmnav-bench: replaces the C allocator and every operator new of the
// program and counts the calls. A superset of tests/support/alloc_counter.cpp: it also counts
// the aligned entry points (posix_memalign, aligned_alloc, memalign, valloc, pvalloc and the
// C++17 align_val_t operator new), which OpenCV's cv::fastMalloc uses and which glibc does not
// route through malloc.
#pragma once

#include <cstdint>

namespace vmnav::bench {

/// Total allocation calls since program start.
std::uint64_t allocation_count();

/// Allocations per call of fn, averaged over `calls` calls (after the caller's warm-up).
template <typename Fn>
double allocations_per_call(Fn&& fn, int calls) {
  const std::uint64_t start = allocation_count();
  for (int i = 0; i < calls; ++i) fn();
  return static_cast<double>(allocation_count() - start) / calls;
}

}  // namespace vmnav::bench
