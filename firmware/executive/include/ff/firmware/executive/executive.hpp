#pragma once
// The cyclic executive: a 1 kHz minor frame, with the 100 Hz outer law (Eq. (2)) on every n-th.
//
// Torque input: τ_d is sent once per outer period and held by the drives.
// Velocity input: every minor frame runs the inner loop (Eq. (5)) and sends q̇_d.
// The executive owns its workspace (allocated with the object, never after) and reaches the world
// only through the hal/ interfaces; the caller (a real-time runtime, or a lockstep simulator) calls
// step() once per minor frame.
#include <array>
#include <cstdint>

#include "ff/firmware/control/null_space.hpp"
#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/control/trajectory.hpp"
#include "ff/firmware/control/velocity_inner_loop.hpp"
#include "ff/firmware/executive/phase_observer.hpp"
#include "ff/firmware/fault/fault.hpp"
#include "ff/firmware/fault/fault_monitor.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/clock.hpp"
#include "ff/hal/drive_control.hpp"
#include "ff/hal/joint_io.hpp"
#include "ff/hal/link_health.hpp"
#include "ff/hal/navigation.hpp"

namespace ff::executive {

enum class InputMode : std::uint8_t { kTorque, kVelocity };

struct ExecutiveConfig {
  InputMode mode = InputMode::kTorque;
  double inner_period = 0.001;    // T1, s: the minor frame
  int minor_frames_per_outer = 10;  // n = T / T1
  control::TrackingGains gains;
  control::PathSpec path;
};

// A path for the executive to start at its next control step, from where Σ_E is then: relative (a
// displacement and a turn about a fixed axis, as a scenario's `path:`) or to a target pose.
struct PathGoal {
  bool absolute = false;
  control::PathSpec relative{};                             // !absolute
  Eigen::Vector3d position = Eigen::Vector3d::Zero();       // absolute: p_E target in Σ_I, m
  bool keep_orientation = true;                             // absolute: keep the orientation Σ_E has
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   // absolute, !keep_orientation: Σ_E to Σ_I
  double duration = 1.0;                                    // absolute: t_f, s

  // A path of zero displacement and no turn: hold the pose Σ_E has when it starts.
  static PathGoal hold() {
    PathGoal g;
    g.relative.displacement.setZero();
    g.relative.rotation_angle = 0.0;
    return g;
  }
};

// Everything the executive reaches the world through; none of it owned, all of it must outlive the
// executive. joints, navigation and clock are required; the others are optional (null):
//   drive_control  fault protection's requests to the drives (none: a port without drives to
//                  switch, such as the in-process lockstep port);
//   link           the link's health for the fault monitor (none: nothing to report);
//   phase_observer a per-phase timing hook (none: one null test per phase).
struct Ports {
  hal::JointIo* joints = nullptr;
  hal::Navigation* navigation = nullptr;
  const hal::Clock* clock = nullptr;
  hal::DriveControl* drive_control = nullptr;
  const hal::LinkMonitor* link = nullptr;
  PhaseObserver* phase_observer = nullptr;
};

enum class ExecutiveStatus : std::uint8_t {
  kOk = 0,
  kJointCountMismatch,   // the joint I/O port serves a different number of joints than N
  kBadConfig,            // a period, ratio or gain out of range
  kMeasurementMissing,   // a HAL read failed or a sample is not healthy: no command this frame
  kSingularInertia,      // H* not positive definite (cannot happen for a physical model)
  kWriteFailed,          // the joint I/O port refused the command
  kSafeHold,             // fault protection holds the arm (zero velocity, or damping torque)
  kDisabled,             // fault protection has disabled the drives: nothing is commanded
};

[[nodiscard]] const char* to_string(ExecutiveStatus s);

// One record per minor frame. `sequence` increments by one per frame, so a reader can prove that no
// frame's record is missing.
template <int N>
struct CycleRecord {
  std::uint64_t sequence = 0;
  std::uint64_t time_ns = 0;          // clock at the start of the frame
  bool outer_step = false;
  ExecutiveStatus status = ExecutiveStatus::kOk;
  model::JointVector<N> command = model::JointVector<N>::Zero();  // what was sent (N·m or rad/s)
  model::JointVector<N> tau_d = model::JointVector<N>::Zero();    // the law's output at the last outer step
  model::JointVector<N> joint_rate = model::JointVector<N>::Zero();  // q̇ the frame used (last usable)
  model::Vector3 ee_position = model::Vector3::Zero();            // p_E, firmware's estimate
  model::Vector3 target_position = model::Vector3::Zero();        // p_T at the last outer step
  double position_error = 0.0;     // ‖e_PI‖ at the last outer step, m
  double orientation_error = 0.0;  // angle between Σ_E and Σ_T at the last outer step, rad
  double nu_l = 0.0, nu_a = 0.0;
  fault::SafetyMode mode = fault::SafetyMode::kNominal;  // after this frame's faults
  std::uint32_t faults = 0;                              // fault::FaultSet mask of this frame
};

struct ExecutiveCounters {
  std::uint64_t frames = 0;
  std::uint64_t outer_steps = 0;
  std::uint64_t measurement_missing = 0;
  std::uint64_t write_failures = 0;
  std::uint64_t singular_inertia = 0;
  std::uint64_t commands_clamped = 0;      // frames whose command was saturated to the drive limit
  std::uint64_t drive_requests = 0;        // requests sent to the drives (disable, quick stop, reset)
  std::uint64_t drive_request_failures = 0;  // refused by the port (retried every frame)
};

template <int N>
class Executive {
 public:
  Executive(const model::Model<N>& model, const ExecutiveConfig& config, const Ports& ports,
            const fault::FaultConfig<N>& faults = fault::FaultConfig<N>{});

