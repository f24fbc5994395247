#pragma once
// The summary of one run: what summary.json holds (summary_json.hpp writes it), filled by every
// transport (the direct run, the virtual bus, the two SocketCAN processes). Plain data with no
// dependency on the scenario description or the simulator, so that freefloat-fw's build without
// the host tools (FF_BUILD_FW_APP) can fill and write its fault-protection part.
#include <string>
#include <vector>

namespace ff::tools {

struct RunSummary {
  std::string scenario, mode, drive, bus;
  bool faults_injected = false;  // the scenario injects faults (its `faults:` list is not empty)
  int joints = 0;
  double duration = 0.0, path_duration = 0.0;
  double max_position_error = 0.0;         // max eP_norm over the motion (t <= t_f), m
  double position_error_at_tf = 0.0;       // eP_norm at t_f, m
  double position_error_at_end = 0.0;      // eP_norm at the end, m
  double max_orientation_error = 0.0;      // max eO_norm, rad
  double base_rotation = 0.0;              // angle between the initial and final base attitude, rad
  std::vector<double> max_abs_torque;      // per joint, N·m
  std::vector<double> max_abs_velocity;    // per joint, rad/s
  double linear_momentum_drift = 0.0;      // max ‖P(t) − P(0)‖, N·s
  double angular_momentum_drift = 0.0;     // max ‖L(t) − L(0)‖, N·m·s
  double wall_time = 0.0;                  // s
  double real_time_factor = 0.0;           // simulated / wall time
  unsigned long long frames = 0, outer_steps = 0, measurement_missing = 0, write_failures = 0;
  // CAN runs only (virtual bus): start-up and the in-cycle timeline, from the bus model.
  double startup_ms = 0.0;            // from the first NMT command to Operation Enabled of every drive
  unsigned long long warmup_cycles = 0;  // SYNC cycles at rest until every measurement had arrived
  double bus_load = 0.0;              // wire time / run time over the cyclic part
  double max_last_tpdo_us = 0.0;      // latest end of a node's frame after SYNC, from SYNC start
  double max_last_rpdo_us = 0.0;      // latest end of an RPDO, from SYNC start
  double compute_budget_us = 0.0;     // modelled firmware time between the last TPDO and the RPDOs
  unsigned long long can_frames = 0, sdo_transfers = 0, tpdo_missing = 0, command_saturated = 0;
  std::string candump;                // path of the run's candump -L log, if written (bus 0's)
  // Per bus of the layout (virtual-bus runs): its bit rates, load and in-cycle timeline. The fields
  // above are over every bus: the highest load, the latest frame, the sum of the frames.
  struct BusStats {
    std::string name;
    bool fd = false;
    unsigned long bit_rate = 0, data_bit_rate = 0;
    double load = 0.0, max_last_tpdo_us = 0.0, max_last_rpdo_us = 0.0;
    unsigned long long frames = 0;
    std::string candump;
  };
  std::vector<BusStats> buses;
  // The name of the bus of each fault source (joint 0..N-1, navigation N), and of bus b at
  // kBusSourceBase + b, as the layout names them; empty: one unnamed bus.
  std::vector<std::string> node_bus;
  std::vector<std::string> bus_names;
  // Fault protection, from the executive's telemetry records and fault log.
  std::string final_mode = "nominal";
  unsigned long long telemetry_records = 0;  // one per frame
  unsigned long long telemetry_gaps = 0;     // sequence numbers that did not follow the previous one
  unsigned long long fault_events = 0;       // events in the fault log (faults and mode changes)
  unsigned long long fault_events_lost = 0;  // events that left the ring before they were read
  long long degraded_frame = -1, safe_hold_frame = -1, disabled_frame = -1;  // first frame of each mode
  unsigned long long commands_clamped = 0, drive_requests = 0, drive_request_failures = 0;
  struct Detection {
    std::string fault;
    int source = -1;          // joint 0..N-1, node N (navigation), 64 + b: bus b, -1: none
    long long frame = -1;     // first frame it was present in
    double time = 0.0;        // s after frame 0
    double latency_ms = -1.0; // from the first injected fault's start, if the scenario has one
  };
  std::vector<Detection> detections;  // first occurrence of each fault, in order
  std::string events;                 // path of events.csv, if written
  // Commands, from the controller's command log (the scenario's path is command 0).
  unsigned long long commands_accepted = 0, commands_refused = 0, commands_completed = 0, commands_dropped = 0;
  unsigned long long command_events = 0, command_events_lost = 0;
};

}  // namespace ff::tools
