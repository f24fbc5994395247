// No heap allocation in 10⁴ executive cycles, counted through replaced malloc/operator new.
//
// This binary replaces the C allocator (forwarding to glibc's __libc_* entry points) and the global
// operator new/delete, and counts every call made while `g_counting` is set. The stand-in plant of
// the loop is fixed-size Eigen, so everything counted belongs to the executive's frames.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/firmware/app/controller.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "test_robots.hpp"

#include "counting_allocator.hpp"

namespace ff::executive {
namespace {

template <int N>
long allocations_in_cycles(const model::ModelParams<N>& params, InputMode mode, int cycles,
                           const control::NullSpaceGains& null_space = control::NullSpaceGains{},
                           std::uint8_t task_rows = control::TrackingGains::kAllTaskRows) {
  const model::Model<N> model(params);
  hal::sim::LockstepPort port(N);
  ExecutiveConfig c;
  c.mode = mode;
  c.gains.kp = c.gains.ko = 100;
  c.gains.k_lv = c.gains.k_av = 10 * Eigen::Matrix3d::Identity();
  c.gains.alpha_l = c.gains.alpha_a = 0.8;
  c.gains.beta_l = c.gains.beta_a = 0.3;
  c.path.displacement = Eigen::Vector3d(-0.1, 0.1, 0.05);
  c.path.rotation_axis = Eigen::Vector3d::UnitZ();
  c.path.rotation_angle = 0.1;
  c.path.duration = 5.0;
  c.gains.null_space = null_space;
  c.gains.task_rows = task_rows;
  Executive<N> exec(model, c, executive::Ports{&port, &port, &port});
  if (exec.init() != ExecutiveStatus::kOk) return -1;

  std::array<hal::JointMeasurement, N> joints{};
  for (int i = 0; i < N; ++i) {
    joints[static_cast<std::size_t>(i)].position_rad = 0.3 + 0.1 * i;
    joints[static_cast<std::size_t>(i)].health = hal::JointHealth::kOk;
  }
  hal::BaseNavState nav;
  nav.health = hal::NavHealth::kOk;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < cycles; ++k) {
    const std::uint64_t t = static_cast<std::uint64_t>(k) * 1'000'000u;
    port.set_time_ns(t);
    for (auto& j : joints) j.stamp_ns = t;
    nav.stamp_ns = t;
    port.publish_joints(joints);
    port.publish_navigation(nav);
    if (exec.step() != ExecutiveStatus::kOk) {
      g_counting = false;
      return -2;
    }
    // Stand-in plant: joints move at the commanded rate (velocity) or a scaled torque (torque).
    const std::span<const double> cmd = port.command();
    for (int i = 0; i < N; ++i) {
      auto& j = joints[static_cast<std::size_t>(i)];
      j.velocity_rad_s = mode == InputMode::kVelocity ? cmd[static_cast<std::size_t>(i)] : 1e-3 * cmd[static_cast<std::size_t>(i)];
      j.position_rad += 1e-3 * j.velocity_rad_s;
    }
  }
  g_counting = false;
  return g_allocations.load();
}

TEST(NoHeap, TenThousandCyclesPaperRobotTorque) { EXPECT_EQ(allocations_in_cycles<3>(test::paper_robot(), InputMode::kTorque, 10000), 0); }
TEST(NoHeap, TenThousandCyclesPaperRobotVelocity) { EXPECT_EQ(allocations_in_cycles<3>(test::paper_robot(), InputMode::kVelocity, 10000), 0); }
TEST(NoHeap, TenThousandCyclesArm7Torque) { EXPECT_EQ(allocations_in_cycles<7>(test::random_arm7(3), InputMode::kTorque, 10000), 0); }
TEST(NoHeap, TenThousandCyclesArm7Velocity) { EXPECT_EQ(allocations_in_cycles<7>(test::random_arm7(3), InputMode::kVelocity, 10000), 0); }

// With the null-space terms: joint damping, and the projection with the reaction null space on a
// position-only task.
control::NullSpaceGains null_space_gains(control::NullSpaceForm form, bool reaction) {
  control::NullSpaceGains g;
  g.form = form;
  g.damping.fill(0.0);
  for (std::size_t i = 0; i < 7; ++i) g.damping[i] = 20.0;
  g.singular_eigenvalue = 0.01;
  g.reaction = reaction;
  g.attitude_gain = 1.0;
  return g;
}
TEST(NoHeap, TenThousandCyclesArm7JointDampingTorque) {
  EXPECT_EQ(allocations_in_cycles<7>(test::random_arm7(3), InputMode::kTorque, 10000,
                                     null_space_gains(control::NullSpaceForm::kJointDamping, false)),
            0);
}
TEST(NoHeap, TenThousandCyclesArm7ReactionNullSpaceVelocity) {
  EXPECT_EQ(allocations_in_cycles<7>(test::random_arm7(3), InputMode::kVelocity, 10000,
                                     null_space_gains(control::NullSpaceForm::kProjected, true),
                                     control::TrackingGains::kPositionRows),
            0);
}

// Commands through the controller: gotos queued and run, a refusal, hold, abort and stop, while
// the controller cycles.
TEST(NoHeap, CommandsSubmittedAndRunWhileCycling) {
  hal::sim::LockstepPort port(3);
  app::ControllerConfig<3> config;
  config.executive.mode = InputMode::kVelocity;
  config.executive.gains.kp = config.executive.gains.ko = 100;
  config.executive.gains.k_lv = config.executive.gains.k_av = 10 * Eigen::Matrix3d::Identity();
  config.executive.path.displacement = Eigen::Vector3d(-0.01, 0.01, 0);
  config.executive.path.duration = 0.1;
  app::Controller<3> controller(test::paper_robot(), config, executive::Ports{&port, &port, nullptr});
  ASSERT_EQ(controller.init(), ExecutiveStatus::kOk);
  std::array<hal::JointMeasurement, 3> joints{};
  for (int i = 0; i < 3; ++i) {
    joints[static_cast<std::size_t>(i)].position_rad = 0.5 - 0.4 * i;
    joints[static_cast<std::size_t>(i)].health = hal::JointHealth::kOk;
  }
  hal::BaseNavState nav;
  nav.health = hal::NavHealth::kOk;
  std::uint32_t seq = 0;
  const auto command = [&](app::CommandId id, double dx, double duration) {
    app::Command c;
    c.id = id;
    c.source = app::CommandSource::kGround;
    c.sequence = ++seq;
    c.go.frame = app::GotoFrame::kRelative;
    c.go.position = {dx, 0.0, 0.0};
    c.go.duration_s = duration;
    return controller.submit(c);
  };
  g_allocations = 0;
  g_counting = true;
  int accepted = 0;
  for (int k = 0; k < 3000; ++k) {
    const std::uint64_t t = static_cast<std::uint64_t>(k) * 1'000'000u;
    for (auto& j : joints) j.stamp_ns = t;
    nav.stamp_ns = t;
    port.publish_joints(joints);
    port.publish_navigation(nav);
    controller.begin_cycle(t);
    controller.receive();
    (void)controller.compute();
    if (k % 100 == 1) accepted += command(app::CommandId::kGoto, 0.005, 0.05).accepted() ? 1 : 0;
    if (k % 100 == 2) accepted += command(app::CommandId::kGoto, 1.0, 0.0).accepted() ? 1 : 0;  // refused
    if (k == 1500) accepted += command(app::CommandId::kHold, 0, 0).accepted() ? 1 : 0;
    if (k == 1600) accepted += command(app::CommandId::kAbort, 0, 0).accepted() ? 1 : 0;
    if (k == 2900) accepted += command(app::CommandId::kStop, 0, 0).accepted() ? 1 : 0;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(accepted, 32);  // 29 gotos (the 30th comes after the stop), hold, abort, stop
  EXPECT_GT(controller.command_counters().completed, 20u);
  EXPECT_EQ(controller.executive().counters().measurement_missing, 0u);
  EXPECT_EQ(controller.executive().counters().outer_steps, 291u);  // frames 0, 10, ..., 2900: none in the hold
  EXPECT_EQ(controller.executive().mode(), fault::SafetyMode::kDisabled);  // 50 frames at rest after the stop
}

// The controller's CANopen node: SDO reads and writes, executes, RPDO gotos, NMT, TPDOs and EMCYs
// for 10⁴ cycles, its frames going to a fixed ring.
class RingPort final : public hal::CanPort {
 public:
  hal::Status send(const hal::CanFrame& f) override {
    ring_[sent_ % ring_.size()] = f;
    ++sent_;
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame&) override { return false; }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }
  [[nodiscard]] std::size_t sent() const { return sent_; }

 private:
  std::array<hal::CanFrame, 64> ring_{};
  std::size_t sent_ = 0;
  hal::CanCounters counters_{};
};

TEST(NoHeap, TheBusNodeServesAndPublishesForTenThousandCycles) {
  namespace co = hal::canopen;
  RingPort port;
  app::BusNode node;
  app::BusNodeConfig config;
  config.node_id = 40;
  ASSERT_TRUE(node.init(config, &port));
  hal::CanFrame rpdo2;
  rpdo2.id = co::rpdo_id(2, 40);
  rpdo2.len = 8;
  app::NodeSample s;
  g_allocations = 0;
  g_counting = true;
  node.boot(0);
  node.master_operational();
  for (int k = 0; k < 10000; ++k) {
    const std::uint64_t t = static_cast<std::uint64_t>(k) * 1'000'000u;
    node.begin_cycle(static_cast<std::uint8_t>(k % 10 + 1), t);
    node.on_frame(co::encode_sdo_upload_request(40, 0x2100, static_cast<std::uint8_t>(k % 6)), 0);
    node.on_frame(co::encode_sdo_download(40, 0x2000, 1, static_cast<std::uint32_t>(k), 2), 0);
    node.on_frame(co::encode_sdo_download(40, 0x2000, 2, k % 2 == 0 ? 1u : 4u, 1), 0);
    co::put_u16(&rpdo2.data[6], static_cast<std::uint16_t>(k));
    node.on_frame(rpdo2, 0);
    if (k % 1000 == 500) node.on_frame(co::encode_nmt(co::NmtCommand::kStart, 0), 0);
    app::Command c;
    while (node.next_command(t, c)) node.command_result(app::CommandResult{app::Refusal::kAccepted, c.sequence}, c);
    s.mode = static_cast<std::uint8_t>(k / 100 % 2);
    s.faults = s.mode == 0 ? 0u : 1u << (k % 18);
    node.publish(s);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(node.counters().accepted, 20000u);
  EXPECT_GT(node.counters().emcy_sent, 100u);
  EXPECT_GT(port.sent(), 4u * 1000u + 2u * 10000u);  // TPDOs and SDO replies
}

}  // namespace
}  // namespace ff::executive
