#include "ff/firmware/executive/executive.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "ff/firmware/joint_counts.hpp"

namespace ff::executive {

const char* to_string(ExecutiveStatus s) {
  switch (s) {
    case ExecutiveStatus::kOk: return "ok";
    case ExecutiveStatus::kJointCountMismatch: return "joint count mismatch";
    case ExecutiveStatus::kBadConfig: return "bad configuration";
    case ExecutiveStatus::kMeasurementMissing: return "measurement missing";
    case ExecutiveStatus::kSingularInertia: return "singular reduced inertia";
    case ExecutiveStatus::kWriteFailed: return "command write failed";
    case ExecutiveStatus::kSafeHold: return "safe hold";
    case ExecutiveStatus::kDisabled: return "drives disabled";
  }
  return "unknown";
}

namespace {
// Angle of the rotation that takes a onto b.
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = 0.5 * ((a.transpose() * b).trace() - 1.0);
  return std::acos(c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c));
}

bool positive_definite(const Eigen::Matrix3d& m) {
  const Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (m + m.transpose()));
  return llt.info() == Eigen::Success && (m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * m.cwiseAbs().maxCoeff();
}
}  // namespace

template <int N>
Executive<N>::Executive(const model::Model<N>& model, const ExecutiveConfig& config, const Ports& ports,
                        const fault::FaultConfig<N>& faults)
    : model_(model),
      config_(config),
      ports_(ports),
      law_(config.gains),
      null_space_(config.gains.null_space),
      monitor_(faults),
      safety_(faults.safety) {}

template <int N>
ExecutiveStatus Executive<N>::init() {
  initialised_ = false;
  if (ports_.joints == nullptr || ports_.navigation == nullptr || ports_.clock == nullptr) return ExecutiveStatus::kBadConfig;
  if (ports_.joints->joint_count() != static_cast<std::size_t>(N)) return ExecutiveStatus::kJointCountMismatch;
  const control::TrackingGains& g = config_.gains;
  const bool gains_ok = g.kp > 0.0 && g.ko > 0.0 && positive_definite(g.k_lv) && positive_definite(g.k_av) &&
                        g.alpha_l >= 0.0 && g.alpha_a >= 0.0 && g.beta_l >= 0.0 && g.beta_l <= 1.0 &&
                        g.beta_a >= 0.0 && g.beta_a <= 1.0 && g.task_rows != 0 &&
                        (g.task_rows & ~control::TrackingGains::kAllTaskRows) == 0 &&
                        control::null_space_gains_valid<N>(g.null_space);
  const bool timing_ok = config_.inner_period > 0.0 && config_.minor_frames_per_outer >= 1;
  const bool path_ok = config_.path.duration > 0.0 && std::isfinite(config_.path.displacement.norm()) &&
                       (config_.path.rotation_angle == 0.0 ||
                        std::abs(config_.path.rotation_axis.norm() - 1.0) < 1e-9);
  if (!gains_ok || !timing_ok || !path_ok) return ExecutiveStatus::kBadConfig;
  const fault::FaultConfig<N>& f = monitor_.config();
  const bool faults_ok = f.hold_damping > 0.0 && f.hold_damping <= 0.5 && f.rest_velocity_rad_s > 0.0 &&
                         f.encoder_tolerance_rad > 0.0 && f.slip_run_limit >= 1 && f.safety.rest_frames >= 1 &&
                         (f.command_max.array() > 0.0).all() && (f.position_min.array() < f.position_max.array()).all();
  if (!faults_ok) return ExecutiveStatus::kBadConfig;
  null_space_on_ = control::null_space_active<N>(g.null_space);
  frame_ = 0;
  path_start_frame_ = 0;
  goal_ = PathGoal{};
  goal_.relative = config_.path;
  goal_pending_ = true;
  goal_clock_at_start_ = false;
  trajectory_ = control::StraightLineTrajectory{};
  counters_ = {};
  initialised_ = true;
  return ExecutiveStatus::kOk;
}

