#include "ff/firmware/control/trajectory.hpp"

#include <Eigen/Geometry>

namespace ff::control {

// Peak of ds/dτ for the quintic, at τ = 1/2.
constexpr double kPeakScalingRate = 1.875;

double StraightLineTrajectory::scaling(double tau) {
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  const double t3 = tau * tau * tau;
  return t3 * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

double StraightLineTrajectory::scaling_rate(double tau) {
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  const double t2 = tau * tau;
  return 30.0 * t2 * (1.0 - 2.0 * tau + t2);
}

void StraightLineTrajectory::start(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                                   const PathSpec& spec) {
  start_position_ = position;
  start_rotation_ = rotation;
  spec_ = spec;
  max_speed_ = kPeakScalingRate * spec.displacement.norm() / spec.duration;
  max_angular_speed_ = kPeakScalingRate * (spec.rotation_angle < 0 ? -spec.rotation_angle : spec.rotation_angle) /
                       spec.duration;
  started_ = true;
}

PathSpec path_between(const Eigen::Vector3d& from_position, const Eigen::Matrix3d& from_rotation,
                      const Eigen::Vector3d& to_position, const Eigen::Matrix3d* to_rotation, double duration) {
  PathSpec spec;
  spec.displacement = to_position - from_position;
  spec.duration = duration;
  if (to_rotation != nullptr) {
    const Eigen::AngleAxisd turn(*to_rotation * from_rotation.transpose());
    if (turn.angle() > 1e-12) {
      spec.rotation_axis = turn.axis();
      spec.rotation_angle = turn.angle();
    }
  }
  return spec;
}

TrajectorySample StraightLineTrajectory::sample(double t) const {
  const double tau = t / spec_.duration;
  const double s = scaling(tau);
  const double s_dot = scaling_rate(tau) / spec_.duration;
  TrajectorySample out;
  out.position = start_position_ + s * spec_.displacement;
  out.velocity = s_dot * spec_.displacement;
  if (spec_.rotation_angle != 0.0) {
    out.rotation = Eigen::AngleAxisd(s * spec_.rotation_angle, spec_.rotation_axis).toRotationMatrix() *
                   start_rotation_;
    out.angular_velocity = (s_dot * spec_.rotation_angle) * spec_.rotation_axis;
  } else {
    out.rotation = start_rotation_;
  }
  return out;
}

}  // namespace ff::control
