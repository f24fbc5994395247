#include "test_robots.hpp"

#include <cmath>
#include <numbers>

namespace ff::sim::test {

namespace {

Eigen::Matrix3d rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A physically valid full inertia tensor: principal moments (satisfying the triangle inequality)
// in tilted principal axes.
Eigen::Matrix3d tensor(double a, double b, double c, double r, double p, double y) {
  const Eigen::Matrix3d rot = rpy(r, p, y);
  return rot * Eigen::Vector3d(a, b, c).asDiagonal() * rot.transpose();
}

RigidBody body(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia) {
  RigidBody b;
  b.mass = mass;
  b.com = com;
  b.inertia_com = inertia;
  return b;
}

RevoluteJoint joint(const char* name, int parent, const Eigen::Matrix3d& rot, const Eigen::Vector3d& t,
                    const Eigen::Vector3d& axis, const RigidBody& child) {
  RevoluteJoint j;
  j.name = name;
  j.parent = parent;
  j.rotation = rot;
  j.translation = t;
  j.axis = axis.normalized();
  j.child = child;
  return j;
}

}  // namespace

Eigen::Matrix3d parallel_axis(const Eigen::Matrix3d& ic, double mass, const Eigen::Vector3d& d) {
  return ic + mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
}

PlantModel paper_planar_robot() {
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  PlantModel m;
  m.name = "paper_planar_3link";
  m.base = body(2000.0, Eigen::Vector3d::Zero(), 3587.9 * id);
  m.joints.push_back(joint("j1", -1, id, {1.75, 0, 0}, z, body(50.0, {1.25, 0, 0}, 26.2 * id)));
  m.joints.push_back(joint("j2", 0, id, {2.5, 0, 0}, z, body(50.0, {1.25, 0, 0}, 26.2 * id)));
  // Link 3 (0.5 m, 5 kg, 0.23) + the object (100 kg, 200) whose CoM is 2.0 m beyond the tip.
  const double m3 = 5.0;
  const double mo = 100.0;
  const Eigen::Vector3d c3(0.25, 0, 0);
  const Eigen::Vector3d co(0.5 + 2.0, 0, 0);
  const double mt = m3 + mo;
  const Eigen::Vector3d ct = (m3 * c3 + mo * co) / mt;
  const Eigen::Matrix3d it = parallel_axis(0.23 * id, m3, c3 - ct) + parallel_axis(200.0 * id, mo, co - ct);
  m.joints.push_back(joint("j3", 1, id, {2.5, 0, 0}, z, body(mt, ct, it)));
  m.end_effector.body = 2;
  m.end_effector.translation = co;
  return m;
}

Eigen::VectorXd paper_q0() {
  const double d = std::numbers::pi / 180.0;
  return Eigen::Vector3d(45.0 * d, -90.0 * d, 45.0 * d);
}

PlantState paper_moving_start(const PlantModel& m) {
  PlantState s0;
  s0.q = paper_q0();
  s0.dq = Eigen::Vector3d(0.02, -0.01, 0.03);
  FloatingBaseDynamics(m).set_base_twist_for_momentum(s0, Momentum{});
  return s0;
}

PlantModel seven_joint_arm() {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  PlantModel m;
  m.name = "arm7";
  m.base = body(800.0, {0.05, -0.03, 0.1}, tensor(400.0, 350.0, 300.0, 0.1, -0.2, 0.3));
  m.joints.push_back(joint("j1", -1, rpy(0.0, 0.1, 0.0), {0.8, 0.2, 0.5}, z,
                           body(12.0, {0.0, 0.02, 0.15}, tensor(0.30, 0.28, 0.10, 0.1, 0.0, 0.2))));
  m.joints.push_back(joint("j2", 0, rpy(0.0, 0.0, 0.2), {0.0, 0.05, 0.3}, y,
                           body(10.0, {0.4, 0.0, 0.01}, tensor(0.10, 0.60, 0.58, 0.0, 0.05, 0.0))));
  m.joints.push_back(joint("j3", 1, rpy(0.05, 0.0, 0.0), {0.8, 0.0, 0.0}, x,
                           body(8.0, {0.3, 0.01, 0.0}, tensor(0.05, 0.30, 0.29, 0.2, 0.0, 0.1))));
  m.joints.push_back(joint("j4", 2, rpy(0.0, -0.1, 0.0), {0.6, 0.0, 0.05}, y,
                           body(6.0, {0.25, 0.0, -0.02}, tensor(0.04, 0.20, 0.19, 0.0, 0.1, 0.0))));
  m.joints.push_back(joint("j5", 3, rpy(0.0, 0.0, 0.0), {0.5, 0.0, 0.0}, (x + 0.2 * z).normalized(),
                           body(4.0, {0.1, 0.0, 0.0}, tensor(0.02, 0.05, 0.05, 0.3, 0.0, 0.0))));
  m.joints.push_back(joint("j6", 4, rpy(0.1, 0.0, -0.1), {0.2, 0.0, 0.0}, z,
                           body(3.0, {0.08, 0.01, 0.0}, tensor(0.01, 0.02, 0.02, 0.0, 0.0, 0.4))));
  m.joints.push_back(joint("j7", 5, rpy(0.0, 0.0, 0.0), {0.15, 0.0, 0.0}, x,
                           body(2.0, {0.05, 0.0, 0.0}, tensor(0.005, 0.008, 0.009, 0.0, 0.2, 0.0))));
  m.end_effector.body = 6;
  m.end_effector.rotation = rpy(0.0, std::numbers::pi / 2, 0.0);
  m.end_effector.translation = {0.12, 0.0, 0.01};
  return m;
}

PlantModel dual_arm_tree() {
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  PlantModel m;
  m.name = "dual_arm_tree";
  m.base = body(600.0, {0.0, 0.02, -0.05}, tensor(250.0, 220.0, 200.0, 0.0, 0.1, 0.0));
  m.joints.push_back(joint("a1", -1, rpy(0, 0, 0.3), {0.7, 0.4, 0.0}, z,
                           body(15.0, {0.5, 0.0, 0.0}, tensor(0.1, 1.2, 1.2, 0, 0, 0))));
  m.joints.push_back(joint("a2", 0, rpy(0, 0, 0), {1.0, 0.0, 0.0}, y,
                           body(12.0, {0.4, 0.0, 0.0}, tensor(0.08, 0.7, 0.7, 0, 0, 0))));
  m.joints.push_back(joint("a3", 1, rpy(0.2, 0, 0), {0.8, 0.0, 0.0}, z,
                           body(5.0, {0.2, 0.0, 0.0}, tensor(0.03, 0.1, 0.1, 0, 0, 0))));
  m.joints.push_back(joint("b1", -1, rpy(0, 0, -0.3), {0.7, -0.4, 0.0}, z,
                           body(15.0, {0.5, 0.0, 0.0}, tensor(0.1, 1.2, 1.2, 0, 0, 0))));
  m.joints.push_back(joint("b2", 3, rpy(0, 0, 0), {1.0, 0.0, 0.0}, y,
                           body(12.0, {0.4, 0.0, 0.0}, tensor(0.08, 0.7, 0.7, 0, 0, 0))));
  m.joints.push_back(joint("b3", 4, rpy(0, 0.1, 0), {0.8, 0.0, 0.0}, z,
                           body(5.0, {0.2, 0.0, 0.0}, tensor(0.03, 0.1, 0.1, 0, 0, 0))));
  m.end_effector.body = 2;
  m.end_effector.translation = {0.4, 0.0, 0.0};
  return m;
}

std::vector<ClassicalBody> classical_kinematics(const PlantModel& m, const PlantState& s) {
  std::vector<ClassicalBody> out(m.joints.size() + 1);
  out[0].rot = s.base_attitude.normalized().toRotationMatrix();
  out[0].pos = s.base_position;
  out[0].omega = s.base_angular_velocity;
  out[0].vel = s.base_velocity;
  out[0].axis.setZero();
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const RevoluteJoint& jt = m.joints[j];
    const ClassicalBody& p = out[static_cast<std::size_t>(jt.parent + 1)];
    ClassicalBody& b = out[j + 1];
    const double qj = s.q(static_cast<Eigen::Index>(j));
    const double dqj = s.dq(static_cast<Eigen::Index>(j));
    const Eigen::Matrix3d joint_rot = p.rot * jt.rotation;  // the joint frame in Σ_I
    b.axis = joint_rot * jt.axis;
    b.rot = joint_rot * Eigen::AngleAxisd(qj, jt.axis).toRotationMatrix();
    b.pos = p.pos + p.rot * jt.translation;
    b.omega = p.omega + b.axis * dqj;
    b.vel = p.vel + p.omega.cross(b.pos - p.pos);
  }
  return out;
}

