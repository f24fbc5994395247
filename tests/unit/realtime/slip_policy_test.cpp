// The slip policy of PeriodicTask against a clock that jumps: a cycle that ends after the next
// deadline is a slip; the loop skips to the first period boundary at or after the end (never two
// cycles back to back), counts it, and faults on the m-th consecutive slip when a limit is set.
#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "fakes.hpp"
#include "ff/hal/linux/realtime.hpp"

namespace ff::hal::rt {
namespace {

constexpr std::uint64_t kP = 1'000'000;  // 1 ms
constexpr std::uint64_t kT0 = 1'000'000'000;

// A body whose cost per cycle is given by a function of the cycle index; records the timings.
class CostBody final : public CycleBody, public CycleMonitor {
 public:
  CostBody(test::FakeClock& clock, std::function<std::uint64_t(std::uint64_t)> cost) : clock_(clock), cost_(std::move(cost)) {}
  bool cycle(const CycleTiming& t) override {
    clock_.advance(cost_(t.index));
    return true;
  }
  void on_cycle(const CycleTiming& t) override { seen.push_back(t); }
  std::vector<CycleTiming> seen;

 private:
  test::FakeClock& clock_;
  std::function<std::uint64_t(std::uint64_t)> cost_;
};

TEST(SlipPolicy, OnTimeCyclesFollowTheGridWithoutSlips) {
  test::FakeClock clock(kT0);
  CostBody body(clock, [](std::uint64_t) { return 300'000; });
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 5, &body), RunStatus::kCompleted);
  ASSERT_EQ(body.seen.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(body.seen[k].deadline_ns, kT0 + (k + 1) * kP);  // first deadline one period after start
    EXPECT_EQ(body.seen[k].latency_ns(), 0);
    EXPECT_FALSE(body.seen[k].slipped);
  }
  EXPECT_EQ(task.counters().slips, 0u);
  EXPECT_EQ(task.counters().cycles, 5u);
  // Absolute deadlines: every sleep asked for a grid point.
  for (std::size_t k = 0; k < clock.sleeps.size(); ++k) EXPECT_EQ(clock.sleeps[k], kT0 + (k + 1) * kP);
}

TEST(SlipPolicy, OneLongCycleIsExactlyOneSlipAndTheNextDeadlineIsTheFollowingBoundary) {
  test::FakeClock clock(kT0);
  // Cycle 2 takes 2.5 periods: it starts at d2 and ends at d2 + 2.5 P, after d3 and d4.
  CostBody body(clock, [](std::uint64_t k) { return k == 2 ? 2 * kP + kP / 2 : 100'000; });
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 6, &body), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 1u);
  EXPECT_EQ(task.counters().overruns, 1u);          // its own computation exceeded the period
  EXPECT_EQ(task.counters().missed_deadlines, 2u);  // d3 and d4 never ran
  const std::uint64_t d2 = kT0 + 3 * kP;
  ASSERT_EQ(body.seen.size(), 6u);
  EXPECT_EQ(body.seen[2].deadline_ns, d2);
  EXPECT_TRUE(body.seen[2].slipped);
  EXPECT_EQ(body.seen[2].missed, 2u);
  EXPECT_EQ(body.seen[2].next_deadline_ns, d2 + 3 * kP);  // the boundary after the end (d2 + 2.5 P)
  // The next cycle runs at that boundary, not straight after the long one, and on time.
  EXPECT_EQ(body.seen[3].deadline_ns, d2 + 3 * kP);
  EXPECT_EQ(body.seen[3].wake_ns, d2 + 3 * kP);
  EXPECT_FALSE(body.seen[3].slipped);
  for (std::size_t k = 4; k < 6; ++k) EXPECT_EQ(body.seen[k].deadline_ns, body.seen[k - 1].deadline_ns + kP);
}

TEST(SlipPolicy, EndingExactlyOnTheNextDeadlineIsNotASlip) {
  test::FakeClock clock(kT0);
  CostBody body(clock, [](std::uint64_t) { return kP; });
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 3, &body), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 0u);
  EXPECT_EQ(body.seen[1].deadline_ns, body.seen[0].deadline_ns + kP);
}

