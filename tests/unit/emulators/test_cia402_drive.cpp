// The CiA 402 drive emulator, driven by raw frames built with the codec over a loopback port.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ff/sim/drives/cia402_drive.hpp"
#include "loopback_port.hpp"

namespace ff::sim::test {
namespace {

namespace co = hal::canopen;
namespace obj = hal::canopen::object;
using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kNode = 2;  // joint 1
constexpr int kJoint = 1;

class DriveTest : public ::testing::Test {
 protected:
  explicit DriveTest(VelocityFeedback feedback = VelocityFeedback::kQuantized) : drive_(port_, make_config(feedback)) {}
  static Cia402DriveConfig make_config(VelocityFeedback feedback) {
    Cia402DriveConfig c;
    c.node_id = kNode;
    c.velocity_feedback = feedback;
    return c;
  }
  void boot() {
    drive_.boot(0);
    port_.tx.clear();
  }
  std::vector<hal::CanFrame> deliver(const hal::CanFrame& f, std::uint64_t now = 0) {
    port_.rx.push_back(f);
    drive_.process_rx(now);
    return port_.take();
  }
  void nmt(co::NmtCommand cs, std::uint8_t node = kNode) { deliver(co::encode_nmt(cs, node)); }
  void controlword(std::uint16_t cw) { ASSERT_EQ(sdo_.write(obj::kControlword, 0, cw, 2), 0u); }
  // Configured as freefloat's master does, operational, enabled.
  void bring_up(bool csv = true) {
    boot();
    ASSERT_EQ(configure_profile(sdo_, kNode, kJoint, csv), 0u);
    nmt(co::NmtCommand::kStart);
    controlword(co::controlword::kShutdown);
    controlword(co::controlword::kSwitchOn);
    controlword(co::controlword::kEnableOperation);
    ASSERT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
    port_.tx.clear();
  }
  // SYNC with `counter`, then the joint sample: the frames the drive sent.
  std::vector<hal::CanFrame> cycle(std::uint8_t counter, const JointSample& s, std::uint64_t now = 0) {
    port_.rx.push_back(co::encode_sync(counter));
    EXPECT_TRUE(drive_.process_rx(now));
    drive_.publish(s, now);
    return port_.take();
  }

  LoopbackPort port_;
  Cia402Drive drive_;
  SdoClient sdo_{port_, drive_};
};

TEST_F(DriveTest, SilentBeforeBootThenBootUpMessageAndPreOperational) {
  port_.rx.push_back(co::encode_nmt(co::NmtCommand::kStart, 0));
  port_.rx.push_back(co::encode_sdo_upload_request(kNode, obj::kDeviceType, 0));
  EXPECT_FALSE(drive_.process_rx(0));
  EXPECT_TRUE(port_.tx.empty());
  EXPECT_EQ(drive_.statusword(), 0x0000);  // not ready to switch on

  drive_.boot(0);
  const auto out = port_.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x702u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x00}));
  EXPECT_EQ(drive_.nmt_state(), co::NmtState::kPreOperational);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(drive_.statusword(), 0x0240);  // switch on disabled + remote
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
}

TEST_F(DriveTest, SdoUploadOfDeviceTypeAndIdentity) {
  boot();
  const hal::CanFrame reply = sdo_.raw(co::encode_sdo_upload_request(kNode, obj::kDeviceType, 0));
  EXPECT_EQ(reply.can_id(), 0x582u);
  EXPECT_EQ(bytes(reply), (Bytes{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  EXPECT_EQ(sdo_.read(obj::kDeviceType, 0), 0x00020192u);
  EXPECT_EQ(sdo_.read(obj::kIdentity, 0), 4u);
  EXPECT_EQ(sdo_.read(obj::kIdentity, 1), 0x00000F1Fu);
  EXPECT_EQ(sdo_.read(obj::kIdentity, 2), 0x00000402u);
  EXPECT_EQ(sdo_.read(obj::kErrorRegister, 0), 0u);
  EXPECT_EQ(sdo_.read(obj::kHeartbeatProducer, 0), 0u);
  EXPECT_EQ(sdo_.read(obj::kSupportedDriveModes, 0), 0x300u);
  EXPECT_EQ(sdo_.read(obj::kRatedTorque, 0), co::kDefaultRatedTorqueMnm);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0), 0x0240u);
}

TEST_F(DriveTest, SdoWriteAndReadModesOfOperation) {
  boot();
  const hal::CanFrame w = sdo_.raw(co::encode_sdo_download(kNode, obj::kModesOfOperation, 0, 9, 1));
  EXPECT_EQ(bytes(w), (Bytes{0x60, 0x60, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}));
  const hal::CanFrame r = sdo_.raw(co::encode_sdo_upload_request(kNode, obj::kModesOfOperation, 0));
  EXPECT_EQ(bytes(r), (Bytes{0x4F, 0x60, 0x60, 0x00, 0x09, 0x00, 0x00, 0x00}));
  EXPECT_EQ(sdo_.read(obj::kModesOfOperationDisplay, 0), 9u);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCsv);
  EXPECT_EQ(sdo_.write(obj::kModesOfOperation, 0, 10, 1), 0u);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCst);
  // Only CSV and CST: profile position, CSP, anything else is out of range; the mode stays.
  EXPECT_EQ(sdo_.write(obj::kModesOfOperation, 0, 8, 1), co::sdo::kAbortValueRange);
  EXPECT_EQ(sdo_.write(obj::kModesOfOperation, 0, 0xFF, 1), co::sdo::kAbortValueRange);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCst);
}

