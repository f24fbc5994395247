// freefloat-sim: the simulator process of a two-process CAN run (the plant, the CiA 402 drive and
// navigation emulators) on SocketCAN or an slcan serial line. Its firmware peer is freefloat-fw
// (fw_main.cpp) or the Cortex-M7 image.
//   freefloat-sim <scenario.yaml> --mode torque|velocity [--drive ideal|pi] --bus IFNAME|slcan:PATH[@BAUD] --out DIR
//                 [--candump FILE] [--timeout S] [--ready-fd FD]
//   freefloat-sim --standalone <scenario.yaml> --bus IFNAME [--nodes 1,2,nav] [--duration S] ...
//                 the emulators on wall time for any CANopen master (sim_standalone.hpp)
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string_view>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/can_process.hpp"
#include "ff/tools/run/sim_standalone.hpp"

int main(int argc, char** argv) {
  const char* name = "freefloat-sim";
  // The standalone mode has options of its own (no --out, no lockstep): its own parser.
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "--standalone") return ff::tools::run_standalone_simulator(argc, argv);
  CLI::App app{"freefloat-sim: the plant with CiA 402 drive and navigation emulators on SocketCAN or an slcan serial line"};
  std::string scenario_path, mode = "torque", drive = "ideal";
  ff::tools::CanProcessOptions o;
  app.add_option("scenario", scenario_path, "scenario YAML file")->required();
  app.add_option("--mode", mode, "input mode")->check(CLI::IsMember({"torque", "velocity"}));
  app.add_option("--bus", o.interface_name, "SocketCAN interface (vcan0, can0, ...), one per bus of the layout "
                                            "comma-separated (vcan0,vcan1,vcan2), or slcan:PATH[@BAUD]: a serial line "
                                            "speaking slcan (a tty, a pty, or a Unix-domain socket such as qemu's UART)")
      ->required();
  app.add_option("--bus-file", o.bus_file, "a bus layout replacing the scenario's (sim/buses/*.yaml)");
  app.add_option("--timeout", o.timeout_s, "seconds without a frame before giving up")->check(CLI::Range(1, 3600));
  app.add_option("--drive", drive, "velocity drive model")->check(CLI::IsMember({"ideal", "pi"}));
  app.add_option("--out", o.out_dir, "output directory for log.csv, skeleton.csv, summary.json")->required();
  app.add_option("--ready-fd", o.ready_fd, "file descriptor to write 'ready' to once listening");
  app.add_flag("--force", o.force, "overwrite a run already in the --out directory");
  bool standalone = false;  // handled above; here for --help
  app.add_flag("--standalone", standalone, "emulate the nodes on wall time for any CANopen master (freefloat-sim --standalone --help)");
  app.add_option("--candump", o.candump, "write every frame received and sent to FILE (candump -L format, lockstep time)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? ff::tools::kExitOk : ff::tools::kExitBadInput;
  }
  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(scenario_path, scenario, error) ||
      (!o.bus_file.empty() && !ff::description::apply_bus_file(scenario, o.bus_file, error))) {
    std::fprintf(stderr, "%s: error: %s\n", name, error.c_str());
    return ff::tools::kExitBadInput;
  }
  o.mode = mode == "velocity" ? ff::description::Mode::kVelocity : ff::description::Mode::kTorque;
  o.drive = drive == "pi" ? ff::description::VelocityDrive::kPi : ff::description::VelocityDrive::kIdeal;
  return ff::tools::run_simulator_process(scenario, o);
}
