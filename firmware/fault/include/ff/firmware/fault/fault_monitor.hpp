#pragma once
// The fault detectors: once per frame, from what the HAL reported (the joint and navigation samples
// with their health and time stamps, the link's health, the runtime's slips), the set of faults
// present in this frame, and whether the measurement can be used by the control laws.
//
// Detectors and their bounds (T1 = 1 ms frame, defaults of FaultConfig):
//   tpdo_missing        a joint sample with JointHealth::kNoData: this frame
//   measurement_stale   a joint sample kStale, or stamped more than joint_stale_ns before now
//   navigation_stale    no navigation sample, or its stamp more than nav_stale_ns before now
//   heartbeat_lost      LinkHealth::heartbeat_lost (the master's consumer time): this frame
//   emcy / drive_fault  LinkHealth::emcy_active / JointHealth::kDriveFault: this frame
//   left_operation      JointHealth::kNotOperational while the drives should be enabled
//   invalid_measurement a NaN or infinity anywhere, a joint rate or base rate beyond what is
//                       physically possible, a base position beyond nav_position_limit_m, an
//                       attitude quaternion whose norm is off by more than 1e-2: this frame
//   encoder_mismatch    the position change that the velocity does not explain (per frame: beyond
//                       dt·[min, max] of the frame's two velocity samples), summed since the
//                       anchor, exceeds encoder_tolerance_rad. The anchor is the first usable
//                       sample after a gap, moved to the present every 100 frames while the sum is
//                       within a quarter of the tolerance; so a stuck encoder is caught once the
//                       joint has moved 3/4 of the tolerance within 100 ms (joint rates > 7.5 mrad/s)
//   position/velocity/torque_limit   a usable sample beyond its limit: this frame
//   bus_error_warning/passive, bus_off   LinkHealth::buses[b].state: this frame, source bus b
//   tx_timeout          a bus's tx_timeouts or send_failures grew since the last frame
//   slip_run            the runtime reported >= slip_run_limit consecutive slips
// command_saturated is raised by the executive when it clamps a command (check_command()).
#include <array>
#include <cstdint>
#include <limits>
#include <span>

#include "ff/firmware/fault/fault.hpp"
#include "ff/firmware/model/model_params.hpp"
#include "ff/hal/joint_io.hpp"
#include "ff/hal/link_health.hpp"
#include "ff/hal/navigation.hpp"

namespace ff::fault {

template <int N>
struct FaultConfig {
  using Vec = Eigen::Matrix<double, N, 1>;
  static constexpr double kNoLimit = std::numeric_limits<double>::infinity();
  Vec position_min = Vec::Constant(-kNoLimit);  // rad
  Vec position_max = Vec::Constant(kNoLimit);   // rad
  Vec velocity_max = Vec::Constant(kNoLimit);   // |q̇|, rad/s
  Vec torque_max = Vec::Constant(kNoLimit);     // |τ| as the drive reports it, N·m
  Vec command_max = Vec::Constant(kNoLimit);    // |command| the drive accepts (N·m or rad/s)
  std::uint64_t joint_stale_ns = 3'000'000;
  std::uint64_t nav_stale_ns = 25'000'000;
  double encoder_tolerance_rad = 1e-3;
  double implausible_joint_rate = 100.0;        // rad/s: no joint of this class turns this fast
  double nav_position_limit_m = 1e4;            // from the origin of Σ_I
  double implausible_base_speed = 100.0;        // m/s relative to Σ_I's origin
  double implausible_base_rate = 10.0;          // rad/s
  int slip_run_limit = 3;
  double rest_velocity_rad_s = 1e-3;            // |q̇| below this: at rest
  double hold_damping = 0.05;                   // c in τ = −(c/T1)·H*·q̇ (torque-input safe hold)
  SafetyConfig safety;
};

struct MonitorInput {
  hal::Status joint_status = hal::Status::kNotReady;
  hal::Status nav_status = hal::Status::kNotReady;
  std::uint64_t now_ns = 0;
  bool drives_should_be_enabled = true;  // false while disabled on purpose (kDisabled)
  const hal::LinkHealth* link = nullptr;  // null: no bus
  int slip_run = 0;
};

template <int N>
class FaultMonitor {
 public:
  explicit FaultMonitor(const FaultConfig<N>& config) : config_(config) {}

