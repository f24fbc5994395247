#include "ff/tools/run/setup.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "ff/firmware/joint_counts.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/tools/description/converters.hpp"

namespace ff::tools {

using description::Mode;
using description::NullSpaceSpec;
using description::Scenario;
using description::VelocityDrive;

executive::ExecutiveConfig executive_config(const Scenario& s, Mode mode) {
  executive::ExecutiveConfig c;
  c.mode = mode == Mode::kVelocity ? executive::InputMode::kVelocity : executive::InputMode::kTorque;
  c.inner_period = s.rates.inner_period;
  c.minor_frames_per_outer = static_cast<int>(std::lround(s.rates.outer_period / s.rates.inner_period));
  c.gains.kp = s.gains.kp;
  c.gains.ko = s.gains.ko;
  c.gains.k_lv = Eigen::Vector3d(s.gains.k_lv[0], s.gains.k_lv[1], s.gains.k_lv[2]).asDiagonal();
  c.gains.k_av = Eigen::Vector3d(s.gains.k_av[0], s.gains.k_av[1], s.gains.k_av[2]).asDiagonal();
  c.gains.alpha_l = s.gains.alpha_l;
  c.gains.alpha_a = s.gains.alpha_a;
  c.gains.beta_l = s.gains.beta_l;
  c.gains.beta_a = s.gains.beta_a;
  c.gains.task_rows = s.gains.task_rows;
  const NullSpaceSpec& ns = s.gains.null_space;
  c.gains.null_space.form = ns.form == "projected"       ? control::NullSpaceForm::kProjected
                            : ns.form == "joint_damping" ? control::NullSpaceForm::kJointDamping
                                                         : control::NullSpaceForm::kNone;
  for (std::size_t i = 0; i < ns.damping.size() && i < c.gains.null_space.damping.size(); ++i)
    c.gains.null_space.damping[i] = ns.damping[i];
  c.gains.null_space.singular_eigenvalue = ns.singular_eigenvalue;
  c.gains.null_space.reaction = ns.reaction;
  c.gains.null_space.attitude_gain = ns.attitude_gain;
  c.gains.null_space.reaction_damping = ns.reaction_damping;
  c.path.displacement = Eigen::Vector3d(s.path.displacement[0], s.path.displacement[1], s.path.displacement[2]);
  c.path.duration = s.path.duration;
  if (s.path.orientation == "slerp" && s.path.rotation_angle != 0.0) {
    c.path.rotation_axis =
        Eigen::Vector3d(s.path.rotation_axis[0], s.path.rotation_axis[1], s.path.rotation_axis[2]).normalized();
    c.path.rotation_angle = s.path.rotation_angle;
  }
  return c;
}

template <int N>
fault::FaultConfig<N> fault_config(const Scenario& s, Mode mode, VelocityDrive drive) {
  fault::FaultConfig<N> c;
  for (int i = 0; i < N && i < static_cast<int>(s.robot.joints.size()); ++i) {
    const description::Joint& j = s.robot.joints[static_cast<std::size_t>(i)];
    c.position_min(i) = j.position_lower;
    c.position_max(i) = j.position_upper;
    if (j.velocity_limit > 0.0) c.velocity_max(i) = j.velocity_limit;
    double torque = j.effort_limit > 0.0 ? j.effort_limit : fault::FaultConfig<N>::kNoLimit;
    if (static_cast<std::size_t>(i) < s.drives.torque_limit.size()) torque = s.drives.torque_limit[static_cast<std::size_t>(i)];
    if (mode == Mode::kTorque) {
      c.command_max(i) = torque;
    } else if (j.velocity_limit > 0.0) {
      c.command_max(i) = j.velocity_limit;
    }
    if (mode == Mode::kTorque || drive == VelocityDrive::kPi) c.torque_max(i) = 1.1 * torque;
  }
  return c;
}

template <int N>
app::ControllerConfig<N> controller_config(const Scenario& s, Mode mode, VelocityDrive drive) {
  app::ControllerConfig<N> c;
  c.executive = executive_config(s, mode);
  c.faults = fault_config<N>(s, mode, drive);
  c.master.mode = mode == Mode::kVelocity ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  c.master.cycle_period_s = s.rates.inner_period;
  const description::BusTimeouts& t = s.bus.timeouts;
  c.master.boot_timeout_ms = t.boot_ms;
  c.master.sdo_timeout_ms = t.sdo_ms;
  c.master.enable_timeout_ms = t.enable_ms;
  c.master.heartbeat_consumer_ms = t.heartbeat_consumer_ms;
  c.master.heartbeat_period_ms = static_cast<std::uint16_t>(t.heartbeat_ms);
  c.master.navigation_node = s.bus.navigation_node() != nullptr;
  c.master.buses = bus_assignment(s.bus, N);
  c.node = bus_node_config(s.bus);
  return c;
}

std::vector<app::TimedCommand> command_timeline(const Scenario& s) {
  std::vector<app::TimedCommand> out;
  std::uint32_t sequence = 0;
  for (const description::TimedCommandSpec& c : s.commands) {
    app::TimedCommand t;
    t.frame = static_cast<std::uint64_t>(std::ceil(c.at / s.rates.inner_period - 1e-9));
    app::Command& cmd = t.command;
    cmd.source = app::CommandSource::kScenario;
    cmd.sequence = ++sequence;
    static const std::pair<const char*, app::CommandId> kIds[] = {
        {"goto", app::CommandId::kGoto},       {"hold", app::CommandId::kHold},
        {"stop", app::CommandId::kStop},       {"acknowledge", app::CommandId::kAcknowledge},
        {"recover", app::CommandId::kRecover}, {"abort", app::CommandId::kAbort}};
    for (const auto& [name, id] : kIds)
      if (c.command == name) cmd.id = id;
    app::GotoArgs& g = cmd.go;
    g.frame = c.relative ? app::GotoFrame::kRelative : app::GotoFrame::kAbsolute;
    g.position = c.position;
    g.keep_orientation = c.keep_orientation;
    g.orientation_wxyz = c.orientation_wxyz;
    g.rotation_axis = c.rotation_axis;
    g.rotation_angle = c.rotation_angle;
    g.duration_s = c.duration;
    out.push_back(t);
  }
  return out;
}

#define FF_INSTANTIATE(N)                                                                \
  template fault::FaultConfig<N> fault_config<N>(const Scenario&, Mode, VelocityDrive); \
  template app::ControllerConfig<N> controller_config<N>(const Scenario&, Mode, VelocityDrive);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

std::vector<sim::Cia402DriveConfig> drive_configs(const Scenario& s) {
  std::vector<sim::Cia402DriveConfig> out(s.robot.joints.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int joint = static_cast<int>(i);
    const description::BusNode* node = s.bus.joint_node(joint);
    out[i].node_id = node != nullptr ? node->id : static_cast<std::uint8_t>(hal::canopen::kFirstJointNode + joint);
    const int bus = s.bus.bus_of_joint(joint);
    out[i].fd_pdos = bus >= 0 && s.bus.buses[static_cast<std::size_t>(bus)].fd;
    out[i].brake_when_disabled = true;
  }
  return out;
}

std::string direct_run_refusal(const Scenario& s) {
  if (const char* field = s.navigation.first_active_field(); field != nullptr)
    return std::string(field) + ": the navigation error model is the navigation node's, which only the CAN runs have: "
                                "run with --bus virtual or a SocketCAN interface, not --bus direct";
  if (s.bus_jitter_s > 0.0) return "bus_jitter_us: frame jitter is the virtual bus's: run with --bus virtual, not --bus direct";
  return {};
}

sim::NavigationErrorModel nav_error_model(const Scenario& s) {
  const description::NavigationErrorSpec& n = s.navigation;
  sim::NavigationErrorModel e;
  e.position_bias = n.position_bias;
  e.attitude_bias = n.attitude_bias;
  e.velocity_bias = n.velocity_bias;
  e.angular_velocity_bias = n.angular_velocity_bias;
  e.position_noise_density = n.position_noise_density;
  e.attitude_noise_density = n.attitude_noise_density;
  e.velocity_noise_density = n.velocity_noise_density;
  e.angular_velocity_noise_density = n.angular_velocity_noise_density;
  e.sample_rate_hz = 1.0 / s.rates.outer_period;
  e.seed = n.seed;
  return e;
}

sim::NavigationSensorConfig nav_config(const Scenario& s) {
  sim::NavigationSensorConfig c;
  c.error = nav_error_model(s);
  const description::BusNode* node = s.bus.navigation_node();
  if (node == nullptr) return c;
  c.node_id = node->id;
  c.fd_pdos = s.bus.buses[static_cast<std::size_t>(s.bus.bus_of_navigation())].fd;
  return c;
}

canopen::BusAssignment bus_assignment(const description::BusLayout& layout, int joints) {
  canopen::BusAssignment a;
  a.bus_count = static_cast<std::uint8_t>(layout.buses.size());
  for (int j = 0; j < joints && j < canopen::kMaxJoints; ++j) {
    const description::BusNode* node = layout.joint_node(j);
    if (node == nullptr) continue;
    a.joint_node[static_cast<std::size_t>(j)] = node->id;
    a.joint_bus[static_cast<std::size_t>(j)] = static_cast<std::uint8_t>(layout.bus_of_joint(j));
  }
  if (const description::BusNode* nav = layout.navigation_node(); nav != nullptr) {
    a.nav_node = nav->id;
    a.nav_bus = static_cast<std::uint8_t>(layout.bus_of_navigation());
  }
  for (std::size_t b = 0; b < layout.buses.size(); ++b)
    if (layout.buses[b].fd) a.fd_buses = static_cast<std::uint8_t>(a.fd_buses | (1u << b));
  return a;
}

app::BusNodeConfig bus_node_config(const description::BusLayout& layout) {
  app::BusNodeConfig n;
  const description::BusNode* node = layout.controller_node();
  if (node == nullptr) return n;  // node_id 0: the controller is no node of its own
  n.node_id = node->id;
  n.bus = static_cast<std::uint8_t>(layout.bus_of_controller());
  n.heartbeat_ms = static_cast<std::uint16_t>(layout.timeouts.heartbeat_ms);
  n.telemetry_every = static_cast<std::uint8_t>(node->telemetry_every);
  return n;
}

sim::PlantConfig plant_config(const Scenario& s, Mode mode, VelocityDrive drive) {
  const auto n = static_cast<Eigen::Index>(s.robot.joints.size());
  sim::PlantConfig c;
  c.physics_dt = s.rates.physics_dt;
  c.drive.kind = mode == Mode::kTorque
                     ? sim::DriveKind::kTorque
                     : (drive == VelocityDrive::kPi ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal);
  auto vec = [n](const std::vector<double>& v, double fallback) {
    Eigen::VectorXd out = Eigen::VectorXd::Constant(n, fallback);
    for (Eigen::Index i = 0; i < n && i < static_cast<Eigen::Index>(v.size()); ++i) out(i) = v[static_cast<std::size_t>(i)];
    return out;
  };
  c.drive.torque_limit = vec(s.drives.torque_limit, 1e9);
  c.drive.pi_kp = vec(s.drives.pi_kp, 0.0);
  c.drive.pi_ki = vec(s.drives.pi_ki, 0.0);
  // Friction only where the scenario gives it: an empty vector keeps the frictionless arithmetic.
  if (!s.drives.friction_viscous.empty()) c.drive.friction_viscous = vec(s.drives.friction_viscous, 0.0);
  if (!s.drives.friction_coulomb.empty()) c.drive.friction_coulomb = vec(s.drives.friction_coulomb, 0.0);
  c.drive.friction_velocity_scale = s.drives.friction_velocity_scale;
  return c;
}

std::unique_ptr<sim::Plant> make_plant(const Scenario& s, Mode mode, VelocityDrive drive) {
  if (std::string error; !description::check_plant_robot(s, error)) throw std::invalid_argument(error);
  const sim::PlantModel model = description::to_plant_model(description::plant_robot_of(s));
  const sim::FloatingBaseDynamics dyn(model);
  const auto n = static_cast<Eigen::Index>(s.robot.joints.size());
  sim::PlantState st;
  const auto& in = s.initial;
  st.base_position = Eigen::Vector3d(in.base_position[0], in.base_position[1], in.base_position[2]);
  st.base_attitude = Eigen::Quaterniond(in.base_attitude_wxyz[0], in.base_attitude_wxyz[1], in.base_attitude_wxyz[2],
                                        in.base_attitude_wxyz[3]).normalized();
  st.q = Eigen::Map<const Eigen::VectorXd>(in.q.data(), n);
  st.dq = in.dq.empty() ? Eigen::VectorXd::Zero(n) : Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(in.dq.data(), n));
  if (in.base_velocity || in.base_angular_velocity) {
    if (in.base_velocity) st.base_velocity = Eigen::Map<const Eigen::Vector3d>(in.base_velocity->data());
    if (in.base_angular_velocity) st.base_angular_velocity = Eigen::Map<const Eigen::Vector3d>(in.base_angular_velocity->data());
  } else {
    dyn.set_base_twist_for_momentum(st, sim::Momentum{});
  }
  return std::make_unique<sim::Plant>(model, plant_config(s, mode, drive), st);
}

