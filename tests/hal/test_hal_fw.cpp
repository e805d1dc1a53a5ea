// vmnav-fw as a program, on any host (--can null: frames encoded, not sent): --help, usage
// and input errors with their exit codes, a run with statistics at exit, SIGUSR1 statistics,
// SIGTERM stop. VMNAV_FW_CMD runs another build of it (fw_command.hpp: under an emulator).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fw_command.hpp"

namespace {

struct FwRun {
  int status{0};
  std::string output;
};

/// Runs vmnav-fw with args; if signals is non-empty, sends them (after delay_ms each) and waits.
FwRun run_fw(const std::vector<std::string>& args, const std::vector<int>& signals = {}, int delay_ms = 300) {
  const std::string log = "/tmp/vmnav-fw-cli-" + std::to_string(getpid()) + ".log";
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    vmnav::test::exec_fw(args);
    _exit(127);
  }
  for (int s : signals) {
    usleep(static_cast<useconds_t>(delay_ms) * 1000);
    kill(pid, s);
  }
  FwRun r;
  waitpid(pid, &r.status, 0);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  std::remove(log.c_str());
  return r;
}

int exit_code(const FwRun& r) { return WIFEXITED(r.status) ? WEXITSTATUS(r.status) : -1; }

}  // namespace

TEST(VmnavFwCli, HelpDocumentsEveryOption) {
  const FwRun r = run_fw({"--help"});
  EXPECT_EQ(exit_code(r), 0);
  for (const char* opt : {"--can", "--path", "--features", "--predictions", "--input-timeout-ticks", "--overrun-streak", "--rate", "--ticks",
                          "--send-budget-us", "--rt-priority", "--mlock", "--watchdog-ms", "--linear-id",
                          "--angular-id", "--status-id", "--command-id", "--max-linear", "--max-angular", "--inject-enobufs",
                          "--quiet", "SIGUSR1", "Exit status"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
}

TEST(VmnavFwCli, UsageAndInputErrorsHaveTheirExitCodes) {
  EXPECT_EQ(exit_code(run_fw({})), 1);                                     // --can missing
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--bogus"})), 1);
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--linear-id", "0x122"})), 1);  // equals the status id
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--max-linear", "5"})), 1);  // beyond 3.2767
  const FwRun bad_path = run_fw({"--can", "null", "--path", "/nonexistent.path"});
  EXPECT_EQ(exit_code(bad_path), 2);
  EXPECT_NE(bad_path.output.find("cannot open"), std::string::npos) << bad_path.output;
  const FwRun bad_features = run_fw({"--can", "null", "--features", "repeat:/nonexistent"});
  EXPECT_EQ(exit_code(bad_features), 4);
  // A prediction sink that is not none or unix: is a usage error; one that cannot be opened (a
  // path longer than sun_path) is exit 4, with the reason.
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--predictions", "tcp:1234", "--ticks", "1"})), 1);
  const FwRun bad_predictions =
      run_fw({"--can", "null", "--predictions", "unix:/tmp/" + std::string(200, 'p'), "--ticks", "1"});
  EXPECT_EQ(exit_code(bad_predictions), 4);
  EXPECT_NE(bad_predictions.output.find("vmnav-fw: --predictions: socket path"), std::string::npos)
      << bad_predictions.output;
  const FwRun no_can = run_fw({"--can", "nosuchcan0", "--ticks", "1"});
  EXPECT_EQ(exit_code(no_can), 3) << no_can.output;
  // --memory: with --goal, from a tracker's socket, not with --path; --goal, --params and
  // --view-request-every only with it. A file that is not a memory is exit 2, with the loader's reason.
  const std::string sock = "unix:/tmp/vmnav-usage-" + std::to_string(getpid()) + ".sock";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--can", "null", "--memory", "/x.vmm", "--features", sock},
        {"--can", "null", "--memory", "/x.vmm", "--goal", "1"},
        {"--can", "null", "--memory", "/x.vmm", "--goal", "1", "--features", sock, "--path", "/x.path"},
        {"--can", "null", "--goal", "1"},
        {"--can", "null", "--params", "/x.params"},
        {"--can", "null", "--memory", "/x.vmm", "--goal", "99999", "--features", sock},
        {"--can", "null", "--memory", "/x.vmm", "--goal", "1", "--features", sock, "--view-timeout-ms", "0"},
        {"--can", "null", "--memory", "/x.vmm", "--goal", "1", "--features", sock, "--view-request-every", "-1"},
        {"--can", "null", "--view-request-every", "5"}}) {
    const FwRun r = run_fw(args);
    EXPECT_EQ(exit_code(r), 1) << r.output;
  }
  EXPECT_NE(run_fw({"--can", "null", "--view-request-every", "0"}).output.find("--view-request-every without --memory"),
            std::string::npos);
  const FwRun no_memory = run_fw({"--can", "null", "--memory", "/nonexistent.vmm", "--goal", "1", "--features", sock});
  EXPECT_EQ(exit_code(no_memory), 2);
  EXPECT_NE(no_memory.output.find("/nonexistent.vmm: cannot open"), std::string::npos) << no_memory.output;
  const FwRun not_memory = run_fw({"--can", "null", "--memory", "/proc/self/cmdline", "--goal", "1", "--features", sock});
  EXPECT_EQ(exit_code(not_memory), 2);
  EXPECT_NE(not_memory.output.find("not a valid memory file"), std::string::npos) << not_memory.output;
}

