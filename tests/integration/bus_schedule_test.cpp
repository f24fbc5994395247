// The frame schedule and bus-load figures of the paper robot (3 joints + navigation node, classic
// CAN at 1 Mbit/s, worst-case stuffing: a frame of s bytes takes 55 + 10 s bit times).
#include <gtest/gtest.h>

#include "ff/tools/run/bus_schedule.hpp"

namespace ff::tools {
namespace {

TEST(BusSchedule, PaperRobotVelocityModeFitsWithin80Percent) {
  const ScheduleReport r = analyse_schedule(ScheduleConfig{});
  // Per cycle: SYNC(1 B) 65 + 3 TPDO1(6 B) 345 + 3 RPDO1(4 B) 285 = 695 bits; per 10 cycles add
  // 3 TPDO2(6 B) 345, the nav frames 4·135 + 125 = 665, and 4 heartbeats every 100 ms (26).
  EXPECT_NEAR(r.average_load, (6950.0 + 345.0 + 665.0 + 26.0) / 10000.0, 1e-12);
  EXPECT_LE(r.average_load, 0.80);
  EXPECT_NEAR(r.peak_cycle_load, 0.895, 1e-12);  // cycle 1 with a heartbeat
  ASSERT_EQ(r.cycles.size(), 10u);
  for (const CycleTimeline& t : r.cycles) {
    EXPECT_TRUE(t.fits) << "cycle " << t.cycle + 1;
    EXPECT_DOUBLE_EQ(t.sync_end_us, 65.0);
  }
  // The outer-law cycle (SYNC counter 1): SYNC, three TPDO1, nav frame 0 and a heartbeat, compute,
  // three RPDO1: done 5 us before the next SYNC.
  EXPECT_DOUBLE_EQ(r.cycles[0].last_tpdo_us, 65.0 + 3 * 115.0 + 135.0 + 65.0);
  EXPECT_DOUBLE_EQ(r.cycles[0].last_rpdo_us, 610.0 + 100.0 + 3 * 95.0);
  EXPECT_EQ(r.max_joints_within_80_percent, 3);
}

TEST(BusSchedule, TorqueModeSendsRpdosOncePerOuterPeriod) {
  ScheduleConfig c;
  c.velocity_mode = false;
  c.rpdo_bytes = 2;
  const ScheduleReport r = analyse_schedule(c);
  EXPECT_NEAR(r.average_load, (10 * (65.0 + 345.0) + 3 * 75.0 + 345.0 + 665.0 + 26.0) / 10000.0, 1e-12);
  // A fourth joint would not fit the outer cycle, which carries SYNC, the TPDO1s, nav frame 0, a
  // heartbeat and every RPDO: 65 + 4·115 + 135 + 65 + 100 (compute) + 4·75 = 1125 us.
  EXPECT_EQ(r.max_joints_within_80_percent, 3);
  EXPECT_NEAR(r.cycles[0].last_rpdo_us, 65.0 + 3 * 115.0 + 135.0 + 65.0 + 100.0 + 3 * 75.0, 1e-9);
}

TEST(BusSchedule, FasterFdDataPhaseFitsMoreJoints) {
  ScheduleConfig c;
  c.fd = true;
  c.timing.data_bit_rate = 5'000'000;
  const ScheduleReport r = analyse_schedule(c);
  EXPECT_LT(r.average_load, 0.80);
  EXPECT_GT(r.max_joints_within_80_percent, 3);
}

}  // namespace
}  // namespace ff::tools
