// check_bus_layout() / check_node(): the paper layout with the EDS files of sim/eds passes in both
// input modes and with 7 joints; each rule catches its violation (fixture EDS files: sim/eds's drive
// with one change, written to a temporary folder; fixture layouts built by hand).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "bus_layouts.hpp"
#include "ff/tools/description/bus_check.hpp"

namespace fd = ff::description;
using ff::hal::CommandMode;

namespace {

const std::string kEdsDir = FF_EDS_DIR;

std::string joined(const std::vector<std::string>& problems) {
  std::string s;
  for (const std::string& p : problems) s += p + "\n";
  return s;
}

#define EXPECT_PROBLEM(problems, part)                                                                      \
  EXPECT_NE(joined(problems).find(part), std::string::npos) << "'" << (part) << "' not among:\n" << joined(problems)

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class BusCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ff-buscheck-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    drive_text_ = read(kEdsDir + "/cia402_drive.eds");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The drive's EDS with `from` replaced by `to` (each must occur), as a file.
  std::string drive_eds_with(const std::vector<std::pair<std::string, std::string>>& edits) {
    std::string t = drive_text_;
    for (const auto& [from, to] : edits) {
      const std::size_t at = t.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) t.replace(at, from.size(), to);
    }
    const std::string path = (dir_ / ("fixture" + std::to_string(++files_) + ".eds")).string();
    std::ofstream(path) << t;
    return path;
  }

  // The paper layout whose joint `joint` uses the EDS at `path`, checked.
  std::vector<std::string> check_with(const std::string& path, CommandMode mode = CommandMode::kVelocity, int joint = 1) {
    fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
    l.buses[0].nodes[static_cast<std::size_t>(joint)].eds = path;
    std::vector<std::string> problems;
    EXPECT_FALSE(fd::check_bus_layout(l, 3, fd::StartupOptions{mode}, problems));
    return problems;
  }

  std::filesystem::path dir_;
  std::string drive_text_;
  int files_ = 0;
};

TEST_F(BusCheck, ThePaperLayoutPassesInBothModesAndWithSevenJoints) {
  for (const int joints : {3, 7}) {
    for (const CommandMode mode : {CommandMode::kVelocity, CommandMode::kTorque}) {
      std::vector<std::string> problems;
      EXPECT_TRUE(fd::check_bus_layout(ff::test::paper_bus_layout(joints, kEdsDir), joints, fd::StartupOptions{mode}, problems))
          << joined(problems);
    }
  }
}

TEST_F(BusCheck, ThePlanIsTheMastersConfigurationSequence) {
  const auto plans = fd::plan_startup(ff::test::paper_bus_layout(3, kEdsDir), 3, fd::StartupOptions{CommandMode::kTorque});
  ASSERT_EQ(plans.size(), 4u);
  EXPECT_EQ(plans[0].node.id, 1);
  EXPECT_EQ(plans[3].node.id, 32);
  ASSERT_EQ(plans[0].steps.size(), 31u);  // 4, TPDO1 7, TPDO2 8 (with the SYNC start value), RPDO1 6, RPDO2 6
  EXPECT_EQ(plans[0].steps[0], (fd::StartupSdo{1, 0x1000, 0, 0, 0x0192, 0xFFFF}));
  EXPECT_EQ(plans[0].steps[1], (fd::StartupSdo{1, 0x6060, 0, 1, 10, 0}));
  EXPECT_EQ(plans[2].pdos[1].name, "TPDO2");
  ASSERT_EQ(plans[3].steps.size(), 2u);
  EXPECT_EQ(plans[3].steps[1], (fd::StartupSdo{32, 0x1017, 0, 2, 100, 0}));
}

TEST_F(BusCheck, AMissingObject) {
  // 0x6076 renamed to a manufacturer object 0x2000: the file has no 0x6076.
  const std::string simple = drive_eds_with({{"18=0x6076\n19=0x6077\n20=0x60FF\n21=0x6502", "18=0x6077\n19=0x60FF\n20=0x6502"},
                                             {"SupportedObjects=21", "SupportedObjects=20"},
                                             {"[6076]\nParameterName=Motor rated torque", "[2000]\nParameterName=Motor rated torque"},
                                             {"[ManufacturerObjects]\nSupportedObjects=0", "[ManufacturerObjects]\nSupportedObjects=1\n1=0x2000"}});
  const auto problems = check_with(simple);
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x6076:00 is not in " + simple + ", but the master writes it");
}

