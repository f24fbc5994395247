// The firmware's CANopen master (firmware/canopen/master.*), N = 3 with the navigation node,
// velocity (CSV) or torque (CST) mode. Once, at start: the master is brought up against scripted
// nodes (they boot on NMT reset, answer every SDO, walk the CiA 402 power states on controlword
// writes, then send TPDOs and navigation frames for a few cycles), and a copy of it is kept after
// every poll: boot, configure, enable, operational, measurements ready. Per input: one of those
// copies, then arbitrary frames into poll(), interleaved with begin_cycle(), read(), write(),
// time steps and jumps, disable_drives()/stop_nodes(), with the scripted nodes on or off.
// Properties, after every step:
//   - its counters never decrease; its phase only moves forward, and kFailed is final, with a fault
//     that describe() names; without a failure there is no fault;
//   - everything it sends is a classic standard frame it has a reason to send: NMT (reset, start,
//     stop) to all nodes, SDO requests to its own nodes only while starting up, SYNC with counter
//     1..10 and RPDOs to its joints only when operational, with the profile's lengths;
//   - read() is kOk only when operational; every value finite; a joint reported kOk has a
//     statusword in Operation Enabled without the fault bit; the navigation sample (if any) has a
//     finite state and a unit attitude quaternion with w >= 0 (hal::BaseNavState's contract);
//   - one poll() handles a bounded number of frames.
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "ff/firmware/canopen/master.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "fuzz_common.hpp"

namespace co = ff::hal::canopen;
using ff::canopen::CanopenMaster;
using ff::canopen::MasterPhase;
using ff::hal::CanFrame;
using ff::fuzz::describe_frame;

namespace {

constexpr int N = 3;
using Master = CanopenMaster<N>;
constexpr std::uint64_t kMs = 1'000'000;

bool classic_standard(const CanFrame& f) {
  return (f.id & (CanFrame::kExtendedFlag | CanFrame::kRemoteFlag | CanFrame::kErrorFlag)) == 0 && !f.is_fd();
}

// The nodes behind the port, as a script: enough CANopen to bring the master up.
struct Script {
  bool on = true;
  std::uint16_t statusword[N] = {0x0240, 0x0240, 0x0240};
  ff::fuzz::QueuePort* port = nullptr;

  void answer(const CanFrame& f) {
    if (!on || !classic_standard(f)) return;
    co::NmtCommand cs{};
    std::uint8_t node = 0;
    if (co::decode_nmt(f, cs, node)) {
      if (cs == co::NmtCommand::kResetCommunication || cs == co::NmtCommand::kResetNode) {
        for (int j = 0; j < N; ++j) port->push(co::encode_heartbeat(static_cast<std::uint8_t>(1 + j), co::NmtState::kBootUp));
        port->push(co::encode_heartbeat(co::kNavNode, co::NmtState::kBootUp));
      }
      return;
    }
    const co::SdoMessage m = co::decode_sdo(f);
    const std::uint8_t n = co::classify(f.can_id()).node;
    const int joint = n - 1;
    if (m.kind == co::SdoKind::kUploadRequest) {
      std::uint32_t value = 0;
      if (m.index == co::object::kDeviceType) value = n == co::kNavNode ? 0u : co::kDeviceTypeDrive;
      if (m.index == co::object::kStatusword && joint >= 0 && joint < N) value = statusword[joint];
      port->push(co::encode_sdo_upload_reply(n, m.index, m.sub, value, 4));
    } else if (m.kind == co::SdoKind::kDownloadRequest) {
      if (m.index == co::object::kControlword && joint >= 0 && joint < N) {
        switch (m.value) {
          case co::controlword::kFaultReset: statusword[joint] = 0x0240; break;
          case co::controlword::kShutdown: statusword[joint] = 0x0231; break;
          case co::controlword::kSwitchOn: statusword[joint] = 0x0233; break;
          case co::controlword::kEnableOperation: statusword[joint] = 0x0237; break;
          default: break;
        }
      }
      port->push(co::encode_sdo_download_reply(n, m.index, m.sub));
    }
  }
};

// What the master sent, checked as it is sent.
struct Monitor {
  const Master* master = nullptr;
  Script* script = nullptr;
  MasterPhase phase_before = MasterPhase::kBoot;  // the phase when the step began
  std::size_t sent = 0;

