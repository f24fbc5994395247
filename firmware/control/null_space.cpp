#include "ff/firmware/control/null_space.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "ff/firmware/joint_counts.hpp"

namespace ff::control {

const char* to_string(NullSpaceForm f) {
  switch (f) {
    case NullSpaceForm::kNone: return "none";
    case NullSpaceForm::kJointDamping: return "joint_damping";
    case NullSpaceForm::kProjected: return "projected";
  }
  return "unknown";
}

template <int N>
bool null_space_gains_valid(const NullSpaceGains& g) {
  if (g.form != NullSpaceForm::kNone && g.form != NullSpaceForm::kJointDamping && g.form != NullSpaceForm::kProjected)
    return false;
  for (int i = 0; i < kMaxGainJoints; ++i) {
    const double d = g.damping[static_cast<std::size_t>(i)];
    if (!std::isfinite(d) || d < 0.0 || (i >= N && d != 0.0)) return false;
  }
  if (!(std::isfinite(g.singular_eigenvalue) && g.singular_eigenvalue > 0.0)) return false;
  if (!(std::isfinite(g.attitude_gain) && g.attitude_gain >= 0.0)) return false;
  if (!(std::isfinite(g.reaction_damping) && g.reaction_damping > 0.0)) return false;
  return !g.reaction || g.form == NullSpaceForm::kProjected;
}

template <int N>
bool null_space_active(const NullSpaceGains& g) {
  if (g.form == NullSpaceForm::kNone) return false;
  for (int i = 0; i < N; ++i)
    if (g.damping[static_cast<std::size_t>(i)] != 0.0) return true;
  return false;
}

// Λ = (Λ⁻¹)⁻¹ exactly when every eigenvalue of the task's Λ⁻¹ is above λ_ε: then Λ⁻¹ − λ_ε E is
// positive definite, which one Cholesky factorisation tells without the eigenvalues; the factor
// of Λ⁻¹ itself is kept and applied (apply_lambda). The rows of J that are zero (`free`: not in
// the task, or absent from J*, as a planar arm's out-of-plane rows) have zero rows and columns in
// Λ⁻¹: they are set aside with a unit diagonal, and since J v is zero there, so is Λ J v.
template <int N>
bool NullSpaceTerm<N>::exact_inverse(const model::Matrix6& lambda_inv, const std::array<bool, 6>& free) {
  model::Matrix6 a = lambda_inv;
  model::Matrix6 shifted = lambda_inv;
  for (int r = 0; r < 6; ++r) {
    if (free[static_cast<std::size_t>(r)]) {
      a(r, r) = 1.0;
      shifted(r, r) = 1.0;
    } else {
      shifted(r, r) -= gains_.singular_eigenvalue;
    }
  }
  const Eigen::LLT<model::Matrix6> above(shifted);
  if (above.info() != Eigen::Success) return false;
  lambda_factor_.compute(a);
  return lambda_factor_.info() == Eigen::Success;
}

// Near a singularity: Λ = V diag(λ / max(λ, λ_ε)²) Vᵀ from the eigenvalues of Λ⁻¹ (a free row's
// eigenvalue is 0, so it gets no weight).
template <int N>
void NullSpaceTerm<N>::damped_inverse(const model::Matrix6& lambda_inv) {
  const Eigen::SelfAdjointEigenSolver<model::Matrix6> eig(lambda_inv);
  for (int i = 0; i < 6; ++i) {
    const double l = eig.eigenvalues()(i) > 0.0 ? eig.eigenvalues()(i) : 0.0;
    const double floor = l > gains_.singular_eigenvalue ? l : gains_.singular_eigenvalue;
    weight_(i) = l / (floor * floor);
  }
  eigenvectors_ = eig.eigenvectors();
}

template <int N>
bool NullSpaceTerm<N>::update_projection(const model::Data<N>& d, std::uint8_t rows) {
  h_factor_.compute(d.h_star);
  if (h_factor_.info() != Eigen::Success) return false;
  j_task_ = d.j_star;
  // A row is free if it is not in the task or J* has (numerically) nothing in it.
  const double scale = d.j_star.cwiseAbs().maxCoeff();
  std::array<bool, 6> free{};
  for (int r = 0; r < 6; ++r) {
    const bool in_task = (rows & (1U << static_cast<unsigned>(r))) != 0U;
    free[static_cast<std::size_t>(r)] = !in_task || d.j_star.row(r).cwiseAbs().maxCoeff() <= 1e-12 * scale;
    if (free[static_cast<std::size_t>(r)]) j_task_.row(r).setZero();
  }
  // With H* = L Lᵀ and W = L⁻¹ Jᵀ: Λ⁻¹ = J H*⁻¹ Jᵀ = Wᵀ W (symmetric: the lower triangle, mirrored)
  // and H*⁻¹ Jᵀ = L⁻ᵀ W. The triangular solves go column by column: Eigen's solve with a matrix
  // right-hand side takes the blocked path, whose workspace comes from the heap where alloca is
  // not available (the bare-metal images); a vector right-hand side is solved in place.
  w_ = j_task_.transpose();
  for (int c = 0; c < 6; ++c) h_factor_.matrixL().solveInPlace(w_.col(c));
  model::Matrix6 lambda_inv;
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k <= i; ++k) lambda_inv(i, k) = lambda_inv(k, i) = w_.col(i).dot(w_.col(k));
  damped_ = !exact_inverse(lambda_inv, free);
  if (damped_) damped_inverse(lambda_inv);
  for (int c = 0; c < 6; ++c) h_factor_.matrixU().solveInPlace(w_.col(c));  // w = H*⁻¹ Jᵀ
  return true;
}

