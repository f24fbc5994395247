#include "runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include "description/converters.hpp"
#include "drives/bus_plant.hpp"
#include "dynamics/plant.hpp"
#include "executive/executive.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/joint_counts.hpp"
#include "model/free_floating_model.hpp"
#include "bus_run.hpp"
#include "direct_transport.hpp"
#include "joint_dispatch.hpp"
#include "fault_telemetry.hpp"
#include "progress.hpp"
#include "run_log.hpp"
#include "setup.hpp"

namespace ff::tools {
namespace {

using description::Mode;
using description::Scenario;
using description::VelocityDrive;


// The reference run: the executive on the in-process lockstep port, no bus.
template <int N>
RunResult run_direct(const Scenario& scenario, const RunOptions& options, Mode mode, VelocityDrive drive) {
  RunResult result;
  if (!scenario.faults.empty()) {
    result.error = scenario.source_file + ": faults: injected faults need a bus (the emulators inject them): run with "
                   "--bus virtual or a SocketCAN interface, not --bus direct";
    return result;
  }
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(scenario.robot, params, result.error)) return result;
  // The firmware objects are built once, before the loop, and never allocate after.
  const auto direct = std::make_unique<DirectTransport<N>>(params, controller_config<N>(scenario, mode, drive));
  if (const executive::ExecutiveStatus st = direct->init(); st != executive::ExecutiveStatus::kOk) {
    result.error = scenario.source_file + ": the executive refused the configuration: " + executive::to_string(st);
    return result;
  }
  const executive::Executive<N>& exec = direct->executive();
  const std::unique_ptr<sim::Plant> plant = make_plant(scenario, mode, drive);
  RunLog log(scenario, options, mode, drive, "direct");
  if (!log.open(*plant, result.error)) return result;
  Progress progress(options.progress, log.result().summary, scenario.duration);
  const double t1 = scenario.rates.inner_period;
  FaultTelemetry telemetry(t1, -1.0);
  if (!telemetry.open(options.out_dir, result.error)) return result;

  const auto frames = static_cast<long>(std::lround(scenario.duration / t1));
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  Eigen::VectorXd command = Eigen::VectorXd::Zero(N);
  for (long k = 0; k < frames; ++k) {
    direct->cycle(*plant, static_cast<std::uint64_t>(k) * t1_ns);
    telemetry.record<N>(exec.last_record(), exec.fault_log(), log.result().summary);
    if (k == 0) log.record(0, *plant, command);
    direct->command(command);
    plant->advance(t1, command);
    log.record(k + 1, *plant, command);
    progress.update(static_cast<double>(k + 1) * t1);
  }
  RunSummary& s = log.result().summary;
  s.frames = exec.counters().frames;
  s.outer_steps = exec.counters().outer_steps;
  s.measurement_missing = exec.counters().measurement_missing;
  s.write_failures = exec.counters().write_failures;
  telemetry.finish(exec.counters(), exec.mode(), s);
  log.finish(*plant, progress.elapsed(), result);
  return result;
}

}  // namespace

const char* to_string(Bus b) {
  switch (b) {
    case Bus::kDirect: return "direct";
    case Bus::kVirtual: return "virtual";
  }
  return "unknown";
}

