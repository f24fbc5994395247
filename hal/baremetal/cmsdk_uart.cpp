#include "ff/hal/baremetal/cmsdk_uart.hpp"

namespace ff::hal::baremetal {

namespace {
constexpr std::uintptr_t kData = 0x00;
constexpr std::uintptr_t kState = 0x04;
constexpr std::uintptr_t kCtrl = 0x08;
constexpr std::uintptr_t kIntClear = 0x0C;
constexpr std::uintptr_t kBaudDiv = 0x10;

constexpr std::uint32_t kStateTxFull = 1u << 0;
constexpr std::uint32_t kStateRxFull = 1u << 1;
constexpr std::uint32_t kStateTxOverrun = 1u << 2;
constexpr std::uint32_t kStateRxOverrun = 1u << 3;
constexpr std::uint32_t kCtrlTxEnable = 1u << 0;
constexpr std::uint32_t kCtrlRxEnable = 1u << 1;
constexpr std::uint32_t kAllInterrupts = 0xFu;  // TX, RX, TX overrun, RX overrun

volatile std::uint32_t& reg(std::uintptr_t base, std::uintptr_t offset) {
  return *reinterpret_cast<volatile std::uint32_t*>(base + offset);
}
}  // namespace

void CmsdkUart::init(std::uint32_t baud_div) {
  reg(base_, kCtrl) = 0;
  reg(base_, kBaudDiv) = baud_div < kMinBaudDiv ? kMinBaudDiv : baud_div;
  reg(base_, kState) = kStateTxOverrun | kStateRxOverrun;
  reg(base_, kIntClear) = kAllInterrupts;
  reg(base_, kCtrl) = kCtrlTxEnable | kCtrlRxEnable;
}

bool CmsdkUart::try_write(std::uint8_t byte) {
  if ((reg(base_, kState) & kStateTxFull) != 0) return false;
  reg(base_, kData) = byte;
  return true;
}

bool CmsdkUart::try_read(std::uint8_t& byte) {
  if ((reg(base_, kState) & kStateRxFull) == 0) return false;
  byte = static_cast<std::uint8_t>(reg(base_, kData) & 0xFFu);
  return true;
}

bool CmsdkUart::tx_full() const { return (reg(base_, kState) & kStateTxFull) != 0; }
bool CmsdkUart::rx_full() const { return (reg(base_, kState) & kStateRxFull) != 0; }
std::uint32_t CmsdkUart::state() const { return reg(base_, kState); }

bool CmsdkUart::take_rx_overrun() {
  if ((reg(base_, kState) & kStateRxOverrun) == 0) return false;
  reg(base_, kState) = kStateRxOverrun;
  return true;
}

bool CmsdkUart::take_tx_overrun() {
  if ((reg(base_, kState) & kStateTxOverrun) == 0) return false;
  reg(base_, kState) = kStateTxOverrun;
  return true;
}

}  // namespace ff::hal::baremetal
