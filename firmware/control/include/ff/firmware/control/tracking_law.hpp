#pragma once
// The discrete-time tracking law with the transpose of the GJM, Eq. (2) of the paper:
//   τ_d(k) = J_Lᵀ [k̂_p e_PI − K̂_LV v_E] + J_Aᵀ [k̂_o e_OI − K̂_AV ω_E]
// with gains that follow the desired velocity: k̂_p = k_p (1 + α_L ν_L), K̂_LV = K_LV (1 − β_L ν_L),
// and likewise for orientation with ν_A. Only Jᵀ is used, so the law is defined at singular
// configurations where J* has no inverse. The task rows select which of the six rows of J* (and of
// the error) the law acts on: all six, or a position-only task (v_x, v_y, v_z) that leaves a
// 7-joint arm four degrees of freedom for its null space.
#include <cstdint>

#include <Eigen/Core>

#include "ff/firmware/control/null_space.hpp"
#include "ff/firmware/control/trajectory.hpp"
#include "ff/firmware/model/free_floating_model.hpp"

namespace ff::control {

struct TrackingGains {
  double kp = 0.0;  // position gain k_p > 0
  double ko = 0.0;  // orientation gain k_o > 0
  Eigen::Matrix3d k_lv = Eigen::Matrix3d::Zero();  // K_LV, symmetric positive definite
  Eigen::Matrix3d k_av = Eigen::Matrix3d::Zero();  // K_AV, symmetric positive definite
  double alpha_l = 0.0, alpha_a = 0.0;  // >= 0
  double beta_l = 0.0, beta_a = 0.0;    // in [0, 1]
  std::uint8_t task_rows = kAllTaskRows;  // bit r: row r of J* (v_x, v_y, v_z, ω_x, ω_y, ω_z); not 0
  NullSpaceGains null_space;            // the self-motion term added to τ_d (null_space.hpp)

  static constexpr std::uint8_t kAllTaskRows = 0x3F;
  static constexpr std::uint8_t kPositionRows = 0x07;
};

// What the law saw and computed at one step, for telemetry.
struct TrackingTerms {
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();  // e_PI
  Eigen::Vector3d e_o = Eigen::Vector3d::Zero();  // e_OI
  double nu_l = 0.0, nu_a = 0.0;
};

// ν = ‖desired‖ / max, and 0 (not NaN) when the maximum is 0: a path without that motion.
[[nodiscard]] double velocity_ratio(double desired_norm, double max_norm);

// e_OI = −½ E_Xᵀ E_OI = ½ (n_E × n_T + s_E × s_T + a_E × a_T).
[[nodiscard]] Eigen::Vector3d orientation_error(const Eigen::Matrix3d& ee_rotation,
                                                const Eigen::Matrix3d& target_rotation);

template <int N>
class TrackingLaw {
 public:
  explicit TrackingLaw(const TrackingGains& gains) : gains_(gains) {}
  [[nodiscard]] const TrackingGains& gains() const { return gains_; }

  // ee_twist = [v_E; ω_E]; the target is the path sample at this step; max speeds from the path.
  [[nodiscard]] model::JointVector<N> compute(const model::Data<N>& d, const model::Vector6& ee_twist,
                                              const TrajectorySample& target, double max_speed,
                                              double max_angular_speed, TrackingTerms& terms) const;

 private:
  TrackingGains gains_;
};

}  // namespace ff::control
