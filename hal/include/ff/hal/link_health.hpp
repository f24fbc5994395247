#pragma once
// The health of the link to the drives and the navigation node, as the transport sees it: the CAN
// controller's fault-confinement state and error counters, and the node guarding (heartbeat
// consumer) and EMCY consumer of the CANopen master. The firmware's fault monitor reads it once per
// frame. A port without a bus (the in-process lockstep port) simply has nothing to report.
#include <array>
#include <cstdint>

#include "ff/hal/can_port.hpp"

namespace ff::hal {

// The most CAN buses one link reports on.
inline constexpr int kMaxCanBuses = 4;

// One bus's controller: its fault-confinement state and counters since start.
struct BusLinkHealth {
  BusState state = BusState::kErrorActive;
  std::uint64_t tx_timeouts = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t rx_overflows = 0;
  std::uint64_t error_frames = 0;
};

// The fields above `buses` are over every bus: the worst state and the sums of the counters.
struct LinkHealth {
  BusState bus_state = BusState::kErrorActive;
  std::uint64_t tx_timeouts = 0;     // the controller's count, since start
  std::uint64_t send_failures = 0;   // frames the port refused (queue full, bus-off)
  std::uint64_t rx_overflows = 0;    // frames the receive queue dropped
  std::uint64_t error_frames = 0;    // error frames seen
  std::uint32_t heartbeat_lost = 0;  // bit i: node i (joints 0..N-1, then navigation) is lost
  std::uint32_t emcy_active = 0;     // bit i: node i sent an EMCY with an error code (until reset)
  std::uint16_t last_emcy_code = 0;  // the error code of the last EMCY with an error
  std::uint64_t emcy_received = 0;
  std::uint64_t command_saturated = 0;  // targets that did not fit their integer object
  std::uint8_t bus_count = 1;
  std::array<BusLinkHealth, kMaxCanBuses> buses{};  // 0..bus_count-1
  std::array<std::uint32_t, kMaxCanBuses> bus_nodes{};  // bit i: node i (as in heartbeat_lost) is on bus b
};

class LinkMonitor {
 public:
  virtual void link_health(LinkHealth& out) const = 0;

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~LinkMonitor() = default;
};

}  // namespace ff::hal
