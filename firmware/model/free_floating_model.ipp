// Definitions of Model<N>; included only by free_floating_model.cpp, which instantiates them for the
// configured joint counts under the firmware rules (no exceptions, no RTTI, EIGEN_NO_MALLOC).
//
// Written for speed: the joint rotations use one sin/cos pair (model/sin_cos.hpp) and
// what the constructor precomputed of each joint (coordinate axes turn two columns, no 3×3 product
// for the usual joint placements), every inertia is symmetric (6 unique entries), and the passes
// keep their running quantities in locals, written to Data once.
#include <cmath>

#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/firmware/model/sin_cos.hpp"

namespace ff::model {

namespace detail {

inline Matrix3 skew(const Vector3& v) {
  Matrix3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// p[0..5] = [a; b]: a column of a 6-row matrix (column-major) or a 6-vector, stored entry by entry
// (Eigen's comma initializer builds a temporary and checks the alignment at run time).
inline void set6(double* p, const Vector3& a, const Vector3& b) {
  p[0] = a.x();
  p[1] = a.y();
  p[2] = a.z();
  p[3] = b.x();
  p[4] = b.y();
  p[5] = b.z();
}

// A symmetric 3×3 matrix by its 6 unique entries.
struct Sym3 {
  double xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;

  [[nodiscard]] Vector3 operator*(const Vector3& v) const {
    return {xx * v.x() + xy * v.y() + xz * v.z(), xy * v.x() + yy * v.y() + yz * v.z(),
            xz * v.x() + yz * v.y() + zz * v.z()};
  }
  void add(const Matrix3& m) {  // the upper triangle of a symmetric m
    xx += m(0, 0);
    yy += m(1, 1);
    zz += m(2, 2);
    xy += m(0, 1);
    xz += m(0, 2);
    yz += m(1, 2);
  }
  // += mass (|c|² E − c cᵀ): a point mass at c (the parallel-axis term), given mc = mass · c.
  void add_point_mass(const Vector3& mc, const Vector3& c) {
    const double x = mc.x() * c.x(), y = mc.y() * c.y(), z = mc.z() * c.z();
    xx += y + z;
    yy += x + z;
    zz += x + y;
    xy -= mc.x() * c.y();
    xz -= mc.x() * c.z();
    yz -= mc.y() * c.z();
  }
  void store(Matrix3& m) const {
    m(0, 0) = xx;
    m(1, 1) = yy;
    m(2, 2) = zz;
    m(0, 1) = m(1, 0) = xy;
    m(0, 2) = m(2, 0) = xz;
    m(1, 2) = m(2, 1) = yz;
  }
};

// out = r i rᵀ for a symmetric i: g = r i (9 entries), then the 6 unique entries of g rᵀ. Written
// out in scalars: loops over the triangle make GCC emit run-time alias checks and shuffles.
inline void rotate_inertia(const Matrix3& r, const Matrix3& i, Matrix3& out) {
  const double r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2), r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2),
               r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
  const double ixx = i(0, 0), iyy = i(1, 1), izz = i(2, 2), ixy = i(0, 1), ixz = i(0, 2), iyz = i(1, 2);
  const double g00 = r00 * ixx + r01 * ixy + r02 * ixz, g01 = r00 * ixy + r01 * iyy + r02 * iyz,
               g02 = r00 * ixz + r01 * iyz + r02 * izz;
  const double g10 = r10 * ixx + r11 * ixy + r12 * ixz, g11 = r10 * ixy + r11 * iyy + r12 * iyz,
               g12 = r10 * ixz + r11 * iyz + r12 * izz;
  const double g20 = r20 * ixx + r21 * ixy + r22 * ixz, g21 = r20 * ixy + r21 * iyy + r22 * iyz,
               g22 = r20 * ixz + r21 * iyz + r22 * izz;
  const double o00 = g00 * r00 + g01 * r01 + g02 * r02, o01 = g00 * r10 + g01 * r11 + g02 * r12,
               o02 = g00 * r20 + g01 * r21 + g02 * r22, o11 = g10 * r10 + g11 * r11 + g12 * r12,
               o12 = g10 * r20 + g11 * r21 + g12 * r22, o22 = g20 * r20 + g21 * r21 + g22 * r22;
  out(0, 0) = o00;
  out(1, 1) = o11;
  out(2, 2) = o22;
  out(0, 1) = out(1, 0) = o01;
  out(0, 2) = out(2, 0) = o02;
  out(1, 2) = out(2, 1) = o12;
}

}  // namespace detail

