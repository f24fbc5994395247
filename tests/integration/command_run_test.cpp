// A scenario flown by a command timeline (sim/scenarios/paper_commands.yaml): the paper's
// displacement in two queued gotos, two refused gotos, hold, stop and recover, on the plant over
// the virtual CAN bus and without a bus, in both input modes. Checks the command log as
// commands.csv writes it, the summary's counts, that the arm ends at the second goto's target,
// and the tracking error against the host's own reference (which follows the gotos).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff {
namespace {

namespace fs = std::filesystem;
using description::Mode;

struct Run {
  tools::RunResult result;
  std::vector<std::string> commands;  // commands.csv rows: "kind,command,sequence,reason"
};

Run fly(Mode mode, tools::Bus bus) {
  description::Scenario s;
  std::string error;
  EXPECT_TRUE(description::load_scenario(std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper_commands.yaml", s, error))
      << error;
  const fs::path out = fs::temp_directory_path() /
                       ("ff_command_run_" + std::string(mode == Mode::kTorque ? "torque" : "velocity") +
                        (bus == tools::Bus::kDirect ? "_direct" : "_virtual"));
  fs::remove_all(out);
  tools::RunOptions o;
  o.bus = bus;
  o.mode = mode;
  o.out_dir = out.string();
  o.keep_series = true;
  Run r{tools::run_scenario(s, o), {}};
  std::ifstream f(out / "commands.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "event,frame,t,kind,command,source,sequence,reason");
  while (std::getline(f, line)) {
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    EXPECT_EQ(cols.size(), 8u) << line;
    if (cols.size() == 8) r.commands.push_back(cols[3] + "," + cols[4] + "," + cols[6] + "," + cols[7]);
  }
  return r;
}

void check(Mode mode, tools::Bus bus) {
  const Run r = fly(mode, bus);
  ASSERT_TRUE(r.result.error.empty()) << r.result.error;
  const std::vector<std::string> want = {
      "accepted,goto,0,accepted",  "started,goto,0,accepted",    "completed,goto,0,accepted",
      "accepted,goto,1,accepted",  "accepted,goto,2,accepted",   "started,goto,1,accepted",
      "refused,goto,3,out_of_workspace", "refused,goto,4,over_drive_limits",
      "completed,goto,1,accepted", "started,goto,2,accepted",    "completed,goto,2,accepted",
      "accepted,hold,5,accepted",  "started,hold,5,accepted",    "accepted,stop,6,accepted",
      // Without a bus there are no drives to reset and re-enable: the arm stays disabled.
      bus == tools::Bus::kDirect ? "refused,recover,7,no_drive_control" : "accepted,recover,7,accepted"};
  EXPECT_EQ(r.commands, want);
  const tools::RunSummary& s = r.result.summary;
  EXPECT_EQ(s.commands_accepted, bus == tools::Bus::kDirect ? 5u : 6u);
  EXPECT_EQ(s.commands_refused, bus == tools::Bus::kDirect ? 3u : 2u);
  EXPECT_EQ(s.commands_completed, 3u);
  EXPECT_EQ(s.command_events_lost, 0u);
  EXPECT_EQ(s.final_mode, bus == tools::Bus::kDirect ? "disabled" : "nominal");
  EXPECT_GE(s.safe_hold_frame, 12000);  // the stop
  EXPECT_GT(s.disabled_frame, s.safe_hold_frame);
  // The second goto's target, (6.285533906, 1.5, 0) m: held through hold, stop and recovery.
  ASSERT_FALSE(r.result.position_error.empty());
  const double at_end = r.result.summary.position_error_at_end;
  EXPECT_LT(at_end, 1e-4) << "|e_P| at the end, m";
  // The gotos move the paper's displacement in 2 x 5 s instead of 10 s: peak speed twice the
  // paper's, tracked within the same order as the paper run's 15.5 mm.
  EXPECT_LT(s.max_position_error, 0.025);
  EXPECT_GT(s.max_position_error, 0.005);
}

TEST(CommandRun, VirtualBusTorque) { check(Mode::kTorque, tools::Bus::kVirtual); }
TEST(CommandRun, VirtualBusVelocity) { check(Mode::kVelocity, tools::Bus::kVirtual); }
TEST(CommandRun, DirectTorque) { check(Mode::kTorque, tools::Bus::kDirect); }
TEST(CommandRun, DirectVelocity) { check(Mode::kVelocity, tools::Bus::kDirect); }

}  // namespace
}  // namespace ff