TEST_F(DriveTest, SdoAbortCodes) {
  boot();
  const hal::CanFrame missing = sdo_.raw(co::encode_sdo_upload_request(kNode, 0x2000, 0));
  EXPECT_EQ(missing.can_id(), 0x582u);
  EXPECT_EQ(bytes(missing), (Bytes{0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}));
  EXPECT_EQ(sdo_.write(0x2000, 0, 1, 4), co::sdo::kAbortNoObject);
  EXPECT_EQ(sdo_.read(0x1402, 0), co::sdo::kAbortNoObject);   // only two PDOs each way
  EXPECT_EQ(sdo_.read(0x1A02, 0), co::sdo::kAbortNoObject);
  EXPECT_EQ(sdo_.write(obj::kStatusword, 0, 0x0F, 2), co::sdo::kAbortReadOnly);
  EXPECT_EQ(sdo_.write(obj::kPositionActual, 0, 1, 4), co::sdo::kAbortReadOnly);
  EXPECT_EQ(sdo_.write(obj::kDeviceType, 0, 1, 4), co::sdo::kAbortReadOnly);
  EXPECT_EQ(sdo_.write(obj::kIdentity, 1, 1, 4), co::sdo::kAbortReadOnly);
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, 0, 6, 1), co::sdo::kAbortReadOnly);
  EXPECT_EQ(sdo_.read(obj::kControlword, 1), co::sdo::kAbortNoSubindex);
  EXPECT_EQ(sdo_.read(obj::kIdentity, 5), co::sdo::kAbortNoSubindex);
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication, 4), co::sdo::kAbortNoSubindex);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 9), co::sdo::kAbortNoSubindex);
  EXPECT_EQ(sdo_.write(obj::kControlword, 0, 0x06, 4), co::sdo::kAbortLengthMismatch);
  EXPECT_EQ(sdo_.write(obj::kHeartbeatProducer, 0, 100, 1), co::sdo::kAbortLengthMismatch);
  EXPECT_EQ(sdo_.write(obj::kRatedTorque, 0, 0, 4), co::sdo::kAbortValueTooLow);
  // Segmented download initiate, block download and an undefined command specifier.
  for (const std::uint8_t cs : {std::uint8_t{0x21}, std::uint8_t{0xC2}, std::uint8_t{0xE0}}) {
    hal::CanFrame f = co::encode_sdo_upload_request(kNode, obj::kControlword, 0);
    f.data[0] = cs;
    const hal::CanFrame reply = sdo_.raw(f);
    const co::SdoMessage m = co::decode_sdo(reply);
    EXPECT_EQ(m.kind, co::SdoKind::kAbort) << int(cs);
    EXPECT_EQ(m.value, co::sdo::kAbortUnknownCommand) << int(cs);
    EXPECT_EQ(m.index, obj::kControlword);
  }
  // An expedited download without a size takes the object's size from the 4 data bytes.
  hal::CanFrame no_size = co::encode_sdo_download(kNode, obj::kModesOfOperation, 0, 10, 4);
  no_size.data[0] = 0x22;
  EXPECT_EQ(co::decode_sdo(sdo_.raw(no_size)).kind, co::SdoKind::kDownloadReply);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCst);
  // A client's abort and a request to another node get no answer.
  EXPECT_EQ(sdo_.raw(co::encode_sdo_abort(kNode, 0x6040, 0, co::sdo::kAbortTimeout, true)).len, 0);
  EXPECT_EQ(sdo_.raw(co::encode_sdo_upload_request(kNode + 1, obj::kDeviceType, 0)).len, 0);
  EXPECT_EQ(drive_.counters().sdo_aborts, 19u);
}