template <int N>
void Executive<N>::read_measurements() {
  joint_status_ = ports_.joints->read(std::span<hal::JointMeasurement>(joint_samples_));
  nav_status_ = ports_.navigation->read(nav_sample_);
  if (ports_.link != nullptr) ports_.link->link_health(link_health_);
}

// The null-space term of the gains (null_space.hpp), added to τ_d. It needs H* (computed here if
// the caller has not); without a positive definite H* the projected form is left out.
template <int N>
void Executive<N>::add_null_space_term(bool& have_reduced_inertia, bool& have_factor) {
  if (!have_reduced_inertia) model_.update_reduced_inertia(data_);
  have_reduced_inertia = true;
  if (config_.gains.null_space.form == control::NullSpaceForm::kProjected) {
    if (!null_space_.update_projection(data_, config_.gains.task_rows)) return;
    have_factor = true;
  }
  // e_φ has the form of e_OI: from the base's attitude toward its reference.
  const model::Vector3 attitude_error = control::orientation_error(data_.body_rotation[0], attitude_reference_);
  control::NullSpaceTerms<N> terms;
  tau_d_ += null_space_.compute(data_, dq_, attitude_error, terms);
}

template <int N>
void Executive<N>::outer_step(const model::BaseState& base, bool& have_reduced_inertia, bool& have_factor) {
  model_.update_generalized_jacobian(data_);
  const model::Vector6 twist = model_.end_effector_twist(data_, base.velocity, base.angular_velocity, dq_);
  const double t = static_cast<double>(frame_ - path_start_frame_) * config_.inner_period;
  const control::TrajectorySample target = trajectory_.sample(t);
  control::TrackingTerms terms;
  tau_d_ = law_.compute(data_, twist, target, trajectory_.max_speed(), trajectory_.max_angular_speed(), terms);
  if (null_space_on_) add_null_space_term(have_reduced_inertia, have_factor);
  ++counters_.outer_steps;
  record_.outer_step = true;
  record_.tau_d = tau_d_;
  record_.target_position = target.position;
  record_.position_error = terms.e_p.norm();
  record_.orientation_error = rotation_angle_between(data_.ee_rotation, target.rotation);
  record_.nu_l = terms.nu_l;
  record_.nu_a = terms.nu_a;
}

template <int N>
void Executive<N>::start_path(const PathGoal& goal) {
  goal_ = goal;
  goal_pending_ = true;
  goal_clock_at_start_ = true;
}

template <int N>
void Executive<N>::begin_path() {
  const control::PathSpec spec =
      goal_.absolute ? control::path_between(data_.ee_position, data_.ee_rotation, goal_.position,
                                             goal_.keep_orientation ? nullptr : &goal_.rotation, goal_.duration)
                     : goal_.relative;
  trajectory_.start(data_.ee_position, data_.ee_rotation, spec);
  attitude_reference_ = data_.body_rotation[0];
  if (goal_clock_at_start_) path_start_frame_ = frame_;
  goal_pending_ = false;
}

template <int N>
bool Executive<N>::path_finished() const {
  if (goal_pending_ || !trajectory_.started()) return false;
  return static_cast<double>(frame_ - path_start_frame_) * config_.inner_period >= trajectory_.duration();
}

template <int N>
void Executive<N>::estimate_momentum() {
  // The joint state recorded at the sample's time (bounded search of a fixed ring). A sample older
  // than the ring keeps the previous estimate.
  for (const JointHistory& h : history_) {
    if (h.time_ns != nav_sample_.stamp_ns) continue;
    model::BaseState at_sample;
    at_sample.position = Eigen::Vector3d(nav_sample_.position_m[0], nav_sample_.position_m[1], nav_sample_.position_m[2]);
    at_sample.rotation = Eigen::Quaterniond(nav_sample_.attitude_wxyz[0], nav_sample_.attitude_wxyz[1],
                                            nav_sample_.attitude_wxyz[2], nav_sample_.attitude_wxyz[3])
                             .normalized()
                             .toRotationMatrix();
    const Eigen::Vector3d v(nav_sample_.velocity_m_s[0], nav_sample_.velocity_m_s[1], nav_sample_.velocity_m_s[2]);
    const Eigen::Vector3d w(nav_sample_.angular_velocity_rad_s[0], nav_sample_.angular_velocity_rad_s[1],
                            nav_sample_.angular_velocity_rad_s[2]);
    model_.update_kinematics(sample_data_, at_sample, h.q);
    model_.update_inertia(sample_data_);
    momentum_ = model_.momentum(sample_data_, v, w, h.dq);
    momentum_stamp_ = nav_sample_.stamp_ns;
    have_momentum_ = true;
    return;
  }
}

