// vmnav/core/math/random.hpp -- the core's pseudo-random generator and seed mixer: integer
// arithmetic only, so every target draws the same numbers (robust estimators, memory).
#pragma once

#include <cstdint>

namespace vmnav::math {

/// PCG32 (O'Neill 2014, XSH-RR output, 64-bit LCG state): small, fast, and reproducible
/// everywhere (integer arithmetic only).
class Pcg32 {
 public:
  explicit Pcg32(std::uint64_t seed, std::uint64_t stream = 0x5851F42D4C957F2Dull) { reseed(seed, stream); }
  void reseed(std::uint64_t seed, std::uint64_t stream);
  std::uint32_t next();
  /// Uniform integer in [0, n) (n >= 1) by Lemire's multiply-shift; the bias is < n / 2^32.
  std::uint32_t below(std::uint32_t n);

 private:
  std::uint64_t state_{0};
  std::uint64_t inc_{1};
};

/// SplitMix64 finalizer: a 64-bit mixing function (for seeds and hashed descriptors).
std::uint64_t mix64(std::uint64_t x);

}  // namespace vmnav::math
