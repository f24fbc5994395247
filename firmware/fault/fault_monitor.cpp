#include "ff/firmware/fault/fault_monitor.hpp"

#include <algorithm>
#include <cmath>

#include "ff/firmware/joint_counts.hpp"

namespace ff::fault {

namespace {
bool finite3(const std::array<double, 3>& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }
double norm3(const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
}  // namespace

template <int N>
void FaultMonitor<N>::evaluate(const MonitorInput& in, std::span<const hal::JointMeasurement> joints,
                               const hal::BaseNavState& nav) {
  faults_ = FaultSet{};
  const bool all_joints = check_joints(in, joints);
  check_encoders(joints);
  move_encoder_anchor(joints, all_joints);
  const bool nav_ok = check_navigation_age(in, nav) && check_navigation_values(nav);
  if (in.link != nullptr) {
    check_nodes(*in.link);
    check_bus_state(*in.link);
    check_tx_timeouts(*in.link);
  }
  check_slip_run(in);
  usable_ = all_joints && nav_ok;
}

// Every joint's sample through its checks, each only while the sample has passed the ones before;
// sets joint_usable_ and at_rest_. True if every joint is usable.
template <int N>
bool FaultMonitor<N>::check_joints(const MonitorInput& in, std::span<const hal::JointMeasurement> joints) {
  const bool joints_read = check_joint_read(in, joints);
  bool all_joints = joints_read;
  bool rest = true;
  int usable_joints = 0;
  for (int i = 0; i < N; ++i) {
    const auto u = static_cast<std::size_t>(i);
    joint_usable_[u] = false;
    if (!joints_read) continue;
    const hal::JointMeasurement& m = joints[u];
    const bool ok = check_joint_health(in, i, m) && check_joint_age(in, i, m) && check_joint_values(i, m);
    if (ok) {
      check_joint_limits(i, m);
      if (std::abs(m.velocity_rad_s) >= config_.rest_velocity_rad_s) rest = false;
      ++usable_joints;
    }
    joint_usable_[u] = ok;
    all_joints = all_joints && ok;
  }
  at_rest_ = usable_joints > 0 && rest;
  return all_joints;
}

// tpdo_missing for the read as a whole (source -1): the HAL's read failed or gave another number
// of joints. True if there are N samples to check.
template <int N>
bool FaultMonitor<N>::check_joint_read(const MonitorInput& in, std::span<const hal::JointMeasurement> joints) {
  const bool read = in.joint_status == hal::Status::kOk && joints.size() == static_cast<std::size_t>(N);
  if (!read) faults_.raise(Fault::kTpdoMissing, -1, static_cast<double>(in.joint_status));
  return read;
}

// The HAL's health flag of the sample: tpdo_missing, measurement_stale, drive_fault, and
// left_operation unless the drives are disabled on purpose (the sample is unusable either way).
template <int N>
bool FaultMonitor<N>::check_joint_health(const MonitorInput& in, int i, const hal::JointMeasurement& m) {
  switch (m.health) {
    case hal::JointHealth::kOk: return true;
    case hal::JointHealth::kNoData: faults_.raise(Fault::kTpdoMissing, i, 0.0); return false;
    case hal::JointHealth::kStale: faults_.raise(Fault::kMeasurementStale, i, 0.0); return false;
    case hal::JointHealth::kDriveFault: faults_.raise(Fault::kDriveFault, i, 0.0); return false;
    case hal::JointHealth::kNotOperational:
      if (in.drives_should_be_enabled) faults_.raise(Fault::kLeftOperation, i, 0.0);
      return false;
  }
  return true;  // no JointHealth value gets here
}

// measurement_stale: the sample's stamp more than joint_stale_ns before now (value: its age, s).
template <int N>
bool FaultMonitor<N>::check_joint_age(const MonitorInput& in, int i, const hal::JointMeasurement& m) {
  if (!(in.now_ns > m.stamp_ns && in.now_ns - m.stamp_ns > config_.joint_stale_ns)) return true;
  faults_.raise(Fault::kMeasurementStale, i, static_cast<double>(in.now_ns - m.stamp_ns) * 1e-9);
  return false;
}

// invalid_measurement: a NaN or infinity in the sample, or a joint rate no joint of this class has.
template <int N>
bool FaultMonitor<N>::check_joint_values(int i, const hal::JointMeasurement& m) {
  const bool invalid = !std::isfinite(m.position_rad) || !std::isfinite(m.velocity_rad_s) || !std::isfinite(m.torque_nm) ||
                       std::abs(m.velocity_rad_s) > config_.implausible_joint_rate;
  if (!invalid) return true;
  faults_.raise(Fault::kInvalidMeasurement, i, m.velocity_rad_s);
  return false;
}

// position_limit, velocity_limit, torque_limit: a usable sample beyond its limit.
template <int N>
void FaultMonitor<N>::check_joint_limits(int i, const hal::JointMeasurement& m) {
  const FaultConfig<N>& c = config_;
  if (m.position_rad < c.position_min(i) || m.position_rad > c.position_max(i))
    faults_.raise(Fault::kPositionLimit, i, m.position_rad);
  if (std::abs(m.velocity_rad_s) > c.velocity_max(i)) faults_.raise(Fault::kVelocityLimit, i, m.velocity_rad_s);
  if (std::abs(m.torque_nm) > c.torque_max(i)) faults_.raise(Fault::kTorqueLimit, i, m.torque_nm);
}

// encoder_mismatch: each usable joint's position against the integral of its velocity since the
// anchor (see fault_monitor.hpp).
template <int N>
void FaultMonitor<N>::check_encoders(std::span<const hal::JointMeasurement> joints) {
  if (!anchored_) return;
  for (int i = 0; i < N; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!joint_usable_[u]) continue;  // never true unless the read gave N samples
    const hal::JointMeasurement& m = joints[u];
    const double dt = m.stamp_ns > prev_stamp_ns_ ? static_cast<double>(m.stamp_ns - prev_stamp_ns_) * 1e-9 : 0.0;
    // Over a frame, with the velocity monotonic between its two samples (or a step at either end,
    // as an ideal velocity drive makes it), the position moves by between dt·min and dt·max of the
    // two velocities; what it moves beyond that range is unexplained by the velocity, and adds up.
    const double dq = m.position_rad - q_prev_[u];
    const double lo = dt * std::min(dq_prev_[u], m.velocity_rad_s);
    const double hi = dt * std::max(dq_prev_[u], m.velocity_rad_s);
    residual_[u] += dq - std::clamp(dq, lo, hi);
    const double residual = residual_[u];
    if (std::abs(residual) > config_.encoder_tolerance_rad) {
      faults_.raise(Fault::kEncoderMismatch, i, residual);
    } else if (++anchor_age_[u] >= kReanchorFrames && std::abs(residual) <= 0.25 * config_.encoder_tolerance_rad) {
      // Agreeing: start again from here, so that small differences (position quantization,
      // round-off) never add up to the tolerance over a long run.
      residual_[u] = 0.0;
      anchor_age_[u] = 0;
    }
  }
}

// The encoder check's memory of this frame: the samples the next frame's integral starts from, or,
// after a frame in which a joint was not usable (a gap in the velocities), a new anchor at the next
// frame in which every joint is.
template <int N>
void FaultMonitor<N>::move_encoder_anchor(std::span<const hal::JointMeasurement> joints, bool all_joints) {
  if (!all_joints) {
    anchored_ = false;
    return;
  }
  if (!anchored_) {
    residual_ = {};
    anchor_age_ = {};
    anchored_ = true;
  }
  for (int i = 0; i < N; ++i) {
    dq_prev_[static_cast<std::size_t>(i)] = joints[static_cast<std::size_t>(i)].velocity_rad_s;
    q_prev_[static_cast<std::size_t>(i)] = joints[static_cast<std::size_t>(i)].position_rad;
  }
  prev_stamp_ns_ = joints[0].stamp_ns;
}

// navigation_stale: no sample, one the HAL flags missing or stale, or one stamped more than
// nav_stale_ns before now (value: its age in s, or -1 without a sample).
template <int N>
bool FaultMonitor<N>::check_navigation_age(const MonitorInput& in, const hal::BaseNavState& nav) {
  const bool read = in.nav_status == hal::Status::kOk;
  const bool stale = !read || nav.health == hal::NavHealth::kNoData || nav.health == hal::NavHealth::kStale ||
                     (in.now_ns > nav.stamp_ns && in.now_ns - nav.stamp_ns > config_.nav_stale_ns);
  if (!stale) return true;
  const double age = read && in.now_ns > nav.stamp_ns ? static_cast<double>(in.now_ns - nav.stamp_ns) * 1e-9 : -1.0;
  faults_.raise(Fault::kNavigationStale, -1, age);
  return false;
}

// invalid_measurement (source N, the navigation node): a sample the node flags invalid, a NaN or
// infinity, an attitude quaternion whose norm is off by more than 1e-2, or a base position, speed
// or rate beyond what is physically possible (value: the quaternion's norm, NaN if not finite).
template <int N>
bool FaultMonitor<N>::check_navigation_values(const hal::BaseNavState& nav) {
  const FaultConfig<N>& c = config_;
  const double qn = std::sqrt(nav.attitude_wxyz[0] * nav.attitude_wxyz[0] + nav.attitude_wxyz[1] * nav.attitude_wxyz[1] +
                              nav.attitude_wxyz[2] * nav.attitude_wxyz[2] + nav.attitude_wxyz[3] * nav.attitude_wxyz[3]);
  const bool finite = finite3(nav.position_m) && finite3(nav.velocity_m_s) && finite3(nav.angular_velocity_rad_s) &&
                      std::isfinite(qn);
  const bool invalid = nav.health == hal::NavHealth::kInvalid || !finite || std::abs(qn - 1.0) > 1e-2 ||
                       norm3(nav.position_m) > c.nav_position_limit_m || norm3(nav.velocity_m_s) > c.implausible_base_speed ||
                       norm3(nav.angular_velocity_rad_s) > c.implausible_base_rate;
  if (!invalid) return true;
  faults_.raise(Fault::kInvalidMeasurement, N, finite ? qn : std::nan(""));
  return false;
}

// heartbeat_lost and emcy, per node (the joints' drives 0..N-1, then the navigation node N).
template <int N>
void FaultMonitor<N>::check_nodes(const hal::LinkHealth& l) {
  static_assert(N < 32, "one bit per node in LinkHealth's masks");
  for (int node = 0; node <= N; ++node) {
    const std::uint32_t node_bit = 1u << static_cast<unsigned>(node);
    if ((l.heartbeat_lost & node_bit) != 0) faults_.raise(Fault::kHeartbeatLost, node, 0.0);
    if ((l.emcy_active & node_bit) != 0) faults_.raise(Fault::kEmcy, node, l.last_emcy_code);
  }
}

// bus_error_warning, bus_error_passive, bus_off: each bus's CAN controller state (source: the bus).
template <int N>
void FaultMonitor<N>::check_bus_state(const hal::LinkHealth& l) {
  for (int b = 0; b < l.bus_count && b < hal::kMaxCanBuses; ++b) {
    const int source = fault::bus_source(b);
    switch (l.buses[static_cast<std::size_t>(b)].state) {
      case hal::BusState::kErrorActive: break;
      case hal::BusState::kErrorWarning: faults_.raise(Fault::kBusErrorWarning, source, 0.0); break;
      case hal::BusState::kErrorPassive: faults_.raise(Fault::kBusErrorPassive, source, 0.0); break;
      case hal::BusState::kBusOff: faults_.raise(Fault::kBusOff, source, 0.0); break;
    }
  }
}

// tx_timeout: a bus's TX timeouts or refused sends grew since the last frame (source: the first
// such bus; value: by how many, over every bus).
template <int N>
void FaultMonitor<N>::check_tx_timeouts(const hal::LinkHealth& l) {
  std::uint64_t grown = 0;
  int first = -1;
  for (int b = 0; b < l.bus_count && b < hal::kMaxCanBuses; ++b) {
    const auto u = static_cast<std::size_t>(b);
    const hal::BusLinkHealth& h = l.buses[u];
    const std::uint64_t d = (h.tx_timeouts - tx_timeouts_[u]) + (h.send_failures - send_failures_[u]);
    if (link_seen_ && d > 0) {
      grown += d;
      if (first < 0) first = b;
    }
    tx_timeouts_[u] = h.tx_timeouts;
    send_failures_[u] = h.send_failures;
  }
  if (first >= 0) faults_.raise(Fault::kTxTimeout, fault::bus_source(first), static_cast<double>(grown));
  link_seen_ = true;
}

// slip_run: the runtime reported a run of at least slip_run_limit consecutive slips.
template <int N>
void FaultMonitor<N>::check_slip_run(const MonitorInput& in) {
  if (in.slip_run >= config_.slip_run_limit) faults_.raise(Fault::kSlipRun, -1, in.slip_run);
}

template <int N>
bool FaultMonitor<N>::check_command(Eigen::Matrix<double, N, 1>& command) {
  bool clamped = false;
  for (int i = 0; i < N; ++i) {
    const double limit = config_.command_max(i);
    double& v = command(i);
    if (!std::isfinite(v)) {
      faults_.raise(Fault::kCommandSaturated, i, v);
      v = 0.0;
      clamped = true;
    } else if (std::abs(v) > limit) {
      faults_.raise(Fault::kCommandSaturated, i, v);
      v = v > 0.0 ? limit : -limit;
      clamped = true;
    }
  }
  return clamped;
}

#define FF_INSTANTIATE(N) template class FaultMonitor<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::fault
