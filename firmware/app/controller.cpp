#include "ff/firmware/app/controller.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>

#include "ff/firmware/joint_counts.hpp"

namespace ff::app {

const char* to_string(CycleOutcome o) {
  switch (o) {
    case CycleOutcome::kNotOperational: return "not operational";
    case CycleOutcome::kWarmingUp: return "warming up";
    case CycleOutcome::kWarmupFailed: return "warm-up failed";
    case CycleOutcome::kStepped: return "stepped";
  }
  return "unknown";
}

namespace {
// The arm's reach from its first joint: the distances from each joint to the next and from the
// last to Σ_E, added (every joint stretched out in line).
template <int N>
double arm_reach(const model::ModelParams<N>& p) {
  double r = p.end_effector.translation.norm();
  for (int i = 1; i < N; ++i) r += p.joint_placement[static_cast<std::size_t>(i)].translation.norm();
  return r;
}

bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

template <int N>
canopen::MasterConfig master_config(const ControllerConfig<N>& c) {
  canopen::MasterConfig m = c.master;
  m.mode = c.executive.mode == executive::InputMode::kVelocity ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  m.cycle_period_s = c.executive.inner_period;
  return m;
}
}  // namespace

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config, hal::CanPort& bus,
                          executive::PhaseObserver* observer)
    : config_(config),
      model_(params),
      master_(std::in_place, bus, master_config(config)),
      executive_(model_, config_.executive, bus_ports(observer), config_.faults),
      node_port_(config.node.bus == 0 ? &bus : nullptr),
      reach_(arm_reach(params)) {}

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config,
                          std::span<hal::CanPort* const> buses, executive::PhaseObserver* observer)
    : config_(config),
      model_(params),
      master_(std::in_place, buses, master_config(config)),
      executive_(model_, config_.executive, bus_ports(observer), config_.faults),
      node_port_(config.node.bus < buses.size() ? buses[config.node.bus] : nullptr),
      reach_(arm_reach(params)) {}

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config,
                          const executive::Ports& ports)
    : config_(config),
      model_(params),
      executive_(model_, config_.executive,
                 executive::Ports{ports.joints, ports.navigation, ports.clock != nullptr ? ports.clock : &clock_,
                                  ports.drive_control, ports.link, ports.phase_observer},
                 config_.faults),
      reach_(arm_reach(params)),
      // Without a bus nothing has to arrive or warm up: frame 0 is the first cycle.
      running_(true) {}

template <int N>
executive::Ports Controller<N>::bus_ports(executive::PhaseObserver* observer) {
  canopen::CanopenMaster<N>& m = *master_;
  return executive::Ports{&m, &m, &clock_, &m, &m, observer};
}

template <int N>
executive::ExecutiveStatus Controller<N>::init() {
  warmup_cycles_ = 0;
  startup_ticks_ = 0;
  slip_run_ = 0;
  running_ = !master_.has_value();
  queue_ = CommandQueue{};
  command_log_ = CommandLog{};
  command_counters_ = CommandCounters{};
  last_sequence_ = {};
  seen_sequence_ = {};
  submitted_this_cycle_ = 0;
  next_timed_ = 0;
  executive::ExecutiveStatus status = executive_.init();
  // The node: only on a bus (a transport without one has no bus to put it on), on one of the
  // controller's buses, with a valid node-id and rate.
  if (config_.node.node_id != 0 && master_) {
    if (!node_.init(config_.node, node_port_)) status = executive::ExecutiveStatus::kBadConfig;
    master_->set_listener(&node_);
  }
  // The scenario's path is command 0 of the scenario's link: the loader has checked it, and it
  // starts at frame 0 as the executive's first path.
  Command path;
  path.id = CommandId::kGoto;
  path.source = CommandSource::kScenario;
  path.go.frame = GotoFrame::kRelative;
  active_goto_ = path;
  active_ = status == executive::ExecutiveStatus::kOk;
  seen_sequence_[static_cast<std::size_t>(CommandSource::kScenario)] = true;
  if (active_) {
    ++command_counters_.submitted;
    ++command_counters_.accepted;
    log_command(CommandEventKind::kAccepted, path);
    log_command(CommandEventKind::kStarted, path);
  }
  return status;
}

template <int N>
void Controller<N>::startup_tick(std::uint64_t now_ns) {
  if (!master_ || operational() || failed()) return;
  clock_.set(now_ns);
  now_ns_ = now_ns;
  master_->poll(now_ns);
  ++startup_ticks_;
  if (node_.enabled()) {
    submitted_this_cycle_ = 0;  // each tick is a 1 ms cycle of its own for the per-cycle intake
    node_.boot(now_ns);
    node_.tick(now_ns);
    if (operational()) node_.master_operational();
    serve_node();
  }
}

