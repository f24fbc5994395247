#pragma once
// The resolved-motion-rate baseline: the controller that inverts the GJM, the one the
// paper's introduction warns about,
//   q̇_d = J*⁻¹ (ẋ_d + K e),   e = [e_P; e_O] (e_O as in Eq. (2)), ẋ_d = [v_Ed; ω_Ed],
// on M task rows of J* (6×N): for the planar robot the rows x, y and rotation about z (M = 3 = N,
// a square LU), for the 7-joint arm all six (M = 6 < N: the minimum-norm solution
// J*ᵀ (J* J*ᵀ)⁻¹, an M×M LU). M > N gives the least-squares solution (J*ᵀ J*)⁻¹ J*ᵀ.
//
// Each joint's demand is then clipped at the drive's velocity limit, as a real drive saturates,
// and the clip is reported. Near a singular configuration the demand grows like 1/σ_min(J*):
// the law reports the task Jacobian's smallest and largest singular value at every call.
// Fixed-size Eigen only, no heap, no exceptions.
#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "ff/firmware/control/trajectory.hpp"
#include "ff/firmware/model/free_floating_model.hpp"

namespace ff::control {

template <int N, int M>
struct RmrcConfig {
  std::array<int, M> task_rows{};  // rows of J* (0..5: v_x v_y v_z ω_x ω_y ω_z), strictly increasing
  Eigen::Matrix<double, M, 1> gain = Eigen::Matrix<double, M, 1>::Zero();  // K (diagonal), 1/s, >= 0
  model::JointVector<N> velocity_limit = model::JointVector<N>::Zero();  // |q̇_i| <= limit_i, rad/s, > 0
};

enum class RmrcConfigError : std::uint8_t {
  kOk = 0,
  kTaskRowOutOfRange,  // a task row outside 0..5
  kTaskRowsNotIncreasing,
  kNegativeGain,       // a gain < 0 or not finite
  kBadVelocityLimit,   // a velocity limit <= 0 or not finite
};
[[nodiscard]] const char* to_string(RmrcConfigError e);

// What the law saw and did at one call, for telemetry.
struct RmrcTerms {
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();  // e_PI = p_d − p_E
  Eigen::Vector3d e_o = Eigen::Vector3d::Zero();  // e_OI (orientation_error)
  double sigma_min = 0.0;    // smallest singular value of the task rows of J*
  double sigma_max = 0.0;    // largest
  double demand_norm = 0.0;  // ‖q̇_d‖ before the clip (+inf if the solve was not finite)
  double demand_max_abs = 0.0;  // max_i |q̇_d,i| before the clip
  int clipped_joints = 0;    // joints whose demand exceeded the limit (or was not finite)
  bool singular = false;     // the solve gave a non-finite demand: command 0 for those joints
  [[nodiscard]] bool clipped() const { return clipped_joints > 0; }
  [[nodiscard]] double condition() const;  // σ_max / σ_min (+inf at σ_min = 0)
};

template <int N, int M>
class RmrcLaw {
 public:
  using TaskMatrix = Eigen::Matrix<double, M, N>;
  using TaskVector = Eigen::Matrix<double, M, 1>;

  explicit RmrcLaw(const RmrcConfig<N, M>& config) : config_(config) {}
  [[nodiscard]] const RmrcConfig<N, M>& config() const { return config_; }
  [[nodiscard]] RmrcConfigError check() const;

  // The task rows of J* (needs Model::update_generalized_jacobian on d).
  [[nodiscard]] TaskMatrix task_jacobian(const model::Data<N>& d) const;
  // q̇ solving J q̇ = v: J⁻¹ v (M = N), J ᵀ(J Jᵀ)⁻¹ v (M < N), (JᵀJ)⁻¹ Jᵀ v (M > N), by LU.
  [[nodiscard]] static model::JointVector<N> solve(const TaskMatrix& j, const TaskVector& v);
  // Smallest and largest singular value of j, from the eigenvalues of its smaller Gram matrix.
  static void singular_values(const TaskMatrix& j, double& sigma_min, double& sigma_max);

  // The clipped command (rad/s) for the path sample `target`, at the state in d (kinematics and
  // J* up to date). `demand`, if given, receives q̇_d before the clip.
  [[nodiscard]] model::JointVector<N> compute(const model::Data<N>& d, const TrajectorySample& target,
                                              RmrcTerms& terms, model::JointVector<N>* demand = nullptr) const;

 private:
  RmrcConfig<N, M> config_;
};

}  // namespace ff::control
