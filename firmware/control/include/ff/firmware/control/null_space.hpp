#pragma once
// Self-motion of a redundant arm under the transpose law. Eq. (2) acts on the task-space velocity
// only, so joint motion that does not move Σ_E (the null space of the task rows J of J*) is
// undamped. Two forms of a damping term added to τ_d, both with gains K = diag(k_i) in 1/s:
//
//   joint damping   τ_n = −H* K q̇: damps every joint motion, the task's too (it lags the path);
//   projected       τ_n = −N*ᵀ H* K (N* q̇ − q̇_r) = −H* N* K (N* q̇ − q̇_r) with the dynamically
//                   consistent projection
//                   N* = I − J̄ J,  J̄ = H*⁻¹ Jᵀ Λ,  Λ = (J H*⁻¹ Jᵀ)⁻¹,
//                   which damps only the null-space velocity N* q̇ and, through N*ᵀ, never
//                   accelerates Σ_E (J H*⁻¹ N*ᵀ = J N* = 0).
//
// The gains are weighted by H* because the term is held for an outer period T: the joint
// accelerations it causes are H*⁻¹ τ_n = −K q̇ (or −N* K N* q̇, whose eigenvalues are those of
// K on the null space), so T·k_i < 2 keeps the sampled loop stable in every configuration. A
// constant damping D in N·m·s/rad has T·eig(H*⁻¹ D) move with the configuration instead.
//
// Λ is never inverted where it does not exist: with Λ⁻¹ = V diag(λ) Vᵀ,
// Λ = V diag(λ / max(λ, λ_ε)²) Vᵀ. While every eigenvalue is above λ_ε this is the exact inverse
// (N* is an exact projector), computed by Cholesky factorisations alone; below it the weight of a
// direction falls as λ/λ_ε², to 0 at a singular direction, and only then are the eigenvalues
// computed. Rows that are not part of the task, or that J* does not have (a planar arm's), get no
// weight. So near a singularity the direction Σ_E can no longer move along is counted as
// self-motion and damped; no inverse of J* is needed anywhere.
//
// Reaction null space (projected form only): q̇_r is the null-space velocity that keeps the base's
// attitude still. At zero momentum the base turns at ω_0 = J_ω q̇ with the coupling
// J_ω = −[H_b⁻¹ H_bm]_(rows 3..5). With q̇_t = q̇ − N* q̇ the task's part of the joint rates and
// A = J_ω N*, the damped least-squares solution of A ζ = K_φ e_φ − J_ω q̇_t,
//   ζ = Aᵀ (A Aᵀ + δ² E)⁻¹ (K_φ e_φ − J_ω q̇_t),   q̇_r = N* ζ,
// is the null-space motion that cancels the base's rotation (or comes nearest to it, when A has
// rank < 3: a 6-D task with 7 joints leaves a 1-D null space) and turns the base back to its
// reference attitude at the rate K_φ; e_φ = ½ Σ_i r_i × r_ref,i over the columns of the base's
// rotation and of the reference (as e_OI of Eq. (2)), so ω_0 = K_φ e_φ turns the base toward it.
#include <array>
#include <cstdint>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "ff/firmware/model/free_floating_model.hpp"

