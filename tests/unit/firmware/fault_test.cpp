// Fault protection: the detectors, the safety mode machine, the event log, and the executive's
// reactions (safe hold, disable, recovery) against the lockstep port.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/fault/fault.hpp"
#include "ff/firmware/fault/fault_monitor.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::fault {
namespace {

constexpr std::uint64_t kMs = 1'000'000;

std::array<hal::JointMeasurement, 3> healthy(std::uint64_t t_ns, double dq = 0.0) {
  std::array<hal::JointMeasurement, 3> m{};
  const double q[3] = {0.78, -1.57, 0.78};
  for (std::size_t i = 0; i < 3; ++i) {
    m[i].position_rad = q[i] + dq * static_cast<double>(t_ns) * 1e-9;  // consistent with its velocity
    m[i].velocity_rad_s = dq;
    m[i].stamp_ns = t_ns;
    m[i].health = hal::JointHealth::kOk;
  }
  return m;
}

hal::BaseNavState nav_at(std::uint64_t t_ns) {
  hal::BaseNavState n;
  n.stamp_ns = t_ns;
  n.health = hal::NavHealth::kOk;
  return n;
}

MonitorInput input_at(std::uint64_t t_ns, const hal::LinkHealth* link = nullptr) {
  MonitorInput in;
  in.joint_status = hal::Status::kOk;
  in.nav_status = hal::Status::kOk;
  in.now_ns = t_ns;
  in.link = link;
  return in;
}

TEST(FaultLog, KeepsSequenceCountsAndFirstFrameAcrossWrap) {
  FaultLog log;
  for (std::uint64_t i = 0; i < FaultLog::kCapacity + 10; ++i) {
    FaultEvent e;
    e.frame = 100 + i;
    e.fault = i % 2 ? Fault::kEmcy : Fault::kCount;
    log.push(e);
  }
  EXPECT_EQ(log.total(), FaultLog::kCapacity + 10);
  EXPECT_EQ(log.find(0), nullptr);   // overwritten
  EXPECT_EQ(log.find(9), nullptr);
  ASSERT_NE(log.find(10), nullptr);
  EXPECT_EQ(log.find(10)->sequence, 10u);
  EXPECT_EQ(log.find(10)->frame, 110u);
  EXPECT_EQ(log.find(log.total()), nullptr);  // not yet written
  EXPECT_EQ(log.count(Fault::kEmcy), (FaultLog::kCapacity + 10) / 2);
}

TEST(SafetyManager, DegradedFaultDegradesAndEscalatesWhenItPersists) {
  SafetyManager s;
  FaultSet f;
  f.raise(Fault::kTpdoMissing, 1, 0.0);
  EXPECT_EQ(s.update(0, 0, f, false), SafetyMode::kDegraded);
  EXPECT_EQ(s.update(1, kMs, f, false), SafetyMode::kDegraded);
  EXPECT_EQ(s.update(2, 2 * kMs, f, false), SafetyMode::kSafeHold);  // the 3rd consecutive frame
  // The fault's appearance is one event, then one per mode change.
  EXPECT_EQ(s.log().count(Fault::kTpdoMissing), 1u);
  EXPECT_EQ(s.log().total(), 3u);  // fault, degraded, safe hold
  ASSERT_NE(s.log().find(0), nullptr);
  EXPECT_EQ(s.log().find(0)->fault, Fault::kTpdoMissing);
  EXPECT_EQ(s.log().find(0)->source, 1);
}

TEST(SafetyManager, IsolatedMissesOnlyDegrade) {
  SafetyManager s;
  FaultSet miss;
  miss.raise(Fault::kTpdoMissing, 0, 0.0);
  const FaultSet none;
  for (std::uint64_t k = 0; k < 30; ++k) s.update(k, k * kMs, k % 3 == 0 ? miss : none, false);
  EXPECT_EQ(s.mode(), SafetyMode::kDegraded);
  EXPECT_EQ(s.log().count(Fault::kTpdoMissing), 10u);  // each reappearance is logged
}

TEST(SafetyManager, SafeHoldDisablesAtRestOrQuickStopsOnTimeout) {
  SafetyConfig c;
  c.rest_frames = 5;
  c.safe_hold_timeout_ns = 100 * kMs;
  FaultSet f;
  f.raise(Fault::kEmcy, 2, 0x2310);
  {
    SafetyManager s(c);
    EXPECT_EQ(s.update(0, 0, f, false), SafetyMode::kSafeHold);
    for (std::uint64_t k = 1; k < 5; ++k) EXPECT_EQ(s.update(k, k * kMs, f, true), SafetyMode::kSafeHold);
    EXPECT_EQ(s.take_action(), SafetyManager::Action::kNone);
    EXPECT_EQ(s.update(5, 5 * kMs, f, true), SafetyMode::kDisabled);  // 5 frames at rest
    EXPECT_EQ(s.take_action(), SafetyManager::Action::kDisableOperation);
    EXPECT_EQ(s.take_action(), SafetyManager::Action::kNone);  // taken once
    EXPECT_FALSE(s.recover());  // the fault is still present
    EXPECT_EQ(s.update(6, 6 * kMs, FaultSet{}, true), SafetyMode::kDisabled);  // never automatic
    EXPECT_TRUE(s.recover());
    EXPECT_EQ(s.mode(), SafetyMode::kNominal);
  }
  {
    SafetyManager s(c);
    for (std::uint64_t k = 0; k < 100; ++k) EXPECT_EQ(s.update(k, k * kMs, f, false), SafetyMode::kSafeHold);
    EXPECT_EQ(s.update(100, 100 * kMs, f, false), SafetyMode::kDisabled);
    EXPECT_EQ(s.take_action(), SafetyManager::Action::kQuickStop);
  }
}

TEST(SafetyManager, AcknowledgeOnlyFromDegradedWithoutFaults) {
  SafetyManager s;
  EXPECT_FALSE(s.acknowledge());  // nominal
  FaultSet w;
  w.raise(Fault::kBusErrorWarning, -1, 0.0);
  s.update(0, 0, w, false);
  EXPECT_FALSE(s.acknowledge());  // still present
  s.update(1, kMs, FaultSet{}, false);
  EXPECT_EQ(s.mode(), SafetyMode::kDegraded);
  EXPECT_TRUE(s.acknowledge());
  EXPECT_EQ(s.mode(), SafetyMode::kNominal);
  EXPECT_FALSE(s.recover());  // not disabled
}

TEST(FaultMonitor, HealthFlagsMapToFaults) {
  FaultMonitor<3> m(FaultConfig<3>{});
  auto j = healthy(5 * kMs);
  m.evaluate(input_at(5 * kMs), j, nav_at(5 * kMs));
  EXPECT_TRUE(m.faults().empty());
  EXPECT_TRUE(m.usable());
  j[0].health = hal::JointHealth::kNoData;
  j[1].health = hal::JointHealth::kDriveFault;
  j[2].health = hal::JointHealth::kNotOperational;
  m.evaluate(input_at(5 * kMs), j, nav_at(5 * kMs));
  EXPECT_TRUE(m.faults().has(Fault::kTpdoMissing));
  EXPECT_TRUE(m.faults().has(Fault::kDriveFault));
  EXPECT_TRUE(m.faults().has(Fault::kLeftOperation));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kDriveFault)], 1);
  EXPECT_FALSE(m.usable());
  EXPECT_FALSE(m.joint_usable(0));
  // Not operational is expected while the drives are disabled on purpose.
  MonitorInput in = input_at(5 * kMs);
  in.drives_should_be_enabled = false;
  m.evaluate(in, j, nav_at(5 * kMs));
  EXPECT_FALSE(m.faults().has(Fault::kLeftOperation));
  // A port that cannot read: every joint missing.
  in = input_at(5 * kMs);
  in.joint_status = hal::Status::kBusError;
  m.evaluate(in, healthy(5 * kMs), nav_at(5 * kMs));
  EXPECT_TRUE(m.faults().has(Fault::kTpdoMissing));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kTpdoMissing)], -1);
}

