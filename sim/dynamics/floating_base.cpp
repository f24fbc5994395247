// Floating-base dynamics in spatial vector algebra (Featherstone, RBDA ch. 2, 7 and 9), by blocks.
//
// Bodies: 0 is the base, body i+1 is the child of joint i. Every body's quantities are kept in its
// own aligned frame (body coordinates, turned so that the joint axis is z; see the header). The
// spatial velocity of a body in its coordinates is [omega; v_O], where v_O is the velocity of the
// body point at the frame origin; for the base this is [R^T w; R^T v] with (v, w) the PlantState
// base twist and R the base attitude.
#include "ff/sim/dynamics/floating_base.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "ff/sim/dynamics/spatial.hpp"

namespace ff::sim {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using spatial::Sym3;

namespace {

void check_state(const PlantModel& model, const PlantState& s) {
  const auto n = static_cast<Eigen::Index>(model.joints.size());
  if (s.q.size() != n || s.dq.size() != n) {
    throw std::invalid_argument("PlantState: q/dq size " + std::to_string(s.q.size()) + "/" +
                                std::to_string(s.dq.size()) + " does not match the " +
                                std::to_string(n) + " joints of model '" + model.name + "'");
  }
}

// A rotation Q with Q e_z = a for a unit axis a: the aligned frame's axes in the body frame (exact
// for the coordinate axes).
Matrix3d alignment_for(const Vector3d& a) {
  Matrix3d q;
  if (a == Vector3d::UnitZ()) return Matrix3d::Identity();
  if (a == -Vector3d::UnitZ()) {
    q << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  } else if (a == Vector3d::UnitX()) {
    q << 0, 0, 1, 1, 0, 0, 0, 1, 0;  // columns y, z, x
  } else if (a == Vector3d::UnitY()) {
    q << 0, 1, 0, 0, 0, 1, 1, 0, 0;  // columns z, x, y
  } else {
    q = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), a).toRotationMatrix();
  }
  return q;
}

// Rotational inertia about the frame origin of a body of mass m, CoM c and inertia ic about the CoM.
Sym3 inertia_about_origin(double m, const Vector3d& c, const Matrix3d& ic) {
  return spatial::sym_from(ic + m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose()));
}

// A rigid body's momentum [n; f] = I [w; v] for I = (m, h, ibar).
void rigid_momentum(double m, const Vector3d& h, const Sym3& ibar, const Vector3d& w, const Vector3d& v,
                    Vector3d& n, Vector3d& f) {
  n = spatial::mul(ibar, w) + h.cross(v);
  f = m * v - h.cross(w);
}

// The rotation matrix of a quaternion, normalised on the way (one division, no square root).
Matrix3d rotation_of(const Eigen::Quaterniond& q) {
  const double x = q.x(), y = q.y(), z = q.z(), w = q.w();
  const double s = 2.0 / (x * x + y * y + z * z + w * w);
  const double xs = x * s, ys = y * s, zs = z * s;
  const double wx = w * xs, wy = w * ys, wz = w * zs;
  const double xx = x * xs, xy = x * ys, xz = x * zs;
  const double yy = y * ys, yz = y * zs, zz = z * zs;
  Matrix3d r;
  r << 1.0 - (yy + zz), xy - wz, xz + wy, xy + wz, 1.0 - (xx + zz), yz - wx, xz - wy, yz + wx, 1.0 - (xx + yy);
  return r;
}

}  // namespace