TEST_F(DriveTest, PdoRemappingProcedureToTheProfileAndItsAborts) {
  boot();
  // Defaults: a generic CiA 402 mapping, not the profile's.
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 0), 1u);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 1), co::mapping_entry(obj::kStatusword, 0, 16));
  EXPECT_EQ(sdo_.read(obj::kRpdoMapping, 1), co::mapping_entry(obj::kControlword, 0, 16));
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication, co::kPdoCobIdSub), co::tpdo_id(1, kNode));
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication, co::kPdoTransmissionTypeSub), 0xFFu);
  EXPECT_EQ(sdo_.read(obj::kRpdoCommunication + 1, co::kPdoCobIdSub), co::rpdo_id(2, kNode));

  // While the PDO is valid its mapping cannot change, nor its CAN-id or SYNC start.
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 0, 0, 1), co::sdo::kAbortDeviceState);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::kTpdo1Map[0], 4), co::sdo::kAbortDeviceState);
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, 0x190, 4), co::sdo::kAbortDeviceState);
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoSyncStartSub, 3, 1), co::sdo::kAbortDeviceState);
  // Invalidate; entries need sub0 = 0 first.
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, co::kPdoInvalidBit | co::tpdo_id(1, kNode), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::kTpdo1Map[0], 4), co::sdo::kAbortDeviceState);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 0, 0, 1), 0u);
  // Not mappable: rated torque; into a TPDO no RPDO-only object; wrong length; missing object.
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::mapping_entry(obj::kRatedTorque, 0, 32), 4), co::sdo::kAbortNotMappable);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::mapping_entry(obj::kModesOfOperation, 0, 8), 4), co::sdo::kAbortNotMappable);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::mapping_entry(obj::kVelocityActual, 0, 16), 4), co::sdo::kAbortNotMappable);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::mapping_entry(0x2000, 0, 32), 4), co::sdo::kAbortNoObject);
  // Too long: 3 × 32 bits.
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 1, co::mapping_entry(obj::kVelocityActual, 0, 32), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 2, co::mapping_entry(obj::kPositionActual, 0, 32), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 3, co::mapping_entry(obj::kTargetVelocity, 0, 32), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 0, 3, 1), co::sdo::kAbortMappingTooLong);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 0, 9, 1), co::sdo::kAbortMappingTooLong);
  EXPECT_EQ(sdo_.write(obj::kTpdoMapping, 0, 0, 1), 0u);
  // The statusword cannot go into an RPDO.
  EXPECT_EQ(sdo_.write(obj::kRpdoCommunication, co::kPdoCobIdSub, co::kPdoInvalidBit | co::rpdo_id(1, kNode), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kRpdoMapping, 0, 0, 1), 0u);
  EXPECT_EQ(sdo_.write(obj::kRpdoMapping, 1, co::mapping_entry(obj::kStatusword, 0, 16), 4), co::sdo::kAbortNotMappable);
  // Transmission types 241..253 are not supported; an extended COB-ID neither.
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoTransmissionTypeSub, 241, 1), co::sdo::kAbortValueRange);
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, 0xA0000181u, 4), co::sdo::kAbortValueRange);
  // A valid PDO on a CiA 301 restricted CAN-ID (NMT, SDO, heartbeat ranges) is refused; invalid it
  // may hold any (found by fuzz_drive_slave: a TPDO sent as an NMT command).
  for (const std::uint32_t id : {0x000u, 0x07Fu, 0x101u, 0x180u, 0x581u, 0x601u, 0x6E0u, 0x701u, 0x7FFu}) {
    EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, id, 4), co::sdo::kAbortValueRange) << id;
    EXPECT_EQ(sdo_.write(obj::kRpdoCommunication, co::kPdoCobIdSub, id, 4), co::sdo::kAbortValueRange) << id;
    EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, co::kPdoInvalidBit | id, 4), 0u) << id;
  }
  // Nor on SYNC or on the node's own EMCY (found by fuzz_drive_slave: a 6-byte TPDO on 0x081);
  // another node's EMCY identifier is not restricted.
  for (const std::uint32_t id : {co::kSyncId, co::emcy_id(kNode)}) {
    EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, id, 4), co::sdo::kAbortValueRange) << id;
    EXPECT_EQ(sdo_.write(obj::kRpdoCommunication, co::kPdoCobIdSub, id, 4), co::sdo::kAbortValueRange) << id;
  }
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, co::emcy_id(static_cast<std::uint8_t>(kNode + 1)), 4), 0u);
  EXPECT_EQ(sdo_.write(obj::kTpdoCommunication, co::kPdoCobIdSub, co::kPdoInvalidBit | co::tpdo_id(1, kNode), 4), 0u);

  // The whole procedure for all four PDOs, as the master does it.
  ASSERT_EQ(configure_profile(sdo_, kNode, kJoint, true), 0u);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 0), 2u);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 1), co::kTpdo1Map[0]);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 2), co::kTpdo1Map[1]);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping + 1, 1), co::kTpdo2Map[0]);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping + 1, 2), co::kTpdo2Map[1]);
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication, co::kPdoCobIdSub), co::tpdo_id(1, kNode));
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication, co::kPdoTransmissionTypeSub), 1u);
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication + 1, co::kPdoTransmissionTypeSub), 10u);
  EXPECT_EQ(sdo_.read(obj::kTpdoCommunication + 1, co::kPdoSyncStartSub), 7u);
  EXPECT_EQ(sdo_.read(obj::kRpdoMapping, 0), 1u);
  EXPECT_EQ(sdo_.read(obj::kRpdoMapping, 1), co::kRpdoVelocityMap[0]);
  EXPECT_EQ(sdo_.read(obj::kRpdoMapping + 1, 1), co::kRpdo2Map[0]);
  EXPECT_EQ(sdo_.read(obj::kRpdoCommunication, co::kPdoTransmissionTypeSub), 1u);
  EXPECT_EQ(sdo_.read(obj::kHeartbeatProducer, 0), co::kHeartbeatPeriodMs);
}

