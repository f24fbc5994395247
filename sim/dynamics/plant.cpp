// The plant: fixed-step RK4 of the floating-base dynamics, with the joint drive models.
#include "ff/sim/dynamics/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace ff::sim {

namespace {

// dq/dt = 1/2 (0, w) ⊗ q for w in Σ_I (q maps Σ_B to Σ_I).
Eigen::Vector4d quaternion_rate(const Eigen::Quaterniond& q, const Eigen::Vector3d& w_inertial) {
  const Eigen::Quaterniond wq(0.0, w_inertial.x(), w_inertial.y(), w_inertial.z());
  return 0.5 * (wq * q).coeffs();
}

// out = s + h k (out may be s). The quaternion of the result is normalised so that the dynamics are
// evaluated at a rotation (this defines a smooth vector field whose flow agrees with the true one on
// the unit sphere, so RK4 keeps its order).
template <typename D>
void add_scaled(const PlantState& s, const D& k, double h, PlantState& out) {
  out.base_position = s.base_position + h * k.d_position;
  Eigen::Vector4d c = s.base_attitude.coeffs() + h * k.d_attitude;
  c *= 1.0 / std::sqrt(c.squaredNorm());
  out.base_attitude.coeffs() = c;
  out.base_velocity = s.base_velocity + h * k.d_velocity;
  out.base_angular_velocity = s.base_angular_velocity + h * k.d_angular_velocity;
  // Plain loops: N is small, and Eigen's dynamic-size vectorised loops cost more than they save.
  const Eigen::Index n = s.q.size();
  const double* q = s.q.data();
  const double* dq = s.dq.data();
  const double* kq = k.d_q.data();
  const double* kdq = k.d_dq.data();
  double* oq = out.q.data();
  double* odq = out.dq.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    oq[i] = q[i] + h * kq[i];
    odq[i] = dq[i] + h * kdq[i];
  }
}

// The friction vectors are empty or hold N finite values >= 0; the velocity scale is > 0.
void check_friction(const DriveConfig& d, Eigen::Index n) {
  for (const Eigen::VectorXd* v : {&d.friction_viscous, &d.friction_coulomb}) {
    if (v->size() == 0) continue;
    if (v->size() != n || !v->allFinite() || (v->array() < 0.0).any())
      throw std::invalid_argument("Plant: friction_viscous and friction_coulomb must be empty or hold N values >= 0");
  }
  if (d.friction_coulomb.size() != 0 && !(d.friction_velocity_scale > 0.0 && std::isfinite(d.friction_velocity_scale)))
    throw std::invalid_argument("Plant: friction_velocity_scale must be > 0");
}

// tau := clamp(tau, ±limit); an empty limit means none.
void clamp_torque(Eigen::VectorXd& tau, const Eigen::VectorXd& limit) {
  if (limit.size() == 0) return;
  tau = tau.cwiseMax(-limit).cwiseMin(limit);
}

}  // namespace

template <typename F>
void Plant::rk4_step(double h, F&& f) {
  Workspace& w = ws_;
  const PlantState& s = state_;
  f(s, w.k1);
  add_scaled(s, w.k1, 0.5 * h, w.stage);
  f(w.stage, w.k2);
  add_scaled(s, w.k2, 0.5 * h, w.stage);
  f(w.stage, w.k3);
  add_scaled(s, w.k3, h, w.stage);
  f(w.stage, w.k4);
  const Derivative& k1 = w.k1;
  const Derivative& k2 = w.k2;
  const Derivative& k3 = w.k3;
  const Derivative& k4 = w.k4;
  Derivative& k = w.sum;
  k.d_position = (k1.d_position + 2.0 * k2.d_position + 2.0 * k3.d_position + k4.d_position) / 6.0;
  k.d_attitude = (k1.d_attitude + 2.0 * k2.d_attitude + 2.0 * k3.d_attitude + k4.d_attitude) / 6.0;
  k.d_velocity = (k1.d_velocity + 2.0 * k2.d_velocity + 2.0 * k3.d_velocity + k4.d_velocity) / 6.0;
  k.d_angular_velocity = (k1.d_angular_velocity + 2.0 * k2.d_angular_velocity +
                          2.0 * k3.d_angular_velocity + k4.d_angular_velocity) /
                         6.0;
  const Eigen::Index n = k.d_q.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    k.d_q(i) = (k1.d_q(i) + 2.0 * k2.d_q(i) + 2.0 * k3.d_q(i) + k4.d_q(i)) / 6.0;
    k.d_dq(i) = (k1.d_dq(i) + 2.0 * k2.d_dq(i) + 2.0 * k3.d_dq(i) + k4.d_dq(i)) / 6.0;
  }
  add_scaled(state_, k, h, state_);  // normalises the attitude
}

