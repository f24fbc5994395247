// freefloat-fw and freefloat-sim: the two processes of a SocketCAN run. FF_PROCESS_SIM selects.
//   freefloat-fw  <scenario.yaml> --mode torque|velocity --bus IFNAME [--candump FILE]
//                 [--realtime [--priority P] [--cpu C] [--duration S] [--out DIR]]
//   freefloat-fw  <scenario.yaml> [--mode ...] [--drive ...] --bus direct --realtime [--priority P] [--cpu C]
//                 [--duration S] [--slip-limit K] [--plant thread|inline] [--plant-cpu C] [--plant-wait-us US]
//                 [--out DIR]   (the in-process simulator, no bus; rt_direct.hpp)
//   freefloat-sim <scenario.yaml> --mode torque|velocity [--drive ideal|pi] --bus IFNAME|slcan:PATH[@BAUD] --out DIR
//                 [--candump FILE]
#include <CLI/CLI.hpp>

#include <cstdio>

#include "can_process.hpp"
#include "description/scenario.hpp"
#include "rt_direct.hpp"

int main(int argc, char** argv) {
#ifdef FF_PROCESS_SIM
  const char* name = "freefloat-sim";
  CLI::App app{"freefloat-sim: the plant with CiA 402 drive and navigation emulators on SocketCAN or an slcan serial line"};
#else
  const char* name = "freefloat-fw";
  CLI::App app{"freefloat-fw: the firmware (CANopen master + executive) on SocketCAN"};
#endif
  std::string scenario_path, mode = "torque", drive = "ideal";
  ff::tools::CanProcessOptions o;
  app.add_option("scenario", scenario_path, "scenario YAML file")->required();
  app.add_option("--mode", mode, "input mode")->check(CLI::IsMember({"torque", "velocity"}));
#ifdef FF_PROCESS_SIM
  app.add_option("--bus", o.interface_name, "SocketCAN interface (vcan0, can0, ...), or slcan:PATH[@BAUD]: a serial line "
                                            "speaking slcan (a tty, a pty, or a Unix-domain socket such as qemu's UART)")
      ->required();
#else
  app.add_option("--bus", o.interface_name, "SocketCAN interface (vcan0, can0, ...), or direct: the in-process simulator")
      ->required();
  ff::tools::DirectRtOptions d;
  std::string fw_out;
  app.add_option("--drive", drive, "velocity drive model (--bus direct)")->check(CLI::IsMember({"ideal", "pi"}));
  app.add_option("--priority", d.rt.priority, "--realtime: SCHED_FIFO priority (default 80; 0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", d.rt.cpu, "--realtime: pin the loop to this CPU (-1: no affinity)");
  app.add_option("--duration", d.duration_s, "seconds of the run (default: the scenario's duration)")
      ->check(CLI::PositiveNumber);
  app.add_option("--slip-limit", d.rt.max_consecutive_slips, "--bus direct: fault after this many slips in a row (0: no limit)");
  app.add_option("--out", fw_out, "--realtime: output directory for the timing summary.json (and, --bus direct, "
                                  "cycles.csv)");
  std::string plant = "thread";
  int plant_cpu = -1;
  double plant_wait_us = 0.0, plant_poll_us = 100.0;
  int plant_priority = 0;
  app.add_option("--plant-priority", plant_priority, "--bus direct: the plant thread's SCHED_FIFO priority "
                                                     "(default 0: SCHED_OTHER)")->check(CLI::Range(0, 99));
  app.add_option("--plant", plant, "--bus direct: the plant on its own thread (default) or inline on the loop's")
      ->check(CLI::IsMember({"thread", "inline"}));
  app.add_option("--plant-cpu", plant_cpu, "--bus direct: pin the plant thread to this CPU, -1: no affinity (default: "
                                           "the other CPU than --cpu when that is given, else none)");
  app.add_option("--plant-wait-us", plant_wait_us, "--bus direct: wait at most this long for the frame's measurement "
                                                   "(default 0: take the newest, count it stale)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--plant-poll-us", plant_poll_us, "--bus direct: the plant thread polls for commands this often "
                                                   "(default 100; 0: a futex doorbell rung by the loop)")
      ->check(CLI::Range(0.0, 1e5));
#endif
  app.add_option("--timeout", o.timeout_s, "seconds without a frame before giving up")->check(CLI::Range(1, 3600));
#ifdef FF_PROCESS_SIM
  app.add_option("--drive", drive, "velocity drive model")->check(CLI::IsMember({"ideal", "pi"}));
  app.add_option("--out", o.out_dir, "output directory for log.csv, skeleton.csv, summary.json")->required();
  app.add_option("--ready-fd", o.ready_fd, "file descriptor to write 'ready' to once listening");
  app.add_option("--candump", o.candump, "write every frame received and sent to FILE (candump -L format, lockstep time)");
#else
  app.add_option("--candump", o.candump, "write every frame sent and received to FILE (candump -L format)");
  app.add_option("--telemetry", o.telemetry_dir, "write the executive's telemetry.csv, events.csv and "
                                                 "fault_summary.json (fault protection) to DIR");
  app.add_flag("--realtime", o.realtime, "SYNC at absolute 1 ms deadlines instead of lockstep");
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(scenario_path, scenario, error)) {
    std::fprintf(stderr, "%s: error: %s\n", name, error.c_str());
    return 2;
  }
  o.mode = mode == "velocity" ? ff::description::Mode::kVelocity : ff::description::Mode::kTorque;
  o.drive = drive == "pi" ? ff::description::VelocityDrive::kPi : ff::description::VelocityDrive::kIdeal;
#ifdef FF_PROCESS_SIM
  return ff::tools::run_simulator_process(scenario, o);
#else
  if (o.interface_name == "direct") {
    if (!o.realtime) {
      std::fprintf(stderr, "%s: error: --bus direct runs in real time only: add --realtime (the lockstep run is "
                           "`freefloat run SCENARIO --bus direct`)\n", name);
      return 2;
    }
    d.mode = app.count("--mode") ? o.mode : scenario.mode;
    d.drive = app.count("--drive") ? o.drive : scenario.drives.velocity_drive;
    d.out_dir = fw_out;
    d.loop.plant = plant == "inline" ? ff::tools::PlantPlacement::kInline : ff::tools::PlantPlacement::kThread;
    d.loop.link.cpu = plant_cpu;
    d.plant_cpu_auto = app.count("--plant-cpu") == 0;
    d.loop.link.max_wait_ns = static_cast<std::uint64_t>(plant_wait_us * 1e3);
    d.loop.link.poll_ns = static_cast<std::uint64_t>(plant_poll_us * 1e3);
    d.loop.link.priority = plant_priority;
    return ff::tools::run_firmware_direct_realtime(scenario, d);
  }
  if (!o.realtime && app.count("--out")) {
    std::fprintf(stderr, "%s: error: --out: the lockstep firmware writes no timing summary (add --realtime)\n", name);
    return 2;
  }
  o.priority = d.rt.priority;
  o.cpu = d.rt.cpu;
  o.fw_out_dir = fw_out;
  o.duration_s = d.duration_s;
  return ff::tools::run_firmware_process(scenario, o);
#endif
}