TEST_F(DriveTest, PowerStateMachineWalk) {
  boot();
  ASSERT_EQ(sdo_.write(obj::kModesOfOperation, 0, 9, 1), 0u);
  EXPECT_EQ(drive_.statusword(), 0x0240);
  // 0x0F in switch on disabled does nothing; one state per command.
  controlword(co::controlword::kEnableOperation);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  controlword(co::controlword::kShutdown);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0), 0x0231u);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0) & 0x6Fu, 0x21u);
  controlword(co::controlword::kSwitchOn);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0), 0x0233u);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
  controlword(co::controlword::kEnableOperation);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0), 0x0237u);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0) & 0x6Fu, 0x27u);
  EXPECT_EQ(co::decode_statusword(drive_.statusword()), co::DriveState::kOperationEnabled);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);
  EXPECT_TRUE(drive_.enabled());
  // Disable operation (0x07) → switched on; enable again; quick stop holds zero velocity.
  controlword(co::controlword::kSwitchOn);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchedOn);
  controlword(co::controlword::kEnableOperation);
  controlword(co::controlword::kQuickStop);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kQuickStopActive);
  EXPECT_EQ(drive_.statusword(), 0x0217);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);
  EXPECT_EQ(drive_.demand().value, 0.0);
  controlword(co::controlword::kEnableOperation);  // 16
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  controlword(co::controlword::kShutdown);  // 8
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kReadyToSwitchOn);
  controlword(co::controlword::kSwitchOn);
  controlword(co::controlword::kEnableOperation);
  controlword(co::controlword::kDisableVoltage);  // 9
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
}

TEST_F(DriveTest, ControlwordByRpdo2OnlyInOperational) {
  boot();
  ASSERT_EQ(configure_profile(sdo_, kNode, kJoint, true), 0u);
  hal::CanFrame cw;
  cw.id = co::rpdo_id(2, kNode);
  cw.len = 2;
  co::put_u16(cw.data.data(), co::controlword::kShutdown);
  deliver(cw);  // pre-operational: PDOs are not processed
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  nmt(co::NmtCommand::kStart, 0);  // all nodes
  EXPECT_EQ(drive_.nmt_state(), co::NmtState::kOperational);
  deliver(cw);  // event-driven: acts on reception
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kReadyToSwitchOn);
  co::put_u16(cw.data.data(), co::controlword::kSwitchOn);
  deliver(cw);
  co::put_u16(cw.data.data(), co::controlword::kEnableOperation);
  deliver(cw);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  cw.len = 1;  // shorter than the mapping: ignored
  co::put_u16(cw.data.data(), co::controlword::kDisableVoltage);
  deliver(cw);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  EXPECT_EQ(drive_.counters().rpdo_errors, 1u);
}

TEST_F(DriveTest, FaultSendsEmcyAndFaultResetClearsIt) {
  bring_up();
  drive_.inject_fault(co::emcy::kCurrent);
  auto out = port_.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x082u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x00, 0x23, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00}));  // error register: generic + current
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFaultReactionActive);
  EXPECT_EQ(drive_.statusword(), 0x021F);
  // The joint brakes at once (CSV: velocity 0), no longer torque off.
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);
  EXPECT_EQ(drive_.demand().value, 0.0);
  drive_.tick(1000000);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);
  EXPECT_EQ(sdo_.read(obj::kStatusword, 0), 0x0208u);
  EXPECT_EQ(sdo_.read(obj::kErrorRegister, 0), 0x03u);
  EXPECT_EQ(sdo_.read(0x603F, 0), 0x2300u);
  // No command but fault reset acts in fault.
  controlword(co::controlword::kShutdown);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  out = with_id(port_.take(), 0x082u);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(sdo_.read(obj::kErrorRegister, 0), 0u);
  EXPECT_EQ(sdo_.read(0x603F, 0), 0u);
  // The reset acts on the rising edge only: bit 7 held high is no new reset, and no command.
  drive_.inject_fault(co::emcy::kPositionEncoder);
  drive_.tick(2000000);
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);
  controlword(0);
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  controlword(co::controlword::kShutdown);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kReadyToSwitchOn);
}

