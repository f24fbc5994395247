#include "ff/sim/faults/fault_spec.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace ff::sim {
namespace {

constexpr std::array<std::pair<FaultType, const char*>, 15> kNames{{
    {FaultType::kDropFrames, "drop_frames"},
    {FaultType::kDelayFrames, "delay_frames"},
    {FaultType::kReorderFrames, "reorder_frames"},
    {FaultType::kCorruptPayload, "corrupt_payload"},
    {FaultType::kBabblingNode, "babbling_node"},
    {FaultType::kStuckEncoder, "stuck_encoder"},
    {FaultType::kDriveFault, "drive_fault"},
    {FaultType::kLeaveOperation, "leave_operation"},
    {FaultType::kNodeDeath, "node_death"},
    {FaultType::kNavDropout, "nav_dropout"},
    {FaultType::kNavNan, "nav_nan"},
    {FaultType::kBusErrorWarning, "bus_error_warning"},
    {FaultType::kBusErrorPassive, "bus_error_passive"},
    {FaultType::kBusOff, "bus_off"},
    {FaultType::kTxTimeout, "tx_timeout"},
}};

}  // namespace

const char* fault_type_list() {
  return "drop_frames, delay_frames, reorder_frames, corrupt_payload, babbling_node, stuck_encoder, drive_fault, "
         "leave_operation, node_death, nav_dropout, nav_nan, bus_error_warning, bus_error_passive, bus_off, tx_timeout";
}

const char* to_string(FaultTarget t) {
  switch (t) {
    case FaultTarget::kJoint: return "joint";
    case FaultTarget::kNavigation: return "navigation";
    case FaultTarget::kFirmware: return "firmware";
  }
  return "unknown";
}

const char* to_string(FaultType t) {
  for (const auto& [type, name] : kNames)
    if (type == t) return name;
  return "unknown";
}

bool parse_fault_type(const std::string& text, FaultType& out) {
  for (const auto& [type, name] : kNames) {
    if (text == name) {
      out = type;
      return true;
    }
  }
  return false;
}

bool validate_fault(const FaultSpec& f, std::string& key, std::string& problem) {
  const auto bad = [&](const char* k, const char* p) {
    key = k;
    problem = p;
    return false;
  };
  if (!fault_target_allowed(f.type, f.target)) {
    if (is_controller_fault(f.type)) return bad("node", "a controller fault must name node 'firmware'");
    if (f.type == FaultType::kNavDropout || f.type == FaultType::kNavNan) return bad("node", "must be 'navigation'");
    if (is_frame_fault(f.type) || f.type == FaultType::kNodeDeath)
      return bad("node", "must be a joint (joint1..jointN) or 'navigation'");
    return bad("node", "must be a joint (joint1..jointN)");
  }
  if (f.target == FaultTarget::kJoint && f.joint < 0) return bad("node", "joint index must be >= 0");
  if (!std::isfinite(f.at_s) || f.at_s < 0.0) return bad("at", "must be >= 0 s");
  if (!std::isfinite(f.duration_s) || f.duration_s < 0.0) return bad("duration", "must be >= 0 s (0: to the end of the run)");
  switch (f.type) {
    case FaultType::kDropFrames:
      if (!(f.rate >= 0.0 && f.rate <= 1.0)) return bad("rate", "must be in [0, 1]");
      if (f.burst < 0) return bad("burst", "must be >= 0 (0: use rate)");
      break;
    case FaultType::kCorruptPayload:
      if (!(f.rate >= 0.0 && f.rate <= 1.0)) return bad("rate", "must be in [0, 1]");
      if (f.mask == 0) return bad("mask", "must be != 0 (it is XORed into a payload byte)");
      break;
    case FaultType::kDelayFrames:
      if (f.delay_cycles < 1 || f.delay_cycles > 1000) return bad("delay_cycles", "must be in [1, 1000]");
      break;
    case FaultType::kBabblingNode:
      if (f.can_id > 0x7FFu) return bad("can_id", "must be an 11-bit identifier (<= 0x7FF)");
      if (f.frames_per_cycle < 1 || f.frames_per_cycle > 32) return bad("frames_per_cycle", "must be in [1, 32]");
      break;
    case FaultType::kDriveFault:
      if (f.emcy_code == 0) return bad("emcy_code", "must be != 0 (0x0000 is 'error reset')");
      break;
    default:
      break;
  }
  return true;
}

}  // namespace ff::sim