TEST_F(BusCheck, ANonMappableMappedObject) {
  const std::string path = drive_eds_with({{"[606C]\nParameterName=Velocity actual value\nObjectType=0x7\nDataType=0x0004\n"
                                            "AccessType=ro\nDefaultValue=0\nPDOMapping=1",
                                            "[606C]\nParameterName=Velocity actual value\nObjectType=0x7\nDataType=0x0004\n"
                                            "AccessType=ro\nDefaultValue=0\nPDOMapping=0"}});
  EXPECT_PROBLEM(check_with(path), "can0: node 2 (joint2): TPDO1 maps 0x606C:00, which the EDS does not allow in a PDO (PDOMapping=0)");
}

TEST_F(BusCheck, AReadOnlyRpdoObject) {
  const std::string path = drive_eds_with({{"[6071]\nParameterName=Target torque\nObjectType=0x7\nDataType=0x0003\nAccessType=rw",
                                            "[6071]\nParameterName=Target torque\nObjectType=0x7\nDataType=0x0003\nAccessType=ro"}});
  EXPECT_PROBLEM(check_with(path, CommandMode::kTorque), "can0: node 2 (joint2): RPDO1 maps 0x6071:00, which is ro: an RPDO needs a writable object");
  std::vector<std::string> velocity;  // in CSV, 0x6071 is not used
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  l.buses[0].nodes[1].eds = path;
  EXPECT_TRUE(fd::check_bus_layout(l, 3, fd::StartupOptions{CommandMode::kVelocity}, velocity)) << joined(velocity);
}

TEST_F(BusCheck, AnRwwObjectInATpdoAndAWrongLength) {
  const std::string path = drive_eds_with({{"[6041]\nParameterName=Statusword\nObjectType=0x7\nDataType=0x0006\nAccessType=ro",
                                            "[6041]\nParameterName=Statusword\nObjectType=0x7\nDataType=0x0007\nAccessType=rww"}});
  const auto problems = check_with(path);
  EXPECT_PROBLEM(problems, "TPDO1 maps 0x6041:00, which is rww: a TPDO needs a readable object");
  EXPECT_PROBLEM(problems, "TPDO1 maps 0x6041:00 with 16 bits, the EDS DataType is UNSIGNED32 (32 bits)");
}

TEST_F(BusCheck, AReadOnlyConfiguredObjectAndAValueBeyondTheLimits) {
  const std::string path = drive_eds_with({{"[6076]\nParameterName=Motor rated torque\nObjectType=0x7\nDataType=0x0007\nAccessType=rw",
                                            "[6076]\nParameterName=Motor rated torque\nObjectType=0x7\nDataType=0x0007\nAccessType=ro"},
                                           {"LowLimit=9\nHighLimit=10", "LowLimit=9\nHighLimit=9"}});
  const auto problems = check_with(path, CommandMode::kTorque);
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x6076:00 is ro in the EDS, but the master writes it");
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x6060:00: the master writes 10, outside the EDS limits [9, 9]");
}

TEST_F(BusCheck, TheWrongDeviceForARole) {
  const auto problems = check_with(kEdsDir + "/navigation_node.eds");
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x1000:00: the EDS default 0x00000000 does not match what the master expects, "
                           "0x00000192 under the mask 0x0000FFFF");
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x6060:00 is not in");
  EXPECT_PROBLEM(problems, "can0: node 2 (joint2): 0x6041:00 is not in " + kEdsDir + "/navigation_node.eds, but the master reads it");
}

