// The plant thread's hand-off (PlantLink): one measurement per command, in order; the newest-
// measurement policy when the plant thread is late (the older one is used and counted stale); the
// bounded wait; the futex doorbell and the polling plant thread; and the real-time loop with the
// simulator on the plant thread equal, frame for frame, to the loop with the simulator inline.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "fakes.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/realtime/plant_link.hpp"
#include "ff/tools/run/rt_direct.hpp"

namespace ff::tools::rt {
namespace {

using hal::JointHealth;
using hal::rt::monotonic_ns;
using hal::rt::MonotonicClock;
using hal::rt::PeriodicTask;
using hal::rt::RunStatus;
namespace test = hal::rt::test;

// A plant whose state is one number per joint: advance() adds the command to it; the
// measurement reports it as the position. Optionally each advance() waits for the test to open a
// gate (a plant thread that is late).
class CounterPlant final : public PlantSide {
 public:
  explicit CounterPlant(bool gated = false) : gated_(gated) {}
  void measure(PlantMeasurement& out) override {
    out.joint_count = 2;
    for (std::size_t i = 0; i < 2; ++i) {
      out.joints[i].position_rad = state_[i];
      out.joints[i].health = JointHealth::kOk;
      out.joints[i].stamp_ns = steps_ * 1000;
    }
    out.stamp_ns = steps_ * 1000;
  }
  void advance(const PlantCommand& c) override {
    entered.fetch_add(1);
    if (gated_) {
      std::unique_lock<std::mutex> l(m_);
      cv_.wait(l, [&] { return permits_ > 0; });
      --permits_;
    }
    for (std::size_t i = 0; i < 2; ++i) state_[i] += c.value[i];
    last_sequence_ = c.sequence;
    ++steps_;
  }
  void open(int n = 1) {
    {
      std::lock_guard<std::mutex> l(m_);
      permits_ += n;
    }
    cv_.notify_all();
  }
  std::uint64_t last_sequence_ = 0;
  std::atomic<int> entered{0};  // advance() calls begun

