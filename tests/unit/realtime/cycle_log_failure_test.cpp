// The per-cycle CSV log tells when its file could not be written (a full disk: /dev/full), so that
// a truncated log is not taken for a complete one.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "ff/tools/realtime/cycle_stats.hpp"

namespace ff::tools::rt {
namespace {

using hal::rt::CycleTiming;

void run_cycles(CycleStats& s, int n) {
  for (int k = 0; k < n; ++k) {
    CycleTiming t;
    t.index = static_cast<std::uint64_t>(k);
    t.deadline_ns = 1'000'000u * static_cast<std::uint64_t>(k + 1);
    t.wake_ns = t.deadline_ns + 2000;
    t.end_ns = t.wake_ns + 5000;
    s.on_cycle(t);
  }
}

TEST(CycleLogWriter, FullDiskIsReportedAsFailed) {
  StatsConfig c;
  c.log_capacity = 4096;
  CycleStats s({"read"}, c);
  CycleLogWriter w;
  std::string error;
  ASSERT_TRUE(w.start(*s.log(), {"read"}, "/dev/full", error)) << error;
  run_cycles(s, 2000);  // far more than one stdio buffer of rows
  w.stop();
  EXPECT_EQ(w.written(), 2000u);
  EXPECT_TRUE(w.failed());
}

TEST(CycleLogWriter, GoodFileIsNotFailed) {
  StatsConfig c;
  c.log_capacity = 64;
  CycleStats s({"read"}, c);
  const std::string path = ::testing::TempDir() + "/rt_cycles_ok.csv";
  CycleLogWriter w;
  std::string error;
  ASSERT_TRUE(w.start(*s.log(), {"read"}, path, error)) << error;
  run_cycles(s, 10);
  w.stop();
  EXPECT_EQ(w.written(), 10u);
  EXPECT_FALSE(w.failed());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ff::tools::rt
