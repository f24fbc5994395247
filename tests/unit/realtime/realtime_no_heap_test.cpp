// No heap allocation while the real-time loop runs: PeriodicTask + CycleStats (histograms, history
// ring, log ring) + the executive with a phase observer, 2000 cycles on a fake clock (and a short
// run on the real clock), counted through replaced malloc/operator new as in
// tests/unit/firmware/no_heap_test.cpp.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fakes.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/tools/realtime/cycle_stats.hpp"
#include "ff/tools/realtime/plant_link.hpp"
#include "test_robots.hpp"

#include "counting_allocator.hpp"

namespace ff::hal::rt {
namespace {

// The loop's instrumentation and the plant link are tools beside the runtime.
using tools::rt::CycleStats;
using tools::rt::Freshness;
using tools::rt::PlantCommand;
using tools::rt::PlantLink;
using tools::rt::PlantLinkConfig;
using tools::rt::PlantMeasurement;
using tools::rt::PlantSide;
using tools::rt::StatsConfig;

class PhaseTimer final : public executive::PhaseObserver {
 public:
  explicit PhaseTimer(CycleStats& s) : s_(s) {}
  void frame_begin() override { last_ = monotonic_ns(); }
  void phase_end(executive::Phase p) override {
    const std::uint64_t now = monotonic_ns();
    s_.add_phase(static_cast<std::size_t>(p), now - last_);
    last_ = now;
  }