  // Checks the configuration and the ports (kBadConfig if a required port is missing); call once
  // before the first step().
  [[nodiscard]] ExecutiveStatus init();
  // One minor frame: read, fault detection, (outer law), (inner loop), write.
  ExecutiveStatus step();

  // The runtime's count of consecutive cycle slips before this frame (0 after an on-time cycle).
  void report_slips(int consecutive) { slip_run_ = consecutive; }
  // Operator commands; never automatic. acknowledge(): degraded → nominal, if no fault is present.
  bool acknowledge() { return safety_.acknowledge(); }
  // From disabled: fault reset, then re-enable the drives; once every drive is back in Operation
  // enabled with a usable measurement and no fault, the mode is nominal again and the arm holds
  // the pose it has then (the path is not resumed). False if not disabled, if a fault other than
  // a drive's own (EMCY, fault bit, not operational) is present, or without drive control.
  bool request_recovery();
  [[nodiscard]] bool recovering() const { return recovery_ != Recovery::kNone; }
  [[nodiscard]] bool has_drive_control() const { return ports_.drive_control != nullptr; }
  // A commanded stop: safe hold from the next frame, then disabled (SafetyManager::request_stop).
  bool request_stop() { return safety_.request_stop(); }

  // The path to follow from the next control step on, from where Σ_E is then (the path that is
  // being followed ends there). The scenario's path is the first, started by init(); its clock
  // counts from frame 0, every later path's from the frame it starts.
  void start_path(const PathGoal& goal);
  // True while a path given to start_path() waits for its first control step.
  [[nodiscard]] bool path_pending() const { return goal_pending_; }
  // The current path has reached its end (t ≥ t_f): Σ_E's target is its final pose.
  [[nodiscard]] bool path_finished() const;

  [[nodiscard]] fault::SafetyMode mode() const { return safety_.mode(); }
  [[nodiscard]] const fault::FaultLog& fault_log() const { return safety_.log(); }
  [[nodiscard]] const fault::FaultMonitor<N>& monitor() const { return monitor_; }

  [[nodiscard]] const CycleRecord<N>& last_record() const { return record_; }
  [[nodiscard]] const ExecutiveCounters& counters() const { return counters_; }
  [[nodiscard]] const control::StraightLineTrajectory& trajectory() const { return trajectory_; }
  [[nodiscard]] const model::Data<N>& data() const { return data_; }

