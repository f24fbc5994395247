#pragma once
// Straight-line path of the point of interest with quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵,
// τ = t / t_f, and an orientation that is held, or turned about a fixed inertial axis by the same
// time scaling (a slerp between the start and final orientation).
#include <Eigen/Core>

namespace ff::control {

struct PathSpec {
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero();   // Σ_I, m
  double duration = 1.0;                                    // t_f, s
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::UnitZ(); // Σ_I, unit
  double rotation_angle = 0.0;                              // rad; 0 holds the orientation
};

// The path from a pose to a target pose in `duration`: the displacement between the positions and
// the rotation R_target·R_fromᵀ as an axis and an angle (0, holding the orientation, when the two
// agree to 1e-12 rad). `to_rotation` null: the orientation is held.
[[nodiscard]] PathSpec path_between(const Eigen::Vector3d& from_position, const Eigen::Matrix3d& from_rotation,
                                    const Eigen::Vector3d& to_position, const Eigen::Matrix3d* to_rotation,
                                    double duration);

struct TrajectorySample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();        // p_d
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    // desired Σ_E to Σ_I
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();        // v_Ed
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();// ω_Ed
};

class StraightLineTrajectory {
 public:
  // The path starts where the end effector is when start() is called.
  void start(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation, const PathSpec& spec);
  [[nodiscard]] bool started() const { return started_; }
  [[nodiscard]] TrajectorySample sample(double t) const;
  [[nodiscard]] double duration() const { return spec_.duration; }
  // Maxima of ‖v_Ed‖ and ‖ω_Ed‖ over the path: 1.875 · distance / t_f, 1.875 · angle / t_f.
  [[nodiscard]] double max_speed() const { return max_speed_; }
  [[nodiscard]] double max_angular_speed() const { return max_angular_speed_; }

  // The quintic time scaling and its derivative with respect to τ.
  [[nodiscard]] static double scaling(double tau);
  [[nodiscard]] static double scaling_rate(double tau);

 private:
  Eigen::Vector3d start_position_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d start_rotation_ = Eigen::Matrix3d::Identity();
  PathSpec spec_{};
  double max_speed_ = 0.0;
  double max_angular_speed_ = 0.0;
  bool started_ = false;
};

}  // namespace ff::control
