// CmsdkUart's members over a FakeUart (fake_uart.hpp) instead of the registers.
#include "fake_uart.hpp"
#include "ff/hal/baremetal/cmsdk_uart.hpp"

namespace ff::hal::baremetal {

namespace {
test::FakeUart& fake(std::uintptr_t base) { return *reinterpret_cast<test::FakeUart*>(base); }
}  // namespace

void CmsdkUart::init(std::uint32_t baud_div) {
  fake(base_).baud_div = baud_div < kMinBaudDiv ? kMinBaudDiv : baud_div;
  fake(base_).rx_overrun = fake(base_).tx_overrun = false;
  fake(base_).enabled = true;
}

bool CmsdkUart::try_write(std::uint8_t byte) {
  test::FakeUart& u = fake(base_);
  ++u.state_reads;
  if (!u.enabled || u.tx_stuck) return false;
  u.sent.push_back(static_cast<char>(byte));
  return true;
}

bool CmsdkUart::try_read(std::uint8_t& byte) {
  test::FakeUart& u = fake(base_);
  ++u.state_reads;
  if (!u.enabled || u.incoming.empty()) return false;
  byte = u.incoming.front();
  u.incoming.pop_front();
  return true;
}

bool CmsdkUart::tx_full() const { return fake(base_).tx_stuck; }
bool CmsdkUart::rx_full() const { return !fake(base_).incoming.empty(); }

bool CmsdkUart::take_rx_overrun() {
  const bool was = fake(base_).rx_overrun;
  fake(base_).rx_overrun = false;
  return was;
}

bool CmsdkUart::take_tx_overrun() {
  const bool was = fake(base_).tx_overrun;
  fake(base_).tx_overrun = false;
  return was;
}

std::uint32_t CmsdkUart::state() const {
  return (fake(base_).tx_stuck ? 1u : 0u) | (fake(base_).incoming.empty() ? 0u : 2u);
}

}  // namespace ff::hal::baremetal
