#pragma once
// The CMSDK APB UART (ARM DDI 0479, as on the MPS2 and in qemu's hw/char/cmsdk-apb-uart.c),
// polled: one byte of transmit holding register, one byte of receive buffer, no FIFO, no
// interrupts used. Every call is non-blocking.
//
// Registers: DATA (0x00), STATE (0x04: bit 0 TX buffer full, bit 1 RX buffer full, bit 2 TX
// overrun, bit 3 RX overrun; the overrun bits are cleared by writing 1), CTRL (0x08: bit 0 TX
// enable, bit 1 RX enable, bits 2..5 interrupt enables), INTSTATUS/INTCLEAR (0x0C), BAUDDIV (0x10,
// at least 16: baud = PCLK / BAUDDIV).
//
// An RX overrun is a byte that arrived while the previous one was still in the buffer: lost. On
// qemu it cannot happen (the chardev backend is held back while RX is full), on hardware it can
// if the UART is not drained fast enough; take_rx_overrun() reports and clears it.
#include <cstdint>

namespace ff::hal::baremetal {

class CmsdkUart {
 public:
  static constexpr std::uint32_t kMinBaudDiv = 16;

  explicit CmsdkUart(std::uintptr_t base) : base_(base) {}

  // Sets the baud divider (clamped to >= 16), clears stale overrun flags and any interrupt, and
  // enables TX and RX with every interrupt off.
  void init(std::uint32_t baud_div);

  // Non-blocking I/O of one byte: false if the TX holding register is full / nothing was received.
  bool try_write(std::uint8_t byte);
  bool try_read(std::uint8_t& byte);
  [[nodiscard]] bool tx_full() const;
  [[nodiscard]] bool rx_full() const;

  // True if STATE shows an RX (or TX) overrun since the last call; clears the flag.
  bool take_rx_overrun();
  bool take_tx_overrun();

  [[nodiscard]] std::uint32_t state() const;

 private:
  std::uintptr_t base_;
};

}  // namespace ff::hal::baremetal
