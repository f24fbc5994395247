#include "ff/firmware/app/stored_config.hpp"

#include <cmath>
#include <cstring>

#include <Eigen/LU>

#include "ff/firmware/joint_counts.hpp"

namespace ff::app {

namespace {

// Tolerances for the values the host computed in floating point: a rotation from URDF's rpy, an
// axis it normalised, an inertia it assembled from six numbers.
constexpr double kUnitTolerance = 1e-9;
constexpr double kLargestPeriod = 1.0;  // s: a control cycle longer than this is not a control cycle
constexpr std::int32_t kMaxMinorFrames = 1000;

bool finite(double x) { return std::isfinite(x); }
bool positive(double x) { return finite(x) && x > 0.0; }
// A limit: positive, +infinity meaning none; never NaN.
bool limit(double x) { return x > 0.0; }

void read_matrix3(Reader& in, Eigen::Matrix3d& m) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = in.f64();
}
void read_vector3(Reader& in, Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) v(i) = in.f64();
}
void read_body(Reader& in, model::BodyInertia& b) {
  b.mass = in.f64();
  read_vector3(in, b.com);
  read_matrix3(in, b.inertia_com);
}

bool finite3(const Eigen::Vector3d& v) { return finite(v(0)) && finite(v(1)) && finite(v(2)); }
bool finite33(const Eigen::Matrix3d& m) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (!finite(m(r, c))) return false;
  return true;
}
bool symmetric(const Eigen::Matrix3d& m) {
  const double scale = m.cwiseAbs().maxCoeff();
  for (int r = 0; r < 3; ++r)
    for (int c = r + 1; c < 3; ++c)
      if (std::abs(m(r, c) - m(c, r)) > kUnitTolerance * scale) return false;
  return true;
}
// Symmetric positive definite: every leading principal minor positive (Sylvester), no
// factorisation needed for a 3 x 3.
bool positive_definite(const Eigen::Matrix3d& m) {
  if (!finite33(m) || !symmetric(m)) return false;
  const double m1 = m(0, 0);
  const double m2 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  return m1 > 0.0 && m2 > 0.0 && m.determinant() > 0.0;
}
// A body's inertia about its CoM: symmetric positive semi-definite (a point mass or a thin rod
// has zero moments about some axes), so every diagonal entry and the determinant are >= 0.
bool inertia_ok(const Eigen::Matrix3d& m) {
  if (!finite33(m) || !symmetric(m)) return false;
  const double scale = m.cwiseAbs().maxCoeff();
  return m(0, 0) >= 0.0 && m(1, 1) >= 0.0 && m(2, 2) >= 0.0 && m.determinant() >= -kUnitTolerance * scale * scale * scale;
}
bool rotation_ok(const Eigen::Matrix3d& r) {
  if (!finite33(r)) return false;
  const Eigen::Matrix3d e = r.transpose() * r - Eigen::Matrix3d::Identity();
  return e.cwiseAbs().maxCoeff() < kUnitTolerance && r.determinant() > 0.0;
}
bool unit(const Eigen::Vector3d& v) { return finite3(v) && std::abs(v.norm() - 1.0) < kUnitTolerance; }
bool body_ok(const model::BodyInertia& b) { return positive(b.mass) && finite3(b.com) && inertia_ok(b.inertia_com); }

bool fail(const char*& error, const char* what) {
  error = what;
  return false;
}

template <int N>
void read_buses(Reader& in, canopen::BusAssignment& b) {
  b.bus_count = in.u8();
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
    b.joint_node[j] = in.u8();
    b.joint_bus[j] = in.u8();
  }
  b.nav_node = in.u8();
  b.nav_bus = in.u8();
  b.fd_buses = in.u8();
}

template <int N>
void read_master(Reader& in, canopen::MasterConfig& m, std::uint8_t& navigation_node) {
  m.rated_torque_mnm = in.u32();
  navigation_node = in.u8();
  m.navigation_node = navigation_node == 1;
  m.boot_timeout_ms = in.u32();
  m.sdo_timeout_ms = in.u32();
  m.enable_timeout_ms = in.u32();
  m.heartbeat_consumer_ms = in.u32();
  m.cycle_period_s = in.f64();
  m.heartbeat_period_ms = in.u16();
  read_buses<N>(in, m.buses);
}