template <int N>
bool Controller<N>::operational() const {
  return !master_ || master_->phase() == canopen::MasterPhase::kOperational;
}

template <int N>
bool Controller<N>::failed() const {
  return master_ && master_->phase() == canopen::MasterPhase::kFailed;
}

template <int N>
void Controller<N>::describe_failure(char* out, std::size_t size) const {
  if (size == 0) return;
  if (failed()) {
    canopen::describe(master_->fault(), out, size);
  } else if (!operational()) {
    (void)std::snprintf(out, size, "start-up did not finish after %llu ms", static_cast<unsigned long long>(startup_ticks_));
  } else if (!running_ && warmup_cycles_ > config_.warmup_cycle_limit) {
    (void)std::snprintf(out, size, "warm-up: the measurements were not complete after %u cycles",
                  static_cast<unsigned>(warmup_cycles_));
  } else {
    out[0] = '\0';
  }
}

template <int N>
void Controller<N>::begin_cycle(std::uint64_t now_ns) {
  clock_.set(now_ns);
  now_ns_ = now_ns;
  submitted_this_cycle_ = 0;
  if (master_ && operational()) {
    master_->begin_cycle(now_ns);
    if (node_.enabled()) node_.begin_cycle(master_->sync_counter(), now_ns);
  }
}

template <int N>
bool Controller<N>::receive() {
  if (!master_) return true;
  master_->poll(now_ns_);
  if (node_.enabled()) serve_node();
  return master_->cycle_complete();
}

template <int N>
void Controller<N>::serve_node() {
  Command c;
  while (node_.next_command(now_ns_, c)) node_.command_result(submit(c), c);
}

template <int N>
void Controller<N>::publish_node() {
  const executive::CycleRecord<N>& r = executive_.last_record();
  NodeSample s;
  s.mode = static_cast<std::uint8_t>(executive_.mode());
  s.faults = r.faults;
  s.queued = static_cast<std::uint8_t>(queue_.size());
  s.active_source = active_ ? static_cast<std::uint8_t>(static_cast<int>(active_goto_.source) + 1) : 0;
  s.active_sequence = active_ ? active_goto_.sequence : 0;
  const model::Data<N>& d = executive_.data();
  const Eigen::Quaterniond q(d.ee_rotation);
  for (int i = 0; i < 3; ++i) s.ee_position[static_cast<std::size_t>(i)] = d.ee_position(i);
  s.ee_quaternion = {q.w(), q.x(), q.y(), q.z()};
  s.position_error = r.position_error;
  s.orientation_error = r.orientation_error;
  node_.publish(s);
}

template <int N>
bool Controller<N>::cycle_complete() const {
  return !master_ || master_->cycle_complete();
}

// The warm-up rule: cycles at rest until every measurement has arrived once (positions come every
// 10th SYNC, the navigation sample over five) and the SYNC counter has come round, so that the
// next cycle, frame 0 of the run, is an outer-law frame (SYNC counter 1) as in a run without a bus.
template <int N>
CycleOutcome Controller<N>::compute() {
  if (!operational()) return CycleOutcome::kNotOperational;
  if (!running_) {
    ++warmup_cycles_;
    running_ = master_->measurements_ready() && master_->sync_counter() == hal::canopen::kSyncCounterOverflow;
    if (!running_ && warmup_cycles_ > config_.warmup_cycle_limit) return CycleOutcome::kWarmupFailed;
    if (node_.enabled()) publish_node();
    return CycleOutcome::kWarmingUp;
  }
  executive_.report_slips(slip_run_);
  feed_timeline();
  dispatch_commands();
  executive_.step();
  track_commands();
  if (node_.enabled()) publish_node();
  return CycleOutcome::kStepped;
}

template <int N>
void Controller<N>::log_command(CommandEventKind kind, const Command& c, Refusal reason) {
  CommandEvent e;
  e.frame = executive_.counters().frames;
  e.kind = kind;
  e.command = c.id;
  e.source = c.source;
  e.command_sequence = c.sequence;
  e.reason = reason;
  command_log_.push(e);
}

