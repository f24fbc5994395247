// The executive's refusals and failure statuses that the nominal runs never reach: every status's
// text, each out-of-range configuration field, a port that refuses the command, and an H* that is
// not positive definite (a massless last link).
#include <gtest/gtest.h>

#include <array>
#include <limits>

#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::executive {
namespace {

ExecutiveConfig paper_config(InputMode mode) { return test::paper_executive_config(mode); }

void publish_rest_state(hal::sim::LockstepPort& port) {
  const double q[3] = {0.78, -1.57, 0.78};
  std::array<hal::JointMeasurement, 3> m{};
  for (std::size_t i = 0; i < 3; ++i) {
    m[i].position_rad = q[i];
    m[i].health = hal::JointHealth::kOk;
  }
  port.publish_joints(m);
  hal::BaseNavState nav;
  nav.health = hal::NavHealth::kOk;
  port.publish_navigation(nav);
}

// Reads from the lockstep port; every write is refused as a bus error.
class RefusingJoints final : public hal::JointIo {
 public:
  explicit RefusingJoints(hal::sim::LockstepPort& port) : port_(port) {}
  [[nodiscard]] std::size_t joint_count() const override { return port_.joint_count(); }
  hal::Status read(std::span<hal::JointMeasurement> out) override { return port_.read(out); }
  hal::Status write(hal::CommandMode, std::span<const double>) override {
    ++writes;
    return hal::Status::kBusError;
  }
  int writes = 0;

 private:
  hal::sim::LockstepPort& port_;
};

TEST(ExecutiveStatus, EveryStatusHasItsText) {
  EXPECT_STREQ(to_string(ExecutiveStatus::kOk), "ok");
  EXPECT_STREQ(to_string(ExecutiveStatus::kJointCountMismatch), "joint count mismatch");
  EXPECT_STREQ(to_string(ExecutiveStatus::kBadConfig), "bad configuration");
  EXPECT_STREQ(to_string(ExecutiveStatus::kMeasurementMissing), "measurement missing");
  EXPECT_STREQ(to_string(ExecutiveStatus::kSingularInertia), "singular reduced inertia");
  EXPECT_STREQ(to_string(ExecutiveStatus::kWriteFailed), "command write failed");
  EXPECT_STREQ(to_string(static_cast<ExecutiveStatus>(200)), "unknown");
}

TEST(ExecutiveStatus, EachOutOfRangeFieldIsRefused) {
  const model::Model<3> model(test::paper_robot());
  hal::sim::LockstepPort port(3);
  struct Case {
    const char* what;
    void (*spoil)(ExecutiveConfig&);
  };
  const Case cases[] = {
      {"kp = 0", [](ExecutiveConfig& c) { c.gains.kp = 0; }},
      {"ko < 0", [](ExecutiveConfig& c) { c.gains.ko = -1; }},
      {"K_AV not symmetric", [](ExecutiveConfig& c) { c.gains.k_av(0, 1) = 10; }},
      {"alpha_L < 0", [](ExecutiveConfig& c) { c.gains.alpha_l = -0.1; }},
      {"alpha_A < 0", [](ExecutiveConfig& c) { c.gains.alpha_a = -0.1; }},
      {"beta_L < 0", [](ExecutiveConfig& c) { c.gains.beta_l = -0.1; }},
      {"beta_A > 1", [](ExecutiveConfig& c) { c.gains.beta_a = 1.1; }},
      {"T1 = 0", [](ExecutiveConfig& c) { c.inner_period = 0; }},
      {"no minor frame", [](ExecutiveConfig& c) { c.minor_frames_per_outer = 0; }},
      {"t_f = 0", [](ExecutiveConfig& c) { c.path.duration = 0; }},
      {"displacement not finite", [](ExecutiveConfig& c) { c.path.displacement.x() = std::numeric_limits<double>::infinity(); }},
      {"rotation axis not unit", [](ExecutiveConfig& c) {
         c.path.rotation_angle = 0.5;
         c.path.rotation_axis = Eigen::Vector3d(0, 0, 2);
       }},
  };
  for (const Case& k : cases) {
    ExecutiveConfig c = paper_config(InputMode::kTorque);
    k.spoil(c);
    Executive<3> exec(model, c, executive::Ports{&port, &port, &port});
    EXPECT_EQ(exec.init(), ExecutiveStatus::kBadConfig) << k.what;
    EXPECT_EQ(exec.step(), ExecutiveStatus::kBadConfig) << k.what;
  }
  // A turn about a unit axis is accepted.
  ExecutiveConfig c = paper_config(InputMode::kTorque);
  c.path.rotation_angle = 0.5;
  Executive<3> exec(model, c, executive::Ports{&port, &port, &port});
  EXPECT_EQ(exec.init(), ExecutiveStatus::kOk);
  EXPECT_EQ(port.write_count(), 0u);
}

TEST(ExecutiveStatus, RefusedWriteIsCountedAndReported) {
  const model::Model<3> model(test::paper_robot());
  for (const InputMode mode : {InputMode::kTorque, InputMode::kVelocity}) {
    hal::sim::LockstepPort port(3);
    publish_rest_state(port);
    RefusingJoints joints(port);
    Executive<3> exec(model, paper_config(mode), executive::Ports{&joints, &port, &port});
    ASSERT_EQ(exec.init(), ExecutiveStatus::kOk);
    EXPECT_EQ(exec.step(), ExecutiveStatus::kWriteFailed);  // frame 0 is an outer frame: both modes send
    EXPECT_EQ(exec.counters().write_failures, 1u);
    EXPECT_EQ(exec.last_record().status, ExecutiveStatus::kWriteFailed);
    EXPECT_EQ(joints.writes, 1);
  }
}

TEST(ExecutiveStatus, NotPositiveDefiniteReducedInertiaSendsNoVelocity) {
  model::ModelParams<3> p = test::paper_robot();
  p.link[2] = model::BodyInertia{};  // massless last link: the last row and column of H* are zero
  const model::Model<3> model(p);
  hal::sim::LockstepPort port(3);
  publish_rest_state(port);
  Executive<3> exec(model, paper_config(InputMode::kVelocity), executive::Ports{&port, &port, &port});
  ASSERT_EQ(exec.init(), ExecutiveStatus::kOk);
  EXPECT_EQ(exec.step(), ExecutiveStatus::kSingularInertia);
  EXPECT_EQ(exec.counters().singular_inertia, 1u);
  EXPECT_EQ(port.write_count(), 0u);  // the inner loop never had a factor: nothing to send
  // In torque mode the same robot runs: H* is not needed.
  hal::sim::LockstepPort port2(3);
  publish_rest_state(port2);
  Executive<3> torque(model, paper_config(InputMode::kTorque), executive::Ports{&port2, &port2, &port2});
  ASSERT_EQ(torque.init(), ExecutiveStatus::kOk);
  EXPECT_EQ(torque.step(), ExecutiveStatus::kOk);
  EXPECT_EQ(port2.write_count(), 1u);
}

}  // namespace
}  // namespace ff::executive
