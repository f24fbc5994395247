#pragma once
// One joint's CiA 402 servo drive as a CANopen node (CiA 301 NMT slave, SDO server, heartbeat,
// EMCY, two RPDOs and two TPDOs), in cyclic synchronous velocity (CSV, 9) or torque (CST, 10)
// mode, with freefloat's units (hal/canopen/profile.hpp).
//
// The physics is not inside: the drive says what it demands of its joint (demand()) and is told
// what the joint did (publish()). Per SYNC a runner does, for all nodes,
//   1. drive.process_rx(now)   handles NMT/SDO/RPDOs up to the SYNC; at the SYNC the targets
//                              received since the previous SYNC become the demand;
//   2. (advance the physics by the cycle with every joint's demand())
//   3. drive.publish(sample, now)  measures the joint and sends the TPDOs due at this SYNC;
//   4. drive.tick(now)         heartbeat.
//
// Object dictionary (expedited SDO, every object <= 4 bytes):
//   0x1000 u32 ro  device type 0x00020192      0x1001 u8 ro error register
//   0x1017 u16 rw  heartbeat producer, ms       0x1018 identity, sub0 = 4
//   0x1400/0x1401  RPDO1/2 communication: sub0 = 2 (ro), sub1 COB-ID u32, sub2 transmission type u8
//   0x1600/0x1601  RPDO1/2 mapping: sub0 count u8, sub1..8 entries u32
//   0x1800/0x1801  TPDO1/2 communication: sub0 = 6 (ro), sub1 COB-ID, sub2 transmission type,
//                  sub3 inhibit time u16 (stored, not used), sub5 event timer u16 (stored, not used),
//                  sub6 SYNC start value u8 (sub4 does not exist)
//   0x1A00/0x1A01  TPDO1/2 mapping
//   0x603F u16 ro  error code (last fault)      0x6040 u16 rw controlword
//   0x6041 u16 ro  statusword                   0x6060 i8 rw modes of operation (9 or 10)
//   0x6061 i8 ro   modes of operation display   0x6064 i32 ro position actual, counts
//   0x606C i32 ro  velocity actual, 10 nrad/s   0x6071 i16 rw target torque, ‰ of 0x6076
//   0x6076 u32 rw  rated torque, mN·m (> 0)     0x6077 i16 ro torque actual, ‰ of 0x6076
//   0x60FF i32 rw  target velocity, 10 nrad/s   0x6502 u32 ro supported drive modes 0x300
// Mappable: into TPDOs 0x603F 0x6040 0x6041 0x6061 0x6064 0x606C 0x6071 0x6077 0x60FF; into RPDOs
// 0x6040 0x6060 0x6071 0x60FF. A mapping entry's length must equal the object's.
//
// Defaults at reset (NOT the profile's mapping, the master has to configure it):
//   RPDO1 0x200+n, type 0xFF: controlword            RPDO2 0x300+n, type 0xFF: controlword, mode
//   TPDO1 0x180+n, type 0xFF: statusword             TPDO2 0x280+n, type 0xFF: statusword, mode display
// Transmission types: RPDO 0..240 = synchronous (the data is written at the next SYNC), 0xFE/0xFF =
// event (written on reception). TPDO 0 = at a SYNC when the data changed, 1..240 = every n-th SYNC,
// counted from the first SYNC whose counter equals the SYNC start value (0: from the first SYNC),
// 0xFE/0xFF = on change of the mapped data (checked at every publish() and tick()).
// Mapping changes follow CiA 301: invalidate (COB-ID bit 31), sub0 = 0, entries, sub0 = n, revalidate.
// The COB-ID's CAN-id and the SYNC start value can only change while the PDO is invalid; a valid
// COB-ID on a CAN-ID that CiA 301 restricts (0x000-0x07F, 0x101-0x180, SDO, 0x6E0-0x6FF, 0x701-) is
// refused with 0x06090030.
//
// Power state machine (CiA 402), on every controlword write (SDO or RPDO): Not ready → Switch on
// disabled at boot; 0x06 → Ready to switch on; 0x07 → Switched on; 0x0F → Operation enabled (one
// state per write); 0x07 in Operation enabled → Switched on; 0x00 → Switch on disabled; 0x02 from
// Operation enabled → Quick stop active (quick stop option 6: hold zero velocity / zero torque and
// stay; 0x0F → Operation enabled, 0x00 → Switch on disabled); a fault → Fault reaction active
// (the joint brakes at once, see "Drive protection") → Fault at the next SYNC or tick(); a rising
// edge of bit 7 in Fault → Switch on disabled (unless the fault condition persists, see
// inject_fault()). NMT state changes do not act on the power state machine.
//
// Drive protection, so that a joint comes to rest even when the master cannot reach its drive:
//   * Brake. In Fault reaction active and Fault, and while hold_brake() is on (a node that died:
//     its CAN side is gone but its servo and brake are not), the joint brakes instead of
//     free-wheeling. In CSV the demand is velocity 0 (JointDemandKind::kVelocity, 0): the velocity
//     loop stops the joint, and a braked CSV joint keeps the plant in the velocity kind when the
//     other joints hold zero velocity. In CST it is a damping torque -b·q̇ (kTorque), with
//     b = brake_damping_nms and q̇ the velocity of the drive's last sample (held over the cycle).
//     Without a mode (neither CSV nor CST) it stays torque off. This stands for a real servo's
//     fault reaction: a quick-stop ramp to zero velocity, then the holding brake (torque off would
//     leave the joint at its speed). The same brake holds whenever the
//     power stage is off (Not ready to switch on .. Switched on) if the drive has a fail-safe
//     holding brake (brake_when_disabled), and in CST quick stop (the drive stops the joint itself).
//   * SYNC loss. A drive in Operation enabled that has received a SYNC in Operation enabled and
//     then sees none for more than sync_timeout_ms (checked at every tick()) faults itself with
//     EMCY 0x8100 (communication) and brakes. The watch is armed by the first SYNC received in
//     Operation enabled (a drive enabled before the master's first SYNC is not timed out) and
//     disarmed when the drive leaves Operation enabled.
//
// The damping default, b = 5e4 N·m·s/rad: with the torque held over T = 1 ms and H* q̈ = -b q̇, the
// joint velocities evolve per cycle as q̇(k+1) ≈ (I - T b H*⁻¹) q̇(k), whose eigenvalues are
// 1 - T b / λ_i(H*). For the paper robot (H* diagonal 420..1441 kg·m², smallest eigenvalue
// λ_min = 109 kg·m²) that is stable for b < 2 λ_min / T = 2.18e5 and free of sign flips for
// b <= λ_min / T = 1.09e5; b = 5e4 keeps a factor 2 below the latter (configurations whose λ_min
// drops to 50 kg·m² still decay monotonically) and stops the slowest mode with a time constant
// λ_max / b ≈ 52 ms. Measured on the paper robot (tests/unit/emulators/test_bus_plant.cpp): the
// slowest mode decays by 0.981 per ms (λ_max ≈ 2640 kg·m²), ‖q̇‖ falls below 1e-3 of its value in
// 169 ms and never grows; with b = 3e5 the fastest mode flips sign by -1.754 per cycle (predicted
// 1 - T b / 109 = -1.752). The torque is -b·q̇: 5 kN·m at 0.1 rad/s (the plant's torque limit
// applies; a real drive's peak torque would make the stop a ramp).
// Statusword = statusword_for(state) | bit 9 remote (always) | bit 4 voltage enabled (Ready to
// switch on, Switched on, Operation enabled, Quick stop active): 0x0240, 0x0231, 0x0233, 0x0237,
// 0x0217, fault reaction 0x021F, fault 0x0208.
#include <array>
#include <cstdint>

