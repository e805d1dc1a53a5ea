// vmnav/hal/linux/statistics_report.hpp -- human-readable tick statistics and counters.
#pragma once

#include <cstdio>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/can_velocity_sink.hpp"
#include "vmnav/hal/linux/unix_feature_source.hpp"
#include "vmnav/hal/navigation_task.hpp"
#include "vmnav/hal/tick_statistics.hpp"
#include "vmnav/wire/operator_command.hpp"

namespace vmnav::hal::linux_impl {

/// Prints min / mean / max [us] and the histogram of each series, and the overrun counts.
void print_tick_statistics(std::FILE* out, const TickStatistics& stats, Nanoseconds period);
void print_can_counters(std::FILE* out, const CanPortCounters& c, CanBusState state);
/// vmnav-fw's exit lines, one a component, every counter (tests/hal/test_hal_linux.cpp checks
/// each is printed): "features: ...", "output: ...", "navigation: ... final state S (fault: F);
/// ground pose restarts since the last load N, refits from the last pose N; deferred set
/// changes since the last load N" (NavStatus::final_pose_restarts, final_pose_refits,
/// deferred_set_changes).
void print_feature_counters(std::FILE* out, const FeatureSourceCounters& c);
/// "predictions: N published, N without a listener, N queue full, N errors"
void print_prediction_counters(std::FILE* out, const PredictionSinkCounters& c);
void print_sink_counters(std::FILE* out, const CanSinkCounters& c);
void print_navigation_counters(std::FILE* out, const NavigationTaskCounters& c, const NavStatus& final_status);
/// "commands: ..." (the operator command frame, wire::CommandGate).
void print_command_counters(std::FILE* out, const wire::CommandGateCounters& c);

}  // namespace vmnav::hal::linux_impl
