#pragma once
// A hal::CanPort over a serial line speaking slcan (the Lawicel ASCII protocol, hal/slcan): the
// bare-metal image's bus when a host (freefloat-sim, a USB-CAN adapter's far side) is at the other
// end of the UART. Polled, never blocking beyond a bounded spin, no heap: two fixed byte rings.
//
// - poll(): moves bytes between the UART and the rings: every received byte into the RX ring (a
//   byte that finds the ring full is dropped and counted), pending TX bytes out while the UART
//   takes them; notes the UART's overrun flags. Called by send() and receive(), and by a wait loop.
// - receive(): poll(), then decodes bytes from the RX ring until a frame line completes (returned,
//   stamped with the port's clock if one is given) or the ring is empty. Malformed lines are counted
//   with their Error and text (link_errors()); empty lines, BEL and commands are counted and
//   otherwise ignored (nothing answers them: the far side is a peer, not an adapter's host).
// - send(): encodes the frame's line into the TX ring and starts writing it. If the ring has no
//   room, it spins writing to the UART for at most `tx_spin_limit` polls of TX-full; a frame still
//   without room is refused (kBusError, tx_would_block). A frame slcan cannot carry is refused too.
// - frame_pending(): a complete line is waiting in the RX ring (the wait loop's condition).
//
// Every error of the link (UART overruns, ring overflow, malformed lines, refused frames) is
// counted in link_errors(); link_errors().total() == 0 on a good link.
#include <array>
#include <cstddef>
#include <cstdint>

#include "ff/hal/baremetal/cmsdk_uart.hpp"
#include "ff/hal/can_port.hpp"
#include "ff/hal/clock.hpp"
#include "ff/hal/slcan/slcan.hpp"

namespace ff::hal::baremetal {

// A ring of bytes, capacity a power of two; indices run free and wrap by masking.
template <std::size_t Capacity>
class ByteRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");

 public:
  [[nodiscard]] std::size_t size() const { return head_ - tail_; }
  [[nodiscard]] std::size_t space() const { return Capacity - size(); }
  [[nodiscard]] bool empty() const { return head_ == tail_; }
  bool push(std::uint8_t b) {
    if (size() == Capacity) return false;
    data_[head_++ & (Capacity - 1)] = b;
    return true;
  }
  [[nodiscard]] std::uint8_t front() const { return data_[tail_ & (Capacity - 1)]; }
  std::uint8_t pop() { return data_[tail_++ & (Capacity - 1)]; }

 private:
  std::array<std::uint8_t, Capacity> data_{};
  std::size_t head_ = 0, tail_ = 0;
};

struct SlcanLinkErrors {
  std::uint64_t rx_overruns = 0;        // the UART lost a byte (STATE RX overrun)
  std::uint64_t tx_overruns = 0;        // a byte written while TX was full (STATE TX overrun)
  std::uint64_t rx_ring_overflows = 0;  // bytes dropped: the RX ring was full
  std::uint64_t line_errors = 0;        // malformed lines
  std::uint64_t tx_refused = 0;         // frames refused: no room in the TX ring after the spin
  std::uint64_t tx_unencodable = 0;     // frames slcan cannot represent
  slcan::Error last_line_error = slcan::Error::kNone;
  std::array<char, slcan::kMaxInputLine + 1> last_line{};  // the last malformed line, NUL-terminated
  [[nodiscard]] std::uint64_t total() const {
    return rx_overruns + tx_overruns + rx_ring_overflows + line_errors + tx_refused + tx_unencodable;
  }
};

struct UartSlcanOptions {
  // send(): polls of TX-full to wait for room in the TX ring before refusing a frame.
  std::uint32_t tx_spin_limit = 20'000;
};

class UartSlcanPort final : public CanPort {
 public:
  static constexpr std::size_t kRxBytes = 2048;
  static constexpr std::size_t kTxBytes = 1024;

  // `clock` stamps received frames (optional).
  explicit UartSlcanPort(CmsdkUart& uart, const Clock* clock = nullptr, const UartSlcanOptions& options = {})
      : uart_(uart), clock_(clock), options_(options) {}

  Status send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  // A serial line has no fault confinement: always error-active. Its faults are link_errors().
  [[nodiscard]] BusState state() const override { return BusState::kErrorActive; }
  [[nodiscard]] const CanCounters& counters() const override { return counters_; }

  void poll();
  [[nodiscard]] bool frame_pending() const { return lines_pending_ > 0; }
  // Writes the TX ring out, spinning at most tx_spin_limit polls; true if it is empty.
  bool flush();
  [[nodiscard]] std::size_t tx_pending() const { return tx_.size(); }

  [[nodiscard]] const SlcanLinkErrors& link_errors() const { return errors_; }
  [[nodiscard]] std::uint64_t ignored_lines() const { return ignored_lines_; }  // empty, BEL, commands
  [[nodiscard]] std::uint64_t rx_bytes() const { return rx_bytes_; }
  [[nodiscard]] std::uint64_t tx_bytes() const { return tx_bytes_; }

 private:
  void write_pending();

  CmsdkUart& uart_;
  const Clock* clock_;
  UartSlcanOptions options_;
  slcan::Decoder decoder_{};
  ByteRing<kRxBytes> rx_{};
  ByteRing<kTxBytes> tx_{};
  std::size_t lines_pending_ = 0;  // line ends ('\r', BEL) in the RX ring
  CanCounters counters_{};
  SlcanLinkErrors errors_{};
  std::uint64_t ignored_lines_ = 0;
  std::uint64_t rx_bytes_ = 0, tx_bytes_ = 0;
};

}  // namespace ff::hal::baremetal