TEST(FaultMonitor, StaleSamplesAndNavigationDropout) {
  FaultMonitor<3> m(FaultConfig<3>{});
  const std::uint64_t now = 100 * kMs;
  auto j = healthy(now - 3 * kMs);  // exactly the bound: fresh
  m.evaluate(input_at(now), j, nav_at(now - 25 * kMs));
  EXPECT_TRUE(m.faults().empty());
  j = healthy(now - 3 * kMs - 1);
  m.evaluate(input_at(now), j, nav_at(now - 25 * kMs - 1));
  EXPECT_TRUE(m.faults().has(Fault::kMeasurementStale));
  EXPECT_TRUE(m.faults().has(Fault::kNavigationStale));
  EXPECT_NEAR(m.faults().value[static_cast<std::size_t>(Fault::kNavigationStale)], 0.025, 1e-9);
  MonitorInput in = input_at(now);
  in.nav_status = hal::Status::kNotReady;
  m.evaluate(in, healthy(now), nav_at(now));
  EXPECT_TRUE(m.faults().has(Fault::kNavigationStale));
  EXPECT_FALSE(m.usable());
}

TEST(FaultMonitor, NonFiniteAndImpossibleValues) {
  FaultMonitor<3> m(FaultConfig<3>{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto j = healthy(kMs);
  j[2].position_rad = nan;
  m.evaluate(input_at(kMs), j, nav_at(kMs));
  EXPECT_TRUE(m.faults().has(Fault::kInvalidMeasurement));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kInvalidMeasurement)], 2);
  j = healthy(kMs);
  j[0].velocity_rad_s = 1e3;  // no joint of this class turns at 1000 rad/s
  m.evaluate(input_at(kMs), j, nav_at(kMs));
  EXPECT_TRUE(m.faults().has(Fault::kInvalidMeasurement));
  for (int which = 0; which < 4; ++which) {
    hal::BaseNavState n = nav_at(kMs);
    if (which == 0) n.position_m[1] = nan;
    if (which == 1) n.attitude_wxyz = {0.9, 0.0, 0.0, 0.0};  // not a unit quaternion
    if (which == 2) n.angular_velocity_rad_s[2] = 50.0;
    if (which == 3) n.health = hal::NavHealth::kInvalid;
    m.evaluate(input_at(kMs), healthy(kMs), n);
    EXPECT_TRUE(m.faults().has(Fault::kInvalidMeasurement)) << which;
    EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kInvalidMeasurement)], 3) << which;  // node N
    EXPECT_FALSE(m.usable()) << which;
    EXPECT_TRUE(m.joint_usable(0)) << which;  // the joints themselves are fine
  }
}

