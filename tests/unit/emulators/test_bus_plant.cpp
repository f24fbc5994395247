// The simulator's side of a bus run: the paper robot behind three drives and the navigation node,
// driven by a hand-written master over loopback ports.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "ff/sim/drives/bus_plant.hpp"
#include "loopback_port.hpp"
#include "test_robots.hpp"

namespace ff::sim::test {
namespace {

namespace co = hal::canopen;

constexpr std::uint64_t kMs = 1000000;

class BusPlantTest : public ::testing::Test {
 protected:
  void make(DriveKind kind, BusPlantConfig config = {}) {
    PlantConfig pc;
    pc.drive.kind = kind;
    PlantState s0;
    s0.q = paper_q0();
    s0.dq = Eigen::VectorXd::Zero(3);
    std::array<hal::CanPort*, 3> ports{&joint_[0], &joint_[1], &joint_[2]};
    bus_ = std::make_unique<BusPlant>(Plant(paper_planar_robot(), pc, s0), ports, nav_, std::move(config));
  }
  // The master's broadcast: every node's port receives the frame.
  void broadcast(const hal::CanFrame& f) {
    for (auto& p : joint_) p.rx.push_back(f);
    nav_.rx.push_back(f);
  }
  std::vector<hal::CanFrame> collect() {
    std::vector<hal::CanFrame> out;
    for (auto& p : joint_)
      for (const auto& f : p.take()) out.push_back(f);
    for (const auto& f : nav_.take()) out.push_back(f);
    return out;
  }
  void configure_and_start(bool csv) {
    bus_->boot(0);
    collect();
    for (int i = 0; i < 3; ++i) {
      SdoClient sdo(joint_[static_cast<std::size_t>(i)], bus_->drive(i));
      ASSERT_EQ(configure_profile(sdo, static_cast<std::uint8_t>(co::kFirstJointNode + i), i, csv), 0u);
    }
    broadcast(co::encode_nmt(co::NmtCommand::kStart, 0));
    EXPECT_FALSE(bus_->poll(0));
    collect();
  }
  void enable_all() {
    for (const std::uint16_t cw : {co::controlword::kShutdown, co::controlword::kSwitchOn, co::controlword::kEnableOperation})
      for (int i = 0; i < 3; ++i) controlword(i, cw);
    EXPECT_FALSE(bus_->poll(0));
    collect();
  }
  void controlword(int joint, std::uint16_t cw) {
    hal::CanFrame f;
    f.id = co::rpdo_id(2, static_cast<std::uint8_t>(co::kFirstJointNode + joint));
    f.len = 2;
    co::put_u16(f.data.data(), cw);
    broadcast(f);
  }
  void target_velocity(int joint, double rad_s) {
    hal::CanFrame f;
    f.id = co::rpdo_id(1, static_cast<std::uint8_t>(co::kFirstJointNode + joint));
    f.len = co::kRpdoVelocityLength;
    bool sat = false;
    co::put_i32(f.data.data(), co::to_fixed<std::int32_t>(rad_s, co::kRadPerSecondPerUnit, sat));
    broadcast(f);
  }
  std::vector<hal::CanFrame> sync(std::uint8_t counter, std::uint64_t now) {
    broadcast(co::encode_sync(counter));
    EXPECT_TRUE(bus_->poll(now));
    EXPECT_FALSE(bus_->poll(now));
    return collect();
  }

  void target_torque(int joint, std::int16_t per_mille) {
    hal::CanFrame f;
    f.id = co::rpdo_id(1, static_cast<std::uint8_t>(co::kFirstJointNode + joint));
    f.len = co::kRpdoTorqueLength;
    co::put_i16(f.data.data(), per_mille);
    broadcast(f);
  }
  // SYNC number k (1-based) of a run whose SYNCs are at k ms, with the profile's counter.
  std::vector<hal::CanFrame> sync_k(int k) {
    return sync(static_cast<std::uint8_t>((k - 1) % co::kSyncCounterOverflow + 1), static_cast<std::uint64_t>(k) * kMs);
  }
  // Configured, started, enabled, CSV with the given targets.
  void run_up_csv(BusPlantConfig config, const Eigen::Vector3d& cmd) {
    make(DriveKind::kVelocityIdeal, std::move(config));
    configure_and_start(true);
    enable_all();
    for (int i = 0; i < 3; ++i) target_velocity(i, cmd(i));
  }