#include "ff/hal/canopen/profile.hpp"
#include "ff/sim/drives/canopen_slave.hpp"

namespace ff::sim {

// What the joint does to the physics.
enum class JointDemandKind : std::uint8_t {
  kOff,       // torque off, the joint free-wheels (not Operation enabled, or no CSV/CST mode)
  kVelocity,  // CSV: follow `value` rad/s
  kTorque,    // CST: apply `value` N·m
};
struct JointDemand {
  JointDemandKind kind = JointDemandKind::kOff;
  double value = 0.0;  // rad/s or N·m, the quantized target (0x60FF / 0x6071 scaled)
};

// One measurement of the joint, after the physics step.
struct JointSample {
  double position = 0.0;  // rad
  double velocity = 0.0;  // rad/s
  double torque = 0.0;    // N·m, applied over the last step
};

enum class VelocityFeedback : std::uint8_t {
  kQuantized,          // 0x606C = the true velocity rounded to the profile unit (10 nrad/s)
  kEncoderDifference,  // 0x606C = difference of 0x6064 between publishes / their time difference
};

struct Cia402DriveConfig {
  std::uint8_t node_id = hal::canopen::kFirstJointNode;
  std::uint32_t rated_torque_mnm = hal::canopen::kDefaultRatedTorqueMnm;  // default of 0x6076
  VelocityFeedback velocity_feedback = VelocityFeedback::kQuantized;
  NodeIdentity identity{0x00000F1F, 0x00000402, 0x00010000, 0};
  // Brake in CST (see "Drive protection"): damping torque -b·q̇, N·m·s/rad, >= 0.
  double brake_damping_nms = 5e4;
  // SYNC loss: fault with EMCY 0x8100 after this long without SYNC in Operation enabled; 0: off.
  std::uint32_t sync_timeout_ms = 5;
  // The holding brake is engaged whenever the power stage is off (Not ready to switch on, Switch on
  // disabled, Ready to switch on, Switched on), as a fail-safe brake is; false (the default, a
  // drive without a holding brake): torque off, the joint free-wheels. Either way nothing moves a
  // joint at rest. The runs of `freefloat run` model drives with brakes (tools/run/setup).
  bool brake_when_disabled = false;
  bool fd_pdos = false;  // TPDOs on CAN FD frames with bit-rate switch (an FD bus)
};

class Cia402Drive : public CanopenSlave {
 public:
  static constexpr int kPdoCount = 2;      // RPDO1/2, TPDO1/2
  static constexpr int kMaxMapEntries = 8;

