// A representative subset of the fault matrix (tests/integration/fault_matrix_test.cpp) over vcan0:
// the firmware and the simulator as two processes in lockstep, the faults injected by the emulators
// in freefloat-sim from the scenario's `faults:` section. Each case asserts what the in-process
// matrix asserts: detected within its bound, the safe state reached (drives disabled), no gap in
// the firmware's telemetry, and the joints at rest at the end of the simulator's log.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "vcan_support.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using ff::vcan_test::slurp;

int run(const std::string& args, std::string& output) {
  return ff::vcan_test::run_program(FF_FREEFLOAT_EXE, args, output);
}

// The paper scenario, 2.6 s, with one fault at 2 s (the heartbeat loss comes at ~2.25 s).
fs::path write_scenario(const fs::path& dir, const std::string& fault_yaml) {
  std::istringstream paper(slurp(fs::path(FF_SOURCE_DIR) / "sim/scenarios/paper.yaml"));
  std::string text, line;
  while (std::getline(paper, line)) {
    if (line.rfind("robot:", 0) == 0) line = "robot: " + (fs::path(FF_SOURCE_DIR) / "sim/robots/paper_planar.urdf").string();
    if (line.rfind("duration:", 0) == 0) line = "duration: 2.6";
    text += line + "\n";
  }
  text += "faults:\n" + fault_yaml;
  fs::create_directories(dir);
  const fs::path p = dir / "scenario.yaml";
  std::ofstream(p) << text;
  return p;
}

struct VcanCase {
  std::string name, mode, fault_yaml, expected_fault;
  double bound_ms;
};

void run_case(const VcanCase& c) {
  const fs::path out = fs::path(FF_VCAN_OUTPUT) / ("fault_" + c.name + "_" + c.mode);
  fs::remove_all(out);
  const fs::path yaml = write_scenario(out / "in", c.fault_yaml);
  std::string text;
  ASSERT_EQ(run("run " + yaml.string() + " --mode " + c.mode + " --bus vcan0 --out " + (out / "run").string(), text), 0)
      << text;
  const std::string text_json = slurp(out / "run/fault_summary.json");
  ASSERT_FALSE(text_json.empty()) << "no fault_summary.json; output:\n" << text;
  std::printf("[ vcan fault ] %s %s: %s\n", c.name.c_str(), c.mode.c_str(), text_json.c_str());
  const nlohmann::json json = nlohmann::json::parse(text_json, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(json.is_object()) << "fault_summary.json is not a JSON object:\n" << text_json;
  EXPECT_EQ(json.value("final_mode", ""), "disabled");
  EXPECT_EQ(json.value("telemetry_records", -1LL), 2600);
  EXPECT_EQ(json.value("telemetry_gaps", -1LL), 0);
  EXPECT_EQ(json.value("fault_events_lost", -1LL), 0);
  ASSERT_TRUE(json.contains("detections") && json["detections"].is_array()) << text_json;
  // Nothing before the fault (frame 2000): every detection's frame is at or after it.
  const nlohmann::json* detected = nullptr;
  for (const nlohmann::json& d : json["detections"]) {
    EXPECT_GE(d.value("frame", -1LL), 2000) << "a fault detected before it was injected: " << d.dump();
    if (detected == nullptr && d.value("fault", "") == c.expected_fault) detected = &d;
  }
  ASSERT_NE(detected, nullptr) << c.expected_fault << " not detected";
  const double latency = detected->value("latency_ms", -1.0);
  EXPECT_GE(latency, 0.0);
  EXPECT_LE(latency, c.bound_ms);
  // summary.json (the simulator's) carries the firmware's fault protection and outcome, merged in by
  // the launcher: the run ended disabled, with the fault injected, so it exited 0.
  const nlohmann::json summary = nlohmann::json::parse(slurp(out / "run/summary.json"), nullptr, false);
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["fault_protection"].value("final_mode", ""), "disabled");
  const nlohmann::json& outcome = summary["outcome"];
  ASSERT_TRUE(outcome.is_object()) << summary.dump();
  EXPECT_EQ(outcome.value("final_mode", ""), "disabled");
  EXPECT_EQ(outcome.value("faults_injected", false), true);
  EXPECT_EQ(outcome.value("exit_code", -1), 0);
  EXPECT_EQ(outcome["first_fault"].value("bus", ""), "vcan0");
  EXPECT_NE(text.find("ended disabled"), std::string::npos) << text;
  // The telemetry: one row per frame, sequence numbers 0, 1, 2, ... without a gap.
  std::istringstream rows(slurp(out / "run/telemetry.csv"));
  std::string row;
  std::getline(rows, row);  // header
  long expected = 0;
  while (std::getline(rows, row)) {
    ASSERT_EQ(std::stol(row.substr(0, row.find(','))), expected) << "telemetry gap";
    ++expected;
  }
  EXPECT_EQ(expected, 2600);
  // The simulator's truth at the end: every joint at rest (log.csv: t, ..., dq1..dqN somewhere in
  // the header; read the columns by name).
  std::istringstream log(slurp(out / "run/log.csv"));
  std::string header, last;
  std::getline(log, header);
  while (std::getline(log, row))
    if (!row.empty()) last = row;
  std::vector<std::string> names, values;
  for (std::istringstream h(header); std::getline(h, row, ',');) names.push_back(row);
  for (std::istringstream v(last); std::getline(v, row, ',');) values.push_back(row);
  int checked = 0;
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) {
    if (names[i].rfind("dq", 0) != 0) continue;
    EXPECT_LT(std::abs(std::stod(values[i])), 1e-3) << names[i];
    ++checked;
  }
  EXPECT_EQ(checked, 3) << header;
}

TEST(FaultsOverVcan, DriveFaultWithEmcyTorque) {
  run_case({"drive_fault", "torque", "  - {type: drive_fault, node: joint2, at: 2.0}\n", "emcy", 1.0});
}
TEST(FaultsOverVcan, DriveFaultWithEmcyVelocity) {
  run_case({"drive_fault", "velocity", "  - {type: drive_fault, node: joint2, at: 2.0}\n", "emcy", 1.0});
}
TEST(FaultsOverVcan, NodeDeathVelocity) {
  run_case({"node_death", "velocity", "  - {type: node_death, node: joint1, at: 2.0}\n", "tpdo_missing", 1.0});
}
TEST(FaultsOverVcan, NavigationNanTorque) {
  run_case({"nav_nan", "torque", "  - {type: nav_nan, node: navigation, at: 2.0}\n", "invalid_measurement", 11.0});
}

}  // namespace