  std::array<LoopbackPort, 3> joint_;
  LoopbackPort nav_;
  std::unique_ptr<BusPlant> bus_;
};

FaultSpec fault(FaultType t, FaultTarget target, int joint, double at_s, double duration_s = 0.0) {
  FaultSpec f;
  f.type = t;
  f.target = target;
  f.joint = joint;
  f.at_s = at_s;
  f.duration_s = duration_s;
  return f;
}

// Every frame of node n (TPDOs 0x180+n.., EMCY 0x80+n, heartbeat 0x700+n, SDO 0x580+n).
std::vector<hal::CanFrame> of_node(const std::vector<hal::CanFrame>& frames, std::uint8_t n) {
  std::vector<hal::CanFrame> out;
  for (const auto& f : frames)
    if ((f.can_id() & 0x7Fu) == n) out.push_back(f);
  return out;
}

TEST_F(BusPlantTest, BootUpOfEveryNodeAndSilentNodes) {
  BusPlantConfig c;
  c.silent_joints = {2};
  make(DriveKind::kVelocityIdeal, c);
  bus_->boot(0);
  std::vector<std::uint32_t> ids;
  for (const auto& f : collect()) ids.push_back(f.can_id());
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x701, 0x702, 0x720}));
  // The silent drive never answers an SDO.
  SdoClient sdo(joint_[2], bus_->drive(2));
  EXPECT_EQ(sdo.raw(co::encode_sdo_upload_request(3, co::object::kDeviceType, 0)).len, 0);
  EXPECT_FALSE(bus_->drive(2).booted());
}

TEST_F(BusPlantTest, LockstepCycleVelocityIdeal) {
  make(DriveKind::kVelocityIdeal);
  configure_and_start(true);
  // Not enabled: the first SYNC publishes the initial state without advancing, the next ones hold
  // the robot with zero torque.
  auto out = sync(1, 0);
  EXPECT_EQ(bus_->plant().time(), 0.0);
  EXPECT_EQ(with_id(out, co::tpdo_id(1, 1)).size(), 1u);
  EXPECT_EQ(with_id(out, co::nav_frame_id(0)).size(), 1u);
  sync(2, kMs);
  EXPECT_NEAR(bus_->plant().time(), 1e-3, 1e-15);
  EXPECT_EQ(bus_->last_kind(), DriveKind::kTorque);
  EXPECT_EQ(bus_->last_command(), Eigen::Vector3d::Zero());
  EXPECT_EQ(bus_->stats().torque_cycles, 1u);

  enable_all();
  const Eigen::Vector3d cmd(0.01, -0.02, 0.03);
  for (int i = 0; i < 3; ++i) target_velocity(i, cmd(i));
  out = sync(3, 2 * kMs);
  EXPECT_EQ(bus_->last_kind(), DriveKind::kVelocityIdeal);
  EXPECT_TRUE(bus_->plant().state().dq.isApprox(cmd, 1e-15));
  // TPDO1 of each joint: its velocity actual and statusword 0x0237.
  for (int i = 0; i < 3; ++i) {
    const auto t = with_id(out, co::tpdo_id(1, static_cast<std::uint8_t>(1 + i)));
    ASSERT_EQ(t.size(), 1u);
    EXPECT_EQ(co::get_i32(&t[0].data[0]), static_cast<std::int32_t>(std::lround(cmd(i) / co::kRadPerSecondPerUnit)));
    EXPECT_EQ(co::get_u16(&t[0].data[4]), 0x0237);
  }
  // A full 10-cycle frame: TPDO2 of joint i at counter 6 + i, nav frame i at counter 1 + i.
  for (std::uint8_t c = 4; c <= 13; ++c) {
    const auto counter = static_cast<std::uint8_t>((c - 1) % co::kSyncCounterOverflow + 1);
    out = sync(counter, c * kMs);
    for (int i = 0; i < 3; ++i) {
      const bool due = counter == co::tpdo2_counter(i);
      EXPECT_EQ(with_id(out, co::tpdo_id(2, static_cast<std::uint8_t>(1 + i))).size(), due ? 1u : 0u) << int(counter);
    }
    int nav_frames = 0;
    for (int k = 0; k < co::kNavFrames; ++k) nav_frames += static_cast<int>(with_id(out, co::nav_frame_id(k)).size());
    EXPECT_EQ(nav_frames, counter <= co::kNavFrames ? 1 : 0) << int(counter);
  }
  EXPECT_NEAR(bus_->plant().time(), 12e-3, 1e-12);
  EXPECT_EQ(bus_->stats().syncs, 13u);
  EXPECT_EQ(bus_->stats().advances, 12u);
  EXPECT_EQ(bus_->stats().sync_mismatches, 0u);

  // One drive disabled: torque off for all (the plant has one drive kind), counted as mixed.
  controlword(1, co::controlword::kDisableVoltage);
  sync(4, 14 * kMs);
  EXPECT_EQ(bus_->last_kind(), DriveKind::kTorque);
  EXPECT_EQ(bus_->stats().mixed_cycles, 1u);
  EXPECT_EQ(bus_->last_command(), Eigen::Vector3d::Zero());
}