TEST(VmnavFwCli, TheCommandIdIsCheckedAndShownOrTurnedOff) {
  for (const char* bad : {"0x122", "0x120", "0x800", "-1", "on"}) {
    const FwRun r = run_fw({"--can", "null", "--ticks", "1", "--command-id", bad});
    EXPECT_EQ(exit_code(r), 1) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--command-id"), std::string::npos) << r.output;
  }
  const FwRun on = run_fw({"--can", "null", "--ticks", "1", "--rate", "1000"});
  EXPECT_EQ(exit_code(on), 0) << on.output;
  EXPECT_NE(on.output.find("operator commands on 0x123"), std::string::npos) << on.output;
  EXPECT_NE(on.output.find("commands: 0 accepted, 0 repeats dropped, 0 invalid"), std::string::npos) << on.output;
  const FwRun moved = run_fw({"--can", "null", "--ticks", "1", "--rate", "1000", "--command-id", "0x7F0"});
  EXPECT_NE(moved.output.find("operator commands on 0x7F0"), std::string::npos) << moved.output;
  const FwRun off = run_fw({"--can", "null", "--ticks", "1", "--rate", "1000", "--command-id", "off"});
  EXPECT_EQ(exit_code(off), 0) << off.output;
  EXPECT_NE(off.output.find("operator commands off"), std::string::npos) << off.output;
  EXPECT_EQ(off.output.find("commands: "), std::string::npos) << off.output;
  // Off, its id is free for the status frame.
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--ticks", "1", "--command-id", "off", "--status-id", "0x123"})), 0);
  EXPECT_EQ(exit_code(run_fw({"--can", "null", "--ticks", "1", "--status-id", "0x123"})), 1);
}

