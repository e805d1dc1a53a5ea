// The command line that starts vmnav-fw in the tests that launch it as a process.
// VMNAV_FW_CMD (words separated by spaces, e.g. "qemu-aarch64 build/aarch64/bin/vmnav-fw")
// overrides the build's VMNAV_FW_BIN: the same tests then run a cross-compiled firmware
// under an emulator (tests/cross/aarch64.cmake). qemu-user runs the guest in the forked
// process itself, so the pid the tests signal and wait for is the firmware's.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace vmnav::test {

inline std::vector<std::string> fw_command() {
  std::vector<std::string> words;
  const char* cmd = std::getenv("VMNAV_FW_CMD");
  if (cmd != nullptr) {
    std::istringstream in(cmd);
    for (std::string w; in >> w;) words.push_back(w);
  }
  if (words.empty()) words.push_back(VMNAV_FW_BIN);
  return words;
}

/// Replaces the (forked) process by vmnav-fw with `args`; returns only on failure.
inline void exec_fw(const std::vector<std::string>& args) {
  std::vector<std::string> words = fw_command();
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  execvp(argv[0], argv.data());  // PATH lookup: VMNAV_FW_CMD may name the emulator only
}

}  // namespace vmnav::test
