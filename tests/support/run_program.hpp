#pragma once
// Runs a command line of the tests (a freefloat executable and its arguments) through the shell,
// with its stderr folded into its stdout: what it printed, and its exit code (-1 if it did not
// exit, e.g. killed by a signal).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace ff::test {

struct ProgramOutcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

inline ProgramOutcome run_program(const std::string& command_line) {
  const std::string cmd = command_line + " 2>&1";
  ProgramOutcome out;
  std::FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out.output += buf.data();
  const int status = pclose(pipe);
  out.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace ff::test
