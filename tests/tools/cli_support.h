// Helpers of the command-line tests (cli_test, fault_test, sweep_test): run
// the `selene` binary as a user runs it, and read what it wrote.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include "support.h"

namespace selene_test {

// Built with ThreadSanitizer: the real-time end-to-end tests still run, so
// TSan checks every thread of a whole `selene` process, but a build 5-15x
// slower cannot keep their wall-clock pace (the loop skips cycles, a peer
// sends less often); what they assert about distance driven in that time
// is checked by the Release suite, and their waits are longer.
#if defined(__SANITIZE_THREAD__)
inline constexpr bool kPaceChecked = false;
inline constexpr int kWaitScale = 3;
#else
inline constexpr bool kPaceChecked = true;
inline constexpr int kWaitScale = 1;
#endif

struct Result {
  int code = -1;  // exit status; -1 when selene did not exit (a signal)
  std::string output;
};

// A shell command line; its stdout (redirect stderr in the line to have it).
inline Result Run(const std::string& command_line) {
  Result r;
  FILE* pipe = popen(command_line.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// `selene ARGS`; stdout and stderr together, or stdout alone (stderr carries
// the log).
inline Result Selene(const std::string& args, bool stdout_only = false) {
  return Run(selene_test::SeleneBinary() + " " + args + (stdout_only ? " 2>/dev/null" : " 2>&1"));
}

// TempDir(NAME): support.h (one folder per process and test).

inline nlohmann::json ReadJson(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace selene_test