namespace {
const RigidBody& body_of(const PlantModel& m, std::size_t b) { return b == 0 ? m.base : m.joints[b - 1].child; }
}  // namespace

Momentum classical_momentum(const PlantModel& m, const PlantState& s) {
  const auto k = classical_kinematics(m, s);
  Momentum h;
  for (std::size_t b = 0; b < k.size(); ++b) {
    const RigidBody& rb = body_of(m, b);
    const Eigen::Vector3d rho = k[b].rot * rb.com;
    const Eigen::Vector3d c = k[b].pos + rho;
    const Eigen::Vector3d vc = k[b].vel + k[b].omega.cross(rho);
    const Eigen::Matrix3d iw = k[b].rot * rb.inertia_com * k[b].rot.transpose();
    h.linear += rb.mass * vc;
    h.angular += c.cross(rb.mass * vc) + iw * k[b].omega;
  }
  return h;
}

double classical_kinetic_energy(const PlantModel& m, const PlantState& s) {
  const auto k = classical_kinematics(m, s);
  double e = 0.0;
  for (std::size_t b = 0; b < k.size(); ++b) {
    const RigidBody& rb = body_of(m, b);
    const Eigen::Vector3d rho = k[b].rot * rb.com;
    const Eigen::Vector3d vc = k[b].vel + k[b].omega.cross(rho);
    const Eigen::Matrix3d iw = k[b].rot * rb.inertia_com * k[b].rot.transpose();
    e += 0.5 * rb.mass * vc.squaredNorm() + 0.5 * k[b].omega.dot(iw * k[b].omega);
  }
  return e;
}

