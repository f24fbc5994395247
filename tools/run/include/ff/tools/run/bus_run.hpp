#pragma once
// The one-process CAN run: the firmware (CANopen master + executive) and the simulator (drive and
// navigation emulators + plant) on the in-process virtual CAN bus, in lockstep. Internal to the runner.
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff::tools {

template <int N>
RunResult run_virtual_bus(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
                          description::VelocityDrive drive);

}  // namespace ff::tools
