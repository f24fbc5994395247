#pragma once
// A fault the simulator injects, on a schedule given in the scenario YAML (`faults:`), so that the
// firmware's fault protection can be tested against the faults it must detect.
//
// Times are relative to the start of the run (the executive's frame 0), so a schedule means the
// same thing on the in-process virtual bus and over vcan. Host code (sim/ and tools/).
#include <cstdint>
#include <string>

namespace ff::sim {

enum class FaultType : std::uint8_t {
  // ---- on the frames a node sends (a CanPort decorator on the node's side) ----
  kDropFrames,      // frames the node sends are lost: each with probability `rate`, or, with
                    // `burst` > 0, the first `burst` frames from `at` (then the fault ends)
  kDelayFrames,     // each frame reaches the bus `delay_cycles` SYNC cycles late
  kReorderFrames,   // the frames the node sends after one SYNC go out in reverse order
  kCorruptPayload,  // each frame, with probability `rate`, has one payload byte XORed with `mask`
  kBabblingNode,    // the node also floods the bus: `frames_per_cycle` frames of `can_id` per SYNC
  // ---- in the drive emulator ----
  kStuckEncoder,    // the drive reports the position it had at `at` from then on (the joint moves on)
  kDriveFault,      // the drive faults: EMCY `emcy_code`, Fault reaction active → Fault (it brakes)
  kLeaveOperation,  // the drive leaves Operation enabled for Switch on disabled, without a fault bit
  kNodeDeath,       // the node stops sending anything (no PDO, no heartbeat, no EMCY); its brake holds
  // ---- in the navigation node ----
  kNavDropout,      // the navigation node sends nothing
  kNavNan,          // the navigation solution becomes NaN (the node sends what its encoder makes of it)
  // ---- on the firmware's CAN controller (the in-process virtual bus only) ----
  kBusErrorWarning,  // the controller reports error-warning
  kBusErrorPassive,  // ... error-passive
  kBusOff,           // ... bus-off: it sends nothing
  kTxTimeout,        // every frame the firmware sends times out (counted as a TX timeout, not sent)
};

// What a fault acts on.
enum class FaultTarget : std::uint8_t { kJoint, kNavigation, kFirmware };

struct FaultSpec {
  FaultType type = FaultType::kDropFrames;
  FaultTarget target = FaultTarget::kJoint;
  int joint = 0;             // 0-based joint index, for FaultTarget::kJoint
  double at_s = 0.0;         // start, s after frame 0 of the run
  double duration_s = 0.0;   // s; 0: to the end of the run
  double rate = 1.0;         // probability per frame in [0, 1] (drop, corrupt)
  int burst = 0;             // frames (drop); 0: use `rate` for the whole duration
  int delay_cycles = 1;      // (delay) >= 1
  std::uint8_t mask = 0x10;  // (corrupt) XORed into the chosen byte, != 0
  std::uint32_t can_id = 0x001;  // (babbling) 11-bit identifier of the flood
  int frames_per_cycle = 8;      // (babbling) >= 1
  std::uint16_t emcy_code = 0x2310;  // (drive fault) CiA 301/402 error code, != 0
  std::uint64_t seed = 1;    // of the per-fault random stream (drop, corrupt): runs are repeatable
};

// The YAML spelling of a type ("drop_frames", ...) and back.
const char* to_string(FaultType t);
bool parse_fault_type(const std::string& text, FaultType& out);
// True if the fault acts on the firmware's controller (handled by the runner, not the BusPlant).
constexpr bool is_controller_fault(FaultType t) {
  return t == FaultType::kBusErrorWarning || t == FaultType::kBusErrorPassive || t == FaultType::kBusOff ||
         t == FaultType::kTxTimeout;
}

// ---- added with the emulators' side (sim/faults/include/ff/sim/faults/faulty_port.hpp, drives/bus_plant.hpp) ----

// Every type's YAML spelling, comma-separated (for error messages).
const char* fault_type_list();
// "joint", "navigation", "firmware".
const char* to_string(FaultTarget t);
// Applied by FaultyPort to the frames a node sends.
constexpr bool is_frame_fault(FaultType t) {
  return t == FaultType::kDropFrames || t == FaultType::kDelayFrames || t == FaultType::kReorderFrames ||
         t == FaultType::kCorruptPayload || t == FaultType::kBabblingNode;
}
// May this type act on this target? Frame faults and node death: a joint drive or the navigation
// node; stuck encoder, drive fault, leave operation: a joint drive; nav dropout / NaN: the
// navigation node; the controller faults: the firmware.
constexpr bool fault_target_allowed(FaultType t, FaultTarget target) {
  if (is_controller_fault(t)) return target == FaultTarget::kFirmware;
  if (is_frame_fault(t) || t == FaultType::kNodeDeath) return target != FaultTarget::kFirmware;
  if (t == FaultType::kNavDropout || t == FaultType::kNavNan) return target == FaultTarget::kNavigation;
  return target == FaultTarget::kJoint;
}
// Checks the fields `f.type` uses (and the target): true if valid; else false with `key` the YAML
// key that is wrong ("node", "at", "duration", "rate", "burst", "delay_cycles", "mask", "can_id",
// "frames_per_cycle", "emcy_code") and `problem` what is wrong with it ("must be in [0, 1]").
// The joint index's range is the caller's (it knows the robot); a negative index is refused here.
bool validate_fault(const FaultSpec& f, std::string& key, std::string& problem);

// The start and end of a fault in ns after frame 0 (end 0: to the end of the run).
constexpr std::uint64_t fault_start_ns(const FaultSpec& f) {
  return f.at_s <= 0.0 ? 0u : static_cast<std::uint64_t>(f.at_s * 1e9 + 0.5);
}
constexpr std::uint64_t fault_end_ns(const FaultSpec& f) {
  return f.duration_s <= 0.0 ? 0u : fault_start_ns(f) + static_cast<std::uint64_t>(f.duration_s * 1e9 + 0.5);
}

}  // namespace ff::sim
