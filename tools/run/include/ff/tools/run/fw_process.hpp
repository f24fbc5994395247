#pragma once
// The firmware process of a CAN run on SocketCAN (freefloat-fw --bus IFNAME): the controller
// application on a SocketCAN socket, in lockstep (the firmware's SYNC is the clock; each cycle
// waits for every frame due) or in real time (SYNC at absolute 1 ms deadlines on the hal::rt
// runtime; each cycle computes with what has arrived by its compute slot). It needs only the
// controller's configuration and the model's parameters, not the scenario files: a host converts
// those (from a scenario, or from a stored configuration as a flight computer has it). Host code.
#include <string>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/model/model_params.hpp"
#include "ff/tools/run/exit_code.hpp"

namespace ff::tools {

struct FirmwareRunOptions {
  // The SocketCAN interfaces, one per bus of the configuration's bus assignment, comma-separated
  // ("vcan0" or "vcan0,vcan1,vcan2").
  std::string interface_name = "vcan0";
  std::string label;          // the scenario's name, for the timing summary
  std::string candump;        // every frame sent and received, candump -L format (empty: none); with
                              // several buses bus b > 0 writes FILE-<interface>.log beside it
  std::string telemetry_dir;  // telemetry.csv, events.csv, commands.csv, fault_summary.json (empty: none)
  bool realtime = false;
  int priority = 80;          // real time: SCHED_FIFO priority (0: SCHED_OTHER)
  int cpu = -1;               // real time: CPU (-1: any)
  std::string timing_dir;     // real time: the timing summary.json (empty: printed only)
  double duration_s = 15.0;   // frames to run, in s
  int timeout_s = 20;         // lockstep: no frame for this long (wall time) is an error
  // Lockstep with injected faults: a frame may never come, so each cycle waits a bounded 100 ms
  // (wall time) and the master sees the frame missing; first_fault_s is the earliest fault's start.
  bool faults_injected = false;
  double first_fault_s = -1.0;
  // The scenario's command timeline (empty: none, as from a stored configuration).
  std::vector<app::TimedCommand> timeline;
};

// What the master's socket on bus `bus` receives: the TPDOs, SDO replies, heartbeats and EMCYs of
// the joints on it, the navigation node's frames if it is on it, and, if the controller's own node
// (`node`, node_id != 0) is on it, NMT, the node's SDO requests and its RPDO1 and RPDO2.
std::vector<hal::CanFilter> master_filters(const canopen::BusAssignment& a, int joints, bool navigation,
                                           const app::BusNodeConfig& node, int bus);

// "a,b,c" → {a, b, c}; "" → {}.
std::vector<std::string> split_interfaces(const std::string& list);
// The candump path of bus b: `path` itself for bus 0, else path with "-<interface>" before ".log".
std::string bus_candump_path(const std::string& path, std::size_t bus, const std::string& interface_name);

// Returns an ExitCode and prints errors to stderr.
template <int N>
int run_firmware_can(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config,
                     const FirmwareRunOptions& options);

}  // namespace ff::tools
