#pragma once
// Shared by the vcan suites: read a file whole, run one of the project's programs and keep its
// output.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../support/run_program.hpp"

namespace ff::vcan_test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs `exe args` with stderr folded into `output`; the exit code, or -1 if it did not exit.
inline int run_program(const std::string& exe, const std::string& args, std::string& output) {
  const ff::test::ProgramOutcome o = ff::test::run_program(exe + " " + args);
  output += o.output;
  return o.exit_code;
}

}  // namespace ff::vcan_test
