#include "ff/tools/run/runner.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/run/bus_run.hpp"
#include "ff/tools/run/direct_transport.hpp"
#include "ff/tools/run/fault_telemetry.hpp"
#include "ff/tools/run/joint_dispatch.hpp"
#include "ff/tools/run/progress.hpp"
#include "ff/tools/run/run_log.hpp"
#include "ff/tools/run/setup.hpp"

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
  if (const std::string refused = direct_run_refusal(scenario); !refused.empty()) {
    result.error = scenario.source_file + ": " + refused;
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
  const std::vector<app::TimedCommand> timeline = command_timeline(scenario);
  direct->controller().set_timeline(timeline);
  const executive::Executive<N>& exec = direct->executive();
  const std::unique_ptr<sim::Plant> plant = make_plant(scenario, mode, drive);
  RunLog log(scenario, options, mode, drive, "direct");
  if (!log.open(*plant, result.error)) return result;
  Progress progress(options.progress, log.result().summary, scenario.duration);
  const double t1 = scenario.rates.inner_period;
  FaultTelemetry telemetry(t1, -1.0);
  if (!telemetry.open(options.summary_only ? std::string() : options.out_dir, result.error)) return result;

  const auto frames = static_cast<long>(std::lround(scenario.duration / t1));
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  Eigen::VectorXd command = Eigen::VectorXd::Zero(N);
  for (long k = 0; k < frames; ++k) {
    direct->cycle(*plant, static_cast<std::uint64_t>(k) * t1_ns);
    telemetry.record<N>(direct->controller(), log.result().summary);
    if (!scenario.commands.empty()) log.follow_commands(direct->controller().command_log(), *plant);
    if (k == 0) log.record(0, *plant, command);
    direct->command(command);
    plant->advance(t1, command);
    log.record(k + 1, *plant, command);
    progress.update(static_cast<double>(k + 1) * t1);
  }
  RunSummary& s = log.result().summary;
  record_executive_counters(exec.counters(), s);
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

RunResult run_scenario(const Scenario& scenario, const RunOptions& options) {
  const Mode mode = options.mode.value_or(scenario.mode);
  const VelocityDrive drive = options.velocity_drive.value_or(scenario.drives.velocity_drive);
  RunResult r;
  if (!description::check_plant_robot(scenario, r.error)) return r;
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