TEST(FaultMonitor, LimitsOnUsableSamples) {
  FaultConfig<3> c;
  c.position_max(0) = 0.5;
  c.velocity_max(1) = 1.0;
  c.torque_max(2) = 10.0;
  FaultMonitor<3> m(c);
  auto j = healthy(kMs);
  j[1].velocity_rad_s = -1.5;
  j[2].torque_nm = 11.0;
  m.evaluate(input_at(kMs), j, nav_at(kMs));
  EXPECT_TRUE(m.faults().has(Fault::kPositionLimit));  // q0 = 0.78 > 0.5
  EXPECT_TRUE(m.faults().has(Fault::kVelocityLimit));
  EXPECT_TRUE(m.faults().has(Fault::kTorqueLimit));
  EXPECT_DOUBLE_EQ(m.faults().value[static_cast<std::size_t>(Fault::kVelocityLimit)], -1.5);
}

TEST(FaultMonitor, StuckEncoderIsCaughtByTheVelocityIntegral) {
  FaultMonitor<3> m(FaultConfig<3>{});
  // Joint 0 turns at 0.2 rad/s; its position follows, then sticks at frame 20.
  double q_true = 0.0;
  int detected_at = -1;
  for (int k = 0; k < 60; ++k) {
    const std::uint64_t t = static_cast<std::uint64_t>(k) * kMs;
    auto j = healthy(t, 0.0);
    j[0].velocity_rad_s = 0.2;
    j[0].position_rad = k < 20 ? q_true : 0.2 * 19e-3;
    m.evaluate(input_at(t), j, nav_at(t));
    if (k < 20) {
      EXPECT_FALSE(m.faults().has(Fault::kEncoderMismatch)) << k;
    }
    if (detected_at < 0 && m.faults().has(Fault::kEncoderMismatch)) detected_at = k;
    q_true += 0.2e-3;
  }
  // 1 mrad at 0.2 rad/s: 5 ms after it stuck.
  EXPECT_GE(detected_at, 24);
  EXPECT_LE(detected_at, 26);
}

