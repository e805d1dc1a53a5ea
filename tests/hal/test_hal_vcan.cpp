// vcan loopback tests: real SocketCAN on vcan0 (scripts/vcan_run.sh provides it natively or
// inside user-mode Linux). Each test skips with the reason when there is no vcan0.
//   - SocketCanPort: loopback with timestamps, would-block / deadline drops, bus-off and
//     error-passive from error frames, interface down
//   - vmnav-fw: frames in order, one set per tick, decoded with the DBC (own reader, and
//     candump + python3-canmatrix), the closed loop of experiment 1 over the bus, the
//     controller killed (deadman), a second sender with bad CRC / replayed counters,
//     bus-off and interface down mid-run, an operator re-arm command lifting a latched SetLost
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <unordered_map>
#include <sstream>
#include <string>
#include <vector>

#include "dbc_reader.hpp"
#include "fw_command.hpp"
#include "sim_fixture.hpp"
#include "vmnav/hal/linux/feature_datagram.hpp"
#include "vmnav/hal/linux/image_path_file.hpp"
#include "vmnav/hal/linux/monotonic_clock.hpp"
#include "vmnav/hal/linux/socketcan_port.hpp"
#include "vmnav/hal/linux/unix_feature_source.hpp"
#include "vmnav/sim/memory_learning.hpp"
#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/robot.hpp"
#include "vmnav/sim/scene.hpp"
#include "vmnav/sim/se3.hpp"
#include "vmnav/wire/command_receiver.hpp"
#include "vmnav/wire/operator_command.hpp"

using namespace vmnav;
using namespace vmnav::hal;
using namespace vmnav::hal::linux_impl;

namespace {

constexpr const char* kIface = "vcan0";
constexpr Nanoseconds kMs = 1000000;

bool have_vcan(std::string& why) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) {
    why = std::string("this kernel has no CAN (") + std::strerror(errno) +
          "); run through scripts/vcan_run.sh (native vcan or user-mode Linux)";
    return false;
  }
  close(s);
  if (if_nametoindex(kIface) == 0) {
    why = "no vcan0 interface; run through scripts/vcan_run.sh";
    return false;
  }
  return true;
}

// Under scripts/vcan_run.sh (VMNAV_REQUIRE_VCAN=1) a missing vcan0 is a failure, not a skip.
#define REQUIRE_VCAN()                                                 \
  do {                                                                 \
    std::string why_;                                                  \
    if (!have_vcan(why_)) {                                            \
      if (std::getenv("VMNAV_REQUIRE_VCAN") != nullptr) FAIL() << why_; \
      GTEST_SKIP() << why_;                                            \
    }                                                                  \
  } while (0)

int run_shell(const std::string& cmd) { return std::system(cmd.c_str()); }

/// A raw socket for writing arbitrary frames (error frames, forged frames).
class RawCan {
 public:
  RawCan() {
    fd_ = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    sockaddr_can a{};
    a.can_family = AF_CAN;
    a.can_ifindex = static_cast<int>(if_nametoindex(kIface));
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  }
  ~RawCan() { close(fd_); }
  bool send(canid_t id, const std::uint8_t* data, std::uint8_t len) {
    can_frame f{};
    f.can_id = id;
    f.can_dlc = len;
    std::memcpy(f.data, data, len);
    return write(fd_, &f, sizeof(f)) == static_cast<ssize_t>(sizeof(f));
  }
  bool send(const CanFrame& f) { return send(f.id, f.data, f.length); }

 private:
  int fd_{-1};
};

/// vmnav-fw as a child process (fw_command.hpp: VMNAV_FW_CMD); its stderr goes to a log file.
class FwProcess {
 public:
  FwProcess(const std::vector<std::string>& args, const std::string& log) : log_(log) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 2);
      dup2(fd, 1);
      test::exec_fw(args);
      _exit(127);
    }
  }
  ~FwProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
    }
    unlink(log_.c_str());  // failures print the log in their message
  }
  bool running() {
    if (exited_) return false;
    if (waitpid(pid_, &status_, WNOHANG) == pid_) exited_ = true;
    return !exited_;
  }
  int wait() {
    if (!exited_) waitpid(pid_, &status_, 0);
    exited_ = true;
    return status_;
  }
  void signal(int sig) { kill(pid_, sig); }
  /// SIGTERM, then the exit status must be 0 (a clean stop); returns the log.
  std::string stop_cleanly() {
    signal(SIGTERM);
    const int status = wait();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log();
    return log();
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  pid_t pid_{-1};
  int status_{0};
  bool exited_{false};
  std::string log_;
};

// Unique per run: user-mode Linux restarts pids at every boot, and a killed vmnav-fw leaves
// its socket file behind.
std::string temp_path(const std::string& tag) {
  static const std::string run = std::to_string(getpid()) + "-" + std::to_string(std::time(nullptr));
  const std::string p = "/tmp/vmnav-vcan-" + tag + "-" + run;
  return p;
}

/// The exp1 image path written once for vmnav-fw.
const std::string& exp1_path_file() {
  static const std::string file = [] {
    const std::string f = temp_path("exp1") + ".path";
    std::string msg;
    const auto& e = test::exp1();
    if (!save_image_path_file(f, *e.path.path, e.scenario.nav.alpha_px, e.scenario.nav, msg))
      throw std::runtime_error(msg);
    return f;
  }();
  return file;
}

TrackedFrame exp1_frame_at(const sim::Pose& pose) {
  const auto& e = test::exp1();
  sim::Tracker tracker(e.scenario.scene, e.scenario.camera, 0, 0, 1);
  TrackedFrame f;
  tracker.track(pose, f);
  return f;
}

bool wait_for_file(const std::string& f, int timeout_ms) {
  for (int k = 0; k < timeout_ms / 10; ++k) {
    struct stat st{};
    if (stat(f.c_str(), &st) == 0) return true;
    usleep(10000);
  }
  return false;
}

struct Rx {
  CanFrame frame;
  Nanoseconds t;
};

/// Receives on `port` until `until` (monotonic) or `max` frames.
void collect(SocketCanPort& port, MonotonicClock& clock, Nanoseconds until, std::vector<Rx>& out,
             std::size_t max = 1000000) {
  while (clock.now() < until && out.size() < max) {
    Rx r;
    if (port.receive(r.frame, r.t) == CanReceiveResult::Ok) {
      out.push_back(r);
    } else {
      usleep(200);
    }
  }
}

bool is_fw_frame(const CanFrame& f) {
  return f.id == wire::kDefaultLinearId || f.id == wire::kDefaultAngularId || f.id == wire::kDefaultStatusId;
}

}  // namespace

// ---------------------------------------------------------------------------- SocketCanPort

TEST(VcanPort, LoopbackInOrderWithTimestamps) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort tx(clock), rx(clock);
  std::string msg;
  ASSERT_EQ(tx.open(kIface, msg), CanOpenResult::Ok) << msg;
  ASSERT_EQ(rx.open(kIface, msg), CanOpenResult::Ok) << msg;
  timespec rt{};
  clock_gettime(CLOCK_REALTIME, &rt);
  const Nanoseconds rt0 = rt.tv_sec * 1000000000LL + rt.tv_nsec;
  const Nanoseconds t0 = clock.now();
  for (int k = 0; k < 100; ++k) {
    CanFrame f;
    f.id = 0x300 + static_cast<std::uint32_t>(k % 4);
    f.length = 8;
    f.data[0] = static_cast<std::uint8_t>(k);
    ASSERT_EQ(tx.send(f, clock.now() + 100 * kMs), CanSendResult::Ok) << k;
  }
  clock_gettime(CLOCK_REALTIME, &rt);
  const Nanoseconds rt1 = rt.tv_sec * 1000000000LL + rt.tv_nsec;
  std::vector<Rx> got;
  std::vector<Nanoseconds> kernel;
  while (got.size() < 100 && clock.now() < t0 + 2000 * kMs) {
    Rx r;
    if (rx.receive(r.frame, r.t) == CanReceiveResult::Ok) {
      got.push_back(r);
      kernel.push_back(rx.last_kernel_timestamp());
    }
  }
  const Nanoseconds t2 = clock.now();
  ASSERT_EQ(got.size(), 100u);
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(got[k].frame.data[0], k);
    EXPECT_EQ(got[k].frame.id, 0x300u + static_cast<std::uint32_t>(k % 4));
    // rx_time: the monotonic read time; kernel timestamps: inside the send window.
    EXPECT_GE(got[k].t, t0);
    EXPECT_LE(got[k].t, t2);
    EXPECT_GE(kernel[k], rt0);
    EXPECT_LE(kernel[k], rt1);
    if (k > 0) {
      EXPECT_GE(got[k].t, got[k - 1].t);
      EXPECT_GE(kernel[k], kernel[k - 1]);
    }
  }
  EXPECT_EQ(tx.counters().sent, 100u);
  EXPECT_EQ(rx.counters().received, 100u);
}

