// freefloat-fw: the firmware process, the controller application on a CAN bus.
//   freefloat-fw --config FILE --bus IFNAME --duration S [--candump FILE] [--telemetry DIR]
//                [--realtime [--priority P] [--cpu C] [--out DIR]] [--timeout S]
//       from a stored configuration (`freefloat config` writes it), as a flight computer has it;
//       the only form of a build without the scenario loaders (FF_FW_SCENARIOS=0: the cross builds)
//   freefloat-fw SCENARIO --mode torque|velocity --bus IFNAME [the options above]
//       from a scenario file
//   freefloat-fw SCENARIO [--mode ...] [--drive ...] --bus direct --realtime [--priority P] [--cpu C]
//                [--duration S] [--slip-limit K] [--plant thread|inline] [--plant-cpu C]
//                [--plant-wait-us US] [--plant-poll-us US] [--plant-priority P] [--out DIR]
//       against the in-process simulator without a bus (rt_direct.hpp)
// Exit codes: 0 ok, 1 the run failed, 2 bad input.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ff/firmware/app/stored_config.hpp"
#include "ff/tools/run/fw_process.hpp"
#include "ff/tools/run/joint_dispatch.hpp"

#ifndef FF_FW_SCENARIOS
#define FF_FW_SCENARIOS 1
#endif
#if FF_FW_SCENARIOS
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/can_process.hpp"
#include "ff/tools/run/rt_direct.hpp"
#endif

namespace {

using ff::tools::kExitBadInput;

// The run from a stored configuration: its header names N and the input mode.
int run_from_config(const std::string& path, ff::tools::FirmwareRunOptions o) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    std::fprintf(stderr, "freefloat-fw: error: %s: cannot be read\n", path.c_str());
    return kExitBadInput;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ff::app::MemorySource source(bytes.data(), bytes.size());
  ff::app::Reader in(source);
  ff::app::StoredConfigHeader h;
  if (!ff::app::read_config_header(in, h)) {
    std::fprintf(stderr, "freefloat-fw: error: %s: not a stored configuration of version %u (write it with "
                         "`freefloat config`)\n", path.c_str(), static_cast<unsigned>(ff::app::kConfigVersion));
    return kExitBadInput;
  }
  int code = kExitBadInput;
  const bool built = ff::tools::with_joint_count(h.joints, [&](auto n) {
    constexpr int N = decltype(n)::value;
    auto config = std::make_unique<ff::app::ControllerConfig<N>>();
    auto params = std::make_unique<ff::model::ModelParams<N>>();
    const char* error = nullptr;
    if (!ff::app::read_config<N>(in, h, *config, *params, error)) {
      std::fprintf(stderr, "freefloat-fw: error: %s: %s\n", path.c_str(), error);
      return;
    }
    o.label = path;
    code = ff::tools::run_firmware_can<N>(*params, *config, o);
  });
  if (!built)
    std::fprintf(stderr, "freefloat-fw: error: %s: %u joints; %s\n", path.c_str(), static_cast<unsigned>(h.joints),
                 ff::tools::supported_joint_counts().c_str());
  return code;
}

// Everything the command line sets.
struct CommandLine {
  std::string config_path, fw_out;
  ff::tools::FirmwareRunOptions o;
  double duration = 0.0;
#if FF_FW_SCENARIOS
  std::string scenario_path, mode = "torque", drive = "ideal", bus_file;
  ff::tools::DirectRtOptions d;
  std::string plant = "thread";
  int plant_cpu = -1;
  double plant_wait_us = 0.0, plant_poll_us = 100.0;
  int plant_priority = 0;
#endif
};

