#pragma once
// Joint I/O: what the firmware reads from and writes to the joint drives.
//
// Designed for a bus: a sample carries the time it was taken and a health flag, so that data which
// arrives late, goes missing or comes from a faulted drive is visible to the firmware instead of being
// silently replaced by the previous value.
#include <cstddef>
#include <cstdint>
#include <span>

#include "ff/hal/status.hpp"

namespace ff::hal {

enum class JointHealth : std::uint8_t {
  kOk = 0,
  kNoData,           // nothing received for this joint in the current cycle (value is the last known)
  kStale,            // the value is older than the port's freshness bound
  kDriveFault,       // the drive reports a fault (CiA 402 statusword fault bit, EMCY)
  kNotOperational,   // the drive is not in Operation Enabled
};

struct JointMeasurement {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_nm = 0.0;           // torque the drive reports as applied
  std::uint64_t stamp_ns = 0;       // when the sample was taken (port's clock)
  JointHealth health = JointHealth::kNoData;
};

enum class CommandMode : std::uint8_t {
  kTorque = 0,    // command is a joint torque in N·m (CiA 402 CST)
  kVelocity = 1,  // command is a joint velocity in rad/s (CiA 402 CSV)
};

class JointIo {
 public:
  [[nodiscard]] virtual std::size_t joint_count() const = 0;
  // Latest measurement of every joint; never blocks. out.size() must equal joint_count().
  virtual Status read(std::span<JointMeasurement> out) = 0;
  // Sends one command per joint; never blocks. command.size() must equal joint_count().
  virtual Status write(CommandMode mode, std::span<const double> command) = 0;

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~JointIo() = default;
};

}  // namespace ff::hal