namespace ff::control {

// The most joints the per-joint gains have room for (fixed-size configuration).
inline constexpr int kMaxGainJoints = 16;

enum class NullSpaceForm : std::uint8_t { kNone = 0, kJointDamping = 1, kProjected = 2 };

[[nodiscard]] const char* to_string(NullSpaceForm f);

struct NullSpaceGains {
  NullSpaceForm form = NullSpaceForm::kNone;
  std::array<double, kMaxGainJoints> damping{};  // K = diag(k_i), 1/s, >= 0
  // λ_ε: eigenvalues of Λ⁻¹ = J H*⁻¹ Jᵀ (1/kg, or 1/(kg·m²) for rotation rows) below which Λ is
  // damped. > 0.
  double singular_eigenvalue = 1e-3;
  bool reaction = false;          // reaction null space (projected form)
  double attitude_gain = 0.0;     // K_φ, 1/s, >= 0
  double reaction_damping = 1e-3;  // δ of the 3×3 damped least squares, rad/s per rad/s, > 0
};

// What the term computed at one outer step, for telemetry and tests.
template <int N>
struct NullSpaceTerms {
  model::JointVector<N> torque = model::JointVector<N>::Zero();            // τ_n
  model::JointVector<N> null_velocity = model::JointVector<N>::Zero();     // N* q̇ (projected form)
  model::JointVector<N> reaction_velocity = model::JointVector<N>::Zero();  // q̇_r
  bool damped = false;  // an eigenvalue of the task's Λ⁻¹ was below λ_ε: Λ was damped
};

// True if every gain is in its range for N joints (a finite, non-negative damping; the reaction
// option only with the projected form).
template <int N>
[[nodiscard]] bool null_space_gains_valid(const NullSpaceGains& g);

// True if the gains put a term into τ_d: a form and a non-zero damping of some joint.
template <int N>
[[nodiscard]] bool null_space_active(const NullSpaceGains& g);

template <int N>
class NullSpaceTerm {
 public:
  explicit NullSpaceTerm(const NullSpaceGains& gains) : gains_(gains) {
    static_assert(N <= kMaxGainJoints, "per-joint gains have room for kMaxGainJoints joints");
    for (int i = 0; i < N; ++i) damping_(i) = gains.damping[static_cast<std::size_t>(i)];
  }
  [[nodiscard]] const NullSpaceGains& gains() const { return gains_; }

  // The projection for task rows `rows` (bit r: row r of J*, 0..5 = v_x, v_y, v_z, ω_x, ω_y, ω_z)
  // from d.j_star and d.h_star (update_generalized_jacobian, update_reduced_inertia). False if H*
  // is not positive definite (the previous projection is kept).
  bool update_projection(const model::Data<N>& d, std::uint8_t rows);
  // N* v, without forming N* (what the term itself uses).
  [[nodiscard]] model::JointVector<N> project(const model::JointVector<N>& v) const;
  // N* and J̄ as matrices, formed column by column (for tests and studies; the term never forms them).
  [[nodiscard]] model::JointMatrix<N> projection() const;
  [[nodiscard]] Eigen::Matrix<double, N, 6> inverse() const;
  [[nodiscard]] const model::Matrix6N<N>& task_jacobian() const { return j_task_; }  // J
  // The Cholesky factor of the last H* (shared with the velocity inner loop).
  [[nodiscard]] const Eigen::LLT<model::JointMatrix<N>>& h_factor() const { return h_factor_; }
  // The last projection's Λ was damped: Λ⁻¹ had an eigenvalue below λ_ε among the task rows.
  [[nodiscard]] bool damped() const { return damped_; }

  // τ_n for the joint rates dq; attitude_error = e_φ (used by the reaction option). Needs d.h_star;
  // the projected form update_projection() first, the reaction option also d.h_b_inv_h_bm.
  [[nodiscard]] model::JointVector<N> compute(const model::Data<N>& d, const model::JointVector<N>& dq,
                                              const model::Vector3& attitude_error, NullSpaceTerms<N>& terms) const;

 private:
  [[nodiscard]] model::JointVector<N> reaction_velocity(const model::Data<N>& d, const model::JointVector<N>& dq,
                                                        const model::JointVector<N>& nv,
                                                        const model::Vector3& attitude_error) const;
  bool exact_inverse(const model::Matrix6& lambda_inv, const std::array<bool, 6>& free);
  void damped_inverse(const model::Matrix6& lambda_inv);
  [[nodiscard]] model::Vector6 apply_lambda(const model::Vector6& y) const;  // Λ y

  NullSpaceGains gains_;
  model::JointVector<N> damping_ = model::JointVector<N>::Zero();
  Eigen::LLT<model::JointMatrix<N>> h_factor_;
  model::Matrix6N<N> j_task_ = model::Matrix6N<N>::Zero();
  Eigen::Matrix<double, N, 6> w_ = Eigen::Matrix<double, N, 6>::Zero();  // H*⁻¹ Jᵀ
  // Λ: the factor of Λ⁻¹ (exact path), or its eigenvectors and weights (damped path).
  Eigen::LLT<model::Matrix6> lambda_factor_;
  model::Matrix6 eigenvectors_ = model::Matrix6::Identity();
  model::Vector6 weight_ = model::Vector6::Zero();
  bool damped_ = false;
};

}  // namespace ff::control