TEST(VcanPort, WouldBlockAndPastDeadlineFramesAreDroppedAndCounted) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort tx(clock), rx(clock);
  std::string msg;
  ASSERT_EQ(tx.open(kIface, msg), CanOpenResult::Ok) << msg;
  ASSERT_EQ(rx.open(kIface, msg), CanOpenResult::Ok) << msg;
  CanFrame f;
  f.id = 0x301;
  f.length = 1;
  tx.inject_send_errno(ENOBUFS, 3);  // vcan never returns ENOBUFS itself (PLATFORM.md)
  for (int k = 0; k < 3; ++k) EXPECT_EQ(tx.send(f, clock.now() + 100 * kMs), CanSendResult::WouldBlock);
  EXPECT_EQ(tx.send(f, clock.now() - 1), CanSendResult::DeadlineMissed);
  EXPECT_EQ(tx.send(f, clock.now() + 100 * kMs), CanSendResult::Ok);
  std::vector<Rx> got;
  collect(rx, clock, clock.now() + 300 * kMs, got);
  EXPECT_EQ(got.size(), 1u);  // only the last one reached the bus
  EXPECT_EQ(tx.counters().would_block, 3u);
  EXPECT_EQ(tx.counters().deadline_missed, 1u);
  EXPECT_EQ(tx.counters().sent, 1u);
}

// More error frames than one receive() consumes: More (call again), never Empty while
// frames remain; an error-frames-only port takes no data frames at all.
TEST(VcanPort, ManyErrorFramesDrainAcrossCallsAndDataFramesCanBeFilteredOut) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock), errors_only(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  ASSERT_EQ(errors_only.open(kIface, msg, SocketCanReceive::ErrorFramesOnly), CanOpenResult::Ok) << msg;
  EXPECT_FALSE(errors_only.degraded()) << msg;
  RawCan raw;
  std::uint8_t d[8] = {};
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, 8)) << k;
  ASSERT_TRUE(raw.send(0x300, d, 8));
  usleep(20000);
  CanFrame f;
  Nanoseconds t;
  EXPECT_EQ(port.receive(f, t), CanReceiveResult::More);  // 64 error frames consumed
  EXPECT_EQ(port.counters().error_frames, 64u);
  EXPECT_EQ(port.receive(f, t), CanReceiveResult::Ok);  // the other 36, then the data frame
  EXPECT_EQ(f.id, 0x300u);
  EXPECT_EQ(port.counters().error_frames, 100u);
  EXPECT_EQ(port.receive(f, t), CanReceiveResult::Empty);
  EXPECT_EQ(errors_only.receive(f, t), CanReceiveResult::More);
  EXPECT_EQ(errors_only.receive(f, t), CanReceiveResult::Empty);  // no data frame: filtered out
  EXPECT_EQ(errors_only.counters().error_frames, 100u);
  EXPECT_EQ(errors_only.counters().received, 0u);
  EXPECT_EQ(port.counters().receive_overflows, 0u);
}

// ErrorFramesAndOneId: the error frames and the standard data frames of that id, nothing else
// (not another id, nor an extended or remote frame of the same number).
TEST(VcanPort, OneIdPortTakesThatIdsDataFramesAndTheErrorFramesOnly) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  EXPECT_EQ(port.open(kIface, msg, SocketCanReceive::ErrorFramesAndOneId, 0x800), CanOpenResult::SocketError);
  EXPECT_NE(msg.find("11-bit"), std::string::npos) << msg;
  EXPECT_FALSE(port.is_open());
  ASSERT_EQ(port.open(kIface, msg, SocketCanReceive::ErrorFramesAndOneId, 0x123), CanOpenResult::Ok) << msg;
  EXPECT_FALSE(port.degraded()) << msg;
  RawCan raw;
  std::uint8_t d[8] = {7};
  ASSERT_TRUE(raw.send(0x122, d, 8));
  ASSERT_TRUE(raw.send(0x123 | CAN_EFF_FLAG, d, 8));
  ASSERT_TRUE(raw.send(0x123 | CAN_RTR_FLAG, d, 0));
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, 8));
  ASSERT_TRUE(raw.send(0x123, d, 8));
  usleep(20000);
  CanFrame f;
  Nanoseconds t;
  ASSERT_EQ(port.receive(f, t), CanReceiveResult::Ok);
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.data[0], 7);
  EXPECT_EQ(port.receive(f, t), CanReceiveResult::Empty);
  EXPECT_EQ(port.counters().error_frames, 1u);
  EXPECT_EQ(port.counters().received, 1u);
}

TEST(VcanPort, ErrorFramesSetBusOffErrorPassiveAndRecovery) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock), other(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  ASSERT_EQ(other.open(kIface, msg), CanOpenResult::Ok) << msg;
  RawCan raw;
  std::uint8_t d[8] = {};
  CanFrame f;
  Nanoseconds t;
  d[1] = CAN_ERR_CRTL_TX_PASSIVE;
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8));
  usleep(20000);
  EXPECT_EQ(port.receive(f, t), CanReceiveResult::Empty);  // consumed, not returned
  EXPECT_EQ(port.bus_state(), CanBusState::ErrorPassive);
  d[1] = 0;
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, d, 8));
  usleep(20000);
  port.receive(f, t);
  EXPECT_EQ(port.bus_state(), CanBusState::BusOff);
  CanFrame data;
  data.id = 0x302;
  data.length = 2;
  EXPECT_EQ(port.send(data, clock.now() + 100 * kMs), CanSendResult::BusOff);
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, 8));
  usleep(20000);
  port.receive(f, t);
  EXPECT_EQ(port.bus_state(), CanBusState::ErrorActive);
  EXPECT_EQ(port.send(data, clock.now() + 100 * kMs), CanSendResult::Ok);
  EXPECT_EQ(port.counters().bus_off_events, 1u);
  EXPECT_EQ(port.counters().error_passive_events, 1u);
  EXPECT_EQ(port.counters().rejected_bus_off, 1u);
  EXPECT_EQ(port.counters().error_frames, 3u);
  // The error frames never reach a receiver as data.
  std::vector<Rx> got;
  collect(other, clock, clock.now() + 100 * kMs, got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].frame.id, 0x302u);
}

TEST(VcanPort, InterfaceDownIsDetectedAndRecovered) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  CanFrame f;
  f.id = 0x303;
  f.length = 1;
  ASSERT_EQ(run_shell("ip link set vcan0 down"), 0);
  EXPECT_EQ(port.send(f, clock.now() + 100 * kMs), CanSendResult::Down);
  EXPECT_EQ(port.bus_state(), CanBusState::Down);
  EXPECT_EQ(port.refresh_link_state(), CanBusState::Down);
  ASSERT_EQ(run_shell("ip link set vcan0 up"), 0);
  EXPECT_EQ(port.refresh_link_state(), CanBusState::ErrorActive);
  EXPECT_EQ(port.send(f, clock.now() + 100 * kMs), CanSendResult::Ok);
  EXPECT_GE(port.counters().rejected_down, 1u);
}

// ---------------------------------------------------------------------------- vmnav-fw