template <int N>
Model<N>::Model(const ModelParams<N>& params) : params_(params), total_mass_(params.base.mass) {
  for (int i = 0; i < N; ++i) total_mass_ += params_.link[static_cast<std::size_t>(i)].mass;
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
    JointConstants& c = joints_[j];
    const Vector3& a = params_.joint_axis[j];
    const Matrix3& rp = params_.joint_placement[j].rotation;
    c.rotation = rp;
    c.axis_in_parent = rp * a;
    c.axis = kGeneralAxis;
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      if (a(k1) == 0.0 && a(k2) == 0.0 && (a(k) == 1.0 || a(k) == -1.0)) {
        c.axis = k;
        c.sign = a(k);
      }
    }
    if (c.axis == kGeneralAxis) {
      const Matrix3 k = detail::skew(a);
      c.rk = rp * k;
      c.rk2 = c.rk * k;
      c.placement = kGeneralPlacement;
      continue;
    }
    // A coordinate axis: is R_p the identity, or a rotation about that axis (exactly of the form
    // [[c, −s], [s, c]] in the other two coordinates, the axis' row and column those of E)?
    const int k = c.axis, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    c.axis_next = k1;
    c.axis_after = k2;
    const bool fixes_axis = rp(k, k) == 1.0 && rp(k1, k) == 0.0 && rp(k2, k) == 0.0 && rp(k, k1) == 0.0 &&
                            rp(k, k2) == 0.0;
    if (rp == Matrix3::Identity()) {
      c.placement = kIdentityPlacement;
    } else if (fixes_axis && rp(k1, k1) == rp(k2, k2) && rp(k1, k2) == -rp(k2, k1)) {
      c.placement = kAboutAxisPlacement;
      c.cos_0 = rp(k1, k1);
      c.sin_0 = rp(k2, k1);
    } else {
      c.placement = kGeneralPlacement;
    }
  }
}

template <int N>
void Model<N>::update_kinematics(Data<N>& d, const BaseState& base, const JointVector<N>& q) const {
  d.body_rotation[0] = base.rotation;
  d.body_origin[0] = base.position;
  d.body_com[0] = base.rotation * params_.base.com;
  // One sin/cos pair per joint (model/sin_cos.hpp: inline, one shared argument reduction), all
  // first, so that the chain below is not interleaved with them.
  std::array<double, N> cos_q{}, sin_q{};
  for (int i = 0; i < N; ++i) sin_cos(q(i), sin_q[static_cast<std::size_t>(i)], cos_q[static_cast<std::size_t>(i)]);
  Vector3 offset = Vector3::Zero();  // d_i = o_i − r_0, carried from joint to joint
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const JointConstants& jc = joints_[j];
    const Matrix3& parent = d.body_rotation[j];
    Matrix3& r = d.body_rotation[j + 1];
    offset += parent * params_.joint_placement[j].translation;
    d.joint_offset[j] = offset;
    d.body_origin[j + 1] = base.position + offset;
    double c = cos_q[j];
    double s = sin_q[j];
    if (jc.axis != kGeneralAxis) {
      s *= jc.sign;  // Rot(−e_k, q) = Rot(e_k, −q)
      if (jc.placement == kAboutAxisPlacement) {  // R_p Rot(e_k, q) = Rot(e_k, θ₀ + q)
        const double c1 = jc.cos_0 * c - jc.sin_0 * s;
        s = jc.sin_0 * c + jc.cos_0 * s;
        c = c1;
      }
      const int k = jc.axis, k1 = jc.axis_next, k2 = jc.axis_after;
      // Rot(e_k, θ) maps e_k1 to c e_k1 + s e_k2 and e_k2 to −s e_k1 + c e_k2.
      if (jc.placement == kGeneralPlacement) {
        Matrix3 p;
        p.noalias() = parent * jc.rotation;
        r.col(k1) = c * p.col(k1) + s * p.col(k2);
        r.col(k2) = c * p.col(k2) - s * p.col(k1);
        r.col(k) = p.col(k);
      } else {
        const Vector3 p1 = parent.col(k1), p2 = parent.col(k2);
        r.col(k1) = c * p1 + s * p2;
        r.col(k2) = c * p2 - s * p1;
        r.col(k) = parent.col(k);
      }
      d.joint_axis[j] = jc.sign * r.col(k);
    } else {
      // Rodrigues: R_p Rot(a, q) = R_p + sin q · R_p K + (1 − cos q) · R_p K².
      const double one_minus_c = 1.0 - c;
      Matrix3 local;
      for (int e = 0; e < 9; ++e)
        local.data()[e] = jc.rotation.data()[e] + s * jc.rk.data()[e] + one_minus_c * jc.rk2.data()[e];
      r.noalias() = parent * local;
      d.joint_axis[j] = parent * jc.axis_in_parent;
    }
    d.body_com[j + 1] = offset + r * params_.link[j].com;
  }
  const Matrix3& tip = d.body_rotation[N];
  d.ee_rotation.noalias() = tip * params_.end_effector.rotation;
  d.ee_offset = d.joint_offset[N - 1] + tip * params_.end_effector.translation;
  d.ee_position = base.position + d.ee_offset;
}

