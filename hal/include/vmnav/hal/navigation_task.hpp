// vmnav/hal/navigation_task.hpp -- the controller's tick: features in, Navigator::step,
// velocity + status out. The same task runs on Linux (vmnav-fw) and on a board port.
//
//   read:   poll the feature source (newest frame, non-blocking)
//   update: on a new frame, step the navigator at the frame's capture time; without one,
//           hold the last command for up to input_timeout_ticks ticks, then send zero
//           (guard NoInput) until frames come back, and report FaultReason::Watchdog to the
//           navigator (so it resumes by its resume rule, from zero); overrun_streak_to_fault
//           overruns in a row report FaultReason::OverrunStreak the same way
//           an operator's re-arm (request_rearm(), or a Rearm command frame passed to
//           on_can_frame()) is applied first, before this tick's step: Navigator::rearm()
//   write:  send velocity + status (every tick, zero included) with deadline
//           release + send_budget; the status flag "stepped" marks the first tick that
//           delivers a new navigator output (the step's own tick, or the next complete one
//           if that tick's frames were dropped); then, after a step, the step's predictions
//           to the PredictionSink if there is one (the tracker's next points), preceded,
//           while the navigator cannot go on without a new view, by a view request
//           (view_request_every_steps)
// Portable, no heap (the frame buffer is a member).
#pragma once

#include <cstdint>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/hal/clock.hpp"
#include "vmnav/hal/executive.hpp"
#include "vmnav/hal/feature_source.hpp"
#include "vmnav/hal/prediction_sink.hpp"
#include "vmnav/hal/velocity_sink.hpp"
#include "vmnav/wire/operator_command.hpp"

namespace vmnav::hal {

struct NavigationTaskConfig {
  std::uint32_t input_timeout_ticks{10};  ///< ticks without a frame before zero is forced
  Nanoseconds send_budget{0};             ///< deadline = release + budget; <= 0: one period
  bool stop_at_end_of_stream{true};       ///< EndOfStream ends the run (after one more tick)
  std::uint32_t overrun_streak_to_fault{3}; ///< consecutive overrun ticks -> OverrunStreak; 0: off
  /// The operator command frame (wire/operator_command.hpp) taken by on_can_frame(); off: every
  /// frame is Ignored. The gate's id and repeat window; an invalid one (id above 0x7FF, window
  /// <= 0) leaves the input off (commands_on() false).
  bool command_input{false};
  wire::CommandGateConfig commands{};
  /// Steps between two view requests to the PredictionSink (ViewRequest) while the navigator
  /// needs a view it cannot get from tracking: the interest set lost (state Fault, fault
  /// SetLost: latched until re-arm or re-load) or no path (state Unloaded, e.g. a re-plan that
  /// failed). The first request goes with the first such step, then one every N steps while
  /// it lasts; a step that no longer needs one ends the episode. 0 (default): never. Set it
  /// where a view can be planned from (vmnav-fw --memory); without a PredictionSink nothing
  /// is sent.
  std::uint32_t view_request_every_steps{0};
};

struct NavigationTaskCounters {
  std::uint64_t frames{0};             ///< new feature frames stepped
  std::uint64_t no_frame_ticks{0};     ///< ticks without a new frame
  std::uint64_t malformed_frames{0};
  std::uint64_t source_errors{0};
  std::uint64_t input_timeouts{0};     ///< ticks sent as zero for lack of input
  std::uint64_t sink_failures{0};      ///< ticks whose sink write did not return Ok
  std::uint64_t overrun_faults{0};     ///< OverrunStreak reported to the navigator
  std::uint64_t watchdog_faults{0};    ///< Watchdog (input timeout) reported to the navigator
  std::uint64_t rearms{0};             ///< re-arm requests that lifted a held fault
  std::uint64_t rearms_refused{0};     ///< re-arm requests with nothing to lift (Navigator::rearm
                                       ///< returned InvalidArgument: no fault held, converged, unloaded)
  std::uint64_t predictions_published{0};  ///< steps whose predictions the PredictionSink took
  std::uint64_t prediction_failures{0};    ///< ... refused (PredictionResult other than Ok)
  std::uint64_t view_requests{0};          ///< view requests the PredictionSink took
  std::uint64_t view_request_failures{0};  ///< ... refused (PredictionResult other than Ok)
};

class NavigationTask final : public PeriodicTask {
 public:
  /// All three must outlive the task; the navigator must be loaded by the caller (an
  /// unloaded navigator steps to state Unloaded and zero velocity, which is still sent).
  /// `predictions` (optional, must outlive the task too): each step's Navigator::predictions().
  NavigationTask(Navigator& navigator, FeatureSource& source, VelocitySink& sink,
                 const NavigationTaskConfig& config, PredictionSink* predictions = nullptr)
      : nav_(navigator), source_(source), sink_(sink), predictions_(predictions), config_(config) {
    if (config.command_input) (void)gate_.configure(config.commands);  // unconfigured: Ignored
  }

  void read(const TickContext& tick) override;
  void update(const TickContext& tick) override;
  void write(const TickContext& tick) override;
  bool keep_running() const override { return running_; }