template <int N>
CommandResult Controller<N>::submit(const Command& c) {
  ++command_counters_.submitted;
  const auto src = static_cast<std::size_t>(c.source);
  Refusal r = Refusal::kAccepted;
  if (src >= last_sequence_.size()) {
    r = Refusal::kMalformed;
  } else if (++submitted_this_cycle_ > config_.commands.per_cycle) {
    r = Refusal::kFlood;
  } else if (seen_sequence_[src] && c.sequence <= last_sequence_[src]) {
    r = Refusal::kReplayed;
  } else {
    last_sequence_[src] = c.sequence;
    seen_sequence_[src] = true;
    r = check(c);
    if (r == Refusal::kAccepted) r = apply(c);
  }
  if (r == Refusal::kAccepted) {
    ++command_counters_.accepted;
    log_command(CommandEventKind::kAccepted, c);
    carry_out(c);
  } else {
    ++command_counters_.refused[static_cast<std::size_t>(r)];
    log_command(CommandEventKind::kRefused, c, r);
  }
  return CommandResult{r, c.sequence};
}

// What can be refused before anything is done: the command's own arguments, and the mode.
template <int N>
Refusal Controller<N>::check(const Command& c) const {
  const int id = static_cast<int>(c.id);
  if (id < 1 || id > kCommandIdMax) return Refusal::kUnknownCommand;
  const fault::SafetyMode mode = executive_.mode();
  const bool controlled = mode == fault::SafetyMode::kNominal || mode == fault::SafetyMode::kDegraded;
  switch (c.id) {
    case CommandId::kGoto: return check_goto(c.go);
    case CommandId::kHold:
    case CommandId::kStop: return controlled ? Refusal::kAccepted : Refusal::kWrongMode;
    case CommandId::kAcknowledge: return mode == fault::SafetyMode::kDegraded ? Refusal::kAccepted : Refusal::kWrongMode;
    case CommandId::kRecover:
      if (!executive_.has_drive_control()) return Refusal::kNoDriveControl;
      return mode == fault::SafetyMode::kDisabled && !executive_.recovering() ? Refusal::kAccepted : Refusal::kWrongMode;
    case CommandId::kAbort: return Refusal::kAccepted;
    case CommandId::kNone: break;
  }
  return Refusal::kUnknownCommand;
}

template <int N>
void Controller<N>::planned_start(Eigen::Vector3d& p, Eigen::Matrix3d& r) const {
  if (!queue_.empty()) {
    p = plan_position_;
    r = plan_rotation_;
  } else if (!executive_.path_pending() && executive_.trajectory().started()) {
    const control::TrajectorySample end = executive_.trajectory().sample(executive_.trajectory().duration());
    p = end.position;
    r = end.rotation;
  } else {
    p = executive_.data().ee_position;
    r = executive_.data().ee_rotation;
  }
}

// A goto: its arguments, then against the arm. The workspace bound is the reach from the first
// joint where it is now; the joint rates the quintic's peak twist needs are estimated at the
// current configuration by damped least squares, q̇ = J*ᵀ(J* J*ᵀ + λ²E)⁻¹ ẋ (finite through a
// singularity, where the transpose law still moves the arm), and a target that moves Σ_E along a
// direction no joint moves it in (a zero row of J*, as out of the plane of a planar arm) is out of
// the workspace.
template <int N>
Refusal Controller<N>::check_goto(const GotoArgs& g) const {
  if (!finite_all(g.position.data(), 3) || !finite_all(g.orientation_wxyz.data(), 4) ||
      !finite_all(g.rotation_axis.data(), 3) || !std::isfinite(g.rotation_angle) || !std::isfinite(g.duration_s))
    return Refusal::kNotFinite;
  const bool absolute = g.frame == GotoFrame::kAbsolute;
  if (!absolute && g.frame != GotoFrame::kRelative) return Refusal::kMalformed;
  if (!(g.duration_s > 0.0) || g.duration_s > config_.commands.max_duration_s) return Refusal::kMalformed;
  const Eigen::Quaterniond q(g.orientation_wxyz[0], g.orientation_wxyz[1], g.orientation_wxyz[2], g.orientation_wxyz[3]);
  const Eigen::Vector3d axis(g.rotation_axis[0], g.rotation_axis[1], g.rotation_axis[2]);
  if (absolute && !g.keep_orientation && std::abs(q.norm() - 1.0) > config_.commands.quaternion_tolerance)
    return Refusal::kMalformed;
  if (!absolute && !g.keep_orientation && std::abs(axis.norm() - 1.0) > config_.commands.quaternion_tolerance)
    return Refusal::kMalformed;
  if (executive_.mode() != fault::SafetyMode::kNominal) return Refusal::kWrongMode;
  if (executive_.counters().outer_steps == 0) return Refusal::kNotRunning;
  if (queue_.size() == CommandQueue::kCapacity) return Refusal::kQueueFull;

  Eigen::Vector3d p0;
  Eigen::Matrix3d r0;
  planned_start(p0, r0);
  const Eigen::Vector3d pos(g.position[0], g.position[1], g.position[2]);
  const Eigen::Vector3d target = absolute ? pos : Eigen::Vector3d(p0 + pos);
  Eigen::Matrix3d target_rotation = r0;
  if (!g.keep_orientation)
    target_rotation = absolute ? q.normalized().toRotationMatrix()
                               : Eigen::Matrix3d(Eigen::AngleAxisd(g.rotation_angle, axis) * r0);
  const model::Data<N>& d = executive_.data();
  if ((target - d.body_origin[1]).norm() > config_.commands.reach_margin * reach_) return Refusal::kOutOfWorkspace;

  const control::PathSpec spec = control::path_between(p0, r0, target, &target_rotation, g.duration_s);
  model::Vector6 peak;
  const double scale = 1.875 / g.duration_s;  // the quintic's peak ds/dt
  peak.head<3>() = scale * spec.displacement;
  peak.tail<3>() = (scale * spec.rotation_angle) * spec.rotation_axis;
  for (int row = 0; row < 6; ++row)
    if (d.j_star.row(row).norm() < 1e-12 && std::abs(peak(row)) > 1e-9) return Refusal::kOutOfWorkspace;
  const double lambda = config_.commands.dls_damping;
  const model::Matrix6 jjt = d.j_star * d.j_star.transpose() + (lambda * lambda) * model::Matrix6::Identity();
  const model::JointVector<N> rates = d.j_star.transpose() * jjt.ldlt().solve(peak);
  const fault::FaultConfig<N>& f = config_.faults;
  const bool velocity_input = config_.executive.mode == executive::InputMode::kVelocity;
  for (int i = 0; i < N; ++i) {
    const double limit = velocity_input ? std::min(f.velocity_max(i), f.command_max(i)) : f.velocity_max(i);
    if (std::abs(rates(i)) > limit) return Refusal::kOverDriveLimits;
  }
  return Refusal::kAccepted;
}

