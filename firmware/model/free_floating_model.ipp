// Definitions of Model<N>; included only by free_floating_model.cpp, which instantiates them for the
// configured joint counts under the firmware rules (no exceptions, no RTTI, EIGEN_NO_MALLOC).
#include <Eigen/Geometry>

#include "model/free_floating_model.hpp"

namespace ff::model {

template <int N>
Model<N>::Model(const ModelParams<N>& params) : params_(params), total_mass_(params.base.mass) {
  for (int i = 0; i < N; ++i) total_mass_ += params_.link[static_cast<std::size_t>(i)].mass;
}

template <int N>
void Model<N>::update_kinematics(Data<N>& d, const BaseState& base, const JointVector<N>& q) const {
  d.body_rotation[0] = base.rotation;
  d.body_origin[0] = base.position;
  d.body_com[0] = base.rotation * params_.base.com;
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const Matrix3& parent_rotation = d.body_rotation[j];
    const Placement& placement = params_.joint_placement[j];
    const Matrix3 joint_rotation = parent_rotation * placement.rotation;
    d.body_origin[j + 1] = d.body_origin[j] + parent_rotation * placement.translation;
    d.joint_offset[j] = d.body_origin[j + 1] - base.position;
    d.joint_axis[j] = joint_rotation * params_.joint_axis[j];
    d.body_rotation[j + 1] = joint_rotation * Eigen::AngleAxisd(q(i), params_.joint_axis[j]).toRotationMatrix();
    const Matrix3& r = d.body_rotation[j + 1];
    d.body_com[j + 1] = d.joint_offset[j] + r * params_.link[j].com;
  }
  const Matrix3& tip = d.body_rotation[N];
  d.ee_rotation = tip * params_.end_effector.rotation;
  d.ee_position = d.body_origin[N] + tip * params_.end_effector.translation;
  d.ee_offset = d.ee_position - base.position;
}

namespace detail {
inline Matrix3 skew(const Vector3& v) {
  Matrix3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}
}  // namespace detail

template <int N>
void Model<N>::update_body_inertias(Data<N>& d) const {
  d.body_inertia[0] = d.body_rotation[0] * params_.base.inertia_com * d.body_rotation[0].transpose();
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j)
    d.body_inertia[j + 1] = d.body_rotation[j + 1] * params_.link[j].inertia_com * d.body_rotation[j + 1].transpose();
}

template <int N>
void Model<N>::update_inertia(Data<N>& d) const {
  // Composite rigid bodies about r_0: mass m, first moment h = Σ m c, rotational inertia about r_0.
  // Its spatial inertia is [[m E, −h̃], [h̃, I_0]]; joint i's motion subspace is s_i = [d_i × k_i; k_i].
  update_body_inertias(d);
  double m = 0.0;
  Vector3 h = Vector3::Zero();
  Matrix3 inertia = Matrix3::Zero();
  std::array<Vector3, N> s_lin{};
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) s_lin[j] = d.joint_offset[j].cross(d.joint_axis[j]);
  for (int i = N - 1; i >= 0; --i) {
    const auto j = static_cast<std::size_t>(i);
    const double mi = params_.link[j].mass;
    const Vector3& c = d.body_com[j + 1];
    const Matrix3 c_skew = detail::skew(c);
    m += mi;
    h += mi * c;
    inertia += d.body_inertia[j + 1] - mi * c_skew * c_skew;
    const Vector3& k = d.joint_axis[j];
    const Vector3 f_lin = m * s_lin[j] - h.cross(k);
    const Vector3 f_ang = h.cross(s_lin[j]) + inertia * k;
    d.h_bm.col(i) << f_lin, f_ang;
    // H_m(i, l) = s_l · f_i for l <= i (joint l moves the composite body i).
    for (int l = 0; l <= i; ++l) {
      const auto jl = static_cast<std::size_t>(l);
      const double value = s_lin[jl].dot(f_lin) + d.joint_axis[jl].dot(f_ang);
      d.h_m(i, l) = value;
      d.h_m(l, i) = value;
    }
  }
  const double mb = params_.base.mass;
  const Vector3& cb = d.body_com[0];
  const Matrix3 cb_skew = detail::skew(cb);
  m += mb;
  h += mb * cb;
  inertia += d.body_inertia[0] - mb * cb_skew * cb_skew;
  const Matrix3 h_skew = detail::skew(h);
  d.h_b.template topLeftCorner<3, 3>() = m * Matrix3::Identity();
  d.h_b.template topRightCorner<3, 3>() = -h_skew;
  d.h_b.template bottomLeftCorner<3, 3>() = h_skew;
  d.h_b.template bottomRightCorner<3, 3>() = inertia;
  d.system_mass = m;
  d.system_com = h / m;
  const Matrix3 c_skew = detail::skew(d.system_com);
  d.system_inertia_inv = (inertia + m * c_skew * c_skew).inverse();
  for (int i = 0; i < N; ++i) d.h_b_inv_h_bm.col(i) = solve_base(d, d.h_bm.col(i));
}

