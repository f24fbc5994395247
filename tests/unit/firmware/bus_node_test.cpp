// The controller's own CANopen node (firmware/app/bus_node.hpp) alone on a loopback port: NMT and
// the heartbeat, the SDO server and its aborts, commands by SDO and by RPDO with their sequence
// numbers and results, the TPDO schedule and encoding, EMCY, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <optional>
#include <vector>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::app {
namespace {

namespace co = hal::canopen;
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint8_t kId = 40;

class Capture final : public hal::CanPort {
 public:
  hal::Status send(const hal::CanFrame& f) override {
    if (refuse) return hal::Status::kBusError;
    sent.push_back(f);
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame&) override { return false; }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }
  std::vector<hal::CanFrame> take() {
    std::vector<hal::CanFrame> out;
    out.swap(sent);
    return out;
  }
  std::vector<hal::CanFrame> sent;
  bool refuse = false;

 private:
  hal::CanCounters counters_{};
};

std::vector<hal::CanFrame> with_id(const std::vector<hal::CanFrame>& frames, std::uint32_t id) {
  std::vector<hal::CanFrame> out;
  for (const hal::CanFrame& f : frames)
    if (f.can_id() == id) out.push_back(f);
  return out;
}

hal::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  hal::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

// A node booted and started, with an accept-or-refuse controller behind it.
class NodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    BusNodeConfig c;
    c.node_id = kId;
    c.serial = 77;
    ASSERT_TRUE(node.init(c, &port));
    node.boot(0);
    node.master_operational();
  }
  // Hands every buffered command to the "controller": refused with `refusal` if set, else accepted.
  std::vector<Command> serve(std::uint64_t now = 0) {
    std::vector<Command> got;
    Command c;
    while (node.next_command(now, c)) {
      got.push_back(c);
      node.command_result(CommandResult{refusal.value_or(Refusal::kAccepted), c.sequence}, c);
    }
    return got;
  }
  // An SDO exchange: 0 or the abort code; `value` is set by an upload.
  std::uint32_t sdo(const hal::CanFrame& request, std::uint32_t* value = nullptr) {
    port.take();
    node.on_frame(request, 0);
    serve();
    const std::vector<hal::CanFrame> replies = with_id(port.take(), co::sdo_tx_id(kId));
    if (replies.size() != 1) return 0xFFFFFFFFu;
    const co::SdoMessage m = co::decode_sdo(replies[0]);
    if (m.kind == co::SdoKind::kAbort) return m.value;
    if (value != nullptr) *value = m.value;
    return 0;
  }
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t v, std::uint8_t size) {
    return sdo(co::encode_sdo_download(kId, index, sub, v, size));
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub) {
    std::uint32_t v = 0xDEADBEEF;
    const std::uint32_t code = sdo(co::encode_sdo_upload_request(kId, index, sub), &v);
    EXPECT_EQ(code, 0u) << std::hex << index << ":" << unsigned{sub};
    return v;
  }
  // One cycle with SYNC counter `counter`: begin_cycle, publish(sample); the frames sent.
  std::vector<hal::CanFrame> cycle(std::uint8_t counter, const NodeSample& s = {}) {
    port.take();
    node.begin_cycle(counter, t);
    node.publish(s);
    t += kMs;
    return port.take();
  }

  Capture port;
  BusNode node;
  std::optional<Refusal> refusal;
  std::uint64_t t = kMs;
};

TEST(BusNode, RefusesABadConfiguration) {
  Capture port;
  BusNode n;
  BusNodeConfig c;
  c.node_id = 0;
  EXPECT_FALSE(n.init(c, &port));
  c.node_id = 128;
  EXPECT_FALSE(n.init(c, &port));
  c.node_id = 5;
  c.telemetry_every = 0;
  EXPECT_FALSE(n.init(c, &port));
  c.telemetry_every = 241;
  EXPECT_FALSE(n.init(c, &port));
  c.telemetry_every = 10;
  EXPECT_FALSE(n.init(c, nullptr));
  EXPECT_FALSE(n.enabled());
  EXPECT_TRUE(n.init(c, &port));
  EXPECT_TRUE(n.enabled());
}

