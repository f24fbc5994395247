// The CANopen master (firmware/canopen) against the CiA 402 drive and navigation emulators
// (sim/drives) on the in-process virtual CAN bus, in lockstep, as `freefloat run --bus virtual`
// runs them (tools/run/bus_run.cpp), but with a fixture of its own: boot, configure, enable,
// run, disable and stop in CSV and CST; an SDO abort and a drive that never boots at start-up; a
// drive fault in the run; the in-cycle timeline of the bus model; the CiA 402 walk back to
// Operation enabled from Fault and Quick stop active, at start-up and in the run.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ff/firmware/canopen/master.hpp"
#include "ff/hal/canopen/can_timing.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/sim/virtual_can_bus.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "test_robots.hpp"

namespace ff::test {
namespace {

namespace co = hal::canopen;
using hal::JointHealth;
using hal::sim::VirtualCanBus;

constexpr int kJoints = 3;
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kUs = 1'000;
constexpr int kStartupLimitMs = 5000;  // the fixture's own bound: a start-up beyond it has hung
constexpr double kRadPerCount = co::kRadPerCount;

// Every frame on the bus with its passage (the trace has no data bytes; this has both).
struct Seen {
  hal::CanFrame frame;
  hal::sim::BusTraceEntry entry;
};
class Recorder final : public hal::sim::BusMonitor {
 public:
  void on_frame(const hal::CanFrame& f, const hal::sim::BusTraceEntry& e) override { frames.push_back({f, e}); }
  std::vector<Seen> frames;
};

bool is_tpdo(std::uint32_t id) { return co::classify(id).service == co::Service::kTpdo; }
bool is_rpdo(std::uint32_t id) { return co::classify(id).service == co::Service::kRpdo; }

// The master, the bus and the simulator side of the paper robot, stepped as the lead's runner does.
class Rig {
 public:
  explicit Rig(const canopen::MasterConfig& mc, sim::BusPlantConfig pc = {}) : bus_(bus_config()) {
    fw_ = &bus_.add_endpoint("firmware");
    std::array<hal::CanPort*, kJoints> ports{};
    for (int i = 0; i < kJoints; ++i) ports[static_cast<std::size_t>(i)] = &bus_.add_endpoint("joint" + std::to_string(i + 1));
    hal::CanPort& nav = bus_.add_endpoint("navigation");
    tester_ = &bus_.add_endpoint("tester");  // a second SDO client, to inspect the drives' dictionaries
    sim::PlantConfig plant_config;
    plant_config.drive.kind =
        mc.mode == hal::CommandMode::kVelocity ? sim::DriveKind::kVelocityIdeal : sim::DriveKind::kTorque;
    sim::PlantState s0;
    s0.q = sim::test::paper_q0();
    s0.dq = Eigen::VectorXd::Zero(kJoints);
    if (!pc.velocity_drive) pc.velocity_drive = sim::DriveKind::kVelocityIdeal;
    plant_ = std::make_unique<sim::BusPlant>(sim::Plant(sim::test::paper_planar_robot(), plant_config, s0), ports, nav,
                                             std::move(pc));
    master_ = std::make_unique<canopen::CanopenMaster<kJoints>>(*fw_, mc);
    bus_.set_trace(true);
    bus_.reserve_trace(1 << 16);
    bus_.set_monitor(&rec_);
  }

  static hal::sim::VirtualCanBusConfig bus_config() {
    hal::sim::VirtualCanBusConfig c;  // classic CAN, 1 Mbit/s, worst-case stuffing
    c.timing.stuffing = co::StuffingModel::kWorstCase;
    return c;
  }

  // Start-up, one master poll per ms, the emulators answering in the same ms. Returns the number of
  // ms polled until kOperational / kFailed (or kStartupLimitMs). Without `boot_plant` the drives
  // keep the state they are in (a master that starts while they run).
  int startup(bool boot_plant = true) {
    if (boot_plant) plant_->boot(t_);
    int ms = 0;
    for (; ms < kStartupLimitMs; ++ms, t_ += kMs) {
      bus_.advance_to(t_);
      master_->poll(t_);
      bus_.deliver_all();
      while (plant_->poll(t_)) {
      }
      bus_.deliver_all();
      if (master_->phase() == canopen::MasterPhase::kOperational || master_->phase() == canopen::MasterPhase::kFailed)
        break;
    }
    t_ += kMs;
    return ms;
  }

  // One 1 ms cycle. `command` (if any) is written after the master has decoded this cycle's TPDOs;
  // `read` (if any) receives read() of that moment.
  void cycle(const std::optional<std::array<double, kJoints>>& command = std::nullopt,
             std::array<hal::JointMeasurement, kJoints>* read = nullptr) {
    cycle_start_ = t_;
    bus_.advance_to(t_);
    master_->begin_cycle(t_);
    bus_.deliver_all();
    while (plant_->poll(t_)) {
    }
    bus_.deliver_all();
    master_->poll(t_);
    std::array<hal::JointMeasurement, kJoints> m{};
    read_status_ = master_->read(m);
    if (read) *read = m;
    if (command) write_status_ = master_->write(mode(), *command);
    bus_.deliver_all();
    t_ += kMs;
  }

  // Between cycles, in the quiet part of the ms: an expedited SDO upload by the tester endpoint.
  // The reply also reaches the master, which ignores SDO replies it did not ask for.
  std::optional<std::uint32_t> sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
    EXPECT_EQ(tester_->send(co::encode_sdo_upload_request(node, index, sub)), hal::Status::kOk);
    bus_.deliver_all();
    while (plant_->poll(t_)) {
    }
    bus_.deliver_all();
    hal::CanFrame f;
    std::optional<std::uint32_t> value;
    while (tester_->receive(f)) {
      if (f.can_id() != co::sdo_tx_id(node)) continue;
      const co::SdoMessage m = co::decode_sdo(f);
      if (m.kind == co::SdoKind::kUploadReply && m.index == index && m.sub == sub) value = m.value;
    }
    return value;
  }
  // After tester traffic the bus clock may be past t_: continue at the next whole ms.
  void resync_clock() {
    while (t_ <= bus_.now_ns()) t_ += kMs;
    master_->poll(t_ - kMs);  // drain the SDO replies the master saw
  }

  [[nodiscard]] hal::CommandMode mode() const { return mode_; }
  void set_mode(hal::CommandMode m) { mode_ = m; }

