#pragma once
// The base navigation state: pose and twist of the satellite base, the state the GJM needs.
#include <array>
#include <cstdint>

#include "ff/hal/status.hpp"

namespace ff::hal {

enum class NavHealth : std::uint8_t { kOk = 0, kNoData, kStale, kInvalid };

struct BaseNavState {
  std::array<double, 3> position_m{};               // origin of Σ_B in Σ_I
  std::array<double, 4> attitude_wxyz{1, 0, 0, 0};  // unit quaternion, Σ_B to Σ_I
  std::array<double, 3> velocity_m_s{};             // of the origin of Σ_B, in Σ_I
  std::array<double, 3> angular_velocity_rad_s{};   // of Σ_B, in Σ_I
  std::uint64_t stamp_ns = 0;
  NavHealth health = NavHealth::kNoData;
};

class Navigation {
 public:
  virtual Status read(BaseNavState& out) = 0;  // latest estimate; never blocks

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~Navigation() = default;
};

}  // namespace ff::hal