template <int N>
void Executive<N>::control_step(ExecutiveStatus& status, bool is_outer, bool velocity_mode, bool& send) {
  model::BaseState base;
  base.position = Eigen::Vector3d(nav_sample_.position_m[0], nav_sample_.position_m[1], nav_sample_.position_m[2]);
  const Eigen::Quaterniond att(nav_sample_.attitude_wxyz[0], nav_sample_.attitude_wxyz[1], nav_sample_.attitude_wxyz[2],
                               nav_sample_.attitude_wxyz[3]);
  base.rotation = att.normalized().toRotationMatrix();
  base.velocity = Eigen::Vector3d(nav_sample_.velocity_m_s[0], nav_sample_.velocity_m_s[1], nav_sample_.velocity_m_s[2]);
  base.angular_velocity = Eigen::Vector3d(nav_sample_.angular_velocity_rad_s[0], nav_sample_.angular_velocity_rad_s[1],
                                          nav_sample_.angular_velocity_rad_s[2]);
  // A navigation sample can be older than this frame (over CAN it arrives at 100 Hz, spread over
  // five frames): carry the pose forward to now along the sample's own twist. The base is the
  // heaviest body, so its twist changes little within a sample period.
  const std::uint64_t now = record_.time_ns;
  const bool stale = nav_sample_.stamp_ns < now;
  if (stale) {
    const double age = static_cast<double>(now - nav_sample_.stamp_ns) * 1e-9;
    base.position += age * base.velocity;
    const double turn = base.angular_velocity.norm() * age;
    if (turn > 0.0) base.rotation = Eigen::AngleAxisd(turn, base.angular_velocity.normalized()).toRotationMatrix() * base.rotation;
  }
  history_[history_next_] = JointHistory{now, q_, dq_};
  history_next_ = (history_next_ + 1) % kHistory;
  if (stale && (!have_momentum_ || momentum_stamp_ != nav_sample_.stamp_ns)) estimate_momentum();
  model_.update_kinematics(data_, base, q_);
  if (goal_pending_) begin_path();
  record_.ee_position = data_.ee_position;

  if (is_outer || velocity_mode) {
    model_.update_inertia(data_);
    if (stale && have_momentum_) {
      const model::Vector6 twist = model_.base_twist_from_momentum(data_, momentum_, dq_);
      base.velocity = twist.head<3>();
      base.angular_velocity = twist.tail<3>();
    }
  }
  mark(Phase::kEstimate);
  if (is_outer) outer_frame(base, velocity_mode, status, send);
  if (velocity_mode && inner_loop_.ready()) {
    model_.update_bias(data_, base.velocity, base.angular_velocity, dq_);
    command_ = inner_loop_.command(dq_, data_.c_star, config_.inner_period);
    send = true;
  }
  if (velocity_mode) mark(Phase::kInnerLoop);
}

// The outer law, then its hand-over: τ_d to the drives (torque input) or to the inner loop with
// H*'s factor (velocity input; the null-space term's factor if it computed one).
template <int N>
void Executive<N>::outer_frame(const model::BaseState& base, bool velocity_mode, ExecutiveStatus& status, bool& send) {
  bool have_reduced_inertia = false;
  bool have_factor = false;
  outer_step(base, have_reduced_inertia, have_factor);
  mark(Phase::kOuterLaw);
  if (!velocity_mode) {
    command_ = tau_d_;
    send = true;
    return;
  }
  if (!have_reduced_inertia) model_.update_reduced_inertia(data_);
  const bool factored = have_factor ? inner_loop_.set_outer_step(null_space_.h_factor(), tau_d_)
                                    : inner_loop_.set_outer_step(data_.h_star, tau_d_);
  if (!factored) {
    ++counters_.singular_inertia;
    status = ExecutiveStatus::kSingularInertia;
  }
}

