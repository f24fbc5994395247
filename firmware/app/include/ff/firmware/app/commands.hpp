#pragma once
// Commands to the controller at run time, and the log of what became of each. Plain data and
// fixed-size rings; the checks and the dispatch live in Controller<N> (controller.hpp).
//
// FF_COMMANDS, FF_COMMAND_REFUSALS and FF_COMMAND_EVENTS are the single description of the
// commands, their refusal reasons and their events: the enums, to_string() and the generated
// dictionary (tools/dictionary, docs/dictionary.json) all expand them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace ff::app {

// X(enumerator, id, name, what it does). The id is the one on every link (SDO, RPDO, UDP).
#define FF_COMMANDS(X)                                                                                         \
  X(kGoto, 1, "goto", "move Σ_E to a pose in a duration along the quintic straight line, from where Σ_E is "   \
                      "when the command starts; queued behind the goto before it")                             \
  X(kHold, 2, "hold", "end the current goto where Σ_E is now, drop the queue and hold that pose")              \
  X(kStop, 3, "stop", "controlled safe hold, then the drives disabled once the arm is at rest")                \
  X(kAcknowledge, 4, "acknowledge", "degraded back to nominal, if no fault is present")                        \
  X(kRecover, 5, "recover", "from disabled: fault reset, re-enable, then nominal holding the pose")            \
  X(kAbort, 6, "abort", "drop the queued gotos (the current one goes on)")

enum class CommandId : std::uint8_t {
  kNone = 0,
#define FF_COMMAND_ENUMERATOR(e, id, name, doc) e = (id),
  FF_COMMANDS(FF_COMMAND_ENUMERATOR)
#undef FF_COMMAND_ENUMERATOR
};
#define FF_COMMAND_ID(e, id, name, doc) id,
inline constexpr int kCommandIdMax = [] {  // the largest id in FF_COMMANDS
  int m = 0;
  for (const int id : {FF_COMMANDS(FF_COMMAND_ID) 0}) m = id > m ? id : m;
  return m;
}();
#undef FF_COMMAND_ID

// X(enumerator, code, name, when). Code 0 is acceptance.
#define FF_COMMAND_REFUSALS(X)                                                                                \
  X(kAccepted, 0, "accepted", "the command was taken")                                                        \
  X(kMalformed, 1, "malformed", "an argument out of its range: duration <= 0 or over the limit, a "            \
                                "quaternion that is not unit, an unknown goto frame")                         \
  X(kNotFinite, 2, "not_finite", "an argument is NaN or infinite")                                            \
  X(kOutOfWorkspace, 3, "out_of_workspace", "the target is farther from the arm's first joint than its reach") \
  X(kOverDriveLimits, 4, "over_drive_limits", "the quintic's peak speed needs a joint rate over its drive "     \
                                              "limit at the current configuration")                          \
  X(kWrongMode, 5, "wrong_mode", "the command does not apply in the current safety mode")                     \
  X(kQueueFull, 6, "queue_full", "the goto queue is full")                                                    \
  X(kUnknownCommand, 7, "unknown_command", "no command has this id")                                          \
  X(kReplayed, 8, "replayed", "the sequence number is not above the last one from the same link")             \
  X(kFlood, 9, "flood", "more commands in one cycle than the controller takes per cycle")                     \
  X(kFaultPresent, 10, "fault_present", "acknowledge or recover while a fault is present")                     \
  X(kNotRunning, 11, "not_running", "the run has not started: no configuration to check against")          \
  X(kNoDriveControl, 12, "no_drive_control", "recover needs drives to reset and re-enable, and this "          \
                                             "transport has none (the in-process port without a bus)")

enum class Refusal : std::uint8_t {
#define FF_REFUSAL_ENUMERATOR(e, code, name, doc) e = (code),
  FF_COMMAND_REFUSALS(FF_REFUSAL_ENUMERATOR)
#undef FF_REFUSAL_ENUMERATOR
};
#define FF_REFUSAL_ONE(e, code, name, doc) 1,
inline constexpr int kRefusalCount = [] {  // the number of entries of FF_COMMAND_REFUSALS
  int n = 0;
  for (const int one : {FF_COMMAND_REFUSALS(FF_REFUSAL_ONE) 0}) n += one;
  return n;
}();
#undef FF_REFUSAL_ONE

// X(enumerator, code, name, severity, what happened).
#define FF_COMMAND_EVENTS(X)                                                                         \
  X(kAccepted, 0, "accepted", "info", "a command was accepted")                                     \
  X(kRefused, 1, "refused", "warning", "a command was refused, with its reason")                    \
  X(kStarted, 2, "started", "info", "a goto started (or a hold took effect)")                       \
  X(kCompleted, 3, "completed", "info", "a goto reached its end")                                   \
  X(kInterrupted, 4, "interrupted", "warning", "a goto was cut short (hold, stop, or a safe hold)") \
  X(kDropped, 5, "dropped", "warning", "a queued goto was dropped (abort, hold, or a safe hold)")

enum class CommandEventKind : std::uint8_t {
#define FF_COMMAND_EVENT_ENUMERATOR(e, code, name, severity, doc) e = (code),
  FF_COMMAND_EVENTS(FF_COMMAND_EVENT_ENUMERATOR)
#undef FF_COMMAND_EVENT_ENUMERATOR
};

// Where a command came from. Each link has its own sequence numbers.
enum class CommandSource : std::uint8_t { kScenario = 0, kBus, kGround, kCount };

