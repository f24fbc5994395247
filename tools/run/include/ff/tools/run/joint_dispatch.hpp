#pragma once
// The one place that turns a run-time joint count into the compile-time N the firmware core is
// built for (FF_JOINT_COUNTS). Host code.
#include <cstddef>
#include <string>
#include <type_traits>

#include "ff/firmware/joint_counts.hpp"

namespace ff::tools {

// Calls f(std::integral_constant<int, N>{}) for the built N equal to `n`; false if there is none.
template <typename F>
bool with_joint_count(std::size_t n, F&& f) {
  bool found = false;
#define FF_DISPATCH(N)                             \
  if (!found && n == static_cast<std::size_t>(N)) { \
    found = true;                                  \
    f(std::integral_constant<int, N>{});           \
  }
  FF_FOR_EACH_JOINT_COUNT(FF_DISPATCH)
#undef FF_DISPATCH
  return found;
}

// "this build supports N = 3, 7 (CMake option FF_JOINT_COUNTS)"
inline std::string supported_joint_counts() {
  std::string built;
#define FF_LIST(N) built += (built.empty() ? "" : ", ") + std::to_string(N);
  FF_FOR_EACH_JOINT_COUNT(FF_LIST)
#undef FF_LIST
  return "this build supports N = " + built + " (CMake option FF_JOINT_COUNTS)";
}

}  // namespace ff::tools