  VirtualCanBus bus_;
  Recorder rec_;
  hal::sim::VirtualCanBus::Endpoint* fw_ = nullptr;
  hal::sim::VirtualCanBus::Endpoint* tester_ = nullptr;
  std::unique_ptr<sim::BusPlant> plant_;
  std::unique_ptr<canopen::CanopenMaster<kJoints>> master_;
  std::uint64_t t_ = 0;
  std::uint64_t cycle_start_ = 0;
  hal::Status read_status_ = hal::Status::kOk;
  hal::Status write_status_ = hal::Status::kOk;

 private:
  hal::CommandMode mode_ = hal::CommandMode::kVelocity;
};

std::string describe(const canopen::MasterFault& f) {
  char text[256];
  canopen::describe(f, text, sizeof text);
  return text;
}

// The configuration table the master must run, from the profile (hal/canopen/profile.hpp), counted
// independently of master.cpp: per joint 0x1000 check, 0x6060, 0x6076, 0x1017, then per PDO
// (CiA 301 remap) invalidate, sub0 = 0, the entries, sub0 = n, transmission type, [SYNC start],
// validate; the navigation node 0x1000 and 0x1017.
int pdo_steps(std::size_t entries, bool sync_start) { return 5 + static_cast<int>(entries) + (sync_start ? 1 : 0); }
int configuration_table_size(hal::CommandMode mode) {
  const std::size_t rpdo1 = mode == hal::CommandMode::kVelocity ? std::size(co::kRpdoVelocityMap) : std::size(co::kRpdoTorqueMap);
  const int per_joint = 4 + pdo_steps(std::size(co::kTpdo1Map), false) + pdo_steps(std::size(co::kTpdo2Map), true) +
                        pdo_steps(rpdo1, false) + pdo_steps(std::size(co::kRpdo2Map), false);
  return kJoints * per_joint + 2;
}

struct SdoCount {
  int requests = 0;        // client -> server frames from the firmware endpoint
  int configuration = 0;   // of which not 0x6040/0x6041 (the CiA 402 walk)
  int enable = 0;
  int aborts = 0;          // server -> client aborts
};
SdoCount count_sdo(const std::vector<Seen>& frames, std::size_t firmware_endpoint) {
  SdoCount c;
  for (const Seen& s : frames) {
    const co::CobId k = co::classify(s.frame.can_id());
    if (k.service == co::Service::kSdoRx && s.entry.sender == firmware_endpoint) {
      ++c.requests;
      const co::SdoMessage m = co::decode_sdo(s.frame);
      if (m.index == co::object::kControlword || m.index == co::object::kStatusword) ++c.enable;
      else ++c.configuration;
    } else if (k.service == co::Service::kSdoTx && co::decode_sdo(s.frame).kind == co::SdoKind::kAbort) {
      ++c.aborts;
    }
  }
  return c;
}

// ------------------------------------------------------------------------------------------------
// 1. Boot, configure, enable, run, disable, stop.

void boot_configure_enable_run_disable(hal::CommandMode mode) {
  const bool csv = mode == hal::CommandMode::kVelocity;
  canopen::MasterConfig mc;
  mc.mode = mode;
  Rig rig(mc);
  rig.set_mode(mode);

  // ---- start-up ----
  const int startup_ms = rig.startup();
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational) << describe(rig.master_->fault());
  EXPECT_EQ(rig.master_->fault().error, canopen::MasterError::kNone);
  // 95 configuration SDOs + 21 of the CiA 402 walk, one per ms (the reply arrives after the
  // master's poll, which issues the next request in its next poll): measured 117 ms.
  EXPECT_GT(startup_ms, 100);
  EXPECT_LT(startup_ms, 150) << "start-up took " << startup_ms << " ms";
  ::testing::Test::RecordProperty("startup_ms", startup_ms);

  // The start-up sequence on the wire: NMT reset communication to all, [0x82, 0x00], first.
  ASSERT_FALSE(rig.rec_.frames.empty());
  EXPECT_EQ(rig.rec_.frames[0].frame.can_id(), co::kNmtId);
  EXPECT_EQ(rig.rec_.frames[0].frame.len, 2);
  EXPECT_EQ(rig.rec_.frames[0].frame.data[0], 0x82);
  EXPECT_EQ(rig.rec_.frames[0].frame.data[1], 0x00);
  // ... and an NMT start all, [0x01, 0x00], exactly once.
  int nmt_start = 0;
  for (const Seen& s : rig.rec_.frames)
    if (s.frame.can_id() == co::kNmtId && s.frame.data[0] == 0x01 && s.frame.data[1] == 0x00) ++nmt_start;
  EXPECT_EQ(nmt_start, 1);

  // The SDO transfers: the configuration table, then the walk of every drive through
  // Switch on disabled → Ready to switch on → Switched on → Operation enabled (4 reads, 3 writes).
  const SdoCount sdo = count_sdo(rig.rec_.frames, rig.fw_->index());
  EXPECT_EQ(configuration_table_size(mode), 95);
  EXPECT_EQ(sdo.configuration, configuration_table_size(mode));
  EXPECT_EQ(sdo.enable, kJoints * 7);
  EXPECT_EQ(sdo.aborts, 0);
  EXPECT_EQ(rig.master_->counters().sdo_transfers, static_cast<std::uint64_t>(sdo.requests));
  EXPECT_EQ(rig.master_->counters().sdo_transfers, 95u + 21u);