TEST_F(DriveTest, TpdoPayloadsWithTheProfileScaling) {
  bring_up();
  const JointSample s{1.0, -0.5, 12.34};
  // Joint 1's TPDO2 goes at SYNC counter 7.
  auto out = cycle(7, s);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].can_id(), 0x182u);
  const std::int32_t v = -50000000;  // 10 nrad/s
  Bytes tpdo1(6);
  co::put_i32(tpdo1.data(), v);
  co::put_u16(tpdo1.data() + 4, 0x0237);
  EXPECT_EQ(bytes(out[0]), tpdo1);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x80, 0x0F, 0x05, 0xFD, 0x37, 0x02}));
  EXPECT_EQ(out[1].can_id(), 0x282u);
  // 1 rad = 2^20 / 2π counts = 166886.05 → 166886 = 0x00028BE6; 12.34 N·m of 100 N·m rated = 123 ‰.
  EXPECT_EQ(bytes(out[1]), (Bytes{0xE6, 0x8B, 0x02, 0x00, 0x7B, 0x00}));
  EXPECT_EQ(drive_.position_actual(), 166886);
  EXPECT_EQ(drive_.velocity_actual(), -50000000);
  EXPECT_EQ(drive_.torque_actual(), 123);
  EXPECT_EQ(sdo_.read(obj::kPositionActual, 0), 166886u);
  // Rounding to nearest, saturation of torque actual (INT16 ‰).
  drive_.publish(JointSample{-1e-6, 1.4999e-8, -10000.0}, 0);
  EXPECT_EQ(drive_.position_actual(), 0);
  EXPECT_EQ(drive_.velocity_actual(), 1);
  EXPECT_EQ(drive_.torque_actual(), -32768);
  EXPECT_EQ(drive_.saturations(), 1u);
  // A rated torque of 2 N·m: 1‰ = 2 mN·m.
  ASSERT_EQ(sdo_.write(obj::kRatedTorque, 0, 2000, 4), 0u);
  drive_.publish(JointSample{0, 0, -0.5}, 0);
  EXPECT_EQ(drive_.torque_actual(), -250);
}

TEST_F(DriveTest, Tpdo2OnlyAtItsSyncCounterAndPdosOnlyInOperational) {
  boot();
  ASSERT_EQ(configure_profile(sdo_, kNode, kJoint, true), 0u);
  EXPECT_TRUE(cycle(1, {}).empty());  // pre-operational: no PDO
  nmt(co::NmtCommand::kStart);
  std::vector<int> tpdo2_at;
  int tpdo1 = 0;
  for (int k = 0; k < 30; ++k) {
    const auto counter = static_cast<std::uint8_t>(k % co::kSyncCounterOverflow + 1);
    const auto out = cycle(counter, {});
    tpdo1 += static_cast<int>(with_id(out, co::tpdo_id(1, kNode)).size());
    if (!with_id(out, co::tpdo_id(2, kNode)).empty()) tpdo2_at.push_back(counter);
  }
  EXPECT_EQ(tpdo1, 30);
  EXPECT_EQ(tpdo2_at, (std::vector<int>{7, 7, 7}));
  nmt(co::NmtCommand::kStop);
  EXPECT_TRUE(cycle(7, {}).empty());
  nmt(co::NmtCommand::kEnterPreOperational);
  EXPECT_TRUE(cycle(7, {}).empty());
}

TEST_F(DriveTest, RpdoTargetsActAtTheNextSync) {
  bring_up(true);
  hal::CanFrame target;
  target.id = co::rpdo_id(1, kNode);
  target.len = co::kRpdoVelocityLength;
  co::put_i32(target.data.data(), -12345700);
  deliver(target);
  EXPECT_EQ(drive_.demand().value, 0.0);  // synchronous RPDO: waits for the SYNC
  cycle(2, {});
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);
  EXPECT_DOUBLE_EQ(drive_.command(), -12345700 * co::kRadPerSecondPerUnit);
  EXPECT_EQ(sdo_.read(obj::kTargetVelocity, 0), static_cast<std::uint32_t>(-12345700));
  // Not enabled: torque off whatever the target.
  controlword(co::controlword::kSwitchOn);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
  EXPECT_EQ(drive_.command(), 0.0);
}