// The frames of a vmnav-fw run arrive in order, three per tick (linear, angular, status with
// one counter, +1 per tick), pass CRC, decode with the DBC to the decoder's values, and the
// velocity of the tick that stepped the initial frame is the in-process navigator's.
TEST(VmnavFw, FramesInOrderOneSetPerTickDecodedWithTheDbc) {
  REQUIRE_VCAN();
  const auto& e = test::exp1();
  const std::string sock = temp_path("fw1") + ".sock";
  MonotonicClock clock;
  SocketCanPort listen(clock);
  std::string msg;
  ASSERT_EQ(listen.open(kIface, msg), CanOpenResult::Ok) << msg;
  const int ticks = 60;
  unlink(sock.c_str());
  FwProcess fw({"--can", kIface, "--path", exp1_path_file(), "--features", "unix:" + sock, "--rate", "100",
                "--ticks", std::to_string(ticks), "--send-budget-us", "1000000"},
               temp_path("fw1") + ".log");
  ASSERT_TRUE(wait_for_file(sock, 5000)) << fw.log();
  auto robot = sim::make_robot(e.scenario);
  auto frame = std::make_unique<TrackedFrame>(exp1_frame_at(robot->camera_pose()));
  UnixFeatureSender sender;
  ASSERT_TRUE(sender.open(sock, msg)) << msg;
  usleep(50000);
  ASSERT_TRUE(sender.send(*frame, 1, 0));
  std::vector<Rx> got;
  while (fw.running()) collect(listen, clock, clock.now() + 50 * kMs, got);
  collect(listen, clock, clock.now() + 100 * kMs, got);
  ASSERT_EQ(WEXITSTATUS(fw.wait()), 0) << fw.log();
  // The feature source's counters are reported at exit: one datagram, handed out, none lost.
  EXPECT_NE(fw.log().find("features: 1 datagrams, 1 frames handed out, 0 superseded in a poll, 0 malformed, "
                          "0 missing by sequence, 0 not ahead by sequence, 0 receive errors"),
            std::string::npos)
      << fw.log();

  // ticks + the final stop tick, three frames each, in order.
  ASSERT_EQ(got.size(), static_cast<std::size_t>(3 * (ticks + 1))) << fw.log();
  const test::Dbc dbc = test::load_dbc(VMNAV_DBC_FILE);
  int stepped_tick = -1;
  wire::VectorFrame stepped_lin, stepped_ang;
  for (int k = 0; k <= ticks; ++k) {
    wire::VectorFrame lin, ang;
    wire::StatusFrame st;
    ASSERT_EQ(wire::decode_vector_frame(got[3 * k].frame, wire::kDefaultLinearId, lin), wire::DecodeResult::Ok) << k;
    ASSERT_EQ(wire::decode_vector_frame(got[3 * k + 1].frame, wire::kDefaultAngularId, ang), wire::DecodeResult::Ok) << k;
    ASSERT_EQ(wire::decode_status_frame(got[3 * k + 2].frame, wire::kDefaultStatusId, st), wire::DecodeResult::Ok) << k;
    EXPECT_EQ(lin.counter, static_cast<std::uint8_t>(k));
    EXPECT_EQ(ang.counter, lin.counter);
    EXPECT_EQ(st.counter, lin.counter);
    // The DBC (independent reader) gives the same values.
    const char* names[2][3] = {{"VX", "VY", "VZ"}, {"WX", "WY", "WZ"}};
    for (int c = 0; c < 3; ++c) {
      const auto* ls = dbc.find(wire::kDefaultLinearId)->find(names[0][c]);
      const auto* as = dbc.find(wire::kDefaultAngularId)->find(names[1][c]);
      EXPECT_EQ(test::dbc_raw(*ls, got[3 * k].frame.data, 8), lin.raw[c]);
      EXPECT_EQ(test::dbc_raw(*as, got[3 * k + 1].frame.data, 8), ang.raw[c]);
    }
    const auto* sm = dbc.find(wire::kDefaultStatusId);
    EXPECT_EQ(test::dbc_raw(*sm->find("NAV_STATE"), got[3 * k + 2].frame.data, 8), st.state);
    EXPECT_EQ(test::dbc_raw(*sm->find("OUTPUT_GUARD"), got[3 * k + 2].frame.data, 8), st.guard);
    EXPECT_EQ(test::dbc_raw(*sm->find("VISIBLE_COUNT"), got[3 * k + 2].frame.data, 8), st.visible_count);
    if (st.flags & wire::kFlagStepped) {
      EXPECT_EQ(stepped_tick, -1) << "one frame sent, one step expected";
      stepped_tick = k;
      stepped_lin = lin;
      stepped_ang = ang;
      EXPECT_EQ(st.state, static_cast<int>(NavState::Navigating));
    }
    if (stepped_tick < 0) {
      EXPECT_EQ(st.guard, static_cast<int>(wire::OutputGuard::NoInput)) << k;
    }
    if (k == ticks) {
      EXPECT_EQ(st.guard, static_cast<int>(wire::OutputGuard::Stopped));
    }
  }
  ASSERT_GE(stepped_tick, 0) << fw.log();
  // The in-process navigator on the same frame at the same time (t = 0).
  auto nav = std::make_unique<Navigator>();
  ASSERT_EQ(nav->load(e.path.path.get(), e.scenario.nav), Status::Ok);
  const NavOutput out = nav->step(*frame, 0);
  ASSERT_GT(out.v.norm(), 0);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(stepped_lin.raw[c], static_cast<int>(std::lround(out.v[c] * 1e4))) << c;
    EXPECT_EQ(stepped_ang.raw[c], static_cast<int>(std::lround(out.v[3 + c] * 1e4))) << c;
  }
  // Period between ticks: one set per tick (timestamps of consecutive linear frames).
  std::printf("vmnav-fw at 100 Hz: %zu frames, stepped at tick %d\n", got.size(), stepped_tick);
}

// ENOBUFS injected into vmnav-fw's port (vcan itself never returns it): the ticks whose first
// frame would block are dropped whole, never retried, counted; the counter shows the gap.
TEST(VmnavFw, WouldBlockTicksAreDroppedNotRetried) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort listen(clock);
  std::string msg;
  ASSERT_EQ(listen.open(kIface, msg), CanOpenResult::Ok) << msg;
  FwProcess fw({"--can", kIface, "--rate", "100", "--ticks", "30", "--inject-enobufs", "10:3", "--send-budget-us",
                "1000000"},
               temp_path("enobufs") + ".log");
  std::vector<Rx> got;
  while (fw.running()) collect(listen, clock, clock.now() + 50 * kMs, got);
  collect(listen, clock, clock.now() + 100 * kMs, got);
  ASSERT_EQ(WEXITSTATUS(fw.wait()), 0) << fw.log();
  // 30 ticks + the stop tick, minus ticks 10, 11, 12 (each loses its first frame and stops).
  ASSERT_EQ(got.size(), static_cast<std::size_t>(3 * (31 - 3))) << fw.log();
  std::vector<int> counters;
  for (std::size_t k = 0; k < got.size(); k += 3) counters.push_back(got[k].frame.data[1]);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(counters[k], k);
  EXPECT_EQ(counters[10], 13);  // 10, 11, 12 never reached the bus
  const std::string log = fw.log();
  EXPECT_NE(log.find("would-block 3"), std::string::npos) << log;
  EXPECT_NE(log.find("send would block"), std::string::npos) << log;
}

// candump (can-utils) captures a run; python3-canmatrix decodes the log with the DBC; the
// raw values equal the firmware decoder's.
TEST(VmnavFw, CandumpCaptureDecodesWithCanmatrix) {
  REQUIRE_VCAN();
  // Under scripts/vcan_run.sh the tools are promised too (scripts/deps.sh installs them): a
  // skip inside this one ctest entry would pass unseen.
  const bool required = std::getenv("VMNAV_REQUIRE_VCAN") != nullptr;
  if (run_shell("command -v candump >/dev/null 2>&1") != 0) {
    if (required) FAIL() << "candump (can-utils) not installed";
    GTEST_SKIP() << "candump (can-utils) not installed";
  }
  if (run_shell("/usr/bin/python3 -c 'import canmatrix' >/dev/null 2>&1") != 0) {
    if (required) FAIL() << "python3-canmatrix not importable by /usr/bin/python3 (apt-get install python3-canmatrix)";
    GTEST_SKIP() << "python3-canmatrix not importable by /usr/bin/python3 (apt-get install python3-canmatrix)";
  }
  const std::string log = temp_path("candump") + ".log";
  const std::string decoded = temp_path("canmatrix") + ".txt";
  const pid_t dump = fork();
  if (dump == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    execlp("candump", "candump", "-L", "vcan0,120:7F0", static_cast<char*>(nullptr));  // ids 0x120..0x12F
    _exit(127);
  }
  // Sync: a marker frame (id 0x12F, not in the DBC) until candump has logged one, so the
  // capture provably covers the whole run.
  {
    RawCan marker;
    const std::uint8_t m[1] = {0xA5};
    bool seen = false;
    for (int k = 0; k < 200 && !seen; ++k) {
      marker.send(0x12F, m, 1);
      usleep(50000);
      std::ifstream in(log);
      std::string l;
      while (std::getline(in, l))
        if (l.find(" 12F#") != std::string::npos) seen = true;
    }
    ASSERT_TRUE(seen) << "candump did not start";
  }
  // A generous send budget: on a loaded machine no tick is dropped for lateness.
  FwProcess fw({"--can", kIface, "--rate", "100", "--ticks", "40", "--send-budget-us", "1000000", "--quiet"},
               temp_path("fw2") + ".log");
  fw.wait();
  usleep(200000);
  kill(dump, SIGINT);
  waitpid(dump, nullptr, 0);
  ASSERT_EQ(run_shell("/usr/bin/python3 " VMNAV_HAL_TEST_DIR "/dbc_decode_candump.py " VMNAV_DBC_FILE " " + log +
                      " > " + decoded),
            0);
  std::ifstream logf(log), dec(decoded);
  std::string raw_line, dec_line;
  int frames = 0;
  while (std::getline(logf, raw_line)) {
    if (raw_line.find(" 12F#") != std::string::npos) continue;  // the sync marker
    ASSERT_TRUE(std::getline(dec, dec_line)) << "canmatrix decoded fewer frames than candump captured";
    // Our decoder on the same bytes.
    std::istringstream ls(raw_line);
    std::string ts, iface, body;
    ls >> ts >> iface >> body;
    const auto hash = body.find('#');
    CanFrame f;
    f.id = static_cast<std::uint32_t>(std::stoul(body.substr(0, hash), nullptr, 16));
    const std::string hex = body.substr(hash + 1);
    f.length = static_cast<std::uint8_t>(hex.size() / 2);
    for (int b = 0; b < f.length; ++b) f.data[b] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * b, 2), nullptr, 16));
    std::map<std::string, long> sig;
    std::istringstream ds(dec_line);
    std::string id_hex, kv;
    ds >> id_hex;
    EXPECT_EQ(std::stoul(id_hex, nullptr, 16), f.id);
    while (ds >> kv) sig[kv.substr(0, kv.find('='))] = std::stol(kv.substr(kv.find('=') + 1));
    if (f.id == wire::kDefaultStatusId) {
      wire::StatusFrame st;
      ASSERT_EQ(wire::decode_status_frame(f, f.id, st), wire::DecodeResult::Ok);
      EXPECT_EQ(sig.at("ST_CRC"), f.data[0]);
      EXPECT_EQ(sig.at("ST_COUNTER"), st.counter);
      EXPECT_EQ(sig.at("NAV_STATE"), st.state);
      EXPECT_EQ(sig.at("OUTPUT_GUARD"), st.guard);
      EXPECT_EQ(sig.at("FAULT"), st.fault);
      EXPECT_EQ(sig.at("INTEREST_SET"), st.interest_set);
      EXPECT_EQ(sig.at("VISIBLE_COUNT"), st.visible_count);
      EXPECT_EQ(sig.at("OVERRUN_COUNT"), st.overrun_count);
    } else {
      wire::VectorFrame v;
      ASSERT_EQ(wire::decode_vector_frame(f, f.id, v), wire::DecodeResult::Ok);
      const bool lin = f.id == wire::kDefaultLinearId;
      EXPECT_EQ(sig.at(lin ? "LIN_COUNTER" : "ANG_COUNTER"), v.counter);
      const char* n[3] = {lin ? "VX" : "WX", lin ? "VY" : "WY", lin ? "VZ" : "WZ"};
      for (int c = 0; c < 3; ++c) EXPECT_EQ(sig.at(n[c]), v.raw[c]);
    }
    ++frames;
  }
  EXPECT_EQ(frames, 3 * 41) << fw.log();
  std::printf("candump captured %d frames; canmatrix decoded them all with hal/can/vmnav.dbc\n", frames);
}