TEST_F(BusPlantTest, CstDrivesFeedTheTorqueDrive) {
  make(DriveKind::kTorque);
  configure_and_start(false);
  enable_all();
  hal::CanFrame f;
  f.id = co::rpdo_id(1, 2);
  f.len = co::kRpdoTorqueLength;
  co::put_i16(f.data.data(), 15);  // 15 ‰ of 100 N·m
  broadcast(f);
  sync(1, 0);
  sync(2, kMs);
  EXPECT_EQ(bus_->last_kind(), DriveKind::kTorque);
  EXPECT_TRUE(bus_->last_command().isApprox(Eigen::Vector3d(0.0, 1.5, 0.0), 1e-15));
  EXPECT_NEAR(bus_->plant().applied_torque()(1), 1.5, 1e-12);
  EXPECT_EQ(bus_->drive(1).torque_actual(), 15);
}


// ------------------------------------------------------------------------------------------------
// Fault injection.

TEST_F(BusPlantTest, WithoutBusPlantFaultsNothingChangesByteForByte) {
  const Eigen::Vector3d cmd(0.01, -0.02, 0.03);
  auto run = [&](BusPlantConfig c, bool start) {
    run_up_csv(std::move(c), cmd);
    if (start) bus_->start_faults(kMs);
    std::vector<hal::CanFrame> all;
    for (int k = 1; k <= 40; ++k)
      for (const auto& f : sync_k(k)) all.push_back(f);
    return all;
  };
  const auto reference = run({}, false);
  const PlantState s_ref = bus_->plant().state();
  EXPECT_EQ(bus_->faulty_port(0), nullptr);
  EXPECT_EQ(bus_->nav_faulty_port(), nullptr);
  EXPECT_TRUE(bus_->fault_log().empty());
  // Controller faults are the runner's (skipped here); a frame fault that starts after the run
  // wraps joint 1's port, which passes every frame unchanged until then.
  BusPlantConfig c;
  c.faults = {fault(FaultType::kBusOff, FaultTarget::kFirmware, 0, 0.0),
              fault(FaultType::kDropFrames, FaultTarget::kJoint, 0, 100.0)};
  const auto faulted = run(c, true);
  ASSERT_NE(bus_->faulty_port(0), nullptr);
  EXPECT_EQ(bus_->faulty_port(1), nullptr);
  ASSERT_EQ(bus_->fault_log().size(), 1u);  // the bus-off is not BusPlant's
  EXPECT_FALSE(bus_->fault_log()[0].started);
  ASSERT_EQ(faulted.size(), reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    EXPECT_EQ(faulted[i].id, reference[i].id) << i;
    EXPECT_EQ(bytes(faulted[i]), bytes(reference[i])) << i;
  }
  EXPECT_EQ(bus_->plant().state().q, s_ref.q);
  EXPECT_EQ(bus_->plant().state().dq, s_ref.dq);
}