TEST(BusNode, BootsPreOperationalStartsWithTheMasterAndSendsItsHeartbeat) {
  Capture port;
  BusNode n;
  BusNodeConfig c;
  c.node_id = kId;
  c.heartbeat_ms = 50;
  ASSERT_TRUE(n.init(c, &port));
  n.boot(0);
  std::vector<hal::CanFrame> f = port.take();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].can_id(), co::heartbeat_id(kId));
  EXPECT_EQ(f[0].data[0], 0x00);  // boot-up
  EXPECT_EQ(n.nmt_state(), co::NmtState::kPreOperational);
  std::vector<std::uint8_t> states;
  for (std::uint64_t ms = 1; ms <= 150; ++ms) {
    if (ms == 60) n.master_operational();
    n.begin_cycle(1, ms * kMs);
    for (const hal::CanFrame& h : with_id(port.take(), co::heartbeat_id(kId))) states.push_back(h.data[0]);
  }
  EXPECT_EQ(states, (std::vector<std::uint8_t>{0x7F, 0x05, 0x05}));  // at 50, 100, 150 ms
}

// tick() alone (the master's start-up, before any SYNC) produces the heartbeat; a new 0x1017 counts
// from the first tick after its write.
TEST(BusNode, TicksProduceTheHeartbeatBeforeAnySyncAndANewPeriodTakesEffectAtOnce) {
  Capture port;
  BusNode n;
  BusNodeConfig c;
  c.node_id = kId;
  c.heartbeat_ms = 50;
  ASSERT_TRUE(n.init(c, &port));
  n.boot(0);
  port.take();
  int beats = 0;
  for (std::uint64_t ms = 1; ms <= 120; ++ms) {
    n.tick(ms * kMs);
    for (const hal::CanFrame& h : with_id(port.take(), co::heartbeat_id(kId))) {
      EXPECT_EQ(h.data[0], 0x7F);
      ++beats;
    }
  }
  EXPECT_EQ(beats, 2);  // 50 and 100 ms
  ASSERT_EQ(n.write_object(0x1017, 0, 5, 2), 0u);
  n.tick(121 * kMs);  // reschedules: the next one at 126 ms
  EXPECT_TRUE(port.take().empty());
  for (std::uint64_t ms = 122; ms <= 126; ++ms) n.tick(ms * kMs);
  EXPECT_EQ(with_id(port.take(), co::heartbeat_id(kId)).size(), 1u);
}

TEST_F(NodeTest, AnExpeditedDownloadWithoutASizeTakesTheObjectsSize) {
  hal::CanFrame f = co::encode_sdo_download(kId, 0x2003, 1, 1, 1);
  f.data[0] = 0x22;  // expedited, size not indicated
  EXPECT_EQ(sdo(f), 0u);
  EXPECT_EQ(read(0x2003, 1), 1u);
  f = co::encode_sdo_download(kId, 0x1017, 0, 250, 2);
  f.data[0] = 0x22;
  EXPECT_EQ(sdo(f), 0u);
  EXPECT_EQ(read(0x1017, 0), 250u);
  f = co::encode_sdo_download(kId, 0x2000, 2, 4, 1);  // an execute without a size
  f.data[0] = 0x22;
  EXPECT_EQ(sdo(f), 0u);
  EXPECT_EQ(read(0x2004, 3), 4u);
}

TEST_F(NodeTest, ATpdoCobIdWithTheNoRtrBitIsTakenAndTheExecuteIsNoPlainObject) {
  EXPECT_EQ(write(0x1800, 1, co::tpdo_id(1, kId) | 0x40000000u, 4), 0u);
  EXPECT_EQ(write(0x1800, 1, co::tpdo_id(1, kId) | 0xC0000000u, 4), 0u);
  EXPECT_EQ(read(0x1800, 1), co::tpdo_id(1, kId) | co::kPdoInvalidBit);
  EXPECT_EQ(node.write_object(0x2000, 2, 1, 1), co::sdo::kAbortCannotStore);
  EXPECT_EQ(read(0x2000, 1), 0u) << "the sequence is untouched";
}

