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
  for (const char* opt : {"--can", "--path", "--features", "--input-timeout-ticks", "--overrun-streak", "--rate", "--ticks",
                          "--send-budget-us", "--rt-priority", "--mlock", "--watchdog-ms", "--linear-id",
                          "--angular-id", "--status-id", "--max-linear", "--max-angular", "--inject-enobufs",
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
  const FwRun no_can = run_fw({"--can", "nosuchcan0", "--ticks", "1"});
  EXPECT_EQ(exit_code(no_can), 3) << no_can.output;
}

TEST(VmnavFwCli, RunPrintsStatisticsAtExit) {
  const FwRun r = run_fw({"--can", "null", "--rate", "500", "--ticks", "50"});
  EXPECT_EQ(exit_code(r), 0) << r.output;
  EXPECT_NE(r.output.find("tick statistics: 50 ticks at period 2000.0 us"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("histogram"), std::string::npos);
  EXPECT_NE(r.output.find("output guard no input"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sent 153"), std::string::npos) << r.output;  // 51 ticks x 3 frames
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
