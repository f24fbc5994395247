// The controller as a CANopen node on the in-process virtual bus, commanded by an on-board
// computer on the same bus: the controller application (firmware/app) with its master, the drive
// and navigation emulators (sim/drives) in lockstep, and an OBC endpoint that speaks CiA 301 frames
// built here. Gotos by SDO and by RPDO, refusals with their abort codes and reasons, stop and
// recover, the TPDO telemetry against the controller's own state, and the node's frames on the
// bus schedule.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/sim/virtual_can_bus.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "paper_executive_config.hpp"
#include "../support/test_robots.hpp"
#include "test_robots.hpp"

namespace ff::test {
namespace {

namespace co = hal::canopen;
constexpr int kJoints = 3;
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint8_t kNode = 40;

// What the OBC has seen of the controller's node.
struct Telemetry {
  int mode = -1;
  int reason = -1;
  int sequence = -1;
  std::uint32_t faults = 0;
  std::array<double, 3> position{};
  double position_error = 0.0;
  int queued = -1;
  int active_source = -1;
  std::array<int, 4> tpdos{};  // received, per TPDO
  int heartbeats = 0;
  int preoperational_heartbeats = 0;
  int last_heartbeat_state = -1;
  bool boot_up = false;
};

class Rig {
 public:
  explicit Rig(executive::InputMode mode, std::vector<sim::FaultSpec> faults = {}) {
    fw_ = &bus_.add_endpoint("firmware");
    std::array<hal::CanPort*, kJoints> ports{};
    for (int i = 0; i < kJoints; ++i) ports[static_cast<std::size_t>(i)] = &bus_.add_endpoint("joint" + std::to_string(i + 1));
    hal::CanPort& nav = bus_.add_endpoint("navigation");
    obc_ = &bus_.add_endpoint("obc");
    sim::PlantConfig pc;
    pc.drive.kind = mode == executive::InputMode::kVelocity ? sim::DriveKind::kVelocityIdeal : sim::DriveKind::kTorque;
    sim::PlantState s0;
    s0.q = sim::test::paper_q0();
    s0.dq = Eigen::VectorXd::Zero(kJoints);
    sim::BusPlantConfig bc;
    bc.velocity_drive = sim::DriveKind::kVelocityIdeal;
    bc.faults = std::move(faults);
    plant_ = std::make_unique<sim::BusPlant>(sim::Plant(sim::test::paper_planar_robot(), pc, s0), ports, nav, bc);
    app::ControllerConfig<kJoints> c;
    c.executive = paper_executive_config(mode);
    c.executive.path.displacement = Eigen::Vector3d::Zero();  // hold the start pose until commanded
    c.executive.path.duration = 0.001;
    c.node.node_id = kNode;
    c.node.heartbeat_ms = 20;  // shorter than the master's start-up, so that it shows there too
    controller_ = std::make_unique<app::Controller<kJoints>>(paper_robot(), c, *fw_);
  }

  bool start() {
    if (controller_->init() != executive::ExecutiveStatus::kOk) return false;
    plant_->boot(t_);
    for (int ms = 0; ms < 5000 && !controller_->operational() && !controller_->failed(); ++ms, t_ += kMs) {
      bus_.advance_to(t_);
      controller_->startup_tick(t_);
      settle();
      listen();
    }
    t_ += kMs;
    return controller_->operational();
  }

  void cycle() {
    if (!faults_started_ && controller_->running()) {
      plant_->start_faults(t_);  // the faults' times count from the run's frame 0
      faults_started_ = true;
    }
    bus_.advance_to(t_);
    controller_->begin_cycle(t_);
    settle();
    controller_->receive();
    (void)controller_->compute();
    bus_.deliver_all();
    listen();
    t_ += kMs;
  }
  void run_ms(int ms) {
    for (int i = 0; i < ms; ++i) cycle();
  }
  // Cycles until `done` or `limit_ms`; true if done.
  template <typename F>
  bool run_until(F done, int limit_ms) {
    for (int i = 0; i < limit_ms; ++i) {
      cycle();
      if (done()) return true;
    }
    return false;
  }

