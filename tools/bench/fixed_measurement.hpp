#pragma once
// A fixed, healthy measurement for the executive on a lockstep port: the joint angles given, the
// joint rates and the base's pose and twist nonzero. Allocation-free and without host code, so the
// host benchmarks and the bare-metal frame-bench image (tools/targets/images) time the executive on
// the same sample.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"

namespace ff::bench {

// A base pose and twist away from the identity, so that no product is trivially zero.
inline model::BaseState sample_base() {
  model::BaseState b;
  b.position = Eigen::Vector3d(0.12, -0.34, 0.05);
  b.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  b.velocity = Eigen::Vector3d(0.01, -0.02, 0.005);
  b.angular_velocity = Eigen::Vector3d(0.002, 0.001, -0.003);
  return b;
}

template <int N>
model::JointVector<N> sample_dq() {
  model::JointVector<N> dq;
  for (int i = 0; i < N; ++i) dq(i) = 0.05 * (i + 1) * ((i % 2) ? -1.0 : 1.0);
  return dq;
}

// Publishes one fixed, healthy measurement (q from the scenario, dq and the base twist nonzero),
// stamped at the port's time, so that the executive never extrapolates a stale sample.
template <int N>
void publish_fixed_measurement(hal::sim::LockstepPort& port, const model::JointVector<N>& q, std::uint64_t t_ns) {
  const model::JointVector<N> dq = sample_dq<N>();
  std::array<hal::JointMeasurement, N> m{};
  for (int i = 0; i < N; ++i) {
    auto& s = m[static_cast<std::size_t>(i)];
    s.position_rad = q(i);
    s.velocity_rad_s = dq(i);
    s.torque_nm = 0.0;
    s.stamp_ns = t_ns;
    s.health = hal::JointHealth::kOk;
  }
  port.publish_joints(std::span<const hal::JointMeasurement>(m.data(), m.size()));
  const model::BaseState b = sample_base();
  const Eigen::Quaterniond att(b.rotation);
  hal::BaseNavState nav;
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    nav.position_m[u] = b.position(i);
    nav.velocity_m_s[u] = b.velocity(i);
    nav.angular_velocity_rad_s[u] = b.angular_velocity(i);
  }
  nav.attitude_wxyz = {att.w(), att.x(), att.y(), att.z()};
  nav.stamp_ns = t_ns;
  nav.health = hal::NavHealth::kOk;
  port.publish_navigation(nav);
  port.set_time_ns(t_ns);
}

}  // namespace ff::bench
