// The start-up SDO tables generated from the default bus layout (sim/buses/generated/, written by
// ff::description::startup_table_header and kept current by eds_tests) are exactly what the CANopen
// master sends: CanopenMaster<N> against N drive emulators and the navigation emulator on the
// in-process virtual CAN bus, every frame captured; the SDO requests before NMT start are the
// table's transfers, frame for frame and in its order, and after NMT start the master sends no SDO
// request but the CiA 402 walk's (0x6041:00 reads, 0x6040:00 writes) before it is operational.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ff/firmware/canopen/master.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/sim/virtual_can_bus.hpp"
#include "ff/sim/drives/cia402_drive.hpp"
#include "ff/sim/sensors/navigation_sensor.hpp"
#include "startup_joints7_torque.hpp"
#include "startup_joints7_velocity.hpp"
#include "startup_paper3_torque.hpp"
#include "startup_paper3_velocity.hpp"

namespace ff::test {
namespace {

namespace co = hal::canopen;
using hal::sim::VirtualCanBus;

constexpr std::uint64_t kMs = 1'000'000;

class Capture final : public hal::sim::BusMonitor {
 public:
  void on_frame(const hal::CanFrame& f, const hal::sim::BusTraceEntry& /*entry*/) override { frames.push_back(f); }
  std::vector<hal::CanFrame> frames;
};

struct Startup {
  std::vector<hal::CanFrame> frames;  // every frame on the bus, in order
  canopen::MasterPhase phase = canopen::MasterPhase::kBoot;
};

// The master and the emulators, one master poll per ms, the nodes answering in the same ms.
template <int N>
Startup run_startup(hal::CommandMode mode) {
  VirtualCanBus bus(hal::sim::VirtualCanBusConfig{});
  hal::CanPort& fw = bus.add_endpoint("firmware");
  std::vector<std::unique_ptr<sim::Cia402Drive>> drives;
  for (int j = 0; j < N; ++j) {
    sim::Cia402DriveConfig c;
    c.node_id = static_cast<std::uint8_t>(co::kFirstJointNode + j);
    drives.push_back(std::make_unique<sim::Cia402Drive>(bus.add_endpoint("joint" + std::to_string(j + 1)), c));
  }
  sim::NavigationSensor nav(bus.add_endpoint("navigation"));
  Capture capture;
  bus.set_monitor(&capture);
  canopen::MasterConfig mc;
  mc.mode = mode;
  canopen::CanopenMaster<N> master(fw, mc);
  std::uint64_t t = 0;
  for (auto& d : drives) d->boot(t);
  nav.boot(t);
  for (int ms = 0; ms < 5000; ++ms, t += kMs) {
    bus.advance_to(t);
    master.poll(t);
    bus.deliver_all();
    for (auto& d : drives) d->process_rx(t);
    nav.process_rx(t);
    bus.deliver_all();
    if (master.phase() == canopen::MasterPhase::kOperational || master.phase() == canopen::MasterPhase::kFailed) break;
  }
  return Startup{capture.frames, master.phase()};
}

bool is_sdo_request(const hal::CanFrame& f) { return f.can_id() >= 0x601 && f.can_id() <= 0x67F; }
bool is_nmt_start(const hal::CanFrame& f) { return f.can_id() == co::kNmtId && f.len >= 1 && f.data[0] == 0x01; }

std::string describe(const hal::CanFrame& f) {
  char b[64];
  std::snprintf(b, sizeof(b), "%03X [%u] %02X %02X %02X %02X %02X %02X %02X %02X", static_cast<unsigned>(f.can_id()),
                static_cast<unsigned>(f.len), f.data[0], f.data[1], f.data[2], f.data[3], f.data[4], f.data[5], f.data[6],
                f.data[7]);
  return b;
}

// The table's transfers as the frames the master has to send.
template <typename NodeTables>
std::vector<hal::CanFrame> expected_frames(const NodeTables& nodes) {
  std::vector<hal::CanFrame> out;
  for (const auto& n : nodes) {
    for (int i = 0; i < n.count; ++i) {
      const auto& s = n.steps[i];
      EXPECT_EQ(s.node, n.node);
      out.push_back(s.size == 0 ? co::encode_sdo_upload_request(s.node, s.index, s.sub)
                                : co::encode_sdo_download(s.node, s.index, s.sub, s.value, s.size));
    }
  }
  return out;
}

template <int N, typename NodeTables>
void expect_master_follows(hal::CommandMode mode, const NodeTables& nodes, int table_joints) {
  ASSERT_EQ(table_joints, N);
  const Startup run = run_startup<N>(mode);
  ASSERT_EQ(run.phase, canopen::MasterPhase::kOperational);
  const std::vector<hal::CanFrame> expected = expected_frames(nodes);
  std::vector<hal::CanFrame> configuration;
  std::vector<hal::CanFrame> walk;
  bool started = false;
  for (const hal::CanFrame& f : run.frames) {
    started = started || is_nmt_start(f);
    if (is_sdo_request(f)) (started ? walk : configuration).push_back(f);
  }
  ASSERT_TRUE(started);
  ASSERT_EQ(configuration.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(describe(configuration[i]), describe(expected[i])) << "transfer " << i;
  }
  std::vector<int> walked(N, 0);
  for (const hal::CanFrame& f : walk) {
    const co::SdoMessage m = co::decode_sdo(f);
    const bool statusword = m.kind == co::SdoKind::kUploadRequest && m.index == co::object::kStatusword && m.sub == 0;
    const bool controlword = m.kind == co::SdoKind::kDownloadRequest && m.index == co::object::kControlword &&
                             m.sub == 0 && m.size == 2;
    EXPECT_TRUE(statusword || controlword) << describe(f);
    const int joint = static_cast<int>(f.can_id() - 0x600) - co::kFirstJointNode;
    ASSERT_GE(joint, 0);
    ASSERT_LT(joint, N);
    if (controlword) ++walked[static_cast<std::size_t>(joint)];
  }
  for (int j = 0; j < N; ++j) EXPECT_EQ(walked[static_cast<std::size_t>(j)], 3) << "joint " << j + 1;  // 0x06, 0x07, 0x0F
}

TEST(StartupTable, MasterSendsExactlyTheTableOfThePaperLayoutInVelocityMode) {
  namespace g = generated::paper3_velocity;
  EXPECT_TRUE(g::kVelocityInput);
  expect_master_follows<3>(hal::CommandMode::kVelocity, g::kNodes, g::kJoints);
}

TEST(StartupTable, MasterSendsExactlyTheTableOfThePaperLayoutInTorqueMode) {
  namespace g = generated::paper3_torque;
  EXPECT_FALSE(g::kVelocityInput);
  expect_master_follows<3>(hal::CommandMode::kTorque, g::kNodes, g::kJoints);
}

TEST(StartupTable, MasterSendsExactlyTheTableOfSevenJointsInVelocityMode) {
  namespace g = generated::joints7_velocity;
  expect_master_follows<7>(hal::CommandMode::kVelocity, g::kNodes, g::kJoints);
}

TEST(StartupTable, MasterSendsExactlyTheTableOfSevenJointsInTorqueMode) {
  namespace g = generated::joints7_torque;
  expect_master_follows<7>(hal::CommandMode::kTorque, g::kNodes, g::kJoints);
}

}  // namespace
}  // namespace ff::test