namespace {

/// The simulator side of the closed loop: receives the commands through the reference
/// receiver, moves the simulated robot, sends the next camera frame (SITL style: the
/// simulation advances one camera period per command that answers its frame).
struct BusSimResult {
  NavState state{NavState::Unloaded};
  int ticks{0};
  double err_m{0}, err_deg{0};
  wire::ReceiverCounters rx;
  bool timed_out{false};
  std::uint64_t command_hash{1469598103934665603ull};  // FNV-1a of every applied command's bits
  int prediction_datagrams{0};   ///< handover: received, one per answered frame
  int tracks_started{0};         ///< handover: tracks the simulated tracker started from them
  int labels_found{0};           ///< labelled tracker: later labels tied to a scene point
  int restarts{0};               ///< labelled tracker: restarts done (restart_at_tick, or asked)
  int view_requests{0};          ///< view request datagrams received (vmnav-fw --memory)
  int view_requested_at{-1};     ///< the camera tick of the first one
};

/// A tracker that knows no ids (sim::Tracker::set_handover): it follows psi_0's points and
/// those vmnav-fw's prediction datagrams (--predictions) point it to.
struct BusHandover {
  linux_impl::UnixPredictionReceiver* predictions{nullptr};  ///< bound at vmnav-fw's --predictions
  double radius_px{3};
  double loss_rate{0};
  /// vmnav-fw --memory: the tracker's first view, sent before anything else. The tracker then
  /// names its points by the plan's labels, not by the scene's ids: keypoint k of the view is
  /// k, and a later label is the scene point it finds nearest (within radius_px) where that
  /// label is first predicted, as a real tracker searching at the prediction would.
  const memory::KeypointList* view{nullptr};
  const sim::Pose* goal_pose{nullptr};  ///< the final error is measured to it (else the last key pose)
  /// With a view: at this camera tick the tracker restarts (a crash, a reset): it forgets its
  /// tracks and labels, sends the view it has then, and follows that view's points from there.
  int restart_at_tick{-1};
  /// With a view: at this camera tick the tracker loses every track (its labels gone: it
  /// reports no point), and restarts as above only when vmnav-fw asks for a view.
  int lose_tracks_at_tick{-1};
};

/// The labelled tracker's names: plan label <-> scene point id.
struct Labels {
  std::unordered_map<PointId, PointId> label_of, point_of;
  void tie(PointId label, PointId point) {
    label_of[point] = label;
    point_of[label] = point;
  }
};

BusSimResult run_bus_sim(const std::string& sock, int max_ticks, const BusHandover* handover = nullptr) {
  const auto& e = test::exp1();
  const sim::Scenario& sc = e.scenario;
  BusSimResult res;
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  if (port.open(kIface, msg) != CanOpenResult::Ok) throw std::runtime_error(msg);
  UnixFeatureSender sender;
  if (!sender.open(sock, msg)) throw std::runtime_error(msg);
  wire::CommandReceiver rx;
  wire::ReceiverConfig rc;
  rc.deadman_ns = 500 * kMs;  // generous: the simulation, not the bus, sets the pace here
  // Receive times are read times: on a loaded machine this process may be descheduled
  // between the two halves of one command, so the pairing window is generous too.
  rc.pair_window_ns = 500 * kMs;
  rx.configure(rc);
  auto robot = sim::make_robot(sc);
  const auto new_tracker = [&](std::uint64_t seed) {
    auto t = std::make_unique<sim::Tracker>(sc.scene, sc.camera, sc.sim.noise_px,
                                            handover ? handover->loss_rate : sc.sim.loss_rate, seed);
    if (handover != nullptr) t->set_handover(handover->radius_px);
    return t;
  };
  std::unique_ptr<sim::Tracker> tracker = new_tracker(sc.sim.seed);
  auto restart_view = std::make_unique<memory::KeypointList>();
  auto frame = std::make_unique<TrackedFrame>();
  auto predicted = std::make_unique<linux_impl::PredictionDatagram>();
  const auto dt_ns = static_cast<Nanoseconds>(sc.sim.dt * 1e9 + 0.5);
  // The robot starts once the controller's stream (zero, guard no-input) has unlatched the
  // receiver: every answered command is then applied from the first frame on, and the run
  // does not depend on scheduling (it did through the start-up latch: 1102-1106 ticks).
  Labels labels;
  const bool labelled = handover != nullptr && handover->view != nullptr;
  if (labelled) {
    for (Count k = 0; k < handover->view->count; ++k) labels.tie(k, handover->view->points[k].debug_id);
    if (!sender.send_view(*handover->view, 0, 0)) throw std::runtime_error("view datagram not sent");
  }
  const Nanoseconds unlatch_by = clock.now() + (labelled ? 30000 : 5000) * kMs;  // the plan comes first
  while (rx.state() != wire::ReceiverState::Active && clock.now() < unlatch_by) {
    CanFrame f;
    Nanoseconds t;
    if (port.receive(f, t) == CanReceiveResult::Ok) {
      rx.on_frame(f, t);
    } else {
      usleep(100);
    }
  }
  res.timed_out = rx.state() != wire::ReceiverState::Active;
  int fault_run = 0;
  bool view_requested = false;
  for (int k = 0; k < max_ticks && !res.timed_out; ++k) {
    const sim::Pose pose = robot->camera_pose();
    Nanoseconds answer_within = 3000 * kMs;
    if (labelled && k == handover->lose_tracks_at_tick) labels = Labels{};  // it reports nothing from here
    if (labelled && (k == handover->restart_at_tick || view_requested)) {
      view_requested = false;
      // The restart: a new tracker on the view it has now; vmnav-fw plans again from it.
      sim::render_keypoints(sc.scene, sc.camera, pose, sc.camera.max_incidence_deg, sc.memory.query,
                            sc.memory.query.seed + 1, *restart_view);
      labels = Labels{};
      for (Count q = 0; q < restart_view->count; ++q) labels.tie(q, restart_view->points[q].debug_id);
      tracker = new_tracker(sc.sim.seed + 1);
      if (!sender.send_view(*restart_view, static_cast<std::uint32_t>(k + 1), 0))
        throw std::runtime_error("view datagram not sent");
      ++res.restarts;
      answer_within = 30000 * kMs;  // the plan comes before the answer
    }
    tracker->track(pose, *frame);
    if (labelled) {  // by label; a point the tracker follows without one is not reported
      Count n = 0;
      for (Count q = 0; q < frame->count; ++q) {
        const auto it = labels.label_of.find(frame->points[q].id);
        if (it == labels.label_of.end()) continue;
        frame->points[n] = frame->points[q];
        frame->points[n++].id = it->second;
      }
      frame->count = n;
    }
    const Nanoseconds capture_time = static_cast<Nanoseconds>(k) * dt_ns;
    if (!sender.send(*frame, static_cast<std::uint32_t>(k + 1), capture_time))
      throw std::runtime_error("feature datagram not sent");
    // Wait for the tick that stepped this frame (status flag), its command accepted.
    bool answered = false;
    const Nanoseconds give_up = clock.now() + answer_within;
    while (!answered && clock.now() < give_up) {
      CanFrame f;
      Nanoseconds t;
      if (port.receive(f, t) != CanReceiveResult::Ok) {
        usleep(100);
        continue;
      }
      const wire::RxVerdict v = rx.on_frame(f, t);
      if (v == wire::RxVerdict::StatusUpdated && (rx.last_status().flags & wire::kFlagStepped) &&
          rx.last_status().counter == rx.last_counter())
        answered = true;
    }
    if (!answered) {
      res.timed_out = true;
      break;
    }
    // The same step's predictions (sent after its CAN frames): the tracker starts on them.
    if (handover != nullptr) {
      bool got = false;
      while (!got && handover->predictions->receive(*predicted, 3000))
        got = predicted->capture_time == capture_time;  // an older step's are skipped
      if (!got) {
        res.timed_out = true;
        break;
      }
      ++res.prediction_datagrams;
      linux_impl::ViewRequestDatagram request;
      if (handover->predictions->take_view_request(request)) {  // sent before these predictions
        if (res.view_requests++ == 0) res.view_requested_at = k;
        view_requested = labelled;  // the tracker restarts on the view it has next tick
      }
      if (labelled) {  // each label to its scene point; a new one to the point found there
        for (Count q = 0; q < predicted->count; ++q) {
          PredictedPoint& pp = predicted->points[q];
          auto it = labels.point_of.find(pp.id);
          if (it == labels.point_of.end()) {
            int best = -1;
            double best_d = handover->radius_px;
            for (std::size_t i = 0; i < sc.scene.points.size(); ++i) {
              if (labels.label_of.count(sc.scene.points[i].id) != 0) continue;
              const sim::Projection pr = sim::project_point(sc.scene, sc.camera, pose, static_cast<int>(i),
                                                            sc.camera.max_incidence_deg);
              const double d = (pr.xp - Vec2(pp.u, pp.v)).norm();
              if (pr.visible && d <= best_d) best = static_cast<int>(i), best_d = d;
            }
            if (best < 0) {
              pp.id = kInvalidPointId;  // nothing there: the tracker cannot start on it
              continue;
            }
            labels.tie(pp.id, sc.scene.points[static_cast<std::size_t>(best)].id);
            ++res.labels_found;
            it = labels.point_of.find(pp.id);
          }
          pp.id = it->second;
        }
      }
      res.tracks_started +=
          tracker->acquire(pose, Predictions{predicted->points, predicted->count, predicted->dropped});
    }
    res.ticks = k + 1;
    res.state = static_cast<NavState>(rx.last_status().state);
    const Vec6 v = rx.update(clock.now());
    const auto* bytes = reinterpret_cast<const unsigned char*>(v.data());
    for (std::size_t b = 0; b < sizeof(v[0]) * 6; ++b) res.command_hash = (res.command_hash ^ bytes[b]) * 1099511628211ull;
    if (res.state == NavState::Converged) break;
    fault_run = res.state == NavState::Fault ? fault_run + 1 : 0;
    if (fault_run >= sc.sim.fault_stop_ticks) break;
    robot->step(v, sc.sim.dt);
  }
  sender.send_end_of_stream(0);
  const sim::Pose& goal = handover != nullptr && handover->goal_pose != nullptr ? *handover->goal_pose : sc.key_poses.back();
  const sim::Pose rel = sim::relative(goal, robot->camera_pose());
  res.err_m = rel.t.norm();
  res.err_deg = sim::log_so3(rel.R).norm() * 180 / M_PI;
  res.rx = rx.counters();
  return res;
}

}  // namespace

