// The paper scenario over vcan0 with the firmware and the simulator as two processes in lockstep:
// its log.csv must equal, byte for byte, the same run on the in-process virtual bus (same master,
// same emulators, same frames in the same order). The candump log of each run is kept beside the
// test's output and its path printed.
#include <gtest/gtest.h>

#include "vcan_support.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using ff::vcan_test::slurp;

int run(const std::string& args, std::string& output) {
  return ff::vcan_test::run_program(FF_FREEFLOAT_EXE, args, output);
}

void compare_buses(const std::string& mode) {
  const fs::path out = fs::path(FF_VCAN_OUTPUT) / ("paper_" + mode);
  fs::remove_all(out);
  const std::string scenario = std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml";
  std::string vcan_out, virtual_out;
  ASSERT_EQ(run("run " + scenario + " --mode " + mode + " --bus vcan0 --out " + (out / "vcan").string(), vcan_out), 0) << vcan_out;
  ASSERT_EQ(run("run " + scenario + " --mode " + mode + " --bus virtual --out " + (out / "virtual").string(), virtual_out), 0)
      << virtual_out;
  std::printf("vcan run (%s): candump %s\n%s", mode.c_str(), (out / "vcan/candump.log").string().c_str(), vcan_out.c_str());
  std::printf("virtual bus run (%s): candump %s\n", mode.c_str(), (out / "virtual/candump.log").string().c_str());
  const std::string a = slurp(out / "vcan/log.csv"), b = slurp(out / "virtual/log.csv");
  ASSERT_GT(a.size(), 1000000u) << "the vcan run wrote no full log";
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b) << "log.csv of the vcan run differs from the virtual-bus run";
  EXPECT_TRUE(fs::exists(out / "vcan/candump.log"));
  EXPECT_GT(fs::file_size(out / "vcan/candump.log"), 1000000u);
  // Both runs say they ended nominal, in the same words apart from the bus.
  for (const char* run_dir : {"vcan", "virtual"}) {
    const std::string text = slurp(out / run_dir / "summary.json");
    const std::size_t at = text.find("\"outcome\"");
    ASSERT_NE(at, std::string::npos) << run_dir << ": no outcome in summary.json";
    EXPECT_NE(text.find("\"final_mode\": \"nominal\"", at), std::string::npos) << text.substr(at);
    EXPECT_NE(text.find("\"exit_code\": 0", at), std::string::npos) << text.substr(at);
  }
}

TEST(PaperOverVcan, TorqueInputEqualsVirtualBusRun) { compare_buses("torque"); }
TEST(PaperOverVcan, VelocityInputEqualsVirtualBusRun) { compare_buses("velocity"); }

}  // namespace
