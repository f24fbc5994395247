// The CiA 301/402 codec: the exact bytes of every frame type.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::hal::canopen {
namespace {

std::vector<std::uint8_t> bytes(const CanFrame& f) { return {f.data.begin(), f.data.begin() + f.len}; }
using B = std::vector<std::uint8_t>;

TEST(CobId, PredefinedConnectionSet) {
  EXPECT_EQ(emcy_id(5), 0x085u);
  EXPECT_EQ(tpdo_id(1, 1), 0x181u);
  EXPECT_EQ(tpdo_id(2, 3), 0x283u);
  EXPECT_EQ(tpdo_id(4, 0x7F), 0x4FFu);
  EXPECT_EQ(rpdo_id(1, 2), 0x202u);
  EXPECT_EQ(rpdo_id(2, 2), 0x302u);
  EXPECT_EQ(sdo_tx_id(3), 0x583u);
  EXPECT_EQ(sdo_rx_id(3), 0x603u);
  EXPECT_EQ(heartbeat_id(32), 0x720u);
  const CobId t = classify(0x382);
  EXPECT_EQ(t.service, Service::kTpdo);
  EXPECT_EQ(t.pdo, 3);
  EXPECT_EQ(t.node, 2);
  EXPECT_EQ(classify(0x080).service, Service::kSync);
  EXPECT_EQ(classify(0x081).service, Service::kEmcy);
  EXPECT_EQ(classify(0x000).service, Service::kNmt);
  EXPECT_EQ(classify(0x601).service, Service::kSdoRx);
  EXPECT_EQ(classify(0x701).service, Service::kHeartbeat);
  EXPECT_EQ(classify(0x680).service, Service::kOther);
}

TEST(Nmt, StartAllAndResetNode) {
  const CanFrame f = encode_nmt(NmtCommand::kStart, 0);
  EXPECT_EQ(f.id, 0x000u);
  EXPECT_EQ(bytes(f), (B{0x01, 0x00}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::kResetNode, 3)), (B{0x81, 0x03}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::kEnterPreOperational, 0)), (B{0x80, 0x00}));
  NmtCommand cs{};
  std::uint8_t node = 9;
  ASSERT_TRUE(decode_nmt(encode_nmt(NmtCommand::kResetCommunication, 7), cs, node));
  EXPECT_EQ(cs, NmtCommand::kResetCommunication);
  EXPECT_EQ(node, 7);
  CanFrame bad = encode_nmt(NmtCommand::kStart, 0);
  bad.data[0] = 0x55;
  EXPECT_FALSE(decode_nmt(bad, cs, node));
}

TEST(Sync, WithAndWithoutCounter) {
  const CanFrame plain = encode_sync(0);
  EXPECT_EQ(plain.id, 0x080u);
  EXPECT_EQ(plain.len, 0);
  const CanFrame counted = encode_sync(7);
  EXPECT_EQ(bytes(counted), (B{0x07}));
  std::uint8_t c = 0;
  ASSERT_TRUE(decode_sync(counted, c));
  EXPECT_EQ(c, 7);
}

// On an FD bus the SYNC is an FD frame with bit-rate switch: the same SYNC. Extended, remote and
// error frames, and more than one byte, are not a SYNC.
TEST(Sync, FdFrameIsTheSameSync) {
  CanFrame fd = encode_sync(4);
  fd.flags = CanFrame::kFdFlag | CanFrame::kBrsFlag;
  std::uint8_t c = 0;
  ASSERT_TRUE(decode_sync(fd, c));
  EXPECT_EQ(c, 4);
  CanFrame longer = fd;
  longer.len = 2;
  EXPECT_FALSE(decode_sync(longer, c));
  CanFrame extended = encode_sync(4);
  extended.id |= CanFrame::kExtendedFlag;
  EXPECT_FALSE(decode_sync(extended, c));
}

TEST(Heartbeat, BootUpAndStates) {
  EXPECT_EQ(encode_heartbeat(2, NmtState::kBootUp).id, 0x702u);
  EXPECT_EQ(bytes(encode_heartbeat(2, NmtState::kBootUp)), (B{0x00}));
  EXPECT_EQ(bytes(encode_heartbeat(2, NmtState::kOperational)), (B{0x05}));
  EXPECT_EQ(bytes(encode_heartbeat(2, NmtState::kPreOperational)), (B{0x7F}));
  EXPECT_EQ(bytes(encode_heartbeat(2, NmtState::kStopped)), (B{0x04}));
  std::uint8_t node = 0;
  NmtState s{};
  ASSERT_TRUE(decode_heartbeat(encode_heartbeat(9, NmtState::kOperational), node, s));
  EXPECT_EQ(node, 9);
  EXPECT_EQ(s, NmtState::kOperational);
}