FloatingBaseDynamics::FloatingBaseDynamics(PlantModel model) : model_(std::move(model)) {
  const auto n = static_cast<int>(model_.joints.size());
  for (int j = 0; j < n; ++j) {
    const RevoluteJoint& jt = model_.joints[static_cast<std::size_t>(j)];
    if (jt.parent < -1 || jt.parent >= j) {
      throw std::invalid_argument("PlantModel '" + model_.name + "': joint " + std::to_string(j) +
                                  " (" + jt.name + ") has parent " + std::to_string(jt.parent) +
                                  "; parents must come before children");
    }
    const double norm = jt.axis.norm();
    if (!(std::abs(norm - 1.0) < 1e-9)) {
      throw std::invalid_argument("PlantModel '" + model_.name + "': joint " + jt.name +
                                  " axis is not a unit vector");
    }
  }
  if (model_.end_effector.body < -1 || model_.end_effector.body >= n) {
    throw std::invalid_argument("PlantModel '" + model_.name + "': end_effector.body out of range");
  }
  const std::size_t nb = model_.joints.size() + 1;
  bodies_.assign(nb, Body{});
  {
    Body& b0 = bodies_[0];
    b0.mass = model_.base.mass;
    b0.h = model_.base.mass * model_.base.com;
    b0.ibar = inertia_about_origin(model_.base.mass, model_.base.com, model_.base.inertia_com);
  }
  for (std::size_t b = 1; b < nb; ++b) {
    const RevoluteJoint& jt = model_.joints[b - 1];
    Body& body = bodies_[b];
    body.parent = static_cast<std::size_t>(jt.parent + 1);
    const Matrix3d& qp = bodies_[body.parent].align;
    body.align = alignment_for(jt.axis == Vector3d::UnitZ() ? jt.axis : Vector3d(jt.axis.normalized()));
    const Matrix3d& qb = body.align;
    body.fixed_rot = qp.transpose() * jt.rotation * qb;
    body.fixed_identity = body.fixed_rot == Matrix3d::Identity();
    body.t = qp.transpose() * jt.translation;
    const Vector3d c = qb.transpose() * jt.child.com;
    body.mass = jt.child.mass;
    body.h = jt.child.mass * c;
    body.ibar = inertia_about_origin(jt.child.mass, c, qb.transpose() * jt.child.inertia_com * qb);
  }
  for (Body& c : bodies_) {
    c.h_skew << 0.0, -c.h.z(), c.h.y(), c.h.z(), 0.0, -c.h.x(), -c.h.y(), c.h.x(), 0.0;
    c.mass_sym = Sym3{c.mass, 0.0, 0.0, c.mass, 0.0, c.mass};
  }
  const Matrix3d& qe = bodies_[static_cast<std::size_t>(model_.end_effector.body + 1)].align;
  ee_rot_ = qe.transpose() * model_.end_effector.rotation;
  ee_pos_ = qe.transpose() * model_.end_effector.translation;
  allocate_workspace();
}

void FloatingBaseDynamics::allocate_workspace() {
  const Eigen::Index n = joint_count();
  Workspace& w = ws_;
  w.body.assign(bodies_.size(), BodyVars{});
  w.twist_cache_q = Eigen::VectorXd::Zero(n);
  w.twist_cache_dq = Eigen::VectorXd::Zero(n);
  w.momentum_key.assign(static_cast<std::size_t>(13 + 2 * n), 0.0);
  w.state_key.assign(static_cast<std::size_t>(13 + 2 * n), 0.0);
  w.tau = Eigen::VectorXd::Zero(n);
  w.h_inv = Eigen::MatrixXd::Zero(n, n);
  w.h_sym = Eigen::MatrixXd::Zero(n, n);
  w.h_tmp = Eigen::MatrixXd::Zero(n, n);
  w.ddq0 = Eigen::VectorXd::Zero(n);
  w.h_ldlt = Eigen::LDLT<Eigen::MatrixXd>(n);
  w.acc.ddq = Eigen::VectorXd::Zero(n);
}

void FloatingBaseDynamics::set_joint_rotation(std::size_t b, double q) const {
  BodyVars& x = ws_.body[b];
  std::uint64_t bits = 0;
  std::memcpy(&bits, &q, sizeof bits);
  if (x.jr_valid && bits == x.jr_q_bits) return;
  const Body& c = bodies_[b];
  x.jr.set(q, c.fixed_rot, c.fixed_identity);
  x.jr_q_bits = bits;
  x.jr_valid = true;
}

void FloatingBaseDynamics::compute_kinematics(const PlantState& s, bool base_identity, bool zero_base_twist,
                                              bool velocities, bool poses) const {
  Workspace& k = ws_;
  const Matrix3d r0 = rotation_of(s.base_attitude);
  k.r0 = r0;
  BodyVars& b0 = k.body[0];
  if (poses) {
    if (base_identity) {
      b0.prot.setIdentity();
      b0.ppos.setZero();
    } else {
      b0.prot = r0;
      b0.ppos = s.base_position;
    }
  }
  if (velocities) {
    if (zero_base_twist) {
      b0.w.setZero();
      b0.v.setZero();
    } else {
      b0.w.noalias() = r0.transpose() * s.base_angular_velocity;
      b0.v.noalias() = r0.transpose() * s.base_velocity;
    }
  }
  const std::size_t nb = bodies_.size();
  for (std::size_t b = 1; b < nb; ++b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    const BodyVars& p = k.body[c.parent];
    const auto j = static_cast<Eigen::Index>(b - 1);
    set_joint_rotation(b, s.q(j));
    if (velocities) {
      x.w = x.jr.to_child(p.w);
      x.v = x.jr.to_child(p.v - c.t.cross(p.w));
      x.w.z() += s.dq(j);
    }
    if (poses) {
      x.ppos = p.ppos + p.prot * c.t;
      x.prot = p.prot * x.jr.matrix();
    }
  }
}

