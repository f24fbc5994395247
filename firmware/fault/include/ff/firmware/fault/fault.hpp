#pragma once
// Fault protection: the faults the firmware detects, the reaction each one triggers, the safety
// mode machine and the fault event log. Pure, fixed-size, allocation-free.
//
// Modes, and the only transitions there are:
//   kNominal  ──any fault──▶ kDegraded   (control goes on; the fault is latched in the log)
//   kNominal/kDegraded ──a safe-hold fault──▶ kSafeHold
//                          velocity input: q̇_d = 0 every frame;
//                          torque input:   τ_d = −(c/T1)·H*(q)·q̇ every frame (damping to rest)
//   kSafeHold ──joints at rest for `rest_frames`──▶ kDisabled   (CiA 402 disable operation)
//   kSafeHold ──not at rest after `safe_hold_timeout_ns`──▶ kDisabled   (CiA 402 quick stop)
//   kNominal/kDegraded ──a commanded stop (request_stop)──▶ kSafeHold, and on as above
//   kDisabled: nothing is commanded; measurements and telemetry go on.
// Recovery is never automatic: acknowledge() takes kDegraded back to kNominal, and recover()
// (fault reset, then re-enable) takes kDisabled back to kNominal, each only while no fault is
// present. A fault that reacts with kDegraded escalates to kSafeHold when it persists (FF_FAULTS
// below; fault_monitor.hpp and the README's fault table give each fault's detection bound).
#include <array>
#include <cstddef>
#include <cstdint>