TEST_F(BusPlantTest, NothingIsInjectedBeforeStartFaults) {
  BusPlantConfig c;
  c.faults = {fault(FaultType::kNodeDeath, FaultTarget::kJoint, 1, 0.0)};
  run_up_csv(c, Eigen::Vector3d(0.01, 0.01, 0.01));
  for (int k = 1; k <= 5; ++k) EXPECT_EQ(of_node(sync_k(k), 2).size(), 1u) << k;  // TPDO1 of node 2
  bus_->start_faults(6 * kMs);
  EXPECT_TRUE(of_node(sync_k(6), 2).empty());
}

TEST_F(BusPlantTest, NodeDeathSilencesTheNodeAndItsBrakeHolds) {
  BusPlantConfig c;
  c.faults = {fault(FaultType::kNodeDeath, FaultTarget::kJoint, 1, 0.003, 0.004)};
  const Eigen::Vector3d cmd(0.01, 0.02, 0.03);
  run_up_csv(c, cmd);
  bus_->start_faults(1 * kMs);  // frame 0 at SYNC 1; the node dies at SYNC 4 and comes back at SYNC 8
  for (int k = 1; k <= 3; ++k) EXPECT_FALSE(of_node(sync_k(k), 2).empty()) << k;
  EXPECT_NEAR(bus_->plant().state().dq(1), 0.02, 1e-12);
  for (int k = 4; k <= 7; ++k) {
    const auto out = sync_k(k);
    EXPECT_TRUE(of_node(out, 2).empty()) << k;
    EXPECT_FALSE(of_node(out, 1).empty()) << k;
    EXPECT_FALSE(of_node(out, 3).empty()) << k;
    EXPECT_TRUE(bus_->drive(1).brake_held());
  }
  // The brake held since SYNC 4: joint 2 at rest, the others still move, the plant in velocity kind.
  EXPECT_EQ(bus_->plant().state().dq(1), 0.0);
  EXPECT_NEAR(bus_->plant().state().dq(0), 0.01, 1e-12);
  EXPECT_EQ(bus_->last_kind(), DriveKind::kVelocityIdeal);
  EXPECT_EQ(bus_->stats().mixed_cycles, 0u);
  // Resumes: frames again, brake released, the joint follows its target again.
  EXPECT_FALSE(of_node(sync_k(8), 2).empty());
  EXPECT_FALSE(bus_->drive(1).brake_held());
  sync_k(9);
  EXPECT_NEAR(bus_->plant().state().dq(1), 0.02, 1e-12);
  const auto log = bus_->fault_log();
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].spec.type, FaultType::kNodeDeath);
  EXPECT_TRUE(log[0].started);
  EXPECT_TRUE(log[0].ended);
  EXPECT_EQ(log[0].start_ns, 4 * kMs);
  EXPECT_EQ(log[0].end_ns, 8 * kMs);
  EXPECT_EQ(log[0].frames, 5u);  // TPDO1 at SYNCs 4..7, TPDO2 at counter 7 (joint 2's)
}

