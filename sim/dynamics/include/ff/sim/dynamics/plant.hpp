#pragma once
// The plant: dynamics + fixed-step integrator + joint drive models. Advanced in lockstep with the
// firmware, one command interval at a time.
#include <string>

#include <Eigen/Core>

#include "ff/sim/dynamics/floating_base.hpp"

namespace ff::sim {

enum class DriveKind {
  kTorque,         // applies the commanded torque, clamped to the torque limit
  kVelocityIdeal,  // over each command interval the joint velocity equals the command; the base
                   // moves as momentum conservation requires
  kVelocityPi,     // a PI velocity loop at the physics rate, with a torque limit
};

struct DriveConfig {
  DriveKind kind = DriveKind::kTorque;
  Eigen::VectorXd torque_limit;  // N·m per joint, > 0
  Eigen::VectorXd pi_kp;         // N·m/(rad/s), PI drive only
  Eigen::VectorXd pi_ki;         // N·m/rad, PI drive only
  // The PI drive's own loop period, s: a servo's velocity loop runs at its own rate (10 kHz), not
  // at the integrator's; the PI drive integrates in steps of this (each a whole divisor of the
  // interval advanced), whatever physics_dt is. <= 0: physics_dt.
  double pi_period = 1e-4;
  // Joint friction, per joint (empty: none, and the drives compute exactly what they did without
  // it). The friction torque on joint i is
  //   tau_f,i = -b_i dq_i - f_c,i tanh(dq_i / v_s)
  // with b = friction_viscous (N·m·s/rad, >= 0), f_c = friction_coulomb (N·m, >= 0) and
  // v_s = friction_velocity_scale (rad/s, > 0). The Coulomb term is sign(dq) regularised by tanh:
  // an exact sign is discontinuous at dq = 0, and RK4 steps across it chatter around rest with an
  // amplitude of f_c h / H; tanh makes the vector field smooth (0 at dq = 0 exactly, within 1 % of
  // ±f_c beyond |dq| = 2.65 v_s), so RK4 keeps its order as long as h f_c / (v_s H*) stays well below
  // 2.8 (1e-4 s · 10 N·m / (1e-3 rad/s · 100 kg·m²) = 0.01 for the paper's robot). The cost: no
  // stiction; a torque |tau| < f_c on a joint at rest makes it creep at v_s atanh(|tau| / f_c).
  // Either vector may be empty while the other is not (the empty one is zero).
  Eigen::VectorXd friction_viscous;
  Eigen::VectorXd friction_coulomb;
  double friction_velocity_scale = 1e-3;
};

struct PlantConfig {
  double physics_dt = 1e-4;  // RK4 step, s
  DriveConfig drive;
};

class Plant {
 public:
  Plant(PlantModel model, PlantConfig config, PlantState initial);

  // Advances by `duration` seconds (a whole number of physics steps) holding `command`
  // (N·m for the torque drive, rad/s for the velocity drives). Throws std::invalid_argument if
  // duration is negative or not a whole multiple of physics_dt (to 1e-9), or command has the wrong
  // size. duration == 0 does nothing.
  //  kTorque:        tau = clamp(command, ±torque_limit), held over the interval.
  //  kVelocityIdeal: dq := command at the start of the interval (no limit), held (ddq = 0); at every
  //                  RK4 stage the base twist is the one whose system momentum equals the
  //                  momentum at the start of the interval. applied_torque() is
  //                  H*(dq_new - dq_old)/duration + C*, both from reduced_dynamics() at the start
  //                  state (with dq_old).
  //  kVelocityPi:    each physics step tau = clamp(kp (cmd - dq) + ki ∫(cmd - dq) dt, ±limit), held
  //                  over the step; the integral of a joint is frozen while its torque is saturated
  //                  and the error would drive it further into saturation (anti-windup). The
  //                  integral persists across advance() calls. applied_torque(): mean over the
  //                  interval.
  // An empty torque_limit means no limit.
  // Friction (DriveConfig::friction_*): in kTorque and kVelocityPi the joints move under the drive
  // torque plus tau_f(dq), evaluated at every RK4 stage; applied_torque() stays the drive's torque
  // (the command, clamped; the PI output). In kVelocityIdeal the velocity is imposed, so friction
  // does not change the motion; the drive overcomes it, and applied_torque() is the torque above
  // minus tau_f at the velocity held over the interval:
  //   H*(dq_new - dq_old)/duration + C* + b dq_new + f_c tanh(dq_new / v_s).
  void advance(double duration, const Eigen::VectorXd& command);

  // Changes the drive model from the next advance() on (used by the CAN bus runner, whose drives
  // switch between torque off, CSV and CST). Switching to kVelocityPi from another kind starts its
  // integral at 0. Throws std::invalid_argument for kVelocityPi without pi_kp/pi_ki of size N.
  void set_drive_kind(DriveKind kind);
  [[nodiscard]] DriveKind drive_kind() const { return config_.drive.kind; }

  [[nodiscard]] const PlantState& state() const { return state_; }
  [[nodiscard]] double time() const { return time_; }
  // Joint torques actually applied, averaged over the last advance() (for the ideal velocity
  // drive: the torques that realise the velocity step, from the reduced dynamics).
  [[nodiscard]] const Eigen::VectorXd& applied_torque() const { return applied_torque_; }
  [[nodiscard]] const FloatingBaseDynamics& dynamics() const { return dynamics_; }

 private:
  FloatingBaseDynamics dynamics_;
  PlantConfig config_;
  PlantState state_;
  double time_ = 0.0;
  Eigen::VectorXd applied_torque_;
  Eigen::VectorXd pi_integral_;
  long long step_count_ = 0;  // physics steps taken; time_ = step_count_ * physics_dt

  // Time derivative of the integrated state. The attitude is integrated as quaternion coefficients
  // (Eigen order x, y, z, w) and renormalised after every step.
  struct Derivative {
    Eigen::Vector3d d_position = Eigen::Vector3d::Zero();
    Eigen::Vector4d d_attitude = Eigen::Vector4d::Zero();
    Eigen::Vector3d d_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d d_angular_velocity = Eigen::Vector3d::Zero();
    Eigen::VectorXd d_q;
    Eigen::VectorXd d_dq;
  };
  // RK4 scratch, sized once so that a step does not allocate.
  struct Workspace {
    Derivative k1, k2, k3, k4, sum;
    PlantState stage;
    PlantAcceleration acc;
    Eigen::VectorXd tau, err, raw, tau_sum;
    Eigen::VectorXd tau_joint;  // tau + friction, at the stage being evaluated
  };
  // One RK4 step of state_ by h; `f(x, k)` writes the derivative at state x into k.
  template <typename F>
  void rk4_step(double h, F&& f);
  // One RK4 step of state_ by h under the torques ws_.tau.
  void rk4_torque_step(double h);
  // advance() for each drive kind, over `steps` physics steps (duration, checked by advance()).
  void advance_torque(long long steps, const Eigen::VectorXd& command);
  void advance_velocity_ideal(long long steps, const Eigen::VectorXd& command);
  void advance_velocity_pi(double duration, long long steps, const Eigen::VectorXd& command);
  // out = tau + tau_f(dq) (the friction above; out may not alias dq).
  void add_friction(const Eigen::VectorXd& tau, const Eigen::VectorXd& dq, Eigen::VectorXd& out) const;
  bool friction_ = false;  // a friction vector is not empty
  Workspace ws_;
};

}  // namespace ff::sim