template <int N>
void read_null_space(Reader& in, control::TrackingGains& g) {
  g.task_rows = in.u8();
  g.null_space.form = static_cast<control::NullSpaceForm>(in.u8());
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) g.null_space.damping[i] = in.f64();
  g.null_space.singular_eigenvalue = in.f64();
  g.null_space.reaction = in.u8() != 0;
  g.null_space.attitude_gain = in.f64();
  g.null_space.reaction_damping = in.f64();
}

template <int N>
void read_executive(Reader& in, executive::ExecutiveConfig& e) {
  e.inner_period = in.f64();
  e.minor_frames_per_outer = in.i32();
  e.gains.kp = in.f64();
  e.gains.ko = in.f64();
  read_matrix3(in, e.gains.k_lv);
  read_matrix3(in, e.gains.k_av);
  e.gains.alpha_l = in.f64();
  e.gains.alpha_a = in.f64();
  e.gains.beta_l = in.f64();
  e.gains.beta_a = in.f64();
  read_vector3(in, e.path.displacement);
  e.path.duration = in.f64();
  read_vector3(in, e.path.rotation_axis);
  e.path.rotation_angle = in.f64();
  read_null_space<N>(in, e.gains);
}

template <int N>
void read_faults(Reader& in, fault::FaultConfig<N>& f) {
  for (int i = 0; i < N; ++i) f.position_min(i) = in.f64();
  for (int i = 0; i < N; ++i) f.position_max(i) = in.f64();
  for (int i = 0; i < N; ++i) f.velocity_max(i) = in.f64();
  for (int i = 0; i < N; ++i) f.torque_max(i) = in.f64();
  for (int i = 0; i < N; ++i) f.command_max(i) = in.f64();
  f.joint_stale_ns = in.u64();
  f.nav_stale_ns = in.u64();
  f.encoder_tolerance_rad = in.f64();
  f.implausible_joint_rate = in.f64();
  f.nav_position_limit_m = in.f64();
  f.implausible_base_speed = in.f64();
  f.implausible_base_rate = in.f64();
  f.slip_run_limit = in.i32();
  f.rest_velocity_rad_s = in.f64();
  f.hold_damping = in.f64();
  f.safety.rest_frames = in.i32();
  f.safety.safe_hold_timeout_ns = in.u64();
}

template <int N>
void read_model(Reader& in, model::ModelParams<N>& p) {
  read_body(in, p.base);
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
    read_matrix3(in, p.joint_placement[i].rotation);
    read_vector3(in, p.joint_placement[i].translation);
    read_vector3(in, p.joint_axis[i]);
    read_body(in, p.link[i]);
  }
  read_matrix3(in, p.end_effector.rotation);
  read_vector3(in, p.end_effector.translation);
}

// Node-ids 1..127 and unique (the navigation node also takes id + 1), every node on a bus there is.
template <int N>
bool check_buses(const canopen::BusAssignment& b, const char*& error) {
  if (b.bus_count < 1 || b.bus_count > hal::canopen::kMaxBuses) return fail(error, "master.buses.bus_count: must be in [1, 4]");
  if (b.fd_buses >> b.bus_count != 0) return fail(error, "master.buses.fd_buses: names a bus beyond bus_count");
  if (b.nav_node < 1 || b.nav_node >= hal::canopen::kMaxNodeId) return fail(error, "master.buses.nav_node: must be in [1, 126]");
  if (b.nav_bus >= b.bus_count) return fail(error, "master.buses.nav_bus: must be below bus_count");
  std::array<bool, hal::canopen::kMaxNodeId + 2> taken{};
  taken[b.nav_node] = taken[b.nav_node + 1] = true;
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
    const std::uint8_t id = b.joint_node[j];
    if (id < 1 || id > hal::canopen::kMaxNodeId) return fail(error, "master.buses.joint_node: must be in [1, 127]");
    if (taken[id]) return fail(error, "master.buses.joint_node: a node-id is used twice");
    taken[id] = true;
    if (b.joint_bus[j] >= b.bus_count) return fail(error, "master.buses.joint_bus: must be below bus_count");
  }
  return true;
}