TEST(FaultMonitor, LinkHealthAndSlips) {
  FaultMonitor<3> m(FaultConfig<3>{});
  hal::LinkHealth l;
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  EXPECT_TRUE(m.faults().empty());
  l.heartbeat_lost = 1u << 3;  // the navigation node
  l.emcy_active = 1u << 1;
  l.last_emcy_code = 0x2310;
  l.buses[0].state = hal::BusState::kErrorPassive;
  l.buses[0].tx_timeouts = 2;
  MonitorInput in = input_at(kMs, &l);
  in.slip_run = 3;
  m.evaluate(in, healthy(kMs), nav_at(kMs));
  EXPECT_TRUE(m.faults().has(Fault::kHeartbeatLost));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kHeartbeatLost)], 3);
  EXPECT_TRUE(m.faults().has(Fault::kEmcy));
  EXPECT_DOUBLE_EQ(m.faults().value[static_cast<std::size_t>(Fault::kEmcy)], 0x2310);
  EXPECT_TRUE(m.faults().has(Fault::kBusErrorPassive));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kBusErrorPassive)], fault::bus_source(0));
  EXPECT_TRUE(m.faults().has(Fault::kTxTimeout));
  EXPECT_TRUE(m.faults().has(Fault::kSlipRun));
  // The counters did not grow since: no new TX timeout.
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  EXPECT_FALSE(m.faults().has(Fault::kTxTimeout));
  l.buses[0].state = hal::BusState::kBusOff;
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  EXPECT_TRUE(m.faults().has(Fault::kBusOff));
}

// With several buses each fault names the bus that raised it.
TEST(FaultMonitor, BusFaultsNameTheirBus) {
  FaultMonitor<3> m(FaultConfig<3>{});
  hal::LinkHealth l;
  l.bus_count = 3;
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  EXPECT_TRUE(m.faults().empty());
  l.buses[2].state = hal::BusState::kBusOff;
  l.buses[1].send_failures = 4;
  l.buses[2].tx_timeouts = 1;
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  ASSERT_TRUE(m.faults().has(Fault::kBusOff));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kBusOff)], fault::bus_source(2));
  ASSERT_TRUE(m.faults().has(Fault::kTxTimeout));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kTxTimeout)], fault::bus_source(1));
  EXPECT_DOUBLE_EQ(m.faults().value[static_cast<std::size_t>(Fault::kTxTimeout)], 5.0);
  // A bus beyond bus_count is not looked at.
  l.buses[2].state = hal::BusState::kErrorActive;
  l.buses[3].state = hal::BusState::kBusOff;
  m.evaluate(input_at(kMs, &l), healthy(kMs), nav_at(kMs));
  EXPECT_FALSE(m.faults().has(Fault::kBusOff));
}

