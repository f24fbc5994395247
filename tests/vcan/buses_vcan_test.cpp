// The 7-joint arm over SocketCAN with the firmware and the simulator as two processes in lockstep:
// on three classic buses (vcan0, vcan1, vcan2: one socket per bus in each process) and on one CAN
// FD bus (vcan0 with MTU 72, CAN_RAW_FD_FRAMES). Each run's log.csv must equal, byte for byte, the
// same run on the in-process virtual buses, and both must end nominal. The runs are the first 1 s
// of arm7_reach (the lockstep equality holds frame by frame, so a shorter run tests the same).
#include <gtest/gtest.h>

#include "vcan_support.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using ff::vcan_test::slurp;

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// arm7_reach for 1 s, its robot by absolute path and without its own `bus:` (given by --bus-file).
fs::path short_scenario(const fs::path& dir) {
  const fs::path src(FF_SOURCE_DIR);
  std::string s = slurp(src / "sim/scenarios/arm7_reach.yaml");
  s = replaced(s, "robot: ../robots/", "robot: " + (src / "sim/robots").string() + "/");
  s = replaced(s, "bus: ../buses/arm7_three_classic.yaml\n", "");
  s = replaced(s, "\nduration: 8", "\nduration: 1");
  fs::create_directories(dir);
  const fs::path path = dir / "arm7_reach_1s.yaml";
  std::ofstream(path) << s;
  return path;
}

void compare(const std::string& layout, const std::string& mode) {
  const fs::path out = fs::path(FF_VCAN_OUTPUT) / ("buses_" + layout + "_" + mode);
  fs::remove_all(out);
  const fs::path scenario = short_scenario(out);
  const std::string bus_file = std::string(FF_SOURCE_DIR) + "/sim/buses/" + layout + ".yaml";
  const std::string common = "run " + scenario.string() + " --mode " + mode + " --bus-file " + bus_file;
  std::string vcan_out, virtual_out;
  ASSERT_EQ(ff::vcan_test::run_program(FF_FREEFLOAT_EXE, common + " --bus socketcan --out " + (out / "vcan").string(), vcan_out), 0)
      << vcan_out;
  ASSERT_EQ(ff::vcan_test::run_program(FF_FREEFLOAT_EXE, common + " --bus virtual --out " + (out / "virtual").string(), virtual_out), 0)
      << virtual_out;
  std::printf("%s, %s input over SocketCAN:\n%s", layout.c_str(), mode.c_str(), vcan_out.c_str());
  const std::string a = slurp(out / "vcan/log.csv"), b = slurp(out / "virtual/log.csv");
  ASSERT_GT(a.size(), 50000u) << "the SocketCAN run wrote no full log";
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b) << "log.csv over SocketCAN differs from the virtual buses (" << out.string() << ")";
  for (const char* run_dir : {"vcan", "virtual"}) {
    const std::string text = slurp(out / run_dir / "summary.json");
    const std::size_t at = text.find("\"outcome\"");
    ASSERT_NE(at, std::string::npos) << run_dir << ": no outcome in summary.json";
    EXPECT_NE(text.find("\"final_mode\": \"nominal\"", at), std::string::npos) << text.substr(at);
  }
}

TEST(BusesOverVcan, ThreeClassicBusesTorqueEqualsVirtualBuses) { compare("arm7_three_classic", "torque"); }
TEST(BusesOverVcan, ThreeClassicBusesVelocityEqualsVirtualBuses) { compare("arm7_three_classic", "velocity"); }
TEST(BusesOverVcan, OneFdBusTorqueEqualsVirtualBus) { compare("arm7_fd", "torque"); }
TEST(BusesOverVcan, OneFdBusVelocityEqualsVirtualBus) { compare("arm7_fd", "velocity"); }

}  // namespace
