// A summary-only run (RunOptions::summary_only, `freefloat run --summary-only`) against the full
// run: the paper scenario on the virtual CAN bus in both input modes, and a run with an injected
// fault (its detections), must give the same summary figure for figure, bit for bit; only the
// wall time, the real-time factor and the paths of the files the full run wrote may differ. A
// summary-only run into a directory writes summary.json and nothing else.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "ff/tools/run/runner.hpp"
#include "ff/tools/run/summary_json.hpp"
#include "robots.hpp"

namespace ff {
namespace {

using description::Mode;
namespace fs = std::filesystem;

struct Runs {
  tools::RunResult full, summary, summary_to_dir;
};

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ff-summary-only-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  return d;
}

Runs run_three(const description::Scenario& s, Mode mode, const std::string& name) {
  tools::RunOptions o;
  o.bus = tools::Bus::kVirtual;
  o.mode = mode;
  o.velocity_drive = description::VelocityDrive::kIdeal;
  Runs r;
  o.out_dir = fresh_dir(name + "-full").string();
  r.full = tools::run_scenario(s, o);
  o.out_dir.clear();
  o.summary_only = true;
  r.summary = tools::run_scenario(s, o);
  o.out_dir = fresh_dir(name + "-summary").string();
  r.summary_to_dir = tools::run_scenario(s, o);
  EXPECT_TRUE(r.full.ok) << r.full.error;
  EXPECT_TRUE(r.summary.ok) << r.summary.error;
  EXPECT_TRUE(r.summary_to_dir.ok) << r.summary_to_dir.error;
  return r;
}

// The summary without what may differ: timing and the paths of written files.
tools::RunSummary comparable(tools::RunSummary s) {
  s.wall_time = 0.0;
  s.real_time_factor = 0.0;
  s.candump.clear();
  s.events.clear();
  for (auto& b : s.buses) b.candump.clear();
  return s;
}

// Field by field (exact), then the whole JSON text (which holds every field, doubles to 17 digits).
void expect_same_summary(const tools::RunSummary& full, const tools::RunSummary& only) {
  EXPECT_EQ(full.max_position_error, only.max_position_error);
  EXPECT_EQ(full.position_error_at_tf, only.position_error_at_tf);
  EXPECT_EQ(full.position_error_at_end, only.position_error_at_end);
  EXPECT_EQ(full.max_orientation_error, only.max_orientation_error);
  EXPECT_EQ(full.base_rotation, only.base_rotation);
  EXPECT_EQ(full.max_abs_torque, only.max_abs_torque);
  EXPECT_EQ(full.max_abs_velocity, only.max_abs_velocity);
  EXPECT_EQ(full.linear_momentum_drift, only.linear_momentum_drift);
  EXPECT_EQ(full.angular_momentum_drift, only.angular_momentum_drift);
  EXPECT_EQ(full.frames, only.frames);
  EXPECT_EQ(full.outer_steps, only.outer_steps);
  EXPECT_EQ(full.measurement_missing, only.measurement_missing);
  EXPECT_EQ(full.startup_ms, only.startup_ms);
  EXPECT_EQ(full.warmup_cycles, only.warmup_cycles);
  EXPECT_EQ(full.bus_load, only.bus_load);
  EXPECT_EQ(full.max_last_tpdo_us, only.max_last_tpdo_us);
  EXPECT_EQ(full.max_last_rpdo_us, only.max_last_rpdo_us);
  EXPECT_EQ(full.can_frames, only.can_frames);
  EXPECT_EQ(full.sdo_transfers, only.sdo_transfers);
  EXPECT_EQ(full.tpdo_missing, only.tpdo_missing);
  EXPECT_EQ(full.final_mode, only.final_mode);
  EXPECT_EQ(full.telemetry_records, only.telemetry_records);
  EXPECT_EQ(full.fault_events, only.fault_events);
  ASSERT_EQ(full.detections.size(), only.detections.size());
  for (std::size_t i = 0; i < full.detections.size(); ++i) {
    EXPECT_EQ(full.detections[i].fault, only.detections[i].fault);
    EXPECT_EQ(full.detections[i].source, only.detections[i].source);
    EXPECT_EQ(full.detections[i].frame, only.detections[i].frame);
    EXPECT_EQ(full.detections[i].latency_ms, only.detections[i].latency_ms);
  }
  EXPECT_EQ(tools::summary_json(comparable(full)), tools::summary_json(comparable(only)));
}

void expect_only_summary_json(const tools::RunSummary& s, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ff-summary-only-" + std::to_string(::getpid())) / (name + "-summary");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path().filename().string());
  EXPECT_EQ(files, std::vector<std::string>{"summary.json"});
  EXPECT_TRUE(s.candump.empty());
}

void check(const description::Scenario& s, Mode mode, const std::string& name) {
  const Runs r = run_three(s, mode, name);
  EXPECT_FALSE(r.full.summary.candump.empty());  // the full run did write its candump
  expect_same_summary(r.full.summary, r.summary.summary);
  expect_same_summary(r.full.summary, r.summary_to_dir.summary);
  expect_only_summary_json(r.summary_to_dir.summary, name);
  fresh_dir(name + "-full");  // removes the full run's files
}

TEST(SummaryOnly, PaperTorqueOnTheVirtualBusSummarisesAsTheFullRun) {
  check(test::load_scenario_file("sim/scenarios/paper.yaml"), Mode::kTorque, "torque");
}

TEST(SummaryOnly, PaperVelocityOnTheVirtualBusSummarisesAsTheFullRun) {
  check(test::load_scenario_file("sim/scenarios/paper.yaml"), Mode::kVelocity, "velocity");
}

// A drive fault 1 s into a 2 s run: the detections, the mode changes and the fault events.
TEST(SummaryOnly, FaultDetectionsAreTheFullRuns) {
  description::Scenario s = test::load_scenario_file("sim/scenarios/paper.yaml");
  s.duration = 2.0;
  sim::FaultSpec f;
  f.type = sim::FaultType::kDriveFault;
  f.target = sim::FaultTarget::kJoint;
  f.joint = 1;
  f.at_s = 1.0;
  s.faults.push_back(f);
  for (const Mode mode : {Mode::kTorque, Mode::kVelocity}) {
    const std::string name = mode == Mode::kTorque ? "fault-torque" : "fault-velocity";
    const Runs r = run_three(s, mode, name);
    EXPECT_FALSE(r.full.summary.detections.empty());
    expect_same_summary(r.full.summary, r.summary.summary);
    expect_same_summary(r.full.summary, r.summary_to_dir.summary);
    expect_only_summary_json(r.summary_to_dir.summary, name);
  }
}

}  // namespace
}  // namespace ff
