#pragma once
// A scenario: robot, initial state, path, gains, rates, mode, drive model and duration, as read from
// YAML. Host code. Every loader error names the file and the field that is wrong.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ff/sim/faults/fault_spec.hpp"
#include "ff/tools/description/bus_layout.hpp"
#include "ff/tools/description/robot_description.hpp"

namespace ff::description {

struct InitialState {
  std::array<double, 3> base_position{0, 0, 0};          // origin of Σ_B in Σ_I, m
  std::array<double, 4> base_attitude_wxyz{1, 0, 0, 0};  // normalised on load
  std::vector<double> q;                                 // rad (YAML: q_deg or q_rad)
  std::vector<double> dq;                                // rad/s, defaults to zeros
  // The base twist is always chosen so that the system momentum is zero (the paper's setting),
  // unless base_velocity/base_angular_velocity are given explicitly.
  std::optional<std::array<double, 3>> base_velocity;
  std::optional<std::array<double, 3>> base_angular_velocity;
};

struct PathSpec {
  std::array<double, 3> displacement{0, 0, 0};  // of the point of interest, Σ_I, m
  double duration = 0.0;                        // t_f, s, > 0
  // Orientation: "hold" (keep the initial orientation) or "slerp" to rotation_axis_angle.
  std::string orientation = "hold";
  std::array<double, 3> rotation_axis{0, 0, 1};  // Σ_I, for slerp
  double rotation_angle = 0.0;                   // rad, for slerp
};

// One item of a scenario's command timeline (`commands:`).
struct TimedCommandSpec {
  double at = 0.0;              // s after frame 0 of the run
  std::string command;          // goto | hold | stop | acknowledge | recover | abort
  // goto only:
  bool relative = false;        // frame: absolute (default) | relative
  std::array<double, 3> position{0, 0, 0};          // m, Σ_I: the target, or the displacement
  bool keep_orientation = true;                     // orientation: keep (default)
  std::array<double, 4> orientation_wxyz{1, 0, 0, 0};  // absolute: the target (normalised on load)
  std::array<double, 3> rotation_axis{0, 0, 1};     // relative: the turn's axis (normalised)
  double rotation_angle = 0.0;                      // relative: rad
  double duration = 0.0;                            // t_f, s, > 0
};

// The self-motion term of a redundant arm (firmware/control/null_space.hpp), `gains.null_space`.
struct NullSpaceSpec {
  std::string form = "none";          // none | joint_damping | projected
  std::vector<double> damping;        // k_i, 1/s per joint, >= 0 (empty: form none)
  double singular_eigenvalue = 1e-3;  // λ_ε, > 0
  bool reaction = false;              // `reaction:` given (projected form only)
  double attitude_gain = 0.0;         // K_φ, 1/s, >= 0
  double reaction_damping = 1e-3;     // δ, > 0
};

struct GainSpec {
  double kp = 0, ko = 0;
  std::array<double, 3> k_lv{0, 0, 0};  // diagonal of K_LV
  std::array<double, 3> k_av{0, 0, 0};  // diagonal of K_AV
  double alpha_l = 0, alpha_a = 0;      // >= 0
  double beta_l = 0, beta_a = 0;        // in [0, 1]
  // The rows of J* the law acts on, bit r = row r (vx, vy, vz, wx, wy, wz); `gains.task_rows`.
  std::uint8_t task_rows = 0x3F;
  NullSpaceSpec null_space;
};

struct RateSpec {
  double outer_period = 0.01;   // T, s
  double inner_period = 0.001;  // T1, s; T must be a whole multiple of T1
  double physics_dt = 1e-4;     // s; T1 must be a whole multiple of it
};

enum class Mode { kTorque, kVelocity };
enum class VelocityDrive { kIdeal, kPi };

struct DriveSpec {
  VelocityDrive velocity_drive = VelocityDrive::kIdeal;
  std::vector<double> torque_limit;  // N·m per joint, > 0 (default: the URDF effort limit where
                                     // given, else 1e9 = no limit)
  std::vector<double> pi_kp;         // per joint, N·m·s/rad, > 0 (required for the PI drive)
  std::vector<double> pi_ki;         // per joint, N·m/rad, >= 0 (required for the PI drive)
  // The plant's joint friction (sim::DriveConfig; the firmware does not know it), per joint; empty:
  // none. YAML drives.friction_viscous (N·m·s/rad, >= 0), drives.friction_coulomb (N·m, >= 0),
  // drives.friction_velocity_scale (rad/s, > 0: the tanh regularisation of the Coulomb term).
  std::vector<double> friction_viscous;
  std::vector<double> friction_coulomb;
  double friction_velocity_scale = 1e-3;
};

// `navigation:` (optional): the navigation node's errors (sim::NavigationErrorModel, whose
// equations apply): biases per axis, white-noise densities, the generator's seed. All zero: none.
// Only the CAN runs have the navigation node; a --bus direct run refuses a model that is not zero.
struct NavigationErrorSpec {
  std::array<double, 3> position_bias{};          // m, Σ_I
  std::array<double, 3> attitude_bias{};          // rad, rotation vector in Σ_B
  std::array<double, 3> velocity_bias{};          // m/s, Σ_I
  std::array<double, 3> angular_velocity_bias{};  // rad/s, Σ_I
  double position_noise_density = 0.0;            // m/√Hz, >= 0
  double attitude_noise_density = 0.0;            // rad/√Hz, >= 0
  double velocity_noise_density = 0.0;            // m/s/√Hz, >= 0
  double angular_velocity_noise_density = 0.0;    // rad/s/√Hz, >= 0
  std::uint64_t seed = 0;

