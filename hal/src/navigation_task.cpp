#include "vmnav/hal/navigation_task.hpp"

namespace vmnav::hal {

void NavigationTask::read(const TickContext&) {
  read_result_ = source_.poll(frame_, capture_time_);
}

void NavigationTask::update(const TickContext& tick) {
  stepped_ = false;
  // Stopping: no more steps (the frame of this tick, if any, is not acted upon).
  const FeatureResult input = stopping_ ? FeatureResult::NoNewFrame : read_result_;
  switch (input) {
    case FeatureResult::NewFrame: {
      // Time of the step = capture time of the frame: the navigator sees camera time.
      const Real t = static_cast<Real>(capture_time_) / static_cast<Real>(kNanosecondsPerSecond);
      output_ = nav_.step(frame_, t);
      stepped_ = true;
      undelivered_ = true;
      has_input_ = true;
      ticks_without_input_ = 0;
      ++counters_.frames;
      break;
    }
    case FeatureResult::EndOfStream:
      end_of_stream_ = true;
      ++counters_.no_frame_ticks;
      ++ticks_without_input_;
      break;
    case FeatureResult::Malformed:
      ++counters_.malformed_frames;
      ++counters_.no_frame_ticks;
      ++ticks_without_input_;
      break;
    case FeatureResult::Error:
      ++counters_.source_errors;
      ++counters_.no_frame_ticks;
      ++ticks_without_input_;
      break;
    case FeatureResult::NoNewFrame:
      ++counters_.no_frame_ticks;
      ++ticks_without_input_;
      break;
  }
  (void)tick;
  if (stopping_ || end_of_stream_) {
    forced_ = wire::OutputGuard::Stopped;
  } else if (!has_input_ || ticks_without_input_ > config_.input_timeout_ticks) {
    forced_ = wire::OutputGuard::NoInput;
    ++counters_.input_timeouts;
  } else {
    forced_ = wire::OutputGuard::None;  // hold the last command between frames
  }
}

void NavigationTask::write(const TickContext& tick) {
  const NavStatus& s = output_.status;
  wire::StatusReport report;
  report.state = s.state;
  report.fault = s.fault;
  report.interest_set = s.interest_set;
  report.visible_count = s.visible_count;
  report.overrun_count = static_cast<std::uint32_t>(
      tick.overrun_ticks > 0xFFFFFFFFu ? 0xFFFFFFFFu : tick.overrun_ticks);
  report.flags = static_cast<std::uint8_t>((undelivered_ ? wire::kFlagStepped : 0) |
                                           (undelivered_ && s.set_changed ? wire::kFlagSetChanged : 0));
  report.held = !stepped_;  // between frames the last command is repeated as is
  const Nanoseconds budget = config_.send_budget > 0 ? config_.send_budget : tick.period;
  last_sink_ = sink_.write(output_.v, report, forced_, tick.release + budget);
  if (last_sink_ != SinkResult::Ok) {
    ++counters_.sink_failures;
  } else {
    undelivered_ = false;
  }
  // EndOfStream: the zero/Stopped tick above went out; end the run if configured.
  if (end_of_stream_ && config_.stop_at_end_of_stream) running_ = false;
}

}  // namespace vmnav::hal