Plant::Plant(PlantModel model, PlantConfig config, PlantState initial)
    : dynamics_(std::move(model)), config_(std::move(config)), state_(std::move(initial)) {
  const Eigen::Index n = dynamics_.joint_count();
  if (!(config_.physics_dt > 0.0)) throw std::invalid_argument("Plant: physics_dt must be > 0");
  if (state_.q.size() != n || state_.dq.size() != n) {
    throw std::invalid_argument("Plant: initial q/dq size does not match the model's " +
                                std::to_string(n) + " joints");
  }
  const double qn = state_.base_attitude.norm();
  if (!(qn > 0.5 && qn < 1.5)) throw std::invalid_argument("Plant: initial attitude not a unit quaternion");
  state_.base_attitude.normalize();
  const DriveConfig& d = config_.drive;
  if (d.torque_limit.size() != 0) {
    if (d.torque_limit.size() != n || (d.torque_limit.array() <= 0.0).any()) {
      throw std::invalid_argument("Plant: torque_limit must be empty or hold N values > 0");
    }
  }
  if (d.kind == DriveKind::kVelocityPi) {
    if (d.pi_kp.size() != n || d.pi_ki.size() != n) {
      throw std::invalid_argument("Plant: the PI drive needs pi_kp and pi_ki of size N");
    }
  }
  check_friction(d, n);
  friction_ = d.friction_viscous.size() != 0 || d.friction_coulomb.size() != 0;
  applied_torque_ = Eigen::VectorXd::Zero(n);
  pi_integral_ = Eigen::VectorXd::Zero(n);
  Workspace& w = ws_;
  for (Derivative* k : {&w.k1, &w.k2, &w.k3, &w.k4, &w.sum}) {
    k->d_q = Eigen::VectorXd::Zero(n);
    k->d_dq = Eigen::VectorXd::Zero(n);
  }
  w.stage = state_;
  w.acc.ddq = Eigen::VectorXd::Zero(n);
  w.tau = Eigen::VectorXd::Zero(n);
  w.err = Eigen::VectorXd::Zero(n);
  w.raw = Eigen::VectorXd::Zero(n);
  w.tau_sum = Eigen::VectorXd::Zero(n);
  w.tau_joint = Eigen::VectorXd::Zero(n);
}

void Plant::set_drive_kind(DriveKind kind) {
  if (kind == config_.drive.kind) return;
  const Eigen::Index n = dynamics_.joint_count();
  if (kind == DriveKind::kVelocityPi && (config_.drive.pi_kp.size() != n || config_.drive.pi_ki.size() != n)) {
    throw std::invalid_argument("Plant: the PI drive needs pi_kp and pi_ki of size N");
  }
  if (kind == DriveKind::kVelocityPi) pi_integral_.setZero();
  config_.drive.kind = kind;
}

void Plant::advance(double duration, const Eigen::VectorXd& command) {
  const Eigen::Index n = dynamics_.joint_count();
  if (command.size() != n) throw std::invalid_argument("Plant::advance: command has the wrong size");
  if (!(duration >= 0.0)) throw std::invalid_argument("Plant::advance: negative duration");
  const double dt = config_.physics_dt;
  const double steps_real = duration / dt;
  const double steps_round = std::round(steps_real);
  if (std::abs(steps_round * dt - duration) > 1e-9) {
    throw std::invalid_argument("Plant::advance: duration " + std::to_string(duration) +
                                " s is not a whole multiple of physics_dt " + std::to_string(dt));
  }
  const auto steps = static_cast<long long>(steps_round);
  if (steps == 0) return;
  switch (config_.drive.kind) {
    case DriveKind::kTorque:
      advance_torque(steps, command);
      break;
    case DriveKind::kVelocityIdeal:
      advance_velocity_ideal(steps, command);
      break;
    case DriveKind::kVelocityPi:
      advance_velocity_pi(duration, steps, command);
      break;
  }
  step_count_ += steps;
  time_ = static_cast<double>(step_count_) * dt;
}

void Plant::add_friction(const Eigen::VectorXd& tau, const Eigen::VectorXd& dq, Eigen::VectorXd& out) const {
  const DriveConfig& d = config_.drive;
  const Eigen::Index n = tau.size();
  const bool viscous = d.friction_viscous.size() != 0;
  const bool coulomb = d.friction_coulomb.size() != 0;
  const double inv_vs = coulomb ? 1.0 / d.friction_velocity_scale : 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double t = tau(i);
    if (viscous) t -= d.friction_viscous(i) * dq(i);
    if (coulomb) t -= d.friction_coulomb(i) * std::tanh(dq(i) * inv_vs);
    out(i) = t;
  }
}