TEST(FaultMonitor, CommandsAreClampedNeverWrapped) {
  FaultConfig<3> c;
  c.command_max = Eigen::Vector3d(10, 20, 30);
  FaultMonitor<3> m(c);
  m.evaluate(input_at(kMs), healthy(kMs), nav_at(kMs));
  Eigen::Vector3d cmd(5, -25, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(m.check_command(cmd));
  EXPECT_EQ(cmd, Eigen::Vector3d(5, -20, 0));
  EXPECT_TRUE(m.faults().has(Fault::kCommandSaturated));
  EXPECT_EQ(m.faults().source[static_cast<std::size_t>(Fault::kCommandSaturated)], 1);
  Eigen::Vector3d ok(1, 2, 3);
  m.evaluate(input_at(kMs), healthy(kMs), nav_at(kMs));
  EXPECT_FALSE(m.check_command(ok));
  EXPECT_TRUE(m.faults().empty());
}

// ---- the executive's reactions ----

class FakeDrives final : public hal::DriveControl {
 public:
  hal::Status request(hal::DriveRequest r) override {
    last = r;
    ++count;
    return refuse ? hal::Status::kBusError : hal::Status::kOk;
  }
  hal::DriveRequest last = hal::DriveRequest::kEnableOperation;
  int count = 0;
  bool refuse = false;
};

executive::ExecutiveConfig config(executive::InputMode mode) { return test::paper_executive_config(mode); }

void publish(hal::sim::LockstepPort& port, std::uint64_t t, const std::array<hal::JointMeasurement, 3>& j) {
  port.set_time_ns(t);
  port.publish_joints(j);
  port.publish_navigation(nav_at(t));
}

TEST(ExecutiveFaults, VelocityInputHoldsZeroThenDisablesAtRest) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  FakeDrives drives;
  FaultConfig<3> fc;
  fc.safety.rest_frames = 10;
  executive::Executive<3> exec(model, config(executive::InputMode::kVelocity), executive::Ports{&port, &port, &port, &drives}, fc);
  ASSERT_EQ(exec.init(), executive::ExecutiveStatus::kOk);
  std::uint64_t k = 0;
  for (; k < 20; ++k) {
    publish(port, k * kMs, healthy(k * kMs, 0.05));
    EXPECT_EQ(exec.step(), executive::ExecutiveStatus::kOk);
  }
  // Joint 2's PDO goes missing: degraded for two frames (no command), safe hold at the third.
  for (int miss = 0; miss < 3; ++miss, ++k) {
    auto j = healthy(k * kMs, 0.05);
    j[2].health = hal::JointHealth::kNoData;
    publish(port, k * kMs, j);
    const std::uint64_t writes = port.write_count();
    const executive::ExecutiveStatus st = exec.step();
    if (miss < 2) {
      EXPECT_EQ(st, executive::ExecutiveStatus::kMeasurementMissing);
      EXPECT_EQ(exec.mode(), SafetyMode::kDegraded);
      EXPECT_EQ(port.write_count(), writes);
    } else {
      EXPECT_EQ(st, executive::ExecutiveStatus::kSafeHold);
      EXPECT_EQ(port.write_count(), writes + 1);
      for (double c : port.command()) EXPECT_EQ(c, 0.0);
    }
    EXPECT_EQ(exec.last_record().sequence, k);
    EXPECT_NE(exec.last_record().faults & (1u << static_cast<unsigned>(Fault::kTpdoMissing)), 0u);
  }
  // The joints come to rest (the drives follow q̇_d = 0): disabled after rest_frames.
  for (int i = 0; i < 10; ++i, ++k) {
    publish(port, k * kMs, healthy(k * kMs, 0.0));
    exec.step();
  }
  EXPECT_EQ(exec.mode(), SafetyMode::kDisabled);
  EXPECT_EQ(drives.last, hal::DriveRequest::kDisableOperation);
  EXPECT_EQ(drives.count, 1);
  const std::uint64_t writes = port.write_count();
  auto off = healthy(k * kMs);
  for (auto& s : off) s.health = hal::JointHealth::kNotOperational;
  publish(port, k * kMs, off);
  EXPECT_EQ(exec.step(), executive::ExecutiveStatus::kDisabled);
  ++k;
  EXPECT_EQ(port.write_count(), writes);  // nothing commanded while disabled
  EXPECT_FALSE(exec.monitor().faults().has(Fault::kLeftOperation));  // expected, not a fault

  // Recovery: fault reset, then enable; nominal once every drive is back.
  EXPECT_TRUE(exec.request_recovery());
  EXPECT_EQ(drives.last, hal::DriveRequest::kFaultReset);
  publish(port, k * kMs, off);
  exec.step();
  ++k;
  EXPECT_EQ(drives.last, hal::DriveRequest::kEnableOperation);
  EXPECT_EQ(exec.mode(), SafetyMode::kDisabled);
  publish(port, k * kMs, healthy(k * kMs));
  exec.step();
  ++k;
  EXPECT_EQ(exec.mode(), SafetyMode::kNominal);
  EXPECT_FALSE(exec.recovering());
  // Back in control, holding the pose: the next outer frame commands (nearly) nothing.
  for (int i = 0; i < 12; ++i, ++k) {
    publish(port, k * kMs, healthy(k * kMs));
    EXPECT_EQ(exec.step(), executive::ExecutiveStatus::kOk);
  }
  EXPECT_LT(exec.last_record().position_error, 1e-9);
  // The log has every event in order, the sequence numbers without a gap.
  const FaultLog& log = exec.fault_log();
  for (std::uint64_t s = 0; s < log.total(); ++s) {
    ASSERT_NE(log.find(s), nullptr);
    EXPECT_EQ(log.find(s)->sequence, s);
  }
  EXPECT_EQ(log.count(Fault::kTpdoMissing), 1u);
}

