#include "ff/firmware/control/tracking_law.hpp"

#include <Eigen/Geometry>

#include "ff/firmware/joint_counts.hpp"

namespace ff::control {

double velocity_ratio(double desired_norm, double max_norm) {
  return max_norm > 0.0 ? desired_norm / max_norm : 0.0;
}

Eigen::Vector3d orientation_error(const Eigen::Matrix3d& ee_rotation, const Eigen::Matrix3d& target_rotation) {
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  for (int axis = 0; axis < 3; ++axis) e += ee_rotation.col(axis).cross(target_rotation.col(axis));
  return 0.5 * e;
}

template <int N>
model::JointVector<N> TrackingLaw<N>::compute(const model::Data<N>& d, const model::Vector6& ee_twist,
                                              const TrajectorySample& target, double max_speed,
                                              double max_angular_speed, TrackingTerms& terms) const {
  terms.nu_l = velocity_ratio(target.velocity.norm(), max_speed);
  terms.nu_a = velocity_ratio(target.angular_velocity.norm(), max_angular_speed);
  terms.e_p = target.position - d.ee_position;
  terms.e_o = orientation_error(d.ee_rotation, target.rotation);
  const double kp_hat = gains_.kp * (1.0 + gains_.alpha_l * terms.nu_l);
  const double ko_hat = gains_.ko * (1.0 + gains_.alpha_a * terms.nu_a);
  const double lv_scale = 1.0 - gains_.beta_l * terms.nu_l;
  const double av_scale = 1.0 - gains_.beta_a * terms.nu_a;
  Eigen::Vector3d force = kp_hat * terms.e_p - lv_scale * (gains_.k_lv * ee_twist.head<3>());
  Eigen::Vector3d moment = ko_hat * terms.e_o - av_scale * (gains_.k_av * ee_twist.tail<3>());
  // Rows outside the task get no force: J*ᵀ then ignores them.
  for (int r = 0; r < 3; ++r) {
    if ((gains_.task_rows & (1U << static_cast<unsigned>(r))) == 0U) force(r) = 0.0;
    if ((gains_.task_rows & (1U << static_cast<unsigned>(r + 3))) == 0U) moment(r) = 0.0;
  }
  model::JointVector<N> tau;
  tau.noalias() = d.j_star.template topRows<3>().transpose() * force;
  tau.noalias() += d.j_star.template bottomRows<3>().transpose() * moment;
  return tau;
}

#define FF_INSTANTIATE(N) template class TrackingLaw<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::control