void FloatingBaseDynamics::aba_inertias(const PlantState& s, const Eigen::VectorXd& tau) const {
  aba_velocity_pass(s);
  aba_inertia_pass(tau);
  factor_base_inertia();
}

void FloatingBaseDynamics::aba_velocity_pass(const PlantState& s) const {
  Workspace& k = ws_;
  k.r0 = rotation_of(s.base_attitude);
  const std::size_t nb = bodies_.size();
  const double* q = s.q.data();
  const double* dq = s.dq.data();
  // Root to leaves: velocities, rigid-body inertias, bias forces v x* I v and velocity-product
  // accelerations v x S dq.
  for (std::size_t b = 0; b < nb; ++b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    Vector3d w, v;
    if (b == 0) {
      w.noalias() = k.r0.transpose() * s.base_angular_velocity;
      v.noalias() = k.r0.transpose() * s.base_velocity;
    } else {
      const BodyVars& p = k.body[c.parent];
      set_joint_rotation(b, q[b - 1]);
      const Vector3d pw = p.w;
      w = x.jr.to_child(pw);
      v = x.jr.to_child(p.v - c.t.cross(pw));
      const double d = dq[b - 1];
      x.cw = Vector3d(w.y() * d, -w.x() * d, 0.0);  // (w + S dq) x S dq = w x S dq
      x.cv = Vector3d(v.y() * d, -v.x() * d, 0.0);
      w.z() += d;
    }
    x.w = w;
    x.v = v;
    // With I = (m, h, I_O): v x* I v = [w x I_O w + h x (w x v); m w x v - w x (h x w)], and
    // w x (h x w) = h (w.w) - w (w.h).
    const Vector3d wv = w.cross(v);
    x.pn = w.cross(spatial::mul(c.ibar, w)) + c.h.cross(wv);
    x.pf = c.mass * wv - (w.squaredNorm() * c.h - w.dot(c.h) * w);
    x.ia_a = c.ibar;
    x.ia_b = c.h_skew;
    x.ia_c = c.mass_sym;
  }
}

