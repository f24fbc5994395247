#include "ff/firmware/control/rmrc.hpp"

#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/joint_counts.hpp"

namespace ff::control {

const char* to_string(RmrcConfigError e) {
  switch (e) {
    case RmrcConfigError::kOk: return "ok";
    case RmrcConfigError::kTaskRowOutOfRange: return "task row outside 0..5";
    case RmrcConfigError::kTaskRowsNotIncreasing: return "task rows not strictly increasing";
    case RmrcConfigError::kNegativeGain: return "gain negative or not finite";
    case RmrcConfigError::kBadVelocityLimit: return "velocity limit not positive and finite";
  }
  return "unknown";
}

double RmrcTerms::condition() const {
  return sigma_min > 0.0 ? sigma_max / sigma_min : std::numeric_limits<double>::infinity();
}

template <int N, int M>
RmrcConfigError RmrcLaw<N, M>::check() const {
  for (int r = 0; r < M; ++r) {
    const int row = config_.task_rows[static_cast<std::size_t>(r)];
    if (row < 0 || row > 5) return RmrcConfigError::kTaskRowOutOfRange;
    if (r > 0 && row <= config_.task_rows[static_cast<std::size_t>(r - 1)]) return RmrcConfigError::kTaskRowsNotIncreasing;
    const double k = config_.gain(r);
    if (!(k >= 0.0) || !std::isfinite(k)) return RmrcConfigError::kNegativeGain;
  }
  for (int i = 0; i < N; ++i) {
    const double l = config_.velocity_limit(i);
    if (!(l > 0.0) || !std::isfinite(l)) return RmrcConfigError::kBadVelocityLimit;
  }
  return RmrcConfigError::kOk;
}

template <int N, int M>
typename RmrcLaw<N, M>::TaskMatrix RmrcLaw<N, M>::task_jacobian(const model::Data<N>& d) const {
  TaskMatrix j;
  for (int r = 0; r < M; ++r) j.row(r) = d.j_star.row(config_.task_rows[static_cast<std::size_t>(r)]);
  return j;
}

template <int N, int M>
model::JointVector<N> RmrcLaw<N, M>::solve(const TaskMatrix& j, const TaskVector& v) {
  model::JointVector<N> dq;
  if constexpr (M == N) {
    const Eigen::PartialPivLU<Eigen::Matrix<double, M, M>> lu(j);
    dq.noalias() = lu.solve(v);
  } else if constexpr (M < N) {
    // Minimum norm: q̇ = Jᵀ y with (J Jᵀ) y = v.
    const Eigen::Matrix<double, M, M> gram = j * j.transpose();
    const Eigen::PartialPivLU<Eigen::Matrix<double, M, M>> lu(gram);
    const TaskVector y = lu.solve(v);
    dq.noalias() = j.transpose() * y;
  } else {
    // Least squares: (JᵀJ) q̇ = Jᵀ v.
    const model::JointMatrix<N> gram = j.transpose() * j;
    const Eigen::PartialPivLU<model::JointMatrix<N>> lu(gram);
    const model::JointVector<N> rhs = j.transpose() * v;
    dq.noalias() = lu.solve(rhs);
  }
  return dq;
}

template <int N, int M>
void RmrcLaw<N, M>::singular_values(const TaskMatrix& j, double& sigma_min, double& sigma_max) {
  // Fixed-size Jacobi SVD (accurate down to the smallest singular values, unlike the Gram matrix's
  // eigenvalues); values only.
  const Eigen::JacobiSVD<TaskMatrix> svd(j);
  const auto& s = svd.singularValues();  // decreasing
  sigma_max = s(0);
  sigma_min = s(s.size() - 1);
}

template <int N, int M>
model::JointVector<N> RmrcLaw<N, M>::compute(const model::Data<N>& d, const TrajectorySample& target, RmrcTerms& terms,
                                             model::JointVector<N>* demand) const {
  terms.e_p = target.position - d.ee_position;
  terms.e_o = orientation_error(d.ee_rotation, target.rotation);
  model::Vector6 error;
  error << terms.e_p, terms.e_o;
  model::Vector6 rate;
  rate << target.velocity, target.angular_velocity;
  TaskVector v;
  for (int r = 0; r < M; ++r) {
    const int row = config_.task_rows[static_cast<std::size_t>(r)];
    v(r) = rate(row) + config_.gain(r) * error(row);
  }
  const TaskMatrix j = task_jacobian(d);
  singular_values(j, terms.sigma_min, terms.sigma_max);
  const model::JointVector<N> raw = solve(j, v);
  if (demand != nullptr) *demand = raw;

  model::JointVector<N> command;
  terms.clipped_joints = 0;
  terms.singular = false;
  terms.demand_max_abs = 0.0;
  for (int i = 0; i < N; ++i) {
    const double x = raw(i);
    const double limit = config_.velocity_limit(i);
    if (!std::isfinite(x)) {
      // An exactly singular J*: no demand is defined. Stop that joint and say so.
      terms.singular = true;
      ++terms.clipped_joints;
      terms.demand_max_abs = std::numeric_limits<double>::infinity();
      command(i) = 0.0;
      continue;
    }
    terms.demand_max_abs = std::abs(x) > terms.demand_max_abs ? std::abs(x) : terms.demand_max_abs;
    if (x > limit || x < -limit) {
      ++terms.clipped_joints;
      command(i) = x > 0.0 ? limit : -limit;
    } else {
      command(i) = x;
    }
  }
  terms.demand_norm = terms.singular ? std::numeric_limits<double>::infinity() : raw.norm();
  return command;
}

// Every joint count with a 3-row (planar) and a 6-row (spatial) task.
#define FF_INSTANTIATE(N)          \
  template class RmrcLaw<N, 3>;    \
  template class RmrcLaw<N, 6>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::control