void Plant::rk4_torque_step(double h) {
  // The torque drives: tau (ws_.tau) held over a physics step; the friction at each stage's dq
  // adds to it (without friction the drive torque is the joint torque, as it always was).
  Workspace& w = ws_;
  rk4_step(h, [this, &w](const PlantState& x, Derivative& k) {
    if (friction_) add_friction(w.tau, x.dq, w.tau_joint);
    dynamics_.forward_dynamics(x, friction_ ? w.tau_joint : w.tau, w.acc);
    k.d_position = x.base_velocity;
    k.d_attitude = quaternion_rate(x.base_attitude, x.base_angular_velocity);
    k.d_velocity = w.acc.base_linear;
    k.d_angular_velocity = w.acc.base_angular;
    k.d_q = x.dq;
    k.d_dq = w.acc.ddq;
  });
}

void Plant::advance_torque(long long steps, const Eigen::VectorXd& command) {
  Workspace& w = ws_;
  w.tau = command;
  clamp_torque(w.tau, config_.drive.torque_limit);
  for (long long i = 0; i < steps; ++i) rk4_torque_step(config_.physics_dt);
  applied_torque_ = w.tau;
}

void Plant::advance_velocity_ideal(long long steps, const Eigen::VectorXd& command) {
  Workspace& w = ws_;
  const double dt = config_.physics_dt;
  const double interval = static_cast<double>(steps) * dt;
  Eigen::MatrixXd h_star;
  Eigen::VectorXd c_star;
  dynamics_.reduced_dynamics(state_, h_star, c_star);
  applied_torque_ = h_star * (command - state_.dq) / interval + c_star;
  if (friction_) {  // the drive also overcomes the friction at the velocity it holds
    w.tau_joint.setZero();
    add_friction(w.tau_joint, command, w.tau_joint);
    applied_torque_ -= w.tau_joint;
  }
  const Momentum m0 = dynamics_.momentum(state_);
  state_.dq = command;
  // The stage state is never ws_.stage itself here: rk4_step evaluates at state_ and at
  // ws_.stage, and this copies into ws_.stage only when x is state_.
  const auto f = [this, &w, &m0, &command](const PlantState& x_in, Derivative& k) {
    PlantState& x = w.stage;
    if (&x_in != &x) x = x_in;
    x.dq = command;
    dynamics_.set_base_twist_for_momentum(x, m0);
    k.d_position = x.base_velocity;
    k.d_attitude = quaternion_rate(x.base_attitude, x.base_angular_velocity);
    k.d_velocity.setZero();  // the base twist is not integrated: it follows from m0
    k.d_angular_velocity.setZero();
    k.d_q = command;
    k.d_dq.setZero();
  };
  dynamics_.set_base_twist_for_momentum(state_, m0);
  for (long long i = 0; i < steps; ++i) {
    rk4_step(dt, f);
    state_.dq = command;
    dynamics_.set_base_twist_for_momentum(state_, m0);
  }
}

void Plant::advance_velocity_pi(double duration, long long steps, const Eigen::VectorXd& command) {
  const DriveConfig& drive = config_.drive;
  const Eigen::Index n = dynamics_.joint_count();
  Workspace& w = ws_;
  // The drive's loop period; the interval must be a whole number of them.
  const double dt = config_.physics_dt;
  double pdt = dt;
  long long psteps = steps;
  if (drive.pi_period > 0.0 && drive.pi_period < dt) {
    const double r = std::round(duration / drive.pi_period);
    if (std::abs(r * drive.pi_period - duration) > 1e-9)
      throw std::invalid_argument("Plant::advance: duration " + std::to_string(duration) +
                                  " s is not a whole multiple of the PI drive's period " +
                                  std::to_string(drive.pi_period));
    pdt = drive.pi_period;
    psteps = static_cast<long long>(r);
  }
  w.tau_sum.setZero();
  for (long long i = 0; i < psteps; ++i) {
    w.err = command - state_.dq;
    w.raw = drive.pi_kp.cwiseProduct(w.err) + drive.pi_ki.cwiseProduct(pi_integral_);
    w.tau = w.raw;
    clamp_torque(w.tau, drive.torque_limit);
    for (Eigen::Index j = 0; j < n; ++j) {
      const bool saturated = w.tau(j) != w.raw(j);
      // Conditional integration: freeze while saturated, unless the error unwinds the integral.
      if (!saturated || w.err(j) * w.raw(j) < 0.0) pi_integral_(j) += w.err(j) * pdt;
    }
    rk4_torque_step(pdt);
    w.tau_sum += w.tau;
  }
  applied_torque_ = w.tau_sum / static_cast<double>(psteps);
}

}  // namespace ff::sim