  void send(const hal::CanFrame& f) {
    EXPECT_EQ(obc_->send(f), hal::Status::kOk);
    bus_.deliver_all();
  }
  // An expedited SDO exchange with the node: 0 or the abort code (0xFFFFFFFF: no answer in 5 ms).
  std::uint32_t sdo(const hal::CanFrame& request, std::uint32_t* value = nullptr) {
    sdo_reply_.reset();
    send(request);
    for (int i = 0; i < 5 && !sdo_reply_; ++i) cycle();
    if (!sdo_reply_) return 0xFFFFFFFFu;
    if (sdo_reply_->kind == co::SdoKind::kAbort) return sdo_reply_->value;
    if (value != nullptr) *value = sdo_reply_->value;
    return 0;
  }
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t v, std::uint8_t size) {
    return sdo(co::encode_sdo_download(kNode, index, sub, v, size));
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub) {
    std::uint32_t v = 0xDEADBEEF;
    EXPECT_EQ(sdo(co::encode_sdo_upload_request(kNode, index, sub), &v), 0u) << std::hex << index;
    return v;
  }
  // A goto by SDO: position (m, absolute), duration (s), sequence; 0 or the abort code.
  std::uint32_t sdo_goto(const std::array<double, 3>& p, double duration, std::uint16_t seq) {
    for (std::uint8_t i = 0; i < 3; ++i) {
      const auto um = static_cast<std::int32_t>(std::lround(p[i] * 1e6));
      if (const std::uint32_t c = write(0x2001, static_cast<std::uint8_t>(i + 1), static_cast<std::uint32_t>(um), 4); c != 0) return c;
    }
    if (const std::uint32_t c = write(0x2002, 0, static_cast<std::uint32_t>(std::lround(duration * 100)), 2); c != 0) return c;
    return command(1, seq);
  }
  std::uint32_t command(std::uint8_t id, std::uint16_t seq) {
    if (const std::uint32_t c = write(0x2000, 1, seq, 2); c != 0) return c;
    return write(0x2000, 2, id, 1);
  }
  void rpdo_goto(const std::array<double, 3>& p, double duration, std::uint16_t seq) {
    hal::CanFrame a;
    a.id = co::rpdo_id(1, kNode);
    a.len = 8;
    co::put_i32(&a.data[0], static_cast<std::int32_t>(std::lround(p[0] * 1e6)));
    co::put_i32(&a.data[4], static_cast<std::int32_t>(std::lround(p[1] * 1e6)));
    hal::CanFrame b;
    b.id = co::rpdo_id(2, kNode);
    b.len = 8;
    co::put_i32(&b.data[0], static_cast<std::int32_t>(std::lround(p[2] * 1e6)));
    co::put_u16(&b.data[4], static_cast<std::uint16_t>(std::lround(duration * 100)));
    co::put_u16(&b.data[6], seq);
    send(a);
    send(b);
  }

  app::Controller<kJoints>& controller() { return *controller_; }
  sim::BusPlant& plant() { return *plant_; }
  Telemetry tm;
  std::vector<hal::CanFrame> emcys;
  std::vector<co::SdoMessage> sdo_replies;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> node_frames;  // (time, COB-ID) the node sent in the run

 private:
  void settle() {
    bus_.deliver_all();
    while (plant_->poll(t_)) {
    }
    bus_.deliver_all();
  }
  void listen() {
    hal::CanFrame f;
    while (obc_->receive(f)) {
      const co::CobId c = co::classify(f.can_id());
      if (c.node != kNode) continue;
      if (c.service != co::Service::kSdoTx) node_frames.emplace_back(t_, f.can_id());
      switch (c.service) {
        case co::Service::kSdoTx:
          sdo_reply_ = co::decode_sdo(f);
          sdo_replies.push_back(*sdo_reply_);
          break;
        case co::Service::kHeartbeat:
          if (f.data[0] == 0) tm.boot_up = true;
          if (f.data[0] == 0x7F) ++tm.preoperational_heartbeats;
          ++tm.heartbeats;
          tm.last_heartbeat_state = f.data[0];
          break;
        case co::Service::kEmcy: emcys.push_back(f); break;
        case co::Service::kTpdo: decode_tpdo(c.pdo, f); break;
        default: break;
      }
    }
  }
  void decode_tpdo(int pdo, const hal::CanFrame& f) {
    ++tm.tpdos[static_cast<std::size_t>(pdo - 1)];
    const std::uint8_t* d = f.data.data();
    if (pdo == 1) {
      tm.mode = d[0];
      tm.reason = d[1];
      tm.sequence = co::get_u16(&d[2]);
      tm.faults = co::get_u32(&d[4]);
    } else if (pdo == 2) {
      tm.position[0] = co::get_i32(&d[0]) * 1e-6;
      tm.position[1] = co::get_i32(&d[4]) * 1e-6;
    } else if (pdo == 3) {
      tm.position[2] = co::get_i32(&d[0]) * 1e-6;
      tm.position_error = co::get_u16(&d[4]) * 1e-5;
    } else {
      tm.queued = d[6];
      tm.active_source = d[7];
    }
  }