// Experiment 1 with the controller and the simulator in two processes, the velocity over
// vcan0 through the reference receiver, the tracked points over a UNIX socket: converges
// with the in-process bounds.
TEST(VmnavFw, ClosedLoopExp1OverTheBusConverges) {
  REQUIRE_VCAN();
  const std::string sock = temp_path("loop") + ".sock";
  unlink(sock.c_str());
  // A generous send budget and no overrun-streak fault: on a loaded machine (or under
  // qemu-aarch64 in user-mode Linux, 3-10 ms a step at 200 Hz) ticks overrun, and a dropped
  // answer or a stop would stall this lockstep loop; the deadline drop and the overrun streak
  // are tested on their own (WouldBlockAndPastDeadline..., NavigationTask.AnOverrunStreak...).
  FwProcess fw({"--can", kIface, "--path", exp1_path_file(), "--features", "unix:" + sock, "--rate", "200",
                "--input-timeout-ticks", "1000", "--send-budget-us", "2000000", "--overrun-streak", "0",
                "--quiet"},
               temp_path("loop") + ".log");
  ASSERT_TRUE(wait_for_file(sock, 5000)) << fw.log();
  const auto& sc = test::exp1().scenario;
  const BusSimResult r = run_bus_sim(sock, sc.sim.max_iterations);
  for (int k = 0; k < 100 && fw.running(); ++k) usleep(20000);  // ends on end-of-stream
  const int status = fw.wait();
  std::printf("exp1 over vcan0: %s after %d camera ticks, %.3g m, %.3g deg; receiver: accepted %u, lost %u, "
              "stale halves %u, bad crc %u\n",
              to_string(r.state), r.ticks, r.err_m, r.err_deg, r.rx.accepted, r.rx.lost, r.rx.stale_halves,
              r.rx.bad_crc);
  // Exact figures: equal for two firmware builds (native, aarch64) that step bit-identically
  // (tests/cross/aarch64_vcan.sh compares them).
  std::printf("exp1 closed loop exact: ticks %d, commands %016llx, error %a m %a deg\n", r.ticks,
              static_cast<unsigned long long>(r.command_hash), r.err_m, r.err_deg);
  EXPECT_FALSE(r.timed_out) << fw.log();
  EXPECT_EQ(r.state, NavState::Converged) << fw.log();
  EXPECT_LT(r.err_m, 1e-3);
  EXPECT_LT(r.err_deg, 0.1);
  EXPECT_EQ(r.rx.bad_crc, 0u);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << fw.log();
}

// The robot's whole data flow in three parts: vmnav-fw; the bus and the robot; and a tracker that
// knows no ids. The tracker follows psi_0's points and starts new tracks where vmnav-fw's
// prediction datagrams say (--predictions). It loses 1 % of its points a frame, so without the
// predictions the interest set is lost (tests/sim/test_sim_handover.cpp, in-process).
TEST(VmnavFw, ClosedLoopExp1WithATrackerThatKnowsNoIdsConverges) {
  REQUIRE_VCAN();
  const std::string sock = temp_path("handover") + ".sock";
  const std::string tracker_sock = temp_path("handover-tracker") + ".sock";
  unlink(sock.c_str());
  linux_impl::UnixPredictionReceiver predictions;
  std::string msg;
  ASSERT_TRUE(predictions.open(tracker_sock, msg)) << msg;
  FwProcess fw({"--can", kIface, "--path", exp1_path_file(), "--features", "unix:" + sock, "--predictions",
                "unix:" + tracker_sock, "--rate", "200", "--input-timeout-ticks", "1000", "--send-budget-us",
                "2000000", "--overrun-streak", "0", "--quiet"},
               temp_path("handover") + ".log");
  ASSERT_TRUE(wait_for_file(sock, 5000)) << fw.log();
  BusHandover handover;
  handover.predictions = &predictions;
  handover.loss_rate = 0.01;
  const BusSimResult r = run_bus_sim(sock, test::exp1().scenario.sim.max_iterations, &handover);
  for (int k = 0; k < 100 && fw.running(); ++k) usleep(20000);
  const int status = fw.wait();
  std::printf("exp1 over vcan0, tracker without ids (1 %% lost a frame): %s after %d camera ticks, %.3g m, "
              "%.3g deg; %d prediction datagrams, %d tracks started from them\n",
              to_string(r.state), r.ticks, r.err_m, r.err_deg, r.prediction_datagrams, r.tracks_started);
  EXPECT_FALSE(r.timed_out) << fw.log();
  EXPECT_EQ(r.state, NavState::Converged) << fw.log();
  EXPECT_LT(r.err_m, 1e-3);
  EXPECT_LT(r.err_deg, 0.1);
  EXPECT_EQ(r.prediction_datagrams, r.ticks);
  EXPECT_GT(r.tracks_started, 100);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << fw.log();
  const std::string log = fw.log();
  EXPECT_NE(log.find("predictions: " + std::to_string(r.ticks) + " published, 0 without a listener, 0 queue full"),
            std::string::npos)
      << log;
}

