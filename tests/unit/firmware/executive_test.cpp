// The cyclic executive against the lockstep port, with a minimal allocation-free stand-in plant.
#include <gtest/gtest.h>

#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::executive {
namespace {

ExecutiveConfig paper_config(InputMode mode) { return test::paper_executive_config(mode); }

// The arm at rest, sampled now (t_ns), as the port's clock says.
void publish_rest_state(hal::sim::LockstepPort& port, const double* q, std::size_t n, std::uint64_t t_ns = 0) {
  std::array<hal::JointMeasurement, 16> m{};
  for (std::size_t i = 0; i < n; ++i) {
    m[i].position_rad = q[i];
    m[i].stamp_ns = t_ns;
    m[i].health = hal::JointHealth::kOk;
  }
  port.publish_joints(std::span<const hal::JointMeasurement>(m.data(), n));
  hal::BaseNavState nav;
  nav.stamp_ns = t_ns;
  nav.health = hal::NavHealth::kOk;
  port.publish_navigation(nav);
  port.set_time_ns(t_ns);
}

TEST(Executive, RejectsPortWithWrongJointCount) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(2);
  Executive<3> exec(model, paper_config(InputMode::kTorque), executive::Ports{&port, &port, &port});
  EXPECT_EQ(exec.init(), ExecutiveStatus::kJointCountMismatch);
  EXPECT_EQ(exec.step(), ExecutiveStatus::kBadConfig);  // not initialised: does nothing
  EXPECT_EQ(port.write_count(), 0u);
}

TEST(Executive, RejectsBadGains) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  ExecutiveConfig c = paper_config(InputMode::kTorque);
  c.gains.beta_l = 1.5;
  Executive<3> exec(model, c, executive::Ports{&port, &port, &port});
  EXPECT_EQ(exec.init(), ExecutiveStatus::kBadConfig);
  c = paper_config(InputMode::kTorque);
  c.gains.k_lv(0, 0) = -1;
  Executive<3> exec2(model, c, executive::Ports{&port, &port, &port});
  EXPECT_EQ(exec2.init(), ExecutiveStatus::kBadConfig);
  const auto refused = [&](void (*change)(ExecutiveConfig&)) {
    ExecutiveConfig bad = paper_config(InputMode::kTorque);
    change(bad);
    Executive<3> e(model, bad, executive::Ports{&port, &port, &port});
    return e.init() == ExecutiveStatus::kBadConfig;
  };
  EXPECT_TRUE(refused([](ExecutiveConfig& b) { b.gains.task_rows = 0; }));
  EXPECT_TRUE(refused([](ExecutiveConfig& b) { b.gains.task_rows = 0x47; }));
  EXPECT_TRUE(refused([](ExecutiveConfig& b) {
    b.gains.null_space.form = control::NullSpaceForm::kJointDamping;
    b.gains.null_space.damping[1] = -2.0;
  }));
  EXPECT_TRUE(refused([](ExecutiveConfig& b) {
    b.gains.null_space.form = control::NullSpaceForm::kJointDamping;
    b.gains.null_space.reaction = true;
  }));
}

// A null-space form with zero gains is no term at all: the same commands, bit for bit, as none.
TEST(Executive, NullSpaceFormWithZeroGainsChangesNoCommand) {
  const model::Model<3> model(test::paper_robot());
  const double q[3] = {0.78, -1.57, 0.78};
  for (const InputMode mode : {InputMode::kTorque, InputMode::kVelocity}) {
    hal::sim::LockstepPort plain_port(3), zero_port(3);
    ExecutiveConfig zero = paper_config(mode);
    zero.gains.null_space.form = control::NullSpaceForm::kProjected;
    zero.gains.null_space.reaction = true;
    zero.gains.null_space.attitude_gain = 2.0;
    Executive<3> plain(model, paper_config(mode), executive::Ports{&plain_port, &plain_port, &plain_port});
    Executive<3> with_zero(model, zero, executive::Ports{&zero_port, &zero_port, &zero_port});
    ASSERT_EQ(plain.init(), ExecutiveStatus::kOk);
    ASSERT_EQ(with_zero.init(), ExecutiveStatus::kOk);
    for (int k = 0; k < 30; ++k) {
      publish_rest_state(plain_port, q, 3, static_cast<std::uint64_t>(k) * 1'000'000u);
      publish_rest_state(zero_port, q, 3, static_cast<std::uint64_t>(k) * 1'000'000u);
      ASSERT_EQ(plain.step(), ExecutiveStatus::kOk);
      ASSERT_EQ(with_zero.step(), ExecutiveStatus::kOk);
      EXPECT_EQ(plain.last_record().command, with_zero.last_record().command) << "frame " << k;
    }
    EXPECT_GT(plain.last_record().command.norm(), 0.0);  // the path has started: a real command
  }
}

