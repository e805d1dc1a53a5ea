// vmnav/hal/tick_statistics.hpp -- min / mean / max and a fixed histogram of tick timings.
// Portable, no heap: the executive records every tick in O(1).
#pragma once

#include <cstdint>

#include "vmnav/hal/clock.hpp"

namespace vmnav::hal {

/// Upper edges of the histogram buckets [us]; one more bucket holds everything above the last.
constexpr int kHistogramEdges = 12;
constexpr std::int64_t kHistogramEdgesUs[kHistogramEdges] = {1,   2,   5,    10,   20,   50,
                                                             100, 200, 500, 1000, 2000, 5000};
constexpr int kHistogramBuckets = kHistogramEdges + 1;

/// One timing series (e.g. wake-up latency). Bucket k counts samples with
/// edge[k-1] <= sample_us < edge[k] (bucket 0: below edge[0], last: >= the last edge).
struct TimingSeries {
  std::uint64_t count{0};
  Nanoseconds min{0};
  Nanoseconds max{0};
  Nanoseconds sum{0};
  std::uint64_t histogram[kHistogramBuckets]{};

  void record(Nanoseconds sample);
  /// Mean [ns] (0 when empty), rounded toward zero.
  Nanoseconds mean() const { return count ? sum / static_cast<Nanoseconds>(count) : 0; }
  void reset() { *this = TimingSeries{}; }
};

/// Timings of the executive's ticks.
struct TickStatistics {
  TimingSeries latency;     ///< wake time - scheduled release time (the "jitter")
  TimingSeries period;      ///< wake time - previous wake time
  TimingSeries execution;   ///< end of write - wake time (read + update + write)
  std::uint64_t ticks{0};
  std::uint64_t overrun_ticks{0};     ///< ticks that ended after the next release time
  std::uint64_t skipped_releases{0};  ///< releases skipped to get back on the schedule
};

}  // namespace vmnav::hal