TEST_F(DriveTest, CstTargetTorqueInPerMilleOfRatedTorque) {
  bring_up(false);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCst);
  hal::CanFrame target;
  target.id = co::rpdo_id(1, kNode);
  target.len = co::kRpdoTorqueLength;
  co::put_i16(target.data.data(), -250);
  deliver(target);
  cycle(1, {});
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kTorque);
  EXPECT_DOUBLE_EQ(drive_.command(), -25.0);  // -250 ‰ of 100 N·m
}

TEST_F(DriveTest, HeartbeatProducerTiming) {
  boot();
  drive_.tick(500000000);
  EXPECT_TRUE(port_.tx.empty());  // 0x1017 = 0: off
  // Written at t = 1 s (the time given to process_rx).
  port_.rx.push_back(co::encode_sdo_download(kNode, obj::kHeartbeatProducer, 0, 100, 2));
  drive_.process_rx(1000000000);
  port_.tx.clear();
  drive_.tick(1099999999);
  EXPECT_TRUE(port_.tx.empty());
  drive_.tick(1100000000);
  auto out = port_.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x702u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x7F}));
  drive_.tick(1150000000);
  EXPECT_TRUE(port_.tx.empty());
  nmt(co::NmtCommand::kStart);
  drive_.tick(1200000000);
  out = port_.take();
  // The default TPDOs (event-driven statusword) go out once on entering operational.
  EXPECT_EQ(with_id(out, co::tpdo_id(1, kNode)).size(), 1u);
  EXPECT_EQ(with_id(out, co::tpdo_id(2, kNode)).size(), 1u);
  out = with_id(out, co::heartbeat_id(kNode));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x05}));
  nmt(co::NmtCommand::kStop);
  drive_.tick(1300000000);
  EXPECT_EQ(bytes(port_.take().at(0)), (Bytes{0x04}));
  // Late ticks send one heartbeat, not a burst, and keep the period from then on.
  drive_.tick(1750000000);
  EXPECT_EQ(port_.take().size(), 1u);
  drive_.tick(1849999999);
  EXPECT_TRUE(port_.tx.empty());
  drive_.tick(1850000000);
  EXPECT_EQ(port_.take().size(), 1u);
  EXPECT_EQ(drive_.counters().heartbeats, 5u);
}

TEST_F(DriveTest, NmtResetsRestoreDefaultsAndSendBootUp) {
  bring_up();
  // An NMT command for another node is ignored.
  nmt(co::NmtCommand::kResetNode, kNode + 1);
  EXPECT_EQ(drive_.nmt_state(), co::NmtState::kOperational);
  // Reset communication: PDO configuration and heartbeat back to defaults, drive state kept.
  port_.rx.push_back(co::encode_nmt(co::NmtCommand::kResetCommunication, kNode));
  drive_.process_rx(0);
  auto out = port_.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x702u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x00}));
  EXPECT_EQ(drive_.nmt_state(), co::NmtState::kPreOperational);
  EXPECT_EQ(sdo_.read(obj::kTpdoMapping, 0), 1u);
  EXPECT_EQ(sdo_.read(obj::kHeartbeatProducer, 0), 0u);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kCsv);
  // Reset node (broadcast): the application too.
  nmt(co::NmtCommand::kResetNode, 0);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(drive_.mode(), co::OperationMode::kNone);
  EXPECT_EQ(drive_.nmt_state(), co::NmtState::kPreOperational);
}

TEST_F(DriveTest, DefaultEventDrivenTpdoSendsTheStatuswordOnChange) {
  boot();
  nmt(co::NmtCommand::kStart);
  drive_.tick(0);
  auto out = with_id(port_.take(), co::tpdo_id(1, kNode));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x40, 0x02}));
  drive_.tick(1);
  EXPECT_TRUE(with_id(port_.take(), co::tpdo_id(1, kNode)).empty());  // unchanged
  controlword(co::controlword::kShutdown);
  drive_.tick(2);
  out = with_id(port_.take(), co::tpdo_id(1, kNode));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x31, 0x02}));
}

// ---------------------------------------------------------------- drive protection

std::int32_t counts(double rad) {
  bool saturated = false;
  return co::to_fixed<std::int32_t>(rad, co::kRadPerCount, saturated);
}

TEST_F(DriveTest, FaultInCstBrakesWithTheDampingTorqueOfTheLastSample) {
  bring_up(false);
  hal::CanFrame target;
  target.id = co::rpdo_id(1, kNode);
  target.len = co::kRpdoTorqueLength;
  co::put_i16(target.data.data(), 300);  // 30 N·m
  deliver(target);
  cycle(1, JointSample{0.1, 0.02, 0.0});
  EXPECT_DOUBLE_EQ(drive_.command(), 30.0);
  drive_.inject_fault(co::emcy::kCurrent);
  // Fault reaction: -b·q̇ with q̇ of the last sample (0.02 rad/s) and the default b = 5e4 N·m·s/rad.
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kTorque);
  EXPECT_DOUBLE_EQ(drive_.demand().value, -5e4 * 0.02);
  cycle(2, JointSample{0.1, -0.004, 0.0});
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);
  EXPECT_DOUBLE_EQ(drive_.demand().value, 5e4 * 0.004);  // follows the joint's velocity
  // Fault reset: Switch on disabled is torque off again (no brake outside the fault).
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
}