// A checked command's effect: a goto is queued (its target becomes the next one's start); the
// others act on the executive, which carries them out from its next step.
template <int N>
Refusal Controller<N>::apply(const Command& c) {
  switch (c.id) {
    case CommandId::kGoto: {
      Eigen::Vector3d p0;
      Eigen::Matrix3d r0;
      planned_start(p0, r0);
      const GotoArgs& g = c.go;
      const Eigen::Vector3d pos(g.position[0], g.position[1], g.position[2]);
      plan_position_ = g.frame == GotoFrame::kAbsolute ? pos : Eigen::Vector3d(p0 + pos);
      plan_rotation_ = r0;
      if (!g.keep_orientation) {
        const Eigen::Vector3d axis(g.rotation_axis[0], g.rotation_axis[1], g.rotation_axis[2]);
        plan_rotation_ = g.frame == GotoFrame::kAbsolute
                             ? Eigen::Quaterniond(g.orientation_wxyz[0], g.orientation_wxyz[1], g.orientation_wxyz[2],
                                                  g.orientation_wxyz[3])
                                   .normalized()
                                   .toRotationMatrix()
                             : Eigen::Matrix3d(Eigen::AngleAxisd(g.rotation_angle, axis) * r0);
      }
      return queue_.push(c) ? Refusal::kAccepted : Refusal::kQueueFull;
    }
    case CommandId::kHold: return Refusal::kAccepted;  // carried out once logged (carry_out)
    case CommandId::kStop: return executive_.request_stop() ? Refusal::kAccepted : Refusal::kWrongMode;
    case CommandId::kAcknowledge: return executive_.acknowledge() ? Refusal::kAccepted : Refusal::kFaultPresent;
    case CommandId::kRecover: return executive_.request_recovery() ? Refusal::kAccepted : Refusal::kFaultPresent;
    case CommandId::kAbort: return Refusal::kAccepted;  // carried out once logged (carry_out)
    case CommandId::kNone: break;
  }
  return Refusal::kUnknownCommand;
}

// What an accepted hold or abort does at once, logged after its acceptance: the queue's gotos
// dropped, the current goto cut short and the hold started (hold).
template <int N>
void Controller<N>::carry_out(const Command& c) {
  if (c.id != CommandId::kHold && c.id != CommandId::kAbort) return;
  drop_queue();
  if (c.id == CommandId::kAbort) return;
  if (active_) log_command(CommandEventKind::kInterrupted, active_goto_);
  active_ = false;
  executive_.start_path(executive::PathGoal::hold());
  log_command(CommandEventKind::kStarted, c);
}

