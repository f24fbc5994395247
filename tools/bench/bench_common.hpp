#pragma once

// Shared by the benchmark programs: the project's robots and scenarios, loaded from the source tree
// exactly as the CLI loads them, and a fixed, healthy measurement for the executive. Host code.
//
// Callgrind client requests when valgrind's header is there; no-ops otherwise.
#ifdef FF_HAVE_CALLGRIND
#include <valgrind/callgrind.h>
#else
#define RUNNING_ON_VALGRIND 0
#define CALLGRIND_TOGGLE_COLLECT
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_DUMP_STATS_AT(label) (void)(label)
#endif

#include <cstdio>
#include <cstdlib>
#include <string>

#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/scenario.hpp"

namespace ff::bench {

[[noreturn]] inline void die(const std::string& message) {
  std::fprintf(stderr, "freefloat bench: %s\n", message.c_str());
  std::fflush(stdout);
  std::exit(2);
}

inline std::string source_path(const std::string& relative) { return std::string(FF_SOURCE_DIR) + "/" + relative; }

// The scenario of each joint count: the paper robot (N = 3) and the 7-joint arm on its satellite (N = 7).
inline const char* scenario_file(int n) { return n == 3 ? "sim/scenarios/paper.yaml" : "sim/scenarios/arm7_reach.yaml"; }

inline description::Scenario load_scenario_or_die(const std::string& path) {
  description::Scenario s;
  std::string error;
  if (!description::load_scenario(path, s, error)) die(error);
  return s;
}

template <int N>
model::ModelParams<N> model_params_or_die(const description::RobotDescription& robot) {
  model::ModelParams<N> p;
  std::string error;
  if (!description::to_model_params<N>(robot, p, error)) die(error);
  return p;
}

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
