// The ground link's decoders (firmware/app/ground_protocol.hpp) and the controller's command
// intake behind them. The input is a sequence of datagrams, each a length byte and that many
// bytes, decoded with decode_command() and, when it decodes, submitted to a controller (the paper
// robot at rest on the lockstep port, re-initialised and stepped once per input). Properties:
//   - decode_command() says kOk exactly when the datagram is at least a header long, has the
//     magic, version 1, kind 3, a command id of FF_COMMANDS and exactly that command's length;
//     kShort exactly below the header's length; the sequence it returns is the header's whenever
//     the magic and version are right;
//   - a decoded command is from the ground link with the header's sequence, and encode_command()
//     writes the same bytes back (keep_orientation as 0 or 1);
//   - every submission returns a reason of FF_COMMAND_REFUSALS and its sequence; the controller's
//     counts add up (submitted = accepted + every refusal) and its log has one accepted or refused
//     event per submission, in order, with the command's sequence; the goto queue never exceeds
//     its capacity and grows only by an accepted goto;
//   - decode_telemetry() of the same bytes never reads past them and, when it accepts them,
//     encode_telemetry() of what it read writes them back.
#include <array>
#include <cstring>
#include <string>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/ground_protocol.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "fuzz_common.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace app = ff::app;
namespace ground = ff::app::ground;

