#include "ff/tools/run/schedule_check.hpp"

#include <cstdio>

namespace ff::tools {

ScheduleConfig schedule_of_bus(const description::BusLayout& layout, std::size_t bus, bool velocity_mode,
                               double compute_us) {
  const description::BusSpec& spec = layout.buses[bus];
  ScheduleConfig c;
  c.name = spec.name;
  c.velocity_mode = velocity_mode;
  c.rpdo_bytes = velocity_mode ? 4 : 2;
  c.cycles_per_major = layout.outer_ratio;
  c.cycle_us = layout.sync_period_s * 1e6;
  c.heartbeat_period_ms = static_cast<int>(layout.timeouts.heartbeat_ms);
  c.compute_us = compute_us;
  c.fd = spec.fd;
  c.timing.nominal_bit_rate = spec.bit_rate;
  c.timing.data_bit_rate = spec.fd ? spec.data_bit_rate : 0;
  c.navigation = false;
  for (const description::BusNode& n : spec.nodes) {
    if (n.role == description::NodeRole::kNavigation) {
      c.navigation = true;
      c.nav_node = n.id;
    } else if (n.role == description::NodeRole::kController) {
      c.controller = true;
      c.controller_node = n.id;
      c.telemetry_every = n.telemetry_every;
    } else {
      c.joint_indices.push_back(n.joint);
      c.joint_nodes.push_back(n.id);
    }
  }
  c.joints = static_cast<int>(c.joint_indices.size());
  return c;
}

namespace {

// "cycle 1 ends its last RPDO at 1713 us, after the 1000 us cycle", for the first cycle that
// overruns, or "" if none does.
std::string first_overrun(const ScheduleConfig& c, const ScheduleReport& r) {
  for (const CycleTimeline& t : r.cycles) {
    if (t.fits) continue;
    char text[160];
    std::snprintf(text, sizeof text, "; cycle %d: SYNC ends at %.0f us, the last TPDO at %.0f us, the last RPDO at %.0f us, after the %.0f us cycle",
                  t.cycle + 1, t.sync_end_us, t.last_tpdo_us, t.last_rpdo_us, c.cycle_us);
    return text;
  }
  return "";
}

}  // namespace

bool check_bus_schedule(const description::Scenario& s, description::Mode mode, double compute_us, std::string& error) {
  const bool velocity = mode == description::Mode::kVelocity;
  for (std::size_t b = 0; b < s.bus.buses.size(); ++b) {
    const ScheduleConfig c = schedule_of_bus(s.bus, b, velocity, compute_us);
    const ScheduleReport r = analyse_schedule(c);
    if (within_budget(r)) continue;
    const description::BusSpec& spec = s.bus.buses[b];
    char head[400];
    std::snprintf(head, sizeof head,
                  "%s: bus %s (%s, %u bit/s%s) cannot carry its %d joint%s%s in %s input at %.0f us cycles: worst-case "
                  "average load %.1f %% (limit 80 %%), peak cycle %.1f %%",
                  s.bus.source.c_str(), spec.name.c_str(), spec.fd ? "CAN FD" : "classic CAN", spec.bit_rate,
                  spec.fd ? (", data " + std::to_string(spec.data_bit_rate) + " bit/s").c_str() : "", c.joints,
                  c.joints == 1 ? "" : "s",
                  c.navigation ? (c.controller ? ", the navigation node and the controller node" : " and the navigation node")
                               : (c.controller ? " and the controller node" : ""),
                  velocity ? "velocity" : "torque",
                  c.cycle_us, 100.0 * r.average_load, 100.0 * r.peak_cycle_load);
    error = head + first_overrun(c, r) + ". At these rates one bus carries at most " +
            std::to_string(r.max_joints_within_80_percent) + " joint" + (r.max_joints_within_80_percent == 1 ? "" : "s") +
            (c.navigation ? (c.controller ? " with the navigation node and the controller node" : " with the navigation node")
                          : (c.controller ? " with the controller node" : "")) +
            ": spread the joints over more buses (e.g. sim/buses/arm7_three_classic.yaml)" +
            (c.controller ? ", put the controller node on a bus of its own" : "") +
            " or use CAN FD (sim/buses/arm7_fd.yaml); `freefloat busload --bus-file` prints every bus's timeline.\n" +
            format_schedule(c, r);
    return false;
  }
  return true;
}

}  // namespace ff::tools
