#include "ff/hal/baremetal/uart_slcan_port.hpp"

namespace ff::hal::baremetal {

namespace {
constexpr std::uint8_t kCr = '\r';
constexpr std::uint8_t kBel = 0x07;
}  // namespace

void UartSlcanPort::write_pending() {
  // Bounded by the ring's size: every iteration removes one byte or stops.
  while (!tx_.empty()) {
    if (!uart_.try_write(tx_.front())) break;
    tx_.pop();
    ++tx_bytes_;
  }
}

void UartSlcanPort::poll() {
  // At most one ring's worth of bytes a call, so that a babbling line cannot hold the caller.
  std::uint8_t b = 0;
  for (std::size_t k = 0; k < kRxBytes && uart_.try_read(b); ++k) {
    ++rx_bytes_;
    if (!rx_.push(b)) {
      ++errors_.rx_ring_overflows;
      ++counters_.rx_overflows;
      continue;
    }
    if (b == kCr || b == kBel) ++lines_pending_;
  }
  if (uart_.take_rx_overrun()) {
    ++errors_.rx_overruns;
    ++counters_.rx_overflows;
  }
  if (uart_.take_tx_overrun()) ++errors_.tx_overruns;
  write_pending();
}

bool UartSlcanPort::receive(CanFrame& out) {
  poll();
  // Bounded by the ring's content: every iteration consumes one byte.
  CanFrame f;
  while (!rx_.empty()) {
    const std::uint8_t b = rx_.pop();
    if ((b == kCr || b == kBel) && lines_pending_ > 0) --lines_pending_;
    switch (decoder_.feed(static_cast<char>(b), f)) {
      case slcan::LineKind::kNone:
        break;
      case slcan::LineKind::kFrame:
        f.stamp_ns = clock_ != nullptr ? clock_->now_ns() : 0;
        out = f;
        ++counters_.rx_frames;
        return true;
      case slcan::LineKind::kError: {
        ++errors_.line_errors;
        ++counters_.error_frames;
        errors_.last_line_error = decoder_.error();
        const char* line = decoder_.line();
        std::size_t n = 0;
        for (; n + 1 < errors_.last_line.size() && line[n] != '\0'; ++n) errors_.last_line[n] = line[n];
        errors_.last_line[n] = '\0';
        break;
      }
      case slcan::LineKind::kAck:
      case slcan::LineKind::kNack:
      case slcan::LineKind::kCommand:
        ++ignored_lines_;
        break;
    }
  }
  return false;
}

Status UartSlcanPort::send(const CanFrame& frame) {
  std::array<char, slcan::kMaxLine> line{};
  const std::size_t n = slcan::encode(frame, line.data(), line.size());
  if (n == 0) {
    ++errors_.tx_unencodable;
    return Status::kBusError;
  }
  write_pending();
  for (std::uint32_t spin = 0; tx_.space() < n && spin < options_.tx_spin_limit; ++spin) write_pending();
  if (tx_.space() < n) {
    ++errors_.tx_refused;
    ++counters_.tx_would_block;
    return Status::kBusError;
  }
  for (std::size_t i = 0; i < n; ++i) tx_.push(static_cast<std::uint8_t>(line[i]));
  ++counters_.tx_frames;
  write_pending();
  return Status::kOk;
}

bool UartSlcanPort::flush() {
  for (std::uint32_t spin = 0; !tx_.empty() && spin < options_.tx_spin_limit; ++spin) write_pending();
  return tx_.empty();
}

}  // namespace ff::hal::baremetal
