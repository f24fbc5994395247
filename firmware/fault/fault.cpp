#include "ff/firmware/fault/fault.hpp"

namespace ff::fault {

namespace {
// What each fault does when it is detected, from FF_FAULTS, indexed by Fault.
struct FaultRule {
  SafetyMode reaction;  // kDegraded or kSafeHold
  int escalate_frames;  // kDegraded faults: present this many consecutive frames → kSafeHold (0: never)
};
constexpr std::array<FaultRule, kFaultCount> kRules{{
#define FF_FAULT_RULE(id, name, reaction, escalate_frames, reset_clears) {SafetyMode::reaction, escalate_frames},
    FF_FAULTS(FF_FAULT_RULE)
#undef FF_FAULT_RULE
}};
}  // namespace

const char* to_string(Fault f) {
  switch (f) {
#define FF_FAULT_NAME(id, name, reaction, escalate_frames, reset_clears) \
  case Fault::id: return name;
    FF_FAULTS(FF_FAULT_NAME)
#undef FF_FAULT_NAME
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

void FaultLog::push(const FaultEvent& e) {
  FaultEvent& slot = ring_[static_cast<std::size_t>(total_ % kCapacity)];
  slot = e;
  slot.sequence = total_;
  ++total_;
  if (e.fault != Fault::kCount) {
    ++counts_[static_cast<std::size_t>(e.fault)];
  }
}

const FaultEvent* FaultLog::find(std::uint64_t sequence) const {
  if (sequence >= total_ || total_ - sequence > kCapacity) return nullptr;
  return &ring_[static_cast<std::size_t>(sequence % kCapacity)];
}

void SafetyManager::enter(SafetyMode m, std::uint64_t frame, std::uint64_t time_ns) {
  mode_ = m;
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
  want_hold = want_hold || stop_requested_;
  stop_requested_ = false;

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

bool SafetyManager::request_stop() {
  if (mode_ != SafetyMode::kNominal && mode_ != SafetyMode::kDegraded) return false;
  stop_requested_ = true;
  return true;
}

bool SafetyManager::recover() {
  if (mode_ != SafetyMode::kDisabled || previous_mask_ != 0) return false;
  persistence_ = {};
  enter(SafetyMode::kNominal, last_frame_, last_time_ns_);
  return true;
}

}  // namespace ff::fault