TEST(SlipPolicy, ClockJumpDuringACycleSkipsToTheGrid) {
  test::FakeClock clock(kT0);
  // The clock jumps 5.2 periods ahead inside cycle 1 (the thread was preempted, or the clock
  // stepped): one slip, five deadlines missed, and the loop resumes on the original grid.
  class JumpBody final : public CycleBody {
   public:
    explicit JumpBody(test::FakeClock& c) : c_(c) {}
    bool cycle(const CycleTiming& t) override {
      if (t.index == 1) c_.jump_to(t.deadline_ns + 5 * kP + kP / 5);
      return true;
    }
    test::FakeClock& c_;
  } body(clock);
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 3), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 1u);
  EXPECT_EQ(task.counters().missed_deadlines, 5u);
  EXPECT_EQ(task.counters().overruns, 1u);  // the jump fell between wake-up and end
  EXPECT_EQ(task.next_deadline_ns(), kT0 + 2 * kP + 6 * kP + kP);
}

TEST(SlipPolicy, LateWakeUpThatEndsAfterTheNextDeadlineIsASlipNotAnOverrun) {
  test::FakeClock clock(kT0);
  CostBody body(clock, [](std::uint64_t) { return 200'000; });
  PeriodicTask task(clock, kP);
  clock.wake_latency_ns = 900'000;  // every wake-up 0.9 ms late; + 0.2 ms compute > 1 ms
  EXPECT_EQ(task.run(body, 3, &body), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 3u);
  EXPECT_EQ(task.counters().overruns, 0u);
  EXPECT_EQ(body.seen[0].latency_ns(), 900'000);
  // Each slip skips to the boundary after its end: d0 + 2P, then + 2P, ...
  EXPECT_EQ(body.seen[1].deadline_ns, body.seen[0].deadline_ns + 2 * kP);
  EXPECT_EQ(body.seen[2].deadline_ns, body.seen[1].deadline_ns + 2 * kP);
}

TEST(SlipPolicy, KConsecutiveSlipsWithLimitKFault) {
  constexpr std::uint32_t k = 4;
  test::FakeClock clock(kT0);
  // Cycles 3.. take 1.5 periods each: every one slips.
  CostBody body(clock, [](std::uint64_t i) { return i >= 3 ? kP + kP / 2 : 100'000; });
  PeriodicTask task(clock, kP, k);
  EXPECT_EQ(task.run(body, 100, &body), RunStatus::kSlipFault);
  EXPECT_EQ(task.counters().slips, k);
  EXPECT_EQ(task.counters().consecutive_slips, k);
  EXPECT_EQ(task.counters().cycles, 3u + k);  // stopped at the k-th slip
  EXPECT_EQ(body.seen.size(), 3u + k);
}

TEST(SlipPolicy, SlipsInterruptedByAGoodCycleDoNotFault) {
  constexpr std::uint32_t k = 3;
  test::FakeClock clock(kT0);
  // slip, slip, ok, slip, slip, ok, ...: never 3 in a row.
  CostBody body(clock, [](std::uint64_t i) { return i % 3 == 2 ? 100'000 : kP + kP / 2; });
  PeriodicTask task(clock, kP, k);
  EXPECT_EQ(task.run(body, 30, &body), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 20u);
  EXPECT_EQ(task.counters().max_consecutive_slips, 2u);
}

TEST(SlipPolicy, BodyReturningFalseAndRequestStopEndTheLoop) {
  test::FakeClock clock(kT0);
  class StopAt final : public CycleBody {
   public:
    bool cycle(const CycleTiming& t) override { return t.index < 4; }
  } stop_at;
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(stop_at, 0), RunStatus::kStopped);
  EXPECT_EQ(task.counters().cycles, 5u);

  class Requester final : public CycleBody {
   public:
    explicit Requester(PeriodicTask& t) : t_(t) {}
    bool cycle(const CycleTiming& t) override {
      if (t.index == 7) t_.request_stop();
      return true;
    }
    PeriodicTask& t_;
  };
  PeriodicTask task2(clock, kP);
  Requester r(task2);
  EXPECT_EQ(task2.run(r, 0), RunStatus::kStopped);
  EXPECT_EQ(task2.counters().cycles, 8u);
}

// ---- slip attribution: own computation or wake-up latency / preemption ----

namespace attribution {

// A body that reports its own computation (the sum of its phases) and models, on the fake clock,
// a gap in which the thread was preempted (not part of any phase).
class PhasedBody final : public CycleBody {
 public:
  PhasedBody(test::FakeClock& clock, std::uint64_t phases_ns, std::uint64_t preempted_ns)
      : clock_(clock), phases_(phases_ns), preempted_(preempted_ns) {}
  bool cycle(const CycleTiming&) override {
    clock_.advance(phases_ / 2);
    clock_.advance(preempted_);  // between two phases: not own computation
    clock_.advance(phases_ - phases_ / 2);
    return true;
  }
  std::uint64_t own_compute_ns() const override { return phases_; }

 private:
  test::FakeClock& clock_;
  std::uint64_t phases_, preempted_;
};

class Recorder final : public CycleMonitor {
 public:
  void on_cycle(const CycleTiming& t) override { seen.push_back(t); }
  std::vector<CycleTiming> seen;
};

TEST(SlipAttribution, OwnComputationLongerThanThePeriodIsAnOverrun) {
  test::FakeClock clock(kT0);
  PhasedBody body(clock, kP + kP / 5, 0);  // 1.2 periods of measured phases
  Recorder rec;
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 4, &rec), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 4u);
  EXPECT_EQ(task.counters().overruns, 4u);
  EXPECT_EQ(task.counters().latency_slips, 0u);
  for (const CycleTiming& t : rec.seen) {
    EXPECT_TRUE(t.overrun);
    EXPECT_FALSE(t.latency_slip());
    EXPECT_EQ(t.own_compute_ns, kP + kP / 5);
  }
}

TEST(SlipAttribution, PreemptionBetweenPhasesIsNotOwnComputation) {
  test::FakeClock clock(kT0);
  // 0.3 ms of phases, 0.9 ms preempted between them: wake-up to end 1.2 ms, a slip every cycle,
  // none caused by the computation.
  PhasedBody body(clock, 300'000, 900'000);
  Recorder rec;
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 5, &rec), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 5u);
  EXPECT_EQ(task.counters().overruns, 0u);
  EXPECT_EQ(task.counters().latency_slips, 5u);
  ASSERT_EQ(rec.seen.size(), 5u);
  EXPECT_EQ(rec.seen[0].end_ns - rec.seen[0].wake_ns, 1'200'000u);
  EXPECT_TRUE(rec.seen[0].latency_slip());
}

TEST(SlipAttribution, LateWakeUpWithShortComputationIsALatencySlip) {
  test::FakeClock clock(kT0);
  PhasedBody body(clock, 200'000, 0);
  PeriodicTask task(clock, kP);
  clock.wake_latency_ns = 850'000;  // 0.85 ms late + 0.2 ms of phases > 1 ms
  EXPECT_EQ(task.run(body, 3), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 3u);
  EXPECT_EQ(task.counters().latency_slips, 3u);
  EXPECT_EQ(task.counters().overruns, 0u);
}

TEST(SlipAttribution, MixedRunCountsEachCauseAndTheyAddUpToTheSlips) {
  test::FakeClock clock(kT0);
  // Cycle 1: own computation 1.5 P (overrun). Cycle 3: woken 0.95 P late, 0.1 P of work (latency
  // slip). Cycle 5: 0.5 P of work, fits. Others 0.1 P.
  class Mixed final : public CycleBody {
   public:
    explicit Mixed(test::FakeClock& c) : c_(c) {}
    bool cycle(const CycleTiming& t) override {
      own_ = t.index == 1 ? kP + kP / 2 : t.index == 5 ? kP / 2 : kP / 10;
      c_.advance(own_);
      c_.wake_latency_ns = t.index == 2 ? 950'000 : 0;  // the next wake-up (cycle 3) is late
      return true;
    }
    std::uint64_t own_compute_ns() const override { return own_; }
    test::FakeClock& c_;
    std::uint64_t own_ = 0;
  } body(clock);
  Recorder rec;
  PeriodicTask task(clock, kP);
  EXPECT_EQ(task.run(body, 8, &rec), RunStatus::kCompleted);
  EXPECT_EQ(task.counters().slips, 2u);
  EXPECT_EQ(task.counters().overruns, 1u);
  EXPECT_EQ(task.counters().latency_slips, 1u);
  EXPECT_EQ(task.counters().overruns + task.counters().latency_slips, task.counters().slips);
  ASSERT_EQ(rec.seen.size(), 8u);
  EXPECT_TRUE(rec.seen[1].overrun);
  EXPECT_TRUE(rec.seen[3].latency_slip());
  EXPECT_EQ(rec.seen[3].latency_ns(), 950'000);
  EXPECT_FALSE(rec.seen[5].slipped);
}

}  // namespace attribution

}  // namespace
}  // namespace ff::hal::rt
