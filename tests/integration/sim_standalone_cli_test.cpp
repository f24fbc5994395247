// freefloat-sim --standalone's command line: a bad option exits 2 with a message naming it, before
// any interface is opened (so these cases need no CAN); --help exits 0 and lists the options.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "../support/run_program.hpp"

namespace {

using Outcome = ff::test::ProgramOutcome;

Outcome run_sim(const std::string& args) { return ff::test::run_program(std::string(FF_SIM_EXE) + " " + args); }

const std::string kScenario = std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml";

void expect_refused(const std::string& args, const std::string& named) {
  const Outcome o = run_sim("--standalone " + args);
  EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.output;
  EXPECT_NE(o.output.find(named), std::string::npos) << "the message does not name " << named << ":\n" << o.output;
}

TEST(SimStandaloneCli, HelpListsTheOptions) {
  const Outcome o = run_sim("--standalone --help");
  EXPECT_EQ(o.exit_code, 0) << o.output;
  for (const char* option : {"--bus", "--nodes", "--duration", "--sync-timeout", "--ready-fd"})
    EXPECT_NE(o.output.find(option), std::string::npos) << option << " missing from:\n" << o.output;
}

TEST(SimStandaloneCli, TheLockstepHelpMentionsTheMode) {
  const Outcome o = run_sim("--help");
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("--standalone"), std::string::npos) << o.output;
}

TEST(SimStandaloneCli, NodesOutOfRangeOrUnknown) {
  expect_refused(kScenario + " --bus vcan0 --nodes 4", "--nodes: '4'");  // the paper robot has 3 joints
  expect_refused(kScenario + " --bus vcan0 --nodes 0", "--nodes: '0'");
  expect_refused(kScenario + " --bus vcan0 --nodes 2,navi", "--nodes: 'navi'");
  expect_refused(kScenario + " --bus vcan0 --nodes 1,,2", "--nodes: ''");
  expect_refused(kScenario + " --bus vcan0 --nodes ''", "--nodes: no node");
}

TEST(SimStandaloneCli, BadValues) {
  expect_refused(kScenario + " --bus vcan0 --duration -1", "--duration");
  expect_refused(kScenario + " --bus vcan0 --sync-timeout 70000", "--sync-timeout");
  expect_refused(kScenario + " --bus vcan0 --drive fast", "--drive");
  expect_refused(kScenario + " --bus slcan:/dev/ttyUSB0", "--bus slcan:/dev/ttyUSB0");
}

TEST(SimStandaloneCli, MissingBusOrScenario) {
  expect_refused(kScenario, "--bus");
  expect_refused("--bus vcan0", "scenario");
  expect_refused("/nonexistent/scenario.yaml --bus vcan0", "/nonexistent/scenario.yaml");
}

}  // namespace
