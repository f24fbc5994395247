#pragma once
// Runs a scenario in one process: the firmware's executive and the simulator in lockstep through
// the in-process HAL port, one 1 ms minor frame at a time. Host code.
#include <optional>
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/run_summary.hpp"

namespace ff::tools {

// How the firmware reaches the plant: the in-process port without a bus (the reference), the
// in-process virtual CAN bus with the CANopen master and the drive emulators, or SocketCAN.
enum class Bus { kDirect, kVirtual };
const char* to_string(Bus b);

struct RunOptions {
  Bus bus = Bus::kDirect;
  std::optional<description::Mode> mode;                    // overrides the scenario's mode
  std::optional<description::VelocityDrive> velocity_drive; // overrides the scenario's drive
  std::string out_dir;   // where log.csv, skeleton.csv and summary.json go; empty: write nothing
  // Only summary.json goes into out_dir (no log.csv, skeleton.csv, candump, telemetry): no row is
  // formatted, and the summary's figures are exactly those of the full run.
  bool summary_only = false;
  bool force = false;    // overwrite a run already in out_dir (else the run is refused, bad input)
  bool progress = false; // show progress on stderr once the run has taken more than a second
  bool keep_series = false;  // keep t and dq of every row in RunResult (for tests)
  double compute_budget_us = 100.0;  // virtual bus: modelled time between the last TPDO and the RPDOs
};

struct RunResult {
  bool ok = false;
  std::string error;
  RunSummary summary;
  std::vector<double> t;                 // keep_series only: time of every log row
  std::vector<std::vector<double>> dq;   // keep_series only: joint velocities of every log row
  std::vector<double> position_error;    // keep_series only: eP_norm of every log row
};

// Runs the scenario. Fails with a message (not an exception) if the robot's joint count is not one
// the firmware was built for or the output cannot be written.
RunResult run_scenario(const description::Scenario& scenario, const RunOptions& options);

}  // namespace ff::tools
