#pragma once
// The ground link's datagrams: telemetry, events and command acknowledgements from the
// controller, commands to it. Pure, fixed-size, allocation-free: the same codec runs on a Linux
// target (over UDP, tools/realtime/ground_link.hpp) and could run on a bare-metal one.
//
// Every datagram starts with the same 8-byte header, all integers little-endian, doubles as their
// IEEE-754 bits (as the stored configuration):
//   u16 magic 0x4646 ("FF"), u8 version (1), u8 kind, u32 sequence
// The sequence counts the datagrams of each kind the sender has sent (telemetry, events, acks
// from the controller), so the receiver can count what it lost; for a command it is the
// command's own sequence number, which must rise (a replay is refused).
//
//   kind 1 telemetry  u8 joints N, then every channel of FF_TELEMETRY in order, each as its type
//                     (count "N": N values; count 3: three)
//   kind 2 event      u64 event sequence, u64 frame, u8 log (1 fault, 2 command), then
//                     fault:   u8 fault (FF_FAULTS order; 255 a mode change), i8 source, u8 mode, f64 value
//                     command: u8 kind (FF_COMMAND_EVENTS), u8 command id, u8 source, u32 command
//                              sequence, u8 reason (FF_COMMAND_REFUSALS)
//   kind 3 command    u8 command id (FF_COMMANDS), then for goto only:
//                     u8 frame (0 absolute, 1 relative), f64 position[3], u8 keep_orientation,
//                     f64 orientation_wxyz[4], f64 rotation_axis[3], f64 rotation_angle, f64 duration_s
//   kind 4 ack        u32 command sequence, u8 command id, u8 reason (FF_COMMAND_REFUSALS)
//
// The dictionary (docs/dictionary.json, written by freefloat-dictionary from these macros) says
// the same for the ground tools, which decode with it.
#include <array>
#include <cstddef>
#include <cstdint>

#include "ff/firmware/app/commands.hpp"
#include "ff/firmware/fault/fault.hpp"

namespace ff::app::ground {

inline constexpr std::uint16_t kMagic = 0x4646;
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 8;
inline constexpr std::size_t kMaxDatagram = 512;  // every datagram fits (telemetry, N = 7: 267 bytes)

enum class Kind : std::uint8_t { kTelemetry = 1, kEvent = 2, kCommand = 3, kAck = 4 };

// The telemetry channels, in the order a telemetry datagram carries them:
// X(enumerator, id, name, type, count, unit, description). count 1, 3, or 0 for "one per joint".
#define FF_TELEMETRY(X)                                                                                          \
  X(kFrame, 1, "frame", "u64", 1, "", "the executive's frame (1 ms each)")                                       \
  X(kTime, 2, "time", "f64", 1, "s", "the frame's time after frame 0")                                           \
  X(kMode, 3, "mode", "u8", 1, "", "safety mode: 0 nominal, 1 degraded, 2 safe_hold, 3 disabled")               \
  X(kFaults, 4, "fault_mask", "u32", 1, "", "the frame's faults, bit i = FF_FAULTS entry i")                    \
  X(kStatus, 5, "status", "u8", 1, "", "the executive's status of the frame (ExecutiveStatus)")                  \
  X(kActiveCommand, 6, "command_active", "i32", 1, "", "sequence number of the goto being followed; -1 none")   \
  X(kQueued, 7, "commands_queued", "u8", 1, "", "gotos waiting in the queue")                                  \
  X(kEePosition, 8, "ee_position", "f64", 3, "m", "p_E in Σ_I, the firmware's estimate")                        \
  X(kTargetPosition, 9, "target_position", "f64", 3, "m", "p_T in Σ_I at the last outer step")                 \
  X(kPositionError, 10, "position_error", "f64", 1, "m", "‖e_P‖ at the last outer step")                        \
  X(kOrientationError, 11, "orientation_error", "f64", 1, "rad", "angle between Σ_E and Σ_T")                   \
  X(kJointRate, 12, "joint_rate", "f64", 0, "rad/s", "measured q̇ of each joint")                               \
  X(kJointRateLimit, 13, "joint_rate_limit", "f64", 0, "rad/s", "each joint's velocity limit")                 \
  X(kJointCommand, 14, "joint_command", "f64", 0, "N·m or rad/s", "what was sent to each drive")                \
  X(kBusLoad, 15, "bus_load", "f64", 1, "", "load of the busiest bus over the last telemetry period (NaN: no bus)")

// One telemetry sample, as the controller has it after a frame.
struct Telemetry {
  std::uint64_t frame = 0;
  double time = 0.0;
  std::uint8_t mode = 0;
  std::uint32_t faults = 0;
  std::uint8_t status = 0;
  std::int32_t command_active = -1;
  std::uint8_t commands_queued = 0;
  std::array<double, 3> ee_position{};
  std::array<double, 3> target_position{};
  double position_error = 0.0;
  double orientation_error = 0.0;
  int joints = 0;  // 1..kMaxJoints
  static constexpr int kMaxJoints = 16;
  std::array<double, kMaxJoints> joint_rate{};
  std::array<double, kMaxJoints> joint_rate_limit{};
  std::array<double, kMaxJoints> joint_command{};
  double bus_load = 0.0;
};

// The size first: a short datagram then lies in the first cache lines of the struct.
struct Datagram {
  std::size_t size = 0;
  std::array<std::uint8_t, kMaxDatagram> bytes{};
};

// Encoders: false only if the content does not fit (joints out of 1..kMaxJoints).
bool encode_telemetry(const Telemetry& t, std::uint32_t sequence, Datagram& out);
bool encode_fault_event(const fault::FaultEvent& e, std::uint32_t sequence, Datagram& out);
bool encode_command_event(const CommandEvent& e, std::uint32_t sequence, Datagram& out);
bool encode_ack(const CommandResult& r, CommandId id, std::uint32_t sequence, Datagram& out);
// A command datagram (the ground's side; also the tests' and the fuzzer's).
bool encode_command(const Command& c, Datagram& out);

// Why a datagram was not a command. kOk: `out` holds it (its source is kGround, its sequence the
// header's); anything else is counted by the link and answered with an ack where the header could
// be read (kTruncated, kUnknownCommand, kNotACommand).
enum class DecodeError : std::uint8_t {
  kOk = 0,
  kShort,           // shorter than the header: nothing to answer
  kNotOurs,         // wrong magic or version: not this protocol, nothing answered
  kNotACommand,     // a kind the controller does not take
  kUnknownCommand,  // a command id not in FF_COMMANDS
  kTruncated,       // a length that is not the command's
};
[[nodiscard]] const char* to_string(DecodeError e);
// The refusal an ack reports for a decode error (kMalformed, kUnknownCommand).
[[nodiscard]] Refusal refusal_of(DecodeError e);

// Decodes a datagram from the ground. `sequence` is set whenever the header could be read.
DecodeError decode_command(const std::uint8_t* data, std::size_t size, Command& out, std::uint32_t& sequence);

// The decoded header of any datagram (the tests' and the ground tools' view).
struct Header {
  std::uint16_t magic = 0;
  std::uint8_t version = 0;
  Kind kind = Kind::kTelemetry;
  std::uint32_t sequence = 0;
};
bool decode_header(const std::uint8_t* data, std::size_t size, Header& out);

// Telemetry back from its bytes (the tests' round trip). False unless the header is this
// protocol's telemetry and the length is exactly its joints'.
bool decode_telemetry(const std::uint8_t* data, std::size_t size, Telemetry& out);

}  // namespace ff::app::ground
