#include "ff/firmware/app/ground_protocol.hpp"

#include <cmath>
#include <cstring>

#include "ff/firmware/app/byte_reader.hpp"

namespace ff::app::ground {
namespace {

enum class Channel : std::uint8_t {
#define FF_TELEMETRY_ENUMERATOR(e, id, name, type, count, unit, doc) e,
  FF_TELEMETRY(FF_TELEMETRY_ENUMERATOR)
#undef FF_TELEMETRY_ENUMERATOR
};
constexpr Channel kChannels[] = {
#define FF_TELEMETRY_LIST(e, id, name, type, count, unit, doc) Channel::e,
    FF_TELEMETRY(FF_TELEMETRY_LIST)
#undef FF_TELEMETRY_LIST
};

// Little-endian into a fixed buffer; a write past its end marks it failed and writes nothing.
class Writer {
 public:
  explicit Writer(Datagram& d) : d_(d) { d_.size = 0; }
  void u8(std::uint8_t v) { put(&v, 1); }
  void u16(std::uint16_t v) {
    const std::uint8_t b[2] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8)};
    put(b, 2);
  }
  void u32(std::uint32_t v) {
    std::uint8_t b[4];
    for (int i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
    put(b, 4);
  }
  void u64(std::uint64_t v) {
    u32(static_cast<std::uint32_t>(v));
    u32(static_cast<std::uint32_t>(v >> 32));
  }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  void header(Kind k, std::uint32_t sequence) {
    u16(kMagic);
    u8(kVersion);
    u8(static_cast<std::uint8_t>(k));
    u32(sequence);
  }
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  void put(const std::uint8_t* b, std::size_t n) {
    if (!ok_ || n > d_.bytes.size() - d_.size) {
      ok_ = false;
      return;
    }
    std::memcpy(d_.bytes.data() + d_.size, b, n);
    d_.size += n;
  }
  Datagram& d_;
  bool ok_ = true;
};

// A datagram's bytes through the stored configuration's reader (byte_reader.hpp): little-endian,
// and reading past the end marks it failed and yields zeros.
struct Span {
  Span(const std::uint8_t* data, std::size_t size) : source(data, size), in(source) {}
  Span(const Span&) = delete;
  Span& operator=(const Span&) = delete;
  Span(Span&&) = delete;
  Span& operator=(Span&&) = delete;
  ~Span() = default;
  MemorySource source;
  Reader in;
};

void put_channel(Writer& w, Channel c, const Telemetry& t) {
  const auto n = static_cast<std::size_t>(t.joints);
  switch (c) {
    case Channel::kFrame: w.u64(t.frame); return;
    case Channel::kTime: w.f64(t.time); return;
    case Channel::kMode: w.u8(t.mode); return;
    case Channel::kFaults: w.u32(t.faults); return;
    case Channel::kStatus: w.u8(t.status); return;
    case Channel::kActiveCommand: w.u32(static_cast<std::uint32_t>(t.command_active)); return;
    case Channel::kQueued: w.u8(t.commands_queued); return;
    case Channel::kEePosition:
      for (double v : t.ee_position) w.f64(v);
      return;
    case Channel::kTargetPosition:
      for (double v : t.target_position) w.f64(v);
      return;
    case Channel::kPositionError: w.f64(t.position_error); return;
    case Channel::kOrientationError: w.f64(t.orientation_error); return;
    case Channel::kJointRate:
      for (std::size_t i = 0; i < n; ++i) w.f64(t.joint_rate[i]);
      return;
    case Channel::kJointRateLimit:
      for (std::size_t i = 0; i < n; ++i) w.f64(t.joint_rate_limit[i]);
      return;
    case Channel::kJointCommand:
      for (std::size_t i = 0; i < n; ++i) w.f64(t.joint_command[i]);
      return;
    case Channel::kBusLoad: w.f64(t.bus_load); return;
  }
}

void get_channel(Reader& r, Channel c, Telemetry& t) {
  const auto n = static_cast<std::size_t>(t.joints);
  switch (c) {
    case Channel::kFrame: t.frame = r.u64(); return;
    case Channel::kTime: t.time = r.f64(); return;
    case Channel::kMode: t.mode = r.u8(); return;
    case Channel::kFaults: t.faults = r.u32(); return;
    case Channel::kStatus: t.status = r.u8(); return;
    case Channel::kActiveCommand: t.command_active = static_cast<std::int32_t>(r.u32()); return;
    case Channel::kQueued: t.commands_queued = r.u8(); return;
    case Channel::kEePosition:
      for (double& v : t.ee_position) v = r.f64();
      return;
    case Channel::kTargetPosition:
      for (double& v : t.target_position) v = r.f64();
      return;
    case Channel::kPositionError: t.position_error = r.f64(); return;
    case Channel::kOrientationError: t.orientation_error = r.f64(); return;
    case Channel::kJointRate:
      for (std::size_t i = 0; i < n; ++i) t.joint_rate[i] = r.f64();
      return;
    case Channel::kJointRateLimit:
      for (std::size_t i = 0; i < n; ++i) t.joint_rate_limit[i] = r.f64();
      return;
    case Channel::kJointCommand:
      for (std::size_t i = 0; i < n; ++i) t.joint_command[i] = r.f64();
      return;
    case Channel::kBusLoad: t.bus_load = r.f64(); return;
  }
}

constexpr std::size_t kGotoPayload = 1 + 24 + 1 + 32 + 24 + 8 + 8;  // after the command id

}  // namespace

bool encode_telemetry(const Telemetry& t, std::uint32_t sequence, Datagram& out) {
  if (t.joints < 1 || t.joints > Telemetry::kMaxJoints) return false;
  Writer w(out);
  w.header(Kind::kTelemetry, sequence);
  w.u8(static_cast<std::uint8_t>(t.joints));
  for (const Channel c : kChannels) put_channel(w, c, t);
  return w.ok();
}