bool check_master(const canopen::MasterConfig& m, std::uint8_t navigation_node, const char*& error) {
  if (m.rated_torque_mnm == 0) return fail(error, "master.rated_torque_mnm: must be > 0");
  if (navigation_node > 1) return fail(error, "master.navigation_node: must be 0 or 1");
  if (m.boot_timeout_ms == 0) return fail(error, "master.boot_timeout_ms: must be > 0");
  if (m.sdo_timeout_ms == 0) return fail(error, "master.sdo_timeout_ms: must be > 0");
  if (m.enable_timeout_ms == 0) return fail(error, "master.enable_timeout_ms: must be > 0");
  if (m.heartbeat_consumer_ms == 0) return fail(error, "master.heartbeat_consumer_ms: must be > 0");
  if (m.heartbeat_period_ms == 0 || m.heartbeat_period_ms >= m.heartbeat_consumer_ms)
    return fail(error, "master.heartbeat_period_ms: must be > 0 and below heartbeat_consumer_ms");
  if (!positive(m.cycle_period_s) || m.cycle_period_s > kLargestPeriod)
    return fail(error, "master.cycle_period_s: must be finite, in (0, 1] s");
  return true;
}

template <int N>
bool check_null_space(const control::TrackingGains& g, const char*& error) {
  if (g.task_rows == 0 || (g.task_rows & ~control::TrackingGains::kAllTaskRows) != 0)
    return fail(error, "executive.gains.task_rows: must name at least one of the six rows, bits 0..5 only");
  const control::NullSpaceGains& ns = g.null_space;
  if (static_cast<std::uint8_t>(ns.form) > static_cast<std::uint8_t>(control::NullSpaceForm::kProjected))
    return fail(error, "executive.gains.null_space.form: must be 0 (none), 1 (joint damping) or 2 (projected)");
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i)
    if (!finite(ns.damping[i]) || ns.damping[i] < 0.0)
      return fail(error, "executive.gains.null_space.damping: must be finite, >= 0");
  if (!positive(ns.singular_eigenvalue)) return fail(error, "executive.gains.null_space.singular_eigenvalue: must be finite, > 0");
  if (!finite(ns.attitude_gain) || ns.attitude_gain < 0.0)
    return fail(error, "executive.gains.null_space.attitude_gain: must be finite, >= 0");
  if (!positive(ns.reaction_damping)) return fail(error, "executive.gains.null_space.reaction_damping: must be finite, > 0");
  if (ns.reaction && ns.form != control::NullSpaceForm::kProjected)
    return fail(error, "executive.gains.null_space.reaction: needs the projected form");
  return true;
}

template <int N>
bool check_executive(const executive::ExecutiveConfig& e, const canopen::MasterConfig& m, const char*& error) {
  if (!positive(e.inner_period) || e.inner_period > kLargestPeriod)
    return fail(error, "executive.inner_period: must be finite, in (0, 1] s");
  // One SYNC per minor frame: the bus cycle is the executive's frame.
  if (std::abs(e.inner_period - m.cycle_period_s) > kUnitTolerance * e.inner_period)
    return fail(error, "executive.inner_period: differs from master.cycle_period_s");
  if (e.minor_frames_per_outer < 1 || e.minor_frames_per_outer > kMaxMinorFrames)
    return fail(error, "executive.minor_frames_per_outer: must be in [1, 1000]");
  const control::TrackingGains& g = e.gains;
  if (!positive(g.kp)) return fail(error, "executive.gains.kp: must be finite, > 0");
  if (!positive(g.ko)) return fail(error, "executive.gains.ko: must be finite, > 0");
  if (!positive_definite(g.k_lv)) return fail(error, "executive.gains.k_lv: must be finite, symmetric positive definite");
  if (!positive_definite(g.k_av)) return fail(error, "executive.gains.k_av: must be finite, symmetric positive definite");
  if (!finite(g.alpha_l) || g.alpha_l < 0.0) return fail(error, "executive.gains.alpha_l: must be finite, >= 0");
  if (!finite(g.alpha_a) || g.alpha_a < 0.0) return fail(error, "executive.gains.alpha_a: must be finite, >= 0");
  if (!(g.beta_l >= 0.0 && g.beta_l <= 1.0)) return fail(error, "executive.gains.beta_l: must be in [0, 1]");
  if (!(g.beta_a >= 0.0 && g.beta_a <= 1.0)) return fail(error, "executive.gains.beta_a: must be in [0, 1]");
  if (!finite3(e.path.displacement)) return fail(error, "executive.path.displacement: must be finite");
  if (!positive(e.path.duration)) return fail(error, "executive.path.duration: must be finite, > 0");
  if (!finite(e.path.rotation_angle)) return fail(error, "executive.path.rotation_angle: must be finite");
  if (!finite3(e.path.rotation_axis) || (e.path.rotation_angle != 0.0 && !unit(e.path.rotation_axis)))
    return fail(error, "executive.path.rotation_axis: must be finite, and a unit vector when rotation_angle != 0");
  return check_null_space<N>(g, error);
}

