#pragma once
// Model<N>: the constant robot; Data<N>: every intermediate, allocated once (Pinocchio's split).
//
// Representation. The base's generalized velocity is x_b = [v_0; ω_0]: the velocity of the origin of
// Σ_B and the angular velocity of the base, both in Σ_I. All spatial quantities are expressed in Σ_I
// axes about the base origin r_0, linear part first, so x_b is itself the base's spatial velocity and
// the system inertia is assembled by the composite-rigid-body algorithm:
//   H = [H_b  H_bm; H_bmᵀ H_m],  H [ẋ_b; q̈] + [c_b; c_m] = [0; τ]   (no external forces)
// where ẋ_b is the classical time derivative. Eliminating the base gives the reduced dynamics
//   H* q̈ + C* = τ,  H* = H_m − H_bmᵀ H_b⁻¹ H_bm,  C* = c_m − H_bmᵀ H_b⁻¹ c_b,
// and the end-effector twist [v_E; ω_E] = J_b x_b + J_m q̇ gives, at the momentum h = H_b x_b + H_bm q̇
// = 0, the Generalized Jacobian J* = J_m − J_b H_b⁻¹ H_bm (Eq. (1): J_L = rows 0..2, J_A = rows 3..5).
#include <array>

#include <Eigen/Core>

#include "ff/firmware/model/model_params.hpp"

namespace ff::model {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
template <int N> using JointVector = Eigen::Matrix<double, N, 1>;
template <int N> using JointMatrix = Eigen::Matrix<double, N, N>;
template <int N> using Matrix6N = Eigen::Matrix<double, 6, N>;

// The base's pose and twist (origin of Σ_B; all in Σ_I).
struct BaseState {
  Vector3 position = Vector3::Zero();
  Matrix3 rotation = Matrix3::Identity();  // Σ_B to Σ_I
  Vector3 velocity = Vector3::Zero();
  Vector3 angular_velocity = Vector3::Zero();
};

struct MomentumState {
  Vector3 linear = Vector3::Zero();   // P
  Vector3 angular = Vector3::Zero();  // L about the inertial origin
};

template <int N>
struct Data {
  // Kinematics (update_kinematics). Index 0 is the base, i+1 is link i.
  std::array<Matrix3, N + 1> body_rotation{};  // body frame to Σ_I
  std::array<Vector3, N + 1> body_origin{};    // joint i's origin for link i, r_0 for the base
  std::array<Vector3, N + 1> body_com{};       // relative to r_0
  std::array<Matrix3, N + 1> body_inertia{};   // about the CoM, Σ_I axes (set by update_inertia)
  std::array<Vector3, N> joint_axis{};         // k_i in Σ_I
  std::array<Vector3, N> joint_offset{};       // d_i = o_i − r_0
  Matrix3 ee_rotation = Matrix3::Identity();   // Σ_E to Σ_I: columns n_E, s_E, a_E
  Vector3 ee_position = Vector3::Zero();       // p_E in Σ_I
  Vector3 ee_offset = Vector3::Zero();         // p_E − r_0

  // Inertia (update_inertia).
  Matrix6 h_b = Matrix6::Zero();
  Matrix6N<N> h_bm = Matrix6N<N>::Zero();
  JointMatrix<N> h_m = JointMatrix<N>::Zero();
  // H_b = [[m E, −h̃], [h̃, I_0]] with h = m c solves in closed form: for H_b [v; ω] = [f; n],
  // ω = I_c⁻¹ (n − c × f) and v = f / m + c × ω, where I_c = I_0 + m c̃ c̃ is the system's inertia
  // about its CoM. So a 3×3 inverse replaces the factorization of the 6×6 H_b.
  double system_mass = 0.0;                           // m
  Vector3 system_com = Vector3::Zero();               // c: system CoM relative to r_0
  Matrix3 system_inertia_inv = Matrix3::Identity();   // I_c⁻¹
  Matrix6N<N> h_b_inv_h_bm = Matrix6N<N>::Zero();     // H_b⁻¹ H_bm

  // Generalized Jacobian and reduced inertia (update_generalized_jacobian, update_reduced_inertia).
  Matrix6N<N> j_m = Matrix6N<N>::Zero();  // end-effector Jacobian with the base held fixed
  Matrix6 j_b = Matrix6::Identity();      // end-effector twist from the base twist
  Matrix6N<N> j_star = Matrix6N<N>::Zero();
  JointMatrix<N> h_star = JointMatrix<N>::Zero();

  // Bias forces (update_bias): the full system's c at zero accelerations, and the reduced C*.
  Vector6 c_b = Vector6::Zero();
  JointVector<N> c_m = JointVector<N>::Zero();
  JointVector<N> c_star = JointVector<N>::Zero();

