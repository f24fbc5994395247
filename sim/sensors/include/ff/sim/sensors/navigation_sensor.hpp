#pragma once
// The navigation node: reports the base pose and twist (hal::BaseNavState: origin of Σ_B in Σ_I,
// attitude quaternion Σ_B → Σ_I with w >= 0, velocity of Σ_B's origin and angular velocity, both
// in Σ_I) over CAN at 100 Hz in the five frames of hal/canopen/profile.hpp.
//
// Schedule: the state given to publish() after the SYNC with counter kNavFirstCounter is the
// sample; frame i of that sample is sent after the SYNC with counter kNavFirstCounter + i
// (i = 0..4), i.e. one frame per 1 ms cycle, all five from one sample. A SYNC without a counter
// byte is counted by the node itself (1..kSyncCounterOverflow, starting at 1).
// CANopen: NMT slave, boot-up and heartbeat producer like the drives (CanopenSlave), SDO server
// with 0x1000 (0: no standard device profile), 0x1001, 0x1017, 0x1018 only; frames only in
// operational. Flags (frame 3): bit 0 a value saturated its integer (the velocities' ±0.327 range,
// positions beyond ±2147 m), bit 1 invalid (health not kOk, or a non-finite value, or no
// quaternion).
// A non-finite solution (the nav_nan fault): a NaN field is sent as 0 and sets both flags (the
// fixed-point conversion counts it as a saturation), ±inf saturates to the integer's limit (and
// sets both). So an all-NaN solution is all-zero position/attitude/velocity fields with
// flags = kNavFlagInvalid | kNavFlagSaturated (0x03): a receiver must reject it on the flag.
#include <array>
#include <cstdint>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/navigation.hpp"
#include "ff/sim/drives/canopen_slave.hpp"

namespace ff::sim {

inline constexpr std::uint32_t kDeviceTypeNavigation = 0x00000000;  // no standard device profile

// COB-ID of nav frame i for a navigation node `node` (equals profile's nav_frame_id for kNavNode).
constexpr std::uint32_t nav_frame_cob_id(int frame, std::uint8_t node) {
  return frame < 4 ? hal::canopen::tpdo_id(frame + 1, node)
                   : hal::canopen::tpdo_id(1, static_cast<std::uint8_t>(node + 1));
}
static_assert(nav_frame_cob_id(0, hal::canopen::kNavNode) == hal::canopen::nav_frame_id(0));
static_assert(nav_frame_cob_id(4, hal::canopen::kNavNode) == hal::canopen::nav_frame_id(4));

struct NavFrames {
  std::array<hal::CanFrame, hal::canopen::kNavFrames> frame{};
  std::uint8_t flags = 0;  // kNavFlagSaturated | kNavFlagInvalid
};
// The five frames of one sample, with the profile's layout and scaling.
NavFrames encode_nav_frames(const hal::BaseNavState& state, std::uint8_t sample_counter,
                            std::uint8_t node = hal::canopen::kNavNode);

struct NavigationSensorConfig {
  std::uint8_t node_id = hal::canopen::kNavNode;
  NodeIdentity identity{0x00000F1F, 0x0000A001, 0x00010000, 0};
  bool fd_pdos = false;  // its frames on CAN FD with bit-rate switch
};

class NavigationSensor : public CanopenSlave {
 public:
  explicit NavigationSensor(hal::CanPort& port, const NavigationSensorConfig& config = {});

  // After the physics has advanced at a SYNC: samples / sends the frame due at this SYNC (nothing
  // if no SYNC arrived since the last publish(), or not operational).
  void publish(const hal::BaseNavState& state, std::uint64_t now_ns);

  // The counter carried by the next sample (frames 3 and 4), incremented per sample, wraps at 255.
  [[nodiscard]] std::uint8_t sample_counter() const { return sample_counter_; }
  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  [[nodiscard]] std::uint64_t flagged_samples() const { return flagged_samples_; }
  // Nav frames handed to the port (the heartbeat and SDO replies not counted).
  [[nodiscard]] std::uint64_t frames_sent() const { return frames_sent_; }

 protected:
  void on_sync(std::uint8_t counter) override;
  void on_nmt_state(hal::canopen::NmtState from, hal::canopen::NmtState to) override;
  void on_reset_communication() override;

 private:
  bool synced_ = false;      // a SYNC arrived since the last publish()
  std::uint8_t phase_ = 0;   // its counter (or the node's own count)
  std::uint8_t own_count_ = 0;
  int next_frame_ = -1;      // the frame of the current sample still to send, -1: none
  NavFrames frames_;
  std::uint8_t sample_counter_ = 0;
  std::uint64_t samples_ = 0;
  std::uint64_t flagged_samples_ = 0;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace ff::sim