template <int N>
void Controller<N>::drop_queue() {
  for (; !queue_.empty(); queue_.pop()) {
    log_command(CommandEventKind::kDropped, queue_.front());
    ++command_counters_.dropped;
  }
}

// Before a step: the timeline's commands that are due, within what is left of this cycle's intake
// (the rest wait for the next cycle).
template <int N>
void Controller<N>::feed_timeline() {
  if (executive_.counters().outer_steps == 0) return;
  const std::uint64_t frame = executive_.counters().frames;
  for (; next_timed_ < timeline_.size() && submitted_this_cycle_ < config_.commands.per_cycle; ++next_timed_) {
    if (timeline_[next_timed_].frame > frame) return;
    (void)submit(timeline_[next_timed_].command);
  }
}

// Before a step: the next queued goto starts once the path before it has ended, in nominal mode.
template <int N>
void Controller<N>::dispatch_commands() {
  if (queue_.empty() || executive_.mode() != fault::SafetyMode::kNominal) return;
  if (executive_.path_pending() || (active_ && !executive_.path_finished())) return;
  if (active_ && executive_.path_finished()) {
    ++command_counters_.completed;
    log_command(CommandEventKind::kCompleted, active_goto_);
  }
  const Command& c = queue_.front();
  const GotoArgs& g = c.go;
  executive::PathGoal goal;
  goal.absolute = g.frame == GotoFrame::kAbsolute;
  goal.duration = g.duration_s;
  goal.keep_orientation = g.keep_orientation;
  if (goal.absolute) {
    goal.position = Eigen::Vector3d(g.position[0], g.position[1], g.position[2]);
    goal.rotation = Eigen::Quaterniond(g.orientation_wxyz[0], g.orientation_wxyz[1], g.orientation_wxyz[2],
                                       g.orientation_wxyz[3])
                        .normalized()
                        .toRotationMatrix();
  } else {
    goal.relative.displacement = Eigen::Vector3d(g.position[0], g.position[1], g.position[2]);
    goal.relative.duration = g.duration_s;
    goal.relative.rotation_angle = g.keep_orientation ? 0.0 : g.rotation_angle;
    goal.relative.rotation_axis = Eigen::Vector3d(g.rotation_axis[0], g.rotation_axis[1], g.rotation_axis[2]);
  }
  executive_.start_path(goal);
  active_goto_ = c;
  active_ = true;
  queue_.pop();
  log_command(CommandEventKind::kStarted, active_goto_);
}

// After a step: a goto that has reached its end is completed; a safe hold or disabled drops the
// queue and cuts the current goto short (after recovery the arm holds its pose).
template <int N>
void Controller<N>::track_commands() {
  const fault::SafetyMode mode = executive_.mode();
  if (mode == fault::SafetyMode::kSafeHold || mode == fault::SafetyMode::kDisabled) {
    drop_queue();
    if (active_) log_command(CommandEventKind::kInterrupted, active_goto_);
    active_ = false;
    return;
  }
  if (active_ && queue_.empty() && executive_.path_finished()) {
    ++command_counters_.completed;
    log_command(CommandEventKind::kCompleted, active_goto_);
    active_ = false;
  }
}

template <int N>
bool Controller<N>::stop() {
  return !master_ || master_->stop_nodes();
}

template <int N>
void Controller<N>::telemetry(ground::Telemetry& out) const {
  static_assert(N <= ground::Telemetry::kMaxJoints);
  const executive::CycleRecord<N>& r = executive_.last_record();
  out.frame = r.sequence;
  out.time = static_cast<double>(r.sequence) * config_.executive.inner_period;
  out.mode = static_cast<std::uint8_t>(r.mode);
  out.faults = r.faults;
  out.status = static_cast<std::uint8_t>(r.status);
  out.command_active = static_cast<std::int32_t>(active_command());
  out.commands_queued = static_cast<std::uint8_t>(queue_.size());
  for (int i = 0; i < 3; ++i) {
    out.ee_position[static_cast<std::size_t>(i)] = r.ee_position(i);
    out.target_position[static_cast<std::size_t>(i)] = r.target_position(i);
  }
  out.position_error = r.position_error;
  out.orientation_error = r.orientation_error;
  out.joints = N;
  for (int i = 0; i < N; ++i) {
    const auto u = static_cast<std::size_t>(i);
    out.joint_rate[u] = r.joint_rate(i);
    out.joint_rate_limit[u] = config_.faults.velocity_max(i);
    out.joint_command[u] = r.command(i);
  }
  out.bus_load = std::numeric_limits<double>::quiet_NaN();
}

#define FF_INSTANTIATE(N) template class Controller<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::app