[[nodiscard]] const char* to_string(CommandId c);         // "unknown" for an id not in FF_COMMANDS
[[nodiscard]] const char* to_string(Refusal r);
[[nodiscard]] const char* to_string(CommandEventKind k);
[[nodiscard]] const char* to_string(CommandSource s);

enum class GotoFrame : std::uint8_t {
  kAbsolute = 0,  // position: p_E's target in Σ_I; orientation: Σ_E's target (a unit quaternion)
  kRelative = 1,  // position: a displacement in Σ_I; orientation: a turn about a fixed Σ_I axis
};

// goto's arguments in the order every link carries them: X(name, type, count, unit, range).
#define FF_GOTO_ARGS(X)                                                                                   \
  X("frame", "u8", 1, "", "0 absolute (position is the target), 1 relative (a displacement)")            \
  X("position", "f64", 3, "m", "Σ_I; within the arm's reach of its first joint")                          \
  X("keep_orientation", "u8", 1, "", "1: keep the orientation Σ_E has when the goto starts, 0: turn")      \
  X("orientation_wxyz", "f64", 4, "", "absolute: the target orientation, a unit quaternion (±1e-6)")       \
  X("rotation_axis", "f64", 3, "", "relative: the turn's axis in Σ_I, a unit vector (±1e-6)")              \
  X("rotation_angle", "f64", 1, "rad", "relative: the turn's angle")                                     \
  X("duration_s", "f64", 1, "s", "t_f, > 0 and at most the configured limit (3600 s)")

struct GotoArgs {
  GotoFrame frame = GotoFrame::kAbsolute;
  std::array<double, 3> position{};                // m, Σ_I
  bool keep_orientation = true;                    // keep the orientation Σ_E has when it starts
  std::array<double, 4> orientation_wxyz{1, 0, 0, 0};  // absolute: unit quaternion, Σ_E to Σ_I
  std::array<double, 3> rotation_axis{0, 0, 1};    // relative: unit axis in Σ_I
  double rotation_angle = 0.0;                     // relative: rad
  double duration_s = 1.0;                         // t_f, s
};

struct Command {
  CommandId id = CommandId::kNone;
  CommandSource source = CommandSource::kScenario;
  std::uint32_t sequence = 0;  // the sender's, increasing per source
  GotoArgs go{};               // kGoto only
};

// A command of a timeline (a scenario's `commands:`): submitted at the first cycle at or after
// `frame`.
struct TimedCommand {
  std::uint64_t frame = 0;
  Command command{};
};

// What a submission returned: the reason (kAccepted) and the command's sequence number.
struct CommandResult {
  Refusal reason = Refusal::kAccepted;
  std::uint32_t sequence = 0;
  [[nodiscard]] bool accepted() const { return reason == Refusal::kAccepted; }
};

// One entry of the command log. `sequence` increments by one per event, so a reader can prove
// that none is missing, as in the fault log.
struct CommandEvent {
  std::uint64_t sequence = 0;
  std::uint64_t frame = 0;  // the executive's frame it happened before (accepted, refused) or in
  CommandEventKind kind = CommandEventKind::kAccepted;
  CommandId command = CommandId::kNone;
  CommandSource source = CommandSource::kScenario;
  std::uint32_t command_sequence = 0;
  Refusal reason = Refusal::kAccepted;
};

class CommandLog {
 public:
  static constexpr std::size_t kCapacity = 128;
  void push(CommandEvent e) {
    e.sequence = total_;
    ring_[static_cast<std::size_t>(total_ % kCapacity)] = e;
    ++total_;
  }
  [[nodiscard]] std::uint64_t total() const { return total_; }
  // The event with this sequence number, if still in the ring.
  [[nodiscard]] const CommandEvent* find(std::uint64_t sequence) const {
    if (sequence >= total_ || total_ - sequence > kCapacity) return nullptr;
    return &ring_[static_cast<std::size_t>(sequence % kCapacity)];
  }

 private:
  std::array<CommandEvent, kCapacity> ring_{};
  std::uint64_t total_ = 0;
};

// The gotos waiting for the one before them to end: a fixed ring.
class CommandQueue {
 public:
  static constexpr std::size_t kCapacity = 8;
  [[nodiscard]] bool push(const Command& c) {
    if (size_ == kCapacity) return false;
    ring_[(head_ + size_) % kCapacity] = c;
    ++size_;
    return true;
  }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] const Command& front() const { return ring_[head_]; }
  [[nodiscard]] const Command& back() const { return ring_[(head_ + size_ - 1) % kCapacity]; }
  void pop() {
    if (size_ == 0) return;
    head_ = (head_ + 1) % kCapacity;
    --size_;
  }

 private:
  std::array<Command, kCapacity> ring_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

// Counts that never wrap: per refusal reason, and the totals.
struct CommandCounters {
  std::uint64_t submitted = 0;
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kRefusalCount> refused{};  // by Refusal code (index 0 unused)
  std::uint64_t completed = 0;
  std::uint64_t dropped = 0;
};

// Limits of what a command may ask, and the per-cycle intake.
struct CommandLimits {
  double max_duration_s = 3600.0;     // a goto longer than this is malformed
  double quaternion_tolerance = 1e-6; // | ‖q‖ − 1 | above this is malformed
  double reach_margin = 1.0;          // the workspace bound is margin × the arm's reach
  double dls_damping = 1e-3;          // λ of the damped least squares estimate of the joint rates
  int per_cycle = 4;                  // submissions taken per cycle; more are refused (flood)
};

}  // namespace ff::app
