// The 7-joint arm for 0.3 s on the virtual buses: three classic buses and one CAN FD bus, in both
// inputs. A short run of the multi-bus and FD paths (one bus per layout entry, a SYNC on each, FD
// frames), cheap enough for the sanitizer and coverage builds; tools/arm7_buses.sh (ctest
// arm7_buses) is the full-length measurement.
#include <gtest/gtest.h>

#include <string>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace {

using ff::description::Mode;

void run(const std::string& layout, Mode mode, std::size_t buses) {
  ff::description::Scenario s;
  std::string error;
  const std::string root = FF_SOURCE_DIR;
  ASSERT_TRUE(ff::description::load_scenario(root + "/sim/scenarios/arm7_reach.yaml", s, error)) << error;
  ASSERT_TRUE(ff::description::apply_bus_file(s, root + "/sim/buses/" + layout + ".yaml", error)) << error;
  s.duration = 0.3;
  ff::tools::RunOptions o;
  o.bus = ff::tools::Bus::kVirtual;
  o.mode = mode;
  const ff::tools::RunResult r = ff::tools::run_scenario(s, o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.summary.final_mode, "nominal");
  EXPECT_EQ(r.summary.tpdo_missing, 0u);
  ASSERT_EQ(r.summary.buses.size(), buses);
  for (const ff::tools::RunSummary::BusStats& b : r.summary.buses) {
    EXPECT_GT(b.load, 0.2) << b.name;
    EXPECT_LE(b.load, 0.8) << b.name;
    EXPECT_LE(b.max_last_rpdo_us, 1000.0) << b.name;
    EXPECT_GT(b.frames, 0u) << b.name;
  }
}

TEST(BusRuns, ThreeClassicBusesTorque) { run("arm7_three_classic", Mode::kTorque, 3); }
TEST(BusRuns, ThreeClassicBusesVelocity) { run("arm7_three_classic", Mode::kVelocity, 3); }
TEST(BusRuns, OneFdBusTorque) { run("arm7_fd", Mode::kTorque, 1); }
TEST(BusRuns, OneFdBusVelocity) { run("arm7_fd", Mode::kVelocity, 1); }

}  // namespace
