#include "ff/tools/run/bus_schedule.hpp"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/hal/canopen/profile.hpp"

namespace ff::tools {

namespace co = hal::canopen;

namespace {

double duration_us(const ScheduleConfig& c, std::uint32_t id, std::uint8_t bytes, bool pdo) {
  hal::CanFrame f;
  f.id = id;
  f.len = bytes;
  if (c.fd && pdo) f.flags = hal::CanFrame::kFdFlag | hal::CanFrame::kBrsFlag;
  // Representative payload for the exact model: alternating bits stuff least, all-zero most;
  // take a mid-range pattern (0x55 would never stuff): bytes of a typical small integer.
  for (std::size_t i = 0; i < bytes; ++i) f.data[i] = static_cast<std::uint8_t>(i % 2 ? 0x00 : 0x0F);
  return static_cast<double>(co::frame_duration_ns(f, c.timing)) * 1e-3;
}

// The controller node's frames: TPDO k (start value s, period p SYNCs) in the cycles it can fall
// in, (s - 1) mod gcd(p, major) + multiples of the gcd: exactly cycle s - 1 when p is the major
// frame; the on-board computer's SDO budget; the heartbeat. All classic frames: the node's PDOs are
// 8-byte CiA 301 PDOs on every bus.
void add_controller_frames(const ScheduleConfig& c, std::vector<ScheduledFrame>& out) {
  const int major = c.cycles_per_major;
  const std::uint8_t n = c.controller_node;
  const int every = std::max(1, c.telemetry_every);
  const int step = std::gcd(every, major);
  const double weight = static_cast<double>(step) / every;
  auto add = [&](std::string name, std::uint32_t id, int period, int cycle, bool after_compute, double w) {
    const std::uint8_t bytes = period == 0 ? 1 : 8;
    out.push_back(ScheduledFrame{std::move(name), id, bytes, period, cycle, after_compute, duration_us(c, id, bytes, false), w});
  };
  for (int k = 0; k < app::kNodeTpdos; ++k) {
    const int phase = (app::kNodeTpdoSyncStart[k] - 1) % step;
    for (int cycle = phase; cycle < major; cycle += step)
      add("controller TPDO" + std::to_string(k + 1), co::tpdo_id(k + 1, n), every, cycle, true, weight);
  }
  for (int k = 0; k < major; ++k) add("OBC SDO request", co::sdo_rx_id(n), 1, k, false, 1.0);
  // The controller serves SDO requests as it reads them, before compute: its replies contend with
  // the nodes' TPDOs.
  for (int k = 0; k < major; ++k) add("controller SDO reply", co::sdo_tx_id(n), 1, k, false, 1.0);
  add("controller heartbeat", co::heartbeat_id(n), 0, -1, false, 1.0);
}

std::vector<ScheduledFrame> build_frames(const ScheduleConfig& c) {
  std::vector<ScheduledFrame> out;
  auto add = [&](std::string name, std::uint32_t id, std::uint8_t bytes, int every, int cycle, bool master) {
    const bool pdo = every != 0;  // the cyclic frames (SYNC, PDOs) are FD frames on an FD bus; heartbeats classic
    out.push_back(ScheduledFrame{std::move(name), id, bytes, every, cycle, master, duration_us(c, id, bytes, pdo), 1.0});
  };
  const int major = c.cycles_per_major;
  for (int k = 0; k < major; ++k) add("SYNC", co::kSyncId, c.sync_bytes, 1, k, true);
  const bool listed = !c.joint_indices.empty();
  const int count = listed ? static_cast<int>(c.joint_indices.size()) : c.joints;
  for (int i = 0; i < count; ++i) {
    const int j = listed ? c.joint_indices[static_cast<std::size_t>(i)] : i;
    const auto node = listed ? c.joint_nodes[static_cast<std::size_t>(i)] : static_cast<std::uint8_t>(co::kFirstJointNode + j);
    const std::string jn = "joint " + std::to_string(j + 1);
    for (int k = 0; k < major; ++k) add(jn + " TPDO1", co::tpdo_id(1, node), c.tpdo1_bytes, 1, k, false);
    // TPDO2 staggered by SYNC counter (profile: kTpdo2FirstCounter + joint), wrapping.
    add(jn + " TPDO2", co::tpdo_id(2, node), c.tpdo2_bytes, major, (co::kTpdo2FirstCounter - 1 + j) % major, false);
    if (c.velocity_mode) {
      for (int k = 0; k < major; ++k) add(jn + " RPDO1", co::rpdo_id(1, node), c.rpdo_bytes, 1, k, true);
    } else {
      add(jn + " RPDO1", co::rpdo_id(1, node), c.rpdo_bytes, major, 0, true);
    }
    add(jn + " heartbeat", co::heartbeat_id(node), 1, 0, -1, false);
  }
  if (c.navigation) {
    for (int i = 0; i < co::kNavFrames; ++i)
      add("nav frame " + std::to_string(i), co::nav_frame_id(i, c.nav_node), co::kNavFrameLength[i], major,
          (co::kNavFirstCounter - 1 + i) % major, false);
    add("nav heartbeat", co::heartbeat_id(c.nav_node), 1, 0, -1, false);
  }
  if (c.controller) add_controller_frames(c, out);
  return out;
}

}  // namespace

namespace {

// One cycle: SYNC first, then everything the nodes answer (arbitrated by identifier), then, after
// the compute budget, the RPDOs.
CycleTimeline timeline_of(const std::vector<ScheduledFrame>& frames, int k, const ScheduleConfig& c) {
  std::vector<const ScheduledFrame*> replies, commands;
  CycleTimeline t;
  t.cycle = k;
  for (const ScheduledFrame& f : frames) {
    if (f.cycle != k) continue;
    if (f.cob_id == co::kSyncId) t.sync_end_us = f.duration_us;
    else (f.from_master ? commands : replies).push_back(&f);
  }
  auto by_id = [](const ScheduledFrame* a, const ScheduledFrame* b) { return a->cob_id < b->cob_id; };
  std::sort(replies.begin(), replies.end(), by_id);
  double now = t.sync_end_us;
  for (const ScheduledFrame* f : replies) now += f->duration_us;
  // Heartbeats are asynchronous: the worst cycle carries one (their phases are spread by the
  // start-up, which writes 0x1017 of each node at a different time).
  double heartbeat = 0.0;
  for (const ScheduledFrame& f : frames)
    if (f.every_cycles == 0) heartbeat = std::max(heartbeat, f.duration_us);
  now += heartbeat;
  t.last_tpdo_us = now;
  t.compute_end_us = now + c.compute_us;
  double rpdo = 0.0;
  for (const ScheduledFrame* f : commands) rpdo += f->duration_us;
  t.last_rpdo_us = t.compute_end_us + rpdo;
  t.busy_us = t.last_tpdo_us + rpdo;
  t.heartbeat_us = heartbeat;
  t.fits = t.last_rpdo_us <= c.cycle_us;
  return t;
}

void analyse_frames(const ScheduleConfig& c, ScheduleReport& r) {
  const int major = c.cycles_per_major;
  double total_us = 0.0;
  r.cycles.clear();
  r.peak_cycle_load = 0.0;
  for (int k = 0; k < major; ++k) {
    const CycleTimeline t = timeline_of(r.frames, k, c);
    total_us += t.busy_us - t.heartbeat_us;
    r.peak_cycle_load = std::max(r.peak_cycle_load, t.busy_us / c.cycle_us);
    r.cycles.push_back(t);
  }
  // Heartbeats are asynchronous: average them over their period. An entry that stands for a share
  // of a transmission was counted whole in its cycle's busy time.
  for (const ScheduledFrame& f : r.frames) {
    if (f.every_cycles == 0) total_us += f.duration_us * major * (c.cycle_us / 1000.0) / c.heartbeat_period_ms;
    else if (f.weight != 1.0) total_us += (f.weight - 1.0) * f.duration_us;
  }
  r.average_load = total_us / (major * c.cycle_us);
}

}  // namespace

bool within_budget(const ScheduleReport& r) {
  return r.average_load <= 0.8 && std::all_of(r.cycles.begin(), r.cycles.end(), [](const CycleTimeline& t) { return t.fits; });
}

ScheduleReport analyse_schedule(const ScheduleConfig& c) {
  ScheduleReport r;
  r.frames = build_frames(c);
  analyse_frames(c, r);
  // How many joints fit: the largest count within budget (load grows with every joint).
  for (int n = 1; n <= 32; ++n) {
    ScheduleConfig probe = c;
    probe.joints = n;
    probe.joint_indices.clear();
    probe.joint_nodes.clear();
    ScheduleReport pr;
    pr.frames = build_frames(probe);
    analyse_frames(probe, pr);
    if (!within_budget(pr)) break;
    r.max_joints_within_80_percent = n;
  }
  return r;
}

namespace {
int joints_of(const ScheduleConfig& c) { return c.joint_indices.empty() ? c.joints : static_cast<int>(c.joint_indices.size()); }
}  // namespace

std::string format_schedule(const ScheduleConfig& c, const ScheduleReport& r) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "bus%s%s: %s CAN at %u bit/s%s, %s stuffing; %d joint%s in %s mode%s%s; cycle %.0f us, major frame %d cycles\n",
                c.name.empty() ? "" : " ", c.name.c_str(), c.fd ? "FD" : "classic", c.timing.nominal_bit_rate,
                c.fd ? (" (data phase " + std::to_string(c.timing.data_bit_rate) + " bit/s)").c_str() : "",
                c.timing.stuffing == hal::canopen::StuffingModel::kWorstCase ? "worst-case" : "exact", joints_of(c),
                joints_of(c) == 1 ? "" : "s", c.velocity_mode ? "velocity (CSV)" : "torque (CST)",
                c.navigation ? " + navigation node" : "",
                c.controller ? (" + controller node " + std::to_string(c.controller_node) + " (TPDOs every " +
                                std::to_string(c.telemetry_every) + " SYNCs)").c_str()
                             : "",
                c.cycle_us, c.cycles_per_major);
  out += line;
  if (c.controller)
    out += "the controller node's TPDOs go after compute, with the RPDOs, its SDO replies before it; the on-board computer's\n"
           "sporadic traffic is budgeted as the worst case of one SDO request and one SDO reply (8 bytes each) in\n"
           "every cycle (a goto by RPDO1 + RPDO2 is two 8-byte frames as well); EMCYs are not scheduled\n";
  out += "\nframes (period in cycles; 0 = heartbeat, averaged over its period):\n";
  out += "  name                 COB-ID  bytes  period  cycle   us each\n";
  for (const ScheduledFrame& f : r.frames) {
    if (f.every_cycles == 1 && f.cycle != 0) continue;  // one line per every-cycle frame
    std::snprintf(line, sizeof line, "  %-20s 0x%03X   %5u  %6d  %5s  %8.1f\n", f.name.c_str(), f.cob_id, f.bytes,
                  f.every_cycles, f.every_cycles == 1 ? "all" : (f.cycle < 0 ? "-" : std::to_string(f.cycle + 1).c_str()),
                  f.duration_us);
    out += line;
  }
  out += "\nper-cycle timeline, worst case (us from SYNC start; SYNC counter = cycle; one heartbeat in every cycle):\n";
  out += "  cycle  SYNC end  last TPDO  compute end  last RPDO  busy   load   fits\n";
  for (const CycleTimeline& t : r.cycles) {
    std::snprintf(line, sizeof line, "  %5d  %8.1f  %9.1f  %11.1f  %9.1f  %5.0f  %5.1f%%  %s\n", t.cycle + 1,
                  t.sync_end_us, t.last_tpdo_us, t.compute_end_us, t.last_rpdo_us, t.busy_us,
                  100.0 * t.busy_us / c.cycle_us, t.fits ? "yes" : "NO");
    out += line;
  }
  std::snprintf(line, sizeof line,
                "\naverage load %.2f %% (heartbeats included), peak cycle %.1f %%, compute budget %.0f us\n"
                "joints that fit (average <= 80 %%, every cycle done in time): %d\n",
                100.0 * r.average_load, 100.0 * r.peak_cycle_load, c.compute_us, r.max_joints_within_80_percent);
  out += line;
  return out;
}

}  // namespace ff::tools