void measure_plant(const sim::Plant& plant, std::uint64_t t_ns, std::span<hal::JointMeasurement> m,
                   hal::BaseNavState& nav) {
  const sim::PlantState& st = plant.state();
  const auto n = std::min(static_cast<std::size_t>(st.q.size()), m.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    m[i].position_rad = st.q(k);
    m[i].velocity_rad_s = st.dq(k);
    m[i].torque_nm = plant.applied_torque().size() == st.q.size() ? plant.applied_torque()(k) : 0.0;
    m[i].stamp_ns = t_ns;
    m[i].health = hal::JointHealth::kOk;
  }
  nav = sim::BusPlant::nav_state(st, t_ns);
}

void publish_to_port(hal::sim::LockstepPort& port, const sim::Plant& plant, std::uint64_t t_ns) {
  const auto n = static_cast<std::size_t>(plant.state().q.size());
  std::array<hal::JointMeasurement, hal::sim::kMaxJoints> m{};
  hal::BaseNavState nav;
  measure_plant(plant, t_ns, std::span<hal::JointMeasurement>(m.data(), n), nav);
  port.publish_joints(std::span<const hal::JointMeasurement>(m.data(), n));
  port.publish_navigation(nav);
  port.set_time_ns(t_ns);
}

double first_fault_start_s(const std::vector<sim::FaultSpec>& faults) {
  double first = -1.0;
  for (const sim::FaultSpec& f : faults)
    if (first < 0.0 || f.at_s < first) first = f.at_s;
  return first;
}

}  // namespace ff::tools