TEST_F(BusCheck, AMappingLongerThanTheFrame) {
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  fd::Eds eds;
  std::string error;
  ASSERT_TRUE(fd::load_eds(kEdsDir + "/cia402_drive.eds", eds, error)) << error;
  auto plans = fd::plan_startup(l, 3, fd::StartupOptions{});
  fd::NodePlan& p = plans[0];
  p.pdos[0].entries = {0x60640020, 0x606C0020, 0x60410010};  // 10 bytes
  std::vector<std::string> classic;
  fd::check_node(p, eds, classic);
  EXPECT_PROBLEM(classic, "can0: node 1 (joint1): TPDO1 maps 10 bytes, more than the 8 bytes of a classic CAN frame");
  p.fd = true;
  std::vector<std::string> fd_frame;
  fd::check_node(p, eds, fd_frame);
  EXPECT_TRUE(fd_frame.empty()) << joined(fd_frame);
  p.pdos[0].entries.assign(17, 0x60640020);  // 68 bytes
  fd::check_node(p, eds, fd_frame);
  EXPECT_PROBLEM(fd_frame, "TPDO1 maps 68 bytes, more than the 64 bytes of a CAN FD frame");
}

TEST_F(BusCheck, NodeIds) {
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  l.buses[0].nodes[1].id = 1;
  std::vector<std::string> twice;
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, twice));
  EXPECT_PROBLEM(twice, "node-id 1 is used twice: by can0: node 1 (joint1) and by can0: node 1 (joint2)");

  fd::BusLayout two = ff::test::paper_bus_layout(3, kEdsDir);
  fd::BusSpec can1;
  can1.name = "can1";
  can1.nodes.push_back(two.buses[0].nodes[2]);
  can1.nodes[0].id = 33;  // the navigation node's fifth frame is TPDO1 of node 33
  two.buses[0].nodes.erase(two.buses[0].nodes.begin() + 2);
  two.buses.push_back(can1);
  std::vector<std::string> fifth;
  EXPECT_FALSE(fd::check_bus_layout(two, 3, {}, fifth));
  EXPECT_PROBLEM(fifth, "node-id 33 is used twice: by can0: node 32 (navigation)'s fifth frame (TPDO1 of node-id + 1) and by "
                        "can1: node 33 (joint3)");

  fd::BusLayout range = ff::test::paper_bus_layout(3, kEdsDir);
  range.buses[0].nodes[0].id = 0;
  range.buses[0].nodes[3].id = 127;
  std::vector<std::string> outside;
  EXPECT_FALSE(fd::check_bus_layout(range, 3, {}, outside));
  EXPECT_PROBLEM(outside, "can0: node 0 (joint1): node-id outside 1..127");
  EXPECT_PROBLEM(outside, "can0: node 127 (navigation): the navigation node also uses node-id + 1 (128), outside 1..127");
}

TEST_F(BusCheck, EachJointOnceAndTheEdsFiles) {
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  l.buses[0].nodes[2].joint = 1;  // joint2 twice, joint3 missing
  l.buses[0].nodes[0].eds.clear();
  l.buses[0].nodes.push_back({40, fd::NodeRole::kNavigation, -1, (dir_ / "missing.eds").string()});
  std::vector<std::string> problems;
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "joint2 is on 2 nodes, must be on exactly one");
  EXPECT_PROBLEM(problems, "joint3 is on 0 nodes, must be on exactly one");
  EXPECT_PROBLEM(problems, "there are 2 navigation nodes, at most one is allowed");
  EXPECT_PROBLEM(problems, "can0: node 1 (joint1): names no EDS file");
  l.buses[0].nodes.pop_back();
  l.buses[0].nodes[3].eds = (dir_ / "missing.eds").string();
  problems.clear();
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "can0: node 32 (navigation): its EDS does not load: " + (dir_ / "missing.eds").string() +
                               ": cannot open the file");
}