TEST_F(NodeTest, AnswersItsIdentityAndRefusesWhatItDoesNotHave) {
  EXPECT_EQ(read(0x1000, 0), 0u);
  EXPECT_EQ(read(0x1018, 1), kNodeVendorId);
  EXPECT_EQ(read(0x1018, 2), kNodeProductCode);
  EXPECT_EQ(read(0x1018, 4), 77u);
  EXPECT_EQ(read(0x1017, 0), 100u);
  EXPECT_EQ(read(0x1800, 1), co::tpdo_id(1, kId));
  EXPECT_EQ(read(0x1803, 1), co::tpdo_id(4, kId));
  EXPECT_EQ(read(0x1401, 1), co::rpdo_id(2, kId));
  EXPECT_EQ(read(0x1A00, 0), 4u);
  EXPECT_EQ(sdo(co::encode_sdo_upload_request(kId, 0x6040, 0)), co::sdo::kAbortNoObject);
  EXPECT_EQ(sdo(co::encode_sdo_upload_request(kId, 0x1018, 5)), co::sdo::kAbortNoSubindex);
  EXPECT_EQ(sdo(co::encode_sdo_upload_request(kId, 0x2000, 2)), co::sdo::kAbortWriteOnly);
  EXPECT_EQ(write(0x1000, 0, 1, 4), co::sdo::kAbortReadOnly);
  EXPECT_EQ(write(0x1A00, 1, 0, 4), co::sdo::kAbortReadOnly);
  EXPECT_EQ(write(0x1017, 0, 20, 4), co::sdo::kAbortLengthMismatch);
  EXPECT_EQ(write(0x1800, 2, 0, 1), co::sdo::kAbortValueTooLow);
  EXPECT_EQ(write(0x1800, 2, 241, 1), co::sdo::kAbortValueTooHigh);
  EXPECT_EQ(write(0x1800, 1, 0x181, 4), co::sdo::kAbortValueRange);  // another COB-ID
  EXPECT_EQ(write(0x2002, 0, 0, 2), co::sdo::kAbortValueTooLow);
  EXPECT_EQ(write(0x2003, 1, 2, 1), co::sdo::kAbortValueTooHigh);
  // Frames for other nodes, extended frames and SDO replies are not for it.
  node.on_frame(co::encode_sdo_upload_request(kId + 1, 0x1000, 0), 0);
  hal::CanFrame ext = co::encode_sdo_upload_request(kId, 0x1000, 0);
  ext.id |= hal::CanFrame::kExtendedFlag;
  node.on_frame(ext, 0);
  node.on_frame(co::encode_sdo_upload_reply(kId, 0x1000, 0, 0, 4), 0);
  node.on_frame(co::encode_sdo_upload_request(kId, 0x1000, 0), 1);  // another bus
  port.take();
  EXPECT_TRUE(serve().empty());
  EXPECT_TRUE(port.take().empty());
}

TEST_F(NodeTest, ASegmentedSdoRequestIsAbortedAndAShortOneIgnoredBothCounted) {
  hal::CanFrame seg = frame(co::sdo_rx_id(kId), {0x21, 0x01, 0x20, 0x01, 8, 0, 0, 0});  // segmented download
  EXPECT_EQ(sdo(seg), co::sdo::kAbortUnknownCommand);
  hal::CanFrame shorter = co::encode_sdo_upload_request(kId, 0x1000, 0);
  shorter.len = 4;
  EXPECT_EQ(sdo(shorter), 0xFFFFFFFFu) << "no answer";
  EXPECT_EQ(node.counters().bad_frames, 2u);
  EXPECT_EQ(read(0x2005, 4), 2u);
}

