#pragma once
// The two processes of a SocketCAN run (freefloat-fw and freefloat-sim) and the launcher behind
// `freefloat run --bus IFNAME`. Host code.
//
// Lockstep: the firmware's SYNC is the clock. The simulator advances exactly one cycle per SYNC and
// then sends the TPDOs; the firmware waits for every frame due in the cycle before it computes, so
// a run is deterministic whatever the machine's speed. The simulator reads the bus through one
// socket and hands each frame to the emulators' own endpoints in that order, so that every node
// sees the same frame order (and each SYNC at the same point) as on the in-process virtual bus.
// Real time: the firmware sends SYNC at absolute 1 ms deadlines and computes with what has arrived
// by its compute slot; the simulator still advances one cycle per SYNC, so it keeps wall time.
#include <string>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/fw_process.hpp"

namespace ff::tools {

struct CanProcessOptions {
  description::Mode mode = description::Mode::kTorque;
  description::VelocityDrive drive = description::VelocityDrive::kIdeal;
  std::string interface_name = "vcan0";  // one per bus of the layout, comma-separated
  std::string bus_file;       // a bus layout replacing the scenario's (passed to both processes)
  std::string out_dir;        // simulator: log.csv, skeleton.csv, summary.json (the launcher: also telemetry)
  std::string candump;        // every frame sent and received, candump -L format
  bool force = false;         // overwrite a run already in out_dir
  bool realtime = false;      // the launcher: freefloat-fw --realtime
  int timeout_s = 20;         // no frame for this long (wall time): stop with an error
  int ready_fd = -1;          // simulator: write "ready\n" here once its socket is open
};

// Both return the process exit code (exit_code.hpp) and print errors to stderr.
// freefloat-fw from a scenario: the controller configured from it (`options.duration_s` 0: the
// scenario's duration), on SocketCAN (fw_process.hpp).
int run_firmware_process(const description::Scenario& scenario, description::Mode mode, description::VelocityDrive drive,
                         const FirmwareRunOptions& options);
int run_simulator_process(const description::Scenario& scenario, const CanProcessOptions& options);

// The SocketCAN interfaces of a run on `layout`, comma-separated, one per bus: `bus` "socketcan"
// takes each bus's `interface` from the layout; else `bus` lists them ("vcan0" for a one-bus
// layout). False with `error` naming what does not match.
bool socketcan_interfaces(const description::BusLayout& layout, const std::string& bus, std::string& out,
                          std::string& error);

// Starts freefloat-sim, waits until it is listening, starts freefloat-fw, waits for both.
// `exe_dir` holds the two executables.
int launch_can_run(const std::string& exe_dir, const std::string& scenario_path, const CanProcessOptions& options);

}  // namespace ff::tools
