// Commands to the controller application: each refusal reason, the queue, and what hold, stop,
// abort, acknowledge and recover do. The arm is the paper robot at rest on the lockstep port (the
// measurements do not follow the commands): what is tested is the controller's bookkeeping and
// the executive's mode and path, not tracking (tests/integration/command_run_test.cpp flies them).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::app {
namespace {

constexpr std::uint64_t kMs = 1'000'000;

class FakeDrives final : public hal::DriveControl {
 public:
  hal::Status request(hal::DriveRequest r) override {
    last = r;
    ++count;
    return hal::Status::kOk;
  }
  hal::DriveRequest last = hal::DriveRequest::kEnableOperation;
  int count = 0;
};

struct Rig {
  explicit Rig(double path_duration = 0.05, executive::InputMode mode = executive::InputMode::kVelocity)
      : port(3), controller(test::paper_robot(), config(path_duration, mode), executive::Ports{&port, &port, nullptr, &drives}) {}

  static ControllerConfig<3> config(double path_duration, executive::InputMode mode) {
    ControllerConfig<3> c;
    c.executive = test::paper_executive_config(mode);
    c.executive.path.displacement = Eigen::Vector3d(-0.01, 0.01, 0);
    c.executive.path.duration = path_duration;
    c.faults.velocity_max = Eigen::Vector3d::Constant(1.0);
    c.faults.safety.rest_frames = 5;
    return c;
  }

  // One cycle with the arm at rest at q0; `bad_velocity`: joint 0's velocity is NaN (an invalid
  // measurement, a degrading fault).
  void cycle(bool bad_velocity = false) {
    std::array<hal::JointMeasurement, 3> m{};
    const double q[3] = {M_PI / 4, -M_PI / 2, M_PI / 4};
    for (std::size_t i = 0; i < 3; ++i) {
      m[i].position_rad = q[i];
      m[i].stamp_ns = t;
      m[i].health = hal::JointHealth::kOk;
    }
    if (bad_velocity) m[0].velocity_rad_s = std::numeric_limits<double>::quiet_NaN();
    port.publish_joints(m);
    hal::BaseNavState nav;
    nav.stamp_ns = t;
    nav.health = hal::NavHealth::kOk;
    port.publish_navigation(nav);
    controller.begin_cycle(t);
    controller.receive();
    EXPECT_EQ(controller.compute(), CycleOutcome::kStepped);
    t += kMs;
  }
  void cycles(int n) {
    for (int k = 0; k < n; ++k) cycle();
  }

  Command go_by(double dx, double dy, double dz, double duration) {
    Command c;
    c.id = CommandId::kGoto;
    c.source = CommandSource::kGround;
    c.sequence = ++sequence;
    c.go.frame = GotoFrame::kRelative;
    c.go.position = {dx, dy, dz};
    c.go.duration_s = duration;
    return c;
  }
  Command simple(CommandId id) {
    Command c;
    c.id = id;
    c.source = CommandSource::kGround;
    c.sequence = ++sequence;
    return c;
  }
  // Every event of the log in order, as (kind, command sequence).
  std::vector<std::pair<CommandEventKind, std::uint32_t>> events() const {
    std::vector<std::pair<CommandEventKind, std::uint32_t>> out;
    const CommandLog& log = controller.command_log();
    for (std::uint64_t s = 0; s < log.total(); ++s) out.emplace_back(log.find(s)->kind, log.find(s)->command_sequence);
    return out;
  }
  const CommandEvent& last_event() const { return *controller.command_log().find(controller.command_log().total() - 1); }

  hal::sim::LockstepPort port;
  FakeDrives drives;
  Controller<3> controller;
  std::uint64_t t = 0;
  std::uint32_t sequence = 0;
};

using K = CommandEventKind;

TEST(Commands, TheScenarioPathIsCommandZeroAndCompletesAtItsEnd) {
  Rig r(0.05);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  EXPECT_EQ(r.controller.active_command(), 0);
  r.cycles(49);
  EXPECT_EQ(r.controller.active_command(), 0);  // the next frame's t = 49 ms < t_f
  r.cycle();
  EXPECT_EQ(r.controller.active_command(), -1);
  const auto ev = r.events();
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0], std::make_pair(K::kAccepted, 0u));
  EXPECT_EQ(ev[1], std::make_pair(K::kStarted, 0u));
  EXPECT_EQ(ev[2], std::make_pair(K::kCompleted, 0u));
  EXPECT_EQ(r.last_event().frame, 50u);  // logged after frame 49's step: the next frame is at t_f
  EXPECT_EQ(r.controller.command_counters().completed, 1u);
}