void classical_inverse_dynamics(const PlantModel& m, const PlantState& s, const PlantAcceleration& a,
                                Eigen::Matrix<double, 6, 1>& base_wrench, Eigen::VectorXd& tau) {
  const auto k = classical_kinematics(m, s);
  const std::size_t nb = k.size();
  std::vector<Eigen::Vector3d> alpha(nb);
  std::vector<Eigen::Vector3d> acc(nb);  // acceleration of the body point at the origin
  alpha[0] = a.base_angular;
  acc[0] = a.base_linear;
  for (std::size_t b = 1; b < nb; ++b) {
    const auto p = static_cast<std::size_t>(m.joints[b - 1].parent + 1);
    const double dqj = s.dq(static_cast<Eigen::Index>(b - 1));
    const double ddqj = a.ddq(static_cast<Eigen::Index>(b - 1));
    const Eigen::Vector3d r = k[b].pos - k[p].pos;
    alpha[b] = alpha[p] + k[p].omega.cross(k[b].axis * dqj) + k[b].axis * ddqj;
    acc[b] = acc[p] + alpha[p].cross(r) + k[p].omega.cross(k[p].omega.cross(r));
  }
  // f[b], n[b]: force and moment (about the body origin) that body b's parent exerts on it.
  std::vector<Eigen::Vector3d> f(nb);
  std::vector<Eigen::Vector3d> n(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const RigidBody& rb = body_of(m, b);
    const Eigen::Vector3d rho = k[b].rot * rb.com;
    const Eigen::Vector3d ac = acc[b] + alpha[b].cross(rho) + k[b].omega.cross(k[b].omega.cross(rho));
    const Eigen::Matrix3d iw = k[b].rot * rb.inertia_com * k[b].rot.transpose();
    f[b] = rb.mass * ac;
    n[b] = iw * alpha[b] + k[b].omega.cross(iw * k[b].omega) + rho.cross(f[b]);
  }
  for (std::size_t b = nb - 1; b >= 1; --b) {
    const auto p = static_cast<std::size_t>(m.joints[b - 1].parent + 1);
    f[p] += f[b];
    n[p] += n[b] + (k[b].pos - k[p].pos).cross(f[b]);
  }
  tau.resize(static_cast<Eigen::Index>(nb - 1));
  for (std::size_t b = 1; b < nb; ++b) tau(static_cast<Eigen::Index>(b - 1)) = k[b].axis.dot(n[b]);
  base_wrench.head<3>() = f[0];
  base_wrench.tail<3>() = n[0];
}

Eigen::MatrixXd classical_mass_matrix(const PlantModel& m, const PlantState& s) {
  const auto nj = static_cast<Eigen::Index>(m.joints.size());
  const Eigen::Index nd = 6 + nj;
  const auto energy = [&](const Eigen::VectorXd& x) {
    PlantState t = s;
    t.base_velocity = x.segment<3>(0);
    t.base_angular_velocity = x.segment<3>(3);
    t.dq = x.tail(nj);
    return classical_kinetic_energy(m, t);
  };
  Eigen::MatrixXd mm(nd, nd);
  for (Eigen::Index i = 0; i < nd; ++i) {
    const Eigen::VectorXd ei = Eigen::VectorXd::Unit(nd, i);
    mm(i, i) = 2.0 * energy(ei);
  }
  for (Eigen::Index i = 0; i < nd; ++i) {
    for (Eigen::Index j = i + 1; j < nd; ++j) {
      const Eigen::VectorXd eij = Eigen::VectorXd::Unit(nd, i) + Eigen::VectorXd::Unit(nd, j);
      mm(i, j) = energy(eij) - 0.5 * (mm(i, i) + mm(j, j));
      mm(j, i) = mm(i, j);
    }
  }
  return mm;
}

}  // namespace ff::sim::test
