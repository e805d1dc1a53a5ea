#include "vmnav/hal/tick_statistics.hpp"

namespace vmnav::hal {

void TimingSeries::record(Nanoseconds sample) {
  if (count == 0 || sample < min) min = sample;
  if (count == 0 || sample > max) max = sample;
  ++count;
  sum += sample;
  const Nanoseconds us = sample / 1000;
  int bucket = kHistogramEdges;
  for (int k = 0; k < kHistogramEdges; ++k) {
    if (us < kHistogramEdgesUs[k]) {
      bucket = k;
      break;
    }
  }
  ++histogram[bucket];
}

}  // namespace vmnav::hal