TEST_F(BusPlantTest, DriveFaultStuckEncoderAndLeaveOperationOnTheirSchedule) {
  BusPlantConfig c;
  FaultSpec df = fault(FaultType::kDriveFault, FaultTarget::kJoint, 0, 0.002);
  df.emcy_code = 0x2310;
  c.faults = {df, fault(FaultType::kStuckEncoder, FaultTarget::kJoint, 2, 0.001, 0.005),
              fault(FaultType::kLeaveOperation, FaultTarget::kJoint, 1, 0.004)};
  run_up_csv(c, Eigen::Vector3d(0.01, 0.02, 0.03));
  bus_->start_faults(1 * kMs);
  sync_k(1);
  const std::int32_t before = bus_->drive(2).position_actual();
  sync_k(2);  // stuck from here: this sample is the one that sticks
  const std::int32_t stuck = bus_->drive(2).position_actual();
  EXPECT_NE(stuck, before);
  auto out = sync_k(3);  // the drive fault
  const auto emcy = with_id(out, co::emcy_id(1));
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(bytes(emcy[0]), (std::vector<std::uint8_t>{0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
  // This SYNC's TPDO1 shows Fault reaction active (0x021F); the tick at the end of the poll completes it.
  const auto sw = with_id(out, co::tpdo_id(1, 1));
  ASSERT_EQ(sw.size(), 1u);
  EXPECT_EQ(co::get_u16(&sw[0].data[4]), 0x021F);
  EXPECT_EQ(bus_->drive(0).drive_state(), co::DriveState::kFault);
  sync_k(4);
  EXPECT_EQ(bus_->plant().state().dq(0), 0.0);  // braked (CSV: velocity 0)
  EXPECT_EQ(bus_->drive(2).position_actual(), stuck);
  EXPECT_GT(std::abs(bus_->plant().state().q(2) - stuck * co::kRadPerCount), 2.5 * co::kRadPerCount);
  // The drive fault persists (duration 0: transient): a reset clears it.
  sync_k(5);  // leave operation of joint 2 (index 1)
  EXPECT_EQ(bus_->drive(1).drive_state(), co::DriveState::kSwitchOnDisabled);
  EXPECT_EQ(bus_->drive(1).error_code(), 0u);
  EXPECT_EQ(bus_->drive(2).position_actual(), stuck);
  sync_k(6);
  sync_k(7);  // the stuck encoder ends at t0 + 6 ms
  EXPECT_NE(bus_->drive(2).position_actual(), stuck);
  EXPECT_FALSE(bus_->drive(2).encoder_stuck());
  const auto log = bus_->fault_log();
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[0].spec.type, FaultType::kDriveFault);
  EXPECT_EQ(log[0].start_ns, 3 * kMs);
  EXPECT_FALSE(log[0].ended);
  EXPECT_EQ(log[1].spec.type, FaultType::kStuckEncoder);
  EXPECT_EQ(log[1].start_ns, 2 * kMs);
  EXPECT_TRUE(log[1].ended);
  EXPECT_EQ(log[1].end_ns, 7 * kMs);
  EXPECT_EQ(log[1].frames, 5u);  // TPDO1 at SYNCs 2..6
  EXPECT_EQ(log[2].spec.type, FaultType::kLeaveOperation);
  EXPECT_EQ(log[2].start_ns, 5 * kMs);
}

TEST_F(BusPlantTest, DriveFaultWithADurationRefusesTheResetMeanwhile) {
  BusPlantConfig c;
  c.faults = {fault(FaultType::kDriveFault, FaultTarget::kJoint, 0, 0.0, 0.005)};
  run_up_csv(c, Eigen::Vector3d::Zero());
  bus_->start_faults(1 * kMs);
  sync_k(1);
  sync_k(2);
  controlword(0, co::controlword::kFaultReset);
  sync_k(3);
  EXPECT_EQ(bus_->drive(0).drive_state(), co::DriveState::kFault);
  controlword(0, 0);
  for (int k = 4; k <= 6; ++k) sync_k(k);  // the cause is gone from SYNC 6 (t0 + 5 ms)
  controlword(0, co::controlword::kFaultReset);
  sync_k(7);
  EXPECT_EQ(bus_->drive(0).drive_state(), co::DriveState::kSwitchOnDisabled);
}

TEST_F(BusPlantTest, NavNanIsSentFlaggedInvalidWithZeroFieldsAndNavDropoutSendsNothing) {
  BusPlantConfig c;
  c.faults = {fault(FaultType::kNavNan, FaultTarget::kNavigation, 0, 0.0, 0.010)};
  run_up_csv(c, Eigen::Vector3d(0.01, 0.0, 0.0));
  bus_->start_faults(1 * kMs);
  for (int k = 1; k <= 20; ++k) {
    const auto out = sync_k(k);
    const int frame = (k - 1) % co::kSyncCounterOverflow;  // nav frame i at counter 1 + i
    if (frame >= co::kNavFrames) continue;
    const auto nav = with_id(out, co::nav_frame_id(frame));
    ASSERT_EQ(nav.size(), 1u) << k;
    const bool nan = k <= 10;
    const std::size_t fields = frame >= 3 ? 6 : static_cast<std::size_t>(nav[0].len);  // frames 3, 4: counter at byte 6
    bool all_zero = true;
    for (std::size_t b = 0; b < fields; ++b) all_zero = all_zero && nav[0].data[b] == 0;
    // A valid planar sample has non-zero p_x, p_y (frame 0) and ω_z (frame 3); the NaN one is all 0.
    if (nan) {
      EXPECT_TRUE(all_zero) << k;
    } else if (frame == 0 || frame == 3) {
      EXPECT_FALSE(all_zero) << k;
    }
    if (frame == 3) {
      EXPECT_EQ(nav[0].data[7], nan ? (co::kNavFlagInvalid | co::kNavFlagSaturated) : 0) << k;
    }
  }
  auto log = bus_->fault_log();
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].frames, 5u);  // the five frames of the NaN sample
  EXPECT_EQ(bus_->nav().flagged_samples(), 1u);

  c.faults = {fault(FaultType::kNavDropout, FaultTarget::kNavigation, 0, 0.0, 0.010)};
  run_up_csv(c, Eigen::Vector3d::Zero());
  bus_->start_faults(1 * kMs);
  for (int k = 1; k <= 10; ++k) EXPECT_TRUE(of_node(sync_k(k), co::kNavNode).empty()) << k;
  EXPECT_EQ(with_id(sync_k(11), co::nav_frame_id(0)).size(), 1u);
  log = bus_->fault_log();
  EXPECT_EQ(log[0].frames, 5u);  // frames 0..4 of the first sample swallowed
}