TEST_F(NodeTest, AnSdoExecuteSubmitsTheCommandWithTheObjectsArguments) {
  ASSERT_EQ(write(0x2001, 1, static_cast<std::uint32_t>(-250000), 4), 0u);  // -0.25 m
  ASSERT_EQ(write(0x2001, 2, 1500000, 4), 0u);
  ASSERT_EQ(write(0x2001, 3, 0, 4), 0u);
  ASSERT_EQ(write(0x2002, 0, 250, 2), 0u);  // 2.5 s
  ASSERT_EQ(write(0x2003, 1, 1, 1), 0u);    // relative
  ASSERT_EQ(write(0x2003, 2, 0, 1), 0u);    // turn
  ASSERT_EQ(write(0x2003, 10, 500000, 4), 0u);  // 0.5 rad
  ASSERT_EQ(write(0x2000, 1, 7, 2), 0u);
  port.take();
  node.on_frame(co::encode_sdo_download(kId, 0x2000, 2, 1, 1), 0);
  Command c;
  ASSERT_TRUE(node.next_command(0, c));
  EXPECT_TRUE(port.take().empty()) << "the reply waits for the controller's outcome";
  EXPECT_EQ(c.id, CommandId::kGoto);
  EXPECT_EQ(c.source, CommandSource::kBus);
  EXPECT_EQ(c.sequence, 7u);
  EXPECT_EQ(c.go.frame, GotoFrame::kRelative);
  EXPECT_DOUBLE_EQ(c.go.position[0], -0.25);
  EXPECT_DOUBLE_EQ(c.go.position[1], 1.5);
  EXPECT_FALSE(c.go.keep_orientation);
  EXPECT_DOUBLE_EQ(c.go.rotation_axis[2], 1.0);
  EXPECT_DOUBLE_EQ(c.go.orientation_wxyz[0], 1.0);
  EXPECT_DOUBLE_EQ(c.go.rotation_angle, 0.5);
  EXPECT_DOUBLE_EQ(c.go.duration_s, 2.5);
  node.command_result(CommandResult{Refusal::kAccepted, 7}, c);
  const std::vector<hal::CanFrame> reply = port.take();
  ASSERT_EQ(reply.size(), 1u);
  EXPECT_EQ(co::decode_sdo(reply[0]).kind, co::SdoKind::kDownloadReply);
  EXPECT_EQ(read(0x2004, 1), 7u);
  EXPECT_EQ(read(0x2004, 2), 0u);
  EXPECT_EQ(read(0x2004, 3), 1u);
}

TEST_F(NodeTest, ARefusedExecuteIsAbortedWithTheCodeOfItsReasonAndTheReasonIsKept) {
  struct Case {
    Refusal r;
    std::uint32_t code;
  };
  const Case cases[] = {{Refusal::kMalformed, co::sdo::kAbortValueRange},
                        {Refusal::kNotFinite, co::sdo::kAbortValueRange},
                        {Refusal::kOutOfWorkspace, co::sdo::kAbortValueRange},
                        {Refusal::kOverDriveLimits, co::sdo::kAbortValueRange},
                        {Refusal::kUnknownCommand, co::sdo::kAbortValueRange},
                        {Refusal::kWrongMode, co::sdo::kAbortDeviceState},
                        {Refusal::kFaultPresent, co::sdo::kAbortDeviceState},
                        {Refusal::kNotRunning, co::sdo::kAbortDeviceState},
                        {Refusal::kNoDriveControl, co::sdo::kAbortDeviceState},
                        {Refusal::kQueueFull, co::sdo::kAbortCannotStore},
                        {Refusal::kReplayed, co::sdo::kAbortCannotStore},
                        {Refusal::kFlood, co::sdo::kAbortCannotStore}};
  std::uint16_t seq = 1;
  for (const Case& k : cases) {
    SCOPED_TRACE(to_string(k.r));
    refusal = k.r;
    ASSERT_EQ(write(0x2000, 1, seq, 2), 0u);
    EXPECT_EQ(write(0x2000, 2, 4, 1), k.code);
    refusal.reset();
    EXPECT_EQ(read(0x2004, 2), static_cast<std::uint32_t>(k.r));
    EXPECT_EQ(read(0x2004, 3), 4u);
    ++seq;
  }
  EXPECT_EQ(node.counters().refused, std::size(cases));
  EXPECT_EQ(write(0x2000, 2, 4, 2), co::sdo::kAbortLengthMismatch);
}