TEST(Commands, BeforeTheFirstOuterStepAGotoIsRefusedAsNotRunning) {
  Rig r;
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, 1)).reason, Refusal::kNotRunning);
  r.cycle();
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, 1)).reason, Refusal::kAccepted);
}

TEST(Commands, EachArgumentRefusalNamesItsReason) {
  Rig r;
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(r.controller.submit(r.go_by(nan, 0, 0, 1)).reason, Refusal::kNotFinite);
  EXPECT_EQ(r.controller.submit(r.go_by(0, 0, 0, std::numeric_limits<double>::infinity())).reason, Refusal::kNotFinite);
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, 0.0)).reason, Refusal::kMalformed);
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, -1.0)).reason, Refusal::kMalformed);
  r.cycle();
  Command c = r.go_by(0.01, 0, 0, 1);
  c.go.frame = GotoFrame::kAbsolute;
  c.go.position = {r.controller.executive().data().ee_position.x(), 0, 0};
  c.go.keep_orientation = false;
  c.go.orientation_wxyz = {0.9, 0, 0, 0};  // not unit
  EXPECT_EQ(r.controller.submit(c).reason, Refusal::kMalformed);
  c = r.go_by(0.01, 0, 0, 1);
  c.go.frame = static_cast<GotoFrame>(7);
  EXPECT_EQ(r.controller.submit(c).reason, Refusal::kMalformed);
  r.cycle();
  // The paper arm is planar: no joint moves Σ_E out of its plane.
  EXPECT_EQ(r.controller.submit(r.go_by(0, 0, 0.1, 10)).reason, Refusal::kOutOfWorkspace);
  EXPECT_EQ(r.controller.submit(r.go_by(500, 0, 0, 1000)).reason, Refusal::kOutOfWorkspace);
  r.cycle();
  // 1 m in 0.1 s peaks at 18.75 m/s: far over 1 rad/s at any joint of a 2-3 m arm.
  EXPECT_EQ(r.controller.submit(r.go_by(-0.7, 0.7, 0, 0.1)).reason, Refusal::kOverDriveLimits);
  EXPECT_EQ(r.controller.submit(r.go_by(-0.7, 0.7, 0, 100)).reason, Refusal::kAccepted);
  Command unknown = r.simple(static_cast<CommandId>(42));
  EXPECT_EQ(r.controller.submit(unknown).reason, Refusal::kUnknownCommand);
  const CommandCounters& n = r.controller.command_counters();
  EXPECT_EQ(n.refused[static_cast<std::size_t>(Refusal::kNotFinite)], 2u);
  EXPECT_EQ(n.refused[static_cast<std::size_t>(Refusal::kMalformed)], 4u);
  EXPECT_EQ(n.refused[static_cast<std::size_t>(Refusal::kOutOfWorkspace)], 2u);
  EXPECT_EQ(n.refused[static_cast<std::size_t>(Refusal::kOverDriveLimits)], 1u);
  EXPECT_EQ(n.refused[static_cast<std::size_t>(Refusal::kUnknownCommand)], 1u);
  EXPECT_EQ(n.accepted, 2u);  // the scenario's path and the slow goto
  EXPECT_EQ(r.last_event().kind, K::kRefused);
  EXPECT_EQ(r.last_event().reason, Refusal::kUnknownCommand);
  EXPECT_EQ(r.last_event().command_sequence, unknown.sequence);
}

TEST(Commands, AReplayedSequenceNumberAndAFloodAreRefusedAndCounted) {
  Rig r;
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  const Command a = r.go_by(0.01, 0, 0, 1);
  EXPECT_EQ(r.controller.submit(a).reason, Refusal::kAccepted);
  EXPECT_EQ(r.controller.submit(a).reason, Refusal::kReplayed);
  Command older = a;
  older.sequence = a.sequence - 1;
  EXPECT_EQ(r.controller.submit(older).reason, Refusal::kReplayed);
  // Each link has its own numbers: the same number from the bus is new.
  Command from_bus = r.simple(CommandId::kAbort);
  from_bus.source = CommandSource::kBus;
  from_bus.sequence = a.sequence;
  EXPECT_EQ(r.controller.submit(from_bus).reason, Refusal::kAccepted);
  // Four per cycle: the fifth in the same cycle is refused, the next cycle takes it.
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kAbort)).reason, Refusal::kFlood);
  r.cycle();
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kAbort)).reason, Refusal::kAccepted);
  EXPECT_EQ(r.controller.command_counters().refused[static_cast<std::size_t>(Refusal::kReplayed)], 2u);
  EXPECT_EQ(r.controller.command_counters().refused[static_cast<std::size_t>(Refusal::kFlood)], 1u);
}