bool decode_telemetry(const std::uint8_t* data, std::size_t size, Telemetry& out) {
  Header h;
  if (!decode_header(data, size, h) || h.magic != kMagic || h.version != kVersion || h.kind != Kind::kTelemetry)
    return false;
  Span span(data + kHeaderSize, size - kHeaderSize);
  Reader& r = span.in;
  out = Telemetry{};
  out.joints = r.u8();
  if (out.joints < 1 || out.joints > Telemetry::kMaxJoints) return false;
  for (const Channel c : kChannels) get_channel(r, c, out);
  return r.ok() && span.source.remaining() == 0;
}

bool encode_fault_event(const fault::FaultEvent& e, std::uint32_t sequence, Datagram& out) {
  Writer w(out);
  w.header(Kind::kEvent, sequence);
  w.u64(e.sequence);
  w.u64(e.frame);
  w.u8(1);
  w.u8(e.fault == fault::Fault::kCount ? 255 : static_cast<std::uint8_t>(e.fault));
  w.u8(static_cast<std::uint8_t>(e.source));
  w.u8(static_cast<std::uint8_t>(e.mode));
  w.f64(e.value);
  return w.ok();
}

bool encode_command_event(const CommandEvent& e, std::uint32_t sequence, Datagram& out) {
  Writer w(out);
  w.header(Kind::kEvent, sequence);
  w.u64(e.sequence);
  w.u64(e.frame);
  w.u8(2);
  w.u8(static_cast<std::uint8_t>(e.kind));
  w.u8(static_cast<std::uint8_t>(e.command));
  w.u8(static_cast<std::uint8_t>(e.source));
  w.u32(e.command_sequence);
  w.u8(static_cast<std::uint8_t>(e.reason));
  return w.ok();
}

bool encode_ack(const CommandResult& r, CommandId id, std::uint32_t sequence, Datagram& out) {
  Writer w(out);
  w.header(Kind::kAck, sequence);
  w.u32(r.sequence);
  w.u8(static_cast<std::uint8_t>(id));
  w.u8(static_cast<std::uint8_t>(r.reason));
  return w.ok();
}

bool encode_command(const Command& c, Datagram& out) {
  Writer w(out);
  w.header(Kind::kCommand, c.sequence);
  w.u8(static_cast<std::uint8_t>(c.id));
  if (c.id == CommandId::kGoto) {
    const GotoArgs& g = c.go;
    w.u8(static_cast<std::uint8_t>(g.frame));
    for (double v : g.position) w.f64(v);
    w.u8(g.keep_orientation ? 1 : 0);
    for (double v : g.orientation_wxyz) w.f64(v);
    for (double v : g.rotation_axis) w.f64(v);
    w.f64(g.rotation_angle);
    w.f64(g.duration_s);
  }
  return w.ok();
}

bool decode_header(const std::uint8_t* data, std::size_t size, Header& out) {
  if (data == nullptr || size < kHeaderSize) return false;
  Span span(data, size);
  Reader& r = span.in;
  out.magic = r.u16();
  out.version = r.u8();
  out.kind = static_cast<Kind>(r.u8());
  out.sequence = r.u32();
  return r.ok();
}

DecodeError decode_command(const std::uint8_t* data, std::size_t size, Command& out, std::uint32_t& sequence) {
  Header h;
  if (!decode_header(data, size, h)) return DecodeError::kShort;
  if (h.magic != kMagic || h.version != kVersion) return DecodeError::kNotOurs;
  sequence = h.sequence;
  if (h.kind != Kind::kCommand) return DecodeError::kNotACommand;
  Span span(data + kHeaderSize, size - kHeaderSize);
  Reader& r = span.in;
  out = Command{};
  out.source = CommandSource::kGround;
  out.sequence = h.sequence;
  const std::uint8_t id = r.u8();
  if (!r.ok()) return DecodeError::kTruncated;
  if (id < 1 || id > kCommandIdMax) return DecodeError::kUnknownCommand;
  out.id = static_cast<CommandId>(id);
  const std::size_t want = out.id == CommandId::kGoto ? kGotoPayload : 0;
  if (span.source.remaining() != want) return DecodeError::kTruncated;
  if (out.id != CommandId::kGoto) return DecodeError::kOk;
  GotoArgs& g = out.go;
  // An unknown frame value is kept as it is: the controller's check refuses it as malformed.
  g.frame = static_cast<GotoFrame>(r.u8());
  for (double& v : g.position) v = r.f64();
  g.keep_orientation = r.u8() != 0;
  for (double& v : g.orientation_wxyz) v = r.f64();
  for (double& v : g.rotation_axis) v = r.f64();
  g.rotation_angle = r.f64();
  g.duration_s = r.f64();
  return r.ok() ? DecodeError::kOk : DecodeError::kTruncated;
}

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kOk: return "ok";
    case DecodeError::kShort: return "short";
    case DecodeError::kNotOurs: return "not_ours";
    case DecodeError::kNotACommand: return "not_a_command";
    case DecodeError::kUnknownCommand: return "unknown_command";
    case DecodeError::kTruncated: return "truncated";
  }
  return "unknown";
}

Refusal refusal_of(DecodeError e) {
  switch (e) {
    case DecodeError::kOk: return Refusal::kAccepted;
    case DecodeError::kUnknownCommand: return Refusal::kUnknownCommand;
    case DecodeError::kShort:
    case DecodeError::kNotOurs:
    case DecodeError::kNotACommand:
    case DecodeError::kTruncated: return Refusal::kMalformed;
  }
  return Refusal::kMalformed;
}

}  // namespace ff::app::ground
