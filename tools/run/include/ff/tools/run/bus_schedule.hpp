#pragma once
// The frame schedule of one major frame (kSyncCounterOverflow cycles of 1 ms) on the bus, from
// freefloat's CAN profile: every frame with its period and phase, each cycle's load and timeline,
// and how many joints fit. Host code; the numbers are analytic (worst-case or exact stuffing of
// representative payloads), the same model the virtual bus uses.
#include <cstdint>
#include <string>
#include <vector>

#include "ff/hal/canopen/can_timing.hpp"

namespace ff::tools {

struct ScheduleConfig {
  int joints = 3;
  bool velocity_mode = true;       // CSV: RPDO every cycle; CST: RPDO every outer cycle
  bool navigation = true;
  int cycles_per_major = 10;       // SYNC counter overflow: outer period / cycle
  double cycle_us = 1000.0;        // 1 kHz
  std::uint8_t tpdo1_bytes = 6;    // velocity + statusword, every cycle
  std::uint8_t tpdo2_bytes = 6;    // position + torque, once per major frame
  std::uint8_t rpdo_bytes = 4;     // target velocity (CSV) / 2: target torque (CST)
  std::uint8_t sync_bytes = 1;     // SYNC counter
  int heartbeat_period_ms = 100;
  double compute_us = 100.0;       // the firmware's budget between the last TPDO and the first RPDO
  bool fd = false;                 // SYNC and PDOs on CAN FD frames (BRS at the data bit rate); heartbeats classic
  hal::canopen::BusTiming timing;  // bit rates and stuffing model
  // The bus of a layout: which joints (0-based, their TPDO2 phase follows the joint index) at which
  // node-ids, and the navigation node's id. Empty joint_indices: joints 0..joints-1 at node i + 1.
  std::string name;
  std::vector<int> joint_indices;
  std::vector<std::uint8_t> joint_nodes;
  std::uint8_t nav_node = 32;
  // The controller's own CANopen node (firmware/app/bus_node.hpp) on this bus: its four 8-byte
  // TPDOs, each every `telemetry_every` SYNCs from its SYNC start value (3, 4, 5, 6), sent by the
  // controller after compute like the RPDOs, on classic frames; its heartbeat (averaged); and as a
  // budget for the on-board computer's sporadic traffic, one SDO request (before compute, among
  // the nodes' replies) and one SDO reply (also before compute: the controller answers as it reads
  // the request) of 8 bytes in every cycle.
  bool controller = false;
  std::uint8_t controller_node = 40;
  int telemetry_every = 10;
};

struct ScheduledFrame {
  std::string name;
  std::uint32_t cob_id = 0;
  std::uint8_t bytes = 0;
  int every_cycles = 1;  // period in cycles (0: averaged, e.g. heartbeats)
  int cycle = 0;         // the cycle (0-based within the major frame) it is sent in
  bool from_master = false;  // sent by the controller after compute (RPDOs, its node's TPDOs)
  double duration_us = 0.0;
  // Transmissions per major frame this entry stands for in the average load: 1, except for a
  // TPDO whose period does not divide the major frame (listed in every cycle it can fall in, each
  // entry then weighted by its share).
  double weight = 1.0;
};

struct CycleTimeline {
  int cycle = 0;              // 0-based; SYNC counter = cycle + 1
  double busy_us = 0.0;       // bus time of the cycle's frames, one heartbeat included
  double heartbeat_us = 0.0;  // of which the worst-case heartbeat
  double sync_end_us = 0.0;
  double last_tpdo_us = 0.0;  // end of the last frame the drives and the nav node send after SYNC
  double compute_end_us = 0.0;
  double last_rpdo_us = 0.0;  // end of the last RPDO (and of the controller node's frames)
  bool fits = true;           // last_rpdo_us <= cycle_us
};

struct ScheduleReport {
  std::vector<ScheduledFrame> frames;
  std::vector<CycleTimeline> cycles;
  double average_load = 0.0;  // over the major frame, heartbeats averaged in
  double peak_cycle_load = 0.0;  // worst cycle, with a heartbeat
  int max_joints_within_80_percent = 0;  // average load <= 80 % and every cycle fits
};

ScheduleReport analyse_schedule(const ScheduleConfig& config);
// Average load <= 80 % and every cycle's last RPDO within the cycle.
bool within_budget(const ScheduleReport& report);
std::string format_schedule(const ScheduleConfig& config, const ScheduleReport& report);

}  // namespace ff::tools
