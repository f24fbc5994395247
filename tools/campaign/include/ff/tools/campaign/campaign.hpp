#pragma once
// A Monte Carlo dispersion campaign: a base scenario, the parameters to disperse with their
// distributions, the input modes each run is flown in, and the requirements a run must meet, as
// read from the campaign YAML (sim/campaigns/*.yaml). Host code. Every loader error names the
// file and the field.
//
// The campaign file:
//   name: paper_model_error
//   scenario: ../scenarios/paper.yaml      # relative to the campaign file
//   modes: [torque, velocity]              # each run is flown in each (default: the scenario's)
//   drive: ideal | pi                      # the velocity drive (default: the scenario's)
//   bus: virtual | direct                  # default virtual (faults and sensor noise need it)
//   duration: 15                           # s, overrides the scenario's (optional)
//   sampling: random | latin_hypercube     # default random
//   parameters:                            # name: distribution
//     link.object.mass_factor: {dist: normal, mean: 1, sd: 0.1, min: 0.8, max: 1.2}
//     link.object.com_x: {dist: uniform, min: -0.14, max: 0.14}
//     drive.joint*.friction_viscous: {dist: uniform, min: 0, max: 50}   # * = every joint, each its own draw
//     fault.kind: {dist: choice}           # one of fault_kinds, equally likely (or values: [names])
//   fault_kinds:                           # what fault.kind draws from
//     - {name: drive_fault, fault: {type: drive_fault, node: joint2}, detect: emcy, within_ms: 1,
//        final_mode: disabled}
//   requirements:                          # what report checks every run against (all optional)
//     max_position_error_m: 0.03           # max ‖e_P‖ over the motion (t <= t_f)
//     position_error_at_tf_m: 0.001
//     position_error_at_end_m: 0.001
//     torque_within_limits: true           # max |τ_i| <= the drive's torque limit
//     velocity_within_limits: true         # max |q̇_i| <= the URDF velocity limit
//     final_mode: nominal                  # a fault kind's final_mode replaces it in its runs
//
// Distributions: normal (mean, sd; min/max truncate it), uniform (min, max), choice (values: a
// list of numbers, or for fault.kind of fault kind names; equally likely). The parameters, and
// what their value means, are listed in parameter_help() (and docs/campaigns.md).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ff/sim/faults/fault_spec.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff::campaign {

enum class Distribution { kNormal, kUniform, kChoice };

// What a parameter acts on.
enum class Target {
  kLinkMassFactor,      // link <name>: its mass × value
  kLinkInertiaFactor,   // ... its inertia × value (all three principal moments)
  kLinkIxxFactor, kLinkIyyFactor, kLinkIzzFactor,  // ... one moment (about the inertial frame's axis) × value
  kLinkComX, kLinkComY, kLinkComZ,                 // ... its centre of mass moved by value, m, link frame
  kInitialQDeg,         // joint <j>: q0 + value, deg (the firmware starts from it too: it is measured)
  kBaseRotXDeg, kBaseRotYDeg, kBaseRotZDeg,  // the base's initial attitude turned by value, deg, about Σ_I's axis
  kPiKpFactor, kPiKiFactor,                  // joint <j>: the PI velocity loop's gain × value
  kFrictionViscous,     // joint <j>: viscous friction, N·m·s/rad (>= 0)
  kFrictionCoulomb,     // joint <j>: Coulomb friction, N·m (>= 0)
  kNavPositionNoise, kNavAttitudeNoise, kNavVelocityNoise, kNavAngularVelocityNoise,  // densities (>= 0)
  kNavPositionBias, kNavAttitudeBias, kNavVelocityBias, kNavAngularVelocityBias,      // one axis (`axis`)
  kFaultKind,           // which of fault_kinds is injected
  kFaultAt,             // when it starts, s after frame 0
  kBusJitterUs,         // frame timing jitter on the virtual bus, us (>= 0)
};

struct Parameter {
  std::string name;  // as in the file, with a joint's * replaced by its number (drive.joint2.pi_kp_factor)
  Distribution dist = Distribution::kUniform;
  double mean = 0.0, sd = 0.0;                                 // normal
  double min = -std::numeric_limits<double>::infinity();       // uniform; normal: truncation
  double max = std::numeric_limits<double>::infinity();
  std::vector<double> values;        // choice of numbers
  std::vector<std::string> labels;   // choice of fault kinds (fault.kind): their names
  Target target = Target::kLinkMassFactor;
  std::string link;   // link targets
  int joint = -1;     // joint targets, 0-based
  int axis = 0;       // link CoM / base rotation / nav bias: 0, 1, 2 = x, y, z
  bool truncated() const { return min > -std::numeric_limits<double>::infinity() || max < std::numeric_limits<double>::infinity(); }
};

// A fault the fault.kind parameter may draw, and what the fault protection must do about it.
struct FaultKind {
  std::string name;
  sim::FaultSpec fault;       // its `at` is fault.at's draw if the campaign disperses it
  std::string detect;         // the fault that must be detected, or any of "a|b|c" ("" : none must)
  double within_ms = -1.0;    // detection bound from the fault's start (< 0: not timed)
  std::string final_mode;     // the mode the run must end in ("" : the requirements')
};

struct Requirements {
  std::optional<double> max_position_error_m, position_error_at_tf_m, position_error_at_end_m;
  bool torque_within_limits = false, velocity_within_limits = false;
  std::string final_mode;  // "" : not checked
};

struct CampaignSpec {
  std::string name;
  std::string file;            // the campaign YAML
  std::string scenario_file;   // the base scenario, as resolved (absolute)
  std::vector<description::Mode> modes;
  std::optional<description::VelocityDrive> drive;
  tools::Bus bus = tools::Bus::kVirtual;
  std::optional<double> duration;
  bool latin_hypercube = false;
  std::vector<Parameter> parameters;  // in the file's order, `*` expanded per joint
  std::vector<FaultKind> fault_kinds;
  Requirements requirements;
  description::Scenario base;  // the base scenario, loaded (its duration overridden if given)
};

// Loads the campaign file and its base scenario. The scenario path is relative to the campaign
// file unless `scenario_dir` is given (a planned campaign's copy: the original file's directory).
bool load_campaign(const std::string& path, CampaignSpec& out, std::string& error,
                   const std::string& scenario_dir = "");

// The parameters a campaign may disperse, one line each, for `freefloat campaign --help` and the docs.
const char* parameter_help();

}  // namespace ff::campaign
