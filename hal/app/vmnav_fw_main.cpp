// vmnav-fw -- the controller program: image path + feature source -> Navigator at a fixed
// rate -> velocity and status on a CAN interface (docs/wire-format.md). Run --help.
#include <cctype>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "vmnav/core/memory/memory_file.hpp"
#include "vmnav/core/memory/path_planning.hpp"
#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/hal/can_velocity_sink.hpp"
#include "vmnav/hal/executive.hpp"
#include "vmnav/hal/linux/image_path_file.hpp"
#include "vmnav/hal/linux/monotonic_clock.hpp"
#include "vmnav/hal/linux/realtime.hpp"
#include "vmnav/hal/linux/signal_watchdog.hpp"
#include "vmnav/hal/linux/socketcan_port.hpp"
#include "vmnav/hal/linux/statistics_report.hpp"
#include "vmnav/hal/linux/unix_feature_source.hpp"
#include "vmnav/hal/navigation_task.hpp"
#include "vmnav/wire/operator_command.hpp"

namespace {

using namespace vmnav;
using namespace vmnav::hal;
using namespace vmnav::hal::linux_impl;

const char* kUsage = R"(usage: vmnav-fw --can IFACE [options]

Runs the vmnav navigator at a fixed rate on Linux: each tick it takes the newest frame of
tracked points from the feature source, steps the navigator, and sends the camera velocity
and a status frame on the CAN interface (three classic frames per tick, every tick, zero
velocity included). Wire format: docs/wire-format.md and hal/can/vmnav.dbc.

Required:
  --can IFACE               SocketCAN interface (e.g. vcan0, can0); 'null' discards the frames
                            (timing measurements on a machine without CAN)

Input:
  --path FILE               image-path file (format: docs/wire-format.md, "Image-path file");
                            its 'param' lines set the navigator parameters. Without --path
                            or --memory the navigator stays Unloaded: zero velocity + status
                            every tick
  --memory FILE.vmm         plan from the visual memory instead (docs/memory-format.md; e.g.
                            vmnav-sim memory build): before its first tick vmnav-fw waits for
                            the tracker's first view with descriptors (a view datagram on
                            --features unix:SOCKET, docs/wire-format.md "View datagram"),
                            localizes it in the memory, plans the image path from it to
                            --goal and loads it. Keypoint k of that view is path point k: the
                            tracker reports it as id k. Nothing is sent on CAN before the plan.
                            A later view datagram (the tracker restarted: its ids restart
                            with it) stops the robot (a zero tick, guard stopped), plans again
                            from that view between two runs of the fixed-rate loop, and goes
                            on (its tick statistics are printed first); no plan: Unloaded,
                            zero every tick until another view
  --goal NODE               the memory image to reach (required with --memory)
  --view-timeout-ms MS      how long --memory waits for the view datagram (default 10000)
  --view-request-every N    with --memory and --predictions: while the navigator cannot go on
                            from tracking (interest set lost, or no path after a re-plan that
                            failed), ask the tracker for a view to plan from: a view request
                            datagram on the predictions socket (docs/wire-format.md), with the
                            first such step and then every N steps (default 25; 0: never)
  --params FILE             navigator parameters for --memory: a first line 'vmnav-params 1',
                            then 'param NAME VALUE' lines as in an image-path file (default:
                            the NavigatorParams defaults)
  --features SOURCE         none (default): no input, zero velocity (guard no-input)
                            unix:SOCKET: bind a UNIX datagram socket at SOCKET and read feature
                            datagrams (docs/wire-format.md, "Feature datagram"); a datagram
                            with count 0xFFFF ends the run
                            repeat:FILE: the one feature datagram stored in FILE, handed out as
                            a new frame every tick (capture time = tick time): a benchmark of
                            the full navigator step at the configured rate
  --predictions SINK        none (default), or unix:SOCKET: after each step, send the path
                            points the navigator predicts in view without a track (where the
                            tracker should start following them: the paper's point transfer)
                            as one datagram to the UNIX datagram socket bound at SOCKET, the
                            tracker's (docs/wire-format.md, "Prediction datagram"); never
                            blocks: with no listener or a full queue it is dropped, counted
  --input-timeout-ticks N   ticks without a new frame before zero is forced (default 10);
                            in between the last command is held
  --overrun-streak N        N overrun ticks in a row stop the navigator (fault OverrunStreak,
                            then its resume rule; default 3; 0: off, e.g. under emulation)

Timing:
  --rate HZ                 tick rate, 0.001..100000 (default 25, i.e. 40 ms, the paper's dt)
  --ticks N                 stop after N ticks (default 0: until SIGINT/SIGTERM or end of input)
  --send-budget-us US       a frame not queued within US of the tick's release time is dropped
                            and counted; 0..10000000 (10 s), resolution 1 ns (default and 0:
                            one period)
  --rt-priority P           SCHED_FIFO priority 1..99 (default: none); refused -> a message,
                            the run continues with normal scheduling
  --mlock                   mlockall(MCL_CURRENT|MCL_FUTURE) (refused -> a message)
  --watchdog-ms MS          SIGALRM watchdog: the process dies if a tick stalls for MS
                            (default 0: off; else longer than one period)
  Counts and durations (N, P, MS, T) are decimal, 0..4294967295: no sign, no 0x, and a leading
  0 is not octal (010 is ten). Rates and limits are decimal reals (no nan, inf or hex).

CAN:
  --linear-id ID            id of the linear-velocity frame (default 0x120)
  --angular-id ID           id of the angular-velocity frame (default 0x121)
  --status-id ID            id of the status frame (default 0x122)
  --command-id ID|off       id of the operator command frame it listens to (default 0x123;
                            off: none). Its one command, rearm, lifts a fault that holds until
                            restart (interest set lost, tracked points jumped) in place; the
                            robot then moves only after the resume rule. A frame repeated
                            within 1 s (same counter) acts once
                            (11-bit ids, decimal or 0x hex, all different)
  --max-linear V            hard limit per linear component [m/s] (default 2.0, max 3.2767);
                            a larger command is not encoded: zero is sent, guard out-of-range
  --max-angular W           same for angular components [rad/s] (default 2.0)
  --inject-enobufs T:N      fault injection: from tick T, N sends fail with ENOBUFS

Output:
  --quiet                   no progress lines (statistics are still printed at exit)
  --help                    this text

Signals: SIGINT / SIGTERM stop the run (one last zero tick with guard 'stopped' is sent,
retried for a period, at least 20 ms, while the transmit queue is full);
SIGUSR1 prints the tick statistics. At exit the tick statistics (wake-up latency, period,
execution time: min/mean/max and histogram), the clock's failed reads and the CAN counters are printed to stderr.
Exit status: 0 ok, 1 usage, 2 image-path, memory or params file, 3 CAN interface, 4 feature
source or prediction sink (no view datagram in time included), 5 clock / watchdog, 6 the last
zero tick could not be sent (the receiver's deadman stops it), 7 --memory: the view was not
localized or no path could be planned to --goal.
)";

PeriodicExecutive* g_executive = nullptr;
volatile std::sig_atomic_t g_print_stats = 0;

void on_stop_signal(int) {
  if (g_executive != nullptr) g_executive->request_stop();
}
void on_stats_signal(int) { g_print_stats = 1; }

// Tick rate range: 10 us .. 1000 s periods, so 1e9 / rate always fits Nanoseconds and the
// executive's release arithmetic (start + k * period) has decades of margin.
constexpr double kMinRateHz = 1e-3;
constexpr double kMaxRateHz = 1e5;
// Send budget: beyond 10 s a deadline protects nothing; the bound keeps us * 1e3 in range.
constexpr double kMaxSendBudgetUs = 1e7;

bool is_digit(char c, bool hex) {
  const int u = static_cast<unsigned char>(c);
  return (hex ? std::isxdigit(u) : std::isdigit(u)) != 0;
}
bool is_decimal_real_char(char c) {
  return is_digit(c, false) || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-';
}

// Counts and durations: decimal digits only. strtoul(s, .., 0) read "010" as octal 8, took
// "0x10" as 16, skipped leading blanks and accepted a sign ("-1" wraps modulo 2^64).
// allow_hex: also 0x/0X + hex digits (CAN ids, written in hex in the DBC and the docs).
bool parse_u32(const char* s, std::uint32_t& out, bool allow_hex = false) {
  std::string digits = s;
  int base = 10;
  if (allow_hex && digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
    digits.erase(0, 2);
    base = 16;
  }
  if (digits.empty()) return false;
  for (const char c : digits)
    if (!is_digit(c, base == 16)) return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(digits.c_str(), &end, base);
  if (errno != 0 || *end != '\0' || v > 0xFFFFFFFFull) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}
bool parse_can_id(const char* s, std::uint32_t& out) { return parse_u32(s, out, true); }
std::string hex3(std::uint32_t id) {
  char text[16];
  (void)std::snprintf(text, sizeof(text), "%03X", static_cast<unsigned>(id));
  return text;
}

// Reals: decimal text only, finite. strtod alone takes "nan", "inf", hex floats ("0x1p3"),
// leading blanks and a leading sign; every real option here is positive or zero, so a sign is
// refused too. A value out of double's range (1e400, 1e-400) sets ERANGE: refused.
bool parse_double(const char* s, double& out) {
  const std::string text = s;
  if (text.empty() || !(is_digit(text[0], false) || text[0] == '.')) return false;
  for (const char c : text)
    if (!is_decimal_real_char(c)) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end == text.c_str() || *end != '\0' || !std::isfinite(v)) return false;
  out = v;
  return true;
}

struct Options {
  std::string can, path, features{"none"}, predictions{"none"}, memory, params;
  long goal{-1};
  std::uint32_t view_timeout_ms{10000};
  std::uint32_t view_request_every{25};
  bool view_request_given{false};
  double rate_hz{25};
  std::uint64_t ticks{0};
  std::uint32_t input_timeout_ticks{10};
  std::uint32_t overrun_streak{3};
  double send_budget_us{0};
  int rt_priority{0};
  bool mlock{false};
  std::uint32_t watchdog_ms{0};
  wire::WireConfig wire{};
  bool command_input{true};
  std::uint32_t command_id{wire::kDefaultCommandId};
  std::uint32_t inject_tick{0}, inject_count{0};
  bool quiet{false};
};

int usage_error(const std::string& what) {
  (void)std::fprintf(stderr, "vmnav-fw: %s (see --help)\n", what.c_str());
  return 1;
}
// "OPTION: RULE, not 'VALUE'": the refused text quoted as given (blanks and signs visible).
int bad_value(const std::string& option, const char* value, const char* rule) {
  return usage_error(option + ": " + rule + ", not '" + value + "'");
}

// The firmware's tick: CAN housekeeping around the portable NavigationTask.
class FirmwareTask final : public PeriodicTask {
 public:
  /// socketcan: the same port when it is a SocketCAN one (link state, fault injection).
  FirmwareTask(NavigationTask& nav, const CanVelocitySink& sink, CanPort& port, SocketCanPort* socketcan,
               Watchdog* watchdog, const Options& o)
      : nav_(nav), sink_out_(sink), port_(port), socketcan_(socketcan), watchdog_(watchdog), opt_(o) {}

  void read(const TickContext& t) override {
    // Drain received frames: error frames update the bus state, and the operator command
    // frame goes through the gate (the SocketCAN port is opened for error frames and that one
    // id only; a degraded port's other data frames are Ignored). Bounded: 64 calls, each of
    // which consumes at most 64 frames.
    CanFrame f;
    Nanoseconds ts;
    for (int k = 0; k < 64; ++k) {
      const CanReceiveResult r = port_.receive(f, ts);
      if (r == CanReceiveResult::Ok) on_data_frame(t, f, ts);
      if (r != CanReceiveResult::Ok && r != CanReceiveResult::More) break;
    }
    if (socketcan_ != nullptr) {
      socketcan_->refresh_link_state();
      if (opt_.inject_count > 0 && t.tick == opt_.inject_tick) socketcan_->inject_send_errno(ENOBUFS, opt_.inject_count);
    }
    nav_.read(t);
  }
  void update(const TickContext& t) override { nav_.update(t); }
  void write(const TickContext& t) override {
    nav_.write(t);
    if (watchdog_ != nullptr) watchdog_->kick();
    report_changes(t);
  }
  /// Ends the run for a new plan too: a view datagram the feature source kept (--memory).
  bool keep_running() const override { return nav_.keep_running() && !(views_ != nullptr && views_->has_pending_view()); }
  void watch_views(const UnixFeatureSource* views) { views_ = views; }

 private:
  void on_data_frame(const TickContext& t, const CanFrame& f, Nanoseconds rx_time) {
    wire::CommandFrame c;
    const wire::CommandVerdict v = nav_.on_can_frame(f, rx_time, &c);
    if (opt_.quiet || v == wire::CommandVerdict::Ignored || v == wire::CommandVerdict::Repeat) return;
    if (v == wire::CommandVerdict::New)
      (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: operator command %s (counter %u)\n",
                         static_cast<unsigned long long>(t.tick), wire::to_string(c.command),
                         static_cast<unsigned>(c.counter));
    else
      (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: operator command frame refused (%s)\n",
                         static_cast<unsigned long long>(t.tick),
                         wire::to_string(wire::decode_command_frame(f, opt_.command_id, c)));
  }

  // Progress lines only when something changes: printing is not part of a normal tick.
  void report_changes(const TickContext& t) {
    if (opt_.quiet) return;
    const NavStatus& s = nav_.last_output().status;
    const CanBusState bus = port_.bus_state();
    const SinkResult sink = nav_.last_sink_result();
    // The guard the sink applied (forced by the task, or its own: non-finite, out of range).
    const wire::OutputGuard guard = sink_out_.last().guard;
    if (first_ || s.state != state_ || s.fault != fault_ || s.interest_set != set_) {
      (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: navigator %s (fault: %s), interest set %d, visible %d\n",
                         static_cast<unsigned long long>(t.tick), to_string(s.state), to_string(s.fault),
                         static_cast<int>(s.interest_set), static_cast<int>(s.visible_count));
    }
    if (first_ || bus != bus_) (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: bus %s\n",
                                                  static_cast<unsigned long long>(t.tick), to_string(bus));
    if (first_ || sink != sink_) (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: send %s\n",
                                                    static_cast<unsigned long long>(t.tick), to_string(sink));
    if (first_ || guard != guard_) (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: output guard %s\n",
                                                      static_cast<unsigned long long>(t.tick), wire::to_string(guard));
    const NavigationTaskCounters& c = nav_.counters();
    if (c.view_requests + c.view_request_failures != view_requests_)
      (void)std::fprintf(stderr, "[vmnav-fw] tick %llu: view requested from the tracker (navigator %s, fault: %s): %s\n",
                         static_cast<unsigned long long>(t.tick), to_string(s.state), to_string(s.fault),
                         to_string(nav_.last_view_request_result()));
    view_requests_ = c.view_requests + c.view_request_failures;
    first_ = false;
    state_ = s.state;
    fault_ = s.fault;
    set_ = s.interest_set;
    bus_ = bus;
    sink_ = sink;
    guard_ = guard;
  }

  NavigationTask& nav_;
  const CanVelocitySink& sink_out_;
  CanPort& port_;
  SocketCanPort* socketcan_;
  Watchdog* watchdog_;
  const Options& opt_;
  const UnixFeatureSource* views_{nullptr};
  bool first_{true};
  NavState state_{};
  FaultReason fault_{};
  Count set_{-2};
  CanBusState bus_{};
  SinkResult sink_{};
  wire::OutputGuard guard_{};
  std::uint64_t view_requests_{0};
};

class StatsObserver final : public TickObserver {
 public:
  explicit StatsObserver(Nanoseconds period) : period_(period) {}
  void after_tick(const TickContext&, const TickStatistics& stats) override {
    if (g_print_stats) {
      g_print_stats = 0;
      print_tick_statistics(stderr, stats, period_);
    }
  }

 private:
  Nanoseconds period_;
};

// Large objects (the image path is ~200 KB, a full memory ~360 KB): static storage, not the stack.
ImagePath g_path;
memory::VisualMemory g_memory;
memory::KeypointList g_view;
memory::PlanWorkspace g_plan_workspace;
memory::PlanResult g_plan;
// NOLINTNEXTLINE(cert-err58-cpp): the implicit constructor only runs fixed-size Eigen/POD initializers (no heap, nothing throws)
Navigator g_navigator;

// --memory FILE.vmm: the whole file, checked by the core's loader (docs/memory-format.md).
bool load_memory(const std::string& file, memory::VisualMemory& out, std::string& message) {
  // NOLINTNEXTLINE(cppcoreguidelines-owning-memory): no GSL owner<> here; f is closed below on every path
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) {
    message = file + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  // A full memory: 64 images of 128 keypoints, 44 bytes each, and the edges: < 400 KB.
  static std::uint8_t buffer[1u << 20];
  const std::size_t n = std::fread(buffer, 1, sizeof(buffer), f);
  const bool more = n == sizeof(buffer) && std::fgetc(f) != EOF;
  (void)std::fclose(f);  // NOLINT(cppcoreguidelines-owning-memory): the fopen above; read-only
  if (more) {
    message = file + ": larger than " + std::to_string(sizeof(buffer)) + " bytes: not a memory file";
    return false;
  }
  const memory::MemoryStatus st = memory::load_memory_file(buffer, n, out);
  if (st != memory::MemoryStatus::Ok) {
    message = file + ": not a valid memory file: " + memory::to_string(st);
    return false;
  }
  message = file + ": memory of " + std::to_string(out.image_count) + " images, " + std::to_string(out.edge_count) +
            " edges";
  return true;
}

class NoFeatures final : public FeatureSource {
 public:
  FeatureResult poll(TrackedFrame&, Nanoseconds&) override { return FeatureResult::NoNewFrame; }
};

// --features repeat:FILE
class RepeatFeatures final : public FeatureSource {
 public:
  explicit RepeatFeatures(Clock& clock) : clock_(clock) {}
  bool load(const std::string& file, std::string& message) {
    // NOLINTNEXTLINE(cppcoreguidelines-owning-memory): no GSL owner<> here; f is closed below on every path
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (f == nullptr) {
      message = file + ": cannot open (" + std::strerror(errno) + ")";
      return false;
    }
    static std::uint8_t buffer[kFeatureMaxBytes + 1];
    const std::size_t n = std::fread(buffer, 1, sizeof(buffer), f);
    (void)std::fclose(f);  // NOLINT(cppcoreguidelines-owning-memory): the fopen above; read-only, close result irrelevant
    std::uint32_t seq = 0;
    Nanoseconds t = 0;
    if (decode_feature_datagram(buffer, n, frame_, seq, t) != FeatureResult::NewFrame) {
      message = file + ": not a feature datagram with points (docs/wire-format.md)";
      return false;
    }
    message = file + ": " + std::to_string(frame_.count) + " points, repeated every tick";
    return true;
  }
  FeatureResult poll(TrackedFrame& frame, Nanoseconds& t) override {
    frame = frame_;
    t = clock_.now();
    return FeatureResult::NewFrame;
  }

 private:
  Clock& clock_;
  TrackedFrame frame_{};
};

// --can null
class NullCanPort final : public CanPort {
 public:
  CanSendResult send(const CanFrame&, Nanoseconds) override {
    ++counters_.sent;
    return CanSendResult::Ok;
  }
  CanReceiveResult receive(CanFrame&, Nanoseconds&) override { return CanReceiveResult::Empty; }
  CanBusState bus_state() const override { return CanBusState::ErrorActive; }
  const CanPortCounters& counters() const override { return counters_; }

 private:
  CanPortCounters counters_{};
};

// --memory: g_view (the tracker's view) localized in g_memory, the image path from it to
// --goal into g_path, loaded. 0, or the exit code with the reason printed: 7 (no plan, or the
// navigator refused it; the navigator is then left without a path: zero velocity and status
// Unloaded every tick). `what` names it in the progress line ("planned", "re-planned").
int plan_and_load(const Options& o, const NavigatorParams& params, const char* what) {
  memory::PlanParams plan_params;
  plan_params.path.labeling = memory::PathLabeling::ChainFresh;  // keypoint k of the view = id k
  plan_params.path.margin_px = params.alpha_px;
  plan_params.include_current_view = true;
  const memory::MemoryStatus ps = memory::plan_from_view(g_memory, g_view, static_cast<Count>(o.goal), plan_params,
                                                        g_plan_workspace, g_path, g_plan);
  const memory::LocalizationResult& loc = g_plan.localization;
  if (ps != memory::MemoryStatus::Ok) {
    (void)g_navigator.load(nullptr, params);  // refused, and no path left: Unloaded
    (void)std::fprintf(stderr, "vmnav-fw: --memory: no plan from the view of %d keypoints to node %ld: %s "
                       "(localized at node %d, best candidate %d with %d verified matches)\n",
                       static_cast<int>(g_view.count), o.goal, memory::to_string(ps), static_cast<int>(loc.node),
                       static_cast<int>(loc.best_candidate), static_cast<int>(loc.verified_matches));
    return 7;
  }
  const Status st = g_navigator.load(&g_path, params);
  if (st != Status::Ok) {
    (void)std::fprintf(stderr, "vmnav-fw: --memory: the navigator refused the planned path: %s\n", to_string(st));
    return 7;
  }
  std::string nodes;
  for (Count k = 0; k < g_plan.nodes.count; ++k) nodes += (k ? " " : "") + std::to_string(g_plan.nodes.nodes[k]);
  // Said even with --quiet: what the robot is about to do.
  (void)std::fprintf(stderr, "[vmnav-fw] %s: view of %d keypoints localized at memory node %d (%d verified "
                     "matches); path of %d images through nodes %s to %ld\n",
                     what, static_cast<int>(g_view.count), static_cast<int>(loc.node),
                     static_cast<int>(loc.verified_matches), static_cast<int>(g_path.image_count), nodes.c_str(),
                     o.goal);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char*& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    const char* v = nullptr;
    std::uint32_t u = 0;
    double d = 0;
    if (a == "--help" || a == "-h") {
      (void)std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--mlock") {
      o.mlock = true;
    } else if (!value(v)) {
      return usage_error("unknown option or missing value: " + a);
    } else if (a == "--can") {
      o.can = v;
    } else if (a == "--path") {
      o.path = v;
    } else if (a == "--memory") {
      o.memory = v;
    } else if (a == "--params") {
      o.params = v;
    } else if (a == "--goal") {
      if (!parse_u32(v, u) || u >= static_cast<std::uint32_t>(memory::kMaxMemoryImages))
        return bad_value(a, v, ("a memory node 0.." + std::to_string(memory::kMaxMemoryImages - 1)).c_str());
      o.goal = static_cast<long>(u);
    } else if (a == "--view-timeout-ms") {
      if (!parse_u32(v, o.view_timeout_ms) || o.view_timeout_ms == 0 || o.view_timeout_ms > 2147483647u)
        return bad_value(a, v, "decimal milliseconds 1..2147483647");
    } else if (a == "--view-request-every") {
      if (!parse_u32(v, o.view_request_every)) return bad_value(a, v, "a decimal count of steps 0..4294967295");
      o.view_request_given = true;
    } else if (a == "--features") {
      o.features = v;
    } else if (a == "--predictions") {
      if (std::strcmp(v, "none") != 0 && std::strncmp(v, "unix:", 5) != 0)
        return bad_value(a, v, "none or unix:SOCKET");
      o.predictions = v;
    } else if (a == "--rate") {
      // Also refuses nan: a period that llround cannot represent would reach the executive.
      if (!parse_double(v, o.rate_hz) || !(o.rate_hz >= kMinRateHz && o.rate_hz <= kMaxRateHz))
        return bad_value(a, v, "a decimal rate in 0.001..100000 Hz");
    } else if (a == "--ticks") {
      if (!parse_u32(v, u)) return bad_value(a, v, "a decimal count 0..4294967295");
      o.ticks = u;
    } else if (a == "--input-timeout-ticks") {
      if (!parse_u32(v, o.input_timeout_ticks)) return bad_value(a, v, "a decimal count 0..4294967295");
    } else if (a == "--overrun-streak") {
      if (!parse_u32(v, o.overrun_streak)) return bad_value(a, v, "a decimal count 0..4294967295");
    } else if (a == "--send-budget-us") {
      // The bound keeps us * 1e3 inside Nanoseconds (the cast of nan / 1e16 was undefined);
      // a positive budget under 1 ns would round to 0, i.e. silently to "one period".
      if (!parse_double(v, o.send_budget_us) || o.send_budget_us > kMaxSendBudgetUs ||
          (o.send_budget_us > 0 && o.send_budget_us < 1e-3))
        return bad_value(a, v, "decimal microseconds, 0 (one period) or 0.001..10000000");
    } else if (a == "--rt-priority") {
      if (!parse_u32(v, u) || u < 1 || u > 99) return bad_value(a, v, "a decimal priority 1..99");
      o.rt_priority = static_cast<int>(u);
    } else if (a == "--watchdog-ms") {
      if (!parse_u32(v, o.watchdog_ms)) return bad_value(a, v, "decimal milliseconds 0..4294967295");
    } else if (a == "--linear-id") {
      if (!parse_can_id(v, o.wire.linear_id)) return bad_value(a, v, "an id, decimal or 0x hex");
    } else if (a == "--angular-id") {
      if (!parse_can_id(v, o.wire.angular_id)) return bad_value(a, v, "an id, decimal or 0x hex");
    } else if (a == "--status-id") {
      if (!parse_can_id(v, o.wire.status_id)) return bad_value(a, v, "an id, decimal or 0x hex");
    } else if (a == "--command-id") {
      if (std::string(v) == "off") {
        o.command_input = false;
      } else if (!parse_can_id(v, o.command_id)) {
        return bad_value(a, v, "an id, decimal or 0x hex, or off");
      } else {
        o.command_input = true;
      }
    } else if (a == "--max-linear") {
      if (!parse_double(v, d)) return bad_value(a, v, "a decimal number in (0, 3.2767]");
      o.wire.max_linear = d;
    } else if (a == "--max-angular") {
      if (!parse_double(v, d)) return bad_value(a, v, "a decimal number in (0, 3.2767]");
      o.wire.max_angular = d;
    } else if (a == "--inject-enobufs") {
      const std::string s = v;
      const auto colon = s.find(':');
      if (colon == std::string::npos || !parse_u32(s.substr(0, colon).c_str(), o.inject_tick) ||
          !parse_u32(s.substr(colon + 1).c_str(), o.inject_count))
        return bad_value(a, v, "TICK:COUNT, two decimal counts");
    } else {
      return usage_error("unknown option: " + a);
    }
  }
  if (o.can.empty()) return usage_error("--can IFACE is required");
  if (!o.memory.empty() && !o.path.empty()) return usage_error("--memory and --path: one source of the image path");
  if (!o.memory.empty() && o.features.rfind("unix:", 0) != 0)
    return usage_error("--memory needs --features unix:SOCKET (the view datagram comes from the tracker)");
  if (!o.memory.empty() && o.goal < 0) return usage_error("--memory needs --goal NODE");
  if (o.memory.empty() && (o.goal >= 0 || !o.params.empty()))
    return usage_error(o.goal >= 0 ? "--goal without --memory" : "--params without --memory (an image-path file has its own)");
  if (o.memory.empty() && o.view_request_given)
    return usage_error("--view-request-every without --memory (a requested view is planned from the memory)");
  // A watchdog at or under one period fires on every healthy tick: the process would die on
  // the first one.
  if (o.watchdog_ms > 0 && static_cast<double>(o.watchdog_ms) * 1e-3 <= 1.0 / o.rate_hz)
    return usage_error("--watchdog-ms " + std::to_string(o.watchdog_ms) + " is not longer than one period (" +
                       std::to_string(1e3 / o.rate_hz) + " ms at --rate " + std::to_string(o.rate_hz) + ")");
  if (wire::validate(o.wire) != wire::WireStatus::Ok)
    return usage_error("CAN ids must be distinct 11-bit ids and limits in (0, 3.2767]");
  if (o.command_input && (o.command_id > wire::kCanMaxStandardId || o.command_id == o.wire.linear_id ||
                          o.command_id == o.wire.angular_id || o.command_id == o.wire.status_id))
    return usage_error("--command-id must be an 11-bit id different from the linear, angular and status ids");

  NavigatorParams params;
  if (!o.path.empty()) {
    std::string msg;
    if (!load_image_path_file(o.path, g_path, params, msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: %s\n", msg.c_str());
      return 2;
    }
    const Status st = g_navigator.load(&g_path, params);
    if (st != Status::Ok) {
      (void)std::fprintf(stderr, "vmnav-fw: %s: the navigator refused the path: %s\n", o.path.c_str(), to_string(st));
      return 2;
    }
    if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] %s\n", msg.c_str());
  }

  if (!o.memory.empty()) {
    std::string msg;
    if (!o.params.empty() && !load_navigator_params_file(o.params, params, msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: %s\n", msg.c_str());
      return 2;
    }
    if (!load_memory(o.memory, g_memory, msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: %s\n", msg.c_str());
      return 2;
    }
    if (o.goal >= g_memory.image_count) {
      (void)std::fprintf(stderr, "vmnav-fw: --goal %ld: %s has images 0..%d\n", o.goal, o.memory.c_str(),
                         static_cast<int>(g_memory.image_count) - 1);
      return 2;
    }
    if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] %s\n", msg.c_str());
  }
  // The navigator may command up to v_max / w_max; the wire guard sends zero for any
  // component beyond the bus limits: a robot that stops at speed, so say it before it runs.
  if ((!o.path.empty() || !o.memory.empty()) && (params.v_max > o.wire.max_linear || params.w_max > o.wire.max_angular))
    (void)std::fprintf(stderr, "[vmnav-fw] warning: the %s v_max %g m/s, w_max %g rad/s exceed --max-linear %g / "
                       "--max-angular %g: a larger command is sent as zero (guard out-of-range)\n",
                       o.path.empty() ? "navigator's" : "path's", static_cast<double>(params.v_max),
                       static_cast<double>(params.w_max), static_cast<double>(o.wire.max_linear),
                       static_cast<double>(o.wire.max_angular));

  MonotonicClock clock;
  SocketCanPort socketcan(clock);
  NullCanPort null_port;
  CanPort* port = &null_port;
  SocketCanPort* socketcan_port = nullptr;
  if (o.can != "null") {
    std::string msg;
    const SocketCanReceive what = o.command_input ? SocketCanReceive::ErrorFramesAndOneId : SocketCanReceive::ErrorFramesOnly;
    if (socketcan.open(o.can.c_str(), msg, what, o.command_id) != CanOpenResult::Ok) {
      (void)std::fprintf(stderr, "vmnav-fw: %s\n", msg.c_str());
      return 3;
    }
    // Degraded, not refused (qemu-user): said even with --quiet, it is not progress.
    if (socketcan.degraded()) (void)std::fprintf(stderr, "vmnav-fw: warning: %s\n", msg.c_str());
    port = &socketcan;
    socketcan_port = &socketcan;
  }

  NoFeatures no_features;
  UnixFeatureSource unix_source;
  RepeatFeatures repeat_source(clock);
  FeatureSource* source = &no_features;
  if (o.features.rfind("unix:", 0) == 0) {
    std::string msg;
    if (!unix_source.open(o.features.substr(5), msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: --features: %s\n", msg.c_str());
      return 4;
    }
    source = &unix_source;
    if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] features: %s\n", msg.c_str());
  } else if (o.features.rfind("repeat:", 0) == 0) {
    std::string msg;
    if (!repeat_source.load(o.features.substr(7), msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: --features: %s\n", msg.c_str());
      return 4;
    }
    source = &repeat_source;
    if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] features: %s\n", msg.c_str());
    // The same frame every tick on purpose (a bench): the stuck-source check would stop it.
    if (!o.path.empty() && params.frozen_frames_to_fault > 0) {
      params.frozen_frames_to_fault = 0;
      if (g_navigator.load(&g_path, params) != Status::Ok) return 2;
      if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] repeat source: frozen-input check off\n");
    }
  } else if (o.features != "none") {
    return usage_error("--features: none, unix:SOCKET or repeat:FILE");
  }

  if (!o.memory.empty()) {
    // The tracker's first view, then the plan, before any tick: planning takes far longer than
    // a period (localization over the memory), and the robot has no command to hold yet.
    Nanoseconds view_time = 0;
    const ViewWaitResult w = unix_source.wait_for_view(g_view, view_time, static_cast<int>(o.view_timeout_ms));
    if (w != ViewWaitResult::View) {
      (void)std::fprintf(stderr, "vmnav-fw: --memory: %s (%u ms)\n", to_string(w), static_cast<unsigned>(o.view_timeout_ms));
      return 4;
    }
    const int code = plan_and_load(o, params, "planned");
    if (code != 0) return code;
  }

  UnixPredictionSink prediction_sink;
  PredictionSink* predictions = nullptr;
  if (o.predictions != "none") {
    std::string msg;
    if (!prediction_sink.open(o.predictions.substr(5), msg)) {
      (void)std::fprintf(stderr, "vmnav-fw: --predictions: %s\n", msg.c_str());
      return 4;
    }
    predictions = &prediction_sink;
    if (!o.quiet) (void)std::fprintf(stderr, "[vmnav-fw] %s\n", msg.c_str());
  }

  const RealtimeOutcome rt = apply_realtime({o.rt_priority, o.mlock});
  if (!rt.message.empty()) (void)std::fputs(rt.message.c_str(), stderr);

  // In range by the --rate and --send-budget-us checks: 1e4..1e12 ns and 0..1e13 ns.
  const auto period = static_cast<Nanoseconds>(std::llround(1e9 / o.rate_hz));
  CanVelocitySink sink(*port, o.wire);
  NavigationTaskConfig nav_cfg;
  nav_cfg.input_timeout_ticks = o.input_timeout_ticks;
  nav_cfg.overrun_streak_to_fault = o.overrun_streak;
  nav_cfg.send_budget = static_cast<Nanoseconds>(std::llround(o.send_budget_us * 1e3));
  nav_cfg.command_input = o.command_input;
  nav_cfg.commands.id = o.command_id;
  // A view is planned from only with --memory; it reaches the tracker only with --predictions.
  nav_cfg.view_request_every_steps = o.memory.empty() ? 0 : o.view_request_every;
  NavigationTask nav_task(g_navigator, *source, sink, nav_cfg, predictions);

  SignalWatchdog watchdog;
  Watchdog* wd = nullptr;
  if (o.watchdog_ms > 0) {
    if (watchdog.start(static_cast<Nanoseconds>(o.watchdog_ms) * 1000000) != WatchdogResult::Ok) {
      (void)std::fprintf(stderr, "vmnav-fw: watchdog: %s\n", watchdog.message().c_str());
      return 5;
    }
    wd = &watchdog;
  }
  FirmwareTask task(nav_task, sink, *port, socketcan_port, wd, o);
  PeriodicExecutive executive(clock);
  g_executive = &executive;
  (void)std::signal(SIGINT, on_stop_signal);
  (void)std::signal(SIGTERM, on_stop_signal);
  (void)std::signal(SIGUSR1, on_stats_signal);

  if (!o.quiet) {
    (void)std::fprintf(stderr, "[vmnav-fw] running at %.3f Hz on %s (ids 0x%03X 0x%03X 0x%03X), %s\n", o.rate_hz,
                       o.can.c_str(), static_cast<unsigned>(o.wire.linear_id), static_cast<unsigned>(o.wire.angular_id),
                       static_cast<unsigned>(o.wire.status_id),
                       o.command_input ? ("operator commands on 0x" + hex3(o.command_id)).c_str() : "operator commands off");
    // The values as read: a count taken in another base would show here.
    (void)std::fprintf(stderr, "[vmnav-fw] period %lld ns, input timeout %lu ticks, overrun streak %lu, "
                       "send budget %lld ns, watchdog %lu ms\n", static_cast<long long>(period),
                       static_cast<unsigned long>(o.input_timeout_ticks), static_cast<unsigned long>(o.overrun_streak),
                       static_cast<long long>(nav_cfg.send_budget > 0 ? nav_cfg.send_budget : period),
                       static_cast<unsigned long>(o.watchdog_ms));
  }
  StatsObserver observer(period);
  if (!o.memory.empty()) {
    unix_source.accept_views(true);
    task.watch_views(&unix_source);
  }
  ExecutiveStatus es = ExecutiveStatus::TaskFinished;
  std::uint64_t ticks_run = 0;
  for (;;) {
    es = executive.run(task, {period, o.ticks == 0 ? 0 : o.ticks - ticks_run}, &observer);
    ticks_run += executive.statistics().ticks;
    if (es != ExecutiveStatus::TaskFinished || !unix_source.has_pending_view()) break;
    // The tracker sent a new first view (it restarted: its ids restart with it). Stop the
    // robot, plan again from that view between two runs (planning takes far longer than a
    // tick), and run on. The tick statistics of the run that ended are printed first (each
    // run starts its own).
    print_tick_statistics(stderr, executive.statistics(), period);
    TickContext stop_tick;
    stop_tick.tick = executive.statistics().ticks;
    stop_tick.period = period;
    (void)send_stop(nav_task, clock, stop_tick, 0, clock.now());
    Nanoseconds view_time = 0;
    (void)unix_source.take_view(g_view, view_time);
    if (wd != nullptr) (void)wd->stop();  // no tick while planning: nothing to kick it
    (void)plan_and_load(o, params, "re-planned");  // on failure: Unloaded, zero every tick
    if (wd != nullptr) (void)wd->start(static_cast<Nanoseconds>(o.watchdog_ms) * 1000000);
    nav_task.restart();
    if (o.ticks > 0 && ticks_run >= o.ticks) break;
  }
  if (wd != nullptr) wd->stop();

  // A last zero tick, so the receiver sees an explicit stop before the bus goes silent; a full
  // transmit queue gets a while to drain (a period, at least 20 ms), then it counts as not sent.
  if (socketcan_port != nullptr) socketcan_port->refresh_link_state();
  TickContext last;
  last.tick = executive.statistics().ticks;
  last.period = period;
  last.overrun_ticks = executive.statistics().overrun_ticks;
  const Nanoseconds stop_window = std::max<Nanoseconds>(period, 20000000);
  const StopResult stop = send_stop(nav_task, clock, last, stop_window / 20, clock.now() + stop_window);

  (void)std::fprintf(stderr, "[vmnav-fw] stopped: %s\n", to_string(es));
  if (stop.sink == SinkResult::Ok)
    (void)std::fprintf(stderr, "[vmnav-fw] stop tick sent (attempt %u)\n", static_cast<unsigned>(stop.attempts));
  else
    (void)std::fprintf(stderr, "[vmnav-fw] stop tick NOT sent: %s (%u attempts in %lld ms)\n", to_string(stop.sink),
                       static_cast<unsigned>(stop.attempts), static_cast<long long>(stop_window / 1000000));
  print_tick_statistics(stderr, executive.statistics(), period);
  (void)std::fprintf(stderr, "clock: %u failed reads (the last good time held)\n",
                     static_cast<unsigned>(clock.read_failures()));
  print_can_counters(stderr, port->counters(), port->bus_state());
  if (source == &unix_source) print_feature_counters(stderr, unix_source.counters());
  if (predictions != nullptr) print_prediction_counters(stderr, prediction_sink.counters());
  print_sink_counters(stderr, sink.counters());
  print_navigation_counters(stderr, nav_task.counters(), g_navigator.status());
  if (o.command_input) print_command_counters(stderr, nav_task.command_counters());
  g_executive = nullptr;
  // --rate is range-checked above, so a refused period is a bug here: never exit 0 on it.
  if (es == ExecutiveStatus::InvalidPeriod) {
    (void)std::fprintf(stderr, "vmnav-fw: the executive refused the period %lld ns (--rate %g): nothing ran\n",
                       static_cast<long long>(period), o.rate_hz);
    return 1;
  }
  if (es == ExecutiveStatus::ClockError) return 5;
  return stop.sink == SinkResult::Ok ? 0 : 6;
}
