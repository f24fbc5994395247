#pragma once
// Drive power control: what the firmware's fault protection asks of every joint drive at once
// (CiA 402 controlwords over the bus, or the simulator's equivalent). Never blocks; a request is
// sent when it returns kOk, and its effect shows in the drives' health in later reads.
#include "ff/hal/status.hpp"

namespace ff::hal {

enum class DriveRequest : unsigned char {
  kQuickStop,         // CiA 402 quick stop (controlword 0x0002): the drive stops on its own ramp
  kDisableOperation,  // disable operation (0x0007): Operation enabled → Switched on, torque off
  kFaultReset,        // fault reset (rising edge of bit 7, 0x0080): Fault → Switch on disabled
  kEnableOperation,   // walk every drive back to Operation enabled (shutdown, switch on, enable),
                      // one transition per cycle, as its statusword allows
};

[[nodiscard]] constexpr const char* to_string(DriveRequest r) {
  switch (r) {
    case DriveRequest::kQuickStop: return "quick stop";
    case DriveRequest::kDisableOperation: return "disable operation";
    case DriveRequest::kFaultReset: return "fault reset";
    case DriveRequest::kEnableOperation: return "enable operation";
  }
  return "unknown";
}

class DriveControl {
 public:
  virtual Status request(DriveRequest r) = 0;

 protected:
  // Never deleted through this interface (ports are static or owned as their own type): no
  // virtual destructor, so no deleting destructor and no reference to operator delete.
  ~DriveControl() = default;
};

}  // namespace ff::hal