template <int N>
model::Vector6 NullSpaceTerm<N>::apply_lambda(const model::Vector6& y) const {
  if (!damped_) return lambda_factor_.solve(y);
  const model::Vector6 z = weight_.cwiseProduct(eigenvectors_.transpose() * y);
  return eigenvectors_ * z;
}

// N* v = v − J̄ J v = v − H*⁻¹ Jᵀ Λ (J v), applied without forming N* or J̄.
template <int N>
model::JointVector<N> NullSpaceTerm<N>::project(const model::JointVector<N>& v) const {
  const model::Vector6 y = j_task_ * v;
  model::JointVector<N> out = v;
  out.noalias() -= w_ * apply_lambda(y);
  return out;
}

template <int N>
model::JointMatrix<N> NullSpaceTerm<N>::projection() const {
  model::JointMatrix<N> n;
  for (int c = 0; c < N; ++c) n.col(c) = project(model::JointVector<N>::Unit(c));
  return n;
}

template <int N>
Eigen::Matrix<double, N, 6> NullSpaceTerm<N>::inverse() const {
  Eigen::Matrix<double, N, 6> j_bar;
  for (int c = 0; c < 6; ++c) j_bar.col(c) = w_ * apply_lambda(model::Vector6::Unit(c));
  return j_bar;
}

// q̇_r from the null-space velocity nv = N* q̇ (so the task's share is q̇ − nv), with
// A = J_ω N* = J_ω − (J_ω H*⁻¹ Jᵀ) Λ J, row by row (Λ is symmetric).
template <int N>
model::JointVector<N> NullSpaceTerm<N>::reaction_velocity(const model::Data<N>& d, const model::JointVector<N>& dq,
                                                         const model::JointVector<N>& nv,
                                                         const model::Vector3& attitude_error) const {
  const Eigen::Matrix<double, 3, N> j_omega = -d.h_b_inv_h_bm.template bottomRows<3>();
  Eigen::Matrix<double, 3, 6> b;
  b.noalias() = j_omega * w_;
  Eigen::Matrix<double, 3, N> a = j_omega;
  for (int i = 0; i < 3; ++i) a.row(i).noalias() -= apply_lambda(b.row(i).transpose()).transpose() * j_task_;
  const model::JointVector<N> dq_task = dq - nv;
  model::Vector3 r = gains_.attitude_gain * attitude_error;
  r.noalias() -= j_omega * dq_task;
  model::Matrix3 g;
  g.noalias() = a * a.transpose();
  g.diagonal().array() += gains_.reaction_damping * gains_.reaction_damping;
  const model::Vector3 y = Eigen::LLT<model::Matrix3>(g).solve(r);
  model::JointVector<N> zeta;
  zeta.noalias() = a.transpose() * y;
  return project(zeta);
}

template <int N>
model::JointVector<N> NullSpaceTerm<N>::compute(const model::Data<N>& d, const model::JointVector<N>& dq,
                                                const model::Vector3& attitude_error, NullSpaceTerms<N>& terms) const {
  terms.damped = damped_;
  if (gains_.form == NullSpaceForm::kJointDamping) {
    const model::JointVector<N> rate = damping_.cwiseProduct(dq);
    terms.torque.noalias() = -d.h_star * rate;
    return terms.torque;
  }
  if (gains_.form != NullSpaceForm::kProjected) {
    terms.torque.setZero();
    return terms.torque;
  }
  terms.null_velocity = project(dq);
  if (gains_.reaction) {
    terms.reaction_velocity = reaction_velocity(d, dq, terms.null_velocity, attitude_error);
  } else {
    terms.reaction_velocity.setZero();
  }
  // N*ᵀ H* = H* N* (H* N* = H* − Jᵀ Λ J is symmetric), so the torque is −H* (N* K v).
  const model::JointVector<N> rate = damping_.cwiseProduct(terms.null_velocity - terms.reaction_velocity);
  const model::JointVector<N> projected = project(rate);
  terms.torque.noalias() = -d.h_star * projected;
  return terms.torque;
}

#define FF_INSTANTIATE(N)                                              \
  template class NullSpaceTerm<N>;                                     \
  template bool null_space_gains_valid<N>(const NullSpaceGains& g);    \
  template bool null_space_active<N>(const NullSpaceGains& g);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::control