TEST(ExecutiveFaults, TorqueInputDampsEveryFrameAgainstTheMotion) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  FakeDrives drives;
  executive::Executive<3> exec(model, config(executive::InputMode::kTorque), executive::Ports{&port, &port, &port, &drives});
  ASSERT_EQ(exec.init(), executive::ExecutiveStatus::kOk);
  publish(port, 0, healthy(0, 0.1));
  exec.step();
  auto j = healthy(kMs, 0.1);
  j[0].health = hal::JointHealth::kDriveFault;  // safe hold at once
  publish(port, kMs, j);
  EXPECT_EQ(exec.step(), executive::ExecutiveStatus::kSafeHold);
  const std::uint64_t writes = port.write_count();
  for (std::uint64_t k = 2; k < 5; ++k) {
    publish(port, k * kMs, healthy(k * kMs, 0.1));
    EXPECT_EQ(exec.step(), executive::ExecutiveStatus::kSafeHold);
  }
  EXPECT_EQ(port.write_count(), writes + 3);  // every frame, not once per outer period
  // τ = −(c/T1)·H*·q̇ with q̇ = 0.1·(1,1,1): power τ·q̇ < 0 (it takes energy out).
  Eigen::Vector3d tau(port.command()[0], port.command()[1], port.command()[2]);
  EXPECT_LT(tau.dot(Eigen::Vector3d::Constant(0.1)), 0.0);
  // Equal to the formula.
  model::Data<3> d;
  model.update_kinematics(d, model::BaseState{}, Eigen::Vector3d(0.78, -1.57, 0.78) + Eigen::Vector3d::Constant(0.1 * 4e-3));
  model.update_inertia(d);
  model.update_reduced_inertia(d);
  const Eigen::Vector3d expected = -(0.05 / 0.001) * (d.h_star * Eigen::Vector3d::Constant(0.1));
  EXPECT_LT((tau - expected).norm(), 1e-9 * expected.norm());
}

TEST(ExecutiveFaults, RefusedDriveRequestsAreRetriedAndRecoveryRefusedWithLinkFaults) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  FakeDrives drives;
  drives.refuse = true;
  FaultConfig<3> fc;
  fc.safety.rest_frames = 1;
  executive::Executive<3> exec(model, config(executive::InputMode::kVelocity), executive::Ports{&port, &port, &port, &drives}, fc);
  ASSERT_EQ(exec.init(), executive::ExecutiveStatus::kOk);
  auto j = healthy(0);
  j[1].health = hal::JointHealth::kDriveFault;
  publish(port, 0, j);
  exec.step();  // safe hold, at rest → disabled in the same frame
  EXPECT_EQ(exec.mode(), SafetyMode::kDisabled);
  EXPECT_EQ(exec.counters().drive_request_failures, 1u);
  publish(port, kMs, j);
  exec.step();
  EXPECT_EQ(exec.counters().drive_request_failures, 2u);  // retried
  drives.refuse = false;
  publish(port, 2 * kMs, j);
  exec.step();
  EXPECT_EQ(exec.counters().drive_requests, 1u);
  EXPECT_EQ(drives.last, hal::DriveRequest::kDisableOperation);
  // A stale navigation is not something a fault reset can clear.
  publish(port, 3 * kMs, j);
  port.publish_navigation(nav_at(0));
  port.set_time_ns(100 * kMs);
  exec.step();
  EXPECT_FALSE(exec.request_recovery());
}

TEST(ExecutiveFaults, RejectsBadFaultConfig) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  FaultConfig<3> fc;
  fc.hold_damping = 0.9;  // beyond what the 1 ms delayed damping can take
  executive::Executive<3> exec(model, config(executive::InputMode::kTorque), executive::Ports{&port, &port, &port}, fc);
  EXPECT_EQ(exec.init(), executive::ExecutiveStatus::kBadConfig);
  fc = FaultConfig<3>{};
  fc.position_min(1) = 1.0;
  fc.position_max(1) = 0.0;
  executive::Executive<3> exec2(model, config(executive::InputMode::kTorque), executive::Ports{&port, &port, &port}, fc);
  EXPECT_EQ(exec2.init(), executive::ExecutiveStatus::kBadConfig);
}

}  // namespace
}  // namespace ff::fault