namespace {

/// One run of exp1 from the visual memory over vcan0 (vmnav-fw --memory and the labelled,
/// handover tracker losing 1 % of its points a frame), and what vmnav-fw printed.
struct MemoryLoop {
  BusSimResult r;
  int status{-1};
  std::string log;
  Count view_count{0};
};

MemoryLoop run_memory_loop(const std::string& tag, int restart_at_tick, int lose_tracks_at_tick = -1) {
  MemoryLoop out;
  const auto& sc = test::exp1().scenario;
  const sim::BuiltMemory bm = sim::build_memory(sc);
  const std::string memory_file = temp_path(tag) + ".vmm";
  const std::string params_file = temp_path(tag) + ".params";
  sim::save_memory_file(*bm.memory, memory_file);
  std::string msg;
  if (!save_navigator_params_file(params_file, sc.nav, msg)) throw std::runtime_error(msg);
  auto view = std::make_unique<memory::KeypointList>();
  sim::render_keypoints(sc.scene, sc.camera, sc.initial_pose, sc.camera.max_incidence_deg, sc.memory.query,
                        sc.memory.query.seed, *view);
  out.view_count = view->count;
  const std::string sock = temp_path(tag) + ".sock";
  const std::string tracker_sock = temp_path(tag + "-tracker") + ".sock";
  unlink(sock.c_str());
  linux_impl::UnixPredictionReceiver predictions;
  if (!predictions.open(tracker_sock, msg)) throw std::runtime_error(msg);
  FwProcess fw({"--can", kIface, "--memory", memory_file, "--goal", std::to_string(bm.goal_node), "--params",
                params_file, "--features", "unix:" + sock, "--predictions", "unix:" + tracker_sock, "--rate", "200",
                "--input-timeout-ticks", "1000", "--send-budget-us", "2000000", "--overrun-streak", "0",
                "--view-timeout-ms", "30000", "--quiet"},
               temp_path(tag) + ".log");
  if (!wait_for_file(sock, 5000)) throw std::runtime_error("vmnav-fw did not bind " + sock + ": " + fw.log());
  BusHandover handover;
  handover.predictions = &predictions;
  handover.loss_rate = 0.01;
  handover.view = view.get();
  handover.goal_pose = &bm.poses[static_cast<std::size_t>(bm.goal_node)];
  handover.restart_at_tick = restart_at_tick;
  handover.lose_tracks_at_tick = lose_tracks_at_tick;
  out.r = run_bus_sim(sock, sc.sim.max_iterations, &handover);
  for (int k = 0; k < 100 && fw.running(); ++k) usleep(20000);
  out.status = fw.wait();
  out.log = fw.log();
  std::remove(memory_file.c_str());
  std::remove(params_file.c_str());
  return out;
}

// The line of `log` that starts with `prefix` (empty if none).
std::string line_of(const std::string& log, const std::string& prefix) {
  const auto at = log.find(prefix);
  return at == std::string::npos ? std::string() : log.substr(at, log.find('\n', at) + 1 - at);
}

// One restart of the tracker, one re-plan, then the goal reached < 1 mm and a clean exit.
void expect_one_replan_then_converged(const MemoryLoop& m, const std::string& replanned) {
  EXPECT_EQ(m.r.restarts, 1);
  EXPECT_FALSE(replanned.empty()) << m.log;
  EXPECT_FALSE(m.r.timed_out) << m.log;
  EXPECT_EQ(m.r.state, NavState::Converged) << m.log;
  EXPECT_LT(m.r.err_m, 1e-3);
  EXPECT_LT(m.r.err_deg, 0.1);
  EXPECT_TRUE(WIFEXITED(m.status) && WEXITSTATUS(m.status) == 0) << m.log;
}

}  // namespace

// The paper's whole robot side over the bus: vmnav-fw boots from the visual memory (--memory),
// localizing the tracker's first view and planning to the goal, then navigates with a tracker
// that knows neither the scene's ids nor any but its first view's keypoints: it names points by
// the plan's labels and starts new tracks where the prediction datagrams say.
TEST(VmnavFw, ClosedLoopExp1FromTheMemoryWithALabelledTrackerConverges) {
  REQUIRE_VCAN();
  const MemoryLoop m = run_memory_loop("memory", -1);
  const BusSimResult& r = m.r;
  std::printf("%s", line_of(m.log, "[vmnav-fw] planned").c_str());
  std::printf("exp1 from the memory over vcan0, labelled tracker (1 %% lost a frame): %s after %d camera ticks, "
              "%.3g m, %.3g deg to the goal image; %d prediction datagrams, %d tracks started, %d later labels "
              "found\n",
              to_string(r.state), r.ticks, r.err_m, r.err_deg, r.prediction_datagrams, r.tracks_started,
              r.labels_found);
  EXPECT_NE(m.log.find("[vmnav-fw] planned: view of " + std::to_string(m.view_count) + " keypoints"),
            std::string::npos) << m.log;
  EXPECT_FALSE(r.timed_out) << m.log;
  EXPECT_EQ(r.state, NavState::Converged) << m.log;
  EXPECT_LT(r.err_m, 1e-3);
  EXPECT_LT(r.err_deg, 0.1);
  EXPECT_EQ(r.prediction_datagrams, r.ticks);
  EXPECT_GT(r.tracks_started, 100);
  EXPECT_GE(r.labels_found, 50);  // 79 measured: the later images' points, found from the predictions
  EXPECT_TRUE(WIFEXITED(m.status) && WEXITSTATUS(m.status) == 0) << m.log;
}

// The same, and the tracker restarts at camera tick 400 (halfway): it sends the view it has
// then, vmnav-fw stops, localizes that view and plans again from there, and the run goes on
// with the restarted tracker's labels.
TEST(VmnavFw, ClosedLoopExp1FromTheMemorySurvivesATrackerRestart) {
  REQUIRE_VCAN();
  const MemoryLoop m = run_memory_loop("restart", 400);
  const BusSimResult& r = m.r;
  const std::string replanned = line_of(m.log, "[vmnav-fw] re-planned");
  std::printf("%s", replanned.c_str());
  std::printf("exp1 from the memory over vcan0, tracker restarted at tick 400: %s after %d camera ticks, %.3g m, "
              "%.3g deg to the goal image; %d tracks started, %d later labels found\n",
              to_string(r.state), r.ticks, r.err_m, r.err_deg, r.tracks_started, r.labels_found);
  expect_one_replan_then_converged(m, replanned);
}

// The same, and at camera tick 400 the tracker loses every track and reports nothing: the
// interest set is lost (latched after lost_ticks_to_fault steps), the robot stops, and vmnav-fw
// asks the tracker for a view (a view request datagram). The tracker restarts on the view it has
// then; vmnav-fw localizes it, plans again, and the run goes on to the goal.
TEST(VmnavFw, ClosedLoopExp1FromTheMemoryAsksForAViewWhenTheSetIsLost) {
  REQUIRE_VCAN();
  const MemoryLoop m = run_memory_loop("asked", -1, 400);
  const BusSimResult& r = m.r;
  const std::string replanned = line_of(m.log, "[vmnav-fw] re-planned");
  std::printf("%s", replanned.c_str());
  std::printf("exp1 from the memory over vcan0, every track lost at tick 400: view requested at tick %d (%d "
              "requests), %s after %d camera ticks, %.3g m, %.3g deg to the goal image; %d tracks started\n",
              r.view_requested_at, r.view_requests, to_string(r.state), r.ticks, r.err_m, r.err_deg,
              r.tracks_started);
  const int lost = test::exp1().scenario.nav.lost_ticks_to_fault;
  EXPECT_EQ(r.view_requested_at, 400 + lost - 1);  // the step that latched SetLost
  EXPECT_EQ(r.view_requests, 1);
  expect_one_replan_then_converged(m, replanned);
  EXPECT_NE(m.log.find("; 1 view requests sent"), std::string::npos) << m.log;
}

namespace {

/// Starts vmnav-fw holding the command of exp1's initial frame (long input timeout).
std::unique_ptr<FwProcess> start_holding_fw(const std::string& tag, UnixFeatureSender& sender,
                                            std::vector<std::string> extra = {}) {
  const std::string sock = temp_path(tag) + ".sock";
  // No overrun-streak fault: these tests are about the bus and the receiver, and on a loaded
  // machine (qemu-aarch64 in user-mode Linux, with other jobs on both cores) the emulated
  // firmware's ticks can overrun for seconds; the streak's fault then held the robot still and
  // the test waited for motion in vain (seen once in a fresh-machine run). The supervision has
  // its own tests (executive, navigation task).
  std::vector<std::string> args = {"--can", kIface, "--path", exp1_path_file(), "--features", "unix:" + sock,
                                   "--rate", "100", "--input-timeout-ticks", "100000", "--overrun-streak", "0"};
  args.insert(args.end(), extra.begin(), extra.end());
  unlink(sock.c_str());
  auto fw = std::make_unique<FwProcess>(args, temp_path(tag) + ".log");
  if (!wait_for_file(sock, 5000)) {
    ADD_FAILURE() << "vmnav-fw did not bind " << sock;
    return fw;
  }
  std::string msg;
  if (!sender.open(sock, msg)) {
    ADD_FAILURE() << msg;
    return fw;
  }
  auto robot = sim::make_robot(test::exp1().scenario);
  auto frame = std::make_unique<TrackedFrame>(exp1_frame_at(robot->camera_pose()));
  usleep(50000);
  if (!sender.send(*frame, 1, 0)) ADD_FAILURE() << "feature datagram not sent";
  return fw;
}

/// Pumps the bus into the receiver for `duration`; returns the update times and outputs.
struct Sample {
  Nanoseconds t;
  bool zero;
};
std::vector<Sample> pump(SocketCanPort& port, MonotonicClock& clock, wire::CommandReceiver& rx,
                         Nanoseconds duration, std::vector<Rx>* fw_frames = nullptr) {
  std::vector<Sample> out;
  const Nanoseconds end = clock.now() + duration;
  while (clock.now() < end) {
    CanFrame f;
    Nanoseconds t;
    while (port.receive(f, t) == CanReceiveResult::Ok) {
      rx.on_frame(f, t);
      if (fw_frames != nullptr && is_fw_frame(f)) fw_frames->push_back({f, t});
    }
    const Nanoseconds now = clock.now();
    out.push_back({now, rx.update(now).isZero(0)});
    usleep(1000);
  }
  return out;
}

/// Pumps until the receiver applies a non-zero command (the controller answered the initial
/// frame), at most `timeout`: a loaded machine may take a while for the first step.
bool wait_for_motion(SocketCanPort& port, MonotonicClock& clock, wire::CommandReceiver& rx, Nanoseconds timeout) {
  const Nanoseconds end = clock.now() + timeout;
  while (clock.now() < end) {
    pump(port, clock, rx, 20 * kMs);
    if (rx.state() == wire::ReceiverState::Active && !rx.update(clock.now()).isZero(0)) return true;
  }
  return false;
}

}  // namespace