  // Every drive: Operation enabled, statusword 0x0237, the profile's mode and mapping.
  const auto mode_value = static_cast<std::uint32_t>(csv ? 9 : 10);
  for (int i = 0; i < kJoints; ++i) {
    SCOPED_TRACE("joint " + std::to_string(i));
    const std::uint8_t n = static_cast<std::uint8_t>(co::kFirstJointNode + i);
    const sim::Cia402Drive& d = rig.plant_->drive(i);
    EXPECT_EQ(d.drive_state(), co::DriveState::kOperationEnabled);
    EXPECT_EQ(d.statusword(), 0x0237);
    EXPECT_EQ(d.nmt_state(), co::NmtState::kOperational);
    EXPECT_EQ(static_cast<int>(d.mode()), csv ? 9 : 10);
    EXPECT_EQ(d.rated_torque_mnm(), co::kDefaultRatedTorqueMnm);
    EXPECT_EQ(d.heartbeat_period_ms(), co::kHeartbeatPeriodMs);
    EXPECT_EQ(rig.sdo_read(n, co::object::kModesOfOperationDisplay, 0), mode_value);
    EXPECT_EQ(rig.sdo_read(n, co::object::kStatusword, 0), 0x0237u);
    // TPDO1: 0x180+n, every SYNC, velocity actual + statusword.
    EXPECT_EQ(rig.sdo_read(n, 0x1800, 1), co::tpdo_id(1, n));
    EXPECT_EQ(rig.sdo_read(n, 0x1800, 2), 1u);
    EXPECT_EQ(rig.sdo_read(n, 0x1A00, 0), 2u);
    EXPECT_EQ(rig.sdo_read(n, 0x1A00, 1), 0x606C0020u);
    EXPECT_EQ(rig.sdo_read(n, 0x1A00, 2), 0x60410010u);
    // TPDO2: 0x280+n, every 10th SYNC from counter 6 + i, position actual + torque actual.
    EXPECT_EQ(rig.sdo_read(n, 0x1801, 1), co::tpdo_id(2, n));
    EXPECT_EQ(rig.sdo_read(n, 0x1801, 2), 10u);
    EXPECT_EQ(rig.sdo_read(n, 0x1801, 6), static_cast<std::uint32_t>(6 + i));
    EXPECT_EQ(rig.sdo_read(n, 0x1A01, 0), 2u);
    EXPECT_EQ(rig.sdo_read(n, 0x1A01, 1), 0x60640020u);
    EXPECT_EQ(rig.sdo_read(n, 0x1A01, 2), 0x60770010u);
    // RPDO1: 0x200+n, synchronous, target velocity (CSV) or target torque (CST).
    EXPECT_EQ(rig.sdo_read(n, 0x1400, 1), co::rpdo_id(1, n));
    EXPECT_EQ(rig.sdo_read(n, 0x1400, 2), 1u);
    EXPECT_EQ(rig.sdo_read(n, 0x1600, 0), 1u);
    EXPECT_EQ(rig.sdo_read(n, 0x1600, 1), csv ? 0x60FF0020u : 0x60710010u);
    // RPDO2: 0x300+n, event-driven, controlword.
    EXPECT_EQ(rig.sdo_read(n, 0x1401, 1), co::rpdo_id(2, n));
    EXPECT_EQ(rig.sdo_read(n, 0x1401, 2), 0xFFu);
    EXPECT_EQ(rig.sdo_read(n, 0x1601, 0), 1u);
    EXPECT_EQ(rig.sdo_read(n, 0x1601, 1), 0x60400010u);
  }
  rig.resync_clock();
  rig.rec_.frames.clear();

  // ---- 100 cycles with a constant command ----
  const std::array<double, kJoints> command =
      csv ? std::array<double, kJoints>{0.0123456789, -0.0234567891, 0.0345678912}  // rad/s
          : std::array<double, kJoints>{1.23, -2.46, 0.77};                        // N·m
  const double unit = csv ? co::kRadPerSecondPerUnit : co::per_mille_unit(co::kDefaultRatedTorqueMnm);
  double max_position_error_counts = 0.0;
  double max_velocity_error = 0.0;
  std::vector<int> counters;
  std::array<int, kJoints> first_ok{-1, -1, -1};
  const std::uint64_t tpdo_before = rig.master_->counters().tpdo_received;
  for (int k = 1; k <= 100; ++k) {
    std::array<hal::JointMeasurement, kJoints> m{};
    rig.cycle(command, &m);
    ASSERT_EQ(rig.read_status_, hal::Status::kOk);
    ASSERT_EQ(rig.write_status_, hal::Status::kOk);
    counters.push_back(rig.master_->sync_counter());
    const sim::PlantState& st = rig.plant_->plant().state();
    for (int i = 0; i < kJoints; ++i) {
      SCOPED_TRACE("cycle " + std::to_string(k) + " joint " + std::to_string(i));
      const auto u = static_cast<std::size_t>(i);
      if (k >= 2) {
        // The command written in cycle k-1 is what the plant held over the last ms.
        const double quantized = std::round(command[u] / unit) * unit;
        EXPECT_NEAR(rig.plant_->last_command()(i), quantized, 1e-12);
        EXPECT_LE(std::abs(rig.plant_->last_command()(i) - command[u]), 0.5 * unit + 1e-12);
        if (csv) {
          EXPECT_NEAR(st.dq(i), quantized, 1e-12);  // the ideal velocity drive follows exactly
        } else {
          EXPECT_NEAR(rig.plant_->plant().applied_torque()(i), quantized, 1e-9);
          if (k >= 6 + i) {  // the TPDO2 torque actual, sampled after the torque was first applied
            EXPECT_NEAR(m[u].torque_nm, quantized, 1e-12);
          }
        }
      }
      // Positions come with TPDO2 at SYNC counters 6, 7, 8 (joint 0, 1, 2): before the first one
      // the joint has no position and read() says so.
      if (k < 6 + i) {
        EXPECT_EQ(m[u].health, JointHealth::kNoData);
        continue;
      }
      if (first_ok[u] < 0) first_ok[u] = k;
      EXPECT_EQ(m[u].health, JointHealth::kOk);
      EXPECT_EQ(m[u].stamp_ns, rig.cycle_start_);
      // The master's position (last TPDO2 + integral of the TPDO1 velocities) against the
      // plant's true angle at this SYNC.
      const double e = std::abs(m[u].position_rad - st.q(i)) / kRadPerCount;
      max_position_error_counts = std::max(max_position_error_counts, e);
      EXPECT_LE(e, 1.0);  // measured 0.49 counts (the encoder's rounding)
      // TPDO1 velocity: the plant's dq rounded to the profile unit.
      const double ev = std::abs(m[u].velocity_rad_s - st.dq(i));
      max_velocity_error = std::max(max_velocity_error, ev);
      EXPECT_LE(ev, 0.5e-6 + 1e-12);
    }
  }
  EXPECT_EQ(first_ok, (std::array<int, kJoints>{6, 7, 8}));
  for (std::size_t k = 0; k < counters.size(); ++k) EXPECT_EQ(counters[k], static_cast<int>(k % 10 + 1)) << k;
  EXPECT_EQ(rig.master_->counters().cycles, 100u);
  // 100 TPDO1 per joint, and TPDO2 per joint at counters 6/7/8: 10 each.
  EXPECT_EQ(rig.master_->counters().tpdo_received - tpdo_before, 3u * 100u + 3u * 10u);
  EXPECT_EQ(rig.master_->counters().command_saturated, 0u);
  EXPECT_EQ(rig.plant_->stats().sync_mismatches, 0u);
  EXPECT_EQ(rig.plant_->last_kind(), csv ? sim::DriveKind::kVelocityIdeal : sim::DriveKind::kTorque);
  // SYNC frames: [counter], 1..10 in order.
  std::vector<int> sync_bytes;
  for (const Seen& s : rig.rec_.frames)
    if (s.frame.can_id() == co::kSyncId) {
      EXPECT_EQ(s.frame.len, 1);
      sync_bytes.push_back(s.frame.data[0]);
    }
  ASSERT_EQ(sync_bytes.size(), 100u);
  for (std::size_t k = 0; k < sync_bytes.size(); ++k) EXPECT_EQ(sync_bytes[k], static_cast<int>(k % 10 + 1));
  // The RPDO1 bytes of the last cycle: INT32 profile velocity units or INT16 ‰, little endian.
  for (int i = 0; i < kJoints; ++i) {
    const auto id = co::rpdo_id(1, static_cast<std::uint8_t>(co::kFirstJointNode + i));
    const Seen* last = nullptr;
    for (const Seen& s : rig.rec_.frames)
      if (s.frame.can_id() == id) last = &s;
    ASSERT_NE(last, nullptr);
    const auto u = static_cast<std::size_t>(i);
    if (csv) {
      ASSERT_EQ(last->frame.len, 4);
      EXPECT_EQ(co::get_i32(last->frame.data.data()), static_cast<std::int32_t>(std::lround(command[u] / co::kRadPerSecondPerUnit)));
    } else {
      ASSERT_EQ(last->frame.len, 2);
      EXPECT_EQ(co::get_i16(last->frame.data.data()), static_cast<std::int16_t>(std::lround(command[u] * 10.0)));
    }
  }
  ::testing::Test::RecordProperty("max_position_error_counts", std::to_string(max_position_error_counts));
  std::printf("[ mode %s ] start-up %d ms, max |position error| %.3f counts, max |velocity error| %.3g rad/s\n",
              csv ? "CSV" : "CST", startup_ms, max_position_error_counts, max_velocity_error);

