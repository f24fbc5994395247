#pragma once
// The stored configuration: everything the host derives from a scenario for the firmware (the
// CANopen master's, the executive's and the fault protection's configuration, and the robot's
// constant model), as one binary block that a target reads with an allocation-free reader. The
// firmware never parses YAML or URDF: `freefloat config` writes this block
// (tools/run/stored_config_writer.hpp); the bare-metal image reads it through semihosting
// (inside the replay input), a Linux target from a file.
//
// All integers little-endian, doubles as their IEEE-754 bits in a little-endian u64
// (byte_reader.hpp), matrices row by row, N = the number of joints:
//   header:     magic "FFCONFIG", u32 version (5), u32 joints N, u8 mode (0 torque, 1 velocity)
//   master:     u32 rated_torque_mnm, u8 navigation_node (0 or 1), u32 boot_timeout_ms,
//               u32 sdo_timeout_ms, u32 enable_timeout_ms, u32 heartbeat_consumer_ms,
//               f64 cycle_period_s, u16 heartbeat_period_ms,
//               buses: u8 bus_count, per joint {u8 node-id, u8 bus}, u8 nav node-id, u8 nav bus,
//               u8 fd_buses (bit b: bus b's PDOs on CAN FD)
//   executive:  f64 inner_period, i32 minor_frames_per_outer,
//               f64 kp, ko, k_lv[9], k_av[9], alpha_l, alpha_a, beta_l, beta_a,
//               f64 displacement[3], duration, rotation_axis[3], rotation_angle,
//               u8 task_rows (bit r: row r of J*), u8 null_space form (0 none, 1 joint damping,
//               2 projected), f64 damping[N], singular_eigenvalue, u8 reaction (0 or 1),
//               f64 attitude_gain, reaction_damping
//   controller: u32 warmup_cycle_limit
//   commands:   f64 max_duration_s, quaternion_tolerance, reach_margin, dls_damping, i32 per_cycle
//   node:       u8 node_id (0: the controller is no node of its own), u8 bus, u16 heartbeat_ms,
//               u8 telemetry_every, u32 serial (BusNodeConfig, bus_node.hpp)
//   faults:     f64 position_min[N], position_max[N], velocity_max[N], torque_max[N], command_max[N],
//               u64 joint_stale_ns, u64 nav_stale_ns, f64 encoder_tolerance_rad,
//               f64 implausible_joint_rate, nav_position_limit_m, implausible_base_speed,
//               implausible_base_rate, i32 slip_run_limit, f64 rest_velocity_rad_s, hold_damping,
//               i32 rest_frames, u64 safe_hold_timeout_ns
//   model:      base {f64 mass, com[3], inertia[9]}; per joint {rotation[9], translation[3], axis[3],
//               mass, com[3], inertia[9]}; end effector {rotation[9], translation[3]}
//   magic "CEND"
// A limit without a bound is +infinity (position_min: -infinity); no other value may be infinite,
// and none may be NaN. The mode is stored once: the master's (CSV or CST) and the executive's
// follow it. What is not stored is the wiring the application does itself (the executive's ports).
//
// The reader checks every value against the range the firmware accepts, so a configuration it
// returns passes Executive::init(): it refuses a truncated block, another joint count, a value
// that is NaN or infinite where it may not be, and one out of its range (a non-positive period,
// mass or timeout, gains that are not positive definite, a rotation that is not orthonormal, a
// controller node-id above 127 or taken by a joint or the navigation node, its bus beyond
// bus_count or a telemetry_every outside 1..240, ...),
// with a static message naming the field.
#include <cstdint>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/model/model_params.hpp"

namespace ff::app {

inline constexpr char kConfigMagic[8] = {'F', 'F', 'C', 'O', 'N', 'F', 'I', 'G'};
inline constexpr char kConfigEndMagic[4] = {'C', 'E', 'N', 'D'};
inline constexpr std::uint32_t kConfigVersion = 5;

struct StoredConfigHeader {
  std::uint32_t version = 0;
  std::uint32_t joints = 0;
  std::uint8_t mode = 0;  // 0 torque, 1 velocity
};

// Reads the header. False: not a stored configuration (magic), a version this firmware does not
// read, or the input ended. The caller picks N from h.joints (or refuses it) before read_config.
bool read_config_header(Reader& in, StoredConfigHeader& h);

// After the header: fills `config` (executive, faults, master, warm-up limit, command limits, the
// controller's node) and `params`. False
// with `error` set to a static string naming what is wrong (the block truncated, a joint count
// other than N, a mode other than 0 or 1, a non-finite or out-of-range value); `config` and
// `params` are then unspecified.
template <int N>
bool read_config(Reader& in, const StoredConfigHeader& h, ControllerConfig<N>& config, model::ModelParams<N>& params,
                 const char*& error);

}  // namespace ff::app