  Cia402Drive(hal::CanPort& port, const Cia402DriveConfig& config);

  // After the physics has advanced: takes the joint's measurement (0x6064, 0x606C, 0x6077) and, in
  // operational, sends the TPDOs due at the last SYNC (each at most once per SYNC), then any
  // event-driven TPDO whose data changed.
  void publish(const JointSample& sample, std::uint64_t now_ns);
  // A drive fault (e.g. 0x2300 over-current, 0x7305 encoder): EMCY [code, error register], error
  // register bit 0 (+ the class bit of the code), 0x603F = code, Fault reaction active → Fault.
  // With `persistent`, the fault condition stays until clear_fault_condition(): a fault reset
  // meanwhile leaves the drive in Fault (CiA 402: the reset acts only once the cause is gone).
  void inject_fault(std::uint16_t code, bool persistent = false);
  void clear_fault_condition() { fault_condition_ = false; }
  // The drive leaves Operation enabled (or any switched-on state) for Switch on disabled by
  // itself, without a fault bit and without EMCY (e.g. a safe-torque-off input).
  void leave_operation();
  // The brake holds whatever the state (a node that died, see "Drive protection"); off: released.
  void hold_brake(bool on) { brake_hold_ = on; }
  // Stuck encoder: from the next publish() on, 0x6064 stays at that sample's position (the joint
  // moves on);
  // with kEncoderDifference feedback 0x606C then reads 0. Off: the encoder reads the joint again.
  void set_stuck_encoder(bool on);

  // ---- to the physics ----
  [[nodiscard]] JointDemand demand() const;
  [[nodiscard]] bool enabled() const { return demand().kind != JointDemandKind::kOff; }
  [[nodiscard]] double command() const { return demand().value; }
  [[nodiscard]] hal::canopen::OperationMode mode() const { return static_cast<hal::canopen::OperationMode>(mode_); }

  // ---- inspection ----
  [[nodiscard]] hal::canopen::DriveState drive_state() const { return state_; }
  [[nodiscard]] std::uint16_t statusword() const;
  [[nodiscard]] std::uint16_t controlword() const { return controlword_; }
  [[nodiscard]] std::int32_t position_actual() const { return position_counts_; }
  [[nodiscard]] std::int32_t velocity_actual() const { return velocity_actual_; }
  [[nodiscard]] std::int16_t torque_actual() const { return torque_actual_; }
  [[nodiscard]] std::uint32_t rated_torque_mnm() const { return rated_torque_mnm_; }
  [[nodiscard]] std::uint16_t error_code() const { return error_code_; }
  // The measurement saturated its integer object (position beyond ±2^31 counts, ...), since boot.
  [[nodiscard]] std::uint64_t saturations() const { return saturations_; }
  [[nodiscard]] bool brake_held() const { return brake_hold_; }
  [[nodiscard]] bool encoder_stuck() const { return stuck_; }
  [[nodiscard]] bool fault_condition() const { return fault_condition_; }
  // Faults the drive raised itself on SYNC loss, since construction.
  [[nodiscard]] std::uint64_t sync_timeouts() const { return sync_timeouts_; }
  [[nodiscard]] const Cia402DriveConfig& config() const { return config_; }