 private:
  CycleStats& s_;
  std::uint64_t last_ = 0;
};

// The firmware loop body: stand-in plant on the lockstep port, the executive, a modelled cost on
// the fake clock (one long cycle in every 500, so that the slip path runs too).
class FirmwareBody final : public CycleBody {
 public:
  FirmwareBody(executive::Executive<3>& exec, sim::LockstepPort& port, CycleStats& stats, test::FakeClock* clock)
      : exec_(exec), port_(port), stats_(stats), clock_(clock) {
    for (int i = 0; i < 3; ++i) {
      joints_[static_cast<std::size_t>(i)].position_rad = 0.3 + 0.1 * i;
      joints_[static_cast<std::size_t>(i)].health = JointHealth::kOk;
    }
    nav_.health = NavHealth::kOk;
  }
  bool cycle(const CycleTiming& t) override {
    const std::uint64_t a = monotonic_ns();
    port_.set_time_ns(t.index * 1'000'000u);
    for (auto& j : joints_) j.stamp_ns = t.index * 1'000'000u;  // sampled now: fresh
    nav_.stamp_ns = t.index * 1'000'000u;
    port_.publish_joints(joints_);
    port_.publish_navigation(nav_);
    stats_.add_phase(5, monotonic_ns() - a);
    if (exec_.step() != executive::ExecutiveStatus::kOk) ++faults;
    const std::span<const double> cmd = port_.command();
    for (std::size_t i = 0; i < 3; ++i) {
      joints_[i].velocity_rad_s = 1e-3 * cmd[i];
      joints_[i].position_rad += 1e-3 * joints_[i].velocity_rad_s;
    }
    if (clock_ != nullptr) clock_->advance(t.index % 500 == 499 ? 1'700'000 : 150'000);
    return true;
  }
  int faults = 0;

 private:
  executive::Executive<3>& exec_;
  sim::LockstepPort& port_;
  CycleStats& stats_;
  test::FakeClock* clock_;
  std::array<JointMeasurement, 3> joints_{};
  BaseNavState nav_{};
};

executive::ExecutiveConfig config(executive::InputMode mode) {
  executive::ExecutiveConfig c;
  c.mode = mode;
  c.gains.kp = c.gains.ko = 100;
  c.gains.k_lv = c.gains.k_av = 10 * Eigen::Matrix3d::Identity();
  c.gains.alpha_l = c.gains.alpha_a = 0.8;
  c.gains.beta_l = c.gains.beta_a = 0.3;
  c.path.displacement = Eigen::Vector3d(-0.1, 0.1, 0.05);
  c.path.duration = 5.0;
  return c;
}

StatsConfig with_log() {
  StatsConfig c;
  c.log_capacity = 4096;
  return c;
}
const std::vector<std::string> kPhases{"read", "estimate", "outer_law", "inner_loop", "write", "bus"};

// Everything is built before counting starts; only task.run() is counted.
long allocations_in_loop(executive::InputMode mode, RtClock& clock, test::FakeClock* fake, std::uint64_t cycles,
                         std::uint64_t period_ns, LoopCounters& counters, CycleStats& stats) {
  PhaseTimer timer(stats);
  const model::Model<3> model(ff::test::paper_robot());
  sim::LockstepPort port(3);
  executive::Executive<3> exec(model, config(mode), executive::Ports{&port, &port, &port, nullptr, nullptr, &timer});
  if (exec.init() != executive::ExecutiveStatus::kOk) return -1;
  FirmwareBody body(exec, port, stats, fake);
  PeriodicTask task(clock, period_ns);
  g_allocations = 0;
  g_counting = true;
  const RunStatus st = task.run(body, cycles, &stats);
  g_counting = false;
  counters = task.counters();
  if (st != RunStatus::kCompleted || body.faults != 0) return -2;
  return g_allocations.load();
}

TEST(RealtimeNoHeap, TwoThousandCyclesOnAFakeClockTorque) {
  test::FakeClock clock;
  clock.sleeps.reserve(4000);
  LoopCounters lc;
  CycleStats stats(kPhases, with_log());
  EXPECT_EQ(allocations_in_loop(executive::InputMode::kTorque, clock, &clock, 2000, 1'000'000, lc, stats), 0);
  EXPECT_EQ(lc.cycles, 2000u);
  EXPECT_EQ(lc.slips, 4u);  // the modelled long cycles: the slip path allocates nothing either
  EXPECT_EQ(stats.cycles(), 2000u);
  EXPECT_EQ(stats.phase(0).count(), 2000u);  // read: every frame
  EXPECT_EQ(stats.phase(2).count(), 200u);   // outer law: every 10th frame
  EXPECT_EQ(stats.phase(3).count(), 0u);     // no inner loop in torque mode
  EXPECT_EQ(stats.log()->size(), 2000u);
}

TEST(RealtimeNoHeap, TwoThousandCyclesOnAFakeClockVelocity) {
  test::FakeClock clock;
  clock.sleeps.reserve(4000);
  LoopCounters lc;
  CycleStats stats(kPhases, with_log());
  EXPECT_EQ(allocations_in_loop(executive::InputMode::kVelocity, clock, &clock, 2000, 1'000'000, lc, stats), 0);
  EXPECT_EQ(stats.phase(3).count(), 2000u);  // the inner loop: every frame
}

TEST(RealtimeNoHeap, ShortRunOnTheRealClock) {
  // clock_nanosleep and the vDSO clock on the loop's path; no timing is asserted.
  MonotonicClock clock;
  LoopCounters lc;
  CycleStats stats(kPhases, with_log());
  EXPECT_EQ(allocations_in_loop(executive::InputMode::kVelocity, clock, nullptr, 300, 200'000, lc, stats), 0);
  EXPECT_EQ(lc.cycles, 300u);
}


// The real-time side of the plant hand-off (take_measurement, send_command) and the plant thread
// around it allocate nothing once started: 2000 frames, with the futex doorbell and polling.
class EchoPlant final : public PlantSide {
 public:
  void measure(PlantMeasurement& out) override {
    out.joint_count = 3;
    out.joints[0].position_rad = x_;
  }
  void advance(const PlantCommand& c) override { x_ += c.value[0]; }

 private:
  double x_ = 0.0;
};

long handoff_allocations(std::uint64_t poll_ns) {
  PlantLinkConfig c;
  c.poll_ns = poll_ns;
  c.max_wait_ns = 5'000'000'000ull;
  PlantLink link(c);
  EchoPlant plant;
  std::string error;
  if (!link.start(plant, error)) return -1;
  g_allocations = 0;
  g_counting = true;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const PlantMeasurement* m = nullptr;
    if (link.take_measurement(k, m) != Freshness::kFresh) break;
    PlantCommand cmd;
    cmd.sequence = k;
    cmd.value[0] = 1.0;
    link.send_command(cmd);
  }
  g_counting = false;
  const long n = g_allocations.load();
  link.stop();
  if (link.counters().fresh != 2000) return -2;
  return n;
}

TEST(RealtimeNoHeap, PlantHandoffFutexDoorbell) { EXPECT_EQ(handoff_allocations(0), 0); }
TEST(RealtimeNoHeap, PlantHandoffPolling) { EXPECT_EQ(handoff_allocations(20'000), 0); }

}  // namespace
}  // namespace ff::hal::rt