TEST_F(BusPlantTest, FrameFaultsThroughBusPlant) {
  BusPlantConfig c;
  FaultSpec delay = fault(FaultType::kDelayFrames, FaultTarget::kJoint, 2, 0.0, 0.003);
  delay.delay_cycles = 1;
  FaultSpec babble = fault(FaultType::kBabblingNode, FaultTarget::kJoint, 0, 0.001, 0.002);
  babble.can_id = 0x001;
  babble.frames_per_cycle = 8;
  c.faults = {delay, babble};
  run_up_csv(c, Eigen::Vector3d(0.0, 0.0, 0.03));
  bus_->start_faults(1 * kMs);
  EXPECT_TRUE(with_id(sync_k(1), co::tpdo_id(1, 3)).empty());  // held one cycle
  auto out = sync_k(2);
  EXPECT_EQ(with_id(out, 0x001).size(), 8u);  // babble from t0 + 1 ms
  EXPECT_EQ(out.front().can_id(), 0x001u);    // ahead of node 1's own frames
  auto t = with_id(out, co::tpdo_id(1, 3));
  ASSERT_EQ(t.size(), 1u);  // SYNC 1's TPDO1 (the velocity before the first advance: 0)
  EXPECT_EQ(co::get_i32(&t[0].data[0]), 0);
  EXPECT_EQ(with_id(sync_k(3), 0x001).size(), 8u);
  out = sync_k(4);  // both ended: SYNC 3's frame and SYNC 4's (queued behind it) come out together
  EXPECT_TRUE(with_id(out, 0x001).empty());
  t = with_id(out, co::tpdo_id(1, 3));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(co::get_i32(&t[1].data[0]), 3000000);  // 0.03 rad/s
  EXPECT_EQ(with_id(sync_k(5), co::tpdo_id(1, 3)).size(), 1u);
  const auto log = bus_->fault_log();
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1].frames, 16u);
}