template <int N>
void Model<N>::update_body_inertias(Data<N>& d) const {
  detail::rotate_inertia(d.body_rotation[0], params_.base.inertia_com, d.body_inertia[0]);
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j)
    detail::rotate_inertia(d.body_rotation[j + 1], params_.link[j].inertia_com, d.body_inertia[j + 1]);
}

template <int N>
void Model<N>::update_inertia(Data<N>& d) const {
  update_body_inertias(d);
  update_composite_inertia(d);
  update_base_elimination(d);
}

template <int N>
void Model<N>::update_composite_inertia(Data<N>& d) const {
  // Composite rigid bodies about r_0: mass m, first moment h = Σ m c, rotational inertia about r_0.
  // Its spatial inertia is [[m E, −h̃], [h̃, I_0]]; joint i's motion subspace is s_i = [d_i × k_i; k_i].
  double m = 0.0;
  Vector3 h = Vector3::Zero();
  detail::Sym3 inertia;
  std::array<Vector6, N> motion;  // s_i = [d_i × k_i; k_i]
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j)
    motion[j] << d.joint_offset[j].cross(d.joint_axis[j]), d.joint_axis[j];
  for (int i = N - 1; i >= 0; --i) {
    const auto j = static_cast<std::size_t>(i);
    const double mi = params_.link[j].mass;
    const Vector3& c = d.body_com[j + 1];
    const Vector3 mc = mi * c;
    m += mi;
    h += mc;
    inertia.add(d.body_inertia[j + 1]);
    inertia.add_point_mass(mc, c);
    const Vector3& k = d.joint_axis[j];
    const Vector3 s_lin = motion[j].template head<3>();
    Vector6 f;
    f << m * s_lin - h.cross(k), h.cross(s_lin) + inertia * k;
    d.h_bm.col(i) = f;
    // H_m(i, l) = s_l · f_i for l <= i (joint l moves the composite body i).
    for (int l = 0; l <= i; ++l) {
      const double value = motion[static_cast<std::size_t>(l)].dot(f);
      d.h_m(i, l) = value;
      d.h_m(l, i) = value;
    }
  }
  const double mb = params_.base.mass;
  const Vector3& cb = d.body_com[0];
  const Vector3 mcb = mb * cb;
  m += mb;
  h += mcb;
  inertia.add(d.body_inertia[0]);
  inertia.add_point_mass(mcb, cb);
  d.h_b.template topLeftCorner<3, 3>() = m * Matrix3::Identity();
  d.h_b.template topRightCorner<3, 3>() = -detail::skew(h);
  d.h_b.template bottomLeftCorner<3, 3>() = detail::skew(h);
  Matrix3 inertia_full;
  inertia.store(inertia_full);
  d.h_b.template bottomRightCorner<3, 3>() = inertia_full;
  d.system_mass = m;
  d.system_com = h / m;
}

template <int N>
void Model<N>::update_base_elimination(Data<N>& d) const {
  const double m = d.system_mass;
  const Vector3 com = d.system_com;
  // I_c = I_0 − m (|c|² E − c cᵀ), symmetric (I_0: the lower right block of H_b); its inverse by
  // cofactors.
  detail::Sym3 ic;
  ic.xx = d.h_b(3, 3);
  ic.yy = d.h_b(4, 4);
  ic.zz = d.h_b(5, 5);
  ic.xy = d.h_b(3, 4);
  ic.xz = d.h_b(3, 5);
  ic.yz = d.h_b(4, 5);
  ic.add_point_mass(-m * com, com);
  const double c00 = ic.yy * ic.zz - ic.yz * ic.yz, c01 = ic.xz * ic.yz - ic.xy * ic.zz,
               c02 = ic.xy * ic.yz - ic.xz * ic.yy, c11 = ic.xx * ic.zz - ic.xz * ic.xz,
               c12 = ic.xy * ic.xz - ic.xx * ic.yz, c22 = ic.xx * ic.yy - ic.xy * ic.xy;
  const double inv_det = 1.0 / (ic.xx * c00 + ic.xy * c01 + ic.xz * c02);
  detail::Sym3 ic_inv;
  ic_inv.xx = c00 * inv_det;
  ic_inv.xy = c01 * inv_det;
  ic_inv.xz = c02 * inv_det;
  ic_inv.yy = c11 * inv_det;
  ic_inv.yz = c12 * inv_det;
  ic_inv.zz = c22 * inv_det;
  ic_inv.store(d.system_inertia_inv);
  // H_b⁻¹ H_bm column by column (solve_base, with the constants in registers).
  const double inv_m = 1.0 / m;
  for (int i = 0; i < N; ++i) {
    const Vector3 f = d.h_bm.col(i).template head<3>();
    const Vector3 n = d.h_bm.col(i).template tail<3>();
    const Vector3 w = ic_inv * (n - com.cross(f));
    detail::set6(d.h_b_inv_h_bm.col(i).data(), inv_m * f + com.cross(w), w);
  }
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
  // J_b = [[E, −ẽ], [0, E]] with e = p_E − r_0, so J_b X = [X_lin − e × X_ang; X_ang] column by column.
  const Vector3 e = d.ee_offset;
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const Vector3& k = d.joint_axis[j];
    const Vector3 lin = k.cross(e - d.joint_offset[j]);
    detail::set6(d.j_m.col(i).data(), lin, k);
    const Vector3 x_lin = d.h_b_inv_h_bm.col(i).template head<3>();
    const Vector3 x_ang = d.h_b_inv_h_bm.col(i).template tail<3>();
    detail::set6(d.j_star.col(i).data(), lin - (x_lin - e.cross(x_ang)), k - x_ang);
  }
  d.j_b.setIdentity();
  d.j_b.template topRightCorner<3, 3>() = -detail::skew(e);
}

