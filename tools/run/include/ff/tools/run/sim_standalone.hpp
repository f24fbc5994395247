#pragma once
// freefloat-sim --standalone: the CiA 402 drive and navigation emulators standing in for real
// nodes on a SocketCAN bus, for any CANopen master (a PLC, CANopen for Python, a test script),
// not only this project's firmware. Host code.
//
//   freefloat-sim --standalone <scenario.yaml> --bus IFNAME [--nodes 1,2,nav] [--duration S]
//                 [--sync-timeout MS] [--drive ideal|pi] [--ready-fd FD]
//
// The scenario gives the robot (its joints are nodes kFirstJointNode.., the navigation node is
// kNavNode) and the physics cycle. Unlike the lockstep run there is no run log and nothing ends the
// run but SIGINT/SIGTERM or --duration; the scenario's faults are not injected.
//
// Time: the nodes are polled with CLOCK_MONOTONIC (hal::rt::monotonic_ns) at least every 1 ms, so
// the heartbeat producer (0x1017) and the drives' SYNC-loss watchdog run on wall time. The plant
// still follows the master's SYNCs: each SYNC advances it by one cycle (BusPlant), so it stands
// still while no master sends SYNC.
//
// Nodes left out of --nodes never boot and never answer. Their joints are torque off in the plant,
// so with a subset of the joints the plant runs the torque drive (see "Drive kinds" in
// bus_plant.hpp): a drive in CSV then reports the joint's motion but does not drive it.
//
// Exit status (exit_code.hpp): 0 after a signal or --duration; 2 for a bad option or scenario
// (the message names the option); 1 if the interface cannot be opened.
namespace ff::tools {

int run_standalone_simulator(int argc, char** argv);

}  // namespace ff::tools
