#pragma once
// Monotonic time as the firmware sees it. In lockstep simulation it is the simulated time.
#include <cstdint>

namespace ff::hal {

class Clock {
 public:
  [[nodiscard]] virtual std::uint64_t now_ns() const = 0;

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~Clock() = default;
};

}  // namespace ff::hal
