// The controller application's cycle: without a bus (the lockstep port) and on a CAN port whose
// nodes never answer.
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "ff/firmware/app/controller.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "paper_executive_config.hpp"
#include "test_robots.hpp"

namespace ff::app {
namespace {

constexpr std::uint64_t kMs = 1'000'000;

ControllerConfig<3> paper_config(executive::InputMode mode) {
  ControllerConfig<3> c;
  c.executive = test::paper_executive_config(mode);
  return c;
}

void publish_rest(hal::sim::LockstepPort& port, std::uint64_t t_ns) {
  std::array<hal::JointMeasurement, 3> m{};
  const double q[3] = {0.785398, -1.570796, 0.785398};
  for (std::size_t i = 0; i < 3; ++i) {
    m[i].position_rad = q[i];
    m[i].stamp_ns = t_ns;
    m[i].health = hal::JointHealth::kOk;
  }
  port.publish_joints(m);
  hal::BaseNavState nav;
  nav.stamp_ns = t_ns;
  nav.health = hal::NavHealth::kOk;
  port.publish_navigation(nav);
}

// A bus on which nothing answers: the frames the master sends are counted, nothing is received.
class SilentBus final : public hal::CanPort {
 public:
  hal::Status send(const hal::CanFrame&) override {
    ++counters_.tx_frames;
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame&) override { return false; }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }

 private:
  hal::CanCounters counters_{};
};

TEST(Controller, WithoutABusFrameZeroIsTheFirstCycleAndTheClockIsTheCycleTime) {
  hal::sim::LockstepPort port(3);
  Controller<3> c(test::paper_robot(), paper_config(executive::InputMode::kVelocity),
                  executive::Ports{&port, &port, nullptr});
  ASSERT_EQ(c.init(), executive::ExecutiveStatus::kOk);
  EXPECT_TRUE(c.operational());
  EXPECT_TRUE(c.running());
  for (std::uint64_t k = 0; k < 12; ++k) {
    publish_rest(port, k * kMs);
    c.begin_cycle(k * kMs);
    EXPECT_TRUE(c.receive());
    ASSERT_EQ(c.compute(), CycleOutcome::kStepped) << "frame " << k;
    EXPECT_EQ(c.executive().last_record().time_ns, k * kMs);
    EXPECT_EQ(c.executive().last_record().outer_step, k % 10 == 0) << "frame " << k;
  }
  EXPECT_EQ(c.executive().counters().frames, 12u);
  EXPECT_EQ(c.warmup_cycles(), 0u);
}

TEST(Controller, ARunOfSlipsReachesTheFaultMonitorWithTheNextStep) {
  hal::sim::LockstepPort port(3);
  ControllerConfig<3> config = paper_config(executive::InputMode::kVelocity);
  config.faults.slip_run_limit = 3;
  Controller<3> c(test::paper_robot(), config, executive::Ports{&port, &port, nullptr});
  ASSERT_EQ(c.init(), executive::ExecutiveStatus::kOk);
  const auto slip_fault = [&] {
    return (c.executive().last_record().faults & (1u << static_cast<unsigned>(fault::Fault::kSlipRun))) != 0;
  };
  for (std::uint64_t k = 0; k < 6; ++k) {
    publish_rest(port, k * kMs);
    c.begin_cycle(k * kMs);
    c.receive();
    ASSERT_EQ(c.compute(), CycleOutcome::kStepped);
    // Cycles 0, 1 and 2 slip: the third slip in a row is seen by the step of cycle 3 (a fault of
    // that frame), and its reaction, the safe hold, stays.
    EXPECT_EQ(slip_fault(), k == 3) << "frame " << k;
    EXPECT_EQ(c.executive().mode() == fault::SafetyMode::kSafeHold, k >= 3) << "frame " << k;
    c.cycle_ended(k < 3);
  }
}

TEST(Controller, OnASilentBusStartUpFailsNamingTheNodeAndNothingIsComputed) {
  SilentBus bus;
  Controller<3> c(test::paper_robot(), paper_config(executive::InputMode::kTorque), bus);
  ASSERT_EQ(c.init(), executive::ExecutiveStatus::kOk);
  EXPECT_FALSE(c.operational());
  EXPECT_FALSE(c.running());
  std::uint64_t t = 0;
  for (int ms = 0; ms < 2000 && !c.failed(); ++ms, t += kMs) c.startup_tick(t);
  ASSERT_TRUE(c.failed());
  EXPECT_FALSE(c.operational());
  char text[200];
  c.describe_failure(text, sizeof text);
  EXPECT_NE(std::strstr(text, "boot-up"), nullptr) << text;
  EXPECT_GT(bus.counters().tx_frames, 0u);  // the NMT reset went out
  c.begin_cycle(t);
  EXPECT_EQ(c.compute(), CycleOutcome::kNotOperational);
  EXPECT_EQ(c.executive().counters().frames, 0u);
}

}  // namespace
}  // namespace ff::app
