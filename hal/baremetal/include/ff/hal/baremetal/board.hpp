#pragma once
// The board: ARM's MPS2 with the AN500 FPGA image (a Cortex-M7 with the double-precision FPU), as
// qemu-system-arm -M mps2-an500 emulates it. Peripheral addresses from the AN500 application note
// and qemu's hw/arm/mps2.c.
#include <cstdint>

namespace ff::hal::baremetal::board {

inline constexpr std::uint32_t kSysclkHz = 25'000'000;  // SYSCLK: CPU clock and APB timers' PCLK

// CMSDK APB timers (32-bit down counters clocked by PCLK).
inline constexpr std::uintptr_t kTimer0Base = 0x40000000u;
inline constexpr std::uintptr_t kTimer1Base = 0x40001000u;

// CMSDK APB UARTs (UART0 is qemu's first serial port, -serial ...).
inline constexpr std::uintptr_t kUart0Base = 0x40004000u;

// System control space.
inline constexpr std::uintptr_t kSysTickBase = 0xE000E010u;
inline constexpr std::uintptr_t kCpacr = 0xE000ED88u;  // coprocessor access control (FPU enable)
inline constexpr std::uintptr_t kVtor = 0xE000ED08u;

}  // namespace ff::hal::baremetal::board