TEST(Commands, AQueuedGotoStartsWhenTheOneBeforeItEnds) {
  Rig r(0.05);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  const Command a = r.go_by(0.01, 0, 0, 0.02);
  const Command b = r.go_by(0, 0.01, 0, 0.03);
  ASSERT_TRUE(r.controller.submit(a).accepted());
  ASSERT_TRUE(r.controller.submit(b).accepted());
  EXPECT_EQ(r.controller.queued_commands(), 2u);
  r.cycles(49);  // frames 1..49: the scenario's path (t_f 50 ms) goes on
  EXPECT_EQ(r.controller.active_command(), 0);
  r.cycle();  // frame 50: the path has ended, a starts
  EXPECT_EQ(r.controller.active_command(), static_cast<std::int64_t>(a.sequence));
  EXPECT_FALSE(r.controller.executive().path_pending());
  r.cycles(20);  // frames 51..70: a ends at frame 70 (20 ms), b starts
  EXPECT_EQ(r.controller.active_command(), static_cast<std::int64_t>(b.sequence));
  r.cycles(31);
  EXPECT_EQ(r.controller.active_command(), -1);
  const auto ev = r.events();
  const std::vector<std::pair<K, std::uint32_t>> want = {
      {K::kAccepted, 0},          {K::kStarted, 0},           {K::kAccepted, a.sequence}, {K::kAccepted, b.sequence},
      {K::kCompleted, 0},         {K::kStarted, a.sequence},  {K::kCompleted, a.sequence}, {K::kStarted, b.sequence},
      {K::kCompleted, b.sequence}};
  EXPECT_EQ(ev, want);
  // b's path starts from where Σ_E is (the arm at rest has not moved), not from a's target.
  const control::TrajectorySample start = r.controller.executive().trajectory().sample(0.0);
  EXPECT_NEAR((start.position - r.controller.executive().data().ee_position).norm(), 0.0, 1e-12);
}

TEST(Commands, TheQueueHoldsEightGotos) {
  Rig r(10.0);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(r.controller.submit(r.go_by(0.001, 0, 0, 1)).accepted());
  r.cycle();
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(r.controller.submit(r.go_by(0.001, 0, 0, 1)).accepted());
  r.cycle();
  EXPECT_EQ(r.controller.submit(r.go_by(0.001, 0, 0, 1)).reason, Refusal::kQueueFull);
  EXPECT_EQ(r.controller.queued_commands(), CommandQueue::kCapacity);
}

TEST(Commands, HoldEndsTheCurrentGotoAndDropsTheQueueAbortOnlyDropsTheQueue) {
  Rig r(10.0);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  const Command a = r.go_by(0.01, 0, 0, 1);
  ASSERT_TRUE(r.controller.submit(a).accepted());
  ASSERT_TRUE(r.controller.submit(r.simple(CommandId::kAbort)).accepted());
  EXPECT_EQ(r.controller.queued_commands(), 0u);
  EXPECT_EQ(r.controller.active_command(), 0);  // abort leaves the current path
  const Command b = r.go_by(0.01, 0, 0, 1);
  ASSERT_TRUE(r.controller.submit(b).accepted());
  ASSERT_TRUE(r.controller.submit(r.simple(CommandId::kHold)).accepted());
  EXPECT_EQ(r.controller.queued_commands(), 0u);
  EXPECT_EQ(r.controller.active_command(), -1);
  EXPECT_TRUE(r.controller.executive().path_pending());
  r.cycle();
  EXPECT_FALSE(r.controller.executive().path_pending());
  const control::TrajectorySample end = r.controller.executive().trajectory().sample(100.0);
  EXPECT_NEAR((end.position - r.controller.executive().data().ee_position).norm(), 0.0, 1e-12);
  EXPECT_EQ(r.controller.command_counters().dropped, 2u);
  EXPECT_EQ(r.controller.executive().mode(), fault::SafetyMode::kNominal);
}

