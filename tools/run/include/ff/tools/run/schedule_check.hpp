#pragma once
// The up-front check of a scenario's bus layout: every bus's worst-case frame schedule (as
// `freefloat busload` computes it) must fit, average load <= 80 % and every cycle's last RPDO within
// the cycle, or the run is refused before it starts.
#include <string>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/bus_schedule.hpp"

namespace ff::tools {

// The schedule of bus `bus` of the layout: its joints and node-ids, the navigation node and the
// controller's own node (with its telemetry_every) if they are on it, its bit rates, classic or FD,
// the layout's SYNC period and outer ratio.
ScheduleConfig schedule_of_bus(const description::BusLayout& layout, std::size_t bus, bool velocity_mode,
                               double compute_us);

// True if every bus fits. Else false, and `error` names the bus, its worst-case load, the cycle
// that overruns with its timeline, and what would fit.
bool check_bus_schedule(const description::Scenario& s, description::Mode mode, double compute_us, std::string& error);

}  // namespace ff::tools