TEST_F(NodeTest, AGotoByRpdoTakesRpdo1sXyAndRpdo2sZDurationAndSequence) {
  std::uint8_t b[8];
  co::put_i32(b, 1000000);
  co::put_i32(b + 4, -2000000);
  node.on_frame(frame(co::rpdo_id(1, kId), {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]}), 0);
  co::put_i32(b, 3);
  co::put_u16(b + 4, 500);
  co::put_u16(b + 6, 42);
  node.on_frame(frame(co::rpdo_id(2, kId), {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]}), 0);
  port.take();
  const std::vector<Command> got = serve();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, CommandId::kGoto);
  EXPECT_EQ(got[0].sequence, 42u);
  EXPECT_EQ(got[0].go.frame, GotoFrame::kAbsolute);
  EXPECT_TRUE(got[0].go.keep_orientation);
  EXPECT_DOUBLE_EQ(got[0].go.position[0], 1.0);
  EXPECT_DOUBLE_EQ(got[0].go.position[1], -2.0);
  EXPECT_DOUBLE_EQ(got[0].go.position[2], 3e-6);
  EXPECT_DOUBLE_EQ(got[0].go.duration_s, 5.0);
  EXPECT_TRUE(with_id(port.take(), co::sdo_tx_id(kId)).empty()) << "an RPDO is not answered";
  EXPECT_EQ(read(0x2004, 1), 42u);
  EXPECT_EQ(read(0x2002, 0), 500u);
  // A zero duration goes to the controller as such (to be refused as malformed).
  co::put_u16(b + 4, 0);
  co::put_u16(b + 6, 43);
  node.on_frame(frame(co::rpdo_id(2, kId), {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]}), 0);
  const std::vector<Command> zero = serve();
  ASSERT_EQ(zero.size(), 1u);
  EXPECT_EQ(zero[0].go.duration_s, 0.0);
  // A short RPDO, and RPDOs in pre-operational, do nothing.
  node.on_frame(frame(co::rpdo_id(2, kId), {1, 2, 3}), 0);
  EXPECT_TRUE(serve().empty());
  EXPECT_EQ(node.counters().bad_frames, 1u);
  node.on_frame(co::encode_nmt(co::NmtCommand::kEnterPreOperational, kId), 0);
  co::put_u16(b + 6, 44);
  node.on_frame(frame(co::rpdo_id(2, kId), {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]}), 0);
  EXPECT_TRUE(serve().empty());
}

TEST_F(NodeTest, SequenceNumbersAreSixteenBitSerialNumbersUnwrappedForTheController) {
  std::uint32_t last = 0;
  const auto submit = [&](std::uint16_t s) {
    EXPECT_EQ(write(0x2000, 1, s, 2), 0u);
    node.on_frame(co::encode_sdo_download(kId, 0x2000, 2, 2, 1), 0);
    Command c;
    EXPECT_TRUE(node.next_command(0, c));
    node.command_result(CommandResult{c.sequence > last ? Refusal::kAccepted : Refusal::kReplayed, c.sequence}, c);
    if (c.sequence > last) last = c.sequence;
    return c.sequence;
  };
  EXPECT_EQ(submit(65530), 65530u);  // the first: as it is
  EXPECT_EQ(submit(65535), 65535u);
  EXPECT_EQ(submit(3), 65539u);      // wrapped: 4 ahead
  EXPECT_EQ(submit(3), 65539u);      // the same again: passed on as the last, i.e. replayed
  EXPECT_EQ(submit(65534), 65539u);  // behind
  EXPECT_EQ(read(0x2004, 1), 65534u) << "the result names the number the bus sent";
  EXPECT_EQ(submit(3 + 32767), 65539u + 32767u);  // the farthest ahead that is still newer
  EXPECT_EQ(submit(static_cast<std::uint16_t>(3 + 32767 + 32768)), 65539u + 32767u);  // half way round: not newer
}