std::string fault_json(const RunSummary& s, const std::string& indent) {
  char buf[1024];
  const char* in = indent.c_str();
  std::snprintf(buf, sizeof buf,
                "{\n%s  \"final_mode\": \"%s\",\n%s  \"telemetry_records\": %llu,\n"
                "%s  \"telemetry_gaps\": %llu,\n%s  \"fault_events\": %llu,\n%s  \"fault_events_lost\": %llu,\n"
                "%s  \"degraded_frame\": %lld,\n%s  \"safe_hold_frame\": %lld,\n%s  \"disabled_frame\": %lld,\n"
                "%s  \"commands_clamped\": %llu,\n%s  \"drive_requests\": %llu,\n%s  \"detections\": [",
                in, s.final_mode.c_str(), in, s.telemetry_records, in, s.telemetry_gaps, in, s.fault_events, in,
                s.fault_events_lost, in, s.degraded_frame, in, s.safe_hold_frame, in, s.disabled_frame, in,
                s.commands_clamped, in, s.drive_requests, in);
  std::string out = buf;
  for (std::size_t i = 0; i < s.detections.size(); ++i) {
    const RunSummary::Detection& d = s.detections[i];
    std::snprintf(buf, sizeof buf, "%s\n%s    {\"fault\": \"%s\", \"source\": %d, \"frame\": %lld, \"t_s\": %.6f, \"latency_ms\": %.3f}",
                  i ? "," : "", in, d.fault.c_str(), d.source, d.frame, d.time, d.latency_ms);
    out += buf;
  }
  out += s.detections.empty() ? "]\n" : "\n" + indent + "  ]\n";
  return out + indent + "}";
}

bool write_summary_json(const RunSummary& s, const std::string& path, std::string& error) {
  std::ofstream f(path);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  auto list = [](const std::vector<double>& v) {
    std::string out = "[";
    char buf[32];
    for (std::size_t i = 0; i < v.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", v[i]);
      out += buf;
    }
    return out + "]";
  };
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "{\n"
                "  \"scenario\": \"%s\",\n  \"mode\": \"%s\",\n  \"drive\": \"%s\",\n  \"bus\": \"%s\",\n  \"joints\": %d,\n"
                "  \"duration_s\": %.9g,\n  \"path_duration_s\": %.9g,\n"
                "  \"max_position_error_m\": %.9g,\n  \"position_error_at_tf_m\": %.9g,\n"
                "  \"position_error_at_end_m\": %.9g,\n  \"max_orientation_error_rad\": %.9g,\n"
                "  \"max_orientation_error_deg\": %.9g,\n  \"base_rotation_rad\": %.9g,\n  \"base_rotation_deg\": %.9g,\n",
                s.scenario.c_str(), s.mode.c_str(), s.drive.c_str(), s.bus.c_str(), s.joints, s.duration, s.path_duration,
                s.max_position_error, s.position_error_at_tf, s.position_error_at_end, s.max_orientation_error,
                s.max_orientation_error * 180.0 / M_PI, s.base_rotation, s.base_rotation * 180.0 / M_PI);
  f << buf;
  f << "  \"max_abs_torque_nm\": " << list(s.max_abs_torque) << ",\n";
  f << "  \"max_abs_joint_velocity_rad_s\": " << list(s.max_abs_velocity) << ",\n";
  std::snprintf(buf, sizeof buf,
                "  \"linear_momentum_drift_ns\": %.9g,\n  \"angular_momentum_drift_nms\": %.9g,\n"
                "  \"wall_time_s\": %.6g,\n  \"real_time_factor\": %.6g,\n"
                "  \"frames\": %llu,\n  \"outer_steps\": %llu,\n  \"measurement_missing\": %llu,\n"
                "  \"write_failures\": %llu,\n",
                s.linear_momentum_drift, s.angular_momentum_drift, s.wall_time, s.real_time_factor, s.frames,
                s.outer_steps, s.measurement_missing, s.write_failures);
  f << buf;
  f << "  \"fault_protection\": " << fault_json(s, "  ") << "\n}\n";
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

RunResult run_scenario(const Scenario& scenario, const RunOptions& options) {
  const Mode mode = options.mode.value_or(scenario.mode);
  const VelocityDrive drive = options.velocity_drive.value_or(scenario.drives.velocity_drive);
  RunResult r;
  const bool built = with_joint_count(scenario.robot.joints.size(), [&](auto n) {
    r = options.bus == Bus::kDirect ? run_direct<n()>(scenario, options, mode, drive)
                                    : run_virtual_bus<n()>(scenario, options, mode, drive);
  });
  if (!built)
    r.error = scenario.robot.source_file + ": robot '" + scenario.robot.name + "' has " +
              std::to_string(scenario.robot.joints.size()) + " joints; " + supported_joint_counts();
  return r;
}

}  // namespace ff::tools
