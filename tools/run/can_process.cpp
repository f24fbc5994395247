// The scenario side of the two-process CAN run: freefloat-fw from a scenario file, and the
// launcher behind `freefloat run --bus IFNAME`. Host code.
#include "ff/tools/run/can_process.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "ff/tools/description/converters.hpp"
#include "ff/tools/run/fw_process.hpp"
#include "ff/tools/run/joint_dispatch.hpp"
#include "ff/tools/run/summary_json.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

template <int N>
int firmware_from_scenario(const description::Scenario& scenario, description::Mode mode, description::VelocityDrive drive,
                           FirmwareRunOptions f) {
  model::ModelParams<N> params;
  std::string error;
  if (!description::to_model_params<N>(scenario.robot, params, error)) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  f.label = scenario.name;
  if (f.duration_s <= 0.0) f.duration_s = scenario.duration;
  f.faults_injected = !scenario.faults.empty();
  f.first_fault_s = first_fault_start_s(scenario.faults);
  f.timeline = command_timeline(scenario);
  return run_firmware_can<N>(params, controller_config<N>(scenario, mode, drive), f);
}

int run_firmware_process(const description::Scenario& scenario, description::Mode mode, description::VelocityDrive drive,
                         const FirmwareRunOptions& options) {
  int code = kExitBadInput;
  if (!with_joint_count(scenario.robot.joints.size(),
                        [&](auto n) { code = firmware_from_scenario<n()>(scenario, mode, drive, options); })) {
    std::fprintf(stderr, "freefloat-fw: error: %s: %zu joints; %s\n", scenario.robot.source_file.c_str(),
                 scenario.robot.joints.size(), supported_joint_counts().c_str());
  }
  return code;
}

bool socketcan_interfaces(const description::BusLayout& layout, const std::string& bus, std::string& out,
                          std::string& error) {
  if (bus == "socketcan") {
    out.clear();
    for (const description::BusSpec& b : layout.buses) {
      if (b.interface == "virtual") {
        error = layout.source + ": bus " + b.name + " has interface 'virtual': --bus socketcan needs a SocketCAN name for every bus";
        return false;
      }
      out += (out.empty() ? "" : ",") + b.interface;
    }
    return true;
  }
  const std::size_t given = split_interfaces(bus).size();
  if (given != layout.buses.size()) {
    error = "--bus " + bus + ": " + std::to_string(given) + " interface(s) for the " + std::to_string(layout.buses.size()) +
            " bus(es) of " + layout.source + " (give one per bus, comma-separated, or --bus socketcan)";
    return false;
  }
  out = bus;
  return true;
}

namespace {

// Waits for both processes of a run: a firmware that failed (other than by ending in protection)
// stops the simulator; when both finished, the firmware's fault summary goes into summary.json.
int wait_for_run(pid_t fw, pid_t sim, const std::string& out_dir) {
  int fw_status = 0, sim_status = 0;
  waitpid(fw, &fw_status, 0);
  const int fw_code = WIFEXITED(fw_status) ? WEXITSTATUS(fw_status) : kExitRunFailed;
  // A run that ended in protection went to its end: the firmware's NMT stop ends the simulator too.
  const bool fw_finished = fw_code == kExitOk || fw_code == kExitEndedInProtection;
  if (!fw_finished) kill(sim, SIGTERM);
  waitpid(sim, &sim_status, 0);
  const int sim_code = WIFEXITED(sim_status) ? WEXITSTATUS(sim_status) : kExitRunFailed;
  if (!fw_finished) return fw_code;
  if (sim_code != kExitOk) return sim_code;
  // summary.json is the simulator's; how the controller ended is the firmware's fault_summary.json.
  if (std::string error; !merge_fault_summary(out_dir, error)) {
    std::fprintf(stderr, "freefloat: error: %s\n", error.c_str());
    return kExitRunFailed;
  }
  return fw_code;
}

}  // namespace

int launch_can_run(const std::string& exe_dir, const std::string& scenario_path, const CanProcessOptions& o) {
  const char* mode = o.mode == description::Mode::kVelocity ? "velocity" : "torque";
  const char* drive = o.drive == description::VelocityDrive::kPi ? "pi" : "ideal";
  int ready[2];
  if (pipe(ready) != 0) return kExitRunFailed;
  const std::string sim_exe = exe_dir + "/freefloat-sim", fw_exe = exe_dir + "/freefloat-fw";
  const std::string timeout = std::to_string(o.timeout_s);
  const pid_t sim = fork();
  if (sim == 0) {
    close(ready[0]);
    const std::string fd = std::to_string(ready[1]);
    std::vector<const char*> args{"freefloat-sim", scenario_path.c_str(), "--mode", mode, "--drive", drive, "--bus",
                                  o.interface_name.c_str(), "--out", o.out_dir.c_str(), "--timeout", timeout.c_str(),
                                  "--ready-fd", fd.c_str()};
    if (o.force) args.push_back("--force");
    if (!o.bus_file.empty()) {
      args.push_back("--bus-file");
      args.push_back(o.bus_file.c_str());
    }
    args.push_back(nullptr);
    execv(sim_exe.c_str(), const_cast<char* const*>(args.data()));
    std::fprintf(stderr, "freefloat: error: cannot start %s\n", sim_exe.c_str());
    _exit(127);
  }
  close(ready[1]);
  char buf[16] = {};
  pollfd p{ready[0], POLLIN, 0};
  const bool up = poll(&p, 1, o.timeout_s * 1000) == 1 && read(ready[0], buf, sizeof buf) > 0;
  close(ready[0]);
  if (!up) {
    kill(sim, SIGTERM);
    int status = 0;
    waitpid(sim, &status, 0);
    std::fprintf(stderr, "freefloat: error: freefloat-sim did not come up on %s\n", o.interface_name.c_str());
    return kExitRunFailed;
  }
  const pid_t fw = fork();
  if (fw == 0) {
    std::vector<const char*> args{"freefloat-fw", scenario_path.c_str(), "--mode", mode, "--bus", o.interface_name.c_str(),
                                  "--timeout", timeout.c_str(), "--telemetry", o.out_dir.c_str()};
    if (!o.candump.empty()) {
      args.push_back("--candump");
      args.push_back(o.candump.c_str());
    }
    if (o.realtime) args.push_back("--realtime");
    if (!o.bus_file.empty()) {
      args.push_back("--bus-file");
      args.push_back(o.bus_file.c_str());
    }
    args.push_back(nullptr);
    execv(fw_exe.c_str(), const_cast<char* const*>(args.data()));
    std::fprintf(stderr, "freefloat: error: cannot start %s\n", fw_exe.c_str());
    _exit(127);
  }
  return wait_for_run(fw, sim, o.out_dir);
}

}  // namespace ff::tools