TEST_F(NodeTest, TpdosGoOutAtTheirSyncStartAndEveryNthSyncWithTheSampleInWireUnits) {
  NodeSample s;
  s.mode = 1;
  s.faults = 0x00012345;
  s.queued = 2;
  s.active_source = 2;
  s.ee_position = {1.234567, -0.5, 0.0000015};
  const double h = std::sqrt(0.5);
  s.ee_quaternion = {-h, 0.0, 0.0, -h};  // w < 0: sent as its negation
  s.position_error = 0.0123456;
  s.orientation_error = 0.5;
  std::vector<std::vector<hal::CanFrame>> per_cycle;
  for (int k = 0; k < 30; ++k) per_cycle.push_back(cycle(static_cast<std::uint8_t>(k % 10 + 1), s));
  for (int p = 0; p < kNodeTpdos; ++p) {
    std::vector<int> when;
    for (int k = 0; k < 30; ++k)
      if (!with_id(per_cycle[static_cast<std::size_t>(k)], co::tpdo_id(p + 1, kId)).empty()) when.push_back(k % 10 + 1);
    EXPECT_EQ(when, (std::vector<int>(3, kNodeTpdoSyncStart[p]))) << "TPDO" << p + 1;
  }
  const hal::CanFrame t1 = with_id(per_cycle[2], co::tpdo_id(1, kId)).at(0);
  const hal::CanFrame t2 = with_id(per_cycle[3], co::tpdo_id(2, kId)).at(0);
  const hal::CanFrame t3 = with_id(per_cycle[4], co::tpdo_id(3, kId)).at(0);
  const hal::CanFrame t4 = with_id(per_cycle[5], co::tpdo_id(4, kId)).at(0);
  for (const hal::CanFrame* f : {&t1, &t2, &t3, &t4}) EXPECT_EQ(f->len, 8);
  EXPECT_EQ(t1.data[0], 1);
  EXPECT_EQ(co::get_u32(&t1.data[4]), 0x00012345u);
  EXPECT_EQ(co::get_i32(&t2.data[0]), 1234567);
  EXPECT_EQ(co::get_i32(&t2.data[4]), -500000);
  EXPECT_EQ(co::get_i32(&t3.data[0]), 2);  // 1.5 µm rounds to 2
  EXPECT_EQ(co::get_u16(&t3.data[4]), 1235);  // 12.3456 mm in 10 µm
  EXPECT_EQ(co::get_u16(&t3.data[6]), 5000);
  EXPECT_EQ(co::get_i16(&t4.data[0]), 0);
  EXPECT_EQ(co::get_i16(&t4.data[4]), static_cast<std::int16_t>(std::lround(h * 32768)));
  EXPECT_EQ(t4.data[6], 2);
  EXPECT_EQ(t4.data[7], 2);
  // The SDO view of the same sample.
  EXPECT_EQ(read(0x2101, 1), 1234567u);
  EXPECT_EQ(read(0x2102, 1), 1235u);
  EXPECT_EQ(read(0x2100, 3), 0x00012345u);
  // Errors beyond the field saturate.
  s.position_error = 1.0;
  s.orientation_error = std::nan("");
  cycle(1, s);
  EXPECT_EQ(read(0x2102, 1), 0xFFFFu);
  EXPECT_EQ(read(0x2102, 2), 0xFFFFu);
}

TEST_F(NodeTest, TheTransmissionTypeAndTheValidBitSetTheRateAndStopATpdo) {
  ASSERT_EQ(write(0x1801, 2, 1, 1), 0u);  // TPDO2 every SYNC
  ASSERT_EQ(write(0x1802, 1, co::tpdo_id(3, kId) | co::kPdoInvalidBit, 4), 0u);  // TPDO3 off
  int tpdo2 = 0, tpdo3 = 0;
  for (int k = 0; k < 20; ++k) {
    const std::vector<hal::CanFrame> f = cycle(static_cast<std::uint8_t>(k % 10 + 1));
    tpdo2 += static_cast<int>(with_id(f, co::tpdo_id(2, kId)).size());
    tpdo3 += static_cast<int>(with_id(f, co::tpdo_id(3, kId)).size());
  }
  EXPECT_EQ(tpdo2, 17);  // from its start value 4 on: cycles 4..20
  EXPECT_EQ(tpdo3, 0);
  EXPECT_EQ(read(0x1802, 1), co::tpdo_id(3, kId) | co::kPdoInvalidBit);
}

// An NMT stop served between the SYNC and publish() holds back the TPDO due in that cycle.
TEST_F(NodeTest, AStopBetweenTheSyncAndThePublishHoldsBackTheDueTpdo) {
  port.take();
  node.begin_cycle(3, t);  // TPDO1 is due
  node.on_frame(co::encode_nmt(co::NmtCommand::kStop, kId), 0);
  EXPECT_TRUE(serve().empty());
  node.publish(NodeSample{});
  EXPECT_TRUE(with_id(port.take(), co::tpdo_id(1, kId)).empty());
}

