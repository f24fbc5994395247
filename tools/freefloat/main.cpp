// The freefloat command line.
//   freefloat run <scenario.yaml> [--mode torque|velocity] [--drive ideal|pi] [--bus B] [--bus-file F] --out DIR [--force]
//                 [--summary-only]
//   freefloat busload [--joints N ...] | --bus-file F --joints N [--mode ...]
//   freefloat config <scenario.yaml> --mode torque|velocity [--drive ideal|pi] --out FILE
//   freefloat campaign plan|run|report|rerun|slurm ...   (tools/campaign)
// Exit codes: 0 success, 1 the run failed, 2 bad input (usage, scenario, robot, an --out directory
// that holds a run already), 3 the run ended in safe hold or disabled without an injected fault.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include <climits>

#include "ff/hal/canopen/profile.hpp"
#include "ff/tools/campaign/campaign_cli.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/bus_schedule.hpp"
#include "ff/tools/run/can_process.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "ff/tools/run/run_outcome.hpp"
#include "ff/tools/run/runner.hpp"
#include "ff/tools/run/schedule_check.hpp"
#include "ff/tools/run/setup.hpp"
#include "ff/tools/run/stored_config_writer.hpp"

namespace {

using ff::tools::kExitBadInput;
using ff::tools::kExitOk;
using ff::tools::kExitRunFailed;

// The run's last line: how it ended; and its exit code (a run that ended in safe hold or disabled
// although the scenario injects no fault is not a success).
int report_outcome(const ff::tools::RunSummary& s) {
  std::printf("  %s\n", ff::tools::describe_outcome(s).c_str());
  const int code = ff::tools::outcome_exit_code(s);
  if (code != kExitOk)
    std::fprintf(stderr, "freefloat: error: %s: the run ended %s without an injected fault (exit %d)\n",
                 s.scenario.c_str(), s.final_mode.c_str(), code);
  return code;
}

// Two processes on a SocketCAN interface; freefloat-sim writes the run's files.
int run_can_processes(const ff::description::Scenario& scenario, const std::string& scenario_path,
                      const ff::tools::RunOptions& options, const std::string& bus, const std::string& bus_file,
                      const std::string& out_dir) {
  ff::tools::CanProcessOptions o;
  o.mode = options.mode.value_or(scenario.mode);
  o.drive = options.velocity_drive.value_or(scenario.drives.velocity_drive);
  o.interface_name = bus;
  o.bus_file = bus_file;
  o.out_dir = out_dir;
  o.candump = out_dir + "/candump.log";
  o.force = options.force;
  char self[PATH_MAX] = {};
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string dir = len > 0 ? std::string(self, static_cast<std::size_t>(len)) : std::string(".");
  dir = dir.substr(0, dir.find_last_of('/'));
  const int code = ff::tools::launch_can_run(dir, scenario_path, o);
  if (code == kExitOk || code == ff::tools::kExitEndedInProtection) std::printf("  candump: %s\n", o.candump.c_str());
  if (code == ff::tools::kExitEndedInProtection)
    std::fprintf(stderr, "freefloat: error: %s: the run ended in safe hold or disabled without an injected fault "
                         "(exit %d; %s/summary.json: outcome)\n", scenario_path.c_str(), code, out_dir.c_str());
  return code;
}

// The layout for a bus run: replaced by --bus-file if given, then its schedule checked up front.
// SocketCAN runs carry the scenario's own layout on one classic bus.
bool prepare_layout(ff::description::Scenario& scenario, const std::string& bus, const std::string& bus_file,
                    ff::description::Mode mode, std::string& interfaces, std::string& error) {
  if (!bus_file.empty() && !ff::description::apply_bus_file(scenario, bus_file, error)) return false;
  const bool socketcan = bus != "direct" && bus != "virtual";
  if (socketcan && !ff::tools::socketcan_interfaces(scenario.bus, bus, interfaces, error)) return false;
  return bus == "direct" || ff::tools::check_bus_schedule(scenario, mode, ff::tools::RunOptions{}.compute_budget_us, error);
}

struct RunArgs {
  std::string scenario, mode, drive, bus_name = "virtual", bus_file, out_dir;
  bool force = false;
  bool summary_only = false;
};

// The run's figures on stdout, and the files it wrote.
void print_run(const ff::tools::RunSummary& s, const std::string& out_dir, bool summary_only) {
  std::printf("%s, %s input (%s drive): max |e_P| %.3f mm, |e_P| at t_f %.3f mm, at end %.4f mm, max e_O %.4f deg,\n"
              "  base rotation %.3f deg, momentum drift %.2e N s / %.2e N m s, wall %.2f s (%.0fx real time)\n",
              s.scenario.c_str(), s.mode.c_str(), s.drive.c_str(), 1e3 * s.max_position_error,
              1e3 * s.position_error_at_tf, 1e3 * s.position_error_at_end, s.max_orientation_error * 57.29577951308232,
              s.base_rotation * 57.29577951308232, s.linear_momentum_drift, s.angular_momentum_drift, s.wall_time,
              s.real_time_factor);
  if (s.bus != "direct")
    std::printf("  CAN (%s bus): start-up %.0f ms, load %.1f %%, last TPDO at %.0f us and last RPDO at %.0f us after SYNC "
                "(compute modelled as %.0f us), %llu frames\n",
                s.bus.c_str(), s.startup_ms, 100.0 * s.bus_load, s.max_last_tpdo_us, s.max_last_rpdo_us,
                s.compute_budget_us, s.can_frames);
  if (summary_only)
    std::printf("  wrote %s/summary.json\n", out_dir.c_str());
  else if (!out_dir.empty())
    std::printf("  wrote %s/log.csv, skeleton.csv, summary.json%s\n", out_dir.c_str(), s.candump.empty() ? "" : ", candump.log");
}

int run_command(const RunArgs& a) {
  const std::string& scenario_path = a.scenario;
  const std::string& mode = a.mode;
  const std::string& drive = a.drive;
  const std::string& bus = a.bus_name;
  const std::string& bus_file = a.bus_file;
  const std::string& out_dir = a.out_dir;
  ff::description::Scenario scenario;
  std::string error, interfaces;
  ff::description::Mode run_mode{};
  if (!ff::description::load_scenario(scenario_path, scenario, error) ||
      !prepare_layout(scenario, bus, bus_file, ff::description::parse_mode(mode, run_mode) ? run_mode : scenario.mode,
                      interfaces, error)) {
    std::fprintf(stderr, "freefloat: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  ff::tools::RunOptions options;
  options.out_dir = out_dir;
  options.force = a.force;
  options.summary_only = a.summary_only;
  options.progress = true;
  options.bus = bus == "direct" ? ff::tools::Bus::kDirect : ff::tools::Bus::kVirtual;
  if (mode == "torque") options.mode = ff::description::Mode::kTorque;
  if (mode == "velocity") options.mode = ff::description::Mode::kVelocity;
  if (drive == "ideal") options.velocity_drive = ff::description::VelocityDrive::kIdeal;
  if (drive == "pi") options.velocity_drive = ff::description::VelocityDrive::kPi;
  if (options.velocity_drive == ff::description::VelocityDrive::kPi &&
      (scenario.drives.pi_kp.empty() || scenario.drives.pi_ki.empty())) {
    std::fprintf(stderr, "freefloat: error: %s: --drive pi needs drives.pi_kp and drives.pi_ki in the scenario\n",
                 scenario_path.c_str());
    return kExitBadInput;
  }
  if (bus != "direct" && bus != "virtual") {
    if (a.summary_only) {
      std::fprintf(stderr, "freefloat: error: --summary-only: only with --bus direct or virtual (in one process)\n");
      return kExitBadInput;
    }
    return run_can_processes(scenario, scenario_path, options, interfaces, bus_file, out_dir);
  }
  const ff::tools::RunResult r = ff::tools::run_scenario(scenario, options);
  if (!r.ok) {
    std::fprintf(stderr, "freefloat: error: %s\n", r.error.c_str());
    return r.summary.frames == 0 ? kExitBadInput : kExitRunFailed;
  }
  print_run(r.summary, out_dir, a.summary_only);
  return report_outcome(r.summary);
}

// freefloat config: the scenario's stored configuration, the binary block a target's firmware reads.
int config_command(const std::string& scenario_path, const std::string& mode_text, const std::string& drive_text,
                   const std::string& out_path) {
  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(scenario_path, scenario, error)) {
    std::fprintf(stderr, "freefloat: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  ff::description::Mode mode{};
  ff::description::parse_mode(mode_text, mode);  // checked by CLI11
  ff::description::VelocityDrive drive = scenario.drives.velocity_drive;
  if (!drive_text.empty()) ff::description::parse_velocity_drive(drive_text, drive);
  if (drive == ff::description::VelocityDrive::kPi && (scenario.drives.pi_kp.empty() || scenario.drives.pi_ki.empty())) {
    std::fprintf(stderr, "freefloat: error: %s: --drive pi needs drives.pi_kp and drives.pi_ki in the scenario\n",
                 scenario_path.c_str());
    return kExitBadInput;
  }
  std::vector<std::uint8_t> bytes;
  if (!ff::tools::write_stored_config(scenario, mode, drive, bytes, error)) {
    std::fprintf(stderr, "freefloat: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  const bool written = f != nullptr && std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (f == nullptr || std::fclose(f) != 0 || !written) {
    std::fprintf(stderr, "freefloat: error: --out %s: cannot be written\n", out_path.c_str());
    return kExitBadInput;
  }
  std::printf("wrote %s: stored configuration of %s, %s input (%s drive), %zu joints, %zu bytes\n", out_path.c_str(),
              scenario_path.c_str(), ff::description::to_string(mode), ff::description::to_string(drive),
              scenario.robot.joints.size(), bytes.size());
  return kExitOk;
}

CLI::App* add_run(CLI::App& app, RunArgs& a) {
  auto* run = app.add_subcommand("run", "run a scenario in one process (firmware + simulator in lockstep)");
  run->add_option("scenario", a.scenario, "scenario YAML file")->required();
  run->add_option("--mode", a.mode, "input mode, overriding the scenario's")->check(CLI::IsMember({"torque", "velocity"}));
  run->add_option("--drive", a.drive, "velocity drive model, overriding the scenario's")->check(CLI::IsMember({"ideal", "pi"}));
  run->add_option("--bus", a.bus_name,
                  "virtual: the CANopen master and drive emulators on the in-process CAN bus (default); "
                  "direct: the in-process port without a bus (the reference); any other name: a SocketCAN interface "
                  "(vcan0, can0), with the firmware and the simulator as two processes in lockstep; several buses: one per bus "
                  "comma-separated (vcan0,vcan1,vcan2), or socketcan: each bus's interface from the layout")
      ->check([](const std::string& v) { return v.empty() ? std::string("--bus: empty name") : std::string(); });
  run->add_option("--bus-file", a.bus_file, "a bus layout (sim/buses/*.yaml) replacing the scenario's")
      ->check(CLI::ExistingFile);
  run->add_option("--out", a.out_dir, "output directory for log.csv, skeleton.csv and summary.json")->required();
  run->add_flag("--force", a.force, "overwrite a run already in the --out directory (else the run is refused)");
  run->add_flag("--summary-only", a.summary_only,
                "write only summary.json (no log.csv, skeleton.csv, candump.log or telemetry); the summary's figures "
                "are those of the full run (in one process: --bus direct or virtual)");
  return run;
}

struct ConfigArgs {
  std::string scenario, mode, drive, out;
};

CLI::App* add_config(CLI::App& app, ConfigArgs& a) {
  auto* config = app.add_subcommand("config", "write the scenario's stored configuration: the binary block the "
                                                "firmware reads on a target (no YAML or URDF there)");
  config->add_option("scenario", a.scenario, "scenario YAML file")->required();
  config->add_option("--mode", a.mode, "input mode")->required()->check(CLI::IsMember({"torque", "velocity"}));
  config->add_option("--drive", a.drive, "velocity drive model (default: the scenario's)")
      ->check(CLI::IsMember({"ideal", "pi"}));
  config->add_option("--out", a.out, "the stored configuration file to write")->required();
  return config;
}

struct BusloadArgs {
  ff::tools::ScheduleConfig bus;
  std::string mode = "velocity", stuffing = "worst", bus_file;
  bool no_nav = false;
  int controller_node = 0;  // 0: none
  int telemetry_every = 10;
};

CLI::App* add_busload(CLI::App& app, BusloadArgs& a) {
  ff::tools::ScheduleConfig& bus = a.bus;
  auto* busload = app.add_subcommand("busload", "print the CAN frame schedule, per-cycle timeline and load");
  busload->add_option("--joints", bus.joints, "number of joint drives")->check(CLI::Range(1, 64));
  busload->add_option("--mode", a.mode, "velocity (CSV, RPDO every cycle) or torque (CST, RPDO every outer cycle)")
      ->check(CLI::IsMember({"torque", "velocity"}));
  busload->add_option("--cycle-us", bus.cycle_us, "cycle (SYNC) period, us")->check(CLI::PositiveNumber);
  busload->add_option("--cycles-per-outer", bus.cycles_per_major, "cycles per outer-law period (SYNC counter overflow)")
      ->check(CLI::Range(1, 240));
  busload->add_option("--bitrate", bus.timing.nominal_bit_rate, "nominal bit rate, bit/s")->check(CLI::Range(10000u, 1000000u));
  busload->add_flag("--fd", bus.fd, "CAN FD frames with bit-rate switch");
  busload->add_option("--data-bitrate", bus.timing.data_bit_rate, "CAN FD data-phase bit rate, bit/s")
      ->check(CLI::Range(0u, 12000000u));
  busload->add_option("--stuffing", a.stuffing, "bit stuffing model")->check(CLI::IsMember({"worst", "exact"}));
  busload->add_option("--tpdo1-bytes", bus.tpdo1_bytes, "TPDO1 (every cycle) payload")->check(CLI::Range(0, 64));
  busload->add_option("--tpdo2-bytes", bus.tpdo2_bytes, "TPDO2 (once per outer period) payload")->check(CLI::Range(0, 64));
  busload->add_option("--rpdo-bytes", bus.rpdo_bytes, "RPDO1 payload")->check(CLI::Range(0, 64));
  busload->add_option("--compute-us", bus.compute_us, "firmware time between the last TPDO and the first RPDO, us")
      ->check(CLI::NonNegativeNumber);
  busload->add_flag("--no-nav", a.no_nav, "without the navigation node");
  busload->add_option("--controller-node", a.controller_node,
                      "with the controller's own CANopen node at this node-id (its TPDOs, heartbeat and an SDO budget)")
      ->check(CLI::Range(1, 127));
  busload->add_option("--telemetry-every", a.telemetry_every, "the controller node's TPDOs every this many SYNCs")
      ->check(CLI::Range(1, 240));
  busload->add_option("--bus-file", a.bus_file, "a bus layout (sim/buses/*.yaml): every bus's schedule (needs --joints)")
      ->check(CLI::ExistingFile);
  return busload;
}

// Every bus of a layout: its schedule, and whether it fits (exit 2 if one does not).
int busload_layout(const BusloadArgs& a) {
  ff::description::BusLayout layout;
  std::string error;
  if (!ff::description::load_bus_layout(a.bus_file, a.bus.joints, layout, error)) {
    std::fprintf(stderr, "freefloat: error: busload: %s\n", error.c_str());
    return kExitBadInput;
  }
  bool all_fit = true;
  for (std::size_t b = 0; b < layout.buses.size(); ++b) {
    ff::tools::ScheduleConfig c = ff::tools::schedule_of_bus(layout, b, a.mode == "velocity", a.bus.compute_us);
    c.timing.stuffing = a.bus.timing.stuffing;
    const ff::tools::ScheduleReport r = ff::tools::analyse_schedule(c);
    const bool fits = ff::tools::within_budget(r);
    all_fit = all_fit && fits;
    std::printf("%s%s", b == 0 ? "" : "\n", ff::tools::format_schedule(c, r).c_str());
    std::printf("bus %s: %s\n", c.name.c_str(), fits ? "fits (average <= 80 %, every cycle in time)" : "DOES NOT FIT");
  }
  return all_fit ? kExitOk : kExitBadInput;
}

int busload_command(BusloadArgs& a) {
  ff::tools::ScheduleConfig& bus = a.bus;
  bus.timing.stuffing = a.stuffing == "exact" ? ff::hal::canopen::StuffingModel::kExact : ff::hal::canopen::StuffingModel::kWorstCase;
  if (!a.bus_file.empty()) return busload_layout(a);
  bus.velocity_mode = a.mode == "velocity";
  bus.navigation = !a.no_nav;
  const int nav = ff::hal::canopen::kNavNode;
  if (a.controller_node != 0 && (a.controller_node <= bus.joints || (bus.navigation && (a.controller_node == nav || a.controller_node == nav + 1)))) {
    std::fprintf(stderr, "freefloat: error: busload: --controller-node %d is taken by a joint (1..%d) or the navigation node (%d, %d)\n",
                 a.controller_node, bus.joints, nav, nav + 1);
    return kExitBadInput;
  }
  bus.controller = a.controller_node != 0;
  bus.controller_node = static_cast<std::uint8_t>(a.controller_node);
  bus.telemetry_every = a.telemetry_every;
  bus.timing.stuffing = a.stuffing == "exact" ? ff::hal::canopen::StuffingModel::kExact : ff::hal::canopen::StuffingModel::kWorstCase;
  if (bus.fd && bus.timing.data_bit_rate == 0) bus.timing.data_bit_rate = bus.timing.nominal_bit_rate;
  if (!bus.fd && (bus.tpdo1_bytes > 8 || bus.tpdo2_bytes > 8 || bus.rpdo_bytes > 8)) {
    std::fprintf(stderr, "freefloat: error: busload: classic CAN frames carry at most 8 bytes (use --fd)\n");
    return kExitBadInput;
  }
  if (!bus.velocity_mode && bus.rpdo_bytes == 4) bus.rpdo_bytes = 2;  // CST: target torque is INT16
  const ff::tools::ScheduleReport report = ff::tools::analyse_schedule(bus);
  std::fputs(ff::tools::format_schedule(bus, report).c_str(), stdout);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"freefloat: control of free-floating space manipulators with the transpose of the GJM"};
  app.require_subcommand(1);
  RunArgs run_args;
  ConfigArgs config_args;
  BusloadArgs busload_args;
  CLI::App* run = add_run(app, run_args);
  CLI::App* config = add_config(app, config_args);
  CLI::App* busload = add_busload(app, busload_args);
  ff::campaign::CampaignArgs campaign_args;
  CLI::App* campaign = ff::campaign::add_campaign(app, campaign_args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  if (*run)
    return run_command(run_args);
  if (*config) return config_command(config_args.scenario, config_args.mode, config_args.drive, config_args.out);
  if (*busload) return busload_command(busload_args);
  if (*campaign) return ff::campaign::campaign_command(campaign_args);
  return kExitBadInput;
}