template <int N>
Vector6 Model<N>::solve_base(const Data<N>& d, const Vector6& b) const {
  const Vector3 f = b.template head<3>();
  const Vector3 w = d.system_inertia_inv * (b.template tail<3>() - d.system_com.cross(f));
  Vector6 x;
  x << f / d.system_mass + d.system_com.cross(w), w;
  return x;
}

template <int N>
void Model<N>::update_generalized_jacobian(Data<N>& d) const {
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const Vector3& k = d.joint_axis[j];
    d.j_m.col(i) << k.cross(d.ee_offset - d.joint_offset[j]), k;
  }
  d.j_b.setIdentity();
  d.j_b.template topRightCorner<3, 3>() = -detail::skew(d.ee_offset);
  d.j_star.noalias() = d.j_m - d.j_b * d.h_b_inv_h_bm;
}

template <int N>
void Model<N>::update_reduced_inertia(Data<N>& d) const {
  d.h_star.noalias() = d.h_m - d.h_bm.transpose() * d.h_b_inv_h_bm;
  // Symmetrize: the product above is symmetric only up to rounding.
  d.h_star = 0.5 * (d.h_star + d.h_star.transpose()).eval();
}

template <int N>
void Model<N>::update_bias(Data<N>& d, const Vector3& base_velocity, const Vector3& base_angular_velocity,
                           const JointVector<N>& dq) const {
  (void)base_velocity;  // the bias does not depend on the translation velocity of the base
  // Newton-Euler with every classical acceleration (ẋ_b, q̈) zero. Positions are relative to r_0.
  d.omega[0] = base_angular_velocity;
  d.omega_dot[0].setZero();
  d.origin_acc[0].setZero();
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const Vector3 parent_origin = (i == 0) ? Vector3::Zero() : d.joint_offset[j - 1];
    const Vector3 delta = d.joint_offset[j] - parent_origin;
    const Vector3& w = d.omega[j];
    d.origin_acc[j + 1] = d.origin_acc[j] + d.omega_dot[j].cross(delta) + w.cross(w.cross(delta));
    const Vector3 joint_rate = d.joint_axis[j] * dq(i);
    d.omega[j + 1] = w + joint_rate;
    d.omega_dot[j + 1] = d.omega_dot[j] + w.cross(joint_rate);
  }
  // Inertial force and moment (about the CoM) of each body.
  for (int b = 0; b <= N; ++b) {
    const auto j = static_cast<std::size_t>(b);
    const Vector3 origin = (b == 0) ? Vector3::Zero() : d.joint_offset[j - 1];
    const Vector3 rho = d.body_com[j] - origin;
    const Vector3& w = d.omega[j];
    const Vector3& wd = d.omega_dot[j];
    const double mass = (b == 0) ? params_.base.mass : params_.link[j - 1].mass;
    const Vector3 com_acc = d.origin_acc[j] + wd.cross(rho) + w.cross(w.cross(rho));
    d.force[j] = mass * com_acc;
    d.moment[j] = d.body_inertia[j] * wd + w.cross(d.body_inertia[j] * w) + rho.cross(d.force[j]);
  }
  // Backward pass: force and moment (about the body origin) that each joint transmits.
  for (int b = N; b >= 0; --b) {
    const auto j = static_cast<std::size_t>(b);
    if (b < N) {
      const Vector3 origin = (b == 0) ? Vector3::Zero() : d.joint_offset[j - 1];
      const Vector3 lever = d.joint_offset[j] - origin;
      d.moment[j] += d.moment[j + 1] + lever.cross(d.force[j + 1]);
      d.force[j] += d.force[j + 1];
    }
    if (b > 0) d.c_m(b - 1) = d.joint_axis[j - 1].dot(d.moment[j]);
  }
  d.c_b << d.force[0], d.moment[0];
  d.c_star.noalias() = d.c_m - d.h_b_inv_h_bm.transpose() * d.c_b;
}

template <int N>
MomentumState Model<N>::momentum(const Data<N>& d, const Vector3& base_velocity,
                                 const Vector3& base_angular_velocity, const JointVector<N>& dq) const {
  Vector6 x_b;
  x_b << base_velocity, base_angular_velocity;
  const Vector6 h = d.h_b * x_b + d.h_bm * dq;  // [P; L about r_0]
  MomentumState out;
  out.linear = h.template head<3>();
  out.angular = h.template tail<3>() + d.body_origin[0].cross(out.linear);
  return out;
}

template <int N>
Vector6 Model<N>::base_twist_from_momentum(const Data<N>& d, const MomentumState& m,
                                           const JointVector<N>& dq) const {
  Vector6 h;
  h << m.linear, m.angular - d.body_origin[0].cross(m.linear);
  const Vector6 rhs = h - d.h_bm * dq;
  return solve_base(d, rhs);
}

template <int N>
Vector6 Model<N>::end_effector_twist(const Data<N>& d, const Vector3& base_velocity,
                                     const Vector3& base_angular_velocity, const JointVector<N>& dq) const {
  Vector6 x_b;
  x_b << base_velocity, base_angular_velocity;
  return d.j_b * x_b + d.j_m * dq;
}

}  // namespace ff::model
