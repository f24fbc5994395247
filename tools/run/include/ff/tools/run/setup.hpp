#pragma once
// From a scenario to the objects of a run: the executive's configuration, the plant, the bus
// master's configuration. Shared by the one-process runner and the two processes of a CAN run.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/sim/drives/cia402_drive.hpp"
#include "ff/sim/sensors/navigation_sensor.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/description/scenario.hpp"

namespace ff::hal::sim {
class LockstepPort;
}

namespace ff::tools {

executive::ExecutiveConfig executive_config(const description::Scenario& s, description::Mode mode);
// The fault protection's limits from the robot and the scenario's drives: position limits from the
// URDF, the velocity limit from the URDF (checked on the measurement; it is also the command limit
// in velocity input), the torque limit of the scenario's drives (else the URDF effort) as the
// command limit in torque input, and 1.1 times it on the torque the drive reports (not checked with
// the ideal velocity drive, whose torque is whatever the velocity step takes).
template <int N>
fault::FaultConfig<N> fault_config(const description::Scenario& s, description::Mode mode,
                                   description::VelocityDrive drive);
// Everything the controller application is configured with, from the scenario: the executive's
// configuration, the fault protection's limits and the CANopen master's (mode and cycle period).
template <int N>
app::ControllerConfig<N> controller_config(const description::Scenario& s, description::Mode mode,
                                           description::VelocityDrive drive);
// The scenario's `commands:` as the controller's timeline: each at its frame (at / T1, rounded
// up), from the scenario's link, numbered 1, 2, ... (0 is the scenario's path).
std::vector<app::TimedCommand> command_timeline(const description::Scenario& s);
// The plant's physics step and drive model: the scenario's torque limits, PI gains and joint
// friction (drives.friction_*; none when the scenario gives none).
sim::PlantConfig plant_config(const description::Scenario& s, description::Mode mode, description::VelocityDrive drive);
// The plant at the scenario's initial state (zero momentum unless the base twist is given), built
// from plant_robot_of(s): the scenario's plant_robot when set. Throws std::invalid_argument if
// that robot's joints are not the firmware robot's (check_plant_robot()).
std::unique_ptr<sim::Plant> make_plant(const description::Scenario& s, description::Mode mode,
                                       description::VelocityDrive drive);

// The joint drives of a CAN run: each at its node-id of the scenario's bus layout (its TPDOs on FD
// frames on an FD bus), the profile's defaults, and a fail-safe holding brake (engaged whenever the
// power stage is off), as space-arm joints have.
std::vector<sim::Cia402DriveConfig> drive_configs(const description::Scenario& s);
// The navigation node of a CAN run, at its node-id of the layout, with the scenario's `navigation:`
// error model (sampled once per outer period: sample_rate_hz = 1 / rates.outer_period).
sim::NavigationSensorConfig nav_config(const description::Scenario& s);
// Why a run without a bus (--bus direct, the real-time direct loop) cannot model the scenario:
// "<field>: ..." for a navigation error model that is not zero (the navigation node's, which only
// the CAN runs have) or a frame jitter (the virtual bus's); empty if it can.
std::string direct_run_refusal(const description::Scenario& s);
// The scenario's `navigation:` as the node's error model (see nav_config()).
sim::NavigationErrorModel nav_error_model(const description::Scenario& s);
// Which bus carries which node, from the layout (for the master).
canopen::BusAssignment bus_assignment(const description::BusLayout& layout, int joints);
// The controller's own CANopen node (ControllerConfig::node) from the layout's controller node:
// its node-id and bus, the layout's heartbeat time, its telemetry_every. node_id 0 when the layout
// has no controller node (the controller then sends nothing of its own, as the paper runs).
app::BusNodeConfig bus_node_config(const description::BusLayout& layout);
// The start of the earliest fault the scenario injects, in seconds after frame 0 (< 0: none): the
// time origin of the fault telemetry's detection latencies.
double first_fault_start_s(const std::vector<sim::FaultSpec>& faults);

// The direct port's measurements from the plant's state at time t_ns: every joint healthy, the
// navigation sample taken now.
void publish_to_port(hal::sim::LockstepPort& port, const sim::Plant& plant, std::uint64_t t_ns);
// The same measurements into `joints` (the plant's joint count of them) and `nav`: what
// publish_to_port publishes; also used by the real-time loop's plant thread.
void measure_plant(const sim::Plant& plant, std::uint64_t t_ns, std::span<hal::JointMeasurement> joints,
                   hal::BaseNavState& nav);

}  // namespace ff::tools
