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
#include "ff/hal/sim/random.hpp"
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

// Errors of the navigation solution the node reports: a constant bias and white noise on each
// axis, added to every sample before encode_nav_frames() quantises it. Per sample and axis
//   position          p + b_p + sigma_p n          (Σ_I, m)
//   velocity          v + b_v + sigma_v n          (Σ_I, m/s)
//   angular velocity  w + b_w + sigma_w n          (Σ_I, rad/s)
//   attitude          q ⊗ exp(b_a + sigma_a n)     (the error rotation vector in Σ_B, rad;
//                                                  exp(d) = (cos |d|/2, sin |d|/2 · d/|d|);
//                                                  the result is flipped to w >= 0)
// with n a standard normal deviate, independent per axis and sample, and the per-sample standard
// deviation sigma = density · sqrt(sample_rate_hz) (white noise of one-sided density D [unit/√Hz],
// sampled at f_s, has variance D² f_s): 100 Hz, one sample per outer period, gives sigma = 10 D.
// The deviates come from a Xoshiro256 seeded with `seed` (hal/sim/random.hpp), 12 per sample in
// the order position x y z, attitude, velocity, angular velocity (six Box-Muller pairs), drawn only
// if a density is not zero. A model with every value zero changes nothing and draws nothing.
struct NavigationErrorModel {
  std::array<double, 3> position_bias{};          // m
  std::array<double, 3> attitude_bias{};          // rad, rotation vector in Σ_B
  std::array<double, 3> velocity_bias{};          // m/s
  std::array<double, 3> angular_velocity_bias{};  // rad/s
  double position_noise_density = 0.0;            // m/√Hz
  double attitude_noise_density = 0.0;            // rad/√Hz
  double velocity_noise_density = 0.0;            // m/s/√Hz
  double angular_velocity_noise_density = 0.0;    // rad/s/√Hz
  double sample_rate_hz = 100.0;                  // the node's sample rate
  std::uint64_t seed = 0;

  [[nodiscard]] bool noisy() const;   // a density is not zero
  [[nodiscard]] bool active() const;  // noisy, or a bias is not zero
};

// The sample with the model's errors added (the stamp and health as given); draws from `rng` only
// if the model is noisy.
hal::BaseNavState apply_nav_error(const hal::BaseNavState& sample, const NavigationErrorModel& model,
                                  hal::sim::Xoshiro256& rng);

struct NavigationSensorConfig {
  std::uint8_t node_id = hal::canopen::kNavNode;
  NodeIdentity identity{0x00000F1F, 0x0000A001, 0x00010000, 0};
  bool fd_pdos = false;  // its frames on CAN FD with bit-rate switch
  NavigationErrorModel error;  // default: none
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
  NavigationErrorModel error_;
  hal::sim::Xoshiro256 rng_;  // the error model's deviates, one stream for the node's life
};

}  // namespace ff::sim
