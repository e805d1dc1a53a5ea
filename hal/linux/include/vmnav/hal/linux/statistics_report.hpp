// vmnav/hal/linux/statistics_report.hpp -- human-readable tick statistics and counters.
#pragma once

#include <cstdio>

#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/tick_statistics.hpp"

namespace vmnav::hal::linux_impl {

/// Prints min / mean / max [us] and the histogram of each series, and the overrun counts.
void print_tick_statistics(std::FILE* out, const TickStatistics& stats, Nanoseconds period);
void print_can_counters(std::FILE* out, const CanPortCounters& c, CanBusState state);

}  // namespace vmnav::hal::linux_impl
