#include "fault/fault_monitor.hpp"

#include <algorithm>
#include <cmath>

#include "ff/joint_counts.hpp"

namespace ff::fault {

namespace {
bool finite3(const std::array<double, 3>& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }
double norm3(const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
}  // namespace

template <int N>
void FaultMonitor<N>::evaluate(const MonitorInput& in, std::span<const hal::JointMeasurement> joints,
                               const hal::BaseNavState& nav) {
  faults_ = FaultSet{};
  const FaultConfig<N>& c = config_;
  const bool joints_read = in.joint_status == hal::Status::kOk && joints.size() == static_cast<std::size_t>(N);
  if (!joints_read) faults_.raise(Fault::kTpdoMissing, -1, static_cast<double>(in.joint_status));

  bool all_joints = joints_read;
  bool rest = true;
  int usable_joints = 0;
  for (int i = 0; i < N; ++i) {
    const auto u = static_cast<std::size_t>(i);
    joint_usable_[u] = false;
    if (!joints_read) continue;
    const hal::JointMeasurement& m = joints[u];
    bool ok = true;
    switch (m.health) {
      case hal::JointHealth::kOk: break;
      case hal::JointHealth::kNoData: faults_.raise(Fault::kTpdoMissing, i, 0.0); ok = false; break;
      case hal::JointHealth::kStale: faults_.raise(Fault::kMeasurementStale, i, 0.0); ok = false; break;
      case hal::JointHealth::kDriveFault: faults_.raise(Fault::kDriveFault, i, 0.0); ok = false; break;
      case hal::JointHealth::kNotOperational:
        if (in.drives_should_be_enabled) faults_.raise(Fault::kLeftOperation, i, 0.0);
        ok = false;
        break;
    }
    if (ok && in.now_ns > m.stamp_ns && in.now_ns - m.stamp_ns > c.joint_stale_ns) {
      faults_.raise(Fault::kMeasurementStale, i, static_cast<double>(in.now_ns - m.stamp_ns) * 1e-9);
      ok = false;
    }
    if (ok && (!std::isfinite(m.position_rad) || !std::isfinite(m.velocity_rad_s) || !std::isfinite(m.torque_nm) ||
               std::abs(m.velocity_rad_s) > c.implausible_joint_rate)) {
      faults_.raise(Fault::kInvalidMeasurement, i, m.velocity_rad_s);
      ok = false;
    }
    if (ok) {
      if (m.position_rad < c.position_min(i) || m.position_rad > c.position_max(i))
        faults_.raise(Fault::kPositionLimit, i, m.position_rad);
      if (std::abs(m.velocity_rad_s) > c.velocity_max(i)) faults_.raise(Fault::kVelocityLimit, i, m.velocity_rad_s);
      if (std::abs(m.torque_nm) > c.torque_max(i)) faults_.raise(Fault::kTorqueLimit, i, m.torque_nm);
      if (std::abs(m.velocity_rad_s) >= c.rest_velocity_rad_s) rest = false;
      ++usable_joints;
    }
    joint_usable_[u] = ok;
    all_joints = all_joints && ok;
  }

  // Encoder check: each usable joint's position against the integral of its velocity.
  for (int i = 0; i < N && joints_read; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const hal::JointMeasurement& m = joints[u];
    if (!joint_usable_[u]) continue;
    if (!anchored_) continue;
    const double dt = m.stamp_ns > prev_stamp_ns_ ? static_cast<double>(m.stamp_ns - prev_stamp_ns_) * 1e-9 : 0.0;
    // Over a frame, with the velocity monotonic between its two samples (or a step at either end,
    // as an ideal velocity drive makes it), the position moves by between dt·min and dt·max of the
    // two velocities; what it moves beyond that range is unexplained by the velocity, and adds up.
    const double dq = m.position_rad - q_prev_[u];
    const double lo = dt * std::min(dq_prev_[u], m.velocity_rad_s);
    const double hi = dt * std::max(dq_prev_[u], m.velocity_rad_s);
    residual_[u] += dq - std::clamp(dq, lo, hi);
    const double residual = residual_[u];
    if (std::abs(residual) > c.encoder_tolerance_rad) {
      faults_.raise(Fault::kEncoderMismatch, i, residual);
    } else if (++anchor_age_[u] >= kReanchorFrames && std::abs(residual) <= 0.25 * c.encoder_tolerance_rad) {
      // Agreeing: start again from here, so that small differences (position quantization,
      // round-off) never add up to the tolerance over a long run.
      residual_[u] = 0.0;
      anchor_age_[u] = 0;
    }
  }
  if (all_joints) {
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
  } else {
    anchored_ = false;  // a gap in the velocities: start the integral again at the next full frame
  }

  // Navigation.
  bool nav_ok = in.nav_status == hal::Status::kOk;
  if (!nav_ok || nav.health == hal::NavHealth::kNoData || nav.health == hal::NavHealth::kStale ||
      (in.now_ns > nav.stamp_ns && in.now_ns - nav.stamp_ns > c.nav_stale_ns)) {
    const double age = nav_ok && in.now_ns > nav.stamp_ns ? static_cast<double>(in.now_ns - nav.stamp_ns) * 1e-9 : -1.0;
    faults_.raise(Fault::kNavigationStale, -1, age);
    nav_ok = false;
  }
  if (nav_ok) {
    const double qn = std::sqrt(nav.attitude_wxyz[0] * nav.attitude_wxyz[0] + nav.attitude_wxyz[1] * nav.attitude_wxyz[1] +
                                nav.attitude_wxyz[2] * nav.attitude_wxyz[2] + nav.attitude_wxyz[3] * nav.attitude_wxyz[3]);
    const bool finite = finite3(nav.position_m) && finite3(nav.velocity_m_s) && finite3(nav.angular_velocity_rad_s) &&
                        std::isfinite(qn);
    if (nav.health == hal::NavHealth::kInvalid || !finite || std::abs(qn - 1.0) > 1e-2 ||
        norm3(nav.position_m) > c.nav_position_limit_m || norm3(nav.velocity_m_s) > c.implausible_base_speed ||
        norm3(nav.angular_velocity_rad_s) > c.implausible_base_rate) {
      faults_.raise(Fault::kInvalidMeasurement, N, finite ? qn : std::nan(""));
      nav_ok = false;
    }
  }

  // The link.
  if (in.link != nullptr) {
    const hal::LinkHealth& l = *in.link;
    static_assert(N < 32, "one bit per node in LinkHealth's masks");
    for (int node = 0; node <= N; ++node) {
      const std::uint32_t bit = 1u << static_cast<unsigned>(node);
      if ((l.heartbeat_lost & bit) != 0) faults_.raise(Fault::kHeartbeatLost, node, 0.0);
      if ((l.emcy_active & bit) != 0) faults_.raise(Fault::kEmcy, node, l.last_emcy_code);
    }
    switch (l.bus_state) {
      case hal::BusState::kErrorActive: break;
      case hal::BusState::kErrorWarning: faults_.raise(Fault::kBusErrorWarning, -1, 0.0); break;
      case hal::BusState::kErrorPassive: faults_.raise(Fault::kBusErrorPassive, -1, 0.0); break;
      case hal::BusState::kBusOff: faults_.raise(Fault::kBusOff, -1, 0.0); break;
    }
    if (link_seen_ && (l.tx_timeouts > tx_timeouts_ || l.send_failures > send_failures_))
      faults_.raise(Fault::kTxTimeout, -1, static_cast<double>((l.tx_timeouts - tx_timeouts_) + (l.send_failures - send_failures_)));
    tx_timeouts_ = l.tx_timeouts;
    send_failures_ = l.send_failures;
    link_seen_ = true;
  }
  if (in.slip_run >= c.slip_run_limit) faults_.raise(Fault::kSlipRun, -1, in.slip_run);

  usable_ = all_joints && nav_ok;
  at_rest_ = usable_joints > 0 && rest;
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
