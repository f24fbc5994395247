#include "ff/firmware/control/velocity_inner_loop.hpp"

#include "ff/firmware/joint_counts.hpp"

namespace ff::control {

template <int N>
bool VelocityInnerLoop<N>::set_outer_step(const model::JointMatrix<N>& h_star, const model::JointVector<N>& tau_d) {
  Eigen::LLT<model::JointMatrix<N>> factor(h_star);
  if (factor.info() != Eigen::Success) return false;
  h_star_factor_ = factor;
  tau_d_ = tau_d;
  ready_ = true;
  return true;
}

template <int N>
bool VelocityInnerLoop<N>::set_outer_step(const Eigen::LLT<model::JointMatrix<N>>& h_star_factor,
                                          const model::JointVector<N>& tau_d) {
  if (h_star_factor.info() != Eigen::Success) return false;
  h_star_factor_ = h_star_factor;
  tau_d_ = tau_d;
  ready_ = true;
  return true;
}

template <int N>
model::JointVector<N> VelocityInnerLoop<N>::command(const model::JointVector<N>& dq_measured,
                                                    const model::JointVector<N>& c_star,
                                                    double inner_period) const {
  const model::JointVector<N> bias = c_star - tau_d_;
  return dq_measured - inner_period * h_star_factor_.solve(bias);
}

#define FF_INSTANTIATE(N) template class VelocityInnerLoop<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::control