 protected:
  std::uint32_t od_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) override;
  std::uint32_t od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                         bool size_indicated) override;
  void on_frame(const hal::CanFrame& frame) override;
  void on_sync(std::uint8_t counter) override;
  void on_nmt_state(hal::canopen::NmtState from, hal::canopen::NmtState to) override;
  void on_reset_communication() override;
  void on_reset_application() override;
  void on_tick(std::uint64_t now_ns) override;

 private:
  struct Mapping {
    std::uint8_t count = 0;
    std::array<std::uint32_t, kMaxMapEntries> entry{};
    [[nodiscard]] std::uint8_t bytes() const;
  };
  struct Rpdo {
    std::uint32_t cob_id = 0;
    std::uint8_t type = 0xFF;
    Mapping map;
    bool pending = false;  // synchronous: received since the last SYNC
    std::array<std::uint8_t, 8> data{};
  };
  struct Tpdo {
    std::uint32_t cob_id = 0;
    std::uint8_t type = 0xFF;
    std::uint16_t inhibit_100us = 0;
    std::uint16_t event_timer_ms = 0;
    std::uint8_t sync_start = 0;
    Mapping map;
    bool started = false;    // the SYNC countdown has begun (SYNC start value seen)
    std::uint8_t remaining = 0;
    bool due = false;        // to be sent at the next publish()
    bool sent_once = false;  // change detection for types 0, 0xFE, 0xFF
    std::array<std::uint8_t, 8> last{};
  };

  // Variables of the 0x6000 area. value: raw bits, sign-extended for the signed ones.
  std::uint32_t var_read(std::uint16_t index, std::uint8_t& size) const;
  // kAbortNoObject if `index` is not one of them.
  std::uint32_t var_write(std::uint16_t index, std::uint32_t value, std::uint8_t size, bool size_indicated);
  std::uint32_t pdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const;
  std::uint32_t pdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                          bool size_indicated);
  // The communication parameters of one PDO: exactly one of `rpdo` and `tpdo` is set, and `sub` is
  // one that the PDO has.
  std::uint32_t pdo_communication_write(Rpdo* rpdo, Tpdo* tpdo, std::uint8_t sub, std::uint32_t value,
                                        std::uint8_t size, bool size_indicated);
  std::uint32_t pdo_cob_id_write(Rpdo* rpdo, Tpdo* tpdo, std::uint32_t value, std::uint8_t size, bool size_indicated);
  // Inhibit time (sub 3), event timer (sub 5) and SYNC start value (sub 6) of a TPDO.
  static std::uint32_t tpdo_timing_write(Tpdo& tpdo, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                         bool size_indicated);
  // The mapping of a PDO whose COB-ID is `valid` or not; `rpdo` is the PDO if it is an RPDO.
  static std::uint32_t pdo_mapping_write(Mapping& map, bool valid, bool transmit, Rpdo* rpdo, std::uint8_t sub,
                                         std::uint32_t value, std::uint8_t size, bool size_indicated);
  // 0 if `entry` can be mapped (into a TPDO if `transmit`, else an RPDO), else the abort code.
  static std::uint32_t check_entry(std::uint32_t entry, bool transmit);
  void apply_controlword(std::uint16_t cw);
  void complete_fault_reaction();
  void unpack(const Mapping& map, const std::uint8_t* data);
  std::uint8_t pack(const Mapping& map, std::uint8_t* data) const;
  void send_tpdo(Tpdo& t);
  void service_event_tpdos();

  const Cia402DriveConfig config_;
  std::array<Rpdo, kPdoCount> rpdo_{};
  std::array<Tpdo, kPdoCount> tpdo_{};

  hal::canopen::DriveState state_ = hal::canopen::DriveState::kNotReadyToSwitchOn;
  std::uint16_t controlword_ = 0;
  std::int8_t mode_ = 0;
  std::int32_t target_velocity_ = 0;   // 0x60FF as written
  std::int16_t target_torque_ = 0;     // 0x6071 as written
  std::int32_t applied_velocity_ = 0;  // latched at SYNC: what the joint follows
  std::int16_t applied_torque_ = 0;
  std::uint32_t rated_torque_mnm_ = 0;
  std::uint16_t error_code_ = 0;
  std::int32_t position_counts_ = 0;
  std::int32_t velocity_actual_ = 0;
  std::int16_t torque_actual_ = 0;
  bool have_previous_sample_ = false;
  std::int32_t previous_counts_ = 0;
  std::uint64_t previous_sample_ns_ = 0;
  std::uint64_t saturations_ = 0;
  // ---- protection and injected faults ----
  double last_velocity_ = 0.0;  // rad/s, of the last sample (the brake's q̇)
  bool brake_hold_ = false;
  bool stuck_ = false;
  bool stuck_latch_ = false;
  std::int32_t stuck_counts_ = 0;
  bool fault_condition_ = false;
  bool sync_armed_ = false;
  std::uint64_t last_sync_ns_ = 0;
  std::uint64_t sync_timeouts_ = 0;
};

// The class bit of an EMCY error code in the error register 0x1001 (bit 0 generic always set).
std::uint8_t error_register_for(std::uint16_t emcy_code);

}  // namespace ff::sim