namespace ff::fault {

enum class SafetyMode : std::uint8_t { kNominal = 0, kDegraded, kSafeHold, kDisabled };

// Every fault the firmware knows, one line each: X(enumerator, name, reaction, escalate_frames,
// reset_clears). The order is the enum's, and so each fault's bit in the telemetry's fault mask:
// add a fault at the end.
//   name             as telemetry.csv, events.csv and summary.json print it
//   reaction         kDegraded (control goes on, the fault is logged) or kSafeHold
//   escalate_frames  a kDegraded fault present this many consecutive frames → kSafeHold (0: never)
//   reset_clears     a drive's own fault, which a CiA 402 fault reset clears: recovery may be
//                    asked for while it is present (and only while no other fault is)
// The comment before each says what it is and its detection bound (default FaultConfig, T1 = 1 ms).
#define FF_FAULTS(X)                                                                                             \
  /* a joint's cyclic PDO missing or late in its cycle (JointHealth::kNoData); 1 frame (the frame of */         \
  /* the SYNC it belongs to) */                                                                                  \
  X(kTpdoMissing, "tpdo_missing", kDegraded, 3, false)                                                          \
  /* a joint sample older than its bound (JointHealth::kStale, or its stamp); 3 ms after it was taken */        \
  X(kMeasurementStale, "measurement_stale", kSafeHold, 0, false)                                                \
  /* no new navigation sample within its bound (dropout); 25 ms (2.5 navigation periods) */                     \
  X(kNavigationStale, "navigation_stale", kSafeHold, 0, false)                                                  \
  /* a node's heartbeat not seen within the consumer time; 300 ms + 1 frame */                                  \
  X(kHeartbeatLost, "heartbeat_lost", kSafeHold, 0, false)                                                      \
  /* an EMCY with an error code; 1 frame after the EMCY */                                                      \
  X(kEmcy, "emcy", kSafeHold, 0, true)                                                                          \
  /* statusword fault bit (JointHealth::kDriveFault); 1 frame after the statusword */                           \
  X(kDriveFault, "drive_fault", kSafeHold, 0, true)                                                             \
  /* a drive left Operation enabled unasked (JointHealth::kNotOperational); 1 frame after the statusword */     \
  X(kLeftOperation, "left_operation", kSafeHold, 0, true)                                                       \
  /* NaN, infinity or a physically impossible value in a measurement; 1 frame */                                \
  X(kInvalidMeasurement, "invalid_measurement", kDegraded, 3, false)                                            \
  /* a joint position disagrees with the integral of its velocity; once the position has moved 1 mrad */        \
  /* more (or less) than its velocity explains (+ <= 10 ms to the next position sample) */                      \
  X(kEncoderMismatch, "encoder_mismatch", kSafeHold, 0, false)                                                  \
  /* joint position beyond its limit; 1 frame */                                                                \
  X(kPositionLimit, "position_limit", kSafeHold, 0, false)                                                      \
  /* joint velocity beyond its limit; 1 frame */                                                                \
  X(kVelocityLimit, "velocity_limit", kSafeHold, 0, false)                                                      \
  /* joint torque (as the drive reports it) beyond its limit; 1 frame */                                        \
  X(kTorqueLimit, "torque_limit", kSafeHold, 0, false)                                                          \
  /* the law asked more than the drive's limit: clamped to the limit (never wrapped), flagged; 1 frame */       \
  X(kCommandSaturated, "command_saturated", kDegraded, 0, false)                                                \
  /* CAN controller error-warning; 1 frame after the controller reports it */                                   \
  X(kBusErrorWarning, "bus_error_warning", kDegraded, 0, false)                                                 \
  /* CAN controller error-passive; 1 frame after the controller reports it */                                   \
  X(kBusErrorPassive, "bus_error_passive", kDegraded, 0, false)                                                 \
  /* CAN controller bus-off; 1 frame after the controller reports it */                                         \
  X(kBusOff, "bus_off", kSafeHold, 0, false)                                                                    \
  /* frames that timed out in the controller, or refused sends; 1 frame */                                      \
  X(kTxTimeout, "tx_timeout", kDegraded, 3, false)                                                              \
  /* a run of consecutive cycle slips (reported by the runtime); the frame the run reaches its limit (3) */     \
  X(kSlipRun, "slip_run", kSafeHold, 0, false)

enum class Fault : std::uint8_t {
#define FF_FAULT_ENUMERATOR(id, name, reaction, escalate_frames, reset_clears) id,
  FF_FAULTS(FF_FAULT_ENUMERATOR)
#undef FF_FAULT_ENUMERATOR
  kCount  // not a fault: marks a mode change in the log
};
inline constexpr int kFaultCount = static_cast<int>(Fault::kCount);
static_assert(kFaultCount <= 32, "FaultSet is a 32-bit mask");

// The fault's bit in FaultSet::mask (and in the telemetry's fault mask).
constexpr std::uint32_t bit(Fault f) { return 1u << static_cast<unsigned>(f); }

// The faults a CiA 402 fault reset clears (reset_clears in FF_FAULTS).
inline constexpr std::uint32_t kResettableFaults = [] {
  std::uint32_t mask = 0;
#define FF_FAULT_RESETTABLE(id, name, reaction, escalate_frames, reset_clears) \
  mask |= (reset_clears) ? bit(Fault::id) : 0u;
  FF_FAULTS(FF_FAULT_RESETTABLE)
#undef FF_FAULT_RESETTABLE
  return mask;
}();

[[nodiscard]] const char* to_string(Fault f);  // "mode" for Fault::kCount
[[nodiscard]] const char* to_string(SafetyMode m);

// The source of a fault that a CAN bus raises (its controller state, its TX timeouts): bus b is
// source kBusSourceBase + b, apart from the nodes (joints 0..N-1, the navigation node N) and -1
// (no source).
inline constexpr int kBusSourceBase = 64;
constexpr int bus_source(int bus) { return kBusSourceBase + bus; }

// The faults present in one frame, with the first source (joint 0..N-1, node, bus, or -1) and a
// value of each, for the log.
struct FaultSet {
  std::uint32_t mask = 0;
  std::array<std::int8_t, kFaultCount> source{};
  std::array<double, kFaultCount> value{};

