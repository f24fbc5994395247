// The bus layout: sim/buses files load and say what the runs need; the paper's file is the
// default layout; a bad file is an error naming the file and the field; the master's bus
// assignment follows the layout; and each bus's schedule check sees its own nodes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "ff/tools/description/bus_layout.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/fw_process.hpp"
#include "ff/tools/run/schedule_check.hpp"
#include "ff/tools/run/setup.hpp"

namespace {

namespace fs = std::filesystem;
using ff::description::BusLayout;
using ff::description::NodeRole;

const std::string kBuses = std::string(FF_SCENARIOS_DIR) + "/../buses/";

BusLayout load(const std::string& file, int joints) {
  BusLayout l;
  std::string error;
  EXPECT_TRUE(ff::description::load_bus_layout(kBuses + file, joints, l, error)) << error;
  return l;
}

// Writes `text` as a bus file beside the real ones' EDS directory and loads it; returns the error.
std::string error_of(const std::string& text, int joints = 3) {
  const fs::path dir = fs::temp_directory_path() / "ff_bus_layout_test";
  fs::create_directories(dir);
  const fs::path path = dir / "bad.yaml";
  std::ofstream(path) << text;
  BusLayout l;
  std::string error;
  EXPECT_FALSE(ff::description::load_bus_layout(path.string(), joints, l, error)) << text;
  return error;
}

std::string with_eds(const std::string& nodes) {
  const std::string eds = std::string(FF_SCENARIOS_DIR) + "/../eds/cia402_drive.eds";
  std::string out = "sync_period: 0.001\nouter_ratio: 10\nbuses:\n  - name: can0\n    nodes:\n";
  std::size_t at = 0;
  for (std::size_t next; (next = nodes.find(';', at)) != std::string::npos; at = next + 1)
    out += "      - {" + nodes.substr(at, next - at) + ", eds: " + eds + "}\n";
  return out;
}

TEST(BusLayout, ThePaperFileIsTheDefaultLayout) {
  const BusLayout file = load("paper.yaml", 3);
  const BusLayout def = ff::description::default_bus_layout(3);
  const ff::canopen::BusAssignment a = ff::tools::bus_assignment(file, 3), b = ff::tools::bus_assignment(def, 3);
  EXPECT_EQ(a.bus_count, b.bus_count);
  EXPECT_EQ(a.joint_node, b.joint_node);
  EXPECT_EQ(a.joint_bus, b.joint_bus);
  EXPECT_EQ(a.nav_node, b.nav_node);
  EXPECT_EQ(a.nav_bus, b.nav_bus);
  EXPECT_EQ(a.fd_buses, b.fd_buses);
  EXPECT_EQ(file.timeouts.heartbeat_ms, def.timeouts.heartbeat_ms);
  EXPECT_EQ(file.timeouts.heartbeat_consumer_ms, def.timeouts.heartbeat_consumer_ms);
  EXPECT_EQ(file.timeouts.sdo_ms, def.timeouts.sdo_ms);
  EXPECT_EQ(file.timeouts.boot_ms, def.timeouts.boot_ms);
  EXPECT_EQ(file.timeouts.enable_ms, def.timeouts.enable_ms);
}

TEST(BusLayout, ThreeClassicBusesAndOneFdBus) {
  const BusLayout three = load("arm7_three_classic.yaml", 7);
  ASSERT_EQ(three.buses.size(), 3u);
  EXPECT_EQ(three.bus_of_joint(0), 0);
  EXPECT_EQ(three.bus_of_joint(4), 1);
  EXPECT_EQ(three.bus_of_joint(6), 2);
  EXPECT_EQ(three.bus_of_navigation(), 0);
  EXPECT_EQ(three.buses[2].interface, "vcan2");
  const ff::canopen::BusAssignment a = ff::tools::bus_assignment(three, 7);
  EXPECT_EQ(a.bus_count, 3);
  EXPECT_EQ(a.joint_bus[5], 2);
  EXPECT_EQ(a.fd_buses, 0);
  const BusLayout fd = load("arm7_fd.yaml", 7);
  ASSERT_EQ(fd.buses.size(), 1u);
  EXPECT_TRUE(fd.buses[0].fd);
  EXPECT_EQ(fd.buses[0].data_bit_rate, 5000000u);
  EXPECT_EQ(ff::tools::bus_assignment(fd, 7).fd_buses, 1);
}

TEST(BusLayout, BadFilesNameTheFileAndTheField) {
  EXPECT_NE(error_of(with_eds("id: 1, role: joint1;id: 1, role: joint2;id: 3, role: joint3;")).find("node-id 1 of joint2 is already taken by joint1"),
            std::string::npos);
  EXPECT_NE(error_of(with_eds("id: 1, role: joint1;id: 2, role: joint2;")).find("joint3 is on no bus"), std::string::npos);
  EXPECT_NE(error_of(with_eds("id: 1, role: joint1;id: 2, role: joint9;id: 3, role: joint3;")).find("buses[0].nodes[1].role"),
            std::string::npos);
  EXPECT_NE(error_of(with_eds("id: 128, role: joint1;id: 2, role: joint2;id: 3, role: joint3;")).find("buses[0].nodes[0].id"),
            std::string::npos);
  EXPECT_NE(error_of(with_eds("id: 1, role: joint1;id: 2, role: joint2;id: 3, role: joint3;id: 2, role: navigation;"))
                .find("already taken"), std::string::npos);
  std::string fd_without_rate = with_eds("id: 1, role: joint1;id: 2, role: joint2;id: 3, role: joint3;");
  fd_without_rate.replace(fd_without_rate.find("    nodes:"), 0, "    fd: true\n");
  EXPECT_NE(error_of(fd_without_rate).find("data_bit_rate"), std::string::npos);
  EXPECT_NE(error_of("sync_period: 0.001\nouter_ratio: 10\nbuses:\n  - name: can0\n    nodes:\n      - {id: 1, role: joint1, eds: nowhere.eds}\n")
                .find("buses[0].nodes[0].eds': no such file"), std::string::npos);
  const std::string e = error_of("sync_period: 0.001\nouter_ratio: 10\nbusses: []\n");
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown field 'busses'"), std::string::npos) << e;
}

// Per bus, the schedule check sees that bus's joints: three classic buses fit the 7-joint arm,
// one classic bus does not.
TEST(BusLayout, EachBusIsCheckedWithItsOwnNodes) {
  ff::description::Scenario s;
  s.source_file = "arm7.yaml";
  s.bus = load("arm7_three_classic.yaml", 7);
  std::string error;
  EXPECT_TRUE(ff::tools::check_bus_schedule(s, ff::description::Mode::kVelocity, 100.0, error)) << error;
  const ff::tools::ScheduleConfig c = ff::tools::schedule_of_bus(s.bus, 1, true, 100.0);
  EXPECT_EQ(c.joints, 3);
  EXPECT_FALSE(c.navigation);
  EXPECT_EQ(c.joint_nodes, (std::vector<std::uint8_t>{3, 4, 5}));
  s.bus = ff::description::default_bus_layout(7);
  EXPECT_FALSE(ff::tools::check_bus_schedule(s, ff::description::Mode::kVelocity, 100.0, error));
  EXPECT_NE(error.find("bus can0"), std::string::npos) << error;
  EXPECT_NE(error.find("at most 3 joints"), std::string::npos) << error;
}

// ---------------------------------------------------------------- the controller's own node

const std::string kFixture = std::string(FF_TEST_FIXTURE_DIR) + "/controller_node/";
const std::string kControllerEds = std::string(FF_TEST_FIXTURE_DIR) + "/../../sim/eds/freefloat_controller.eds";

// The paper bus with nodes `extra` ("id: 40, role: controller;" ...) added, the controller's EDS
// being the fixture one.
std::string paper_with(const std::string& extra) {
  std::string nodes = "id: 1, role: joint1;id: 2, role: joint2;id: 3, role: joint3;id: 32, role: navigation;";
  std::string text = with_eds(nodes + extra);
  return text;
}

TEST(BusLayout, TheControllerRoleIsParsedWithItsTelemetryRate) {
  BusLayout l;
  std::string error;
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc.yaml", 3, l, error)) << error;
  const ff::description::BusNode* node = l.controller_node();
  ASSERT_NE(node, nullptr);
  EXPECT_EQ(node->id, 40);
  EXPECT_EQ(node->role, NodeRole::kController);
  EXPECT_EQ(node->telemetry_every, 10);  // the default
  EXPECT_EQ(node->eds, fs::path(kControllerEds).lexically_normal().string());
  EXPECT_EQ(l.bus_of_controller(), 0);
  EXPECT_EQ(l.navigation_node()->id, 32);  // the other roles are unchanged
  EXPECT_EQ(l.joint_node(2)->id, 3);
  EXPECT_EQ(ff::description::default_bus_layout(3).controller_node(), nullptr);
  EXPECT_EQ(ff::description::default_bus_layout(3).bus_of_controller(), -1);

  // Given, on the second bus.
  const fs::path dir = fs::temp_directory_path() / "ff_bus_layout_test";
  fs::create_directories(dir);
  const fs::path path = dir / "two.yaml";
  const std::string drive = std::string(FF_SCENARIOS_DIR) + "/../eds/cia402_drive.eds";
  std::ofstream(path) << "sync_period: 0.001\nouter_ratio: 10\nbuses:\n"
                         "  - name: can0\n    nodes:\n"
                         "      - {id: 1, role: joint1, eds: " << drive << "}\n"
                         "  - name: can1\n    nodes:\n"
                         "      - {id: 2, role: joint2, eds: " << drive << "}\n"
                         "      - {id: 5, role: controller, telemetry_every: 5, eds: " << kControllerEds << "}\n";
  ASSERT_TRUE(ff::description::load_bus_layout(path.string(), 2, l, error)) << error;
  ASSERT_NE(l.controller_node(), nullptr);
  EXPECT_EQ(l.controller_node()->telemetry_every, 5);
  EXPECT_EQ(l.bus_of_controller(), 1);
  EXPECT_EQ(l.navigation_node(), nullptr);
}

TEST(BusLayout, ControllerNodeErrorsNameTheField) {
  // Twice.
  std::string e = error_of(paper_with("id: 40, role: controller;id: 41, role: controller;"));
  EXPECT_NE(e.find("the controller node appears more than once"), std::string::npos) << e;
  // telemetry_every out of range, or on another role.
  e = error_of(paper_with("id: 40, role: controller, telemetry_every: 0;"));
  EXPECT_NE(e.find("buses[0].nodes[4].telemetry_every' is 0, must be an integer in [1, 240]"), std::string::npos) << e;
  e = error_of(paper_with("id: 40, role: controller, telemetry_every: 241;"));
  EXPECT_NE(e.find("buses[0].nodes[4].telemetry_every' is 241"), std::string::npos) << e;
  e = error_of(paper_with("id: 40, role: controller, telemetry_every: 2.5;"));
  EXPECT_NE(e.find("telemetry_every"), std::string::npos) << e;
  e = error_of(with_eds("id: 1, role: joint1, telemetry_every: 10;id: 2, role: joint2;id: 3, role: joint3;"));
  EXPECT_NE(e.find("buses[0].nodes[0].telemetry_every' is only allowed on the controller role"), std::string::npos) << e;
  e = error_of(paper_with("id: 40, role: navigation, telemetry_every: 10;"));
  EXPECT_NE(e.find("only allowed on the controller role"), std::string::npos) << e;
  // Node-id collisions: with a joint, with the navigation node, with its second id (id + 1).
  e = error_of(paper_with("id: 2, role: controller;"));
  EXPECT_NE(e.find("node-id 2 of controller is already taken by joint2"), std::string::npos) << e;
  e = error_of(paper_with("id: 32, role: controller;"));
  EXPECT_NE(e.find("node-id 32 of controller is already taken by navigation"), std::string::npos) << e;
  e = error_of(paper_with("id: 33, role: controller;"));
  EXPECT_NE(e.find("node-id 33 of controller is already taken by navigation"), std::string::npos) << e;
  // The controller first, the navigation node's second id on it.
  e = error_of(with_eds("id: 1, role: joint1;id: 2, role: joint2;id: 3, role: joint3;id: 33, role: controller;id: 32, role: navigation;"));
  EXPECT_NE(e.find("node-id 33 of navigation is already taken by controller"), std::string::npos) << e;
  // An unknown role still lists the roles there are.
  e = error_of(paper_with("id: 40, role: obc;"));
  EXPECT_NE(e.find("navigation or controller"), std::string::npos) << e;
}

// The controller's ControllerConfig::node follows the layout; without a controller node it is off.
TEST(BusLayout, SetupFillsTheControllerNode) {
  ff::description::Scenario s;
  s.rates.inner_period = 0.001;
  s.rates.outer_period = 0.01;
  s.bus = ff::description::default_bus_layout(3);
  ff::app::BusNodeConfig n = ff::tools::bus_node_config(s.bus);
  EXPECT_EQ(n.node_id, 0);
  std::string error;
  BusLayout l;
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc.yaml", 3, l, error)) << error;
  l.timeouts.heartbeat_ms = 250;
  l.buses[0].nodes[4].telemetry_every = 20;
  n = ff::tools::bus_node_config(l);
  EXPECT_EQ(n.node_id, 40);
  EXPECT_EQ(n.bus, 0);
  EXPECT_EQ(n.heartbeat_ms, 250);
  EXPECT_EQ(n.telemetry_every, 20);
  EXPECT_EQ(n.serial, 0u);
  // The same through controller_config(), as every transport builds the controller.
  s.bus = l;
  const ff::app::ControllerConfig<3> c = ff::tools::controller_config<3>(s, ff::description::Mode::kVelocity,
                                                                        ff::description::VelocityDrive::kIdeal);
  EXPECT_EQ(c.node.node_id, 40);
  EXPECT_EQ(c.node.heartbeat_ms, 250);
  EXPECT_EQ(c.node.telemetry_every, 20);
  s.bus = ff::description::default_bus_layout(3);
  EXPECT_EQ((ff::tools::controller_config<3>(s, ff::description::Mode::kVelocity, ff::description::VelocityDrive::kIdeal).node.node_id),
            0);
}

const ff::tools::ScheduledFrame* frame(const ff::tools::ScheduleReport& r, const std::string& name, int cycle) {
  for (const ff::tools::ScheduledFrame& f : r.frames)
    if (f.name == name && f.cycle == cycle) return &f;
  return nullptr;
}

int count(const ff::tools::ScheduleReport& r, const std::string& name) {
  int n = 0;
  for (const ff::tools::ScheduledFrame& f : r.frames) n += f.name == name ? 1 : 0;
  return n;
}

// The schedule of a bus with the controller node: its four TPDOs in the cycles of their SYNC start
// values (3..6) after compute, its heartbeat averaged, and one SDO request and reply in every cycle.
TEST(BusLayout, TheScheduleCarriesTheControllerNode) {
  BusLayout l;
  std::string error;
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc.yaml", 3, l, error)) << error;
  const ff::tools::ScheduleConfig c = ff::tools::schedule_of_bus(l, 0, true, 100.0);
  EXPECT_TRUE(c.controller);
  EXPECT_EQ(c.controller_node, 40);
  EXPECT_EQ(c.telemetry_every, 10);
  EXPECT_EQ(c.joints, 3);  // the controller is no joint
  EXPECT_EQ(c.joint_nodes, (std::vector<std::uint8_t>{1, 2, 3}));
  const ff::tools::ScheduleConfig paper = ff::tools::schedule_of_bus(ff::description::default_bus_layout(3), 0, true, 100.0);
  EXPECT_FALSE(paper.controller);

  const ff::tools::ScheduleReport r = ff::tools::analyse_schedule(c);
  const ff::tools::ScheduleReport base = ff::tools::analyse_schedule(paper);
  for (int k = 0; k < 4; ++k) {
    const std::string name = "controller TPDO" + std::to_string(k + 1);
    EXPECT_EQ(count(r, name), 1) << name;
    const ff::tools::ScheduledFrame* f = frame(r, name, 2 + k);  // SYNC counter 3 + k
    ASSERT_NE(f, nullptr) << name;
    EXPECT_EQ(f->cob_id, 0x180u + 0x100u * static_cast<unsigned>(k) + 40u);
    EXPECT_EQ(f->bytes, 8);
    EXPECT_EQ(f->every_cycles, 10);
    EXPECT_TRUE(f->from_master);  // after compute
  }
  EXPECT_EQ(count(r, "OBC SDO request"), 10);
  EXPECT_EQ(count(r, "controller SDO reply"), 10);
  ASSERT_NE(frame(r, "OBC SDO request", 0), nullptr);
  EXPECT_EQ(frame(r, "OBC SDO request", 0)->cob_id, 0x628u);
  EXPECT_FALSE(frame(r, "OBC SDO request", 0)->from_master);  // asynchronous: among the nodes' replies
  ASSERT_NE(frame(r, "controller SDO reply", 9), nullptr);
  EXPECT_EQ(frame(r, "controller SDO reply", 9)->cob_id, 0x5A8u);
  EXPECT_FALSE(frame(r, "controller SDO reply", 9)->from_master);  // answered as read, before compute
  ASSERT_NE(frame(r, "controller heartbeat", -1), nullptr);
  EXPECT_EQ(frame(r, "controller heartbeat", -1)->cob_id, 0x728u);
  EXPECT_EQ(frame(r, "controller heartbeat", -1)->every_cycles, 0);

  // The load it adds: 4 TPDOs and 2 x 10 SDO frames of 8 bytes per major frame, a heartbeat per 100 ms.
  const double d8 = frame(r, "controller TPDO1", 2)->duration_us;
  const double d1 = frame(r, "controller heartbeat", -1)->duration_us;
  EXPECT_NEAR(r.average_load - base.average_load, (24 * d8) / 10000.0 + d1 / 100000.0, 1e-12);
  // Cycle 3 (TPDO1's) ends three 8-byte frames later than the paper bus's: the request and the
  // reply before compute, the TPDO after it; cycle 1 two (no TPDO).
  EXPECT_NEAR(r.cycles[2].last_rpdo_us - base.cycles[2].last_rpdo_us, 3 * d8, 1e-9);
  EXPECT_NEAR(r.cycles[2].last_tpdo_us - base.cycles[2].last_tpdo_us, 2 * d8, 1e-9);
  EXPECT_NEAR(r.cycles[0].last_rpdo_us - base.cycles[0].last_rpdo_us, 2 * d8, 1e-9);
  const std::string text = ff::tools::format_schedule(c, r);
  EXPECT_NE(text.find("+ controller node 40 (TPDOs every 10 SYNCs)"), std::string::npos) << text;
  EXPECT_NE(text.find("one SDO request and one SDO reply (8 bytes each) in\nevery cycle"), std::string::npos) << text;
  EXPECT_NE(text.find("controller TPDO4     0x4A8       8      10      6"), std::string::npos) << text;
  EXPECT_EQ(ff::tools::format_schedule(paper, base).find("controller"), std::string::npos);
}

// Other TPDO rates: a period dividing the major frame repeats within it; one that does not is listed
// in every cycle it can fall in, weighted so that the average counts 10/7 transmissions per frame.
TEST(BusLayout, ControllerTpdoPeriodsOtherThanTheMajorFrame) {
  ff::tools::ScheduleConfig c;
  c.controller = true;
  c.controller_node = 40;
  c.telemetry_every = 5;
  ff::tools::ScheduleReport r = ff::tools::analyse_schedule(c);
  EXPECT_EQ(count(r, "controller TPDO1"), 2);
  EXPECT_NE(frame(r, "controller TPDO1", 2), nullptr);
  EXPECT_NE(frame(r, "controller TPDO1", 7), nullptr);
  EXPECT_NE(frame(r, "controller TPDO4", 0), nullptr);  // start 6: cycles 6 and 1 (0-based 5, 0)
  EXPECT_NE(frame(r, "controller TPDO4", 5), nullptr);
  c.telemetry_every = 20;
  r = ff::tools::analyse_schedule(c);
  ASSERT_EQ(count(r, "controller TPDO2"), 1);
  EXPECT_DOUBLE_EQ(frame(r, "controller TPDO2", 3)->weight, 0.5);
  c.telemetry_every = 7;
  r = ff::tools::analyse_schedule(c);
  EXPECT_EQ(count(r, "controller TPDO3"), 10);
  double per_major = 0.0;
  for (const ff::tools::ScheduledFrame& f : r.frames)
    if (f.name == "controller TPDO3") per_major += f.weight;
  EXPECT_NEAR(per_major, 10.0 / 7.0, 1e-12);
  // The average load sees 10/7 transmissions of each, the same as 1/7 of a frame in every cycle.
  ff::tools::ScheduleConfig every_cycle = c;
  every_cycle.telemetry_every = 1;
  const ff::tools::ScheduleReport all = ff::tools::analyse_schedule(every_cycle);
  const double d8 = frame(r, "controller TPDO3", 0)->duration_us;
  EXPECT_NEAR(all.average_load - r.average_load, 4 * 10 * d8 * (1.0 - 1.0 / 7.0) / 10000.0, 1e-12);
}

// The paper bus is full: at worst-case stuffing its average load is 79.9 %, so the controller node
// on it (+5.5 % of TPDOs and heartbeat, +27 % of SDO budget) does not fit; the node on a bus of its
// own does, and the run check says which bus and which nodes.
TEST(BusLayout, ScheduleCheckWithTheControllerNode) {
  ff::description::Scenario s;
  s.source_file = "paper_obc.yaml";
  std::string error;
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc.yaml", 3, s.bus, error)) << error;
  EXPECT_FALSE(ff::tools::check_bus_schedule(s, ff::description::Mode::kVelocity, 100.0, error));
  EXPECT_NE(error.find("3 joints, the navigation node and the controller node in velocity"), std::string::npos) << error;
  EXPECT_FALSE(ff::tools::check_bus_schedule(s, ff::description::Mode::kTorque, 100.0, error));
  // The controller node alone on a second bus.
  ff::description::BusSpec obc;
  obc.name = "can1";
  obc.nodes.push_back(s.bus.buses[0].nodes.back());
  s.bus.buses[0].nodes.pop_back();
  s.bus.buses.push_back(obc);
  error.clear();
  EXPECT_TRUE(ff::tools::check_bus_schedule(s, ff::description::Mode::kVelocity, 100.0, error)) << error;
  EXPECT_TRUE(ff::tools::check_bus_schedule(s, ff::description::Mode::kTorque, 100.0, error)) << error;
  const ff::tools::ScheduleConfig c1 = ff::tools::schedule_of_bus(s.bus, 1, true, 100.0);
  EXPECT_TRUE(c1.controller);
  EXPECT_EQ(c1.joints, 0);
  EXPECT_FALSE(c1.navigation);
  EXPECT_FALSE(ff::tools::schedule_of_bus(s.bus, 0, true, 100.0).controller);
}

// sim/scenarios/paper_obc.yaml, the on-board computer's run (tests/vcan/onboard_computer.py): the
// controller node alone on the platform bus (bus 0) and the paper bus as the arm bus fit the
// schedule in both modes; no path and no timeline (the bus commands the arm); one degraded fault.
TEST(BusLayout, TheOnBoardComputerScenarioFitsTheSchedule) {
  ff::description::Scenario s;
  std::string error;
  ASSERT_TRUE(ff::description::load_scenario(std::string(FF_SCENARIOS_DIR) + "/paper_obc.yaml", s, error)) << error;
  ASSERT_EQ(s.bus.buses.size(), 2u);
  ASSERT_EQ(s.bus.buses[0].nodes.size(), 1u);
  EXPECT_EQ(s.bus.buses[0].nodes[0].role, ff::description::NodeRole::kController);
  const ff::app::BusNodeConfig node = ff::tools::bus_node_config(s.bus);
  EXPECT_EQ(node.node_id, 40);
  EXPECT_EQ(node.bus, 0);
  EXPECT_EQ(s.bus.bus_of_joint(0), 1);
  EXPECT_TRUE(s.commands.empty());
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_LT(s.faults[0].at_s, s.duration);
  EXPECT_TRUE(ff::tools::check_bus_schedule(s, ff::description::Mode::kVelocity, 100.0, error)) << error;
  EXPECT_TRUE(ff::tools::check_bus_schedule(s, ff::description::Mode::kTorque, 100.0, error)) << error;
}

bool passes(const std::vector<ff::hal::CanFilter>& filters, std::uint32_t id) {
  for (const ff::hal::CanFilter& f : filters)
    if (f.matches(id)) return true;
  return false;
}

// The master's SocketCAN filters: on the controller node's bus also NMT, the node's SDO requests,
// RPDO1 and RPDO2; nothing else of it, and nothing of it on another bus or without the node.
TEST(BusLayout, MasterFiltersTakeTheControllerNodesFrames) {
  BusLayout l;
  std::string error;
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc.yaml", 3, l, error)) << error;
  const ff::canopen::BusAssignment a = ff::tools::bus_assignment(l, 3);
  const ff::app::BusNodeConfig node = ff::tools::bus_node_config(l);
  const std::vector<ff::hal::CanFilter> f = ff::tools::master_filters(a, 3, true, node, 0);
  for (const std::uint32_t id : {0x000u, 0x628u, 0x228u, 0x328u, 0x181u, 0x583u, 0x1A0u, 0x720u})
    EXPECT_TRUE(passes(f, id)) << std::hex << id;
  for (const std::uint32_t id : {0x428u, 0x528u, 0x5A8u, 0x1A8u, 0x728u, 0x080u, 0x629u, 0x201u})
    EXPECT_FALSE(passes(f, id)) << std::hex << id;
  // Without the node: the paper filters, no NMT.
  const std::vector<ff::hal::CanFilter> paper =
      ff::tools::master_filters(a, 3, true, ff::tools::bus_node_config(ff::description::default_bus_layout(3)), 0);
  EXPECT_EQ(paper.size() + 4, f.size());
  EXPECT_FALSE(passes(paper, 0x000));
  EXPECT_FALSE(passes(paper, 0x628));
  // The node on a bus of its own: only there.
  ASSERT_TRUE(ff::description::load_bus_layout(kFixture + "paper_obc_own_bus.yaml", 3, l, error)) << error;
  const ff::canopen::BusAssignment two = ff::tools::bus_assignment(l, 3);
  const ff::app::BusNodeConfig own = ff::tools::bus_node_config(l);
  EXPECT_EQ(own.bus, 1);
  const std::vector<ff::hal::CanFilter> can0 = ff::tools::master_filters(two, 3, true, own, 0);
  const std::vector<ff::hal::CanFilter> can1 = ff::tools::master_filters(two, 3, true, own, 1);
  EXPECT_FALSE(passes(can0, 0x628));
  EXPECT_FALSE(passes(can0, 0x000));
  EXPECT_EQ(can1.size(), 4u);
  for (const std::uint32_t id : {0x000u, 0x628u, 0x228u, 0x328u}) EXPECT_TRUE(passes(can1, id)) << std::hex << id;
  EXPECT_FALSE(passes(can1, 0x181));
}

}  // namespace