// The options of every build: the source of the configuration, the bus, the outputs, real time.
void add_run_options(CLI::App& app, CommandLine& c) {
  ff::tools::FirmwareRunOptions& o = c.o;
  app.add_option("--config", c.config_path, "stored configuration (written by `freefloat config`)");
  app.add_option("--bus", o.interface_name, "SocketCAN interface (vcan0, can0, ...), one per bus of the layout "
                                            "comma-separated (vcan0,vcan1,vcan2)"
#if FF_FW_SCENARIOS
                                            ", or direct: the in-process simulator"
#endif
                 )->required();
  app.add_option("--duration", c.duration, "seconds of the run (default: the scenario's duration)")->check(CLI::PositiveNumber);
  app.add_option("--candump", o.candump, "write every frame sent and received to FILE (candump -L format)");
  app.add_option("--telemetry", o.telemetry_dir, "write the executive's telemetry.csv, events.csv and "
                                                 "fault_summary.json (fault protection) to DIR");
  app.add_flag("--realtime", o.realtime, "SYNC at absolute 1 ms deadlines instead of lockstep");
  app.add_option("--priority", o.priority, "--realtime: SCHED_FIFO priority (default 80; 0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", o.cpu, "--realtime: pin the loop to this CPU (-1: no affinity)");
  app.add_option("--out", c.fw_out, "--realtime: output directory for the timing summary.json");
  app.add_option("--timeout", o.timeout_s, "seconds without a frame before giving up")->check(CLI::Range(1, 3600));
}

// The checks that take more than one option; kExitOk if the command line is consistent.
int check_command_line(const CLI::App& app, CommandLine& c) {
  if (!c.o.realtime && app.count("--out")) {
    std::fprintf(stderr, "freefloat-fw: error: --out: the lockstep firmware writes no timing summary (add --realtime)\n");
    return kExitBadInput;
  }
  c.o.timing_dir = c.fw_out;
#if FF_FW_SCENARIOS
  if (c.scenario_path.empty() == c.config_path.empty()) {
    std::fprintf(stderr, "freefloat-fw: error: give a scenario file or --config FILE (one of them)\n");
    return kExitBadInput;
  }
#else
  if (c.config_path.empty()) {
    std::fprintf(stderr, "freefloat-fw: error: --config FILE is required (this build has no scenario loader)\n");
    return kExitBadInput;
  }
#endif
  return ff::tools::kExitOk;
}

// A run from --config: a SocketCAN bus and a run length are needed.
int run_stored(CommandLine& c) {
  if (c.duration <= 0.0) {
    std::fprintf(stderr, "freefloat-fw: error: --config needs --duration S (a stored configuration has no run length)\n");
    return kExitBadInput;
  }
  if (c.o.interface_name == "direct") {
    std::fprintf(stderr, "freefloat-fw: error: --bus direct needs a scenario (its simulator), not --config\n");
    return kExitBadInput;
  }
  c.o.duration_s = c.duration;
  return run_from_config(c.config_path, c.o);
}

#if FF_FW_SCENARIOS
// The scenario, the input mode and drive, and --bus direct's plant thread.
void add_scenario_options(CLI::App& app, CommandLine& c) {
  app.add_option("scenario", c.scenario_path, "scenario YAML file (instead of --config)");
  app.add_option("--bus-file", c.bus_file, "a bus layout replacing the scenario's (sim/buses/*.yaml)");
  app.add_option("--mode", c.mode, "input mode")->check(CLI::IsMember({"torque", "velocity"}));
  app.add_option("--drive", c.drive, "velocity drive model (--bus direct)")->check(CLI::IsMember({"ideal", "pi"}));
  app.add_option("--slip-limit", c.d.rt.max_consecutive_slips, "--bus direct: fault after this many slips in a row (0: no limit)");
  app.add_option("--plant-priority", c.plant_priority, "--bus direct: the plant thread's SCHED_FIFO priority "
                                                       "(default 0: SCHED_OTHER)")->check(CLI::Range(0, 99));
  app.add_option("--plant", c.plant, "--bus direct: the plant on its own thread (default) or inline on the loop's")
      ->check(CLI::IsMember({"thread", "inline"}));
  app.add_option("--plant-cpu", c.plant_cpu, "--bus direct: pin the plant thread to this CPU, -1: no affinity (default: "
                                             "the other CPU than --cpu when that is given, else none)");
  app.add_option("--plant-wait-us", c.plant_wait_us, "--bus direct: wait at most this long for the frame's measurement "
                                                     "(default 0: take the newest, count it stale)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--plant-poll-us", c.plant_poll_us, "--bus direct: the plant thread polls for commands this often "
                                                     "(default 100; 0: a futex doorbell rung by the loop)")
      ->check(CLI::Range(0.0, 1e5));
  app.add_option("--ground", c.d.loop.ground_link.send_to, "--bus direct: the ground link: telemetry and events over "
                                                           "UDP to HOST:PORT (docs/ground-link.md)");
  app.add_option("--ground-listen", c.d.loop.ground_link.listen, "--ground: take commands on HOST:PORT "
                                                                 "(default 127.0.0.1:0, any port, printed)");
  app.add_option("--ground-device", c.d.loop.ground_link.device, "--ground: bind the link to this interface");
  app.add_option("--telemetry-rate", c.d.loop.ground_link.telemetry_rate_hz,
                 "--ground: telemetry datagrams per second (default 50; 1000: every frame)")
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--inject-invalid-at", c.d.loop.invalid_measurement_at_s,
                 "--bus direct: one invalid measurement (joint 1's velocity NaN) at this time, s (a degraded run "
                 "to acknowledge)")
      ->check(CLI::Range(0.0, 1e6));
}