void FloatingBaseDynamics::aba_inertia_pass(const Eigen::VectorXd& tau) const {
  Workspace& k = ws_;
  const std::size_t nb = bodies_.size();
  // Articulated-body inertias and bias forces, leaves to root. S = e_z, so U = I^A S is the third
  // column of I^A and D = A_zz.
  for (std::size_t b = nb - 1; b >= 1; --b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    BodyVars& p = k.body[c.parent];
    const Sym3& a = x.ia_a;
    const Matrix3d& bm = x.ia_b;
    const Sym3& cm = x.ia_c;
    x.ut = Vector3d(a.xz, a.yz, a.zz);
    x.ub = bm.row(2).transpose();
    x.dinv = 1.0 / a.zz;
    const double tau_b = tau(static_cast<Eigen::Index>(b - 1));
    x.u = tau_b - x.pn.z();
    const Vector3d& ut = x.ut;
    const Vector3d& ub = x.ub;
    const double di = x.dinv;
    // I^a = I^A - U U^T / D; its third row and column (S^T I^a) are exactly zero.
    const Vector3d uts = ut * di;
    Sym3 aa{a.xx - uts.x() * ut.x(), a.xy - uts.x() * ut.y(), 0.0, a.yy - uts.y() * ut.y(), 0.0, 0.0};
    Matrix3d ba;
    for (int j = 0; j < 3; ++j) {
      ba(0, j) = bm(0, j) - uts.x() * ub(j);
      ba(1, j) = bm(1, j) - uts.y() * ub(j);
      ba(2, j) = 0.0;
    }
    const Vector3d ubs = ub * di;
    Sym3 ca{cm.xx - ubs.x() * ub.x(), cm.xy - ubs.x() * ub.y(), cm.xz - ubs.x() * ub.z(),
            cm.yy - ubs.y() * ub.y(), cm.yz - ubs.y() * ub.z(), cm.zz - ubs.z() * ub.z()};
    // p^a = p^A + I^a c + U u / D (c has no z components; S^T p^a = tau exactly).
    const double ud = x.u * di;
    const double cw0 = x.cw.x(), cw1 = x.cw.y(), cv0 = x.cv.x(), cv1 = x.cv.y();
    Vector3d pn, pf;
    pn.x() = x.pn.x() + aa.xx * cw0 + aa.xy * cw1 + ba(0, 0) * cv0 + ba(0, 1) * cv1 + ut.x() * ud;
    pn.y() = x.pn.y() + aa.xy * cw0 + aa.yy * cw1 + ba(1, 0) * cv0 + ba(1, 1) * cv1 + ut.y() * ud;
    pn.z() = tau_b;
    pf.x() = x.pf.x() + ba(0, 0) * cw0 + ba(1, 0) * cw1 + ca.xx * cv0 + ca.xy * cv1 + ub.x() * ud;
    pf.y() = x.pf.y() + ba(0, 1) * cw0 + ba(1, 1) * cw1 + ca.xy * cv0 + ca.yy * cv1 + ub.y() * ud;
    pf.z() = x.pf.z() + ba(0, 2) * cw0 + ba(1, 2) * cw1 + ca.xz * cv0 + ca.yz * cv1 + ub.z() * ud;
    // To the parent: X^T I^a X and X^T p^a.
    spatial::add_shifted_inertia(x.jr.rotate(aa), x.jr.rotate(ba), x.jr.rotate(ca), c.t, p.ia_a, p.ia_b, p.ia_c);
    const Vector3d fr = x.jr.to_parent(pf);
    p.pf += fr;
    p.pn += x.jr.to_parent(pn) + c.t.cross(fr);
  }
}

void FloatingBaseDynamics::factor_base_inertia() const {
  Workspace& k = ws_;
  // The base's articulated inertia [A B; B^T C], factored (lower triangle).
  const BodyVars& x0 = k.body[0];
  double m[6][6];
  const Sym3& a = x0.ia_a;
  const Sym3& cm = x0.ia_c;
  m[0][0] = a.xx;
  m[1][0] = a.xy;
  m[1][1] = a.yy;
  m[2][0] = a.xz;
  m[2][1] = a.yz;
  m[2][2] = a.zz;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[3 + i][j] = x0.ia_b(j, i);
  }
  m[3][3] = cm.xx;
  m[4][3] = cm.xy;
  m[4][4] = cm.yy;
  m[5][3] = cm.xz;
  m[5][4] = cm.yz;
  m[5][5] = cm.zz;
  spatial::factor_spd<6>(m, k.base_ld, k.base_dinv);
}

void FloatingBaseDynamics::aba_torque_bias(const Eigen::VectorXd& tau) const {
  Workspace& k = ws_;
  const std::size_t nb = bodies_.size();
  for (std::size_t b = 0; b < nb; ++b) {
    k.body[b].pn.setZero();
    k.body[b].pf.setZero();
  }
  for (std::size_t b = nb - 1; b >= 1; --b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    BodyVars& p = k.body[c.parent];
    const double tau_b = tau(static_cast<Eigen::Index>(b - 1));
    x.u = tau_b - x.pn.z();
    const double ud = x.u * x.dinv;
    Vector3d pn = x.pn + x.ut * ud;
    pn.z() = tau_b;
    const Vector3d pf = x.pf + x.ub * ud;
    const Vector3d fr = x.jr.to_parent(pf);
    p.pf += fr;
    p.pn += x.jr.to_parent(pn) + c.t.cross(fr);
  }
}