TEST_F(DriveTest, BrakeTorqueStaysFiniteOnANonFiniteSample) {
  // Found by fuzz_drive_slave: a NaN or infinite velocity sample became a NaN or infinite brake
  // torque. The brake then damps the drive's own (saturated) velocity actual value instead.
  bring_up(false);
  drive_.inject_fault(co::emcy::kCurrent);
  for (const double v : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    cycle(1, JointSample{0.1, v, 0.0});
    ASSERT_EQ(drive_.demand().kind, JointDemandKind::kTorque);
    EXPECT_TRUE(std::isfinite(drive_.demand().value)) << v;
  }
  cycle(2, JointSample{0.1, -0.004, 0.0});
  EXPECT_DOUBLE_EQ(drive_.demand().value, 5e4 * 0.004);  // a finite sample is used as it is
}

TEST_F(DriveTest, BrakeDampingIsConfigurable) {
  Cia402DriveConfig c = make_config(VelocityFeedback::kQuantized);
  c.brake_damping_nms = 123.0;
  LoopbackPort port;
  Cia402Drive drive(port, c);
  SdoClient sdo(port, drive);
  drive.boot(0);
  ASSERT_EQ(configure_profile(sdo, kNode, kJoint, false), 0u);
  port.rx.push_back(co::encode_sync(1));
  drive.process_rx(0);
  drive.publish(JointSample{0.0, 0.5, 0.0}, 0);
  drive.inject_fault(co::emcy::kGeneric);
  EXPECT_DOUBLE_EQ(drive.demand().value, -61.5);
}

TEST_F(DriveTest, HeldBrakeOverridesTheTargetUntilReleased) {
  bring_up(true);
  hal::CanFrame target;
  target.id = co::rpdo_id(1, kNode);
  target.len = co::kRpdoVelocityLength;
  co::put_i32(target.data.data(), 1000000);  // 0.01 rad/s
  deliver(target);
  cycle(1, {});
  EXPECT_DOUBLE_EQ(drive_.command(), 0.01);
  drive_.hold_brake(true);
  EXPECT_TRUE(drive_.brake_held());
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);  // the state machine is not touched
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);
  EXPECT_EQ(drive_.demand().value, 0.0);
  drive_.hold_brake(false);
  EXPECT_DOUBLE_EQ(drive_.command(), 0.01);
}

TEST_F(DriveTest, SyncLossFaultsTheDriveWithEmcy8100) {
  bring_up(true);
  // Enabled but no SYNC yet: the watch is not armed, however long.
  drive_.tick(50 * 1000000ull);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  cycle(1, {}, 100 * 1000000ull);
  cycle(2, {}, 101 * 1000000ull);
  port_.tx.clear();
  drive_.tick(106 * 1000000ull);  // exactly 5 ms: not yet
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  EXPECT_TRUE(with_id(port_.take(), co::emcy_id(kNode)).empty());
  drive_.tick(106 * 1000000ull + 1);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFaultReactionActive);
  EXPECT_EQ(drive_.sync_timeouts(), 1u);
  const auto emcy = with_id(port_.take(), co::emcy_id(kNode));
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(bytes(emcy[0]), (Bytes{0x00, 0x81, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00}));  // generic | communication
  EXPECT_EQ(drive_.error_code(), 0x8100);
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kVelocity);  // brakes
  EXPECT_EQ(drive_.demand().value, 0.0);
  drive_.tick(107 * 1000000ull);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);
  EXPECT_EQ(drive_.sync_timeouts(), 1u);  // once
}