// --bus direct: the real-time loop against the in-process simulator.
int run_direct(const CLI::App& app, CommandLine& c, const ff::description::Scenario& scenario, ff::description::Mode m,
               ff::description::VelocityDrive dr) {
  if (!c.o.realtime) {
    std::fprintf(stderr, "freefloat-fw: error: --bus direct runs in real time only: add --realtime (the lockstep run is "
                         "`freefloat run SCENARIO --bus direct`)\n");
    return kExitBadInput;
  }
  ff::tools::DirectRtOptions& d = c.d;
  d.mode = app.count("--mode") ? m : scenario.mode;
  d.drive = app.count("--drive") ? dr : scenario.drives.velocity_drive;
  d.out_dir = c.fw_out;
  d.rt.priority = c.o.priority;
  d.rt.cpu = c.o.cpu;
  d.duration_s = c.duration;
  d.loop.plant = c.plant == "inline" ? ff::tools::PlantPlacement::kInline : ff::tools::PlantPlacement::kThread;
  d.loop.link.cpu = c.plant_cpu;
  d.plant_cpu_auto = app.count("--plant-cpu") == 0;
  d.loop.link.max_wait_ns = static_cast<std::uint64_t>(c.plant_wait_us * 1e3);
  d.loop.link.poll_ns = static_cast<std::uint64_t>(c.plant_poll_us * 1e3);
  d.loop.link.priority = c.plant_priority;
  d.loop.ground = app.count("--ground") > 0;
  if (!d.loop.ground && (app.count("--ground-listen") || app.count("--ground-device") || app.count("--telemetry-rate"))) {
    std::fprintf(stderr, "freefloat-fw: error: --ground-listen, --ground-device and --telemetry-rate need --ground\n");
    return kExitBadInput;
  }
  return ff::tools::run_firmware_direct_realtime(scenario, d);
}

// A run from a scenario file: on a SocketCAN bus, or --bus direct.
int run_from_scenario(const CLI::App& app, CommandLine& c) {
  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(c.scenario_path, scenario, error) ||
      (!c.bus_file.empty() && !ff::description::apply_bus_file(scenario, c.bus_file, error))) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  const auto m = c.mode == "velocity" ? ff::description::Mode::kVelocity : ff::description::Mode::kTorque;
  const auto dr = c.drive == "pi" ? ff::description::VelocityDrive::kPi : ff::description::VelocityDrive::kIdeal;
  if (c.o.interface_name == "direct") return run_direct(app, c, scenario, m, dr);
  c.o.duration_s = c.duration;
  return ff::tools::run_firmware_process(scenario, m, dr, c.o);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"freefloat-fw: the firmware (the controller application: CANopen master + executive) on SocketCAN"};
  CommandLine c;
  add_run_options(app, c);
#if FF_FW_SCENARIOS
  add_scenario_options(app, c);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitBadInput;
  }
  if (const int code = check_command_line(app, c); code != ff::tools::kExitOk) return code;
#if FF_FW_SCENARIOS
  if (c.config_path.empty()) return run_from_scenario(app, c);
#endif
  return run_stored(c);
}
