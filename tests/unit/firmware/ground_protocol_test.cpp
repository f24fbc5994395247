// The ground link's datagrams: the telemetry's layout is the dictionary's (FF_TELEMETRY types and
// counts), goto's is FF_GOTO_ARGS', every kind round-trips, and each malformed command datagram
// gets its decode error.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "ff/firmware/app/ground_protocol.hpp"

namespace ff::app::ground {
namespace {

// A little-endian u32 from the datagram (the wire's order, whatever this CPU's is).
std::uint32_t le32(const std::uint8_t* b) {
  return static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
         (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
}

std::size_t type_size(const std::string& t) {
  if (t == "u8" || t == "i8") return 1;
  if (t == "u16") return 2;
  if (t == "u32" || t == "i32") return 4;
  return 8;  // u64, f64
}

TEST(GroundProtocol, TelemetryLayoutIsTheDictionarys) {
  for (const int n : {1, 3, 7, 16}) {
    std::size_t want = kHeaderSize + 1;
#define FF_SIZE(e, id, name, type, count, unit, doc) want += type_size(type) * static_cast<std::size_t>((count) == 0 ? n : (count));
    FF_TELEMETRY(FF_SIZE)
#undef FF_SIZE
    Telemetry t;
    t.joints = n;
    Datagram d;
    ASSERT_TRUE(encode_telemetry(t, 1, d)) << n;
    EXPECT_EQ(d.size, want) << n << " joints";
  }
  Telemetry bad;
  bad.joints = 0;
  Datagram d;
  EXPECT_FALSE(encode_telemetry(bad, 1, d));
  bad.joints = Telemetry::kMaxJoints + 1;
  EXPECT_FALSE(encode_telemetry(bad, 1, d));
}

TEST(GroundProtocol, TelemetryRoundTrips) {
  Telemetry t;
  t.frame = 123456789012ULL;
  t.time = 12.345;
  t.mode = 2;
  t.faults = 0x10203;
  t.status = 6;
  t.command_active = -1;
  t.commands_queued = 3;
  t.ee_position = {1.5, -2.25, 0.125};
  t.target_position = {1.0, 2.0, 3.0};
  t.position_error = 1e-3;
  t.orientation_error = 2e-4;
  t.joints = 7;
  for (int i = 0; i < 7; ++i) {
    t.joint_rate[static_cast<std::size_t>(i)] = 0.1 * i;
    t.joint_rate_limit[static_cast<std::size_t>(i)] = 2.0 + i;
    t.joint_command[static_cast<std::size_t>(i)] = -i;
  }
  t.bus_load = 0.573;
  Datagram d;
  ASSERT_TRUE(encode_telemetry(t, 77, d));
  Header h;
  ASSERT_TRUE(decode_header(d.bytes.data(), d.size, h));
  EXPECT_EQ(h.magic, kMagic);
  EXPECT_EQ(h.kind, Kind::kTelemetry);
  EXPECT_EQ(h.sequence, 77u);
  Telemetry back;
  ASSERT_TRUE(decode_telemetry(d.bytes.data(), d.size, back));
  EXPECT_EQ(back.frame, t.frame);
  EXPECT_EQ(back.mode, 2);
  EXPECT_EQ(back.faults, 0x10203u);
  EXPECT_EQ(back.command_active, -1);
  EXPECT_EQ(back.ee_position, t.ee_position);
  EXPECT_EQ(back.joint_rate_limit, t.joint_rate_limit);
  EXPECT_EQ(back.bus_load, 0.573);
  EXPECT_FALSE(decode_telemetry(d.bytes.data(), d.size - 1, back));  // one byte short
  Datagram other = d;
  other.bytes[1] = 0;  // not this protocol's magic
  EXPECT_FALSE(decode_telemetry(other.bytes.data(), other.size, back));
  other = d;
  other.bytes[2] = 2;  // another version
  EXPECT_FALSE(decode_telemetry(other.bytes.data(), other.size, back));
}

Command a_goto() {
  Command c;
  c.id = CommandId::kGoto;
  c.sequence = 41;
  c.go.frame = GotoFrame::kRelative;
  c.go.position = {-0.1, 0.2, 0.0};
  c.go.keep_orientation = false;
  c.go.rotation_axis = {0, 0, 1};
  c.go.rotation_angle = 0.3;
  c.go.duration_s = 4.0;
  return c;
}

TEST(GroundProtocol, GotosLayoutIsFFGotoArgsAndItRoundTrips) {
  std::size_t want = kHeaderSize + 1;
#define FF_ARG_SIZE(name, type, count, unit, range) want += type_size(type) * (count);
  FF_GOTO_ARGS(FF_ARG_SIZE)
#undef FF_ARG_SIZE
  Datagram d;
  ASSERT_TRUE(encode_command(a_goto(), d));
  EXPECT_EQ(d.size, want);
  Command back;
  std::uint32_t seq = 0;
  ASSERT_EQ(decode_command(d.bytes.data(), d.size, back, seq), DecodeError::kOk);
  EXPECT_EQ(seq, 41u);
  EXPECT_EQ(back.source, CommandSource::kGround);
  EXPECT_EQ(back.go.frame, GotoFrame::kRelative);
  EXPECT_EQ(back.go.position, a_goto().go.position);
  EXPECT_FALSE(back.go.keep_orientation);
  EXPECT_EQ(back.go.rotation_angle, 0.3);
  EXPECT_EQ(back.go.duration_s, 4.0);
}

TEST(GroundProtocol, EachBadCommandDatagramHasItsDecodeError) {
  Datagram d;
  ASSERT_TRUE(encode_command(a_goto(), d));
  Command c;
  std::uint32_t seq = 0;
  EXPECT_EQ(decode_command(d.bytes.data(), 5, c, seq), DecodeError::kShort);
  EXPECT_EQ(decode_command(d.bytes.data(), d.size - 1, c, seq), DecodeError::kTruncated);
  EXPECT_EQ(seq, 41u);  // the header was read: the refusal can be acknowledged
  Datagram longer = d;
  longer.bytes[longer.size++] = 0;
  EXPECT_EQ(decode_command(longer.bytes.data(), longer.size, c, seq), DecodeError::kTruncated);
  Datagram other = d;
  other.bytes[2] = 9;  // version
  EXPECT_EQ(decode_command(other.bytes.data(), other.size, c, seq), DecodeError::kNotOurs);
  other = d;
  other.bytes[0] = 0;  // magic
  EXPECT_EQ(decode_command(other.bytes.data(), other.size, c, seq), DecodeError::kNotOurs);
  other = d;
  other.bytes[3] = static_cast<std::uint8_t>(Kind::kTelemetry);
  EXPECT_EQ(decode_command(other.bytes.data(), other.size, c, seq), DecodeError::kNotACommand);
  Command unknown;
  unknown.id = static_cast<CommandId>(99);
  unknown.sequence = 5;
  ASSERT_TRUE(encode_command(unknown, other));
  EXPECT_EQ(decode_command(other.bytes.data(), other.size, c, seq), DecodeError::kUnknownCommand);
  EXPECT_EQ(refusal_of(DecodeError::kUnknownCommand), Refusal::kUnknownCommand);
  EXPECT_EQ(refusal_of(DecodeError::kTruncated), Refusal::kMalformed);
  Command hold;
  hold.id = CommandId::kHold;
  hold.sequence = 6;
  ASSERT_TRUE(encode_command(hold, other));
  EXPECT_EQ(other.size, kHeaderSize + 1);
  EXPECT_EQ(decode_command(other.bytes.data(), other.size, c, seq), DecodeError::kOk);
  EXPECT_EQ(c.id, CommandId::kHold);
  EXPECT_EQ(decode_command(nullptr, 0, c, seq), DecodeError::kShort);
}

TEST(GroundProtocol, EventsAndAcksCarryTheirFields) {
  fault::FaultEvent f;
  f.sequence = 3;
  f.frame = 1200;
  f.fault = fault::Fault::kInvalidMeasurement;
  f.source = 0;
  f.mode = fault::SafetyMode::kDegraded;
  f.value = 1.5;
  Datagram d;
  ASSERT_TRUE(encode_fault_event(f, 8, d));
  EXPECT_EQ(d.size, kHeaderSize + 8 + 8 + 1 + 1 + 1 + 1 + 8);
  EXPECT_EQ(d.bytes[kHeaderSize + 16], 1);  // log: fault
  EXPECT_EQ(d.bytes[kHeaderSize + 17], static_cast<std::uint8_t>(fault::Fault::kInvalidMeasurement));
  f.fault = fault::Fault::kCount;
  ASSERT_TRUE(encode_fault_event(f, 9, d));
  EXPECT_EQ(d.bytes[kHeaderSize + 17], 255);  // a mode change
  CommandEvent e;
  e.sequence = 4;
  e.kind = CommandEventKind::kRefused;
  e.command = CommandId::kGoto;
  e.source = CommandSource::kGround;
  e.command_sequence = 0x01020304;
  e.reason = Refusal::kOutOfWorkspace;
  ASSERT_TRUE(encode_command_event(e, 10, d));
  EXPECT_EQ(d.size, kHeaderSize + 8 + 8 + 1 + 1 + 1 + 1 + 4 + 1);
  EXPECT_EQ(d.bytes[d.size - 1], static_cast<std::uint8_t>(Refusal::kOutOfWorkspace));
  ASSERT_TRUE(encode_ack(CommandResult{Refusal::kFlood, 77}, CommandId::kStop, 11, d));
  EXPECT_EQ(d.size, kHeaderSize + 6);
  EXPECT_EQ(le32(d.bytes.data() + kHeaderSize), 77u);
  EXPECT_EQ(d.bytes[kHeaderSize + 4], static_cast<std::uint8_t>(CommandId::kStop));
  EXPECT_EQ(d.bytes[kHeaderSize + 5], static_cast<std::uint8_t>(Refusal::kFlood));
}

}  // namespace
}  // namespace ff::app::ground
