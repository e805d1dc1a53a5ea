#include "vmnav/hal/linux/statistics_report.hpp"

#include <cinttypes>

namespace vmnav::hal::linux_impl {
namespace {

void print_series(std::FILE* out, const char* name, const TimingSeries& s) {
  (void)std::fprintf(out, "  %-10s n=%" PRIu64 "  min %.1f  mean %.1f  max %.1f us\n", name, s.count,
                     static_cast<double>(s.min) / 1e3, static_cast<double>(s.mean()) / 1e3,
                     static_cast<double>(s.max) / 1e3);
  (void)std::fprintf(out, "  %-10s histogram [us]:", "");
  for (int k = 0; k < kHistogramBuckets; ++k) {
    if (k < kHistogramEdges)
      (void)std::fprintf(out, " <%" PRId64 ":%" PRIu64, kHistogramEdgesUs[k], s.histogram[k]);
    else
      (void)std::fprintf(out, " >=%" PRId64 ":%" PRIu64, kHistogramEdgesUs[kHistogramEdges - 1], s.histogram[k]);
  }
  (void)std::fprintf(out, "\n");
}

}  // namespace

void print_tick_statistics(std::FILE* out, const TickStatistics& st, Nanoseconds period) {
  (void)std::fprintf(out, "tick statistics: %" PRIu64 " ticks at period %.1f us, %" PRIu64
                     " overrun ticks, %" PRIu64 " releases skipped\n",
                     st.ticks, static_cast<double>(period) / 1e3, st.overrun_ticks, st.skipped_releases);
  print_series(out, "latency", st.latency);
  print_series(out, "period", st.period);
  print_series(out, "execution", st.execution);
  (void)std::fflush(out);
}

void print_can_counters(std::FILE* out, const CanPortCounters& c, CanBusState state) {
  (void)std::fprintf(out, "can: state %s, sent %" PRIu64 ", would-block %" PRIu64 ", deadline-missed %" PRIu64
                     ", rejected bus-off %" PRIu64 ", rejected down %" PRIu64 ", send errors %" PRIu64
                     ", received %" PRIu64 ", receive errors %" PRIu64 ", dropped by the kernel %" PRIu64
                     ", error frames %" PRIu64 " (bus-off %" PRIu64 ", error-passive %" PRIu64 ")\n",
                     to_string(state), c.sent, c.would_block, c.deadline_missed, c.rejected_bus_off,
                     c.rejected_down, c.send_errors, c.received, c.receive_errors, c.receive_overflows,
                     c.error_frames, c.bus_off_events, c.error_passive_events);
  (void)std::fflush(out);
}

}  // namespace vmnav::hal::linux_impl