  void raise(Fault f, int src, double v) {
    const auto i = static_cast<std::size_t>(f);
    if ((mask & bit(f)) == 0) {
      source[i] = static_cast<std::int8_t>(src);
      value[i] = v;
    }
    mask |= bit(f);
  }
  [[nodiscard]] bool has(Fault f) const { return (mask & bit(f)) != 0; }
  [[nodiscard]] bool empty() const { return mask == 0; }
};

// One entry of the log: a fault that appeared (or re-appeared after a frame without it), or a
// mode change (fault = kCount). `sequence` increments by one per event, so a reader can prove that
// no event is missing, even after the ring has wrapped.
struct FaultEvent {
  std::uint64_t sequence = 0;
  std::uint64_t frame = 0;
  std::uint64_t time_ns = 0;
  Fault fault = Fault::kCount;
  std::int8_t source = -1;
  SafetyMode mode = SafetyMode::kNominal;  // the mode after the event
  double value = 0.0;
};

// A fixed ring of the most recent events, plus counts that never wrap.
class FaultLog {
 public:
  static constexpr std::size_t kCapacity = 256;

  void push(const FaultEvent& e);
  [[nodiscard]] std::uint64_t total() const { return total_; }  // events ever pushed
  // The event with this sequence number, if still in the ring.
  [[nodiscard]] const FaultEvent* find(std::uint64_t sequence) const;
  [[nodiscard]] std::uint64_t count(Fault f) const { return counts_[static_cast<std::size_t>(f)]; }

 private:
  std::array<FaultEvent, kCapacity> ring_{};
  std::uint64_t total_ = 0;
  std::array<std::uint64_t, kFaultCount> counts_{};
};

// The safety mode machine. update() is called once per frame with that frame's faults; it logs
// each fault's appearance and every mode change, and returns the mode for this frame.
struct SafetyConfig {
  int rest_frames = 50;                        // frames at rest before the drives are disabled
  // Then quick stop, whatever the motion. The damping brings the paper arm from its top joint
  // speed to rest in ~0.2 s; a hold that has not seen rest in 1 s has lost its measurements (a
  // bus-off controller) or its drives.
  std::uint64_t safe_hold_timeout_ns = 1'000'000'000ULL;
};

class SafetyManager {
 public:
  explicit SafetyManager(const SafetyConfig& config = {}) : config_(config) {}

  // Frame `frame` at `time_ns` with `faults`; `at_rest`: every joint that can be measured is at
  // rest. Returns the mode for this frame.
  SafetyMode update(std::uint64_t frame, std::uint64_t time_ns, const FaultSet& faults, bool at_rest);

  // What update() decided the drives must be asked for, once (cleared by taking it).
  enum class Action : std::uint8_t { kNone, kDisableOperation, kQuickStop };
  [[nodiscard]] Action take_action() {
    const Action a = action_;
    action_ = Action::kNone;
    return a;
  }

  // kDegraded → kNominal; refused (false) in any other mode or while a fault is present.
  bool acknowledge();
  // kDisabled → kNominal (the caller resets and re-enables the drives first); refused (false) in
  // any other mode or while a fault is present.
  bool recover();
  // A commanded stop: the next update() enters kSafeHold (logged as a mode change), and the hold
  // ends disabled as a fault's would. Refused (false) unless kNominal or kDegraded.
  bool request_stop();
  [[nodiscard]] bool stop_requested() const { return stop_requested_; }

  [[nodiscard]] SafetyMode mode() const { return mode_; }
  [[nodiscard]] const FaultLog& log() const { return log_; }

 private:
  void enter(SafetyMode m, std::uint64_t frame, std::uint64_t time_ns);

  SafetyConfig config_;
  SafetyMode mode_ = SafetyMode::kNominal;
  std::uint64_t mode_time_ns_ = 0;
  std::uint32_t previous_mask_ = 0;
  std::array<int, kFaultCount> persistence_{};
  int rest_count_ = 0;
  bool stop_requested_ = false;
  Action action_ = Action::kNone;
  FaultLog log_;
  std::uint64_t last_frame_ = 0;
  std::uint64_t last_time_ns_ = 0;
};

}  // namespace ff::fault