  // ---- disable: RPDO2 shutdown → Ready to switch on, torque off ----
  rig.rec_.frames.clear();
  ASSERT_TRUE(rig.master_->disable_drives());
  rig.bus_.deliver_all();
  int rpdo2 = 0;
  for (const Seen& s : rig.rec_.frames)
    if (co::classify(s.frame.can_id()).service == co::Service::kRpdo && s.frame.can_id() >= 0x301 &&
        s.frame.can_id() <= 0x303) {
      ++rpdo2;
      EXPECT_EQ(s.frame.len, 2);
      EXPECT_EQ(co::get_u16(s.frame.data.data()), co::controlword::kShutdown);
    }
  EXPECT_EQ(rpdo2, kJoints);
  for (int k = 0; k < 3; ++k) {
    std::array<hal::JointMeasurement, kJoints> m{};
    rig.cycle(command, &m);
    ASSERT_EQ(rig.read_status_, hal::Status::kOk);
    for (int i = 0; i < kJoints; ++i) {
      const auto u = static_cast<std::size_t>(i);
      EXPECT_EQ(rig.plant_->drive(i).drive_state(), co::DriveState::kReadyToSwitchOn);
      EXPECT_EQ(rig.plant_->drive(i).statusword(), 0x0231);
      EXPECT_EQ(m[u].health, JointHealth::kNotOperational) << "joint " << i;
    }
    EXPECT_EQ(rig.plant_->last_kind(), sim::DriveKind::kTorque);  // torque off
    EXPECT_EQ(rig.plant_->last_command(), Eigen::Vector3d::Zero());
  }

  // ---- stop: NMT stop all [0x02, 0x00]; the TPDOs stop, the heartbeats go on with 0x04 ----
  rig.rec_.frames.clear();
  ASSERT_TRUE(rig.master_->stop_nodes());
  rig.bus_.deliver_all();
  ASSERT_FALSE(rig.rec_.frames.empty());
  EXPECT_EQ(rig.rec_.frames[0].frame.can_id(), co::kNmtId);
  EXPECT_EQ(rig.rec_.frames[0].frame.data[0], 0x02);
  EXPECT_EQ(rig.rec_.frames[0].frame.data[1], 0x00);
  const std::uint64_t missing_before = rig.master_->counters().tpdo_missing;
  std::array<bool, kJoints + 1> stopped_heartbeat{};
  for (int k = 0; k < 110; ++k) {
    std::array<hal::JointMeasurement, kJoints> m{};
    rig.cycle(std::nullopt, &m);
    for (int i = 0; i < kJoints; ++i) EXPECT_EQ(m[static_cast<std::size_t>(i)].health, JointHealth::kNoData);
  }
  int tpdos = 0, syncs = 0;
  for (const Seen& s : rig.rec_.frames) {
    if (is_tpdo(s.frame.can_id())) ++tpdos;
    if (s.frame.can_id() == co::kSyncId) ++syncs;
    std::uint8_t node = 0;
    co::NmtState state{};
    if (co::decode_heartbeat(s.frame, node, state) && state == co::NmtState::kStopped) {
      if (node >= 1 && node <= kJoints) stopped_heartbeat[node - 1u] = true;
      if (node == co::kNavNode) stopped_heartbeat[kJoints] = true;
    }
  }
  EXPECT_EQ(tpdos, 0);
  EXPECT_EQ(syncs, 110);
  EXPECT_EQ(stopped_heartbeat, (std::array<bool, kJoints + 1>{true, true, true, true}));
  EXPECT_EQ(rig.master_->counters().tpdo_missing - missing_before, 110u * kJoints);
  EXPECT_EQ(rig.master_->counters().heartbeat_lost, 0u);
  for (int i = 0; i < kJoints; ++i) EXPECT_EQ(rig.plant_->drive(i).nmt_state(), co::NmtState::kStopped);
}

TEST(CanMaster, BootConfigureEnableRunDisableCsv) { boot_configure_enable_run_disable(hal::CommandMode::kVelocity); }
TEST(CanMaster, BootConfigureEnableRunDisableCst) { boot_configure_enable_run_disable(hal::CommandMode::kTorque); }

// ------------------------------------------------------------------------------------------------
// 2. An SDO abort at start-up.