TEST_F(DriveTest, SyncWatchIsDisarmedOutsideOperationEnabledAndCanBeOff) {
  bring_up(true);
  cycle(1, {}, 0);
  controlword(co::controlword::kSwitchOn);  // Operation enabled → Switched on
  drive_.tick(20 * 1000000ull);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchedOn);
  controlword(co::controlword::kEnableOperation);
  drive_.tick(40 * 1000000ull);  // re-enabled, no SYNC since: not armed
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  cycle(2, {}, 41 * 1000000ull);
  drive_.tick(45 * 1000000ull);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kOperationEnabled);
  drive_.tick(47 * 1000000ull);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFaultReactionActive);

  Cia402DriveConfig c = make_config(VelocityFeedback::kQuantized);
  c.sync_timeout_ms = 0;  // off
  LoopbackPort port;
  Cia402Drive drive(port, c);
  SdoClient sdo(port, drive);
  drive.boot(0);
  ASSERT_EQ(configure_profile(sdo, kNode, kJoint, true), 0u);
  port.rx.push_back(co::encode_nmt(co::NmtCommand::kStart, 0));
  drive.process_rx(0);
  for (const std::uint16_t cw : {co::controlword::kShutdown, co::controlword::kSwitchOn, co::controlword::kEnableOperation})
    ASSERT_EQ(sdo.write(obj::kControlword, 0, cw, 2), 0u);
  port.rx.push_back(co::encode_sync(1));
  drive.process_rx(0);
  drive.tick(1000 * 1000000ull);
  EXPECT_EQ(drive.drive_state(), co::DriveState::kOperationEnabled);
}

TEST_F(DriveTest, PersistentFaultRefusesTheResetUntilTheCauseIsGone) {
  bring_up(true);
  drive_.inject_fault(co::emcy::kPositionEncoder, true);
  EXPECT_TRUE(drive_.fault_condition());
  drive_.tick(1000000);
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kFault);  // the cause persists
  controlword(0);
  drive_.clear_fault_condition();
  controlword(co::controlword::kFaultReset);
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
}

TEST_F(DriveTest, LeaveOperationWithoutFaultBitOrEmcy) {
  bring_up(true);
  drive_.leave_operation();
  EXPECT_EQ(drive_.drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(drive_.statusword(), 0x0240);  // no fault bit (0x0008)
  EXPECT_EQ(drive_.error_code(), 0u);
  EXPECT_TRUE(port_.take().empty());  // no EMCY
  EXPECT_EQ(drive_.demand().kind, JointDemandKind::kOff);
}

TEST_F(DriveTest, StuckEncoderReportsTheLatchedPosition) {
  bring_up(true);
  cycle(7, JointSample{0.5, 0.1, 0.0});
  drive_.set_stuck_encoder(true);
  auto out = cycle(8, JointSample{0.6, 0.1, 0.0});  // this sample is the one that sticks
  const std::int32_t stuck = counts(0.6);
  EXPECT_EQ(drive_.position_actual(), stuck);
  // At the next TPDO2 (every 10th SYNC, at counter 7) the joint has moved on, the position has not.
  for (const int c : {9, 10, 1, 2, 3, 4, 5, 6, 7}) {
    out = cycle(static_cast<std::uint8_t>(c), JointSample{0.6 + 0.01 * c, 0.1, 0.0});
    EXPECT_EQ(drive_.position_actual(), stuck);
  }
  const auto tpdo2 = with_id(out, co::tpdo_id(2, kNode));
  ASSERT_EQ(tpdo2.size(), 1u);
  EXPECT_EQ(co::get_i32(&tpdo2[0].data[0]), stuck);
  EXPECT_EQ(drive_.velocity_actual(), 10000000);  // the velocity sensor is not the encoder: 0.1 rad/s
  drive_.set_stuck_encoder(false);
  cycle(7, JointSample{0.8, 0.1, 0.0});
  EXPECT_EQ(drive_.position_actual(), counts(0.8));
}

class EncoderDifferenceDriveTest : public DriveTest {
 protected:
  EncoderDifferenceDriveTest() : DriveTest(VelocityFeedback::kEncoderDifference) {}
};

TEST_F(EncoderDifferenceDriveTest, VelocityFromEncoderDifferences) {
  boot();
  drive_.publish(JointSample{0.0, 0.3, 0}, 1000000);
  EXPECT_EQ(drive_.velocity_actual(), 0);  // no previous sample
  drive_.publish(JointSample{10.2 * co::kRadPerCount, 0.3, 0}, 2000000);
  // 10 counts in 1 ms = 10 · 5.99e-6 rad / 1e-3 s = 0.0599 rad/s (the true 0.3 rad/s is not used).
  EXPECT_EQ(drive_.velocity_actual(), static_cast<std::int32_t>(std::lround(10 * co::kRadPerCount / 1e-3 / co::kRadPerSecondPerUnit)));
  // A stuck encoder: the position stops, and so the velocity from its differences reads 0.
  drive_.set_stuck_encoder(true);
  drive_.publish(JointSample{20.2 * co::kRadPerCount, 0.3, 0}, 3000000);
  EXPECT_EQ(drive_.position_actual(), 20);
  drive_.publish(JointSample{30.2 * co::kRadPerCount, 0.3, 0}, 4000000);
  EXPECT_EQ(drive_.position_actual(), 20);
  EXPECT_EQ(drive_.velocity_actual(), 0);
}

}  // namespace
}  // namespace ff::sim::test