TEST_F(NodeTest, NmtStopSilencesAllButTheHeartbeatAndResetRestoresTheDefaults) {
  ASSERT_EQ(write(0x1800, 2, 1, 1), 0u);
  node.on_frame(co::encode_nmt(co::NmtCommand::kStop, kId), 0);
  EXPECT_TRUE(serve().empty());
  std::vector<hal::CanFrame> sent;
  for (int k = 0; k < 200; ++k)
    for (const hal::CanFrame& f : cycle(static_cast<std::uint8_t>(k % 10 + 1))) sent.push_back(f);
  ASSERT_FALSE(sent.empty());
  for (const hal::CanFrame& f : sent) {
    EXPECT_EQ(f.can_id(), co::heartbeat_id(kId));
    EXPECT_EQ(f.data[0], 0x04);
  }
  EXPECT_EQ(sdo(co::encode_sdo_upload_request(kId, 0x1000, 0)), 0xFFFFFFFFu) << "no SDO in Stopped";
  node.on_frame(co::encode_nmt(co::NmtCommand::kStart, 0), 0);  // to all nodes
  serve();
  EXPECT_FALSE(with_id(cycle(3), co::tpdo_id(1, kId)).empty());
  node.on_frame(co::encode_nmt(co::NmtCommand::kResetCommunication, kId), 0);
  serve();
  const std::vector<hal::CanFrame> boot = port.take();
  ASSERT_EQ(boot.size(), 1u);
  EXPECT_EQ(boot[0].can_id(), co::heartbeat_id(kId));
  EXPECT_EQ(boot[0].data[0], 0x00);
  EXPECT_EQ(node.nmt_state(), co::NmtState::kPreOperational);
  EXPECT_EQ(read(0x1800, 2), 10u);
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(with_id(cycle(static_cast<std::uint8_t>(k % 10 + 1)), co::tpdo_id(1, kId)).empty());
  // NMT for another node is not for it.
  node.on_frame(co::encode_nmt(co::NmtCommand::kStart, kId + 1), 0);
  serve();
  EXPECT_EQ(node.nmt_state(), co::NmtState::kPreOperational);
}

TEST_F(NodeTest, EachFaultKindIsAnnouncedOnceByEmcyAndTheReturnToNominalResetsIt) {
  const auto emcys = [](const std::vector<hal::CanFrame>& f) {
    std::vector<co::Emergency> out;
    for (const hal::CanFrame& e : with_id(f, co::emcy_id(kId))) {
      std::uint8_t n = 0;
      co::Emergency m;
      EXPECT_TRUE(co::decode_emcy(e, n, m));
      out.push_back(m);
    }
    return out;
  };
  NodeSample s;
  EXPECT_TRUE(emcys(cycle(9, s)).empty());
  s.mode = 1;
  s.faults = (1u << 0) | (1u << 7);  // two at once: one per cycle
  std::vector<co::Emergency> a = emcys(cycle(10, s));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].error_code, kNodeEmcyFaultBase + 0);
  EXPECT_EQ(a[0].error_register, 0x01);
  EXPECT_EQ(a[0].manufacturer[0], 0);
  EXPECT_EQ(a[0].manufacturer[1], 1);
  a = emcys(cycle(1, s));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].error_code, kNodeEmcyFaultBase + 7);
  EXPECT_EQ(read(0x1001, 0), 1u);
  s.faults = 0;
  EXPECT_TRUE(emcys(cycle(2, s)).empty());
  s.faults = 1u << 0;  // again, before nominal: already announced
  EXPECT_TRUE(emcys(cycle(3, s)).empty());
  s.mode = 3;  // disabled: a new fault is in TPDO1's mask only
  s.faults = 1u << 6;
  EXPECT_TRUE(emcys(cycle(4, s)).empty());
  s.mode = 0;
  s.faults = 0;
  a = emcys(cycle(4, s));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].error_code, co::emcy::kNoError);
  EXPECT_EQ(read(0x1001, 0), 0u);
  EXPECT_TRUE(emcys(cycle(5, s)).empty());
  EXPECT_EQ(node.counters().emcy_sent, 3u);
  // Two faults at once, and back to nominal before the second's EMCY went out: the reset follows
  // the one that did.
  s.mode = 1;
  s.faults = (1u << 2) | (1u << 3);
  EXPECT_EQ(emcys(cycle(6, s)).size(), 1u);
  s.mode = 0;
  s.faults = 0;
  a = emcys(cycle(7, s));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].error_code, co::emcy::kNoError);
  // A fault that never got its EMCY out (back to nominal in the same frame) gets no reset either.
  EXPECT_TRUE(emcys(cycle(8, s)).empty());
}

TEST_F(NodeTest, AFullRingDropsAndCountsAndASendFailureIsCounted) {
  for (int i = 0; i < 40; ++i) node.on_frame(co::encode_sdo_upload_request(kId, 0x1000, 0), 0);
  port.take();
  serve();
  EXPECT_EQ(with_id(port.take(), co::sdo_tx_id(kId)).size(), 16u);
  EXPECT_EQ(node.counters().dropped, 24u);
  port.refuse = true;
  cycle(3);
  EXPECT_EQ(node.counters().send_failures, 1u);  // TPDO1
}

}  // namespace
}  // namespace ff::app