TEST(CanMaster, SdoAbortOnRatedTorqueFailsStartUpWithTheAbortCode) {
  canopen::MasterConfig mc;
  mc.rated_torque_mnm = 0;  // the drive refuses 0 in 0x6076: 0x06090032 (value too low)
  Rig rig(mc);
  const int ms = rig.startup();
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kFailed);
  const canopen::MasterFault& f = rig.master_->fault();
  EXPECT_EQ(f.error, canopen::MasterError::kSdoAbort);
  EXPECT_EQ(f.node, 1);
  EXPECT_EQ(f.index, 0x6076);
  EXPECT_EQ(f.sub, 0);
  EXPECT_EQ(f.code, 0x06090032u);
  const std::string text = describe(f);
  EXPECT_NE(text.find("node 1"), std::string::npos) << text;
  EXPECT_NE(text.find("0x6076"), std::string::npos) << text;
  EXPECT_NE(text.find("0x06090032"), std::string::npos) << text;
  std::printf("[ sdo abort ] failed after %d ms: %s\n", ms, text.c_str());
  // Third step of node 1 (0x1000, 0x6060, 0x6076), right after the boot-up: a few ms.
  EXPECT_LE(ms, 10);
  EXPECT_EQ(rig.master_->counters().sdo_transfers, 3u);
  // The abort on the wire: 0x581 [0x80, 0x76, 0x60, 0x00, 0x32, 0x00, 0x09, 0x06].
  const Seen* abort = nullptr;
  for (const Seen& s : rig.rec_.frames)
    if (s.frame.can_id() == co::sdo_tx_id(1) && s.frame.data[0] == 0x80) abort = &s;
  ASSERT_NE(abort, nullptr);
  EXPECT_EQ(abort->frame.len, 8);
  const std::array<std::uint8_t, 8> expected{0x80, 0x76, 0x60, 0x00, 0x32, 0x00, 0x09, 0x06};
  for (std::size_t b = 0; b < 8; ++b) EXPECT_EQ(abort->frame.data[b], expected[b]) << b;
  // Failed is final: no more requests, no NMT start, no SYNC.
  rig.rec_.frames.clear();
  for (int k = 0; k < 50; ++k) rig.cycle(std::array<double, kJoints>{0.1, 0.1, 0.1});
  for (const Seen& s : rig.rec_.frames) EXPECT_NE(s.entry.sender, rig.fw_->index()) << std::hex << s.frame.can_id();
  EXPECT_EQ(rig.write_status_, hal::Status::kNotReady);
  EXPECT_EQ(rig.read_status_, hal::Status::kNotReady);
  for (int i = 0; i < kJoints; ++i) EXPECT_EQ(rig.plant_->drive(i).nmt_state(), co::NmtState::kPreOperational);
}

// ------------------------------------------------------------------------------------------------
// 3. A drive that never boots.

TEST(CanMaster, DriveThatNeverBootsFailsWithBootTimeoutAndNoHang) {
  canopen::MasterConfig mc;
  sim::BusPlantConfig pc;
  pc.silent_joints = {1};  // node 2
  Rig rig(mc, pc);
  const int ms = rig.startup();
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kFailed);
  EXPECT_LT(ms, kStartupLimitMs);  // the loop ended on the master's verdict, not the fixture's bound
  EXPECT_GT(ms, static_cast<int>(mc.boot_timeout_ms));
  EXPECT_LE(ms, static_cast<int>(mc.boot_timeout_ms) + 3);
  const canopen::MasterFault& f = rig.master_->fault();
  EXPECT_EQ(f.error, canopen::MasterError::kBootTimeout);
  EXPECT_EQ(f.node, 2);
  const std::string text = describe(f);
  EXPECT_NE(text.find("node 2"), std::string::npos) << text;
  EXPECT_NE(text.find("boot-up"), std::string::npos) << text;
  // It waited for every node before configuring any: no SDO at all; the other nodes booted twice
  // (power-on, then after the NMT reset communication).
  EXPECT_EQ(rig.master_->counters().sdo_transfers, 0u);
  EXPECT_EQ(count_sdo(rig.rec_.frames, rig.fw_->index()).requests, 0);
  std::array<int, 33> boot_ups{};
  for (const Seen& s : rig.rec_.frames) {
    std::uint8_t node = 0;
    co::NmtState state{};
    if (co::decode_heartbeat(s.frame, node, state) && state == co::NmtState::kBootUp && node < boot_ups.size()) ++boot_ups[node];
  }
  EXPECT_EQ(boot_ups[1], 2);
  EXPECT_EQ(boot_ups[2], 0);
  EXPECT_EQ(boot_ups[3], 2);
  EXPECT_EQ(boot_ups[co::kNavNode], 2);
  std::printf("[ boot timeout ] failed after %d ms: %s\n", ms, text.c_str());
}

// A shorter boot timeout is honoured the same way.
TEST(CanMaster, BootTimeoutFollowsTheConfiguredValue) {
  canopen::MasterConfig mc;
  mc.boot_timeout_ms = 50;
  sim::BusPlantConfig pc;
  pc.silent_nav = true;
  Rig rig(mc, pc);
  const int ms = rig.startup();
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kFailed);
  EXPECT_EQ(rig.master_->fault().error, canopen::MasterError::kBootTimeout);
  EXPECT_EQ(rig.master_->fault().node, co::kNavNode);
  EXPECT_GT(ms, 50);
  EXPECT_LE(ms, 53);
  EXPECT_NE(describe(rig.master_->fault()).find("node 32 (navigation node)"), std::string::npos)
      << describe(rig.master_->fault());
}

// ------------------------------------------------------------------------------------------------
// 5. A drive fault in the run.