  // Evaluates this frame's samples. After it: faults(), joint_usable(i), usable(), at_rest().
  void evaluate(const MonitorInput& in, std::span<const hal::JointMeasurement> joints, const hal::BaseNavState& nav);
  // Clamps `command` to ±command_max, raising command_saturated for the first joint clamped.
  // Returns true if anything was clamped. Never wraps: a NaN command becomes 0 and is flagged.
  bool check_command(Eigen::Matrix<double, N, 1>& command);
  // Forgets the integrals of the encoder check (after a recovery: the drives were reset).
  void reanchor() { anchored_ = false; }

  [[nodiscard]] const FaultSet& faults() const { return faults_; }
  // Every joint sample and the navigation sample valid: the laws can run this frame.
  [[nodiscard]] bool usable() const { return usable_; }
  [[nodiscard]] bool joint_usable(int i) const { return joint_usable_[static_cast<std::size_t>(i)]; }
  // Every joint whose sample is usable has |q̇| < rest_velocity_rad_s.
  [[nodiscard]] bool at_rest() const { return at_rest_; }
  [[nodiscard]] const FaultConfig<N>& config() const { return config_; }

 private:
  // The detectors, in the order evaluate() runs them: the order matters, as FaultSet keeps the
  // first source and value of a fault raised twice in a frame. Each raises the faults it names;
  // those returning bool return true if the sample passed (and the next check of it may run).
  bool check_joints(const MonitorInput& in, std::span<const hal::JointMeasurement> joints);  // all of a joint's
  bool check_joint_read(const MonitorInput& in, std::span<const hal::JointMeasurement> joints);  // tpdo_missing
  bool check_joint_health(const MonitorInput& in, int i, const hal::JointMeasurement& m);  // its health flag
  bool check_joint_age(const MonitorInput& in, int i, const hal::JointMeasurement& m);  // measurement_stale
  bool check_joint_values(int i, const hal::JointMeasurement& m);  // invalid_measurement
  void check_joint_limits(int i, const hal::JointMeasurement& m);  // position/velocity/torque_limit
  void check_encoders(std::span<const hal::JointMeasurement> joints);  // encoder_mismatch
  void move_encoder_anchor(std::span<const hal::JointMeasurement> joints, bool all_joints);
  bool check_navigation_age(const MonitorInput& in, const hal::BaseNavState& nav);  // navigation_stale
  bool check_navigation_values(const hal::BaseNavState& nav);  // invalid_measurement
  void check_nodes(const hal::LinkHealth& l);  // heartbeat_lost, emcy
  void check_bus_state(const hal::LinkHealth& l);  // bus_error_warning/passive, bus_off
  void check_tx_timeouts(const hal::LinkHealth& l);  // tx_timeout
  void check_slip_run(const MonitorInput& in);  // slip_run

  FaultConfig<N> config_;
  FaultSet faults_{};
  bool usable_ = false;
  bool at_rest_ = false;
  std::array<bool, N> joint_usable_{};
  // Encoder check.
  bool anchored_ = false;
  std::array<double, N> residual_{};  // position change not explained by the velocity, since the anchor
  std::array<double, N> q_prev_{};
  std::array<double, N> dq_prev_{};
  std::array<int, N> anchor_age_{};
  static constexpr int kReanchorFrames = 100;  // the integral restarts where it agrees, at most this often
  std::uint64_t prev_stamp_ns_ = 0;
  // Link counters at the last frame.
  std::array<std::uint64_t, hal::kMaxCanBuses> tx_timeouts_{}, send_failures_{};  // per bus
  bool link_seen_ = false;
};

}  // namespace ff::fault