template <int N>
bool check_faults(const fault::FaultConfig<N>& f, const char*& error) {
  for (int i = 0; i < N; ++i) {
    // -infinity and +infinity are the absence of a bound; NaN fails every comparison.
    if (!(f.position_min(i) < f.position_max(i)) || f.position_min(i) == fault::FaultConfig<N>::kNoLimit ||
        f.position_max(i) == -fault::FaultConfig<N>::kNoLimit)
      return fail(error, "faults.position_min/position_max: must not be NaN, and min < max for every joint");
    if (!limit(f.velocity_max(i))) return fail(error, "faults.velocity_max: must be > 0 (infinity: no limit)");
    if (!limit(f.torque_max(i))) return fail(error, "faults.torque_max: must be > 0 (infinity: no limit)");
    if (!limit(f.command_max(i))) return fail(error, "faults.command_max: must be > 0 (infinity: no limit)");
  }
  if (f.joint_stale_ns == 0) return fail(error, "faults.joint_stale_ns: must be > 0");
  if (f.nav_stale_ns == 0) return fail(error, "faults.nav_stale_ns: must be > 0");
  if (!limit(f.encoder_tolerance_rad)) return fail(error, "faults.encoder_tolerance_rad: must be > 0 (infinity: off)");
  if (!limit(f.implausible_joint_rate)) return fail(error, "faults.implausible_joint_rate: must be > 0");
  if (!limit(f.nav_position_limit_m)) return fail(error, "faults.nav_position_limit_m: must be > 0");
  if (!limit(f.implausible_base_speed)) return fail(error, "faults.implausible_base_speed: must be > 0");
  if (!limit(f.implausible_base_rate)) return fail(error, "faults.implausible_base_rate: must be > 0");
  if (f.slip_run_limit < 1) return fail(error, "faults.slip_run_limit: must be >= 1");
  if (!positive(f.rest_velocity_rad_s)) return fail(error, "faults.rest_velocity_rad_s: must be finite, > 0");
  // c/T1 damping of the safe hold: the executive accepts c in (0, 0.5].
  if (!(f.hold_damping > 0.0 && f.hold_damping <= 0.5)) return fail(error, "faults.hold_damping: must be in (0, 0.5]");
  if (f.safety.rest_frames < 1) return fail(error, "faults.safety.rest_frames: must be >= 1");
  if (f.safety.safe_hold_timeout_ns == 0) return fail(error, "faults.safety.safe_hold_timeout_ns: must be > 0");
  return true;
}

template <int N>
bool check_model(const model::ModelParams<N>& p, const char*& error) {
  if (!body_ok(p.base))
    return fail(error, "model.base: mass must be finite, > 0; CoM finite; inertia finite, symmetric, positive semi-definite");
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
    if (!rotation_ok(p.joint_placement[i].rotation))
      return fail(error, "model.joint_placement.rotation: must be finite and orthonormal with det +1");
    if (!finite3(p.joint_placement[i].translation)) return fail(error, "model.joint_placement.translation: must be finite");
    if (!unit(p.joint_axis[i])) return fail(error, "model.joint_axis: must be a finite unit vector");
    if (!body_ok(p.link[i]))
      return fail(error, "model.link: mass must be finite, > 0; CoM finite; inertia finite, symmetric, positive semi-definite");
  }
  if (!rotation_ok(p.end_effector.rotation))
    return fail(error, "model.end_effector.rotation: must be finite and orthonormal with det +1");
  if (!finite3(p.end_effector.translation)) return fail(error, "model.end_effector.translation: must be finite");
  return true;
}

}  // namespace

bool read_config_header(Reader& in, StoredConfigHeader& h) {
  char magic[sizeof kConfigMagic] = {};
  in.bytes(magic, sizeof magic);
  if (!in.ok() || std::memcmp(magic, kConfigMagic, sizeof magic) != 0) return false;
  h.version = in.u32();
  h.joints = in.u32();
  h.mode = in.u8();
  return in.ok() && h.version == kConfigVersion;
}