  // The YAML field of the first value that is not zero ("navigation.position_bias", ...), or
  // nullptr if the model is all zero (the seed not counted).
  [[nodiscard]] const char* first_active_field() const;
};

struct Scenario {
  std::string name;
  std::string source_file;  // the YAML file this came from
  RobotDescription robot;   // loaded from the URDF the scenario names
  InitialState initial;
  // `path:` the run's first motion (command 0). A scenario with `commands:` may leave it out:
  // command 0 is then a hold of the initial pose that ends at once, and the arm holds that pose
  // until the first goto.
  PathSpec path;
  std::vector<TimedCommandSpec> commands;  // `commands:`, in time order
  GainSpec gains;
  RateSpec rates;
  Mode mode = Mode::kTorque;
  DriveSpec drives;
  double duration = 0.0;  // simulated time, s, > 0
  // `faults:` (optional), in the file's order; see load_scenario() for the keys.
  std::vector<sim::FaultSpec> faults;
  // `bus:` (optional): the CAN bus layout; without it default_bus_layout() of the robot's joints.
  BusLayout bus;
  // `bus_jitter_us:` and `bus_jitter_seed:` (optional, top level: they apply to whichever layout
  // the run has, `bus:`, --bus-file or the default): every frame a node hands to a virtual bus is
  // ready a delay uniform in [0, bus_jitter_s] later (hal::sim::VirtualCanBusConfig::jitter_ns),
  // each bus with its own stream derived from the seed. 0: none. In [0, rates.inner_period].
  // Only the in-process virtual bus models it: other runs refuse a nonzero jitter.
  double bus_jitter_s = 0.0;
  std::uint64_t bus_jitter_seed = 0;
  NavigationErrorSpec navigation;
  // The plant's own robot, when it differs from the firmware's model (a dispersed plant: masses,
  // inertias, lengths): the simulator builds its dynamics from this, the firmware its model, fault
  // limits and configuration from `robot`. Set in code (no YAML key); it must have robot's joints,
  // by count and name in order (check_plant_robot()). Empty: the plant is `robot`.
  std::optional<RobotDescription> plant_robot;
};

// The robot the simulated plant is built from: plant_robot if set, else robot.
const RobotDescription& plant_robot_of(const Scenario& s);
// plant_robot, if set, has robot's joint count and joint names in order; else false and `error`
// names the scenario, the robot and the first difference.
bool check_plant_robot(const Scenario& s, std::string& error);

// "torque" / "velocity" and "ideal" / "pi", as in the YAML (e.g. for a --mode option).
bool parse_mode(const std::string& text, Mode& out);
bool parse_velocity_drive(const std::string& text, VelocityDrive& out);
const char* to_string(Mode mode);
const char* to_string(VelocityDrive drive);

// Loads and validates a scenario; the robot path in it is relative to the YAML file.
//
// `faults:` is a list of mappings, each with the keys
//   type              drop_frames | delay_frames | reorder_frames | corrupt_payload | babbling_node |
//                     stuck_encoder | drive_fault | leave_operation | node_death | nav_dropout |
//                     nav_nan | bus_error_warning | bus_error_passive | bus_off | tx_timeout (required)
//   node              joint1..jointN | navigation | firmware (required; the controller faults
//                     bus_* and tx_timeout must name firmware, and only they may)
//   at, duration      s after frame 0 of the run (at >= 0, before the end of the run; duration
//                     >= 0, 0 or absent: to the end of the run)
//   rate              [0, 1]        drop_frames, corrupt_payload
//   burst             integer >= 0  drop_frames
//   seed              integer >= 0  drop_frames, corrupt_payload
//   delay_cycles      1..1000       delay_frames
//   mask              1..255        corrupt_payload
//   can_id            0..0x7FF      babbling_node
//   frames_per_cycle  1..32         babbling_node
//   emcy_code         1..0xFFFF     drive_fault
// Integers may be written in hex (0x...). A key a type does not use, an unknown key, or a bad value
// is an error naming the file, the item and the key: "paper.yaml: faults[2].rate: must be in [0, 1]".
// On any error returns false and sets `error` to a message naming the file and the field.
//
// The plant dispersions (docs/notes/plant-dispersions.md), all optional:
//   drives.friction_viscous, drives.friction_coulomb   per joint, >= 0 (one number: every joint)
//   drives.friction_velocity_scale                     rad/s, > 0 (default 1e-3)
//   navigation: {position_bias, attitude_bias, velocity_bias, angular_velocity_bias: [x, y, z];
//                position_noise_density, attitude_noise_density, velocity_noise_density,
//                angular_velocity_noise_density: >= 0; seed: integer >= 0}
//   bus_jitter_us                                      µs, in [0, rates.inner_period]
//   bus_jitter_seed                                    integer >= 0
bool load_scenario(const std::string& path, Scenario& out, std::string& error);

// `commands:` (optional) is a list of mappings in time order, each with
//   at            s after frame 0 (>= 0, before the end of the run; not before the item before)
//   command       goto | hold | stop | acknowledge | recover | abort
//   goto only:    position [x, y, z] (m, Σ_I), duration (s, > 0), frame absolute | relative
//                 (default absolute: position is the target; relative: a displacement from where
//                 Σ_E is when the goto starts), orientation keep (default) | [w, x, y, z] (absolute)
//                 | {axis: [x, y, z], angle_deg: a} (relative)
// A command is submitted to the controller at the first frame at or after `at` once the run has
// had its first outer step, and is checked then as a command from any link is.

// Replaces the scenario's bus layout by the bus file at `path` (`--bus-file`). Its SYNC period and
// outer ratio must be the scenario's rates; on any error returns false with `error` naming the file.
bool apply_bus_file(Scenario& s, const std::string& path, std::string& error);

}  // namespace ff::description