// Safe hold: zero joint velocity (velocity input), or the damping torque τ = −(c/T1)·H*(q)·q̇,
// which slows every joint-space mode alike (q̈ ≈ −(c/T1)·q̇, a time constant of T1/c). H* does not
// depend on the base pose, so the hold needs no navigation; a joint without a usable sample
// counts as at rest (its drive's own protection holds it).
template <int N>
void Executive<N>::hold_command(bool velocity_mode) {
  if (velocity_mode) {
    command_.setZero();
    return;
  }
  model::JointVector<N> dq = dq_;
  for (int i = 0; i < N; ++i)
    if (!monitor_.joint_usable(i)) dq(i) = 0.0;
  const model::BaseState at_origin;
  model_.update_kinematics(data_, at_origin, q_);
  model_.update_inertia(data_);
  model_.update_reduced_inertia(data_);
  command_ = -(monitor_.config().hold_damping / config_.inner_period) * (data_.h_star * dq);
}

// The drive requests the mode machine asked for, retried every frame until the port takes them
// (a bus-off controller cannot send: the drives' own SYNC-loss protection stops them meanwhile).
template <int N>
void Executive<N>::drive_actions() {
  const fault::SafetyManager::Action a = safety_.take_action();
  if (a != fault::SafetyManager::Action::kNone) pending_action_ = a;
  if (pending_action_ == fault::SafetyManager::Action::kNone || ports_.drive_control == nullptr) return;
  const hal::DriveRequest r = pending_action_ == fault::SafetyManager::Action::kQuickStop
                                  ? hal::DriveRequest::kQuickStop
                                  : hal::DriveRequest::kDisableOperation;
  if (ports_.drive_control->request(r) == hal::Status::kOk) {
    ++counters_.drive_requests;
    pending_action_ = fault::SafetyManager::Action::kNone;
  } else {
    ++counters_.drive_request_failures;
  }
}

template <int N>
bool Executive<N>::request_recovery() {
  if (safety_.mode() != fault::SafetyMode::kDisabled || ports_.drive_control == nullptr || recovery_ != Recovery::kNone)
    return false;
  if ((monitor_.faults().mask & ~fault::kResettableFaults) != 0) return false;
  if (ports_.drive_control->request(hal::DriveRequest::kFaultReset) != hal::Status::kOk) return false;
  ++counters_.drive_requests;
  pending_action_ = fault::SafetyManager::Action::kNone;
  recovery_ = Recovery::kFaultResetSent;
  return true;
}

// The frame's measurements through the fault monitor; the joint state the laws use keeps the last
// usable value of a joint whose sample is not.
template <int N>
void Executive<N>::detect_faults() {
  read_measurements();
  fault::MonitorInput in;
  in.joint_status = joint_status_;
  in.nav_status = nav_status_;
  in.now_ns = record_.time_ns;
  in.drives_should_be_enabled = safety_.mode() != fault::SafetyMode::kDisabled || recovery_ == Recovery::kEnableRequested;
  in.link = ports_.link != nullptr ? &link_health_ : nullptr;
  in.slip_run = slip_run_;
  monitor_.evaluate(in, std::span<const hal::JointMeasurement>(joint_samples_), nav_sample_);
  for (int i = 0; i < N; ++i) {
    if (!monitor_.joint_usable(i)) continue;
    const hal::JointMeasurement& m = joint_samples_[static_cast<std::size_t>(i)];
    q_(i) = m.position_rad;
    dq_(i) = m.velocity_rad_s;
  }
  mark(Phase::kRead);
  if (!monitor_.usable()) ++counters_.measurement_missing;
}

