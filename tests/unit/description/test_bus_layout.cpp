// The bus layout: sim/buses files load and say what the runs need; the paper's file is the
// default layout; a bad file is an error naming the file and the field; the master's bus
// assignment follows the layout; and each bus's schedule check sees its own nodes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "ff/tools/description/bus_layout.hpp"
#include "ff/tools/description/scenario.hpp"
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

}  // namespace
