// Bad input to `freefloat run`: a clear message naming the field or file, and exit code 2.
// Each case is the paper scenario with one thing broken, written to a fresh temporary directory.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../support/run_program.hpp"

namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_file(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string replaced_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "fixture text not found: " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

using Outcome = ff::test::ProgramOutcome;

Outcome run_freefloat(const std::string& args) { return ff::test::run_program(std::string(FF_FREEFLOAT_EXE) + " " + args); }

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("freefloat_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    const fs::path src = fs::path(FF_SOURCE_DIR);
    scenario_ = read_file(src / "sim/scenarios/paper.yaml");
    urdf_ = read_file(src / "sim/robots/paper_planar.urdf");
    // The scenario names its robot relative to itself: point it at a copy beside it.
    scenario_ = replaced(scenario_, "robot: ../robots/paper_planar.urdf", "robot: robot.urdf");
    write_file(dir_ / "robot.urdf", urdf_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Outcome run(const std::string& scenario_text) {
    write_file(dir_ / "scenario.yaml", scenario_text);
    return run_freefloat("run " + (dir_ / "scenario.yaml").string() + " --out " + (dir_ / "out").string());
  }

  fs::path dir_;
  std::string scenario_, urdf_;
};

TEST_F(BadInput, TheUnbrokenFixtureRuns) {
  // Guards the cases below: each differs from a scenario that loads, in one place only.
  const Outcome r = run(replaced(scenario_, "duration: 15", "duration: 0.05"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "out/log.csv"));
  // summary.json: a JSON object with every key of the run summary.
  const std::string text = read_file(dir_ / "out/summary.json");
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(j.is_object()) << "summary.json is not a JSON object:\n" << text;
  for (const char* key : {"scenario", "mode", "drive", "bus"}) EXPECT_TRUE(j.contains(key) && j[key].is_string()) << key;
  for (const char* key : {"joints", "duration_s", "path_duration_s", "max_position_error_m", "position_error_at_tf_m",
                          "position_error_at_end_m", "max_orientation_error_rad", "max_orientation_error_deg",
                          "base_rotation_rad", "base_rotation_deg", "linear_momentum_drift_ns",
                          "angular_momentum_drift_nms", "wall_time_s", "real_time_factor", "frames", "outer_steps",
                          "measurement_missing", "write_failures"})
    EXPECT_TRUE(j.contains(key) && j[key].is_number()) << key;
  for (const char* key : {"max_abs_torque_nm", "max_abs_joint_velocity_rad_s"})
    EXPECT_TRUE(j.contains(key) && j[key].is_array() && j[key].size() == 3u) << key;
  EXPECT_EQ(j.value("frames", 0), 50);
  EXPECT_EQ(j.value("bus", ""), "virtual");
  ASSERT_TRUE(j.contains("fault_protection") && j["fault_protection"].is_object()) << text;
  const nlohmann::json& fp = j["fault_protection"];
  for (const char* key : {"final_mode", "telemetry_records", "telemetry_gaps", "fault_events", "fault_events_lost",
                          "degraded_frame", "safe_hold_frame", "disabled_frame", "commands_clamped", "drive_requests",
                          "detections"})
    EXPECT_TRUE(fp.contains(key)) << key;
  EXPECT_EQ(fp.value("final_mode", ""), "nominal");
  EXPECT_TRUE(fp["detections"].is_array());
}

TEST_F(BadInput, MissingField) {
  const Outcome r = run(replaced(scenario_, "  kp: 50000\n", ""));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("scenario.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gains.kp"), std::string::npos) << r.output;
}

TEST_F(BadInput, WrongNumberOfJoints) {
  const Outcome r = run(replaced(scenario_, "q_deg: [45, -90, 45]", "q_deg: [45, -90]"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("q_deg"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 joints"), std::string::npos) << r.output;
}

TEST_F(BadInput, NonPositiveMass) {
  write_file(dir_ / "robot.urdf", replaced(urdf_, "<mass value=\"5\"/>", "<mass value=\"-5\"/>"));
  const Outcome r = run(scenario_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("robot.urdf"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mass"), std::string::npos) << r.output;
}

TEST_F(BadInput, RobotFileIsNotUrdf) {
  write_file(dir_ / "robot.urdf", "name: not a robot\njoints: []\n");
  const Outcome r = run(scenario_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("robot.urdf"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("URDF"), std::string::npos) << r.output;
}

TEST_F(BadInput, MissingScenarioFile) {
  const Outcome r = run_freefloat("run " + (dir_ / "nope.yaml").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nope.yaml"), std::string::npos) << r.output;
}

TEST_F(BadInput, UnknownMode) {
  const Outcome r = run_freefloat("run " + (dir_ / "x.yaml").string() + " --mode sideways --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--mode"), std::string::npos) << r.output;
}

// --summary-only: summary.json and no other file; over SocketCAN (two processes) it is refused.
TEST_F(BadInput, SummaryOnlyWritesOnlyTheSummary) {
  write_file(dir_ / "scenario.yaml", replaced(scenario_, "duration: 15", "duration: 0.05"));
  const std::string scenario = (dir_ / "scenario.yaml").string();
  for (const char* bus : {"virtual", "direct"}) {
    const fs::path out = dir_ / (std::string("out-") + bus);
    const Outcome r = run_freefloat("run " + scenario + " --bus " + bus + " --summary-only --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(out)) files.push_back(e.path().filename().string());
    EXPECT_EQ(files, std::vector<std::string>{"summary.json"}) << bus;
    const nlohmann::json j = nlohmann::json::parse(read_file(out / "summary.json"), nullptr, false);
    EXPECT_EQ(j.value("frames", 0), 50) << bus;
  }
  const Outcome can = run_freefloat("run " + scenario + " --bus vcan0 --summary-only --out " + (dir_ / "out-can").string());
  EXPECT_EQ(can.exit_code, 2) << can.output;
  EXPECT_NE(can.output.find("--summary-only"), std::string::npos) << can.output;
}

TEST_F(BadInput, AnOutputDirectoryWithARunIsNotOverwritten) {
  const std::string quick = replaced(scenario_, "duration: 15", "duration: 0.05");
  ASSERT_EQ(run(quick).exit_code, 0);
  const std::string before = read_file(dir_ / "out/log.csv");
  const Outcome again = run(replaced(quick, "name: paper", "name: second"));
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("holds a run already"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  EXPECT_EQ(read_file(dir_ / "out/log.csv"), before) << "the first run's log was touched";
  const Outcome forced = run_freefloat("run " + (dir_ / "scenario.yaml").string() + " --out " + (dir_ / "out").string() +
                                       " --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_NE(read_file(dir_ / "out/summary.json").find("\"second\""), std::string::npos);
}

// The 7-joint arm on one classic 1 Mbit/s bus (the scenario without its `bus:`): the bus cannot
// carry seven joints at 1 kHz, and the run is refused before it starts, naming the bus, its load,
// the cycle that overruns and what would fit. Nothing is written.
TEST_F(BadInput, ALayoutThatDoesNotFitIsRefusedBeforeTheRun) {
  const fs::path src = fs::path(FF_SOURCE_DIR);
  std::string arm7 = read_file(src / "sim/scenarios/arm7_reach.yaml");
  arm7 = replaced(arm7, "robot: ../robots/", "robot: " + (src / "sim/robots").string() + "/");
  arm7 = replaced(arm7, "bus: ../buses/arm7_three_classic.yaml\n", "");
  const Outcome r = run(arm7);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* part : {"bus can0 (classic CAN, 1000000 bit/s) cannot carry its 7 joints and the navigation node",
                           "worst-case average load", "last RPDO at", "carries at most 3 joints", "arm7_three_classic.yaml",
                           "per-cycle timeline"})
    EXPECT_NE(r.output.find(part), std::string::npos) << part << "\n" << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out/log.csv"));
}

// A run that the fault protection ends without an injected fault: the paper robot with joint rate
// limits far below what its path needs (1 mrad/s) goes to safe hold and, not coming to rest within
// the safe-hold timeout, to disabled. That is not a success: the run says how it ended and exits 3.
TEST_F(BadInput, ARunThatEndsDisabledWithoutInjectedFaultsSaysSoAndFails) {
  write_file(dir_ / "robot.urdf", replaced_all(urdf_, "velocity=\"2\"", "velocity=\"0.001\""));
  const Outcome r = run(replaced(scenario_, "duration: 15", "duration: 1.5"));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("ended disabled"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("first fault velocity_limit"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("without an injected fault"), std::string::npos) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read_file(dir_ / "out/summary.json"), nullptr, false);
  ASSERT_TRUE(j.is_object());
  const nlohmann::json& o = j["outcome"];
  EXPECT_EQ(o.value("final_mode", ""), "disabled");
  EXPECT_EQ(o.value("ended_in_protection", false), true);
  EXPECT_EQ(o.value("faults_injected", true), false);
  EXPECT_EQ(o.value("exit_code", 0), 3);
  ASSERT_TRUE(o["first_fault"].is_object()) << o.dump();
  EXPECT_EQ(o["first_fault"].value("fault", ""), "velocity_limit");
  EXPECT_EQ(o["first_fault"].value("bus", ""), "can0 (virtual)");
  EXPECT_EQ(o["first_fault"]["source_name"].get<std::string>().rfind("joint ", 0), 0u) << o.dump();
}

// A layout with the controller's own node: the simulator emulates no such node, so the run goes
// on as on the paper layout when the node has a bus of its own; on the full paper bus the node does
// not fit and the run is refused, naming it.
TEST_F(BadInput, ALayoutWithTheControllerNode) {
  const fs::path fixtures = fs::path(FF_SOURCE_DIR) / "tests/data/controller_node";
  const std::string short_run = replaced(scenario_, "duration: 15", "duration: 0.05");
  Outcome r = run(short_run + "bus: " + (fixtures / "paper_obc_own_bus.yaml").string() + "\n");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "out/candump-can1.log")) << r.output;
  fs::remove_all(dir_ / "out");
  r = run(short_run + "bus: " + (fixtures / "paper_obc.yaml").string() + "\n");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* part : {"cannot carry its 3 joints, the navigation node and the controller node", "controller TPDO1",
                           "put the controller node on a bus of its own"})
    EXPECT_NE(r.output.find(part), std::string::npos) << part << "\n" << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out/log.csv"));
}

// `freefloat busload --bus-file` with the controller node: its frames, the SDO budget stated, and
// whether each bus fits (exit 2 if one does not).
TEST(Busload, TheControllerNodesFramesAndWhetherItFits) {
  const fs::path fixtures = fs::path(FF_SOURCE_DIR) / "tests/data/controller_node";
  Outcome r = run_freefloat("busload --bus-file " + (fixtures / "paper_obc.yaml").string() + " --joints 3 --mode velocity");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* part : {"+ controller node 40 (TPDOs every 10 SYNCs)", "controller TPDO1     0x1A8       8      10      3",
                           "controller TPDO4     0x4A8       8      10      6", "OBC SDO request      0x628       8       1    all",
                           "controller SDO reply 0x5A8", "controller heartbeat 0x728", "one SDO request and one SDO reply",
                           "average load 112.33 %", "bus can0: DOES NOT FIT"})
    EXPECT_NE(r.output.find(part), std::string::npos) << part << "\n" << r.output;
  r = run_freefloat("busload --bus-file " + (fixtures / "paper_obc_own_bus.yaml").string() + " --joints 3 --mode torque");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("bus can1: fits"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 joints in torque (CST) mode + controller node 40"), std::string::npos) << r.output;
  r = run_freefloat("busload --joints 3 --controller-node 3");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--controller-node 3 is taken"), std::string::npos) << r.output;
}

}  // namespace
