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

void print_feature_counters(std::FILE* out, const FeatureSourceCounters& c) {
  (void)std::fprintf(out, "features: %" PRIu64 " datagrams, %" PRIu64 " frames handed out, %" PRIu64
                     " superseded in a poll, %" PRIu64 " malformed, %" PRIu64 " missing by sequence, %" PRIu64
                     " not ahead by sequence, %" PRIu64 " receive errors; %" PRIu64 " view datagrams planned from, %" PRIu64
                     " frames before the view, %" PRIu64 " views while navigating (dropped)\n",
                     c.datagrams, c.frames, c.dropped_older, c.malformed, c.sequence_gaps, c.sequence_not_ahead,
                     c.errors, c.views, c.frames_before_view, c.views_unexpected);
}

void print_prediction_counters(std::FILE* out, const PredictionSinkCounters& c) {
  (void)std::fprintf(out, "predictions: %" PRIu64 " published, %" PRIu64 " without a listener, %" PRIu64
                     " queue full, %" PRIu64 " errors; %" PRIu64 " view requests sent\n",
                     c.published, c.no_listener, c.would_block, c.errors, c.view_requests);
}

void print_sink_counters(std::FILE* out, const CanSinkCounters& c) {
  (void)std::fprintf(out, "output: %" PRIu64 " ticks, %" PRIu64 " complete, %" PRIu64 " cut short; %" PRIu64
                     " sent as zero by the guard (non-finite %" PRIu64 ", out-of-range %" PRIu64 ", no-input %" PRIu64
                     ", stopped %" PRIu64 ")\n",
                     c.ticks, c.complete_ticks, c.incomplete_ticks, c.guarded_ticks(), c.guard_non_finite,
                     c.guard_out_of_range, c.guard_no_input, c.guard_stopped);
}

void print_navigation_counters(std::FILE* out, const NavigationTaskCounters& c, const NavStatus& final_status) {
  (void)std::fprintf(out, "navigation: %" PRIu64 " frames stepped, %" PRIu64 " ticks without a frame, %" PRIu64
                     " malformed frames, %" PRIu64 " source errors, %" PRIu64 " input-timeout ticks, %" PRIu64
                     " sink failures, %" PRIu64 " overrun-streak faults, %" PRIu64 " watchdog faults, %" PRIu64
                     " re-arms (%" PRIu64 " with nothing to lift), %" PRIu64 " predictions published (%" PRIu64
                     " refused), %" PRIu64 " view requests (%" PRIu64 " refused); final state %s (fault: %s); ground pose"
                     " restarts since the last load %" PRIu32 ", refits from the last pose %" PRIu32
                     "; deferred set changes since the last load %" PRIu32 "\n",
                     c.frames, c.no_frame_ticks, c.malformed_frames, c.source_errors, c.input_timeouts,
                     c.sink_failures, c.overrun_faults, c.watchdog_faults, c.rearms, c.rearms_refused,
                     c.predictions_published, c.prediction_failures, c.view_requests, c.view_request_failures,
                     to_string(final_status.state), to_string(final_status.fault), final_status.final_pose_restarts,
                     final_status.final_pose_refits, final_status.deferred_set_changes);
  (void)std::fflush(out);
}

void print_command_counters(std::FILE* out, const wire::CommandGateCounters& c) {
  (void)std::fprintf(out, "commands: %" PRIu64 " accepted, %" PRIu64 " repeats dropped, %" PRIu64 " invalid\n",
                     c.accepted, c.repeats, c.invalid);
  (void)std::fflush(out);
}

}  // namespace vmnav::hal::linux_impl