void FloatingBaseDynamics::aba_accelerations(bool velocity_terms, Eigen::VectorXd& ddq) const {
  Workspace& k = ws_;
  // The free base: I^A_0 a_0 + p^A_0 = 0.
  BodyVars& x0 = k.body[0];
  double a0[6] = {-x0.pn.x(), -x0.pn.y(), -x0.pn.z(), -x0.pf.x(), -x0.pf.y(), -x0.pf.z()};
  spatial::solve_factored_spd<6>(k.base_ld, k.base_dinv, a0, a0);
  x0.aw = Vector3d(a0[0], a0[1], a0[2]);
  x0.av = Vector3d(a0[3], a0[4], a0[5]);
  const std::size_t nb = bodies_.size();
  for (std::size_t b = 1; b < nb; ++b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    const BodyVars& p = k.body[c.parent];
    Vector3d aw = x.jr.to_child(p.aw);
    Vector3d av = x.jr.to_child(p.av - c.t.cross(p.aw));
    if (velocity_terms) {
      aw += x.cw;
      av += x.cv;
    }
    const double qdd = (x.u - x.ut.dot(aw) - x.ub.dot(av)) * x.dinv;
    aw.z() += qdd;
    x.aw = aw;
    x.av = av;
    ddq(static_cast<Eigen::Index>(b - 1)) = qdd;
  }
}

PlantAcceleration FloatingBaseDynamics::forward_dynamics(const PlantState& s,
                                                         const Eigen::VectorXd& tau) const {
  PlantAcceleration out;
  forward_dynamics(s, tau, out);
  return out;
}

void FloatingBaseDynamics::forward_dynamics(const PlantState& s, const Eigen::VectorXd& tau,
                                            PlantAcceleration& out) const {
  check_state(model_, s);
  const std::size_t nj = model_.joints.size();
  if (static_cast<std::size_t>(tau.size()) != nj) {
    throw std::invalid_argument("forward_dynamics: tau has the wrong size");
  }
  if (out.ddq.size() != static_cast<Eigen::Index>(nj)) out.ddq.resize(static_cast<Eigen::Index>(nj));
  aba_inertias(s, tau);
  aba_accelerations(true, out.ddq);
  // Spatial -> classical acceleration of the base origin: a_classical = a_spatial + w x v.
  const Workspace& k = ws_;
  const BodyVars& x0 = k.body[0];
  out.base_angular.noalias() = k.r0 * x0.aw;
  out.base_linear.noalias() = k.r0 * (x0.av + x0.w.cross(x0.v));
}

void FloatingBaseDynamics::subtree_momenta() const {
  Workspace& k = ws_;
  const std::size_t nb = bodies_.size();
  for (std::size_t b = 0; b < nb; ++b) {
    const Body& c = bodies_[b];
    BodyVars& x = k.body[b];
    rigid_momentum(c.mass, c.h, c.ibar, x.w, x.v, x.pn, x.pf);
  }
  for (std::size_t b = nb - 1; b >= 1; --b) {
    const Body& c = bodies_[b];
    const BodyVars& x = k.body[b];
    BodyVars& p = k.body[c.parent];
    const Vector3d fr = x.jr.to_parent(x.pf);
    p.pf += fr;
    p.pn += x.jr.to_parent(x.pn) + c.t.cross(fr);
  }
}

bool FloatingBaseDynamics::momentum_cached(const PlantState& s) const {
  Workspace& k = ws_;
  double* key = k.state_key.data();
  const auto put = [&key](const double* v, Eigen::Index n) {
    std::memcpy(key, v, static_cast<std::size_t>(n) * sizeof(double));
    key += n;
  };
  put(s.base_position.data(), 3);
  put(s.base_attitude.coeffs().data(), 4);
  put(s.base_velocity.data(), 3);
  put(s.base_angular_velocity.data(), 3);
  put(s.q.data(), s.q.size());
  put(s.dq.data(), s.dq.size());
  return k.momentum_valid &&
         std::memcmp(k.state_key.data(), k.momentum_key.data(), k.state_key.size() * sizeof(double)) == 0;
}

Momentum FloatingBaseDynamics::momentum_of_kinematics(const PlantState& s) const {
  subtree_momenta();
  Workspace& k = ws_;
  const BodyVars& x0 = k.body[0];
  // Base coordinates at the base origin -> Σ_I at its origin.
  Momentum m;
  m.linear.noalias() = k.r0 * x0.pf;
  m.angular.noalias() = k.r0 * x0.pn;
  m.angular += s.base_position.cross(m.linear);
  k.momentum = m;
  k.momentum_key.swap(k.state_key);
  k.momentum_valid = true;
  return m;
}