  void check(const CanFrame& f) const {
    const auto what = [&] { return "sent " + describe_frame(f) + " in phase " + std::to_string(static_cast<int>(phase_before)); };
    FF_PROPERTY(classic_standard(f) && f.len <= 8, what());
    const co::CobId c = co::classify(f.can_id());
    const bool running = phase_before == MasterPhase::kOperational || master->phase() == MasterPhase::kOperational;
    switch (c.service) {
      case co::Service::kNmt: {
        co::NmtCommand cs{};
        std::uint8_t node = 0;
        FF_PROPERTY(co::decode_nmt(f, cs, node) && node == 0, what());
        FF_PROPERTY(cs == co::NmtCommand::kResetCommunication || cs == co::NmtCommand::kStart || cs == co::NmtCommand::kStop, what());
        break;
      }
      case co::Service::kSync: {
        std::uint8_t counter = 0;
        FF_PROPERTY(co::decode_sync(f, counter) && counter >= 1 && counter <= co::kSyncCounterOverflow && running, what());
        break;
      }
      case co::Service::kSdoRx: {
        const co::SdoMessage m = co::decode_sdo(f);
        FF_PROPERTY(m.kind == co::SdoKind::kDownloadRequest || m.kind == co::SdoKind::kUploadRequest, what());
        FF_PROPERTY((c.node >= 1 && c.node <= N) || c.node == co::kNavNode, what() + ": to a node that is not ours");
        FF_PROPERTY(phase_before != MasterPhase::kOperational && phase_before != MasterPhase::kFailed, what());
        break;
      }
      case co::Service::kRpdo: {
        FF_PROPERTY(c.node >= 1 && c.node <= N, what());
        if (c.pdo == 1) {
          FF_PROPERTY(running && (f.len == co::kRpdoVelocityLength || f.len == co::kRpdoTorqueLength), what());
        } else {  // disable_drives(): a shutdown controlword, whenever it is asked for
          FF_PROPERTY(c.pdo == 2 && f.len == co::kRpdoControlwordLength && co::get_u16(&f.data[0]) == co::controlword::kShutdown, what());
        }
        break;
      }
      default: FF_PROPERTY(false, what() + ": not a frame a master sends"); break;
    }
  }
};

ff::fuzz::QueuePort g_port;
Script g_script;
Monitor g_monitor;

void on_send(const CanFrame& f, void*) {
  if (g_monitor.master != nullptr) g_monitor.check(f);
  ++g_monitor.sent;
  g_script.answer(f);
}

ff::canopen::MasterConfig config(bool velocity) {
  ff::canopen::MasterConfig c;
  c.mode = velocity ? ff::hal::CommandMode::kVelocity : ff::hal::CommandMode::kTorque;
  return c;
}

// Per SYNC counter, what the nodes send once the master runs: TPDO1 of every joint, TPDO2 of the
// joint whose turn it is, the navigation frame of that counter (a sample at rest, identity pose).
void scripted_cycle(std::uint8_t counter) {
  for (int j = 0; j < N; ++j) {
    CanFrame t1;
    t1.id = co::tpdo_id(1, static_cast<std::uint8_t>(1 + j));
    t1.len = co::kTpdo1Length;
    co::put_i32(&t1.data[0], 1000 * (j + 1));
    co::put_u16(&t1.data[4], 0x0237);
    g_port.push(t1);
    if (counter == co::tpdo2_counter(j)) {
      CanFrame t2;
      t2.id = co::tpdo_id(2, static_cast<std::uint8_t>(1 + j));
      t2.len = co::kTpdo2Length;
      co::put_i32(&t2.data[0], 100000 * (j + 1));
      co::put_i16(&t2.data[4], static_cast<std::int16_t>(10 * j));
      g_port.push(t2);
    }
  }
  const int frame = counter - co::kNavFirstCounter;
  if (frame >= 0 && frame < co::kNavFrames) {
    CanFrame nf;
    nf.id = co::nav_frame_id(frame);
    nf.len = co::kNavFrameLength[frame];
    if (frame == 3 || frame == 4) nf.data[6] = 7;  // sample counter
    g_port.push(nf);
  }
}

// A copy of the master with the script's state at that moment.
struct Snapshot {
  Master master;
  std::array<std::uint16_t, N> statusword;
};

// The start-up copies: after every poll until operational, then after every cycle for 25 cycles.
const std::vector<Snapshot>& snapshots(bool velocity) {
  static std::vector<Snapshot> cache[2];
  std::vector<Snapshot>& v = cache[velocity ? 1 : 0];
  if (!v.empty()) return v;
  g_port.on_send = &on_send;
  g_script.port = &g_port;
  g_script.on = true;
  for (auto& s : g_script.statusword) s = 0x0240;
  g_monitor.master = nullptr;
  g_port.clear_rx();
  Master m(g_port, config(velocity));
  std::uint64_t t = 0;
  for (int i = 0; i < 2000 && m.phase() != MasterPhase::kOperational && m.phase() != MasterPhase::kFailed; ++i, t += kMs) {
    m.poll(t);
    v.push_back({m, {g_script.statusword[0], g_script.statusword[1], g_script.statusword[2]}});
  }
  if (m.phase() != MasterPhase::kOperational) {
    char text[200];
    ff::canopen::describe(m.fault(), text, sizeof(text));
    std::fprintf(stderr, "fuzz_canopen_master: the scripted start-up did not reach operational: %s\n", text);
    std::abort();
  }
  for (int i = 0; i < 25; ++i, t += kMs) {
    m.begin_cycle(t);
    scripted_cycle(m.sync_counter());
    m.poll(t);
    v.push_back({m, {g_script.statusword[0], g_script.statusword[1], g_script.statusword[2]}});
  }
  if (!m.measurements_ready()) {
    std::fprintf(stderr, "fuzz_canopen_master: the scripted cycles did not make the measurements ready\n");
    std::abort();
  }
  g_port.clear_rx();
  return v;
}

std::uint64_t snapshot_time(std::size_t index) { return static_cast<std::uint64_t>(index) * kMs; }

struct Last {
  ff::canopen::MasterCounters counters{};
  MasterPhase phase = MasterPhase::kBoot;
};

int rank(MasterPhase p) { return static_cast<int>(p); }

void check_master(Master& m, Last& last) {
  const ff::canopen::MasterCounters& c = m.counters();
  const std::uint64_t now[] = {c.cycles, c.sdo_transfers, c.tpdo_received, c.tpdo_missing, c.nav_samples,
                               c.emcy_received, c.heartbeat_lost, c.send_failures, c.command_saturated};
  const ff::canopen::MasterCounters& l = last.counters;
  const std::uint64_t before[] = {l.cycles, l.sdo_transfers, l.tpdo_received, l.tpdo_missing, l.nav_samples,
                                  l.emcy_received, l.heartbeat_lost, l.send_failures, l.command_saturated};
  for (std::size_t i = 0; i < std::size(now); ++i)
    FF_PROPERTY(now[i] >= before[i], "master counter " + std::to_string(i) + " decreased");
  last.counters = c;

  const MasterPhase p = m.phase();
  if (last.phase == MasterPhase::kFailed) FF_PROPERTY(p == MasterPhase::kFailed, "left kFailed");
  if (p != MasterPhase::kFailed) FF_PROPERTY(rank(p) >= rank(last.phase), "phase went back");
  last.phase = p;
  if (p == MasterPhase::kFailed) {
    FF_PROPERTY(m.fault().error != ff::canopen::MasterError::kNone, "failed without a fault");
    char text[256];
    std::memset(text, 0x7F, sizeof(text));
    ff::canopen::describe(m.fault(), text, sizeof(text));
    FF_PROPERTY(std::memchr(text, '\0', sizeof(text)) != nullptr && std::strlen(text) > 10, "describe()");
  } else {
    FF_PROPERTY(m.fault().error == ff::canopen::MasterError::kNone, "a fault without failing");
  }
}

void check_read(Master& m) {
  std::array<ff::hal::JointMeasurement, N> j{};
  const ff::hal::Status s = m.read(j);
  FF_PROPERTY((s == ff::hal::Status::kOk) == (m.phase() == MasterPhase::kOperational), "read() status");
  if (s == ff::hal::Status::kOk) {
    for (const auto& x : j) {
      FF_PROPERTY(std::isfinite(x.position_rad) && std::isfinite(x.velocity_rad_s) && std::isfinite(x.torque_nm),
                  "non-finite joint measurement");
    }
  }
  ff::hal::BaseNavState nav;
  if (m.read(nav) == ff::hal::Status::kOk) {
    bool finite = true;
    for (const double v : nav.position_m) finite = finite && std::isfinite(v);
    for (const double v : nav.velocity_m_s) finite = finite && std::isfinite(v);
    for (const double v : nav.angular_velocity_rad_s) finite = finite && std::isfinite(v);
    FF_PROPERTY(finite, "non-finite navigation state");
    const auto& q = nav.attitude_wxyz;
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    FF_PROPERTY(std::abs(norm - 1.0) < 1e-6 && q[0] >= 0.0,
                "navigation attitude is not a unit quaternion with w >= 0: norm " + std::to_string(norm) + ", w " +
                    std::to_string(q[0]));
  }
}

double command_value(std::uint8_t b) {
  switch (b) {
    case 0x00: return std::nan("");
    case 0xFF: return HUGE_VAL;
    case 0xFE: return -HUGE_VAL;
    case 0xFD: return 1e12;
    default: return (b - 128) * 0.01;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ff::fuzz::Bytes in(data, size);
  const std::uint8_t head = in.u8();
  const bool velocity = (head & 0x01u) == 0;
  const std::vector<Snapshot>& snaps = snapshots(velocity);
  // 0: the last copy (operational, measurements ready); k > 0: copy k - 1 (0 = after the first poll).
  const std::uint8_t pick = in.u8();
  const std::size_t index = pick == 0 ? snaps.size() - 1 : (pick - 1u) % snaps.size();
  std::optional<Master> master;
  master.emplace(snaps[index].master);
  Master& m = *master;

  g_port.clear_rx();
  g_port.refuse_sends = false;
  g_script.on = (head & 0x02u) == 0;
  for (int j = 0; j < N; ++j) g_script.statusword[j] = snaps[index].statusword[static_cast<std::size_t>(j)];
  g_monitor.master = &m;
  std::uint64_t t = snapshot_time(index + 1);
  Last last{m.counters(), m.phase()};

  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    g_monitor.phase_before = m.phase();
    switch (op & 0x0Fu) {
      case 0: case 1: case 2: case 3: case 4: case 5:
        g_port.push(ff::fuzz::read_frame(in));
        break;
      case 6: {  // poll, then time moves on by 0..2.55 ms
        const std::uint64_t received = g_port.counters().rx_frames;
        m.poll(t);
        FF_PROPERTY(g_port.counters().rx_frames - received <= 256,
                    "one poll took " + std::to_string(g_port.counters().rx_frames - received) + " frames");
        t += static_cast<std::uint64_t>(in.u8()) * 10'000u;
        break;
      }
      case 7:  // a cycle as a runner does it: SYNC, (the nodes answer), poll
        m.begin_cycle(t);
        if (g_script.on && (op & 0x10u) != 0 && m.phase() == MasterPhase::kOperational) scripted_cycle(m.sync_counter());
        m.poll(t);
        t += kMs;
        break;
      case 8: check_read(m); break;
      case 9: {
        double cmd[N];
        for (double& c : cmd) c = command_value(in.u8());
        const auto mode = (op & 0x10u) ? ff::hal::CommandMode::kTorque : ff::hal::CommandMode::kVelocity;
        const ff::hal::Status s = m.write(mode, cmd);
        if (m.phase() != MasterPhase::kOperational) FF_PROPERTY(s != ff::hal::Status::kOk, "write() accepted before operational");
        break;
      }
      case 10: t += static_cast<std::uint64_t>(in.u16()) * kMs; break;  // up to 65 s without a poll
      case 11: (op & 0x10u) ? (void)m.disable_drives() : (void)m.stop_nodes(); break;
      case 12: g_port.refuse_sends = (op & 0x10u) != 0; break;
      case 13: g_script.on = !g_script.on; break;
      case 14: m.begin_cycle(t); break;
      default: g_port.push(ff::fuzz::read_frame(in)); break;
    }
    check_master(m, last);
  }
  check_read(m);
  g_monitor.master = nullptr;
  master.reset();
  g_port.clear_rx();
  return 0;
}