TEST_F(BusPlantTest, SyncLossFaultsEveryEnabledDrive) {
  run_up_csv({}, Eigen::Vector3d(0.01, 0.01, 0.01));
  for (int k = 1; k <= 3; ++k) sync_k(k);
  // No more SYNC: the nodes are polled at 1 ms steps; 5 ms after the last SYNC nothing yet.
  for (std::uint64_t t = 4; t <= 8; ++t) {
    EXPECT_FALSE(bus_->poll(t * kMs));
    EXPECT_TRUE(with_id(collect(), co::emcy_id(1)).empty()) << t;
  }
  EXPECT_FALSE(bus_->poll(8 * kMs + 1));
  const auto out = collect();
  for (std::uint8_t n = 1; n <= 3; ++n) {
    const auto e = with_id(out, co::emcy_id(n));
    ASSERT_EQ(e.size(), 1u) << int(n);
    EXPECT_EQ(co::get_u16(e[0].data.data()), co::emcy::kCommunication);
    EXPECT_EQ(bus_->drive(n - 1).drive_state(), co::DriveState::kFaultReactionActive);
    EXPECT_EQ(bus_->drive(n - 1).demand().kind, JointDemandKind::kVelocity);
    EXPECT_EQ(bus_->drive(n - 1).demand().value, 0.0);
  }
}

// The CST brake: after a drive fault on every joint the damping torque -b q̇ brings the paper robot
// to rest. With the default b = 5e4 N·m·s/rad every mode decays (1 - T b / λ_i(H*) in (0, 1));
// beyond 2 λ_min / T = 2.18e5 the 1 ms hold is unstable on H*'s smallest eigenvalue (109 kg·m²).
TEST_F(BusPlantTest, CstBrakeBringsThePaperRobotToRestWithTheDefaultDamping) {
  BusPlantConfig c;
  c.faults = {fault(FaultType::kDriveFault, FaultTarget::kJoint, 0, 0.100),
              fault(FaultType::kDriveFault, FaultTarget::kJoint, 1, 0.100),
              fault(FaultType::kDriveFault, FaultTarget::kJoint, 2, 0.100)};
  make(DriveKind::kTorque, c);
  configure_and_start(false);
  enable_all();
  target_torque(0, 1000);  // 100 N·m
  target_torque(1, -800);
  target_torque(2, 500);
  bus_->start_faults(1 * kMs);
  for (int k = 1; k <= 101; ++k) sync_k(k);  // spin up until the faults at t0 + 100 ms
  ASSERT_EQ(bus_->drive(0).drive_state(), co::DriveState::kFault);
  const double v0 = bus_->plant().state().dq.norm();
  ASSERT_GT(v0, 1e-3);
  double previous = v0;
  int rest_ms = -1;
  for (int k = 102; k <= 700; ++k) {
    sync_k(k);
    const double v = bus_->plant().state().dq.norm();
    EXPECT_EQ(bus_->last_kind(), DriveKind::kTorque);
    EXPECT_LE(v, previous * (1 + 1e-9) + 1e-12) << k;  // never speeds up
    previous = v;
    if (rest_ms < 0 && v < 1e-3 * v0) rest_ms = k - 101;
  }
  EXPECT_LT(previous, 1e-6 * v0);
  ASSERT_GT(rest_ms, 0);
  // The slowest mode's per-cycle factor 1 - T b / λ_max, measured at the end: λ_max of H*.
  const Eigen::VectorXd dq_before = bus_->plant().state().dq;
  sync_k(701);
  const double slow = bus_->plant().state().dq.norm() / dq_before.norm();
  EXPECT_GT(slow, 0.0);
  EXPECT_LT(slow, 1.0);
  std::printf("[ brake    ] slowest mode: factor %.4f per ms, time constant %.1f ms, lambda_max ~ %.0f kg m^2\n", slow,
              -1.0 / std::log(slow), 1e-3 * 5e4 / (1.0 - slow));
  EXPECT_LT(rest_ms, 500);
  std::printf("[ brake    ] b = 5e4 N m s/rad: |dq| %.4g rad/s -> below 1e-3 of it after %d ms\n", v0, rest_ms);
}

