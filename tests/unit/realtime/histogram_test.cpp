// Histogram, percentiles and the per-cycle records against known inputs.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "ff/tools/realtime/cycle_stats.hpp"

namespace ff::tools::rt {
namespace {

using hal::rt::CycleTiming;
using hal::rt::LoopCounters;
using hal::rt::RealtimeSetup;
using hal::rt::RunStatus;

TEST(Histogram, BinEdgesAndOverflow) {
  Histogram h(1000, 10);  // [0,1000) ... [9000,10000), overflow >= 10000
  EXPECT_EQ(h.bins(), 10u);
  EXPECT_EQ(h.lower_edge(3), 3000u);
  EXPECT_EQ(h.upper_edge(3), 4000u);
  EXPECT_EQ(h.bin_of(0), 0u);
  EXPECT_EQ(h.bin_of(999), 0u);
  EXPECT_EQ(h.bin_of(1000), 1u);  // lower edge inclusive, upper exclusive
  EXPECT_EQ(h.bin_of(9999), 9u);
  EXPECT_EQ(h.bin_of(10000), 10u);  // the overflow bin
  h.add(999);
  h.add(1000);
  h.add(9999);
  h.add(10000);
  h.add(123456789);
  EXPECT_EQ(h.bin(0), 1u);
  EXPECT_EQ(h.bin(1), 1u);
  EXPECT_EQ(h.bin(9), 1u);
  EXPECT_EQ(h.overflow(), 2u);
  EXPECT_EQ(h.count(), 5u);
  EXPECT_EQ(h.min(), 999u);
  EXPECT_EQ(h.max(), 123456789u);
}

TEST(Histogram, ExactPercentilesOfAConstructedDistribution) {
  // 1000 samples: 1, 2, ..., 1000 us, in 1 us bins. Nearest rank: p50 = 500, p99 = 990,
  // p99.9 = 999, p100 = 1000, p0 = min.
  Histogram h(1000, 2000);
  for (std::uint64_t us = 1000; us >= 1; --us) h.add(us * 1000);  // order does not matter
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.percentile(50), 500'000u);
  EXPECT_EQ(h.percentile(99), 990'000u);
  EXPECT_EQ(h.percentile(99.9), 999'000u);
  EXPECT_EQ(h.percentile(100), 1'000'000u);
  EXPECT_EQ(h.percentile(0), 1'000u);
  EXPECT_DOUBLE_EQ(h.mean(), 500.5e3);
}

TEST(Histogram, PercentilesOfASkewedDistribution) {
  // 10000 samples: 9900 at 10 us, 90 at 50 us, 9 at 200 us, 1 at 5000 us.
  Histogram h(1000, 1000);
  h.add(10'000, 9900);
  h.add(50'000, 90);
  h.add(200'000, 9);
  h.add(5'000'000, 1);  // beyond 1000 bins: overflow
  EXPECT_EQ(h.overflow(), 1u);
  EXPECT_EQ(h.percentile(50), 10'000u);
  EXPECT_EQ(h.percentile(99), 10'000u);     // rank 9900
  EXPECT_EQ(h.percentile(99.5), 50'000u);   // rank 9950
  EXPECT_EQ(h.percentile(99.9), 50'000u);   // rank 9990
  EXPECT_EQ(h.percentile(99.95), 200'000u); // rank 9995
  EXPECT_EQ(h.percentile(99.99), 200'000u); // rank 9999
  EXPECT_EQ(h.percentile(100), 5'000'000u); // rank 10000, in the overflow bin: the exact max
}

TEST(Histogram, PercentileIsClampedToTheExactExtremes) {
  Histogram h(1000, 100);
  h.add(1500, 10);  // all in bin [1000, 2000): the lower edge would be below every sample
  EXPECT_EQ(h.percentile(50), 1500u);
  EXPECT_EQ(h.percentile(99.9), 1500u);
  Histogram empty(1000, 10);
  EXPECT_EQ(empty.percentile(50), 0u);
  EXPECT_EQ(empty.min(), 0u);
}

TEST(Histogram, MergeAddsSamplesAndRefusesOtherBins) {
  Histogram a(1000, 10), b(1000, 10), c(500, 10);
  a.add(2000);
  b.add(5000, 3);
  b.add(50'000);
  EXPECT_TRUE(a.merge(b));
  EXPECT_EQ(a.count(), 5u);
  EXPECT_EQ(a.bin(5), 3u);
  EXPECT_EQ(a.overflow(), 1u);
  EXPECT_EQ(a.min(), 2000u);
  EXPECT_EQ(a.max(), 50'000u);
  EXPECT_FALSE(a.merge(c));
  EXPECT_EQ(a.count(), 5u);
}

TEST(SpscRing, FifoOrderCapacityAndDrops) {
  SpscRing<int> r(3);  // rounded up to 4
  EXPECT_EQ(r.capacity(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.try_push(i));
  EXPECT_FALSE(r.try_push(99));
  EXPECT_EQ(r.dropped(), 1u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.try_pop(v));
  EXPECT_TRUE(r.try_push(7));  // wraps
  ASSERT_TRUE(r.try_pop(v));
  EXPECT_EQ(v, 7);
}

CycleTiming timing(std::uint64_t k, std::int64_t latency, std::uint64_t compute) {
  CycleTiming t;
  t.index = k;
  t.deadline_ns = 1'000'000 * (k + 1);
  t.wake_ns = static_cast<std::uint64_t>(static_cast<std::int64_t>(t.deadline_ns) + latency);
  t.end_ns = t.wake_ns + compute;
  t.own_compute_ns = compute;  // as PeriodicTask sets it for a body that measures no phases
  return t;
}

TEST(CycleStats, PhasesThatRanAreBinnedAndRecordsKept) {
  StatsConfig c;
  c.history = 4;
  c.log_capacity = 16;
  CycleStats s({"a", "b"}, c);
  for (std::uint64_t k = 0; k < 10; ++k) {
    s.add_phase(0, 100);
    s.add_phase(0, 20);                 // a phase marked twice adds up
    if (k % 5 == 0) s.add_phase(1, 1000);  // phase b runs on 2 of 10 cycles
    s.on_cycle(timing(k, static_cast<std::int64_t>(1000 * (k + 1)), 30'000));
  }
  EXPECT_EQ(s.cycles(), 10u);
  EXPECT_EQ(s.phase(0).count(), 10u);
  EXPECT_EQ(s.phase(0).min(), 120u);
  EXPECT_EQ(s.phase(1).count(), 2u);  // the 8 cycles it did not run are not zeros in its histogram
  EXPECT_EQ(s.latency().max(), 10'000u);
  EXPECT_EQ(s.compute().percentile(50), 30'000u);
  EXPECT_EQ(s.worst_latency_cycle().index, 9u);
  const std::vector<CycleSample> recent = s.recent();
  ASSERT_EQ(recent.size(), 4u);
  EXPECT_EQ(recent.front().index, 6u);
  EXPECT_EQ(recent.back().index, 9u);
  ASSERT_NE(s.log(), nullptr);
  EXPECT_EQ(s.log()->size(), 10u);
  CycleSample first;
  ASSERT_TRUE(s.log()->try_pop(first));
  EXPECT_EQ(first.index, 0u);
  EXPECT_EQ(first.phase_ns[0], 120u);
  EXPECT_EQ(first.phases_ran, 3u);
}

TEST(CycleStats, NegativeLatencyFromAClockThatStepsBackIsCountedAndBinnedAtZero) {
  CycleStats s({});
  s.on_cycle(timing(0, -5000, 1000));
  EXPECT_EQ(s.negative_latencies(), 1u);
  EXPECT_EQ(s.latency().max(), 0u);
}

TEST(Summary, JsonHasThePercentilesSlipsAndPolicy) {
  CycleStats s({"read"});
  for (std::uint64_t k = 0; k < 1000; ++k) {
    s.add_phase(0, 500);
    s.on_cycle(timing(k, static_cast<std::int64_t>((k + 1) * 1000), 10'000));
  }
  LoopCounters lc;
  lc.cycles = 1000;
  lc.slips = 3;
  lc.overruns = 1;
  lc.latency_slips = 2;
  RealtimeSetup setup;
  setup.policy = 0;  // SCHED_OTHER
  setup.warnings.push_back("SCHED_FIFO priority 80 refused (Operation not permitted): running SCHED_OTHER");
  TimingSummary sum = make_summary(s, lc, RunStatus::kCompleted, setup, 1'000'000);
  ASSERT_GE(sum.metrics.size(), 3u);
  EXPECT_EQ(sum.metrics[0].name, "wake_latency");
  EXPECT_EQ(sum.metrics[0].p50_ns, 500'000u);
  EXPECT_EQ(sum.metrics[0].p99_ns, 990'000u);
  EXPECT_EQ(sum.metrics[0].p999_ns, 999'000u);
  EXPECT_EQ(sum.metrics[1].name, "compute");
  EXPECT_EQ(sum.metrics[2].name, "own_compute");
  EXPECT_EQ(sum.metrics[2].p50_ns, 10'000u);
  EXPECT_EQ(sum.metrics[3].name, "read");
  sum.extra_counters.emplace_back("stale_measurements", 4);
  const std::string path = ::testing::TempDir() + "/rt_summary.json";
  std::string error;
  ASSERT_TRUE(write_summary_json(path, sum, error)) << error;
  std::ifstream f(path);
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(j.is_discarded()) << path << " is not JSON";
  EXPECT_EQ(j.value("period_ns", 0u), 1'000'000u);
  EXPECT_EQ(j.value("status", ""), "completed");
  EXPECT_EQ(j.value("cycles", 0u), 1000u);
  EXPECT_EQ(j.value("slips", 0u), 3u);
  EXPECT_EQ(j.value("overruns", 0u), 1u);
  EXPECT_EQ(j.value("slips_own_compute", 0u), 1u);
  EXPECT_EQ(j.value("slips_latency", 0u), 2u);
  EXPECT_EQ(j.value("stale_measurements", 0u), 4u);
  EXPECT_EQ(j.value("policy", ""), "SCHED_OTHER");
  EXPECT_FALSE(j.value("sched_fifo", true));
  ASSERT_TRUE(j.contains("warnings") && j["warnings"].is_array() && j["warnings"].size() == 1u) << j.dump();
  EXPECT_NE(j["warnings"][0].get<std::string>().find("running SCHED_OTHER"), std::string::npos);
  ASSERT_TRUE(j.contains("metrics_ns")) << j.dump();
  const nlohmann::json& latency = j["metrics_ns"]["wake_latency"];
  EXPECT_EQ(latency.value("count", 0u), 1000u);
  EXPECT_EQ(latency.value("p50", 0u), 500'000u);
  EXPECT_EQ(latency.value("p99", 0u), 990'000u);
  EXPECT_EQ(latency.value("p99_9", 0u), 999'000u);
  EXPECT_TRUE(j["metrics_ns"].contains("own_compute"));
  EXPECT_TRUE(j["metrics_ns"].contains("read"));
  std::remove(path.c_str());
}

TEST(CycleLogWriter, WritesEveryRecordFromItsOwnThread) {
  StatsConfig c;
  c.log_capacity = 64;
  CycleStats s({"read"}, c);
  const std::string path = ::testing::TempDir() + "/rt_cycles.csv";
  CycleLogWriter w;
  std::string error;
  ASSERT_TRUE(w.start(*s.log(), {"read"}, path, error)) << error;
  for (std::uint64_t k = 0; k < 50; ++k) {
    if (k % 2 == 0) s.add_phase(0, 700);
    s.on_cycle(timing(k, 2000, 5000));
  }
  w.stop();
  EXPECT_EQ(w.written(), 50u);
  std::ifstream f(path);
  std::string header, row0, row1;
  std::getline(f, header);
  std::getline(f, row0);
  std::getline(f, row1);
  EXPECT_EQ(header, "cycle,deadline_ns,latency_ns,compute_ns,own_compute_ns,read_ns,slipped,slip_own_compute,missed");
  EXPECT_EQ(row0, "0,1000000,2000,5000,5000,700,0,0,0");
  EXPECT_EQ(row1, "1,2000000,2000,5000,5000,,0,0,0");  // the phase did not run: empty field
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ff::tools::rt
