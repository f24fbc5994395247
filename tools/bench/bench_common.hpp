#pragma once

// Shared by the benchmark programs: the project's robots and scenarios, loaded from the source tree
// exactly as the CLI loads them, and (fixed_measurement.hpp) a fixed, healthy measurement for the
// executive. Host code.
//
// Callgrind client requests when valgrind's header is there; no-ops otherwise.
#ifdef FF_HAVE_CALLGRIND
#include <valgrind/callgrind.h>
#else
#define RUNNING_ON_VALGRIND 0
#define CALLGRIND_TOGGLE_COLLECT
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_DUMP_STATS_AT(label) (void)(label)
#endif

#include <cstdio>
#include <cstdlib>
#include <string>

#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/scenario.hpp"
#include "fixed_measurement.hpp"

namespace ff::bench {

[[noreturn]] inline void die(const std::string& message) {
  std::fprintf(stderr, "freefloat bench: %s\n", message.c_str());
  std::fflush(stdout);
  std::exit(2);
}

inline std::string source_path(const std::string& relative) { return std::string(FF_SOURCE_DIR) + "/" + relative; }

// The scenario of each joint count: the paper robot (N = 3) and the 7-joint arm on its satellite (N = 7).
inline const char* scenario_file(int n) { return n == 3 ? "sim/scenarios/paper.yaml" : "sim/scenarios/arm7_reach.yaml"; }

inline description::Scenario load_scenario_or_die(const std::string& path) {
  description::Scenario s;
  std::string error;
  if (!description::load_scenario(path, s, error)) die(error);
  return s;
}

template <int N>
model::ModelParams<N> model_params_or_die(const description::RobotDescription& robot) {
  model::ModelParams<N> p;
  std::string error;
  if (!description::to_model_params<N>(robot, p, error)) die(error);
  return p;
}

}  // namespace ff::bench