TEST(CanMaster, DriveFaultInTheRunIsReportedWithinOneCycle) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  ASSERT_LT(rig.startup(), kStartupLimitMs);
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational);
  const std::array<double, kJoints> command{0.01, 0.01, 0.01};
  std::array<hal::JointMeasurement, kJoints> m{};
  for (int k = 0; k < 20; ++k) rig.cycle(command, &m);
  for (const auto& j : m) ASSERT_EQ(j.health, JointHealth::kOk);
  const std::uint64_t emcy_before = rig.master_->counters().emcy_received;
  rig.rec_.frames.clear();

  // Between two cycles, joint 1 (node 2) detects an over-current.
  rig.plant_->drive(1).inject_fault(0x2310);
  EXPECT_EQ(rig.plant_->drive(1).drive_state(), co::DriveState::kFaultReactionActive);
  rig.cycle(command, &m);
  EXPECT_EQ(m[1].health, JointHealth::kDriveFault);
  EXPECT_EQ(m[0].health, JointHealth::kOk);
  EXPECT_EQ(m[2].health, JointHealth::kOk);
  EXPECT_EQ(rig.master_->counters().emcy_received, emcy_before + 1);
  EXPECT_EQ(rig.plant_->drive(1).drive_state(), co::DriveState::kFault);  // completed at the SYNC
  EXPECT_EQ(rig.plant_->drive(1).error_code(), 0x2310);
  // EMCY 0x82 [0x10, 0x23, 0x03 (generic | current), 0, 0, 0, 0, 0]; the TPDO1 statusword 0x0208.
  const Seen* emcy = nullptr;
  const Seen* tpdo1 = nullptr;
  for (const Seen& s : rig.rec_.frames) {
    if (s.frame.can_id() == co::emcy_id(2)) emcy = &s;
    if (s.frame.can_id() == co::tpdo_id(1, 2)) tpdo1 = &s;
  }
  ASSERT_NE(emcy, nullptr);
  ASSERT_EQ(emcy->frame.len, 8);
  const std::array<std::uint8_t, 8> expected{0x10, 0x23, 0x03, 0, 0, 0, 0, 0};
  for (std::size_t b = 0; b < 8; ++b) EXPECT_EQ(emcy->frame.data[b], expected[b]) << b;
  ASSERT_NE(tpdo1, nullptr);
  EXPECT_EQ(co::get_u16(&tpdo1->frame.data[4]), 0x0208);
  // The faulted drive brakes (not torque off): in CSV it demands velocity 0, so with
  // the others still in CSV the plant stays in the velocity kind with joint 1 held at rest.
  EXPECT_EQ(rig.plant_->last_kind(), sim::DriveKind::kVelocityIdeal);
  EXPECT_EQ(rig.plant_->last_command()(1), 0.0);
  EXPECT_NEAR(rig.plant_->last_command()(0), command[0], 1e-12);
  EXPECT_NEAR(rig.plant_->last_command()(2), command[2], 1e-12);
  EXPECT_EQ(rig.plant_->plant().state().dq(1), 0.0);
  // It stays reported while the fault lasts.
  for (int k = 0; k < 5; ++k) {
    rig.cycle(command, &m);
    EXPECT_EQ(m[1].health, JointHealth::kDriveFault);
    EXPECT_EQ(m[0].health, JointHealth::kOk);
  }
  EXPECT_EQ(rig.master_->counters().emcy_received, emcy_before + 1);
  EXPECT_EQ(rig.plant_->stats().mixed_cycles, 0u);  // the braked joint is a velocity demand
  EXPECT_EQ(rig.plant_->plant().state().dq(1), 0.0);
}

// ------------------------------------------------------------------------------------------------
// 6. The in-cycle timeline of the bus model.

TEST(CanMaster, InCycleTimelineOfAVelocityModeCycle) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  ASSERT_LT(rig.startup(), kStartupLimitMs);
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational);
  rig.bus_.clear_trace();
  const std::array<double, kJoints> command{0.01, -0.01, 0.02};
  struct CycleTimes {
    std::uint64_t start;
    std::uint8_t counter;
  };
  std::vector<CycleTimes> cycles;
  for (int k = 0; k < 200; ++k) {
    rig.cycle(command);
    cycles.push_back({rig.cycle_start_, rig.master_->sync_counter()});
  }
  const std::vector<hal::sim::BusTraceEntry>& trace = rig.bus_.trace();

  // Worst-case frame times at 1 Mbit/s (55 + 10 s bits): SYNC [counter] 65 µs, TPDO1 (6 bytes)
  // 115 µs, nav frame 0 (8 bytes) 135 µs, RPDO1 (4 bytes) 95 µs.
  EXPECT_EQ(co::classic_worst_case_bits(1), 65u);
  EXPECT_EQ(co::classic_worst_case_bits(6), 115u);
  EXPECT_EQ(co::classic_worst_case_bits(8), 135u);
  EXPECT_EQ(co::classic_worst_case_bits(4), 95u);

  std::array<std::uint64_t, 11> last_tpdo_by_counter{};
  std::array<std::uint64_t, 11> last_rpdo_by_counter{};
  int checked = 0;
  for (std::size_t c = 0; c < cycles.size(); ++c) {
    const std::uint64_t t0 = cycles[c].start;
    const std::uint64_t t1 = t0 + kMs;
    std::vector<hal::sim::BusTraceEntry> in;
    for (const auto& e : trace)
      if (e.start_ns >= t0 && e.start_ns < t1) in.push_back(e);
    ASSERT_FALSE(in.empty());
    // Every cycle: SYNC at the cycle time, on an idle bus; nothing spills into the next ms.
    EXPECT_EQ(in.front().id, co::kSyncId);
    EXPECT_EQ(in.front().start_ns, t0);
    EXPECT_EQ(in.front().end_ns - in.front().start_ns, 65 * kUs);
    EXPECT_LE(in.back().end_ns, t1);
    bool heartbeat = false;
    std::uint64_t last_tpdo = 0, first_rpdo = UINT64_MAX, last_rpdo = 0;
    for (const auto& e : in) {
      if (co::classify(e.id).service == co::Service::kHeartbeat) heartbeat = true;
      if (is_tpdo(e.id)) last_tpdo = std::max(last_tpdo, e.end_ns - t0);
      if (is_rpdo(e.id)) {
        first_rpdo = std::min(first_rpdo, e.start_ns - t0);
        last_rpdo = std::max(last_rpdo, e.end_ns - t0);
      }
    }
    EXPECT_GE(first_rpdo, last_tpdo);  // the RPDOs follow the TPDOs
    const std::uint8_t counter = cycles[c].counter;
    last_tpdo_by_counter[counter] = std::max(last_tpdo_by_counter[counter], last_tpdo);
    last_rpdo_by_counter[counter] = std::max(last_rpdo_by_counter[counter], last_rpdo);
    if (counter != 1 || heartbeat) continue;
    // A counter-1 cycle without heartbeats: the exact timeline.
    ++checked;
    ASSERT_EQ(in.size(), 1u + 4u + 3u);
    const std::uint32_t order[] = {co::kSyncId, 0x181, 0x182, 0x183, co::nav_frame_id(0), 0x201, 0x202, 0x203};
    const std::uint64_t ends_us[] = {65, 180, 295, 410, 545, 640, 735, 830};
    std::uint64_t start = t0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      SCOPED_TRACE("frame " + std::to_string(i));
      EXPECT_EQ(in[i].id, order[i]);
      EXPECT_EQ(in[i].start_ns, start);  // back to back
      EXPECT_EQ(in[i].end_ns, t0 + ends_us[i] * kUs);
      start = in[i].end_ns;
    }
    EXPECT_EQ(last_tpdo, 545 * kUs);  // 65 + 3 × 115 + 135
    EXPECT_EQ(first_rpdo, 545 * kUs);
    EXPECT_EQ(last_rpdo, 830 * kUs);  // + 3 × 95, no compute time modelled here
  }
  EXPECT_GE(checked, 15);
  // Over the whole frame of 10 cycles the last TPDO is latest, 545 µs, in counters 1..4 (nav frames
  // of 8 bytes); counter 5 carries the 7-byte nav frame 4 (535 µs), counters 6..8 a TPDO2 (525 µs).
  // (Heartbeat cycles can push the RPDOs, not the TPDOs: heartbeats lose arbitration to every PDO.)
  const std::array<std::uint64_t, 11> expected_tpdo_us{0, 545, 545, 545, 545, 535, 525, 525, 525, 410, 410};
  for (std::size_t c = 1; c <= 10; ++c) EXPECT_EQ(last_tpdo_by_counter[c], expected_tpdo_us[c] * kUs) << "counter " << c;
  std::uint64_t worst_rpdo = 0;
  for (std::size_t c = 1; c <= 10; ++c) worst_rpdo = std::max(worst_rpdo, last_rpdo_by_counter[c]);
  std::printf("[ timeline ] last TPDO per counter 1..10 (us):");
  for (std::size_t c = 1; c <= 10; ++c) std::printf(" %llu", static_cast<unsigned long long>(last_tpdo_by_counter[c] / kUs));
  std::printf("; worst last RPDO %llu us\n", static_cast<unsigned long long>(worst_rpdo / kUs));
  EXPECT_LT(worst_rpdo, kMs);
}

