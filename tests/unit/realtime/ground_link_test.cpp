// The ground link over loopback UDP: a controller (the paper robot at rest on the lockstep port)
// stepped by the test as the real-time loop would, and a ground socket on the other side. Checks
// what arrives (decimated telemetry with consecutive sequence numbers, events, acknowledgements
// with their reasons) and the counts of what was refused or dropped. The waits are bounded
// (seconds) and nothing about timing is asserted.
#include <gtest/gtest.h>

#include <poll.h>

#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/ground_protocol.hpp"
#include "ff/hal/linux/udp_port.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/tools/realtime/ground_link.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::tools::rt {
namespace {

namespace ground = app::ground;

struct Bench {
  Bench() : port(3), controller(test::paper_robot(), config(), executive::Ports{&port, &port, nullptr}) {
    EXPECT_EQ(controller.init(), executive::ExecutiveStatus::kOk);
    EXPECT_TRUE(station.open("127.0.0.1:0", "")) << station.error();
  }
  static app::ControllerConfig<3> config() {
    app::ControllerConfig<3> c;
    c.executive = test::paper_executive_config(executive::InputMode::kVelocity);
    c.executive.path.duration = 100.0;
    return c;
  }
  bool start(double rate_hz, std::size_t out_capacity = 1024) {
    GroundLinkConfig g;
    g.send_to = "127.0.0.1:" + std::to_string(station.local_port());
    g.telemetry_rate_hz = rate_hz;
    g.out_capacity = out_capacity;
    std::string error;
    const bool ok = link.start(g, 1e-3, error);
    EXPECT_TRUE(ok) << error;
    EXPECT_TRUE(to_link.open("127.0.0.1:0", "127.0.0.1:" + std::to_string(link.command_port()))) << to_link.error();
    return ok;
  }
  void frame() {
    std::array<hal::JointMeasurement, 3> m{};
    const double q[3] = {0.785398, -1.570796, 0.785398};
    for (std::size_t i = 0; i < 3; ++i) {
      m[i].position_rad = q[i];
      m[i].stamp_ns = t;
      m[i].health = hal::JointHealth::kOk;
    }
    port.publish_joints(m);
    hal::BaseNavState nav;
    nav.stamp_ns = t;
    nav.health = hal::NavHealth::kOk;
    port.publish_navigation(nav);
    controller.begin_cycle(t);
    controller.receive();
    (void)controller.compute();
    link.after_frame(controller);
    t += 1'000'000;
  }
  void send(const app::Command& c) {
    ground::Datagram d;
    ASSERT_TRUE(ground::encode_command(c, d));
    ASSERT_EQ(to_link.send(d.bytes.data(), d.size), hal::Status::kOk);
  }
  void send_raw(const std::vector<std::uint8_t>& b) { ASSERT_EQ(to_link.send(b.data(), b.size()), hal::Status::kOk); }
  // Waits (at most 3 s) until `done`, stepping a frame every millisecond or so.
  template <typename F>
  bool until(F done) {
    for (int k = 0; k < 3000; ++k) {
      if (done()) return true;
      frame();
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    return done();
  }
  // Every datagram waiting at the station (telemetry, events) and at the command socket (acks).
  void drain() {
    std::array<std::uint8_t, 1024> b{};
    std::size_t n = 0;
    while (station.receive(b.data(), b.size(), n)) {
      ground::Header h;
      ASSERT_TRUE(ground::decode_header(b.data(), n, h));
      if (h.kind == ground::Kind::kTelemetry) {
        ground::Telemetry tel;
        ASSERT_TRUE(ground::decode_telemetry(b.data(), n, tel));
        telemetry.push_back(tel);
        telemetry_sequences.push_back(h.sequence);
      } else if (h.kind == ground::Kind::kEvent) {
        events.emplace_back(b.begin(), b.begin() + static_cast<long>(n));
      }
    }
    while (to_link.receive(b.data(), b.size(), n)) {
      ground::Header h;
      ASSERT_TRUE(ground::decode_header(b.data(), n, h));
      ASSERT_EQ(h.kind, ground::Kind::kAck);
      ASSERT_EQ(n, ground::kHeaderSize + 6);
      const std::uint8_t* q = b.data() + ground::kHeaderSize;  // little-endian on the wire
      const std::uint32_t seq = static_cast<std::uint32_t>(q[0]) | (static_cast<std::uint32_t>(q[1]) << 8) |
                                (static_cast<std::uint32_t>(q[2]) << 16) | (static_cast<std::uint32_t>(q[3]) << 24);
      acks.emplace_back(seq, static_cast<app::Refusal>(b[ground::kHeaderSize + 5]));
      ack_sequences.push_back(h.sequence);
    }
  }
  app::Refusal ack_of(std::uint32_t command_sequence) const {
    for (const auto& [s, r] : acks)
      if (s == command_sequence) return r;
    return static_cast<app::Refusal>(255);
  }

  hal::sim::LockstepPort port;
  app::Controller<3> controller;
  GroundLink link;
  hal::udp::UdpPort station;  // the ground: telemetry and events arrive here
  hal::udp::UdpPort to_link;  // the ground's command socket: acks come back to it
  std::uint64_t t = 0;
  std::vector<ground::Telemetry> telemetry;
  std::vector<std::uint32_t> telemetry_sequences, ack_sequences;
  std::vector<std::vector<std::uint8_t>> events;
  std::vector<std::pair<std::uint32_t, app::Refusal>> acks;
};

app::Command command(app::CommandId id, std::uint32_t seq) {
  app::Command c;
  c.id = id;
  c.sequence = seq;
  c.source = app::CommandSource::kGround;
  c.go.frame = app::GotoFrame::kRelative;
  c.go.position = {0.01, 0.0, 0.0};
  c.go.duration_s = 2.0;
  return c;
}

TEST(GroundLink, TelemetryIsDecimatedAndNumberedAndEveryQueuedOrDroppedOneIsCounted) {
  Bench b;
  ASSERT_TRUE(b.start(100.0));  // every 10th frame
  for (int k = 0; k < 200; ++k) b.frame();
  ASSERT_TRUE(b.until([&] {
    b.drain();
    return b.telemetry.size() >= 20;
  }));
  b.link.flush(b.controller);
  b.link.stop();
  b.drain();
  const GroundLinkCounters& c = b.link.counters();
  EXPECT_EQ(c.telemetry_queued + c.telemetry_dropped, (b.t / 1'000'000 + 9) / 10);
  for (std::size_t i = 1; i < b.telemetry_sequences.size(); ++i)
    EXPECT_EQ(b.telemetry_sequences[i], b.telemetry_sequences[i - 1] + 1) << "telemetry " << i;
  for (std::size_t i = 1; i < b.telemetry.size(); ++i) EXPECT_EQ(b.telemetry[i].frame, b.telemetry[i - 1].frame + 10);
  EXPECT_EQ(b.telemetry.front().joints, 3);
  EXPECT_EQ(b.telemetry.front().mode, 0);
  // The scenario's path is command 0: its accepted and started events.
  EXPECT_GE(b.events.size(), 2u);
}

// At every record: the outer law's frames (0, 10, 20) are encoded with the frame after them, and
// every frame's record goes out once, in order; flush() sends what the last frame deferred.
TEST(GroundLink, EveryRecordGoesOutTheOuterFramesOneFrameLaterAndNoneIsLost) {
  Bench b;
  ASSERT_TRUE(b.start(1000.0));
  for (int k = 0; k < 21; ++k) b.frame();  // frames 0..20: the last one is an outer frame
  EXPECT_EQ(b.link.counters().telemetry_queued.load(), 20u) << "frame 20's record waits for the next frame";
  b.link.flush(b.controller);
  EXPECT_EQ(b.link.counters().telemetry_queued.load(), 21u);
  ASSERT_TRUE(b.until([&] {
    b.drain();
    return b.telemetry.size() >= 21;
  }));
  b.link.stop();
  b.drain();
  ASSERT_GE(b.telemetry.size(), 21u);
  for (std::size_t i = 0; i < 21; ++i) {
    EXPECT_EQ(b.telemetry[i].frame, i);
    EXPECT_EQ(b.telemetry_sequences[i], i);
  }
}

TEST(GroundLink, CommandsAreAcknowledgedWithTheirReasonAndBadDatagramsAreCounted) {
  Bench b;
  ASSERT_TRUE(b.start(50.0));
  b.frame();  // the first outer step: gotos can be checked
  b.send(command(app::CommandId::kGoto, 10));
  b.send(command(app::CommandId::kGoto, 10));   // replayed
  b.send(command(app::CommandId::kAbort, 11));
  b.send(command(static_cast<app::CommandId>(77), 12));  // unknown
  ground::Datagram d;
  ASSERT_TRUE(ground::encode_command(command(app::CommandId::kGoto, 13), d));
  b.send_raw(std::vector<std::uint8_t>(d.bytes.begin(), d.bytes.begin() + static_cast<long>(d.size - 3)));  // truncated
  b.send_raw({0x12, 0x34, 1, 3, 0, 0, 0, 0, 2});  // not ours: no answer
  b.send_raw({0x46});                             // short: no answer
  ASSERT_TRUE(b.until([&] {
    b.drain();
    return b.acks.size() >= 5;
  }));
  EXPECT_EQ(b.ack_of(10), app::Refusal::kAccepted);
  EXPECT_EQ(b.ack_of(11), app::Refusal::kAccepted);
  EXPECT_EQ(b.ack_of(12), app::Refusal::kUnknownCommand);
  EXPECT_EQ(b.ack_of(13), app::Refusal::kMalformed);
  int replayed = 0;
  for (const auto& a : b.acks) replayed += a.first == 10 && a.second == app::Refusal::kReplayed ? 1 : 0;
  EXPECT_EQ(replayed, 1);
  for (std::size_t i = 1; i < b.ack_sequences.size(); ++i) EXPECT_EQ(b.ack_sequences[i], b.ack_sequences[i - 1] + 1);
  const GroundLinkCounters& c = b.link.counters();
  EXPECT_EQ(c.received, 7u);
  EXPECT_EQ(c.commands_decoded, 3u);  // the replay is the controller's refusal, not the decoder's
  EXPECT_EQ(c.decode_refused[static_cast<std::size_t>(ground::DecodeError::kUnknownCommand)], 1u);
  EXPECT_EQ(c.decode_refused[static_cast<std::size_t>(ground::DecodeError::kTruncated)], 1u);
  EXPECT_EQ(c.decode_refused[static_cast<std::size_t>(ground::DecodeError::kNotOurs)], 1u);
  EXPECT_EQ(c.decode_refused[static_cast<std::size_t>(ground::DecodeError::kShort)], 1u);
  EXPECT_EQ(b.controller.queued_commands(), 0u);  // the goto was queued, then the abort dropped it
}

TEST(GroundLink, AFloodIsRefusedBeyondWhatTheControllerTakesPerCycle) {
  Bench b;
  ASSERT_TRUE(b.start(10.0));
  b.frame();
  for (std::uint32_t s = 1; s <= 12; ++s) b.send(command(app::CommandId::kAbort, s));
  // All twelve decoded and waiting before the next frame takes them: eight per frame, four of
  // which the controller takes.
  for (int k = 0; k < 3000 && b.link.counters().commands_decoded < 12; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(b.link.counters().commands_decoded, 12u);
  b.frame();
  b.frame();
  ASSERT_TRUE(b.until([&] {
    b.drain();
    return b.acks.size() >= 12;
  }));
  int accepted = 0, flood = 0;
  for (const auto& a : b.acks) {
    accepted += a.second == app::Refusal::kAccepted ? 1 : 0;
    flood += a.second == app::Refusal::kFlood ? 1 : 0;
  }
  EXPECT_EQ(accepted, 8);  // 4 in each of the two frames
  EXPECT_EQ(flood, 4);     // frame one's 5th to 8th
  EXPECT_EQ(b.controller.command_counters().refused[static_cast<std::size_t>(app::Refusal::kFlood)], 4u);
}

TEST(GroundLink, ABadAddressIsRefusedNamingIt) {
  GroundLink link;
  GroundLinkConfig g;
  g.send_to = "localhost:5700";
  std::string error;
  EXPECT_FALSE(link.start(g, 1e-3, error));
  EXPECT_NE(error.find("not a dotted IPv4 address"), std::string::npos) << error;
  g.send_to = "127.0.0.1:99999";
  EXPECT_FALSE(link.start(g, 1e-3, error));
  EXPECT_NE(error.find("not in 0..65535"), std::string::npos) << error;
  g.send_to = "127.0.0.1:5700";
  g.telemetry_rate_hz = 0.0;
  EXPECT_FALSE(link.start(g, 1e-3, error));
  EXPECT_NE(error.find("must be > 0"), std::string::npos) << error;
}

}  // namespace
}  // namespace ff::tools::rt