TEST(Executive, NoMeasurementMeansNoCommand) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  Executive<3> exec(model, paper_config(InputMode::kVelocity), executive::Ports{&port, &port, &port});
  ASSERT_EQ(exec.init(), ExecutiveStatus::kOk);
  // A joint sample missing: no law runs, nothing is sent (degraded; it escalates if it persists).
  const double q[3] = {0.78, -1.57, 0.78};
  publish_rest_state(port, q, 3);
  std::array<hal::JointMeasurement, 3> m{};
  for (auto& s : m) s.health = hal::JointHealth::kOk;
  m[1].health = hal::JointHealth::kNoData;
  port.publish_joints(m);
  EXPECT_EQ(exec.step(), ExecutiveStatus::kMeasurementMissing);
  EXPECT_EQ(port.write_count(), 0u);
  EXPECT_EQ(exec.counters().measurement_missing, 1u);
  EXPECT_EQ(exec.mode(), fault::SafetyMode::kDegraded);
  // A drive reporting a fault withholds the law's command too, and puts the arm in safe hold: the
  // only command is the hold (zero joint velocity).
  m[1].health = hal::JointHealth::kDriveFault;
  port.publish_joints(m);
  EXPECT_EQ(exec.step(), ExecutiveStatus::kSafeHold);
  EXPECT_EQ(port.write_count(), 1u);
  for (double c : port.command()) EXPECT_EQ(c, 0.0);
  // With nothing from the port at all (a fresh executive), the same.
  hal::sim::LockstepPort empty(3);
  Executive<3> exec2(model, paper_config(InputMode::kVelocity), executive::Ports{&empty, &empty, &empty});
  ASSERT_EQ(exec2.init(), ExecutiveStatus::kOk);
  EXPECT_EQ(exec2.step(), ExecutiveStatus::kSafeHold);  // no navigation ever: stale
  EXPECT_EQ(exec2.counters().measurement_missing, 1u);
}

TEST(Executive, TorqueModeSendsOncePerOuterPeriodVelocityModeEveryFrame) {
  const model::Model<3> model(test::paper_robot());
  const double q[3] = {0.78, -1.57, 0.78};
  for (const InputMode mode : {InputMode::kTorque, InputMode::kVelocity}) {
    hal::sim::LockstepPort port(3);
    publish_rest_state(port, q, 3);
    Executive<3> exec(model, paper_config(mode), executive::Ports{&port, &port, &port});
    ASSERT_EQ(exec.init(), ExecutiveStatus::kOk);
    for (int k = 0; k < 100; ++k) {
      publish_rest_state(port, q, 3, static_cast<std::uint64_t>(k) * 1'000'000u);
      ASSERT_EQ(exec.step(), ExecutiveStatus::kOk);
      EXPECT_EQ(exec.last_record().sequence, static_cast<std::uint64_t>(k));
      EXPECT_EQ(exec.last_record().outer_step, k % 10 == 0);
    }
    EXPECT_EQ(exec.counters().outer_steps, 10u);
    EXPECT_EQ(port.write_count(), mode == InputMode::kTorque ? 10u : 100u);
    EXPECT_EQ(port.command_mode(), mode == InputMode::kTorque ? hal::CommandMode::kTorque : hal::CommandMode::kVelocity);
  }
}

}  // namespace
}  // namespace ff::executive
