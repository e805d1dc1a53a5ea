#include "vmnav/hal/navigation_task.hpp"

namespace vmnav::hal {

Real NavigationTask::seconds_since(Nanoseconds epoch, Nanoseconds t) {
  // In int64 (exact) where the difference fits, else in double (a source with wild times:
  // the navigator then refuses what does not increase).
  const bool fits = (epoch >= 0) == (t >= 0) || (t >= 0 ? t - INT64_MAX <= epoch : t - INT64_MIN >= epoch);
  const double d = fits ? static_cast<double>(t - epoch) : static_cast<double>(t) - static_cast<double>(epoch);
  return static_cast<Real>(d / static_cast<double>(kNanosecondsPerSecond));
}

wire::CommandVerdict NavigationTask::on_can_frame(const wire::CanFrame& frame, Nanoseconds rx_time,
                                                 wire::CommandFrame* out) {
  wire::CommandFrame c;
  const wire::CommandVerdict v = gate_.on_frame(frame, rx_time, c);
  if (v == wire::CommandVerdict::New) {
    if (c.command == wire::OperatorCommand::Rearm) request_rearm();
    if (out != nullptr) *out = c;
  }
  return v;
}

void NavigationTask::read(const TickContext&) {
  read_result_ = source_.poll(frame_, capture_time_);
}

void NavigationTask::restart() {
  output_ = NavOutput{};
  forced_ = wire::OutputGuard::None;
  stepped_ = undelivered_ = false;
  has_input_ = end_of_stream_ = stopping_ = rearm_pending_ = watchdog_reported_ = false;
  running_ = true;
  ticks_without_input_ = 0;
  overrun_streak_ = 0;
  overruns_seen_ = 0;  // the next run's executive counts its overruns from 0
  read_result_ = FeatureResult::NoNewFrame;
  step_time_ = 0;
  steps_since_view_request_ = 0;
}

void NavigationTask::update(const TickContext& tick) {
  stepped_ = false;
  if (rearm_pending_ && !stopping_) {
    if (nav_.rearm() == Status::Ok) {
      ++counters_.rearms;
    } else {
      ++counters_.rearms_refused;
    }
  }
  rearm_pending_ = false;
  // Stopping: no more steps (the frame of this tick, if any, is not acted upon).
  const FeatureResult input = stopping_ ? FeatureResult::NoNewFrame : read_result_;
  switch (input) {
    case FeatureResult::NewFrame: {
      // Time of the step = capture time of the frame (the navigator sees camera time), counted
      // from the first frame's, so that it does not depend on the clock's epoch (boot, for
      // CLOCK_MONOTONIC): seconds since boot in a float Real would step by 62.5 ms after 6
      // days of uptime (frames 40 ms apart at the same t, each a BadInput fault).
      if (!has_input_) epoch_ = capture_time_;
      step_time_ = seconds_since(epoch_, capture_time_);
      output_ = nav_.step(frame_, step_time_);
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
      count_tick_without_input();
      break;
    case FeatureResult::Malformed:
      ++counters_.malformed_frames;
      ++counters_.no_frame_ticks;
      count_tick_without_input();
      break;
    case FeatureResult::Error:
      ++counters_.source_errors;
      ++counters_.no_frame_ticks;
      count_tick_without_input();
      break;
    case FeatureResult::NoNewFrame:
      ++counters_.no_frame_ticks;
      count_tick_without_input();
      break;
  }
  // Overrun streak: the previous tick overran if the executive's count grew. A few in a row
  // mean the commands go out late and stale: stop, and resume only by the navigator's rule.
  overrun_streak_ = tick.overrun_ticks > overruns_seen_ ? overrun_streak_ + 1 : 0;
  overruns_seen_ = tick.overrun_ticks;
  if (config_.overrun_streak_to_fault > 0 && overrun_streak_ >= config_.overrun_streak_to_fault) {
    overrun_streak_ = 0;
    if (nav_.report_fault(FaultReason::OverrunStreak) == Status::Ok) {
      output_ = nav_.last_output();
      ++counters_.overrun_faults;
    }
  }
  if (stopping_ || end_of_stream_) {
    forced_ = wire::OutputGuard::Stopped;
  } else if (!has_input_ || ticks_without_input_ > config_.input_timeout_ticks) {
    forced_ = wire::OutputGuard::NoInput;
    ++counters_.input_timeouts;
    // The input watchdog: the navigator itself stops (not only the wire), so that when frames
    // come back it moves again only after its resume rule, from zero.
    if (has_input_ && !watchdog_reported_) {
      watchdog_reported_ = true;
      if (nav_.report_fault(FaultReason::Watchdog) == Status::Ok) {
        output_ = nav_.last_output();
        ++counters_.watchdog_faults;
      }
    }
  } else {
    forced_ = wire::OutputGuard::None;  // hold the last command between frames
    watchdog_reported_ = false;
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
  // A view request first (the tracker reading this step's predictions has it then): the
  // navigator cannot go on from tracking alone. One with the episode's first step, then one
  // every view_request_every_steps steps.
  if (stepped_ && predictions_ != nullptr && config_.view_request_every_steps > 0) {
    if (!needs_view(s)) {
      steps_since_view_request_ = 0;
    } else if (steps_since_view_request_ == 0 || steps_since_view_request_ >= config_.view_request_every_steps) {
      steps_since_view_request_ = 1;
      ViewRequest request;
      request.state = s.state;
      request.fault = s.fault;
      request.capture_time = capture_time_;
      last_view_request_ = predictions_->request_view(request);
      if (last_view_request_ == PredictionResult::Ok) {
        ++counters_.view_requests;
      } else {
        ++counters_.view_request_failures;
      }
    } else {
      ++steps_since_view_request_;
    }
  }
  // The tracker's next points, after the command went out (a step this tick only: between
  // frames there is nothing new to say).
  if (stepped_ && predictions_ != nullptr) {
    last_prediction_ = predictions_->publish(nav_.predictions(), capture_time_);
    if (last_prediction_ == PredictionResult::Ok) {
      ++counters_.predictions_published;
    } else {
      ++counters_.prediction_failures;
    }
  }
  // EndOfStream: the zero/Stopped tick above went out; end the run if configured.
  if (end_of_stream_ && config_.stop_at_end_of_stream) running_ = false;
}

StopResult send_stop(NavigationTask& task, Clock& clock, const TickContext& base, Nanoseconds retry_step,
                     Nanoseconds give_up_at, std::uint32_t max_attempts) {
  task.begin_stop();
  StopResult r;
  TickContext tick = base;
  while (r.attempts < max_attempts) {  // bounded: max_attempts ticks at most
    tick.release = clock.now();
    tick.wake = tick.release;
    task.update(tick);
    task.write(tick);
    ++r.attempts;
    ++tick.tick;
    r.sink = task.last_sink_result();
    const bool may_pass = r.sink == SinkResult::WouldBlock || r.sink == SinkResult::DeadlineMissed ||
                          r.sink == SinkResult::BusOff;
    if (!may_pass || retry_step <= 0) break;
    const Nanoseconds next = tick.release + retry_step;
    if (next > give_up_at) break;
    // An interrupted sleep only makes the next attempt earlier; a failing clock ends the retries.
    if (clock.sleep_until(next) == SleepResult::Error) break;
  }
  return r;
}

}  // namespace vmnav::hal