  // Workspace of the Newton-Euler passes.
  std::array<Vector3, N + 1> omega{}, omega_dot{}, origin_acc{}, force{}, moment{};
};

template <int N>
class Model {
 public:
  explicit Model(const ModelParams<N>& params);

  [[nodiscard]] const ModelParams<N>& params() const { return params_; }
  [[nodiscard]] double total_mass() const { return total_mass_; }

  // Link poses and Σ_E from the base pose and q. Every other update needs this one first.
  void update_kinematics(Data<N>& d, const BaseState& base, const JointVector<N>& q) const;
  // Each body's inertia in Σ_I axes (part of update_inertia; the bias needs it too).
  void update_body_inertias(Data<N>& d) const;
  // H_b, H_bm, H_m by the composite-rigid-body algorithm, and H_b⁻¹ H_bm: update_body_inertias,
  // update_composite_inertia and update_base_elimination in turn.
  void update_inertia(Data<N>& d) const;
  // Its parts, each timed apart by the benchmarks. The composite-rigid-body pass (needs
  // update_body_inertias): H_m, H_bm, H_b, the system's mass and CoM.
  void update_composite_inertia(Data<N>& d) const;
  // I_c⁻¹ and H_b⁻¹ H_bm in closed form (needs update_composite_inertia).
  void update_base_elimination(Data<N>& d) const;
  // H_b⁻¹ b for any b (needs update_inertia).
  [[nodiscard]] Vector6 solve_base(const Data<N>& d, const Vector6& b) const;
  // J_m, J_b and J* (needs update_inertia).
  void update_generalized_jacobian(Data<N>& d) const;
  // H* (needs update_inertia).
  void update_reduced_inertia(Data<N>& d) const;
  // c_b, c_m by Newton-Euler at zero accelerations, and C* (needs update_inertia; c_b and c_m alone
  // need only update_body_inertias).
  void update_bias(Data<N>& d, const Vector3& base_velocity, const Vector3& base_angular_velocity,
                   const JointVector<N>& dq) const;

  // Total momentum: P and L about the inertial origin (needs update_inertia).
  [[nodiscard]] MomentumState momentum(const Data<N>& d, const Vector3& base_velocity,
                                       const Vector3& base_angular_velocity, const JointVector<N>& dq) const;
  // The base twist [v_0; ω_0] the momentum implies for the joint rates dq (needs update_inertia).
  [[nodiscard]] Vector6 base_twist_from_momentum(const Data<N>& d, const MomentumState& m,
                                                 const JointVector<N>& dq) const;
  // [v_E; ω_E] from the base twist and dq (needs update_generalized_jacobian).
  [[nodiscard]] Vector6 end_effector_twist(const Data<N>& d, const Vector3& base_velocity,
                                           const Vector3& base_angular_velocity, const JointVector<N>& dq) const;

 private:
  // What of joint i's motion is constant, precomputed once (the constructor). Link i's rotation is
  // R_{i+1} = R_i R_p Rot(a, q_i) with R_p the joint placement's rotation and a the joint axis.
  struct JointConstants {
    // a = sign · e_axis for a coordinate axis (axis 0, 1, 2: x, y, z), so Rot(a, q) turns two columns
    // of R_i R_p by ±q; kGeneralAxis otherwise (Rodrigues with the constants R_p K and R_p K²).
    int axis = kGeneralAxis;
    int axis_next = 0, axis_after = 0;  // (axis + 1) mod 3, (axis + 2) mod 3
    double sign = 1.0;
    // R_p: the identity, a rotation about the (coordinate) axis by θ₀ (then R_p Rot(a, q) is the
    // rotation by θ₀ ± q: cos_0, sin_0), or anything else (kGeneralPlacement: one 3×3 product).
    int placement = kGeneralPlacement;
    double cos_0 = 1.0, sin_0 = 0.0;
    Matrix3 rotation = Matrix3::Identity();  // R_p
    Matrix3 rk = Matrix3::Zero();            // R_p K (K = [a]×), general axis only
    Matrix3 rk2 = Matrix3::Zero();           // R_p K², general axis only
    Vector3 axis_in_parent = Vector3::Zero();  // R_p a
  };
  static constexpr int kGeneralAxis = 3;
  static constexpr int kIdentityPlacement = 0, kAboutAxisPlacement = 1, kGeneralPlacement = 2;

  ModelParams<N> params_;
  double total_mass_ = 0.0;
  std::array<JointConstants, N> joints_{};
};

}  // namespace ff::model
