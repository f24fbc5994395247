#pragma once
// A software model of the CMSDK APB UART for host tests: CmsdkUart(base) with base = the address of
// a FakeUart (fake_cmsdk_uart.cpp). One byte of RX buffer, one of TX holding register, as the
// hardware: the test moves bytes in (`incoming`) and out (`sent`).
#include <cstdint>
#include <deque>
#include <string>

namespace ff::test {

struct FakeUart {
  std::deque<std::uint8_t> incoming;  // bytes the far side has sent, not yet in the RX buffer
  std::string sent;                   // bytes the UART has transmitted
  bool tx_stuck = false;              // the TX holding register never drains (a stalled line)
  bool rx_overrun = false;            // STATE bit 3, set by the test
  bool tx_overrun = false;            // STATE bit 2
  std::uint32_t baud_div = 0;
  bool enabled = false;
  std::uint64_t state_reads = 0;
};

}  // namespace ff::test