  /// Makes every following tick send zero with guard Stopped (the last ticks of a run).
  void begin_stop() { stopping_ = true; }
  /// Between two runs, after the caller loaded the navigator again (another path, e.g. a plan
  /// from a restarted tracker's view): forgets the held output, the input history (the next
  /// frame is a first frame: the step times count from it), a stop, a pending rearm, an end
  /// of stream and a view-request episode (the next step that needs a view asks at once). Until the first frame every tick sends zero with guard NoInput, as after
  /// construction. The counters go on.
  void restart();
  /// The operator's re-arm (wire::OperatorCommand::Rearm): Navigator::rearm() at the start of
  /// the next update(), before its step; counted in rearms / rearms_refused. Requests before
  /// that update are one request. Not while stopping.
  void request_rearm() { rearm_pending_ = true; }
  /// A received CAN data frame [rx_time: the port's clock]: the operator command frame goes
  /// through the gate (once per command), a new Rearm becomes request_rearm(); `out` (may be
  /// null) gets the command of a New verdict. Other ids, or the input off: Ignored.
  wire::CommandVerdict on_can_frame(const wire::CanFrame& frame, Nanoseconds rx_time, wire::CommandFrame* out = nullptr);
  bool commands_on() const { return gate_.configured(); }
  const wire::CommandGateCounters& command_counters() const { return gate_.counters(); }

  const NavOutput& last_output() const { return output_; }
  SinkResult last_sink_result() const { return last_sink_; }
  /// The PredictionSink's answer for the last step (Ok when there is no sink or no step yet).
  PredictionResult last_prediction_result() const { return last_prediction_; }
  /// The PredictionSink's answer for the last view request (Ok before any).
  PredictionResult last_view_request_result() const { return last_view_request_; }
  /// True when the last step's output needs a view (see view_request_every_steps), whether a
  /// request went out that step or not.
  bool needs_view() const { return needs_view(output_.status); }
  static bool needs_view(const NavStatus& s) {
    return s.state == NavState::Unloaded || (s.state == NavState::Fault && s.fault == FaultReason::SetLost);
  }
  wire::OutputGuard last_forced_guard() const { return forced_; }
  const NavigationTaskCounters& counters() const { return counters_; }
  /// The time [s] of the last step: the frame's capture time minus the first frame's (so
  /// the first step is at 0, whatever the clock's epoch).
  Real last_step_time() const { return step_time_; }

  /// (t - epoch) [ns] in seconds, without overflow for any two int64 times.
  static Real seconds_since(Nanoseconds epoch, Nanoseconds t);

 private:
  Navigator& nav_;
  FeatureSource& source_;
  VelocitySink& sink_;
  PredictionSink* predictions_;
  NavigationTaskConfig config_;
  TrackedFrame frame_{};
  Nanoseconds capture_time_{0};
  Nanoseconds epoch_{0};               ///< the first frame's capture time
  Real step_time_{0};
  FeatureResult read_result_{FeatureResult::NoNewFrame};
  NavOutput output_{};
  wire::OutputGuard forced_{wire::OutputGuard::None};
  bool stepped_{false};
  /// A new navigator output not yet delivered by a complete sink write: the status flag
  /// "stepped" stays set until it is (a dropped tick does not hide the answer to a frame).
  bool undelivered_{false};
  std::uint32_t ticks_without_input_{0};
  // Saturates: a counter that wrapped (2^32 ticks, 12 h at 100 kHz) would lift the timeout.
  void count_tick_without_input() {
    if (ticks_without_input_ != UINT32_MAX) ++ticks_without_input_;
  }
  std::uint64_t overruns_seen_{0};     ///< tick.overrun_ticks at the previous tick
  std::uint32_t overrun_streak_{0};    ///< consecutive ticks that followed an overrun
  bool watchdog_reported_{false};      ///< this input timeout was reported (once per episode)
  bool has_input_{false};      ///< at least one frame since start (before: NoInput)
  bool end_of_stream_{false};
  bool running_{true};
  bool stopping_{false};
  bool rearm_pending_{false};
  wire::CommandGate gate_{};  ///< unconfigured (every frame Ignored) unless config.command_input
  SinkResult last_sink_{SinkResult::Ok};
  PredictionResult last_prediction_{PredictionResult::Ok};
  PredictionResult last_view_request_{PredictionResult::Ok};
  /// Steps of the current view-request episode since its last request (0: no episode).
  std::uint32_t steps_since_view_request_{0};
  NavigationTaskCounters counters_{};
};

/// What send_stop() did.
struct StopResult {
  SinkResult sink{SinkResult::Ok};  ///< the last attempt's result; Ok: the stop tick went out whole
  std::uint32_t attempts{0};        ///< ticks written (1 when the first one went out)
};

/// The run's last tick, so that the receiver sees an explicit stop before the bus goes
/// silent: begin_stop(), then zero with guard Stopped written as a tick at `clock.now()`.
/// A refusal that can pass (WouldBlock: the transmit queue is full; DeadlineMissed; BusOff,
/// which the controller's automatic restart may lift) is retried every `retry_step` [ns]
/// until `give_up_at` [ns, clock time] or max_attempts; one that cannot (Down, Error,
/// InvalidConfig) is not. Every attempt is a tick of its own: the counter advances, so the
/// receiver sees a retry as a counter gap, never a duplicate. The caller reports the result
/// (a stop that never went out is not a clean exit). `base` gives the period and overruns.
StopResult send_stop(NavigationTask& task, Clock& clock, const TickContext& base, Nanoseconds retry_step,
                     Nanoseconds give_up_at, std::uint32_t max_attempts = 1000);

}  // namespace vmnav::hal