// ------------------------------------------------------------------------------------------------
// 7. The CiA 402 walk back to Operation enabled: from Fault and Quick stop active, in the run
//    (request(kEnableOperation), over RPDO2) and at start-up (over SDO).

// The controlwords the master sent to `node` over RPDO2, in order.
std::vector<std::uint16_t> rpdo2_controlwords(const std::vector<Seen>& frames, std::uint8_t node) {
  std::vector<std::uint16_t> cw;
  for (const Seen& s : frames)
    if (s.frame.can_id() == co::rpdo_id(2, node) && s.frame.len == co::kRpdoControlwordLength)
      cw.push_back(co::get_u16(s.frame.data.data()));
  return cw;
}
// The controlwords the master wrote to `node` by SDO, in order.
std::vector<std::uint16_t> sdo_controlwords(const std::vector<Seen>& frames, std::uint8_t node) {
  std::vector<std::uint16_t> cw;
  for (const Seen& s : frames) {
    if (s.frame.can_id() != co::sdo_rx_id(node)) continue;
    const co::SdoMessage m = co::decode_sdo(s.frame);
    if (m.kind == co::SdoKind::kDownloadRequest && m.index == co::object::kControlword)
      cw.push_back(static_cast<std::uint16_t>(m.value));
  }
  return cw;
}
// Repeats removed (the run's walk may send a step twice: it reads the statusword of the TPDO1 sent
// at this cycle's SYNC, before the last controlword had arrived).
std::vector<std::uint16_t> steps(std::vector<std::uint16_t> cw) {
  cw.erase(std::unique(cw.begin(), cw.end()), cw.end());
  return cw;
}

TEST(CanMaster, ReenableResetsAPersistentFaultWithARisingEdgeOnceItClears) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  ASSERT_LT(rig.startup(), kStartupLimitMs);
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational);
  const std::array<double, kJoints> hold{0.0, 0.0, 0.0};
  std::array<hal::JointMeasurement, kJoints> m{};
  for (int k = 0; k < 20; ++k) rig.cycle(hold, &m);
  const auto state = [&](int i) { return rig.plant_->drive(i).drive_state(); };

  // Joint 1 (node 2) faults, and the cause persists: the fault reset does not take.
  rig.plant_->drive(1).inject_fault(0x2310, true);
  for (int k = 0; k < 3; ++k) rig.cycle(hold, &m);
  EXPECT_EQ(m[1].health, JointHealth::kDriveFault);
  ASSERT_EQ(rig.master_->request(hal::DriveRequest::kFaultReset), hal::Status::kOk);
  for (int k = 0; k < 3; ++k) rig.cycle(hold, &m);
  EXPECT_EQ(state(1), co::DriveState::kFault);

  // The walk cannot pass Fault while the cause persists; the other drives are left alone.
  rig.rec_.frames.clear();
  ASSERT_EQ(rig.master_->request(hal::DriveRequest::kEnableOperation), hal::Status::kOk);
  for (int k = 0; k < 10; ++k) rig.cycle(hold, &m);
  EXPECT_EQ(state(1), co::DriveState::kFault);
  EXPECT_EQ(m[1].health, JointHealth::kDriveFault);

  // Once it has cleared, a fault reset with a rising edge of bit 7 takes, and the walk goes on.
  rig.plant_->drive(1).clear_fault_condition();
  int cycles = 0;
  for (; cycles < 50 && state(1) != co::DriveState::kOperationEnabled; ++cycles) rig.cycle(hold, &m);
  EXPECT_EQ(state(1), co::DriveState::kOperationEnabled);
  EXPECT_LE(cycles, 10);
  rig.cycle(hold, &m);
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_EQ(state(i), co::DriveState::kOperationEnabled) << "joint " << i;
    EXPECT_EQ(m[static_cast<std::size_t>(i)].health, JointHealth::kOk) << "joint " << i;
  }

  const std::vector<std::uint16_t> cw = rpdo2_controlwords(rig.rec_.frames, 2);
  ASSERT_GE(cw.size(), 4u);
  // The last controlword before was the fault reset: bit 7 goes low first, and no fault reset
  // follows another (each is a rising edge).
  EXPECT_EQ(cw.front(), co::controlword::kDisableVoltage);
  for (std::size_t k = 1; k < cw.size(); ++k)
    EXPECT_FALSE((cw[k] & co::controlword::kFaultReset) != 0 && (cw[k - 1] & co::controlword::kFaultReset) != 0) << k;
  std::string text;
  for (const std::uint16_t c : cw) text += " " + std::to_string(c);
  SCOPED_TRACE("controlwords to node 2:" + text);
  // The walk from the reset that took: the last fault reset, then (one disable voltage, while the
  // statusword read still shows Fault), shutdown, switch on, enable operation.
  const auto reset = std::find(cw.rbegin(), cw.rend(), co::controlword::kFaultReset);
  ASSERT_NE(reset, cw.rend());
  std::vector<std::uint16_t> after = steps(std::vector<std::uint16_t>(reset.base(), cw.end()));
  if (!after.empty() && after.front() == co::controlword::kDisableVoltage) after.erase(after.begin());
  EXPECT_EQ(after, (std::vector<std::uint16_t>{co::controlword::kShutdown, co::controlword::kSwitchOn,
                                               co::controlword::kEnableOperation}));
  EXPECT_TRUE(rpdo2_controlwords(rig.rec_.frames, 1).empty());
  EXPECT_TRUE(rpdo2_controlwords(rig.rec_.frames, 3).empty());
}