TEST(VmnavFwCli, RunPrintsStatisticsAtExit) {
  const FwRun r = run_fw({"--can", "null", "--rate", "500", "--ticks", "50"});
  EXPECT_EQ(exit_code(r), 0) << r.output;
  EXPECT_NE(r.output.find("tick statistics: 50 ticks at period 2000.0 us"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("histogram"), std::string::npos);
  EXPECT_NE(r.output.find("clock: 0 failed reads"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("output guard no input"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sent 153"), std::string::npos) << r.output;  // 51 ticks x 3 frames
  // The last zero tick went out, and every zero the guard sent is counted under its reason.
  EXPECT_NE(r.output.find("stop tick sent (attempt 1)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("output: 51 ticks, 51 complete, 0 cut short; 51 sent as zero by the guard "
                          "(non-finite 0, out-of-range 0, no-input 50, stopped 1)"),
            std::string::npos)
      << r.output;
}

TEST(VmnavFwCli, Sigusr1PrintsStatisticsAndSigtermStops) {
  const FwRun r = run_fw({"--can", "null", "--rate", "200", "--watchdog-ms", "2000"}, {SIGUSR1, SIGTERM});
  EXPECT_EQ(exit_code(r), 0) << r.output;
  EXPECT_NE(r.output.find("stopped: stop requested"), std::string::npos) << r.output;
  // Once for SIGUSR1, once at exit.
  const auto first = r.output.find("tick statistics:");
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tick statistics:", first + 1), std::string::npos) << r.output;
}

// Counts and durations are decimal: strtoul(.., 0) read "010" as octal 8 and "0x10" as 16.
// The start line reports what was read.
TEST(VmnavFwCli, CountsAreDecimalNotOctalOrHex) {
  const FwRun r = run_fw({"--can", "null", "--rate", "1000", "--ticks", "010", "--input-timeout-ticks", "010",
                          "--overrun-streak", "09", "--watchdog-ms", "0100", "--linear-id", "0100"});
  EXPECT_EQ(exit_code(r), 0) << r.output;
  EXPECT_NE(r.output.find("tick statistics: 10 ticks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("input timeout 10 ticks, overrun streak 9,"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("watchdog 100 ms"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ids 0x064 0x121 0x122"), std::string::npos) << r.output;  // decimal 100
  for (const char* opt : {"--ticks", "--input-timeout-ticks", "--overrun-streak", "--watchdog-ms", "--rt-priority"}) {
    const FwRun hex = run_fw({"--can", "null", "--rate", "1000", "--ticks", "3", opt, "0x10"});
    EXPECT_EQ(exit_code(hex), 1) << opt << ": " << hex.output;
    EXPECT_NE(hex.output.find(std::string(opt) + ": "), std::string::npos) << hex.output;
  }
  // CAN ids keep 0x hex.
  const FwRun id = run_fw({"--can", "null", "--ticks", "1", "--rate", "1000", "--status-id", "0x7FF"});
  EXPECT_EQ(exit_code(id), 0) << id.output;
  EXPECT_NE(id.output.find("ids 0x120 0x121 0x7FF"), std::string::npos) << id.output;
}

// strtoul accepts a sign ("-18446744073709551615" wraps to 1), leading blanks and "+5".
TEST(VmnavFwCli, SignedBlankOrMalformedCountsAreUsageErrors) {
  const std::vector<std::vector<std::string>> bad = {
      {"--ticks", "+5"},
      {"--ticks", "-18446744073709551615"},
      {"--ticks", " 5"},
      {"--ticks", ""},
      {"--ticks", "5x"},
      {"--ticks", "4294967296"},
      {"--overrun-streak", "-0"},
      {"--input-timeout-ticks", "+1"},
      {"--watchdog-ms", "-1"},
      {"--rt-priority", "+10"},
      {"--linear-id", "-0x100"},
      {"--angular-id", "0x"},
      {"--status-id", "+0x100"},
      {"--inject-enobufs", "-0:3"},
      {"--inject-enobufs", "1:+3"},
      {"--inject-enobufs", "1:"},
  };
  for (const auto& opt : bad) {
    std::vector<std::string> args = {"--can", "null", "--rate", "1000", "--ticks", "2"};
    args.insert(args.end(), opt.begin(), opt.end());
    const FwRun r = run_fw(args);
    EXPECT_EQ(exit_code(r), 1) << opt[0] << " '" << opt[1] << "': " << r.output;
    EXPECT_NE(r.output.find(opt[0] + ": "), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("tick statistics"), std::string::npos) << r.output;  // nothing ran
  }
}

// nan / inf / 1e16 passed the "< 0" check, then the cast to int64 nanoseconds was undefined.
TEST(VmnavFwCli, SendBudgetMustBeFiniteAndBounded) {
  for (const char* us : {"nan", "inf", "-inf", "1e16", "10000001", "-1", "0.0001", "1e-400", "0x10", "1e400"}) {
    const FwRun r = run_fw({"--can", "null", "--rate", "1000", "--ticks", "2", "--send-budget-us", us});
    EXPECT_EQ(exit_code(r), 1) << us << ": " << r.output;
    EXPECT_NE(r.output.find("--send-budget-us: "), std::string::npos) << us << ": " << r.output;
  }
  const FwRun max = run_fw({"--can", "null", "--rate", "1000", "--ticks", "2", "--send-budget-us", "10000000"});
  EXPECT_EQ(exit_code(max), 0) << max.output;
  EXPECT_NE(max.output.find("send budget 10000000000 ns"), std::string::npos) << max.output;
  const FwRun def = run_fw({"--can", "null", "--rate", "1000", "--ticks", "2", "--send-budget-us", "0"});
  EXPECT_EQ(exit_code(def), 0) << def.output;
  EXPECT_NE(def.output.find("send budget 1000000 ns"), std::string::npos) << def.output;  // one period
}

// --rate 1e-10 passed "> 0", llround(1e19) overflowed, the executive refused "invalid period"
// after 0 ticks, and the program exited 0.
TEST(VmnavFwCli, RateOutsideItsRangeIsAUsageError) {
  for (const char* hz : {"1e-10", "0.0009", "0", "-25", "100001", "nan", "inf", "0x19", " 25", "25Hz"}) {
    // SIGTERM: a slow rate that is (wrongly) accepted would sleep ~1000 s before its tick.
    const FwRun r = run_fw({"--can", "null", "--ticks", "1", "--rate", hz}, {SIGTERM}, 200);
    EXPECT_EQ(exit_code(r), 1) << hz << ": " << r.output;
    EXPECT_NE(r.output.find("--rate: "), std::string::npos) << hz << ": " << r.output;
    EXPECT_EQ(r.output.find("tick statistics"), std::string::npos) << r.output;
  }
  const FwRun fast = run_fw({"--can", "null", "--ticks", "3", "--rate", "1e5"});
  EXPECT_EQ(exit_code(fast), 0) << fast.output;
  EXPECT_NE(fast.output.find("period 10000 ns"), std::string::npos) << fast.output;
}

TEST(VmnavFwCli, RealLimitsRejectNonDecimalText) {
  for (const char* v : {"nan", "inf", "0x1p0", "+1", " 1"}) {
    for (const char* opt : {"--max-linear", "--max-angular"}) {
      const FwRun r = run_fw({"--can", "null", "--ticks", "1", opt, v});
      EXPECT_EQ(exit_code(r), 1) << opt << " " << v << ": " << r.output;
      EXPECT_NE(r.output.find(std::string(opt) + ": "), std::string::npos) << r.output;
    }
  }
}

TEST(VmnavFwCli, HelpDocumentsTheExitStatusAndRanges) {
  const FwRun r = run_fw({"--help"});
  EXPECT_EQ(exit_code(r), 0);
  EXPECT_NE(r.output.find("5 clock / watchdog"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0.001..100000"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0..10000000"), std::string::npos) << r.output;
}

// A watchdog not longer than one period would kill a healthy process on its first tick.
TEST(VmnavFwCli, AWatchdogNotLongerThanAPeriodIsAUsageError) {
  const FwRun r = run_fw({"--can", "null", "--rate", "25", "--ticks", "2", "--watchdog-ms", "40"});
  EXPECT_EQ(exit_code(r), 1) << r.output;
  EXPECT_NE(r.output.find("--watchdog-ms 40 is not longer than one period"), std::string::npos) << r.output;
  const FwRun ok = run_fw({"--can", "null", "--rate", "25", "--ticks", "2", "--watchdog-ms", "1000"});
  EXPECT_EQ(exit_code(ok), 0) << ok.output;
}