// The controller killed mid-run: the receiver's deadman zeroes the velocity T after the
// last valid command (at most one firmware tick before the kill) and stays latched.
TEST(VmnavFw, KilledControllerTripsTheDeadman) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  wire::CommandReceiver rx;
  wire::ReceiverConfig rc;
  rc.deadman_ns = 100 * kMs;
  ASSERT_EQ(rx.configure(rc), wire::WireStatus::Ok);
  UnixFeatureSender sender;
  auto fw = start_holding_fw("kill", sender);
  ASSERT_TRUE(wait_for_motion(port, clock, rx, 10000 * kMs)) << fw->log();
  // A slow first step may already have tripped it once (qemu-aarch64 translating the
  // navigator's code: > 100 ms): count the kill's trip only.
  const std::uint32_t trips_before = rx.counters().deadman_trips;
  const Nanoseconds t_kill = clock.now();
  fw->signal(SIGKILL);
  fw->wait();
  const std::vector<Sample> s = pump(port, clock, rx, 400 * kMs);
  std::size_t first_zero = s.size();
  for (std::size_t k = 0; k < s.size(); ++k)
    if (s[k].zero) {
      first_zero = k;
      break;
    }
  ASSERT_LT(first_zero, s.size()) << "the deadman never fired";
  ASSERT_GT(first_zero, 0u);
  for (std::size_t k = first_zero; k < s.size(); ++k) EXPECT_TRUE(s[k].zero) << "not latched";
  EXPECT_EQ(rx.state(), wire::ReceiverState::Latched);
  EXPECT_EQ(rx.counters().deadman_trips, trips_before + 1);
  // Deterministic part: zero at the first update later than last accept + T. (When the
  // last command was read relative to the kill depends on scheduling: frames queued before
  // the kill may be read after it on a loaded machine, so that is printed, not asserted.)
  const Nanoseconds last = rx.last_accept_ns();
  EXPECT_GT(s[first_zero].t - last, rc.deadman_ns);
  EXPECT_LE(s[first_zero - 1].t - last, rc.deadman_ns);
  std::printf("deadman: last command %.1f ms before the kill, zero %.1f ms after the kill (T = 100 ms, tick 10 ms)\n",
              static_cast<double>(t_kill - last) / 1e6, static_cast<double>(s[first_zero].t - t_kill) / 1e6);
}

// A second sender on the bus: frames with a bad CRC and validly sealed frames with replayed
// (old) counters and another velocity. The receiver rejects and counts them and keeps
// applying the controller's stream.
TEST(VmnavFw, SecondSenderWithBadCrcAndReplayedCountersIsRejected) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  wire::CommandReceiver rx;
  wire::ReceiverConfig rc;
  rc.deadman_ns = 1000 * kMs;  // this test is about rejection: a stalled controller must not trip it
  ASSERT_EQ(rx.configure(rc), wire::WireStatus::Ok);
  UnixFeatureSender sender;
  auto fw = start_holding_fw("intruder", sender);
  ASSERT_TRUE(wait_for_motion(port, clock, rx, 10000 * kMs)) << fw->log();
  pump(port, clock, rx, 100 * kMs);
  const Vec6 genuine = rx.update(clock.now());
  RawCan intruder;
  const int n = 20;
  for (int k = 0; k < n; ++k) {
    // Replay: an old counter (30 behind the stream) with a different velocity, valid CRC.
    wire::TickFrames forged;
    wire::StatusReport r;
    ASSERT_EQ(wire::encode_tick(wire::WireConfig{}, Vec6::Constant(1.0), r,
                                static_cast<std::uint8_t>(rx.last_counter() - 30), wire::OutputGuard::None, forged),
              wire::WireStatus::Ok);
    intruder.send(forged.linear);
    intruder.send(forged.angular);
    // Corrupted: a genuine-looking frame with one flipped bit.
    CanFrame bad = forged.linear;
    bad.data[4] ^= 0x04;
    intruder.send(bad);
    std::vector<Sample> s = pump(port, clock, rx, 15 * kMs);
    for (const Sample& x : s) EXPECT_FALSE(x.zero);
    EXPECT_NEAR(rx.update(clock.now())[0], genuine[0], 1e-12) << "a forged command was applied";
  }
  pump(port, clock, rx, 100 * kMs);
  const wire::ReceiverCounters& c = rx.counters();
  std::printf("intruder: bad crc %u, out of order %u, duplicates %u, stale halves %u, accepted %u\n", c.bad_crc,
              c.out_of_order, c.duplicates, c.stale_halves, c.accepted);
  EXPECT_EQ(c.bad_crc, static_cast<std::uint32_t>(n));
  // Each replayed pair is rejected as out of order, or (interleaved with the controller's
  // frames) dropped as a stale half: either way never applied, always counted.
  EXPECT_GE(c.out_of_order + c.stale_halves, static_cast<std::uint32_t>(n));
  EXPECT_EQ(rx.state(), wire::ReceiverState::Active);
  for (int c2 = 0; c2 < 6; ++c2) EXPECT_NEAR(rx.update(clock.now())[c2], genuine[c2], 1e-12);
}

// Bus-off error frames mid-run: the controller stops sending (its port refuses while
// bus-off), the receiver's deadman stops the robot; after the restart frame the stream and
// the robot resume.
TEST(VmnavFw, BusOffMidRunSilencesTheControllerUntilRestart) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  wire::CommandReceiver rx;
  ASSERT_EQ(rx.configure(wire::ReceiverConfig{}), wire::WireStatus::Ok);
  UnixFeatureSender sender;
  auto fw = start_holding_fw("busoff", sender);
  ASSERT_TRUE(wait_for_motion(port, clock, rx, 10000 * kMs)) << fw->log();
  RawCan raw;
  std::uint8_t d[8] = {};
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, d, 8));
  std::vector<Rx> during;
  pump(port, clock, rx, 400 * kMs, &during);  // 40 ticks of the controller
  EXPECT_LE(during.size(), 6u) << "the controller kept sending while bus-off";  // <= 2 in-flight ticks
  EXPECT_EQ(rx.state(), wire::ReceiverState::Latched);
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, 8));
  std::vector<Rx> after;
  pump(port, clock, rx, 400 * kMs, &after);
  // 40 ticks at 100 Hz in 400 ms on an idle machine; only "the stream is back" is asserted
  // (a loaded 2-core machine may run the controller late).
  EXPECT_GE(after.size(), 3u) << fw->log();
  EXPECT_EQ(rx.state(), wire::ReceiverState::Active);
  EXPECT_GE(rx.counters().deadman_trips, 1u);
  ASSERT_TRUE(fw->running()) << fw->log();
  fw->signal(SIGTERM);
  fw->wait();
  const std::string log = fw->log();
  EXPECT_NE(log.find("bus bus-off"), std::string::npos) << log;
  EXPECT_NE(log.find("send bus off"), std::string::npos) << log;
  EXPECT_NE(log.find("rejected bus-off"), std::string::npos) << log;
}