 private:
  void read_measurements();
  void detect_faults();
  void apply_safety_mode(fault::SafetyMode mode, bool velocity_mode, ExecutiveStatus& status, bool& send);
  void recovery_step();
  void write_command(bool velocity_mode, ExecutiveStatus& status);
  void control_step(ExecutiveStatus& status, bool is_outer, bool velocity_mode, bool& send);
  void outer_frame(const model::BaseState& base, bool velocity_mode, ExecutiveStatus& status, bool& send);
  void hold_command(bool velocity_mode);
  void drive_actions();
  // have_reduced_inertia: H* is computed; have_factor: and the null-space term factored it.
  void outer_step(const model::BaseState& base, bool& have_reduced_inertia, bool& have_factor);
  void add_null_space_term(bool& have_reduced_inertia, bool& have_factor);
  void begin_path();
  void estimate_momentum();
  void mark(Phase p) {
    if (ports_.phase_observer != nullptr) ports_.phase_observer->phase_end(p);
  }

  const model::Model<N>& model_;
  ExecutiveConfig config_;
  Ports ports_;

  model::Data<N> data_;
  control::TrackingLaw<N> law_;
  control::NullSpaceTerm<N> null_space_;
  bool null_space_on_ = false;  // the gains put a null-space term into τ_d
  // The base attitude the reaction null space keeps: the base's at the start of the current path.
  model::Matrix3 attitude_reference_ = model::Matrix3::Identity();
  control::VelocityInnerLoop<N> inner_loop_;
  control::StraightLineTrajectory trajectory_;
  PathGoal goal_{};  // the path the next control step starts

  std::array<hal::JointMeasurement, N> joint_samples_{};
  hal::BaseNavState nav_sample_{};
  model::JointVector<N> q_ = model::JointVector<N>::Zero();
  model::JointVector<N> dq_ = model::JointVector<N>::Zero();
  model::JointVector<N> tau_d_ = model::JointVector<N>::Zero();
  model::JointVector<N> command_ = model::JointVector<N>::Zero();

  // Base state between navigation samples. With no external force the momentum is constant: it is
  // estimated once per sample, from the sample's base twist and the joint state recorded at the
  // sample's own time; every frame then takes the base twist it implies for the current joint
  // rates (Model::base_twist_from_momentum), instead of the sample's twist, which is up to a
  // sample period old.
  struct JointHistory {
    std::uint64_t time_ns = 0;
    model::JointVector<N> q = model::JointVector<N>::Zero();
    model::JointVector<N> dq = model::JointVector<N>::Zero();
  };
  static constexpr std::size_t kHistory = 32;  // frames: more than a navigation sample's age
  std::array<JointHistory, kHistory> history_{};
  std::size_t history_next_ = 0;
  model::Data<N> sample_data_;  // workspace for the model at the sample's time
  model::MomentumState momentum_{};
  std::uint64_t momentum_stamp_ = 0;
  bool have_momentum_ = false;

  fault::FaultMonitor<N> monitor_;
  fault::SafetyManager safety_;
  hal::LinkHealth link_health_{};
  std::uint64_t path_start_frame_ = 0;  // frame at which the trajectory's time is 0

  CycleRecord<N> record_{};
  ExecutiveCounters counters_{};
  std::uint64_t frame_ = 0;
  int slip_run_ = 0;
  hal::Status joint_status_ = hal::Status::kNotReady;
  hal::Status nav_status_ = hal::Status::kNotReady;
  fault::SafetyManager::Action pending_action_ = fault::SafetyManager::Action::kNone;
  // The operator's recovery from disabled: fault reset sent, then the drives' re-enable requested,
  // then back to nominal once every drive is enabled and nothing is faulty.
  enum class Recovery : std::uint8_t { kNone, kFaultResetSent, kEnableRequested };
  Recovery recovery_ = Recovery::kNone;
  bool initialised_ = false;
  bool goal_pending_ = false;
  bool goal_clock_at_start_ = false;  // goal_'s time counts from the frame it starts (else: kept)
};

}  // namespace ff::executive