// The controller's own node: no start-up plan (the master does not configure it), its EDS's TPDO
// mappings checked, at most one of it, its node-id in the uniqueness rule.
TEST_F(BusCheck, TheControllerNode) {
  const std::string fixture = std::string(FF_EDS_DIR) + "/freefloat_controller.eds";
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  l.buses[0].nodes.push_back({40, fd::NodeRole::kController, -1, fixture, 10});
  std::vector<std::string> problems;
  EXPECT_TRUE(fd::check_bus_layout(l, 3, {}, problems)) << joined(problems);
  EXPECT_TRUE(fd::check_bus_layout(l, 3, fd::StartupOptions{CommandMode::kTorque}, problems)) << joined(problems);
  const std::vector<fd::NodePlan> plans = fd::plan_startup(l, 3, {});
  ASSERT_EQ(plans.size(), 4u);  // three joints and the navigation node
  for (const fd::NodePlan& p : plans) EXPECT_NE(p.node.role, fd::NodeRole::kController);
  EXPECT_EQ(fd::startup_table_header(l, 3, {}, "x"),
            fd::startup_table_header(ff::test::paper_bus_layout(3, kEdsDir), 3, {}, "x"));
  EXPECT_EQ(fd::role_name(l.buses[0].nodes.back()), "controller");

  // A TPDO mapping of 7 bytes, a mapped object the EDS lacks, a mapping record missing.
  std::string text = read(fixture);
  const auto edit = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  };
  edit("DefaultValue=0x21000408", "DefaultValue=0x21000400");  // TPDO4's last entry: 0 bits
  edit("DefaultValue=0x21010120", "DefaultValue=0x21090120");  // TPDO2 maps 0x2109:01
  const std::string broken = (dir_ / "controller.eds").string();
  std::ofstream(broken) << text;
  l.buses[0].nodes.back().eds = broken;
  problems.clear();
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "can0: node 40 (controller): TPDO4 (0x1A03:00) maps 56 bits, the controller node's TPDOs are 8 bytes");
  EXPECT_PROBLEM(problems, "can0: node 40 (controller): TPDO2 maps 0x2109:01, which is not in");
  EXPECT_EQ(problems.size(), 3u) << joined(problems);  // and TPDO4's entry of 0 bits is not its DataType's
  l.buses[0].nodes.back().eds = kEdsDir + "/navigation_node.eds";  // no TPDO mappings at all
  problems.clear();
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "can0: node 40 (controller): TPDO1: 0x1A00:00 is not in");
  EXPECT_EQ(problems.size(), 4u) << joined(problems);
  l.buses[0].nodes.back().eds = (dir_ / "missing.eds").string();
  problems.clear();
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "can0: node 40 (controller): its EDS does not load");

  // Twice, a node-id taken, a transmission type out of range.
  l.buses[0].nodes.back().eds = fixture;
  l.buses[0].nodes.push_back({33, fd::NodeRole::kController, -1, fixture, 0});
  problems.clear();
  EXPECT_FALSE(fd::check_bus_layout(l, 3, {}, problems));
  EXPECT_PROBLEM(problems, "there are 2 controller nodes, at most one is allowed");
  EXPECT_PROBLEM(problems, "node-id 33 is used twice: by can0: node 32 (navigation)'s fifth frame (TPDO1 of node-id + 1) and by "
                           "can0: node 33 (controller)");
  EXPECT_PROBLEM(problems, "can0: node 33 (controller): telemetry_every 0 cannot be a TPDO transmission type (1..240)");
}

}  // namespace

namespace {

// The start-up tables checked in under sim/buses/generated/ (the firmware's form of the plan) are
// what the generator makes of the default layout now. FF_UPDATE_GENERATED=1 rewrites them instead.
TEST(GeneratedStartupTables, TheCheckedInHeadersAreTheGeneratorsOutput) {
  struct Table {
    const char* name;
    int joints;
    CommandMode mode;
  };
  const bool update = std::getenv("FF_UPDATE_GENERATED") != nullptr;
  for (const Table& t : {Table{"paper3_velocity", 3, CommandMode::kVelocity}, Table{"paper3_torque", 3, CommandMode::kTorque},
                         Table{"joints7_velocity", 7, CommandMode::kVelocity}, Table{"joints7_torque", 7, CommandMode::kTorque}}) {
    const std::string text =
        fd::startup_table_header(ff::test::paper_bus_layout(t.joints, kEdsDir), t.joints, fd::StartupOptions{t.mode}, t.name);
    const std::string path = std::string(FF_GENERATED_DIR) + "/startup_" + t.name + ".hpp";
    if (update) std::ofstream(path) << text;
    EXPECT_EQ(read(path), text) << path << " is stale: FF_UPDATE_GENERATED=1 " << ::testing::internal::GetArgvs()[0]
                                << " --gtest_filter=GeneratedStartupTables.*";
  }
}

}  // namespace
