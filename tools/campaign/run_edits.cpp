#include "ff/tools/campaign/run_edits.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "ff/tools/campaign/random.hpp"

namespace ff::campaign {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

bool positive(double v, std::string& problem) {
  if (v > 0.0) return true;
  problem = "must be > 0 (not physical); truncate the distribution (min:) to keep it physical";
  return false;
}
bool non_negative(double v, std::string& problem) {
  if (v >= 0.0) return true;
  problem = "must be >= 0 (not physical); truncate the distribution (min:) to keep it physical";
  return false;
}

}  // namespace

description::InertialEdit& RunEdits::edit_of(const std::string& link) {
  for (description::InertialEdit& e : inertial_)
    if (e.link == link) return e;
  inertial_.push_back(description::InertialEdit{});
  inertial_.back().link = link;
  return inertial_.back();
}

bool RunEdits::apply_link(const Parameter& p, double v, std::string& problem) {
  description::InertialEdit& e = edit_of(p.link);
  inertial_parameters_.push_back("parameters." + p.name);
  switch (p.target) {
    case Target::kLinkMassFactor: e.mass_factor *= v; return positive(v, problem);
    case Target::kLinkInertiaFactor: e.inertia_factor *= v; return positive(v, problem);
    case Target::kLinkIxxFactor: e.inertia_factor.x() *= v; return positive(v, problem);
    case Target::kLinkIyyFactor: e.inertia_factor.y() *= v; return positive(v, problem);
    case Target::kLinkIzzFactor: e.inertia_factor.z() *= v; return positive(v, problem);
    default: e.com_offset(p.axis) += v; return true;  // kLinkComX/Y/Z
  }
}

bool RunEdits::apply_joint(const Parameter& p, double v, std::string& problem) {
  const auto j = static_cast<std::size_t>(p.joint);
  description::DriveSpec& dr = s_.drives;
  const auto per_joint = [&](std::vector<double>& list) -> double& {
    list.resize(s_.robot.joints.size(), 0.0);
    return list[j];
  };
  switch (p.target) {
    case Target::kPiKpFactor:
    case Target::kPiKiFactor: {
      std::vector<double>& gains = p.target == Target::kPiKpFactor ? dr.pi_kp : dr.pi_ki;
      if (gains.size() <= j) {
        problem = "the scenario has no PI gains (drives.pi_kp, drives.pi_ki) to scale";
        return false;
      }
      gains[j] *= v;
      return positive(v, problem);
    }
    case Target::kFrictionViscous: per_joint(dr.friction_viscous) = v; return non_negative(v, problem);
    case Target::kFrictionCoulomb: per_joint(dr.friction_coulomb) = v; return non_negative(v, problem);
    default: s_.initial.q[j] += v * kDeg; return true;  // kInitialQDeg
  }
}

bool RunEdits::apply(const Parameter& p, double v, std::string& problem) {
  switch (p.target) {
    case Target::kLinkMassFactor:
    case Target::kLinkInertiaFactor:
    case Target::kLinkIxxFactor:
    case Target::kLinkIyyFactor:
    case Target::kLinkIzzFactor:
    case Target::kLinkComX:
    case Target::kLinkComY:
    case Target::kLinkComZ: return apply_link(p, v, problem);
    case Target::kInitialQDeg:
    case Target::kPiKpFactor:
    case Target::kPiKiFactor:
    case Target::kFrictionViscous:
    case Target::kFrictionCoulomb: return apply_joint(p, v, problem);
    case Target::kBaseRotXDeg:
    case Target::kBaseRotYDeg:
    case Target::kBaseRotZDeg:
      base_rotation_deg_(static_cast<int>(p.target) - static_cast<int>(Target::kBaseRotXDeg)) = v;
      return true;
    case Target::kFaultKind: fault_ = fault_kind_of(c_, d_); return true;
    case Target::kFaultAt: fault_at_ = v; return true;
    case Target::kBusJitterUs:
      s_.bus_jitter_s = v * 1e-6;
      if (!non_negative(v, problem)) return false;
      if (s_.bus_jitter_s > s_.rates.inner_period) problem = "more than a cycle (the scenario's rates.inner_period)";
      return problem.empty();
    default: return apply_navigation(p, v, problem);
  }
}

bool RunEdits::apply_navigation(const Parameter& p, double v, std::string& problem) {
  description::NavigationErrorSpec& n = s_.navigation;
  switch (p.target) {
    case Target::kNavPositionNoise: n.position_noise_density = v; return non_negative(v, problem);
    case Target::kNavAttitudeNoise: n.attitude_noise_density = v; return non_negative(v, problem);
    case Target::kNavVelocityNoise: n.velocity_noise_density = v; return non_negative(v, problem);
    case Target::kNavAngularVelocityNoise: n.angular_velocity_noise_density = v; return non_negative(v, problem);
    case Target::kNavPositionBias: n.position_bias[p.axis] = v; return true;
    case Target::kNavAttitudeBias: n.attitude_bias[p.axis] = v; return true;
    case Target::kNavVelocityBias: n.velocity_bias[p.axis] = v; return true;
    default: n.angular_velocity_bias[p.axis] = v; return true;  // kNavAngularVelocityBias
  }
}

bool RunEdits::finish(std::string& problem) {
  // The run's own random streams: the navigation noise, the bus jitter, a fault's own draws.
  s_.navigation.seed = mix64(d_.seed ^ 1) >> 1;  // the loader's range: 0 .. 2^63 - 1
  s_.bus_jitter_seed = mix64(d_.seed ^ 2) >> 1;
  if (base_rotation_deg_ != Eigen::Vector3d::Zero()) {
    const auto& w = s_.initial.base_attitude_wxyz;
    const Eigen::Vector3d r = base_rotation_deg_ * kDeg;
    const Eigen::Quaterniond turned =
        (Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r.normalized())) * Eigen::Quaterniond(w[0], w[1], w[2], w[3]))
            .normalized();
    s_.initial.base_attitude_wxyz = {turned.w(), turned.x(), turned.y(), turned.z()};
  }
  if (fault_ != nullptr) {
    sim::FaultSpec f = fault_->fault;
    if (fault_at_ >= 0.0) f.at_s = fault_at_;
    f.seed = mix64(d_.seed ^ 3) >> 1;  // the loader's range: 0 .. 2^63 - 1
    if (f.at_s >= s_.duration) {
      problem = "fault kind " + fault_->name + " starts at " + std::to_string(f.at_s) + " s, after the run's end";
      return false;
    }
    s_.faults.push_back(f);
  }
  if (inertial_.empty()) return true;
  description::RobotDescription plant;
  std::string error;
  if (!description::load_urdf(s_.robot.source_file, s_.robot.end_effector_frame, inertial_, plant, error)) {
    std::string names;
    for (const std::string& n : inertial_parameters_) names += (names.empty() ? "" : ", ") + n;
    problem = names + ": " + error + " (not physical; truncate the distribution to keep it physical)";
    return false;
  }
  s_.plant_robot = std::move(plant);
  return true;
}

}  // namespace ff::campaign