// Other nodes' traffic must not hide the bus state: vmnav-fw reads only error frames (its
// socket has no data filter), so a bus-off frame that follows a flood of data frames is seen
// at once. With every data frame queued, the flood filled its receive queue (the firmware
// drains 64 frames a tick) and the kernel dropped the bus-off frame: the port stayed
// error-active and went on sending.
TEST(VmnavFw, BusOffBehindAFloodOfDataFramesIsSeen) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  wire::CommandReceiver rx;
  ASSERT_EQ(rx.configure(wire::ReceiverConfig{}), wire::WireStatus::Ok);
  UnixFeatureSender sender;
  auto fw = start_holding_fw("flood", sender);
  ASSERT_TRUE(wait_for_motion(port, clock, rx, 10000 * kMs)) << fw->log();
  RawCan raw;
  std::uint8_t d[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  int sent = 0;
  for (int k = 0; k < 20000 && sent < 3000; ++k) {  // a queue full for a moment: retry
    if (raw.send(0x300, d, 8)) ++sent;
    else usleep(50);
  }
  ASSERT_EQ(sent, 3000);
  std::uint8_t e[8] = {};
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, e, 8));
  usleep(300000);  // 30 ticks of the controller
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_RESTARTED, e, 8));
  usleep(100000);
  ASSERT_TRUE(fw->running()) << fw->log();
  fw->signal(SIGTERM);
  fw->wait();
  const std::string log = fw->log();
  EXPECT_NE(log.find("bus bus-off"), std::string::npos) << log;
  EXPECT_NE(log.find("dropped by the kernel 0,"), std::string::npos) << log;
  EXPECT_NE(log.find(", received 0,"), std::string::npos) << "the firmware received data frames: " << log;
}

// The interface set down mid-run: the controller survives, reports it, and resumes when the
// interface comes back; the receiver latches and recovers.
TEST(VmnavFw, InterfaceDownMidRunIsReportedAndRecovered) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  UnixFeatureSender sender;
  auto fw = start_holding_fw("down", sender);
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  wire::CommandReceiver rx;
  ASSERT_EQ(rx.configure(wire::ReceiverConfig{}), wire::WireStatus::Ok);
  ASSERT_TRUE(wait_for_motion(port, clock, rx, 10000 * kMs)) << fw->log();
  std::vector<Rx> before;
  pump(port, clock, rx, 100 * kMs, &before);
  ASSERT_FALSE(before.empty());
  const std::uint8_t counter_before = before.back().frame.data[1];
  ASSERT_EQ(run_shell("ip link set vcan0 down"), 0);
  usleep(300000);
  ASSERT_EQ(run_shell("ip link set vcan0 up"), 0);
  // The listener's socket saw ENETDOWN once; it keeps working after the interface is up.
  CanFrame f;
  Nanoseconds t;
  port.receive(f, t);
  std::vector<Rx> after;
  pump(port, clock, rx, 500 * kMs, &after);
  // 40 ticks at 100 Hz in 400 ms on an idle machine; only "the stream is back" is asserted
  // (a loaded 2-core machine may run the controller late).
  EXPECT_GE(after.size(), 3u) << fw->log();
  EXPECT_EQ(rx.state(), wire::ReceiverState::Active);
  EXPECT_GE(rx.counters().deadman_trips, 1u);
  ASSERT_FALSE(after.empty());
  // The ticks run while the interface was down (~30 at 100 Hz) never reached the bus: the
  // largest counter step between consecutive linear frames (frames queued before the down
  // may come first).
  int gap = 0;
  std::uint8_t previous = counter_before;
  for (const Rx& r : after) {
    if (r.frame.id != wire::kDefaultLinearId) continue;
    gap = std::max(gap, static_cast<int>(static_cast<std::uint8_t>(r.frame.data[1] - previous)));
    previous = r.frame.data[1];
  }
  EXPECT_GE(gap, 10) << "counter gap over the down time";
  ASSERT_TRUE(fw->running()) << fw->log();
  const std::string log = fw->stop_cleanly();
  EXPECT_NE(log.find("bus down"), std::string::npos) << log;
  EXPECT_NE(log.find("send down"), std::string::npos) << log;
}

// Sends a frame, waiting while the firmware's socket queue is full (EAGAIN): a firmware under
// emulation (aarch64 under qemu) on a loaded machine reads late, and the tests that send on a
// timer are about what it does with the frames, not how fast it reads them (CI at f927e85
// failed here once, with Monte Carlo runs beside it). False on any other error, or after 2 s.
bool send_when_room(UnixFeatureSender& sender, const TrackedFrame& frame, std::uint32_t seq,
                    Nanoseconds capture) {
  for (int attempt = 0; attempt < 400; ++attempt) {
    errno = 0;
    if (sender.send(frame, seq, capture)) return true;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return false;
    const timespec pause{0, 5 * 1000 * 1000};
    nanosleep(&pause, nullptr);
  }
  return false;
}

// The operator's re-arm over the bus: the camera sees nothing for lost_ticks_to_fault frames,
// SetLost latches and holds while the view is back; a command frame (repeated, as a sender
// would, plus a corrupted copy) lifts it in place, and after the resume rule the controller
// moves again. The exit summary counts the command once, the repeats and the bad frame.
TEST(VmnavFw, ARearmCommandFrameLiftsALatchedSetLost) {
  REQUIRE_VCAN();
  MonotonicClock clock;
  SocketCanPort port(clock);
  std::string msg;
  ASSERT_EQ(port.open(kIface, msg), CanOpenResult::Ok) << msg;
  UnixFeatureSender sender;
  auto fw = start_holding_fw("rearm", sender);
  auto robot = sim::make_robot(test::exp1().scenario);
  const TrackedFrame good = exp1_frame_at(robot->camera_pose());
  std::uint32_t seq = 2;
  Nanoseconds capture = 0;
  wire::StatusFrame last{};
  bool have_status = false;
  bool moving = false;
  std::vector<int> faults_seen;
  // One frame (a live camera: every one differs a little), then 20 ms of the bus.
  auto step = [&](bool empty) {
    auto f = std::make_unique<TrackedFrame>(good);
    for (Count i = 0; i < f->count; ++i) f->points[i].xp.x() += 1e-4 * static_cast<double>(seq % 7);
    if (empty) f->count = 0;
    capture += 20 * kMs;
    EXPECT_TRUE(send_when_room(sender, *f, seq++, capture));
    std::vector<Rx> rx;
    collect(port, clock, clock.now() + 20 * kMs, rx);
    for (const Rx& r : rx) {
      wire::VectorFrame v;
      if (wire::decode_vector_frame(r.frame, wire::kDefaultLinearId, v) == wire::DecodeResult::Ok)
        moving = v.raw[0] != 0 || v.raw[1] != 0 || v.raw[2] != 0;
      wire::StatusFrame s;
      if (wire::decode_status_frame(r.frame, wire::kDefaultStatusId, s) != wire::DecodeResult::Ok) continue;
      last = s;
      have_status = true;
      if (faults_seen.empty() || faults_seen.back() != s.fault) faults_seen.push_back(s.fault);
    }
  };
  auto fault_is = [&](FaultReason r) { return have_status && last.fault == static_cast<int>(r); };
  // Up to 10 s for each phase: a loaded machine (user-mode Linux) may step late.
  for (int k = 0; k < 500 && !(fault_is(FaultReason::None) && moving); ++k) step(false);
  ASSERT_TRUE(fault_is(FaultReason::None) && moving) << fw->log();
  for (int k = 0; k < 500 && !fault_is(FaultReason::SetLost); ++k) step(true);
  ASSERT_TRUE(fault_is(FaultReason::SetLost)) << fw->log();
  for (int k = 0; k < 25; ++k) step(false);  // the view is back: still latched
  ASSERT_TRUE(fault_is(FaultReason::SetLost)) << fw->log();
  EXPECT_FALSE(moving);
  RawCan operator_node;
  CanFrame rearm;
  ASSERT_EQ(wire::encode_command_frame(wire::kDefaultCommandId, 1, wire::OperatorCommand::Rearm, rearm),
            wire::WireStatus::Ok);
  CanFrame corrupted = rearm;
  corrupted.data[1] ^= 0x10;
  ASSERT_TRUE(operator_node.send(corrupted));
  ASSERT_TRUE(operator_node.send(rearm));
  // The repeats as docs/wire-format.md writes the frame, with can-utils (a dependency of these
  // tests: scripts/deps.sh).
  for (int k = 0; k < 2; ++k) ASSERT_EQ(run_shell("cansend vcan0 123#ED01010000000000"), 0);
  faults_seen.clear();
  for (int k = 0; k < 500 && !(fault_is(FaultReason::None) && moving); ++k) step(false);
  EXPECT_TRUE(fault_is(FaultReason::None) && moving) << fw->log();
  // SetLost, then the resume rule, then motion: never straight from the latch to motion.
  ASSERT_GE(faults_seen.size(), 2u);
  EXPECT_EQ(faults_seen.back(), static_cast<int>(FaultReason::None));
  EXPECT_EQ(faults_seen[faults_seen.size() - 2], static_cast<int>(FaultReason::Resuming));
  const std::string log = fw->stop_cleanly();
  EXPECT_NE(log.find("operator command rearm (counter 1)"), std::string::npos) << log;
  EXPECT_NE(log.find("operator command frame refused (bad crc)"), std::string::npos) << log;
  EXPECT_NE(log.find("commands: 1 accepted, 2 repeats dropped, 1 invalid"), std::string::npos) << log;
  EXPECT_NE(log.find("1 re-arms (0 with nothing to lift)"), std::string::npos) << log;
}
