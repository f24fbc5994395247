#pragma once
// A CAN port: sends and receives classic CAN frames (and CAN FD where the port supports it), never
// blocking, each received frame carrying a receive time stamp. Implemented by SocketCAN (hal/linux),
// the in-process virtual bus (hal/sim) and, for a flight-like target, a controller driver.
#include <array>
#include <cstddef>
#include <cstdint>

#include "ff/hal/status.hpp"

namespace ff::hal {

struct CanFrame {
  static constexpr std::uint32_t kExtendedFlag = 0x80000000u;  // 29-bit identifier (as in linux/can.h)
  static constexpr std::uint32_t kRemoteFlag = 0x40000000u;    // remote transmission request
  static constexpr std::uint32_t kErrorFlag = 0x20000000u;     // error frame (SocketCAN)
  static constexpr std::uint32_t kStandardMask = 0x7FFu;
  static constexpr std::uint32_t kExtendedMask = 0x1FFFFFFFu;
  static constexpr std::uint8_t kFdFlag = 0x80;   // a CAN FD frame (len up to 64)
  static constexpr std::uint8_t kBrsFlag = 0x01;  // FD: bit-rate switch
  static constexpr std::uint8_t kEsiFlag = 0x02;  // FD: error state indicator

  std::uint32_t id = 0;     // identifier | flags
  std::uint8_t len = 0;     // data length in bytes (0..8 classic, 0..64 FD)
  std::uint8_t flags = 0;   // kFdFlag | kBrsFlag | kEsiFlag
  std::array<std::uint8_t, 64> data{};
  std::uint64_t stamp_ns = 0;  // receive time (port's clock); for sent frames, when queued

  [[nodiscard]] std::uint32_t can_id() const {
    return id & ((id & kExtendedFlag) != 0 ? kExtendedMask : kStandardMask);
  }
  [[nodiscard]] bool is_fd() const { return (flags & kFdFlag) != 0; }
  [[nodiscard]] bool is_error() const { return (id & kErrorFlag) != 0; }
};

// A receive filter as SocketCAN defines it: a frame passes when (frame.id & mask) == (id & mask),
// on the identifier including the extended/remote flags. A port with no filters receives all.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  [[nodiscard]] bool matches(std::uint32_t frame_id) const { return (frame_id & mask) == (id & mask); }
  // Exactly one standard identifier (data and remote frames of it: mask without kRemoteFlag).
  static constexpr CanFilter standard(std::uint32_t can_id) { return {can_id & CanFrame::kStandardMask, CanFrame::kExtendedFlag | CanFrame::kStandardMask}; }
};

// The controller's fault-confinement state (ISO 11898-1), as the port last saw it.
enum class BusState : std::uint8_t { kErrorActive = 0, kErrorWarning, kErrorPassive, kBusOff };

struct CanCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_would_block = 0;   // send refused because the queue was full (ENOBUFS/EAGAIN)
  std::uint64_t rx_overflows = 0;     // frames the receive queue dropped
  std::uint64_t error_frames = 0;     // error frames received
  std::uint64_t lost_arbitration = 0;
  std::uint64_t tx_timeouts = 0;
  std::uint64_t bus_off = 0;          // transitions to bus-off
};

class CanPort {
 public:
  // Queues one frame for sending. kBusError if refused (queue full, bus-off); never blocks.
  virtual Status send(const CanFrame& frame) = 0;
  // Takes the oldest received frame, if any; never blocks. Error frames are consumed by the port
  // and reported through state() and counters(), not returned here.
  virtual bool receive(CanFrame& out) = 0;
  [[nodiscard]] virtual BusState state() const = 0;
  [[nodiscard]] virtual const CanCounters& counters() const = 0;

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~CanPort() = default;
};

}  // namespace ff::hal