 private:
  bool gated_;
  std::array<double, 2> state_{0.0, 0.0};
  std::uint64_t steps_ = 0;
  std::mutex m_;
  std::condition_variable cv_;
  int permits_ = 0;
};

PlantCommand command(std::uint64_t k, double a, double b) {
  PlantCommand c;
  c.sequence = k;
  c.joint_count = 2;
  c.value[0] = a;
  c.value[1] = b;
  return c;
}

// Waits (not on a real-time thread) until the plant thread has applied `n` commands.
bool wait_steps(const PlantLink& link, std::uint64_t n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (link.plant_steps() < n) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  return true;
}

void one_measurement_per_command(std::uint64_t poll_ns) {
  PlantLinkConfig c;
  c.capacity = 8;
  c.poll_ns = poll_ns;
  c.max_wait_ns = 5'000'000'000ull;  // wait for each one: the sequence is then exact
  PlantLink link(c);
  CounterPlant plant;
  std::string error;
  ASSERT_TRUE(link.start(plant, error)) << error;
  double expected = 0.0;
  for (std::uint64_t k = 0; k < 500; ++k) {
    const PlantMeasurement* m = nullptr;
    ASSERT_EQ(link.take_measurement(k, m), Freshness::kFresh) << "frame " << k;
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->sequence, k);
    EXPECT_EQ(m->stamp_ns, k * 1000);
    EXPECT_EQ(m->joints[0].position_rad, expected);  // every command applied once, in order
    EXPECT_TRUE(link.send_command(command(k, 1.0 + static_cast<double>(k % 3), -1.0)));
    expected += 1.0 + static_cast<double>(k % 3);
  }
  link.stop();
  EXPECT_EQ(link.plant_steps(), 500u);  // the last command was applied before the thread stopped
  EXPECT_EQ(plant.last_sequence_, 499u);
  EXPECT_EQ(link.counters().fresh, 500u);
  EXPECT_EQ(link.counters().stale, 0u);
  EXPECT_EQ(link.counters().commands_sent, 500u);
  EXPECT_EQ(link.counters().commands_dropped, 0u);
  if (poll_ns > 0) {
    EXPECT_EQ(link.counters().wakes, 0u);  // polling: no system call on the real-time side
  }
}

TEST(PlantLink, OneMeasurementPerCommandInOrderPolling) { one_measurement_per_command(20'000); }
TEST(PlantLink, OneMeasurementPerCommandInOrderFutexDoorbell) { one_measurement_per_command(0); }

TEST(PlantLink, MeasurementZeroIsThereBeforeTheThreadRuns) {
  PlantLink link;
  CounterPlant plant;
  std::string error;
  ASSERT_TRUE(link.start(plant, error)) << error;
  const PlantMeasurement* m = nullptr;
  EXPECT_EQ(link.take_measurement(0, m), Freshness::kFresh);  // no wait: start() took it
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->sequence, 0u);
  EXPECT_FALSE(link.start(plant, error));  // runs already
  EXPECT_NE(error.find("runs already"), std::string::npos);
}

TEST(PlantLink, LatePlantThreadGivesTheOlderMeasurementCountedStale) {
  PlantLinkConfig c;
  c.poll_ns = 0;
  c.max_wait_ns = 0;  // the real-time policy: never wait
  PlantLink link(c);
  CounterPlant plant(true);
  std::string error;
  ASSERT_TRUE(link.start(plant, error)) << error;
  const PlantMeasurement* m = nullptr;
  ASSERT_EQ(link.take_measurement(0, m), Freshness::kFresh);
  ASSERT_TRUE(link.send_command(command(0, 2.0, 0.0)));
  // The plant thread is held inside advance(): frame 1 runs on measurement 0.
  EXPECT_EQ(link.take_measurement(1, m), Freshness::kStale);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->sequence, 0u);
  EXPECT_EQ(m->joints[0].position_rad, 0.0);
  ASSERT_TRUE(link.send_command(command(1, 3.0, 0.0)));
  // Release both commands: they are applied in order, one frame each.
  plant.open(2);
  ASSERT_TRUE(wait_steps(link, 2));
  EXPECT_EQ(link.take_measurement(2, m), Freshness::kFresh);  // the newest: measurement 2
  EXPECT_EQ(m->sequence, 2u);
  EXPECT_EQ(m->joints[0].position_rad, 5.0);
  EXPECT_EQ(link.counters().fresh, 2u);
  EXPECT_EQ(link.counters().stale, 1u);
  EXPECT_EQ(link.counters().waits, 0u);
  plant.open(10);
  link.stop();
}

TEST(PlantLink, BoundedWaitGivesUpAndCountsTheStaleMeasurement) {
  PlantLinkConfig c;
  c.max_wait_ns = 2'000'000;  // 2 ms
  PlantLink link(c);
  CounterPlant plant(true);
  std::string error;
  ASSERT_TRUE(link.start(plant, error)) << error;
  const PlantMeasurement* m = nullptr;
  ASSERT_EQ(link.take_measurement(0, m), Freshness::kFresh);
  ASSERT_TRUE(link.send_command(command(0, 1.0, 0.0)));
  const std::uint64_t t0 = monotonic_ns();
  EXPECT_EQ(link.take_measurement(1, m), Freshness::kStale);  // the gate stays shut
  EXPECT_GE(monotonic_ns() - t0, 2'000'000u);                 // it did wait the bound
  EXPECT_EQ(m->sequence, 0u);
  EXPECT_EQ(link.counters().waits, 1u);
  plant.open(1);
  ASSERT_TRUE(wait_steps(link, 1));
  EXPECT_EQ(link.take_measurement(1, m), Freshness::kFresh);  // there now: no wait
  EXPECT_EQ(m->sequence, 1u);
  EXPECT_EQ(link.counters().waits, 1u);
  link.stop();
}

TEST(PlantLink, FullCommandRingDropsAndCounts) {
  PlantLinkConfig c;
  c.capacity = 4;
  PlantLink link(c);
  CounterPlant plant(true);
  std::string error;
  ASSERT_TRUE(link.start(plant, error)) << error;
  // The plant thread takes the first command and blocks in advance(); 4 more fill the ring.
  ASSERT_TRUE(link.send_command(command(0, 1, 0)));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (plant.entered.load() == 0 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  ASSERT_EQ(plant.entered.load(), 1);
  for (std::uint64_t k = 1; k <= 4; ++k) EXPECT_TRUE(link.send_command(command(k, 1, 0)));
  EXPECT_FALSE(link.send_command(command(5, 1, 0)));
  EXPECT_EQ(link.counters().commands_dropped, 1u);
  EXPECT_EQ(link.counters().commands_sent, 5u);
  plant.open(100);
  link.stop();
  EXPECT_EQ(link.plant_steps(), link.counters().commands_sent);
}

// ---- the real-time loop with the simulator on the plant thread ----

description::Scenario paper() {
  description::Scenario s;
  std::string error;
  EXPECT_TRUE(description::load_scenario(FF_PAPER_SCENARIO, s, error)) << error;
  return s;
}

struct LoopRun {
  std::uint64_t frames = 0, faults = 0, stale = 0;
  double max_error = 0, last_error = 0;
};

LoopRun run_loop(tools::PlantPlacement placement, description::Mode mode, std::uint64_t cycles) {
  const description::Scenario s = paper();
  std::string error;
  tools::DirectLoopOptions o;
  o.plant = placement;
  o.link.max_wait_ns = 5'000'000'000ull;  // wait for every measurement: frame for frame as inline
  o.link.poll_ns = 0;  // the doorbell: the plant thread answers at once
  auto loop = tools::DirectRtLoop::create(s, mode, s.drives.velocity_drive, StatsConfig{}, error, o);
  EXPECT_NE(loop, nullptr) << error;
  if (!loop) return {};
  test::FakeClock clock;  // no sleeping: the cycles run back to back
  PeriodicTask task(clock, loop->period_ns());
  EXPECT_EQ(loop->run(task, cycles), RunStatus::kCompleted);
  loop->stop_plant();
  LoopRun r;
  r.frames = loop->frames();
  r.faults = loop->executive_faults();
  r.max_error = loop->max_position_error();
  r.last_error = loop->last_position_error();
  if (const PlantLink* l = loop->link()) {
    r.stale = l->counters().stale + l->counters().missing;
    EXPECT_EQ(l->plant_steps(), cycles);
    EXPECT_EQ(l->counters().fresh, cycles);
  }
  // The plant's phase runs only inline; the port I/O runs in both.
  EXPECT_EQ(loop->stats().phase(tools::kPhPlant).count(), placement == tools::PlantPlacement::kInline ? cycles : 0u);
  EXPECT_EQ(loop->stats().phase(tools::kPhBus).count(), cycles);
  return r;
}

void plant_thread_equals_inline(description::Mode mode) {
  constexpr std::uint64_t kCycles = 1500;  // 1.5 s of the paper run, 150 outer steps
  const LoopRun inl = run_loop(tools::PlantPlacement::kInline, mode, kCycles);
  const LoopRun thr = run_loop(tools::PlantPlacement::kThread, mode, kCycles);
  EXPECT_EQ(thr.frames, kCycles);
  EXPECT_EQ(thr.faults, 0u);
  EXPECT_EQ(thr.stale, 0u);
  EXPECT_GT(inl.max_error, 0.0);
  // Bit for bit: the same measurements reached the executive in every frame.
  EXPECT_EQ(thr.max_error, inl.max_error);
  EXPECT_EQ(thr.last_error, inl.last_error);
}

TEST(DirectLoopPlantThread, EqualsThePlantInlineTorque) { plant_thread_equals_inline(description::Mode::kTorque); }
TEST(DirectLoopPlantThread, EqualsThePlantInlineVelocity) { plant_thread_equals_inline(description::Mode::kVelocity); }

TEST(DirectLoopPlantThread, OwnComputeIsTheSumOfThePhases) {
  const description::Scenario s = paper();
  std::string error;
  tools::DirectLoopOptions o;
  o.link.max_wait_ns = 5'000'000'000ull;
  auto loop = tools::DirectRtLoop::create(s, description::Mode::kVelocity, s.drives.velocity_drive, StatsConfig{}, error, o);
  ASSERT_NE(loop, nullptr) << error;
  MonotonicClock clock;
  PeriodicTask task(clock, 200'000);
  ASSERT_EQ(loop->run(task, 50), RunStatus::kCompleted);
  loop->stop_plant();
  const CycleStats& st = loop->stats();
  // The sum of the phase histograms' totals equals the own-compute histogram's total (each
  // cycle's own compute is the sum of its phases), and never exceeds wake-up to end.
  double phases = 0.0;
  for (std::size_t i = 0; i < st.phase_count(); ++i) phases += st.phase(i).mean() * static_cast<double>(st.phase(i).count());
  const double own = st.own_compute().mean() * static_cast<double>(st.own_compute().count());
  EXPECT_NEAR(own, phases, 1e-6 * own + 1.0);
  EXPECT_LE(st.own_compute().mean(), st.compute().mean());
  EXPECT_GT(st.phase(tools::kPhInnerLoop).count(), 0u);
  const auto counters = loop->handoff_counters();
  ASSERT_FALSE(counters.empty());
  EXPECT_EQ(counters[0].first, "measurements_fresh");
  EXPECT_EQ(counters[0].second, 50u);
}

}  // namespace
}  // namespace ff::tools::rt
