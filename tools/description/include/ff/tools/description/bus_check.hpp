#pragma once
// The offline check of a bus layout against its nodes' EDS files, and the master's start-up SDO
// table as a C++ header, so that the firmware needs no EDS or bus-file parsing.
//
// The start-up plan of a node is what the CANopen master (firmware/canopen/master.cpp,
// build_configuration) sends it before NMT start, in order:
//   joint drive: upload 0x1000:00 (compare (value & 0xFFFF) with 0x0192: a CiA 402 device);
//                0x6060:00 = 9 (CSV) or 10 (CST); 0x6076:00 = rated torque; 0x1017:00 = heartbeat;
//                then TPDO1, TPDO2, RPDO1 (CSV: 0x60FF, CST: 0x6071), RPDO2 remapped the CiA 301 way
//                (COB-ID invalid, sub0 = 0, entries, sub0 = n, transmission type, [SYNC start],
//                COB-ID valid), with the mappings of hal/canopen/profile.hpp;
//   navigation node: upload 0x1000:00 (any value), 0x1017:00 = heartbeat.
// Nodes are configured joint 1..N, then the navigation node. The controller's own node (role
// controller, firmware/app/bus_node.hpp) is not configured by the master: it has no plan. After the table the master sends NMT
// start and walks each drive to Operation enabled by SDO (reads of 0x6041:00, writes of 0x6040:00).
// The layout's values enter the plan: node-ids, timeouts.heartbeat_ms (0x1017), outer_ratio (TPDO2's
// transmission type; joint j's TPDO2 SYNC start value is (kTpdo2FirstCounter - 1 + j) mod ratio + 1).
//
// check_bus_layout() reports, each as one line naming the bus, the node and the object:
//   node-ids outside 1..127 or used twice over all buses (the navigation node also uses id + 1),
//   each joint not exactly once, more than one navigation node or controller node, a node without an
//   EDS or whose EDS does not load;
//   the controller node: a telemetry_every outside 1..240, an EDS whose TPDO mappings 0x1A00..0x1A03
//   (DefaultValues) are missing, do not map 8 bytes each, or map objects the EDS lacks or does not
//   allow in a TPDO;
//   per node, against its EDS: an object of the plan (or of the enable walk) that is missing, one
//   the master writes that is not writable or reads that is not readable, a size that differs from
//   the DataType, a value outside LowLimit..HighLimit, an expected 0x1000 that the EDS default does
//   not match; a PDO-mapped object that is missing, not PDO-mappable, not readable (TPDO) or not
//   writable (RPDO), whose mapped length differs from its DataType; a PDO longer than the bus's
//   frame (8 bytes classic, 64 FD).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/joint_io.hpp"
#include "ff/tools/description/bus_layout.hpp"
#include "ff/tools/description/eds.hpp"

namespace ff::description {

// One expedited SDO transfer: size 1..4 downloads `value`; size 0 uploads and compares
// (read & mask) with (value & mask), mask 0 accepting anything.
struct StartupSdo {
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t size = 0;
  std::uint32_t value = 0;
  std::uint32_t mask = 0;
  friend bool operator==(const StartupSdo&, const StartupSdo&) = default;
};

struct PdoPlan {
  std::string name;  // "TPDO1", "RPDO2", ...
  bool transmit = false;
  std::vector<std::uint32_t> entries;  // index << 16 | sub << 8 | bits
};

struct NodePlan {
  BusNode node;
  int bus = -1;
  std::string bus_name;
  bool fd = false;
  std::vector<StartupSdo> steps;  // the start-up table, in the master's order
  std::vector<PdoPlan> pdos;      // what the table maps
  std::vector<StartupSdo> walk;   // objects of the CiA 402 walk after NMT start (joints only)
};

struct StartupOptions {
  hal::CommandMode mode = hal::CommandMode::kVelocity;
  std::uint32_t rated_torque_mnm = hal::canopen::kDefaultRatedTorqueMnm;  // 0x6076 of every drive
};

// The plan of every node the layout has, joints 0..joints-1 then the navigation node (a joint the
// layout lacks is left out; check_bus_layout() reports it).
std::vector<NodePlan> plan_startup(const BusLayout& layout, int joints, const StartupOptions& options);

// One node's plan against its EDS; each problem is appended as one line.
void check_node(const NodePlan& plan, const Eds& eds, std::vector<std::string>& problems);

// The layout's node-ids and roles, and every node's plan against its EDS (BusNode::eds). True if
// there is no problem.
bool check_bus_layout(const BusLayout& layout, int joints, const StartupOptions& options,
                      std::vector<std::string>& problems);

// The start-up tables as a self-contained C++ header: namespace ff::generated::<name_space>, one
// constexpr array of StartupSdo per node (kNode<id>) and kNodes, the nodes in configuration order.
std::string startup_table_header(const BusLayout& layout, int joints, const StartupOptions& options,
                                 const std::string& name_space);

// "joint2", "navigation", "controller".
std::string role_name(const BusNode& node);

}  // namespace ff::description