TEST(Emcy, LayoutIsCodeRegisterManufacturer) {
  Emergency e;
  e.error_code = 0x2310;
  e.error_register = 0x03;
  e.manufacturer = {1, 2, 3, 4, 5};
  const CanFrame f = encode_emcy(4, e);
  EXPECT_EQ(f.id, 0x084u);
  EXPECT_EQ(bytes(f), (B{0x10, 0x23, 0x03, 1, 2, 3, 4, 5}));
  std::uint8_t node = 0;
  Emergency d;
  ASSERT_TRUE(decode_emcy(f, node, d));
  EXPECT_EQ(node, 4);
  EXPECT_EQ(d.error_code, 0x2310);
  EXPECT_EQ(d.error_register, 0x03);
}

TEST(Sdo, ExpeditedDownloadOfEachSize) {
  EXPECT_EQ(bytes(encode_sdo_download(1, 0x6060, 0, 9, 1)), (B{0x2F, 0x60, 0x60, 0x00, 0x09, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_download(1, 0x1017, 0, 100, 2)), (B{0x2B, 0x17, 0x10, 0x00, 0x64, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_download(1, 0x2000, 1, 0x123456, 3)), (B{0x27, 0x00, 0x20, 0x01, 0x56, 0x34, 0x12, 0}));
  EXPECT_EQ(bytes(encode_sdo_download(1, 0x1800, 1, 0x80000181u, 4)), (B{0x23, 0x00, 0x18, 0x01, 0x81, 0x01, 0x00, 0x80}));
  EXPECT_EQ(encode_sdo_download(1, 0x6060, 0, 9, 1).id, 0x601u);
  const SdoMessage m = decode_sdo(encode_sdo_download(5, 0x1A00, 2, 0x60410010, 4));
  EXPECT_EQ(m.kind, SdoKind::kDownloadRequest);
  EXPECT_EQ(m.index, 0x1A00);
  EXPECT_EQ(m.sub, 2);
  EXPECT_EQ(m.size, 4);
  EXPECT_EQ(m.value, 0x60410010u);
}

TEST(Sdo, DownloadReplyUploadRequestAndReply) {
  const CanFrame reply = encode_sdo_download_reply(2, 0x6060, 0);
  EXPECT_EQ(reply.id, 0x582u);
  EXPECT_EQ(bytes(reply), (B{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_upload_request(2, 0x1000, 0)), (B{0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_upload_reply(2, 0x1000, 0, 0x00020192, 4)), (B{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  EXPECT_EQ(bytes(encode_sdo_upload_reply(2, 0x6041, 0, 0x0237, 2)), (B{0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_upload_reply(2, 0x6061, 0, 9, 1)), (B{0x4F, 0x61, 0x60, 0x00, 0x09, 0, 0, 0}));
  const SdoMessage up = decode_sdo(encode_sdo_upload_reply(2, 0x6041, 0, 0x0237, 2));
  EXPECT_EQ(up.kind, SdoKind::kUploadReply);
  EXPECT_EQ(up.size, 2);
  EXPECT_EQ(up.value, 0x0237u);
  EXPECT_EQ(decode_sdo(encode_sdo_upload_request(2, 0x1000, 0)).kind, SdoKind::kUploadRequest);
  EXPECT_EQ(decode_sdo(reply).kind, SdoKind::kDownloadReply);
}

TEST(Sdo, AbortCarriesTheCode) {
  const CanFrame a = encode_sdo_abort(3, 0x1234, 5, sdo::kAbortNoObject, false);
  EXPECT_EQ(a.id, 0x583u);
  EXPECT_EQ(bytes(a), (B{0x80, 0x34, 0x12, 0x05, 0x00, 0x00, 0x02, 0x06}));
  const SdoMessage m = decode_sdo(a);
  EXPECT_EQ(m.kind, SdoKind::kAbort);
  EXPECT_EQ(m.value, 0x06020000u);
  EXPECT_EQ(encode_sdo_abort(3, 0x1234, 5, sdo::kAbortTimeout, true).id, 0x603u);
  CanFrame unknown = a;
  unknown.data[0] = 0xE0;
  EXPECT_EQ(decode_sdo(unknown).kind, SdoKind::kUnknown);
}

TEST(Cia402, StatuswordStates) {
  EXPECT_EQ(decode_statusword(0x0250), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(decode_statusword(0x0231), DriveState::kReadyToSwitchOn);
  EXPECT_EQ(decode_statusword(0x0233), DriveState::kSwitchedOn);
  EXPECT_EQ(decode_statusword(0x0237), DriveState::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x0217), DriveState::kQuickStopActive);
  EXPECT_EQ(decode_statusword(0x021F), DriveState::kFaultReactionActive);
  EXPECT_EQ(decode_statusword(0x0218), DriveState::kFault);
  EXPECT_EQ(decode_statusword(0x0000), DriveState::kNotReadyToSwitchOn);
  for (const DriveState s : {DriveState::kSwitchOnDisabled, DriveState::kReadyToSwitchOn, DriveState::kSwitchedOn,
                             DriveState::kOperationEnabled, DriveState::kQuickStopActive, DriveState::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_for(s)), s) << to_string(s);
  }
}

// The walk to Operation enabled (CiA 402 state machine, transitions 1-16): from every state, the
// controlword after one without bit 7 (the last step of a walk, 0x0F, or the drive's reset value 0)
// and after a fault reset (0x80), whatever the statusword's other bits say.
TEST(Cia402, NextControlwordFromEveryState) {
  struct Case {
    DriveState state;
    std::uint16_t after_other;  // the last controlword had bit 7 low
    std::uint16_t after_reset;  // the last controlword was a fault reset
  };
  constexpr std::uint16_t kNone = kNoControlword;
  const Case cases[] = {
      {DriveState::kNotReadyToSwitchOn, kNone, kNone},     // leaves by itself (1)
      {DriveState::kSwitchOnDisabled, 0x06, 0x06},         // shutdown (2)
      {DriveState::kReadyToSwitchOn, 0x07, 0x07},          // switch on (3)
      {DriveState::kSwitchedOn, 0x0F, 0x0F},               // enable operation (4)
      {DriveState::kOperationEnabled, kNone, kNone},       // arrived
      {DriveState::kQuickStopActive, 0x00, 0x00},          // disable voltage (12)
      {DriveState::kFaultReactionActive, kNone, kNone},    // leaves by itself (14)
      {DriveState::kFault, 0x80, 0x00},                    // fault reset (15) on a rising edge of bit 7
  };
  std::array<bool, 8> seen{};
  for (const Case& c : cases) {
    seen[static_cast<std::size_t>(c.state)] = true;
    // The canonical statusword, and with voltage enabled, warning, remote, target reached and
    // internal limit set (bits 4, 7, 9, 10, 11: not part of the state).
    for (const std::uint16_t extra : {std::uint16_t{0}, std::uint16_t{0x0E90}}) {
      const auto sw = static_cast<std::uint16_t>(statusword_for(c.state) | extra);
      ASSERT_EQ(decode_statusword(sw), c.state) << to_string(c.state);
      EXPECT_EQ(next_controlword(sw, 0x00), c.after_other) << to_string(c.state) << " sw " << sw;
      EXPECT_EQ(next_controlword(sw, controlword::kEnableOperation), c.after_other) << to_string(c.state) << " sw " << sw;
      EXPECT_EQ(next_controlword(sw, controlword::kFaultReset), c.after_reset) << to_string(c.state) << " sw " << sw;
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_TRUE(seen[i]) << "state " << i << " not covered";
  // The controlwords are the CiA 402 commands.
  EXPECT_EQ(controlword::kShutdown, 0x06);
  EXPECT_EQ(controlword::kSwitchOn, 0x07);
  EXPECT_EQ(controlword::kEnableOperation, 0x0F);
  EXPECT_EQ(controlword::kDisableVoltage, 0x00);
  EXPECT_EQ(controlword::kFaultReset, 0x80);
}

TEST(Pdo, LittleEndianPackingAndProfileUnits) {
  std::uint8_t b[8] = {};
  put_i32(b, -2);
  put_u16(b + 4, 0x0237);
  EXPECT_EQ(B(b, b + 6), (B{0xFE, 0xFF, 0xFF, 0xFF, 0x37, 0x02}));
  EXPECT_EQ(get_i32(b), -2);
  EXPECT_EQ(get_u16(b + 4), 0x0237);
  EXPECT_EQ(mapping_entry(0x606C, 0, 32), 0x606C0020u);
  EXPECT_EQ(mapping_entry(0x6041, 0, 16), 0x60410010u);
  bool sat = false;
  EXPECT_EQ(to_fixed<std::int32_t>(0.2748, kRadPerSecondPerUnit, sat), 27480000);
  EXPECT_EQ(to_fixed<std::int32_t>(-1.000000005, kRadPerSecondPerUnit, sat), -100000001);
  EXPECT_FALSE(sat);
  EXPECT_EQ(to_fixed<std::int16_t>(78.72, per_mille_unit(kDefaultRatedTorqueMnm), sat), 787);
  EXPECT_EQ(to_fixed<std::int16_t>(1e6, 1.0, sat), 32767);
  EXPECT_TRUE(sat);
  sat = false;
  EXPECT_EQ(to_fixed<std::int16_t>(-1e6, 1.0, sat), -32768);
  EXPECT_TRUE(sat);
  sat = false;
  EXPECT_EQ(to_fixed<std::int32_t>(0.0 / 0.0, 1.0, sat), 0);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(kRadPerCount, 5.992e-6, 1e-9);
  EXPECT_EQ(nav_frame_id(0), 0x1A0u);
  EXPECT_EQ(nav_frame_id(3), 0x4A0u);
  EXPECT_EQ(nav_frame_id(4), 0x1A1u);
}

}  // namespace
}  // namespace ff::hal::canopen