  hal::sim::VirtualCanBus bus_{hal::sim::VirtualCanBusConfig{}};
  hal::sim::VirtualCanBus::Endpoint* fw_ = nullptr;
  hal::sim::VirtualCanBus::Endpoint* obc_ = nullptr;
  std::unique_ptr<sim::BusPlant> plant_;
  std::unique_ptr<app::Controller<kJoints>> controller_;
  std::optional<co::SdoMessage> sdo_reply_;
  std::uint64_t t_ = 0;
  bool faults_started_ = false;
};

void commanded_run(executive::InputMode mode) {
  Rig rig(mode);
  ASSERT_TRUE(rig.start());
  EXPECT_TRUE(rig.tm.boot_up);
  EXPECT_GE(rig.tm.preoperational_heartbeats, 1) << "the heartbeat goes on through the master's start-up";
  ASSERT_TRUE(rig.run_until([&] { return rig.controller().running() && rig.tm.tpdos[2] > 0; }, 200));
  rig.run_ms(50);
  EXPECT_EQ(rig.tm.last_heartbeat_state, 0x05);
  EXPECT_EQ(rig.read(0x1018, 1), app::kNodeVendorId);
  EXPECT_EQ(rig.tm.mode, 0);
  const std::array<double, 3> p0 = rig.tm.position;
  const Eigen::Vector3d& ee = rig.controller().executive().data().ee_position;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p0[static_cast<std::size_t>(i)], ee(i), 1e-6);

  // Two gotos, one by SDO and one by RPDO, queued behind each other; then three refusals.
  const std::array<double, 3> a{p0[0] - 0.1, p0[1] + 0.1, p0[2]};
  const std::array<double, 3> b{p0[0] - 0.2, p0[1] + 0.05, p0[2]};
  ASSERT_EQ(rig.sdo_goto(a, 1.0, 1), 0u);
  rig.rpdo_goto(b, 1.0, 2);
  rig.run_ms(30);
  EXPECT_EQ(rig.tm.reason, 0);
  EXPECT_EQ(rig.tm.sequence, 2);
  EXPECT_EQ(rig.tm.queued, 1);
  EXPECT_EQ(rig.tm.active_source, 2);  // the bus's goto
  EXPECT_EQ(rig.sdo_goto({20.0, 0.0, 0.0}, 1.0, 3), co::sdo::kAbortValueRange);
  EXPECT_EQ(rig.read(0x2004, 2), static_cast<std::uint32_t>(app::Refusal::kOutOfWorkspace));
  EXPECT_EQ(rig.command(4, 3), co::sdo::kAbortCannotStore);  // sequence 3 again
  EXPECT_EQ(rig.read(0x2004, 2), static_cast<std::uint32_t>(app::Refusal::kReplayed));
  EXPECT_EQ(rig.command(4, 4), co::sdo::kAbortDeviceState);  // acknowledge in nominal mode
  EXPECT_EQ(rig.read(0x2004, 2), static_cast<std::uint32_t>(app::Refusal::kWrongMode));
  EXPECT_EQ(rig.command(9, 5), co::sdo::kAbortValueRange);
  EXPECT_EQ(rig.read(0x2004, 2), static_cast<std::uint32_t>(app::Refusal::kUnknownCommand));

  ASSERT_TRUE(rig.run_until([&] { return rig.tm.queued == 0 && rig.tm.active_source == 0; }, 3000));
  rig.run_ms(300);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(rig.tm.position[i], b[i], 1e-3) << i;
  EXPECT_LT(rig.tm.position_error, 1e-3);
  const app::CommandCounters& cc = rig.controller().command_counters();
  EXPECT_EQ(cc.completed, 3u);  // the scenario's hold path and both gotos
  EXPECT_EQ(rig.controller().node().counters().accepted, 2u);
  EXPECT_EQ(rig.controller().node().counters().refused, 4u);

  // Stop: safe hold, then disabled; recover: nominal again.
  ASSERT_EQ(rig.command(3, 6), 0u);
  ASSERT_TRUE(rig.run_until([&] { return rig.tm.mode == 3; }, 3000)) << "mode " << rig.tm.mode;
  ASSERT_EQ(rig.command(5, 7), 0u);
  ASSERT_TRUE(rig.run_until([&] { return rig.tm.mode == 0; }, 3000)) << "mode " << rig.tm.mode;
  EXPECT_EQ(rig.tm.faults, 0u);
  for (const hal::CanFrame& e : rig.emcys) ADD_FAILURE() << "EMCY " << std::hex << co::get_u16(e.data.data()) << " mode " << int{e.data[4]};

