// The fault matrix: every fault the simulator can inject, in torque and in velocity input,
// on the in-process virtual CAN bus (CANopen master ↔ CiA 402 drive and navigation emulators), in
// the paper scenario while the arm is moving. Each case asserts that the fault is detected within
// its stated bound, that the reaction is the stated one (the safe state is reached and the joints
// come to rest, or, for the faults that only degrade, control goes on), that the run neither
// crashes nor hangs, and that the telemetry's sequence numbers have no gap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ff/tools/run/runner.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "ff/tools/run/summary_json.hpp"
#include "robots.hpp"

namespace ff {
namespace {

using description::Mode;
using sim::FaultSpec;
using sim::FaultTarget;
using sim::FaultType;

constexpr double kFaultAt = 2.0;     // s after frame 0: the arm is well into its path
constexpr double kDuration = 3.5;    // s simulated per case

enum class Expect { kSafeState, kDegraded, kNominal };

struct Case {
  std::string name;
  FaultSpec spec;
  std::string fault;   // the fault that must be detected first ("" for kNominal)
  double bound_ms;     // detection bound from the fault's start (< 0: not timed, see `edit`)
  Expect expect;
  // Instead of an injected fault: a change to the scenario that the run runs into (a limit).
  std::function<void(description::Scenario&)> edit = nullptr;
  // In velocity input, if different: the fault and the reaction.
  std::string velocity_fault = "";
  Expect velocity_expect = Expect::kSafeState;
};

FaultSpec spec(FaultType type, FaultTarget target, int joint = 0) {
  FaultSpec f;
  f.type = type;
  f.target = target;
  f.joint = joint;
  f.at_s = kFaultAt;
  return f;
}

std::vector<Case> cases() {
  std::vector<Case> c;
  FaultSpec f = spec(FaultType::kDropFrames, FaultTarget::kJoint, 1);
  f.burst = 6;
  c.push_back({"drop_burst", f, "tpdo_missing", 1.0, Expect::kSafeState});
  f = spec(FaultType::kDropFrames, FaultTarget::kJoint, 0);
  f.rate = 0.6;
  f.duration_s = 0.5;
  c.push_back({"drop_rate", f, "tpdo_missing", 20.0, Expect::kSafeState});
  f = spec(FaultType::kDelayFrames, FaultTarget::kJoint, 2);
  f.delay_cycles = 3;
  c.push_back({"delay", f, "tpdo_missing", 1.0, Expect::kSafeState});
  f = spec(FaultType::kReorderFrames, FaultTarget::kJoint, 1);
  c.push_back({"reorder", f, "", 0.0, Expect::kNominal});
  f = spec(FaultType::kCorruptPayload, FaultTarget::kJoint, 0);
  f.rate = 1.0;
  f.mask = 0x40;
  c.push_back({"corrupt", f, "", 12.0, Expect::kSafeState});
  f = spec(FaultType::kStuckEncoder, FaultTarget::kJoint, 0);
  c.push_back({"stuck_encoder", f, "encoder_mismatch", 60.0, Expect::kSafeState});
  f = spec(FaultType::kDriveFault, FaultTarget::kJoint, 1);
  c.push_back({"drive_fault", f, "emcy", 1.0, Expect::kSafeState});
  f = spec(FaultType::kLeaveOperation, FaultTarget::kJoint, 2);
  c.push_back({"leave_operation", f, "left_operation", 1.0, Expect::kSafeState});
  f = spec(FaultType::kNodeDeath, FaultTarget::kJoint, 0);
  c.push_back({"node_death", f, "tpdo_missing", 1.0, Expect::kSafeState});
  f = spec(FaultType::kBabblingNode, FaultTarget::kJoint, 2);
  f.frames_per_cycle = 12;
  c.push_back({"babbling_node", f, "tpdo_missing", 2.0, Expect::kSafeState});
  f = spec(FaultType::kNavDropout, FaultTarget::kNavigation);
  c.push_back({"nav_dropout", f, "navigation_stale", 36.0, Expect::kSafeState});
  f = spec(FaultType::kNavNan, FaultTarget::kNavigation);
  c.push_back({"nav_nan", f, "invalid_measurement", 11.0, Expect::kSafeState});
  f = spec(FaultType::kBusErrorWarning, FaultTarget::kFirmware);
  c.push_back({"bus_error_warning", f, "bus_error_warning", 1.0, Expect::kDegraded});
  f = spec(FaultType::kBusErrorPassive, FaultTarget::kFirmware);
  c.push_back({"bus_error_passive", f, "bus_error_passive", 1.0, Expect::kDegraded});
  f = spec(FaultType::kBusOff, FaultTarget::kFirmware);
  c.push_back({"bus_off", f, "bus_off", 1.0, Expect::kSafeState});
  f = spec(FaultType::kTxTimeout, FaultTarget::kFirmware);
  c.push_back({"tx_timeout", f, "tx_timeout", 1.0, Expect::kSafeState});
  // Limits: the run itself crosses them (no injection; the first sample beyond is caught in its
  // own frame, see FaultMonitor's unit tests; here: the reaction).
  c.push_back({"position_limit", FaultSpec{}, "position_limit", -1.0, Expect::kSafeState,
               [](description::Scenario& s) {
                 s.robot.joints[1].position_lower = s.initial.q[1] - 0.05;
                 s.robot.joints[1].position_upper = s.initial.q[1] + 0.05;
               }});
  // In torque input the joint runs past its velocity limit: safe hold. In velocity input the limit
  // is also the command's: the command is clamped to it and flagged, and the joint never exceeds it.
  c.push_back({"velocity_limit", FaultSpec{}, "velocity_limit", -1.0, Expect::kSafeState,
               [](description::Scenario& s) { s.robot.joints[0].velocity_limit = 0.1; }, "command_saturated",
               Expect::kDegraded});
  return c;
}


struct Outcome {
  tools::RunResult result;
  double end_speed = 0.0;  // max |q̇| over the joints at the end of the run (the plant's truth)
};

Outcome run_case(const Case& c, Mode mode) {
  description::Scenario s = test::load_scenario_file("sim/scenarios/paper.yaml");
  s.duration = kDuration;
  if (c.edit) {
    c.edit(s);
  } else {
    s.faults = {c.spec};
  }
  tools::RunOptions o;
  o.bus = tools::Bus::kVirtual;
  o.mode = mode;
  o.keep_series = true;
  Outcome out{tools::run_scenario(s, o), 0.0};
  if (!out.result.dq.empty())
    for (double v : out.result.dq.back()) out.end_speed = std::max(out.end_speed, std::abs(v));
  return out;
}

const tools::RunSummary::Detection* detection(const tools::RunSummary& s, const std::string& fault) {
  for (const auto& d : s.detections)
    if (d.fault == fault) return &d;
  return nullptr;
}

class FaultMatrix : public ::testing::TestWithParam<std::tuple<int, Mode>> {};

TEST_P(FaultMatrix, DetectedWithinBoundAndSafe) {
  const auto [index, mode] = GetParam();
  Case c = cases()[static_cast<std::size_t>(index)];
  if (mode == Mode::kVelocity && !c.velocity_fault.empty()) {
    c.fault = c.velocity_fault;
    c.expect = c.velocity_expect;
  }
  const Outcome o = run_case(c, mode);
  const tools::RunResult& r = o.result;
  ASSERT_TRUE(r.ok) << r.error;
  const tools::RunSummary& s = r.summary;
  const double run_frames = std::round(kDuration / 0.001);
  // Neither crashed nor hung: every frame ran, every frame has its record, without a gap.
  EXPECT_EQ(s.frames, static_cast<unsigned long long>(run_frames));
  EXPECT_EQ(s.telemetry_records, s.frames);
  EXPECT_EQ(s.telemetry_gaps, 0u);
  EXPECT_EQ(s.fault_events_lost, 0u);
  // Nothing before the fault.
  if (!c.edit) {
    for (const auto& d : s.detections) {
      EXPECT_GE(d.time, kFaultAt) << d.fault << " before the fault was injected";
    }
  }
  // The fault-protection JSON (freefloat-fw's fault_summary.json, summary.json's
  // "fault_protection") says what the summary says.
  const nlohmann::json fj = nlohmann::json::parse(tools::fault_summary_json(s), nullptr, false);
  ASSERT_TRUE(fj.is_object());
  EXPECT_EQ(fj.value("final_mode", ""), s.final_mode);
  EXPECT_EQ(fj.value("telemetry_records", 0ull), s.telemetry_records);
  EXPECT_EQ(fj.value("safe_hold_frame", -2LL), s.safe_hold_frame);
  ASSERT_EQ(fj.value("detections", nlohmann::json::array()).size(), s.detections.size());
  for (std::size_t i = 0; i < s.detections.size(); ++i) {
    const nlohmann::json& d = fj["detections"][i];
    EXPECT_EQ(d.value("fault", ""), s.detections[i].fault);
    EXPECT_EQ(d.value("source", -2), s.detections[i].source);
    EXPECT_EQ(d.value("frame", -2LL), s.detections[i].frame);
    EXPECT_EQ(d.value("t_s", -1.0), s.detections[i].time);
    EXPECT_EQ(d.value("latency_ms", -2.0), s.detections[i].latency_ms);
  }
  // How the run ended (summary.json's and fault_summary.json's "outcome"): a run with an injected
  // fault reports it and succeeds (exit 0); one whose protection stopped an edited scenario with
  // nothing injected does not (exit 3).
  EXPECT_EQ(s.faults_injected, !c.edit);
  const nlohmann::json& oj = fj["outcome"];
  ASSERT_TRUE(oj.is_object());
  EXPECT_EQ(oj.value("final_mode", ""), s.final_mode);
  const bool stopped = s.final_mode == "safe_hold" || s.final_mode == "disabled";
  EXPECT_EQ(oj.value("exit_code", -1), stopped && c.edit ? tools::kExitEndedInProtection : tools::kExitOk);
  if (!s.detections.empty()) {
    ASSERT_TRUE(oj["first_fault"].is_object());
    EXPECT_EQ(oj["first_fault"].value("fault", ""), s.detections.front().fault);
    EXPECT_EQ(oj["first_fault"].value("frame", -2LL), s.detections.front().frame);
    EXPECT_EQ(oj["first_fault"].value("bus", ""), "can0 (virtual)");
  } else {
    EXPECT_TRUE(oj["first_fault"].is_null());
  }
  std::string seen;
  for (const auto& d : s.detections) seen += d.fault + "@" + std::to_string(d.latency_ms) + "ms ";
  std::printf("[ fault    ] %-18s %-8s detected: %s| mode %s, end |dq| %.2e rad/s\n", c.name.c_str(),
              mode == Mode::kTorque ? "torque" : "velocity", seen.c_str(), s.final_mode.c_str(), o.end_speed);

  if (c.expect == Expect::kNominal) {
    EXPECT_TRUE(s.detections.empty()) << seen;
    EXPECT_EQ(s.final_mode, "nominal");
    return;
  }
  ASSERT_FALSE(s.detections.empty()) << "no fault detected";
  const tools::RunSummary::Detection* d = c.fault.empty() ? &s.detections.front() : detection(s, c.fault);
  ASSERT_NE(d, nullptr) << c.fault << " not detected; seen: " << seen;
  if (c.bound_ms >= 0.0) {
    EXPECT_LE(d->latency_ms, c.bound_ms + 1e-6) << d->fault;
    EXPECT_GE(d->latency_ms, -1e-6);
  }
  if (c.expect == Expect::kDegraded) {
    EXPECT_EQ(s.final_mode, "degraded");
    EXPECT_LT(s.safe_hold_frame, 0);
    // Control went on: the tracking error stays what it is in the nominal run (max 15.5 mm), or,
    // with a clamped command, bounded.
    EXPECT_LT(s.max_position_error, c.edit ? 0.5 : 0.016);
    return;
  }
  // The safe state: safe hold, then the drives disabled, the joints at rest.
  EXPECT_GE(s.safe_hold_frame, 0);
  if (!c.edit) {
    EXPECT_LE(static_cast<double>(s.safe_hold_frame) * 1e-3 - kFaultAt, 0.1) << "safe hold late";
  }
  EXPECT_EQ(s.final_mode, "disabled");
  EXPECT_LT(o.end_speed, 1e-3);
}

std::string name(const ::testing::TestParamInfo<FaultMatrix::ParamType>& info) {
  return cases()[static_cast<std::size_t>(std::get<0>(info.param))].name +
         (std::get<1>(info.param) == Mode::kTorque ? "_torque" : "_velocity");
}

INSTANTIATE_TEST_SUITE_P(AllFaults, FaultMatrix,
                         ::testing::Combine(::testing::Range(0, static_cast<int>(cases().size())),
                                            ::testing::Values(Mode::kTorque, Mode::kVelocity)),
                         name);

// The nominal run over the bus raises nothing: no false alarm from any detector.
TEST(FaultMatrixBaseline, NominalRunHasNoFault) {
  for (const Mode mode : {Mode::kTorque, Mode::kVelocity}) {
    description::Scenario s = test::load_scenario_file("sim/scenarios/paper.yaml");
    tools::RunOptions o;
    o.bus = tools::Bus::kVirtual;
    o.mode = mode;
    const tools::RunResult r = tools::run_scenario(s, o);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.summary.detections.empty()) << r.summary.detections.front().fault;
    EXPECT_EQ(r.summary.final_mode, "nominal");
    EXPECT_EQ(r.summary.telemetry_gaps, 0u);
  }
}

}  // namespace
}  // namespace ff
