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
//   kDisabled: nothing is commanded; measurements and telemetry go on.
// Recovery is never automatic: acknowledge() takes kDegraded back to kNominal, and recover()
// (fault reset, then re-enable) takes kDisabled back to kNominal, each only while no fault is
// present. A fault that reacts with kDegraded escalates to kSafeHold when it persists (see the
// table in fault.cpp and the README's fault table for each fault's detection bound).
#include <array>
#include <cstddef>
#include <cstdint>

namespace ff::fault {

enum class Fault : std::uint8_t {
  kTpdoMissing = 0,     // a joint's cyclic PDO missing or late in its cycle (JointHealth::kNoData)
  kMeasurementStale,    // a joint sample older than its bound (JointHealth::kStale, or its stamp)
  kNavigationStale,     // no new navigation sample within its bound (dropout)
  kHeartbeatLost,       // a node's heartbeat not seen within the consumer time
  kEmcy,                // an EMCY with an error code
  kDriveFault,          // statusword fault bit (JointHealth::kDriveFault)
  kLeftOperation,       // a drive left Operation enabled unasked (JointHealth::kNotOperational)
  kInvalidMeasurement,  // NaN, infinity or a physically impossible value in a measurement
  kEncoderMismatch,     // a joint position disagrees with the integral of its velocity
  kPositionLimit,       // joint position beyond its limit
  kVelocityLimit,       // joint velocity beyond its limit
  kTorqueLimit,         // joint torque (as the drive reports it) beyond its limit
  kCommandSaturated,    // the law asked more than the drive's limit: saturated, flagged
  kBusErrorWarning,     // CAN controller error-warning
  kBusErrorPassive,     // CAN controller error-passive
  kBusOff,              // CAN controller bus-off
  kTxTimeout,           // frames that timed out in the controller, or refused sends
  kSlipRun,             // a run of consecutive cycle slips (reported by the runtime)
  kCount
};
inline constexpr int kFaultCount = static_cast<int>(Fault::kCount);
static_assert(kFaultCount <= 32, "FaultSet is a 32-bit mask");

enum class SafetyMode : std::uint8_t { kNominal = 0, kDegraded, kSafeHold, kDisabled };

[[nodiscard]] const char* to_string(Fault f);
[[nodiscard]] const char* to_string(SafetyMode m);

// What a fault does when it is detected.
struct FaultRule {
  SafetyMode reaction;     // kDegraded or kSafeHold
  int escalate_frames;     // kDegraded faults: present this many consecutive frames → kSafeHold
                           // (0: never escalates)
  const char* bound;       // the detection bound, in words, for reports
};
[[nodiscard]] const FaultRule& rule(Fault f);

// The faults present in one frame, with the first source (joint 0..N-1, node, or -1) and a value
// of each, for the log.
struct FaultSet {
  std::uint32_t mask = 0;
  std::array<std::int8_t, kFaultCount> source{};
  std::array<double, kFaultCount> value{};

  void raise(Fault f, int src, double v) {
    const auto i = static_cast<std::size_t>(f);
    if ((mask & (1u << i)) == 0) {
      source[i] = static_cast<std::int8_t>(src);
      value[i] = v;
    }
    mask |= 1u << i;
  }
  [[nodiscard]] bool has(Fault f) const { return (mask & (1u << static_cast<unsigned>(f))) != 0; }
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
  // Frame of the first event of this fault; UINT64_MAX if it never happened.
  [[nodiscard]] std::uint64_t first_frame(Fault f) const { return first_frame_[static_cast<std::size_t>(f)]; }
  void clear();

 private:
  std::array<FaultEvent, kCapacity> ring_{};
  std::uint64_t total_ = 0;
  std::array<std::uint64_t, kFaultCount> counts_{};
  std::array<std::uint64_t, kFaultCount> first_frame_ = make_first();
  static constexpr std::array<std::uint64_t, kFaultCount> make_first() {
    std::array<std::uint64_t, kFaultCount> a{};
    for (auto& x : a) x = UINT64_MAX;
    return a;
  }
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

  [[nodiscard]] SafetyMode mode() const { return mode_; }
  [[nodiscard]] const FaultLog& log() const { return log_; }
  // Frame at which the mode was entered.
  [[nodiscard]] std::uint64_t mode_since_frame() const { return mode_frame_; }

 private:
  void enter(SafetyMode m, std::uint64_t frame, std::uint64_t time_ns);

  SafetyConfig config_;
  SafetyMode mode_ = SafetyMode::kNominal;
  std::uint64_t mode_frame_ = 0;
  std::uint64_t mode_time_ns_ = 0;
  std::uint32_t previous_mask_ = 0;
  std::array<int, kFaultCount> persistence_{};
  int rest_count_ = 0;
  Action action_ = Action::kNone;
  FaultLog log_;
  std::uint64_t last_frame_ = 0;
  std::uint64_t last_time_ns_ = 0;
};

}  // namespace ff::fault