  // The node's cyclic frames: each TPDO once per 10 ms, the heartbeat every 20 ms.
  std::array<int, 4> per_tpdo{};
  int heartbeats = 0;
  // From the first TPDO on (there are none before the node is operational).
  while (!rig.node_frames.empty() && rig.node_frames.front().second != co::tpdo_id(1, kNode))
    rig.node_frames.erase(rig.node_frames.begin());
  ASSERT_FALSE(rig.node_frames.empty());
  for (const auto& [t, id] : rig.node_frames) {
    if (id == co::heartbeat_id(kNode)) ++heartbeats;
    for (int k = 0; k < 4; ++k)
      if (id == co::tpdo_id(k + 1, kNode)) ++per_tpdo[static_cast<std::size_t>(k)];
  }
  const double seconds = static_cast<double>(rig.node_frames.back().first - rig.node_frames.front().first) * 1e-9;
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(per_tpdo[static_cast<std::size_t>(k)] / seconds, 100.0, 2.0) << "TPDO" << k + 1;
  EXPECT_NEAR(heartbeats / seconds, 50.0, 1.0);
}

TEST(ControllerNode, AnOnBoardComputerCommandsItOverTheBusInVelocityInput) { commanded_run(executive::InputMode::kVelocity); }
TEST(ControllerNode, AnOnBoardComputerCommandsItOverTheBusInTorqueInput) { commanded_run(executive::InputMode::kTorque); }

// More commands in one cycle than the controller takes (4): the rest are refused as a flood, each
// with its abort, and nothing is lost of the ones before.
TEST(ControllerNode, AFloodOfExecutesInOneCycleIsRefusedBeyondThePerCycleIntake) {
  Rig rig(executive::InputMode::kVelocity);
  ASSERT_TRUE(rig.start());
  ASSERT_TRUE(rig.run_until([&] { return rig.controller().running(); }, 200));
  rig.run_ms(20);
  rig.sdo_replies.clear();
  for (std::uint16_t seq = 1; seq <= 6; ++seq) {  // six aborts (id 6), each with its own sequence
    rig.send(co::encode_sdo_download(kNode, 0x2000, 1, seq, 2));
    rig.send(co::encode_sdo_download(kNode, 0x2000, 2, 6, 1));
  }
  rig.run_ms(2);
  ASSERT_EQ(rig.sdo_replies.size(), 12u);
  int taken = 0, floods = 0;
  for (const co::SdoMessage& m : rig.sdo_replies) {
    if (m.index != 0x2000 || m.sub != 2) continue;
    if (m.kind == co::SdoKind::kDownloadReply) ++taken;
    if (m.kind == co::SdoKind::kAbort && m.value == co::sdo::kAbortCannotStore) ++floods;
  }
  EXPECT_EQ(taken, 4);
  EXPECT_EQ(floods, 2);
  EXPECT_EQ(rig.read(0x2004, 2), static_cast<std::uint32_t>(app::Refusal::kFlood));
  EXPECT_EQ(rig.read(0x2004, 1), 6u);
  EXPECT_EQ(rig.controller().command_counters().refused[static_cast<std::size_t>(app::Refusal::kFlood)], 2u);
  // The next cycle takes commands again.
  EXPECT_EQ(rig.command(6, 7), 0u);
}

TEST(ControllerNode, ADriveFaultIsAnnouncedByEmcyAndClearedByRecover) {
  sim::FaultSpec f;
  f.type = sim::FaultType::kDriveFault;
  f.joint = 1;
  f.at_s = 0.2;
  f.duration_s = 0.05;
  Rig rig(executive::InputMode::kVelocity, {f});
  ASSERT_TRUE(rig.start());
  ASSERT_TRUE(rig.run_until([&] { return rig.tm.mode == 3; }, 3000)) << "mode " << rig.tm.mode;
  ASSERT_FALSE(rig.emcys.empty());
  std::uint8_t node = 0;
  co::Emergency e;
  ASSERT_TRUE(co::decode_emcy(rig.emcys.front(), node, e));
  EXPECT_EQ(node, kNode);
  EXPECT_GE(e.error_code, app::kNodeEmcyFaultBase);
  EXPECT_LT(e.error_code, app::kNodeEmcyFaultBase + fault::kFaultCount);
  EXPECT_EQ(rig.read(0x1001, 0), 1u);
  rig.run_ms(200);
  ASSERT_EQ(rig.command(5, 1), 0u);
  ASSERT_TRUE(rig.run_until([&] { return rig.tm.mode == 0; }, 3000)) << "mode " << rig.tm.mode;
  rig.run_ms(5);
  ASSERT_TRUE(co::decode_emcy(rig.emcys.back(), node, e));
  EXPECT_EQ(e.error_code, co::emcy::kNoError);
  EXPECT_EQ(rig.read(0x1001, 0), 0u);
}

}  // namespace
}  // namespace ff::test