Momentum FloatingBaseDynamics::momentum(const PlantState& s) const {
  check_state(model_, s);
  if (momentum_cached(s)) return ws_.momentum;
  compute_kinematics(s, false, false, true, false);
  return momentum_of_kinematics(s);
}

void FloatingBaseDynamics::pose_and_momentum(const PlantState& s, FramePose& pose, Momentum& m) const {
  check_state(model_, s);
  momentum_cached(s);
  compute_kinematics(s, false, false, true, true);
  pose = end_effector_pose_of_kinematics();
  m = momentum_of_kinematics(s);
}

double FloatingBaseDynamics::kinetic_energy(const PlantState& s) const {
  check_state(model_, s);
  compute_kinematics(s, false, false, true, false);
  const Workspace& k = ws_;
  double e = 0.0;
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    const Body& c = bodies_[b];
    const BodyVars& x = k.body[b];
    Vector3d n, f;
    rigid_momentum(c.mass, c.h, c.ibar, x.w, x.v, n, f);
    e += 0.5 * (x.w.dot(n) + x.v.dot(f));
  }
  return e;
}

void FloatingBaseDynamics::cache_composite_inertia(const PlantState& s) const {
  Workspace& w = ws_;
  compute_kinematics(s, true, true, true, false);
  subtree_momenta();  // h_dq, with the base at rest
  const std::size_t nb = bodies_.size();
  for (std::size_t b = 0; b < nb; ++b) {
    BodyVars& x = w.body[b];
    x.sub_mass = bodies_[b].mass;
    x.sub_h = bodies_[b].h;
    x.sub_i = bodies_[b].ibar;
  }
  for (std::size_t b = nb - 1; b >= 1; --b) {
    const Body& c = bodies_[b];
    const BodyVars& x = w.body[b];
    BodyVars& p = w.body[c.parent];
    spatial::add_rigid_to_parent(x.jr, c.t, x.sub_mass, x.sub_h, x.sub_i, p.sub_h, p.sub_i);
    p.sub_mass += x.sub_mass;
  }
  // Ic = [I, h~; h~^T, M 1]: [n; f] = Ic [w; v] gives v = (f + h x w)/M and J w = n - h x f / M,
  // J = I - (h.h 1 - h h^T)/M the inertia about the system's CoM.
  const BodyVars& x0 = w.body[0];
  const double mass = x0.sub_mass;
  const Vector3d& h = x0.sub_h;
  const Sym3& ib = x0.sub_i;
  const double hh = h.squaredNorm() / mass;
  double j[3][3];
  j[0][0] = ib.xx - hh + h.x() * h.x() / mass;
  j[1][0] = ib.xy + h.y() * h.x() / mass;
  j[1][1] = ib.yy - hh + h.y() * h.y() / mass;
  j[2][0] = ib.xz + h.z() * h.x() / mass;
  j[2][1] = ib.yz + h.z() * h.y() / mass;
  j[2][2] = ib.zz - hh + h.z() * h.z() / mass;
  spatial::factor_spd<3>(j, w.jc_ld, w.jc_dinv);
  w.sys_mass = mass;
  w.sys_h = h;
  w.h_dq_n = x0.pn;
  w.h_dq_f = x0.pf;
  w.twist_cache_q = s.q;
  w.twist_cache_dq = s.dq;
  w.twist_cache_valid = true;
}

void FloatingBaseDynamics::set_base_twist_for_momentum(PlantState& s, const Momentum& m) const {
  check_state(model_, s);
  // Everything in base coordinates at the base origin: h = Ic v0 + h_dq, where the system's
  // composite rigid-body inertia Ic and h_dq depend on q and dq only (the ideal velocity drive asks
  // for the same ones several times per step).
  Workspace& w = ws_;
  const auto bytes = static_cast<std::size_t>(s.q.size()) * sizeof(double);
  const bool hit = w.twist_cache_valid && std::memcmp(w.twist_cache_q.data(), s.q.data(), bytes) == 0 &&
                   std::memcmp(w.twist_cache_dq.data(), s.dq.data(), bytes) == 0;
  if (!hit) cache_composite_inertia(s);
  // The target momentum, Σ_I about its origin -> base coordinates about the base origin.
  const Matrix3d r = s.base_attitude.normalized().toRotationMatrix();
  const Vector3d f = r.transpose() * m.linear - w.h_dq_f;
  const Vector3d n = r.transpose() * (m.angular - s.base_position.cross(m.linear)) - w.h_dq_n;
  const Vector3d rhs = n - w.sys_h.cross(f) / w.sys_mass;
  double om[3] = {rhs.x(), rhs.y(), rhs.z()};
  spatial::solve_factored_spd<3>(w.jc_ld, w.jc_dinv, om, om);
  const Vector3d omega(om[0], om[1], om[2]);
  const Vector3d vel = (f + w.sys_h.cross(omega)) / w.sys_mass;
  s.base_angular_velocity.noalias() = r * omega;
  s.base_velocity.noalias() = r * vel;
}