namespace {

struct Rig {
  Rig() : port(3), controller(ff::test::paper_robot(), config(), ff::executive::Ports{&port, &port, nullptr}) {}
  static app::ControllerConfig<3> config() {
    app::ControllerConfig<3> c;
    c.executive = ff::test::paper_executive_config(ff::executive::InputMode::kVelocity);
    c.faults.velocity_max = Eigen::Vector3d::Constant(2.0);
    return c;
  }
  void start() {
    (void)controller.init();
    std::array<ff::hal::JointMeasurement, 3> m{};
    const double q[3] = {0.785398, -1.570796, 0.785398};
    for (std::size_t i = 0; i < 3; ++i) {
      m[i].position_rad = q[i];
      m[i].health = ff::hal::JointHealth::kOk;
    }
    port.publish_joints(m);
    ff::hal::BaseNavState nav;
    nav.health = ff::hal::NavHealth::kOk;
    port.publish_navigation(nav);
    controller.begin_cycle(0);
    controller.receive();
    (void)controller.compute();
    controller.begin_cycle(1'000'000);  // a new cycle's intake
  }
  ff::hal::sim::LockstepPort port;
  app::Controller<3> controller;
};

std::size_t expected_length(std::uint8_t id) {
  return ground::kHeaderSize + 1 + (id == static_cast<std::uint8_t>(app::CommandId::kGoto) ? 1 + 24 + 1 + 32 + 24 + 8 + 8 : 0);
}

void check_decode(const std::uint8_t* d, std::size_t n, Rig& rig) {
  app::Command c;
  std::uint32_t seq = 0xFFFFFFFFu;
  const ground::DecodeError e = ground::decode_command(d, n, c, seq);
  const bool header = n >= ground::kHeaderSize;
  const bool ours = header && d[0] == 0x46 && d[1] == 0x46 && d[2] == ground::kVersion;
  const bool is_command = ours && d[3] == static_cast<std::uint8_t>(ground::Kind::kCommand);
  const std::uint8_t id = n > ground::kHeaderSize ? d[ground::kHeaderSize] : 0;
  const bool known = id >= 1 && id <= app::kCommandIdMax;
  const bool ok = is_command && n > ground::kHeaderSize && known && n == expected_length(id);
  FF_PROPERTY((e == ground::DecodeError::kOk) == ok, "decode said " + std::string(ground::to_string(e)) +
                                                         " for a datagram of " + std::to_string(n) + " bytes");
  FF_PROPERTY((e == ground::DecodeError::kShort) == !header, "kShort iff shorter than the header");
  if (ours) {
    const std::uint32_t hs = static_cast<std::uint32_t>(d[4]) | (static_cast<std::uint32_t>(d[5]) << 8) |
                             (static_cast<std::uint32_t>(d[6]) << 16) | (static_cast<std::uint32_t>(d[7]) << 24);
    FF_PROPERTY(seq == hs, "the sequence is the header's");
  }
  if (e != ground::DecodeError::kOk) return;
  FF_PROPERTY(c.source == app::CommandSource::kGround && c.sequence == seq, "a ground command with the header's sequence");
  ground::Datagram back;
  FF_PROPERTY(ground::encode_command(c, back), "a decoded command encodes");
  FF_PROPERTY(back.size == n, "the same length back");
  for (std::size_t i = 0; i < n; ++i) {
    const bool keep_byte = id == static_cast<std::uint8_t>(app::CommandId::kGoto) && i == ground::kHeaderSize + 1 + 1 + 24;
    const std::uint8_t want = keep_byte ? (d[i] != 0 ? 1 : 0) : d[i];
    FF_PROPERTY(back.bytes[i] == want, "byte " + std::to_string(i) + " differs after a round trip");
  }

  const app::CommandCounters before = rig.controller.command_counters();
  const std::uint64_t events = rig.controller.command_log().total();
  const std::size_t queued = rig.controller.queued_commands();
  const app::CommandResult r = rig.controller.submit(c);
  const int code = static_cast<int>(r.reason);
  FF_PROPERTY(code >= 0 && code < app::kRefusalCount && std::string(app::to_string(r.reason)) != "unknown",
              "a reason of FF_COMMAND_REFUSALS");
  FF_PROPERTY(r.sequence == c.sequence, "the result carries the command's sequence");
  const app::CommandCounters& after = rig.controller.command_counters();
  std::uint64_t refused = 0;
  for (const std::uint64_t k : after.refused) refused += k;
  FF_PROPERTY(after.submitted == before.submitted + 1 && after.submitted == after.accepted + refused,
              "submitted = accepted + refused");
  const app::CommandLog& log = rig.controller.command_log();
  FF_PROPERTY(log.total() >= events + 1, "an event per submission");
  const app::CommandEvent* ev = log.find(events);
  FF_PROPERTY(ev != nullptr && ev->command_sequence == c.sequence &&
                  ev->kind == (r.accepted() ? app::CommandEventKind::kAccepted : app::CommandEventKind::kRefused) &&
                  ev->reason == r.reason,
              "the submission's event is the next one, with its outcome");
  const std::size_t q = rig.controller.queued_commands();
  FF_PROPERTY(q <= app::CommandQueue::kCapacity, "the queue within its capacity");
  const bool queued_goto = r.accepted() && c.id == app::CommandId::kGoto;
  FF_PROPERTY(q == queued + (queued_goto ? 1 : 0) || (!queued_goto && q <= queued),
              "the queue grows only by an accepted goto");
}

void check_telemetry(const std::uint8_t* d, std::size_t n) {
  ground::Telemetry t;
  if (!ground::decode_telemetry(d, n, t)) return;
  ground::Datagram back;
  const std::uint32_t seq = static_cast<std::uint32_t>(d[4]) | (static_cast<std::uint32_t>(d[5]) << 8) |
                            (static_cast<std::uint32_t>(d[6]) << 16) | (static_cast<std::uint32_t>(d[7]) << 24);
  FF_PROPERTY(ground::encode_telemetry(t, seq, back), "decoded telemetry encodes");
  FF_PROPERTY(back.size == n && std::memcmp(back.bytes.data(), d, n) == 0, "telemetry round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Rig rig;
  rig.start();
  std::size_t pos = 0;
  for (int k = 0; k < 16 && pos < size; ++k) {
    const std::size_t len = data[pos++];
    const std::size_t n = len < size - pos ? len : size - pos;
    check_decode(data + pos, n, rig);
    check_telemetry(data + pos, n);
    pos += n;
  }
  return 0;
}
