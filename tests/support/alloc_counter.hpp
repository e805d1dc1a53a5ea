// Run-time proof of "no heap": this test-support object replaces malloc/calloc/realloc/free
// and every operator new/delete of the test binary, and counts the calls. Link it into a test
// binary (target vmnav_alloc_counter) and wrap core calls in an AllocScope.
#pragma once

#include <cstddef>
#include <cstdint>

namespace vmnav::test {

/// Total allocation calls (malloc, calloc, realloc, operator new*) since program start.
std::uint64_t allocation_count();

/// Counts the allocations made while it is alive.
class AllocScope {
 public:
  AllocScope() : start_(allocation_count()) {}
  std::uint64_t allocations() const { return allocation_count() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace vmnav::test