TEST(Commands, StopHoldsThenDisablesAndRecoverBringsTheArmBack) {
  Rig r(10.0);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kRecover)).reason, Refusal::kWrongMode);
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kAcknowledge)).reason, Refusal::kWrongMode);
  ASSERT_TRUE(r.controller.submit(r.go_by(0.01, 0, 0, 1)).accepted());
  ASSERT_TRUE(r.controller.submit(r.simple(CommandId::kStop)).accepted());
  r.cycle();
  EXPECT_EQ(r.controller.executive().mode(), fault::SafetyMode::kSafeHold);
  EXPECT_EQ(r.controller.queued_commands(), 0u);
  EXPECT_EQ(r.controller.active_command(), -1);
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kStop)).reason, Refusal::kWrongMode);
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, 1)).reason, Refusal::kWrongMode);
  r.cycles(5);  // at rest for rest_frames: disabled
  EXPECT_EQ(r.controller.executive().mode(), fault::SafetyMode::kDisabled);
  EXPECT_EQ(r.drives.last, hal::DriveRequest::kDisableOperation);
  ASSERT_TRUE(r.controller.submit(r.simple(CommandId::kRecover)).accepted());
  EXPECT_EQ(r.drives.last, hal::DriveRequest::kFaultReset);
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kRecover)).reason, Refusal::kWrongMode);  // under way
  r.cycles(3);
  EXPECT_EQ(r.controller.executive().mode(), fault::SafetyMode::kNominal);
  EXPECT_EQ(r.drives.last, hal::DriveRequest::kEnableOperation);
  r.cycle();
  EXPECT_TRUE(r.controller.submit(r.go_by(0.01, 0, 0, 1)).accepted());
}

TEST(Commands, RecoverWithoutDriveControlIsRefusedSayingSo) {
  hal::sim::LockstepPort port(3);
  Controller<3> c(test::paper_robot(), Rig::config(10.0, executive::InputMode::kVelocity),
                  executive::Ports{&port, &port, nullptr});
  ASSERT_EQ(c.init(), executive::ExecutiveStatus::kOk);
  Command recover;
  recover.id = CommandId::kRecover;
  recover.source = CommandSource::kGround;
  recover.sequence = 1;
  EXPECT_EQ(c.submit(recover).reason, Refusal::kNoDriveControl);
}

TEST(Commands, AcknowledgeWhileTheFaultIsPresentIsRefusedAndAcceptedOnceItIsGone) {
  Rig r(10.0);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycle();
  r.cycle(true);  // an invalid measurement: degraded
  ASSERT_EQ(r.controller.executive().mode(), fault::SafetyMode::kDegraded);
  EXPECT_EQ(r.controller.submit(r.go_by(0.01, 0, 0, 1)).reason, Refusal::kWrongMode);
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kAcknowledge)).reason, Refusal::kFaultPresent);
  r.cycle();
  EXPECT_EQ(r.controller.submit(r.simple(CommandId::kAcknowledge)).reason, Refusal::kAccepted);
  EXPECT_EQ(r.controller.executive().mode(), fault::SafetyMode::kNominal);
}

TEST(Commands, AnAbsoluteGotoEndsAtItsTargetPose) {
  Rig r(0.01);
  ASSERT_EQ(r.controller.init(), executive::ExecutiveStatus::kOk);
  r.cycles(12);
  Command c = r.go_by(0, 0, 0, 0.5);
  c.go.frame = GotoFrame::kAbsolute;
  const Eigen::Vector3d p = r.controller.executive().data().ee_position + Eigen::Vector3d(0.02, -0.01, 0);
  c.go.position = {p.x(), p.y(), p.z()};
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond target(turn * Eigen::Quaterniond(r.controller.executive().data().ee_rotation));
  c.go.keep_orientation = false;
  c.go.orientation_wxyz = {target.w(), target.x(), target.y(), target.z()};
  ASSERT_TRUE(r.controller.submit(c).accepted());
  r.cycle();
  const control::TrajectorySample end = r.controller.executive().trajectory().sample(0.5);
  EXPECT_NEAR((end.position - p).norm(), 0.0, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(end.rotation * target.toRotationMatrix().transpose()).angle(), 0.0, 1e-9);
}

}  // namespace
}  // namespace ff::app