namespace {

void read_commands(Reader& in, CommandLimits& c) {
  c.max_duration_s = in.f64();
  c.quaternion_tolerance = in.f64();
  c.reach_margin = in.f64();
  c.dls_damping = in.f64();
  c.per_cycle = in.i32();
}

bool check_commands(const CommandLimits& c, const char*& error) {
  if (!(c.max_duration_s > 0.0) || !std::isfinite(c.max_duration_s))
    return fail(error, "commands.max_duration_s: must be finite and > 0");
  if (!(c.quaternion_tolerance > 0.0 && c.quaternion_tolerance < 1.0))
    return fail(error, "commands.quaternion_tolerance: must be in (0, 1)");
  if (!(c.reach_margin > 0.0) || !std::isfinite(c.reach_margin)) return fail(error, "commands.reach_margin: must be finite and > 0");
  if (!(c.dls_damping > 0.0) || !std::isfinite(c.dls_damping)) return fail(error, "commands.dls_damping: must be finite and > 0");
  if (c.per_cycle < 1 || c.per_cycle > 64) return fail(error, "commands.per_cycle: must be in 1..64");
  return true;
}

void read_node(Reader& in, BusNodeConfig& n) {
  n.node_id = in.u8();
  n.bus = in.u8();
  n.heartbeat_ms = in.u16();
  n.telemetry_every = in.u8();
  n.serial = in.u32();
}

// Node-id 0 (no node) or 1..127 and free (neither a joint's nor the navigation node's two), on a
// bus there is, its TPDOs a transmission type CiA 301 allows (every 1..240 SYNCs).
template <int N>
bool check_node(const BusNodeConfig& n, const canopen::MasterConfig& m, const char*& error) {
  if (n.node_id == 0) return true;
  if (n.node_id > hal::canopen::kMaxNodeId) return fail(error, "node.node_id: must be in [0, 127]");
  const canopen::BusAssignment& b = m.buses;
  bool taken = m.navigation_node && (n.node_id == b.nav_node || n.node_id == b.nav_node + 1);
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) taken = taken || n.node_id == b.joint_node[j];
  if (taken) return fail(error, "node.node_id: taken by a joint or the navigation node");
  if (n.bus >= b.bus_count) return fail(error, "node.bus: must be below bus_count");
  if (n.telemetry_every < 1 || n.telemetry_every > 240) return fail(error, "node.telemetry_every: must be in [1, 240]");
  return true;
}

}  // namespace

template <int N>
bool read_config(Reader& in, const StoredConfigHeader& h, ControllerConfig<N>& config, model::ModelParams<N>& params,
                 const char*& error) {
  error = nullptr;
  if (h.version != kConfigVersion) return fail(error, "stored configuration: a version this firmware does not read");
  if (h.joints != static_cast<std::uint32_t>(N))
    return fail(error, "stored configuration: its joint count is not the one this firmware was built for");
  if (h.mode > 1) return fail(error, "stored configuration: mode must be 0 (torque) or 1 (velocity)");
  config = ControllerConfig<N>{};
  params = model::ModelParams<N>{};
  const bool velocity = h.mode == 1;
  config.master.mode = velocity ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  config.executive.mode = velocity ? executive::InputMode::kVelocity : executive::InputMode::kTorque;
  std::uint8_t navigation_node = 0;
  read_master<N>(in, config.master, navigation_node);
  read_executive<N>(in, config.executive);
  config.warmup_cycle_limit = in.u32();
  read_commands(in, config.commands);
  read_node(in, config.node);
  read_faults<N>(in, config.faults);
  read_model<N>(in, params);
  char end[sizeof kConfigEndMagic] = {};
  in.bytes(end, sizeof end);
  if (!in.ok()) return fail(error, "stored configuration: truncated (the input ended inside it)");
  if (std::memcmp(end, kConfigEndMagic, sizeof end) != 0)
    return fail(error, "stored configuration: no end marker where the layout puts it (written for another layout?)");
  if (!check_master(config.master, navigation_node, error) || !check_buses<N>(config.master.buses, error)) return false;
  if (!check_executive<N>(config.executive, config.master, error)) return false;
  if (config.warmup_cycle_limit == 0) return fail(error, "warmup_cycle_limit: must be > 0");
  if (!check_commands(config.commands, error)) return false;
  if (!check_node<N>(config.node, config.master, error)) return false;
  if (!check_faults<N>(config.faults, error)) return false;
  return check_model<N>(params, error);
}

#define FF_INSTANTIATE(N)                                                                                    \
  template bool read_config<N>(Reader&, const StoredConfigHeader&, ControllerConfig<N>&, model::ModelParams<N>&, \
                               const char*&);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::app
