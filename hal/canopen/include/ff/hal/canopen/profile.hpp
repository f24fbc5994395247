#pragma once
// freefloat's CANopen profile: which node-ids, PDO mappings and units the master and the
// emulators agree on, and the frame layout of the navigation node. One place, shared by both sides
// and by the bus-load tool, so that the schedule that is analysed is the schedule that runs.
//
// Units of every integer object (see also README, "CAN units"):
//   0x6064 position actual   INT32  counts, kCountsPerRevolution = 2^20 per turn (6.0e-6 rad)
//   0x606C velocity actual   INT32  10 nrad/s (1e-8 rad/s), range ±21.47 rad/s. Fine on purpose:
//                                   Eq. (5) steps the command by T1·H*⁻¹(τ_d − C*) each ms, and at the
//                                   start of a path that step is far below 1 µrad/s (see README)
//   0x60FF target velocity   INT32  10 nrad/s
//   0x6071 target torque     INT16  per mille of the rated torque 0x6076 (CiA 402)
//   0x6077 torque actual     INT16  per mille of 0x6076
//   0x6076 rated torque      UINT32 mN·m
//   nav position             INT32  µm (1e-6 m), range ±2147 m
//   nav attitude             INT32  x, y, z of the unit quaternion with w >= 0, in units of 2^-31
//   nav angular velocity     INT16  1e-5 rad/s, range ±0.327 rad/s (saturates, flagged)
//   nav linear velocity      INT16  1e-5 m/s, range ±0.327 m/s (saturates, flagged)
#include <cmath>
#include <cstdint>
#include <limits>

#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/link_health.hpp"

namespace ff::hal::canopen {

// ---- Buses ----
// The master serves at most kMaxBuses CAN buses (one port each, each with its own SYNC).
inline constexpr int kMaxBuses = kMaxCanBuses;
// The highest CANopen node-id (CiA 301).
inline constexpr std::uint8_t kMaxNodeId = 127;

// ---- Node-ids ----
// Joint i (0-based) is node kFirstJointNode + i. The navigation node uses two node-ids' TPDO
// COB-IDs: its five frames are TPDO1..4 of kNavNode and TPDO1 of kNavNode + 1.
inline constexpr std::uint8_t kFirstJointNode = 1;
inline constexpr std::uint8_t kNavNode = 32;
inline constexpr int kNavFrames = 5;
constexpr std::uint32_t nav_frame_id(int frame, std::uint8_t nav_node = kNavNode) {
  return frame < 4 ? tpdo_id(frame + 1, nav_node) : tpdo_id(1, static_cast<std::uint8_t>(nav_node + 1));
}

// ---- Scaling ----
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kCountsPerRevolution = 1048576.0;  // 2^20
inline constexpr double kRadPerCount = 2.0 * kPi / kCountsPerRevolution;
inline constexpr double kRadPerSecondPerUnit = 1e-8;
inline constexpr double kNavMetresPerUnit = 1e-6;
inline constexpr double kNavQuaternionPerUnit = 1.0 / 2147483648.0;  // 2^-31
inline constexpr double kNavRatePerUnit = 1e-5;                      // rad/s and m/s

// Round to nearest, saturating; `saturated` is set when the value did not fit (NaN saturates to 0).
template <typename Int>
constexpr Int to_fixed(double value, double unit, bool& saturated) {
  const double scaled = value / unit;
  constexpr double lo = static_cast<double>(std::numeric_limits<Int>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());
  if (!(scaled == scaled)) {
    saturated = true;
    return 0;
  }
  if (scaled <= lo) {
    saturated = true;
    return static_cast<Int>(lo);
  }
  if (scaled >= hi) {
    saturated = true;
    return static_cast<Int>(hi);
  }
  return static_cast<Int>(scaled < 0 ? scaled - 0.5 : scaled + 0.5);
}

// Torque in per mille of the rated torque (mN·m).
constexpr double per_mille_unit(std::uint32_t rated_torque_mnm) { return static_cast<double>(rated_torque_mnm) * 1e-6; }

// ---- The PDO mapping (same for every joint) ----
// TPDO1, every SYNC:          velocity actual 0x606C (INT32), statusword 0x6041 (UINT16)  6 bytes
// TPDO2, every 10th SYNC:     position actual 0x6064 (INT32), torque actual 0x6077 (INT16) 6 bytes,
//                             staggered by SYNC counter: joint i at counter kTpdo2FirstCounter + i
// RPDO1, CSV (velocity input): target velocity 0x60FF (INT32), applied at the next SYNC  4 bytes
// RPDO1, CST (torque input):   target torque 0x6071 (INT16), applied at the next SYNC    2 bytes
// RPDO2, event-driven:        controlword 0x6040 (UINT16)                                2 bytes
// SYNC carries a counter 1..kSyncCounterOverflow (0x1019); counter 1 is the outer-law frame.
inline constexpr std::uint8_t kSyncCounterOverflow = 10;
inline constexpr std::uint8_t kTpdo2FirstCounter = 6;  // joints' TPDO2 at counters 6, 7, 8 (just before the outer frame)
// The SYNC counter at which joint j sends its TPDO2: kTpdo2FirstCounter + j, wrapped into 1..10.
constexpr std::uint8_t tpdo2_counter(int joint) {
  return static_cast<std::uint8_t>((kTpdo2FirstCounter - 1 + joint) % kSyncCounterOverflow + 1);
}
inline constexpr std::uint8_t kNavFirstCounter = 1;    // nav frames at counters 1..5 (sampled at counter 1)
inline constexpr std::uint8_t kTpdo1Length = 6;
inline constexpr std::uint8_t kTpdo2Length = 6;
inline constexpr std::uint8_t kRpdoVelocityLength = 4;
inline constexpr std::uint8_t kRpdoTorqueLength = 2;
inline constexpr std::uint8_t kRpdoControlwordLength = 2;
inline constexpr std::uint16_t kHeartbeatPeriodMs = 100;  // every node's 0x1017
inline constexpr std::uint32_t kDefaultRatedTorqueMnm = 100000;  // 100 N·m

inline constexpr std::uint32_t kTpdo1Map[] = {mapping_entry(object::kVelocityActual, 0, 32), mapping_entry(object::kStatusword, 0, 16)};
inline constexpr std::uint32_t kTpdo2Map[] = {mapping_entry(object::kPositionActual, 0, 32), mapping_entry(object::kTorqueActual, 0, 16)};
inline constexpr std::uint32_t kRpdoVelocityMap[] = {mapping_entry(object::kTargetVelocity, 0, 32)};
inline constexpr std::uint32_t kRpdoTorqueMap[] = {mapping_entry(object::kTargetTorque, 0, 16)};
inline constexpr std::uint32_t kRpdo2Map[] = {mapping_entry(object::kControlword, 0, 16)};

// ---- Navigation frames (node kNavNode), sent after SYNC counters 1..5, all from one sample ----
// frame 0: position x, y       INT32, INT32
// frame 1: position z, quat x  INT32, INT32
// frame 2: quat y, quat z      INT32, INT32
// frame 3: ω x, y, z (INT16 ×3), sample counter (UINT8), flags (UINT8: bit 0 saturated, bit 1 invalid)
// frame 4: v x, y, z (INT16 ×3), sample counter (UINT8)                                      7 bytes
inline constexpr std::uint8_t kNavFrameLength[kNavFrames] = {8, 8, 8, 8, 7};
inline constexpr std::uint8_t kNavFlagSaturated = 0x01;
inline constexpr std::uint8_t kNavFlagInvalid = 0x02;

}  // namespace ff::hal::canopen
