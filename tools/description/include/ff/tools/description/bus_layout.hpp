#pragma once
// The bus layout of a run: which CAN buses there are, their bit rates, which node sits on which
// bus, the SYNC period and outer ratio, and the start-up and guarding timeouts. A scenario names it
// with `bus:`, either inline or as the path of a bus file (sim/buses/*.yaml); without `bus:` the
// layout is default_bus_layout(): one classic 1 Mbit/s bus carrying every joint and the navigation
// node, the layout the paper runs were made on.
//
// A bus file:
//   sync_period: 0.001          # s; must equal the scenario's rates.inner_period
//   outer_ratio: 10             # SYNC counter overflow; must equal outer_period / inner_period
//   timeouts:                   # all optional, in ms
//     boot: 1000                # every node's boot-up message after the NMT reset
//     sdo: 50                   # each SDO answer
//     enable: 200               # each drive's CiA 402 walk to Operation enabled
//     heartbeat: 100            # every node's heartbeat producer time (0x1017)
//     heartbeat_consumer: 300   # the master declares a node lost after this
//   buses:
//     - name: can0
//       interface: virtual      # or a SocketCAN interface name (vcan0, can1, ...)
//       bit_rate: 1000000       # nominal (arbitration) bit rate, bit/s
//       fd: false               # CAN FD frames for the PDOs
//       data_bit_rate: 5000000  # FD data phase, bit/s (FD only; required with fd: true)
//       nodes:
//         - {id: 1, role: joint1, eds: ../eds/cia402_drive.eds}
//         - {id: 32, role: navigation, eds: ../eds/navigation_node.eds}
//         - {id: 40, role: controller, eds: ../eds/freefloat_controller.eds, telemetry_every: 10}
// Node roles are joint1..jointN (every joint exactly once over all buses), navigation (at most
// once; it also uses the TPDO1 COB-ID of node id + 1) and controller (at most once: the
// controller's own node, which an on-board computer commands; firmware/app/bus_node.hpp).
// telemetry_every (1..240, default 10) is the controller node's TPDO transmission type in SYNCs,
// and is allowed on that role only. EDS paths are relative to the file that names them.
#include <cstdint>
#include <string>
#include <vector>

namespace ff::description {

enum class NodeRole : std::uint8_t { kJoint, kNavigation, kController };

inline constexpr int kDefaultTelemetryEvery = 10;  // the controller node's TPDOs: every 10th SYNC

struct BusNode {
  std::uint8_t id = 0;  // CANopen node-id 1..127
  NodeRole role = NodeRole::kJoint;
  int joint = -1;       // 0-based joint index (kJoint only)
  std::string eds;      // the EDS file describing the node, as a path usable from the working directory
  int telemetry_every = kDefaultTelemetryEvery;  // kController only: its TPDOs every this many SYNCs
};

struct BusSpec {
  std::string name;                      // unique within the layout
  std::string interface = "virtual";     // "virtual" or a SocketCAN interface name
  std::uint32_t bit_rate = 1'000'000;    // nominal bit rate, bit/s
  bool fd = false;                       // PDOs on CAN FD frames with bit-rate switch
  std::uint32_t data_bit_rate = 0;       // FD data-phase bit rate, bit/s (0 when classic)
  std::vector<BusNode> nodes;
};

struct BusTimeouts {
  std::uint32_t boot_ms = 1000;
  std::uint32_t sdo_ms = 50;
  std::uint32_t enable_ms = 200;
  std::uint32_t heartbeat_ms = 100;
  std::uint32_t heartbeat_consumer_ms = 300;
};

struct BusLayout {
  std::string source;       // where it came from: a bus file, "<scenario>: bus", or "default"
  double sync_period_s = 0.001;
  int outer_ratio = 10;
  BusTimeouts timeouts;
  std::vector<BusSpec> buses;

  // The bus and the node that carry joint j (0-based) / the navigation node / the controller's own
  // node; -1 (nullptr) if none.
  [[nodiscard]] int bus_of_joint(int joint) const;
  [[nodiscard]] int bus_of_navigation() const;
  [[nodiscard]] int bus_of_controller() const;
  [[nodiscard]] const BusNode* joint_node(int joint) const;
  [[nodiscard]] const BusNode* navigation_node() const;
  [[nodiscard]] const BusNode* controller_node() const;
};

// One classic 1 Mbit/s bus "can0" on the virtual interface: joint i is node i + 1, the navigation
// node is node 32, no controller node, the timeouts are BusTimeouts' defaults.
BusLayout default_bus_layout(int joints, double sync_period_s = 0.001, int outer_ratio = 10);

// Loads and validates a bus file for a robot of `joints` joints. Every EDS file it names must exist.
// On any error returns false and sets `error` to a message naming the file and the field.
bool load_bus_layout(const std::string& path, int joints, BusLayout& out, std::string& error);

}  // namespace ff::description