TEST(CanMaster, ReenableAfterQuickStopGoesThroughSwitchOnDisabled) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  ASSERT_LT(rig.startup(), kStartupLimitMs);
  ASSERT_EQ(rig.master_->request(hal::DriveRequest::kQuickStop), hal::Status::kOk);
  for (int k = 0; k < 3; ++k) rig.cycle();
  for (int i = 0; i < kJoints; ++i) ASSERT_EQ(rig.plant_->drive(i).drive_state(), co::DriveState::kQuickStopActive);

  rig.rec_.frames.clear();
  ASSERT_EQ(rig.master_->request(hal::DriveRequest::kEnableOperation), hal::Status::kOk);
  std::array<hal::JointMeasurement, kJoints> m{};
  for (int k = 0; k < 12; ++k) rig.cycle(std::nullopt, &m);
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_EQ(rig.plant_->drive(i).drive_state(), co::DriveState::kOperationEnabled) << "joint " << i;
    EXPECT_EQ(m[static_cast<std::size_t>(i)].health, JointHealth::kOk) << "joint " << i;
    EXPECT_EQ(steps(rpdo2_controlwords(rig.rec_.frames, static_cast<std::uint8_t>(co::kFirstJointNode + i))),
              (std::vector<std::uint16_t>{co::controlword::kDisableVoltage, co::controlword::kShutdown,
                                          co::controlword::kSwitchOn, co::controlword::kEnableOperation}))
        << "joint " << i;
  }
}

TEST(CanMaster, StartUpWalksDrivesInQuickStopActiveToOperationEnabled) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  ASSERT_LT(rig.startup(), kStartupLimitMs);
  ASSERT_EQ(rig.master_->request(hal::DriveRequest::kQuickStop), hal::Status::kOk);
  for (int k = 0; k < 3; ++k) rig.cycle();
  for (int i = 0; i < kJoints; ++i) ASSERT_EQ(rig.plant_->drive(i).drive_state(), co::DriveState::kQuickStopActive);

  // A master that starts now (the firmware restarted) finds the drives in Quick stop active: NMT
  // reset communication leaves their power state as it is.
  rig.master_ = std::make_unique<canopen::CanopenMaster<kJoints>>(*rig.fw_, mc);
  rig.rec_.frames.clear();
  EXPECT_LT(rig.startup(false), kStartupLimitMs);
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational) << describe(rig.master_->fault());
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_EQ(rig.plant_->drive(i).drive_state(), co::DriveState::kOperationEnabled) << "joint " << i;
    // One SDO write per transition: disable voltage (12), shutdown, switch on, enable operation.
    EXPECT_EQ(sdo_controlwords(rig.rec_.frames, static_cast<std::uint8_t>(co::kFirstJointNode + i)),
              (std::vector<std::uint16_t>{co::controlword::kDisableVoltage, co::controlword::kShutdown,
                                          co::controlword::kSwitchOn, co::controlword::kEnableOperation}))
        << "joint " << i;
  }
}

// A heartbeat that a node sent before it handled the NMT start can reach the master after the
// start: it still says Pre-operational. The node's PDOs and statuswords say it runs, so the master
// does not take that heartbeat's state; a Pre-operational heartbeat after the node's first
// Operational one is a node that left Operational.
TEST(CanMaster, APreOperationalHeartbeatThatCrossedTheStartIsNotALossOfOperational) {
  canopen::MasterConfig mc;
  Rig rig(mc);
  rig.plant_->boot(rig.t_);
  for (int ms = 0; ms < kStartupLimitMs && rig.master_->phase() < canopen::MasterPhase::kEnable; ++ms, rig.t_ += kMs) {
    rig.bus_.advance_to(rig.t_);
    rig.master_->poll(rig.t_);
    rig.bus_.deliver_all();
    while (rig.plant_->poll(rig.t_)) {
    }
    rig.bus_.deliver_all();
  }
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kEnable);
  ASSERT_EQ(rig.tester_->send(co::encode_heartbeat(2, co::NmtState::kPreOperational)), hal::Status::kOk);
  rig.bus_.deliver_all();
  ASSERT_LT(rig.startup(false), kStartupLimitMs);
  ASSERT_EQ(rig.master_->phase(), canopen::MasterPhase::kOperational);
  std::array<hal::JointMeasurement, kJoints> m{};
  for (int k = 0; k < 250; ++k) {
    rig.cycle(std::array<double, kJoints>{0.0, 0.0, 0.0}, &m);
    for (const auto& j : m) ASSERT_NE(j.health, JointHealth::kNotOperational) << "cycle " << k;
  }
  // Every node has reported Operational by now (heartbeats every 100 ms): a Pre-operational
  // heartbeat is believed.
  ASSERT_EQ(rig.tester_->send(co::encode_heartbeat(2, co::NmtState::kPreOperational)), hal::Status::kOk);
  rig.bus_.deliver_all();
  rig.cycle(std::array<double, kJoints>{0.0, 0.0, 0.0}, &m);
  EXPECT_EQ(m[1].health, JointHealth::kNotOperational);
  EXPECT_EQ(m[0].health, JointHealth::kOk);
}

}  // namespace
}  // namespace ff::test