FramePose FloatingBaseDynamics::end_effector_pose_of_kinematics() const {
  const BodyVars& x = ws_.body[static_cast<std::size_t>(model_.end_effector.body + 1)];
  FramePose pose;
  pose.rotation.noalias() = x.prot * ee_rot_;
  pose.position = x.ppos + x.prot * ee_pos_;
  return pose;
}

FramePose FloatingBaseDynamics::end_effector_pose(const PlantState& s) const {
  check_state(model_, s);
  compute_kinematics(s, false, true, false, true);
  return end_effector_pose_of_kinematics();
}

void FloatingBaseDynamics::end_effector_twist(const PlantState& s, Eigen::Vector3d& v,
                                              Eigen::Vector3d& w) const {
  check_state(model_, s);
  compute_kinematics(s, false, false, true, true);
  const BodyVars& x = ws_.body[static_cast<std::size_t>(model_.end_effector.body + 1)];
  w = x.prot * x.w;
  v = x.prot * (x.v + x.w.cross(ee_pos_));
}

Eigen::Vector3d FloatingBaseDynamics::base_com_position(const PlantState& s) const {
  return s.base_position + s.base_attitude.normalized().toRotationMatrix() * model_.base.com;
}

Eigen::Vector3d FloatingBaseDynamics::base_com_velocity(const PlantState& s) const {
  const Eigen::Vector3d r = s.base_attitude.normalized().toRotationMatrix() * model_.base.com;
  return s.base_velocity + s.base_angular_velocity.cross(r);
}

std::vector<Eigen::Vector3d> FloatingBaseDynamics::skeleton_points(const PlantState& s) const {
  check_state(model_, s);
  compute_kinematics(s, false, true, false, true);
  const Workspace& k = ws_;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(bodies_.size());
  for (std::size_t b = 1; b < bodies_.size(); ++b) {
    pts.push_back(k.body[b].ppos);  // the joint frame's origin is the child body frame's origin
  }
  const BodyVars& e = k.body[static_cast<std::size_t>(model_.end_effector.body + 1)];
  pts.push_back(e.ppos + e.prot * ee_pos_);
  return pts;
}

void FloatingBaseDynamics::reduced_dynamics(const PlantState& s, Eigen::MatrixXd& h_star,
                                            Eigen::VectorXd& c_star) const {
  check_state(model_, s);
  const Eigen::Index n = joint_count();
  Workspace& w = ws_;
  // ddq0 = -H*^-1 C*: one ABA pass at zero torque.
  w.tau.setZero();
  aba_inertias(s, w.tau);
  aba_accelerations(true, w.acc.ddq);
  w.ddq0 = w.acc.ddq;
  // Column j of H*^-1: the accelerations under a unit torque at joint j alone, through the same
  // articulated inertias (no velocity terms).
  for (Eigen::Index j = 0; j < n; ++j) {
    w.tau.setZero();
    w.tau(j) = 1.0;
    aba_torque_bias(w.tau);
    aba_accelerations(false, w.acc.ddq);
    w.h_inv.col(j) = w.acc.ddq;
  }
  // H*^{-1} is symmetric in exact arithmetic; symmetrise away the round-off. The workspace's
  // matrices and factorisation are the temporaries of `0.5 * (A + A^T)`, `.ldlt()` and `.eval()`:
  // the same operations, without allocating.
  w.h_sym = 0.5 * (w.h_inv + w.h_inv.transpose());
  w.h_ldlt.compute(w.h_sym);
  h_star = w.h_ldlt.solve(Eigen::MatrixXd::Identity(n, n));
  w.h_tmp = h_star + h_star.transpose();
  h_star = 0.5 * w.h_tmp;
  c_star = -h_star * w.ddq0;
}

}  // namespace ff::sim
