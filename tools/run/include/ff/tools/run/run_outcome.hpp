#pragma once
// How a run ended, from its summary: the final safety mode, the first fault the protection
// detected (its frame, its source and the bus), and the exit code that goes with it. Every
// transport's summary line, summary.json and exit status say it the same way.
#include <string>

#include "ff/tools/run/run_summary.hpp"

namespace ff::tools {

// The run ended in safe hold or disabled: the fault protection stopped tracking.
[[nodiscard]] bool ended_in_protection(const RunSummary& s);

// "joint 3" (source 2 of a 3-joint robot), "navigation" (source N), "bus 1" (source
// kBusSourceBase + 1), "" (none: the controller's own fault, such as a run of slips).
[[nodiscard]] std::string source_name(int source, int joints);

// The bus a fault source is on, as the summary names it: "can1 (virtual)" on a layout's bus,
// else the transport ("virtual", "vcan0").
[[nodiscard]] std::string bus_of_source(const RunSummary& s, int source);

// One line: "ended nominal", or e.g. "ended disabled (safe hold at frame 12, disabled at frame
// 1012); first fault tpdo_missing at frame 1 (0.001 s), joint 3, bus can0 (virtual)".
[[nodiscard]] std::string describe_outcome(const RunSummary& s);

// kExitEndedInProtection if the run ended in safe hold or disabled without an injected fault,
// else kExitOk: a run with injected faults reports its outcome and has done what it was for.
[[nodiscard]] int outcome_exit_code(const RunSummary& s);

}  // namespace ff::tools
