#pragma once
// Time on the bare-metal target from a CMSDK APB timer (a 32-bit down counter at PCLK = 25 MHz on
// the MPS2): a hal::Clock for the firmware, and raw tick reads for measuring a step.
//
// Under qemu with -icount shift=0 the emulated clock advances exactly 1 ns per executed
// instruction, so ticks × 40 ns is the number of instructions executed (to within one tick, 40
// instructions): the images (tools/targets/images) use that as the per-step instruction count.
#include <cstdint>

#include "ff/hal/clock.hpp"

namespace ff::hal::baremetal {

class CmsdkTimer {
 public:
  explicit CmsdkTimer(std::uintptr_t base, std::uint32_t pclk_hz);
  // Starts free-running from 0xFFFFFFFF, no interrupt.
  void start();
  // Ticks since start(), modulo 2^32 (wraps after 171 s at 25 MHz).
  [[nodiscard]] std::uint32_t ticks() const;
  [[nodiscard]] std::uint32_t pclk_hz() const { return pclk_hz_; }
  [[nodiscard]] std::uint64_t ticks_to_ns(std::uint64_t ticks) const { return ticks * 1'000'000'000ull / pclk_hz_; }

 private:
  std::uintptr_t base_;
  std::uint32_t pclk_hz_;
};

// Monotonic nanoseconds from a CmsdkTimer, extended to 64 bits. now_ns() must be called at least
// once per wrap period (171 s), which a 1 kHz executive does.
class TimerClock final : public Clock {
 public:
  explicit TimerClock(const CmsdkTimer& timer) : timer_(timer) {}
  [[nodiscard]] std::uint64_t now_ns() const override;

 private:
  const CmsdkTimer& timer_;
  mutable std::uint32_t last_ = 0;
  mutable std::uint64_t high_ = 0;
};

}  // namespace ff::hal::baremetal
