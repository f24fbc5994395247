#include "fault/fault.hpp"

namespace ff::fault {

namespace {
// Indexed by Fault. The bounds are those the detectors in fault_monitor.hpp implement with the
// default FaultConfig, at T1 = 1 ms.
constexpr std::array<FaultRule, kFaultCount> kRules{{
    {SafetyMode::kDegraded, 3, "1 frame (the frame of the SYNC it belongs to); safe hold after 3 consecutive frames"},
    {SafetyMode::kSafeHold, 0, "3 ms after the sample was taken"},
    {SafetyMode::kSafeHold, 0, "25 ms after the last sample (2.5 navigation periods)"},
    {SafetyMode::kSafeHold, 0, "heartbeat consumer time (300 ms) + 1 frame"},
    {SafetyMode::kSafeHold, 0, "1 frame after the EMCY"},
    {SafetyMode::kSafeHold, 0, "1 frame after the statusword"},
    {SafetyMode::kSafeHold, 0, "1 frame after the statusword"},
    {SafetyMode::kDegraded, 3, "1 frame; safe hold after 3 consecutive frames"},
    {SafetyMode::kSafeHold, 0, "once the position has moved 1 mrad more (or less) than its velocity explains (+ <= 10 ms to the next position sample)"},
    {SafetyMode::kSafeHold, 0, "1 frame"},
    {SafetyMode::kSafeHold, 0, "1 frame"},
    {SafetyMode::kSafeHold, 0, "1 frame"},
    {SafetyMode::kDegraded, 0, "1 frame (the command is clamped to the limit, never wrapped)"},
    {SafetyMode::kDegraded, 0, "1 frame after the controller reports it"},
    {SafetyMode::kDegraded, 0, "1 frame after the controller reports it"},
    {SafetyMode::kSafeHold, 0, "1 frame after the controller reports it"},
    {SafetyMode::kDegraded, 3, "1 frame; safe hold after 3 consecutive frames"},
    {SafetyMode::kSafeHold, 0, "the frame after the run of slips reaches its limit (3)"},
}};


}  // namespace

const char* to_string(Fault f) {
  switch (f) {
    case Fault::kTpdoMissing: return "tpdo_missing";
    case Fault::kMeasurementStale: return "measurement_stale";
    case Fault::kNavigationStale: return "navigation_stale";
    case Fault::kHeartbeatLost: return "heartbeat_lost";
    case Fault::kEmcy: return "emcy";
    case Fault::kDriveFault: return "drive_fault";
    case Fault::kLeftOperation: return "left_operation";
    case Fault::kInvalidMeasurement: return "invalid_measurement";
    case Fault::kEncoderMismatch: return "encoder_mismatch";
    case Fault::kPositionLimit: return "position_limit";
    case Fault::kVelocityLimit: return "velocity_limit";
    case Fault::kTorqueLimit: return "torque_limit";
    case Fault::kCommandSaturated: return "command_saturated";
    case Fault::kBusErrorWarning: return "bus_error_warning";
    case Fault::kBusErrorPassive: return "bus_error_passive";
    case Fault::kBusOff: return "bus_off";
    case Fault::kTxTimeout: return "tx_timeout";
    case Fault::kSlipRun: return "slip_run";
    case Fault::kCount: break;
  }
  return "mode";  // Fault::kCount marks a mode change in the log
}

const char* to_string(SafetyMode m) {
  switch (m) {
    case SafetyMode::kNominal: return "nominal";
    case SafetyMode::kDegraded: return "degraded";
    case SafetyMode::kSafeHold: return "safe_hold";
    case SafetyMode::kDisabled: return "disabled";
  }
  return "unknown";
}

const FaultRule& rule(Fault f) { return kRules[static_cast<std::size_t>(f)]; }

void FaultLog::push(const FaultEvent& e) {
  FaultEvent& slot = ring_[static_cast<std::size_t>(total_ % kCapacity)];
  slot = e;
  slot.sequence = total_;
  ++total_;
  if (e.fault != Fault::kCount) {
    const auto i = static_cast<std::size_t>(e.fault);
    ++counts_[i];
    if (first_frame_[i] == UINT64_MAX) first_frame_[i] = e.frame;
  }
}

const FaultEvent* FaultLog::find(std::uint64_t sequence) const {
  if (sequence >= total_ || total_ - sequence > kCapacity) return nullptr;
  return &ring_[static_cast<std::size_t>(sequence % kCapacity)];
}

void FaultLog::clear() {
  total_ = 0;
  counts_ = {};
  first_frame_ = make_first();
}

void SafetyManager::enter(SafetyMode m, std::uint64_t frame, std::uint64_t time_ns) {
  mode_ = m;
  mode_frame_ = frame;
  mode_time_ns_ = time_ns;
  FaultEvent e;
  e.frame = frame;
  e.time_ns = time_ns;
  e.mode = m;
  log_.push(e);
}

SafetyMode SafetyManager::update(std::uint64_t frame, std::uint64_t time_ns, const FaultSet& faults, bool at_rest) {
  last_frame_ = frame;
  last_time_ns_ = time_ns;
  bool want_degraded = false;
  bool want_hold = false;
  for (int i = 0; i < kFaultCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const std::uint32_t bit = 1u << static_cast<unsigned>(i);
    if ((faults.mask & bit) == 0) {
      persistence_[u] = 0;
      continue;
    }
    ++persistence_[u];
    const FaultRule& r = kRules[u];
    if (r.reaction == SafetyMode::kSafeHold || (r.escalate_frames > 0 && persistence_[u] >= r.escalate_frames))
      want_hold = true;
    else
      want_degraded = true;
    if ((previous_mask_ & bit) == 0) {
      FaultEvent e;
      e.frame = frame;
      e.time_ns = time_ns;
      e.fault = static_cast<Fault>(i);
      e.source = faults.source[u];
      e.value = faults.value[u];
      const bool escalates = want_hold && mode_ != SafetyMode::kSafeHold && mode_ != SafetyMode::kDisabled;
      e.mode = escalates ? SafetyMode::kSafeHold
                         : (mode_ == SafetyMode::kNominal ? SafetyMode::kDegraded : mode_);
      log_.push(e);
    }
  }
  previous_mask_ = faults.mask;

  if (want_hold && (mode_ == SafetyMode::kNominal || mode_ == SafetyMode::kDegraded)) {
    enter(SafetyMode::kSafeHold, frame, time_ns);
    rest_count_ = 0;
  } else if (want_degraded && mode_ == SafetyMode::kNominal) {
    enter(SafetyMode::kDegraded, frame, time_ns);
  }
  if (mode_ == SafetyMode::kSafeHold) {
    rest_count_ = at_rest ? rest_count_ + 1 : 0;
    if (rest_count_ >= config_.rest_frames) {
      action_ = Action::kDisableOperation;
      enter(SafetyMode::kDisabled, frame, time_ns);
    } else if (time_ns - mode_time_ns_ >= config_.safe_hold_timeout_ns) {
      action_ = Action::kQuickStop;
      enter(SafetyMode::kDisabled, frame, time_ns);
    }
  }
  return mode_;
}

bool SafetyManager::acknowledge() {
  if (mode_ != SafetyMode::kDegraded || previous_mask_ != 0) return false;
  enter(SafetyMode::kNominal, last_frame_, last_time_ns_);
  return true;
}

bool SafetyManager::recover() {
  if (mode_ != SafetyMode::kDisabled || previous_mask_ != 0) return false;
  persistence_ = {};
  enter(SafetyMode::kNominal, last_frame_, last_time_ns_);
  return true;
}

}  // namespace ff::fault