// What the mode after this frame's faults commands instead of the law: the safe hold's command,
// or nothing once disabled (zero targets while a recovery walks the drives back, so that a
// re-enabled drive starts from rest).
template <int N>
void Executive<N>::apply_safety_mode(fault::SafetyMode mode, bool velocity_mode, ExecutiveStatus& status, bool& send) {
  if (mode == fault::SafetyMode::kSafeHold) {
    hold_command(velocity_mode);
    if (monitor_.check_command(command_)) ++counters_.commands_clamped;
    send = true;
    status = ExecutiveStatus::kSafeHold;
  } else if (mode == fault::SafetyMode::kDisabled) {
    send = recovery_ != Recovery::kNone;
    if (send) command_.setZero();
    status = ExecutiveStatus::kDisabled;
  }
}

// The operator's recovery, one stage per frame: after the fault reset, the drives' re-enable; once
// they are enabled and nothing is faulty, nominal again, holding the pose the arm has then (a path
// of zero displacement from here).
template <int N>
void Executive<N>::recovery_step() {
  if (recovery_ == Recovery::kFaultResetSent && ports_.drive_control != nullptr &&
      ports_.drive_control->request(hal::DriveRequest::kEnableOperation) == hal::Status::kOk) {
    ++counters_.drive_requests;
    recovery_ = Recovery::kEnableRequested;
  } else if (recovery_ == Recovery::kEnableRequested && monitor_.usable() && monitor_.faults().empty() && safety_.recover()) {
    recovery_ = Recovery::kNone;
    monitor_.reanchor();
    start_path(PathGoal::hold());
    inner_loop_.reset();
    have_momentum_ = false;
  }
}

template <int N>
void Executive<N>::write_command(bool velocity_mode, ExecutiveStatus& status) {
  const hal::CommandMode cmode = velocity_mode ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  if (ports_.joints->write(cmode, std::span<const double>(command_.data(), N)) != hal::Status::kOk) {
    ++counters_.write_failures;
    if (status == ExecutiveStatus::kOk) status = ExecutiveStatus::kWriteFailed;
  }
  mark(Phase::kWrite);
}

template <int N>
ExecutiveStatus Executive<N>::step() {
  if (!initialised_) return ExecutiveStatus::kBadConfig;
  record_.sequence = frame_;
  record_.time_ns = ports_.clock->now_ns();
  record_.outer_step = false;
  ExecutiveStatus status = ExecutiveStatus::kOk;
  const bool is_outer = (frame_ % static_cast<std::uint64_t>(config_.minor_frames_per_outer)) == 0;
  const bool velocity_mode = config_.mode == InputMode::kVelocity;
  if (ports_.phase_observer != nullptr) ports_.phase_observer->frame_begin();

  detect_faults();
  bool send = false;
  const fault::SafetyMode before = safety_.mode();
  if (before == fault::SafetyMode::kNominal || before == fault::SafetyMode::kDegraded) {
    if (monitor_.usable()) {
      control_step(status, is_outer, velocity_mode, send);
    } else {
      // Without a complete, valid measurement no law can run: send nothing this frame and let the
      // drives hold (torque) or keep the last set-point (velocity); the fault monitor escalates if
      // it persists.
      status = ExecutiveStatus::kMeasurementMissing;
    }
    if (send && monitor_.check_command(command_)) ++counters_.commands_clamped;
  }
  const fault::SafetyMode mode = safety_.update(frame_, record_.time_ns, monitor_.faults(), monitor_.at_rest());
  apply_safety_mode(mode, velocity_mode, status, send);
  drive_actions();
  recovery_step();
  if (send) write_command(velocity_mode, status);

  record_.command = command_;
  record_.joint_rate = dq_;
  record_.status = status;
  record_.mode = safety_.mode();
  record_.faults = monitor_.faults().mask;
  ++frame_;
  ++counters_.frames;
  return status;
}

#define FF_INSTANTIATE(N) template class Executive<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::executive