TEST_F(BusPlantTest, CstBrakeBeyondTheStabilityBoundDiverges) {
  BusPlantConfig c;
  c.drives.resize(3);
  for (int i = 0; i < 3; ++i) {
    c.drives[static_cast<std::size_t>(i)].node_id = static_cast<std::uint8_t>(co::kFirstJointNode + i);
    c.drives[static_cast<std::size_t>(i)].brake_damping_nms = 3e5;  // > 2 λ_min / T
  }
  c.faults = {fault(FaultType::kDriveFault, FaultTarget::kJoint, 0, 0.050),
              fault(FaultType::kDriveFault, FaultTarget::kJoint, 1, 0.050),
              fault(FaultType::kDriveFault, FaultTarget::kJoint, 2, 0.050)};
  make(DriveKind::kTorque, c);
  configure_and_start(false);
  enable_all();
  target_torque(0, 1000);
  target_torque(1, -800);
  target_torque(2, 500);
  bus_->start_faults(1 * kMs);
  for (int k = 1; k <= 51; ++k) sync_k(k);
  const double v0 = bus_->plant().state().dq.norm();
  // The fastest mode (λ_min) takes over and flips sign every cycle, by 1 - T b / λ_min = -1.75.
  double before = 0.0;
  for (int k = 52; k <= 60; ++k) {
    before = bus_->plant().state().dq(2);
    sync_k(k);
  }
  const double ratio = bus_->plant().state().dq(2) / before;
  EXPECT_GT(bus_->plant().state().dq.norm(), 10 * v0);  // the bound in the header is real
  EXPECT_NEAR(ratio, 1.0 - 1e-3 * 3e5 / 109.0, 0.1);
  std::printf("[ brake    ] b = 3e5 N m s/rad: per-cycle factor of the fast mode %.3f (1 - T b / 109 = %.3f)\n", ratio,
              1.0 - 1e-3 * 3e5 / 109.0);
}

TEST_F(BusPlantTest, BadFaultsAreRefusedWithTheKey) {
  auto error = [&](std::vector<FaultSpec> faults) {
    BusPlantConfig c;
    c.faults = std::move(faults);
    try {
      make(DriveKind::kVelocityIdeal, c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  FaultSpec f = fault(FaultType::kDropFrames, FaultTarget::kJoint, 3, 0.0);
  EXPECT_EQ(error({f}), "BusPlant: faults[0] (drop_frames): node: joint4 does not exist (3 joints)");
  f.joint = 0;
  f.rate = -0.5;
  EXPECT_EQ(error({fault(FaultType::kBusOff, FaultTarget::kFirmware, 0, 0.0), f}),
            "BusPlant: faults[1] (drop_frames): rate: must be in [0, 1]");
  EXPECT_NE(error({fault(FaultType::kNavNan, FaultTarget::kJoint, 0, 0.0)}).find("node: must be 'navigation'"),
            std::string::npos);
  BusPlantConfig c;
  c.drives.resize(3);
  c.drives[1].brake_damping_nms = -1.0;
  EXPECT_THROW(make(DriveKind::kVelocityIdeal, c), std::invalid_argument);
}
}  // namespace
}  // namespace ff::sim::test
