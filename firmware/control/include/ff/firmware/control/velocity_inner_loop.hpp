#pragma once
// The 1 kHz inner loop of Eq. (5): turns the 100 Hz torque law into joint-velocity commands through
// the reduced dynamics,
//   q̇_d(k1) = q̇(k1−1) − T1 H*⁻¹(k) {C*(k1) − τ_d(k)}.
// H*(k) and τ_d(k) come from the last outer step, and H* is factored once there; C*(k1) and q̇(k1−1)
// are the latest measurements at every inner step.
#include <Eigen/Cholesky>

#include "ff/firmware/model/free_floating_model.hpp"

namespace ff::control {

template <int N>
class VelocityInnerLoop {
 public:
  // At each outer step. Returns false (and keeps the previous factor) if H* is not positive definite.
  bool set_outer_step(const model::JointMatrix<N>& h_star, const model::JointVector<N>& tau_d);
  // The same with H*'s factor already computed (by the null-space term at this outer step).
  bool set_outer_step(const Eigen::LLT<model::JointMatrix<N>>& h_star_factor, const model::JointVector<N>& tau_d);
  [[nodiscard]] bool ready() const { return ready_; }
  // Forgets the outer step: command() is not ready until the next set_outer_step().
  void reset() { ready_ = false; }
  [[nodiscard]] const model::JointVector<N>& tau_d() const { return tau_d_; }

  // At each inner step, T1 = inner period in s.
  [[nodiscard]] model::JointVector<N> command(const model::JointVector<N>& dq_measured,
                                              const model::JointVector<N>& c_star, double inner_period) const;

 private:
  Eigen::LLT<model::JointMatrix<N>> h_star_factor_;
  model::JointVector<N> tau_d_ = model::JointVector<N>::Zero();
  bool ready_ = false;
};

}  // namespace ff::control
