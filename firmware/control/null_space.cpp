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

template <int N>
bool NullSpaceTerm<N>::update_projection(const model::Data<N>& d, std::uint8_t rows) {
  h_factor_.compute(d.h_star);
  if (h_factor_.info() != Eigen::Success) return false;
  j_task_ = d.j_star;
  int task_rows = 0;
  for (int r = 0; r < 6; ++r) {
    if ((rows & (1U << static_cast<unsigned>(r))) != 0U) {
      ++task_rows;
    } else {
      j_task_.row(r).setZero();
    }
  }
  // With H* = L Lᵀ and W = L⁻¹ Jᵀ: Λ⁻¹ = J H*⁻¹ Jᵀ = Wᵀ W and H*⁻¹ Jᵀ = L⁻ᵀ W.
  // The triangular solves go column by column: Eigen's solve with a matrix right-hand side takes
  // the blocked path, whose workspace comes from the heap where alloca is not available (the
  // bare-metal images); a vector right-hand side is solved in place.
  Eigen::Matrix<double, N, 6> w = j_task_.transpose();
  for (int c = 0; c < 6; ++c) h_factor_.matrixL().solveInPlace(w.col(c));
  const model::Matrix6 lambda_inv = w.transpose() * w;
  const Eigen::SelfAdjointEigenSolver<model::Matrix6> eig(lambda_inv);
  model::Vector6 weight;
  for (int i = 0; i < 6; ++i) {
    const double l = eig.eigenvalues()(i) > 0.0 ? eig.eigenvalues()(i) : 0.0;
    const double floor = l > gains_.singular_eigenvalue ? l : gains_.singular_eigenvalue;
    weight(i) = l / (floor * floor);
  }
  // Eigenvalues come in increasing order; the task's are the largest task_rows of them.
  smallest_eigenvalue_ = task_rows > 0 ? eig.eigenvalues()(6 - task_rows) : 0.0;
  const model::Matrix6 lambda = eig.eigenvectors() * weight.asDiagonal() * eig.eigenvectors().transpose();
  for (int c = 0; c < 6; ++c) h_factor_.matrixU().solveInPlace(w.col(c));  // w = H*⁻¹ Jᵀ
  j_bar_.noalias() = w * lambda;
  n_star_.setIdentity();
  n_star_.noalias() -= j_bar_ * j_task_;
  return true;
}

template <int N>
model::JointVector<N> NullSpaceTerm<N>::reaction_velocity(const model::Data<N>& d, const model::JointVector<N>& dq,
                                                         const model::Vector3& attitude_error) const {
  const Eigen::Matrix<double, 3, N> j_omega = -d.h_b_inv_h_bm.template bottomRows<3>();
  model::JointVector<N> dq_task = dq;
  dq_task.noalias() -= n_star_ * dq;
  Eigen::Matrix<double, 3, N> a;
  a.noalias() = j_omega * n_star_;
  model::Vector3 r = gains_.attitude_gain * attitude_error;
  r.noalias() -= j_omega * dq_task;
  model::Matrix3 g;
  g.noalias() = a * a.transpose();
  g.diagonal().array() += gains_.reaction_damping * gains_.reaction_damping;
  const model::Vector3 y = Eigen::LLT<model::Matrix3>(g).solve(r);
  model::JointVector<N> zeta;
  zeta.noalias() = a.transpose() * y;
  model::JointVector<N> out;
  out.noalias() = n_star_ * zeta;
  return out;
}

template <int N>
model::JointVector<N> NullSpaceTerm<N>::compute(const model::Data<N>& d, const model::JointVector<N>& dq,
                                                const model::Vector3& attitude_error, NullSpaceTerms<N>& terms) const {
  terms.smallest_eigenvalue = smallest_eigenvalue_;
  if (gains_.form == NullSpaceForm::kJointDamping) {
    const model::JointVector<N> rate = damping_.cwiseProduct(dq);
    terms.torque.noalias() = -d.h_star * rate;
    return terms.torque;
  }
  if (gains_.form != NullSpaceForm::kProjected) {
    terms.torque.setZero();
    return terms.torque;
  }
  terms.null_velocity.noalias() = n_star_ * dq;
  if (gains_.reaction) {
    terms.reaction_velocity = reaction_velocity(d, dq, attitude_error);
  } else {
    terms.reaction_velocity.setZero();
  }
  // N*ᵀ H* = H* N* (H* N* = H* − Jᵀ Λ J is symmetric), so the torque is −H* (N* K v).
  const model::JointVector<N> rate = damping_.cwiseProduct(terms.null_velocity - terms.reaction_velocity);
  model::JointVector<N> projected;
  projected.noalias() = n_star_ * rate;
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