template <int N>
void Model<N>::update_reduced_inertia(Data<N>& d) const {
  // H* = H_m − H_bmᵀ (H_b⁻¹ H_bm): symmetric, so the lower triangle is computed and mirrored.
  for (int i = 0; i < N; ++i)
    for (int l = 0; l <= i; ++l) {
      const double value = d.h_m(i, l) - d.h_bm.col(i).dot(d.h_b_inv_h_bm.col(l));
      d.h_star(i, l) = value;
      d.h_star(l, i) = value;
    }
}

template <int N>
void Model<N>::update_bias(Data<N>& d, const Vector3& base_velocity, const Vector3& base_angular_velocity,
                           const JointVector<N>& dq) const {
  (void)base_velocity;  // the bias does not depend on the translation velocity of the base
  // Newton-Euler with every classical acceleration (ẋ_b, q̈) zero. Positions are relative to r_0.
  // Forward: each body's angular velocity ω and acceleration ω̇, and its acceleration field
  // a(p) = a_o + A (p − o) with A = [ω̇]× + [ω]×² (one 3×3 operator for the CoM and for the next
  // joint's origin o'); its inertial force f = m a_c and moment about r_0, t = I ω̇ + ω × I ω + c × f.
  Vector3 w = base_angular_velocity, wd = Vector3::Zero(), acc = Vector3::Zero(), origin = Vector3::Zero();
  Matrix3 field;  // A of the body before
  std::array<Vector3, N + 1> torque;
  for (int b = 0; b <= N; ++b) {
    const auto j = static_cast<std::size_t>(b);
    if (b > 0) {
      const Vector3& o = d.joint_offset[j - 1];
      acc += field * (o - origin);
      const Vector3 joint_rate = d.joint_axis[j - 1] * dq(b - 1);
      wd += w.cross(joint_rate);
      w += joint_rate;
      origin = o;
    }
    // [ω]×² = ω ωᵀ − |ω|² E.
    const double xx = w.x() * w.x(), yy = w.y() * w.y(), zz = w.z() * w.z();
    const double xy = w.x() * w.y(), xz = w.x() * w.z(), yz = w.y() * w.z();
    field << -(yy + zz), xy - wd.z(), xz + wd.y(),  //
        xy + wd.z(), -(xx + zz), yz - wd.x(),       //
        xz - wd.y(), yz + wd.x(), -(xx + yy);
    d.omega[j] = w;
    d.omega_dot[j] = wd;
    d.origin_acc[j] = acc;
    const Vector3& c = d.body_com[j];
    const double mass = (b == 0) ? params_.base.mass : params_.link[j - 1].mass;
    const Vector3 f = mass * (acc + field * (c - origin));
    const Matrix3& inertia = d.body_inertia[j];
    torque[j] = inertia * wd + w.cross(inertia * w) + c.cross(f);
    d.force[j] = f;
  }
  // Backward: the force F and moment T about r_0 of everything outboard of each joint; joint i
  // transmits the moment T − d_i × F about its origin, and c_m(i) is its component along k_i.
  Vector3 f_sum = Vector3::Zero(), t_sum = Vector3::Zero();
  for (int b = N; b >= 1; --b) {
    const auto j = static_cast<std::size_t>(b);
    f_sum += d.force[j];
    t_sum += torque[j];
    const Vector3 moment = t_sum - d.joint_offset[j - 1].cross(f_sum);
    d.force[j] = f_sum;
    d.moment[j] = moment;
    d.c_m(b - 1) = d.joint_axis[j - 1].dot(moment);
  }
  f_sum += d.force[0];
  t_sum += torque[0];
  d.force[0] = f_sum;
  d.moment[0] = t_sum;
  detail::set6(d.c_b.data(), f_sum, t_sum);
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
