#include "ff/firmware/canopen/master.hpp"

#include <cmath>
#include <cstdio>

#include "ff/firmware/joint_counts.hpp"

namespace ff::canopen {

namespace co = hal::canopen;

namespace {
constexpr std::uint64_t kMs = 1'000'000;

const char* error_text(MasterError e) {
  switch (e) {
    case MasterError::kNone: return "no fault";
    case MasterError::kBootTimeout: return "never sent its boot-up message";
    case MasterError::kSdoTimeout: return "did not answer SDO";
    case MasterError::kSdoAbort: return "aborted SDO";
    case MasterError::kWrongDevice: return "has the wrong device type in";
    case MasterError::kEnableTimeout: return "did not reach Operation Enabled; last statusword";
    case MasterError::kSendFailed: return "could not be addressed (send failed) at";
    case MasterError::kBadLayout: return "is on a bus the master has no port for";
  }
  return "unknown fault";
}
}  // namespace

void describe(const MasterFault& f, char* out, std::size_t size) {
  const char* who = f.node == co::kNavNode ? "navigation node" : "joint drive";
  switch (f.error) {
    case MasterError::kNone:
      (void)std::snprintf(out, size, "no fault");
      return;
    case MasterError::kBadLayout:
    case MasterError::kBootTimeout:
      (void)std::snprintf(out, size, "node %u (%s) %s", f.node, who, error_text(f.error));
      return;
    case MasterError::kEnableTimeout:
      (void)std::snprintf(out, size, "node %u (%s) %s 0x%04X", f.node, who, error_text(f.error), static_cast<unsigned>(f.code));
      return;
    case MasterError::kSdoAbort:
      (void)std::snprintf(out, size, "node %u (%s) %s 0x%04X:%02X with abort code 0x%08X", f.node, who, error_text(f.error),
                    f.index, f.sub, static_cast<unsigned>(f.code));
      return;
    default:
      (void)std::snprintf(out, size, "node %u (%s) %s 0x%04X:%02X (value 0x%08X)", f.node, who, error_text(f.error), f.index,
                    f.sub, static_cast<unsigned>(f.code));
      return;
  }
}

template <int N>
CanopenMaster<N>::CanopenMaster(hal::CanPort& port, const MasterConfig& config)
    : bus_count_(1), config_(config), node_count_(config.navigation_node ? kNodes : N) {
  ports_[0] = &port;
  if (check_layout(1)) build_configuration();
}

template <int N>
CanopenMaster<N>::CanopenMaster(std::span<hal::CanPort* const> ports, const MasterConfig& config)
    : config_(config), node_count_(config.navigation_node ? kNodes : N) {
  const std::size_t count = ports.size() < ports_.size() ? ports.size() : ports_.size();
  for (std::size_t b = 0; b < count; ++b) ports_[b] = ports[b];
  bus_count_ = static_cast<int>(count);
  if (check_layout(ports.size())) build_configuration();
}

// Every node on a bus that has a port, and node-ids that fit the node-id → joint table. A layout
// that does not fit leaves the master failed with no bus to talk to.
template <int N>
bool CanopenMaster<N>::check_layout(std::size_t ports) {
  const BusAssignment& a = config_.buses;
  joint_of_node_.fill(kNoJoint);
  std::uint8_t bad = 0;
  bool ok = ports <= static_cast<std::size_t>(hal::canopen::kMaxBuses) && bus_count_ > 0 && a.bus_count == bus_count_;
  for (int b = 0; b < bus_count_; ++b) ok = ok && ports_[static_cast<std::size_t>(b)] != nullptr;
  for (int j = 0; j < N && ok; ++j) {
    const std::uint8_t id = a.joint_node[static_cast<std::size_t>(j)];
    ok = a.joint_bus[static_cast<std::size_t>(j)] < bus_count_ && id != 0 && id <= co::kMaxNodeId &&
         joint_of_node_[id] == kNoJoint;
    if (ok) joint_of_node_[id] = static_cast<std::uint8_t>(j);
    else bad = id;
  }
  if (ok && config_.navigation_node && (a.nav_bus >= bus_count_ || a.nav_node == 0 || a.nav_node >= co::kMaxNodeId)) {
    ok = false;
    bad = a.nav_node;
  }
  if (ok) return true;
  bus_count_ = 0;
  fail(MasterError::kBadLayout, bad);
  return false;
}

template <int N>
void CanopenMaster<N>::add_step(NodeState& n, std::uint16_t index, std::uint8_t sub, std::uint8_t size,
                                std::uint32_t value, std::uint32_t mask) {
  if (n.step_count < kMaxSteps) n.steps[static_cast<std::size_t>(n.step_count++)] = SdoStep{index, sub, size, value, mask};
}

// CiA 301 remapping: disable the PDO, clear the mapping, write the entries, set their number,
// set the transmission type (and SYNC start value), enable the PDO.
template <int N>
void CanopenMaster<N>::add_pdo_steps(NodeState& n, std::uint16_t comm, std::uint16_t map, std::uint32_t cob_id,
                                     std::uint8_t type, std::uint8_t sync_start, std::span<const std::uint32_t> entries) {
  add_step(n, comm, co::kPdoCobIdSub, 4, cob_id | co::kPdoInvalidBit);
  add_step(n, map, 0, 1, 0);
  for (std::size_t i = 0; i < entries.size(); ++i) add_step(n, map, static_cast<std::uint8_t>(i + 1), 4, entries[i]);
  add_step(n, map, 0, 1, static_cast<std::uint32_t>(entries.size()));
  add_step(n, comm, co::kPdoTransmissionTypeSub, 1, type);
  if (sync_start != 0) add_step(n, comm, co::kPdoSyncStartSub, 1, sync_start);
  add_step(n, comm, co::kPdoCobIdSub, 4, cob_id);
}

template <int N>
void CanopenMaster<N>::build_configuration() {
  const bool velocity = config_.mode == hal::CommandMode::kVelocity;
  for (int j = 0; j < N; ++j) {
    NodeState& n = nodes_[static_cast<std::size_t>(j)];
    n.id = config_.buses.joint_node[static_cast<std::size_t>(j)];
    n.bus = config_.buses.joint_bus[static_cast<std::size_t>(j)];
    add_step(n, co::object::kDeviceType, 0, 0, 0x0192, 0xFFFF);  // a CiA 402 device
    add_step(n, co::object::kModesOfOperation, 0, 1,
             static_cast<std::uint32_t>(velocity ? co::OperationMode::kCsv : co::OperationMode::kCst));
    add_step(n, co::object::kRatedTorque, 0, 4, config_.rated_torque_mnm);
    add_step(n, co::object::kHeartbeatProducer, 0, 2, config_.heartbeat_period_ms);
    add_pdo_steps(n, co::object::kTpdoCommunication, co::object::kTpdoMapping, co::tpdo_id(1, n.id), 1, 0, co::kTpdo1Map);
    add_pdo_steps(n, static_cast<std::uint16_t>(co::object::kTpdoCommunication + 1),
                  static_cast<std::uint16_t>(co::object::kTpdoMapping + 1), co::tpdo_id(2, n.id), co::kSyncCounterOverflow,
                  co::tpdo2_counter(j), co::kTpdo2Map);
    if (velocity) {
      add_pdo_steps(n, co::object::kRpdoCommunication, co::object::kRpdoMapping, co::rpdo_id(1, n.id), 1, 0, co::kRpdoVelocityMap);
    } else {
      add_pdo_steps(n, co::object::kRpdoCommunication, co::object::kRpdoMapping, co::rpdo_id(1, n.id), 1, 0, co::kRpdoTorqueMap);
    }
    add_pdo_steps(n, static_cast<std::uint16_t>(co::object::kRpdoCommunication + 1),
                  static_cast<std::uint16_t>(co::object::kRpdoMapping + 1), co::rpdo_id(2, n.id), 0xFF, 0, co::kRpdo2Map);
  }
  if (config_.navigation_node) {
    NodeState& n = nodes_[static_cast<std::size_t>(N)];
    n.id = config_.buses.nav_node;
    n.bus = config_.buses.nav_bus;
    add_step(n, co::object::kDeviceType, 0, 0, 0, 0);
    add_step(n, co::object::kHeartbeatProducer, 0, 2, config_.heartbeat_period_ms);
  }
}

template <int N>
bool CanopenMaster<N>::send(const hal::CanFrame& f, int bus) {
  if (ports_[static_cast<std::size_t>(bus)]->send(f) == hal::Status::kOk) return true;
  ++counters_.send_failures;
  ++bus_send_failures_[static_cast<std::size_t>(bus)];
  return false;
}

template <int N>
bool CanopenMaster<N>::send_all(const hal::CanFrame& f) {
  // Only the buses that carry the master's nodes: a bus of other nodes (the controller's own node
  // and an on-board computer) has an NMT master of its own.
  std::uint32_t used = 0;
  for (int i = 0; i < node_count_; ++i) used |= 1u << nodes_[static_cast<std::size_t>(i)].bus;
  bool ok = true;
  for (int b = 0; b < bus_count_; ++b)
    if ((used & (1u << static_cast<unsigned>(b))) != 0) ok = send(f, b) && ok;
  return ok;
}

template <int N>
bool CanopenMaster<N>::send_pdo(hal::CanFrame f, int bus) {
  if ((config_.buses.fd_buses & (1u << static_cast<unsigned>(bus))) != 0)
    f.flags = hal::CanFrame::kFdFlag | hal::CanFrame::kBrsFlag;
  return send(f, bus);
}

template <int N>
void CanopenMaster<N>::fail(MasterError e, std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code) {
  phase_ = MasterPhase::kFailed;
  fault_ = MasterFault{e, node, index, sub, code};
  sdo_pending_ = false;
}

template <int N>
void CanopenMaster<N>::issue_sdo(const SdoStep& step, int node_index, std::uint64_t now_ns) {
  const NodeState& n = nodes_[static_cast<std::size_t>(node_index)];
  const std::uint8_t node = n.id;
  const hal::CanFrame f = step.size == 0 ? co::encode_sdo_upload_request(node, step.index, step.sub)
                                         : co::encode_sdo_download(node, step.index, step.sub, step.value, step.size);
  if (!send(f, n.bus)) {
    fail(MasterError::kSendFailed, node, step.index, step.sub);
    return;
  }
  sdo_current_ = step;
  sdo_pending_ = true;
  sdo_sent_ns_ = now_ns;
  ++counters_.sdo_transfers;
}

template <int N>
void CanopenMaster<N>::poll(std::uint64_t now_ns) {
  hal::CanFrame f;
  // Bounded: a babbling node cannot keep the master in this loop for more than a cycle's worth.
  for (int b = 0; b < bus_count_; ++b)
    for (int i = 0; i < 256 && ports_[static_cast<std::size_t>(b)]->receive(f); ++i) handle(f, now_ns, b);
  if (phase_ != MasterPhase::kOperational && phase_ != MasterPhase::kFailed) run_startup(now_ns);
}

template <int N>
void CanopenMaster<N>::run_startup(std::uint64_t now_ns) {
  if (!started_) {
    started_ = true;
    phase_start_ns_ = now_ns;
    // Nodes that booted before the master would not say so again: make every node reboot its
    // communication and send a fresh boot-up message.
    if (!send_all(co::encode_nmt(co::NmtCommand::kResetCommunication, 0))) fail(MasterError::kSendFailed, 0);
    return;
  }
  if (sdo_pending_) {
    if (now_ns - sdo_sent_ns_ > config_.sdo_timeout_ms * kMs) {
      fail(MasterError::kSdoTimeout, nodes_[static_cast<std::size_t>(sdo_node_)].id, sdo_current_.index, sdo_current_.sub);
    }
    return;
  }
  switch (phase_) {
    case MasterPhase::kBoot:
      if (!boot_complete(now_ns)) return;
      [[fallthrough]];
    case MasterPhase::kConfigure:
      if (!configuration_complete(now_ns)) return;
      [[fallthrough]];
    case MasterPhase::kStart:
      start_nodes(now_ns);
      return;
    case MasterPhase::kEnable:
      poll_enable(now_ns);
      return;
    case MasterPhase::kOperational:
    case MasterPhase::kFailed:
      return;
  }
}

template <int N>
bool CanopenMaster<N>::boot_complete(std::uint64_t now_ns) {
  int waiting = -1;
  for (int i = 0; i < node_count_ && waiting < 0; ++i)
    if (!nodes_[static_cast<std::size_t>(i)].booted) waiting = i;
  if (waiting >= 0) {
    if (now_ns - phase_start_ns_ > config_.boot_timeout_ms * kMs)
      fail(MasterError::kBootTimeout, nodes_[static_cast<std::size_t>(waiting)].id);
    return false;
  }
  phase_ = MasterPhase::kConfigure;  // every node has booted: configure them, from now
  sdo_node_ = 0;
  phase_start_ns_ = now_ns;
  return true;
}

template <int N>
bool CanopenMaster<N>::configuration_complete(std::uint64_t now_ns) {
  while (sdo_node_ < node_count_) {
    NodeState& n = nodes_[static_cast<std::size_t>(sdo_node_)];
    if (n.next_step < n.step_count) {
      issue_sdo(n.steps[static_cast<std::size_t>(n.next_step)], sdo_node_, now_ns);
      return false;
    }
    ++sdo_node_;
  }
  phase_ = MasterPhase::kStart;
  return true;
}

template <int N>
void CanopenMaster<N>::start_nodes(std::uint64_t now_ns) {
  if (!send_all(co::encode_nmt(co::NmtCommand::kStart, 0))) {
    fail(MasterError::kSendFailed, 0);
    return;
  }
  // The nodes are operational from this command on; their next heartbeat confirms it (or tells
  // otherwise). Waiting for it would start the run at a time set by the heartbeat phases.
  for (int i = 0; i < node_count_; ++i) {
    nodes_[static_cast<std::size_t>(i)].nmt = co::NmtState::kOperational;
    nodes_[static_cast<std::size_t>(i)].start_confirmed = false;
  }
  phase_ = MasterPhase::kEnable;
  enable_joint_ = 0;
  phase_start_ns_ = now_ns;
  sdo_node_ = 0;
  issue_sdo(SdoStep{co::object::kStatusword, 0, 0, 0, 0}, 0, now_ns);
}

template <int N>
void CanopenMaster<N>::poll_enable(std::uint64_t now_ns) {
  if (now_ns - phase_start_ns_ > config_.enable_timeout_ms * kMs) {
    fail(MasterError::kEnableTimeout, joint_node(enable_joint_), co::object::kStatusword, 0,
         joints_[static_cast<std::size_t>(enable_joint_)].statusword);
    return;
  }
  // Re-read the statusword until the drive has taken the last transition.
  issue_sdo(SdoStep{co::object::kStatusword, 0, 0, 0, 0}, enable_joint_, now_ns);
}

// The CiA 402 walk of joint enable_joint_, one SDO at a time: after each statusword read write the
// next controlword (co::next_controlword); after each controlword write read the statusword again.
template <int N>
void CanopenMaster<N>::enable_next(std::uint64_t now_ns, std::uint32_t statusword) {
  JointState& j = joints_[static_cast<std::size_t>(enable_joint_)];
  j.statusword = static_cast<std::uint16_t>(statusword);
  if (co::decode_statusword(j.statusword) == co::DriveState::kOperationEnabled) {
    ++enable_joint_;
    phase_start_ns_ = now_ns;
    if (enable_joint_ >= N) {
      phase_ = MasterPhase::kOperational;
      return;
    }
    issue_sdo(SdoStep{co::object::kStatusword, 0, 0, 0, 0}, enable_joint_, now_ns);
    return;
  }
  const std::uint16_t command = co::next_controlword(j.statusword, j.controlword);
  if (command == co::kNoControlword) return;  // a state the drive leaves by itself: read again next cycle
  j.controlword = command;
  issue_sdo(SdoStep{co::object::kControlword, 0, 2, command, 0}, enable_joint_, now_ns);
}

template <int N>
void CanopenMaster<N>::sdo_done(std::uint32_t value, std::uint64_t now_ns) {
  sdo_pending_ = false;
  if (phase_ == MasterPhase::kConfigure) {
    NodeState& n = nodes_[static_cast<std::size_t>(sdo_node_)];
    const SdoStep& step = n.steps[static_cast<std::size_t>(n.next_step)];
    if (step.size == 0 && step.mask != 0 && (value & step.mask) != step.value) {
      fail(MasterError::kWrongDevice, n.id, step.index, step.sub, value);
      return;
    }
    // The producer runs from its 0x1017 write on: the consumer time counts from there, not from the
    // boot-up message (until the write the node sends no heartbeat at all).
    if (step.index == co::object::kHeartbeatProducer) n.last_heartbeat_ns = now_ns;
    ++n.next_step;
    run_startup(now_ns);
  } else if (phase_ == MasterPhase::kEnable) {
    if (sdo_current_.index == co::object::kStatusword) {
      enable_next(now_ns, value);
    } else {
      issue_sdo(SdoStep{co::object::kStatusword, 0, 0, 0, 0}, enable_joint_, now_ns);
    }
  }
}

template <int N>
void CanopenMaster<N>::handle_sdo_reply(const hal::CanFrame& f, std::uint64_t now_ns, int bus) {
  if (!sdo_pending_) return;
  const co::SdoMessage m = co::decode_sdo(f);
  const NodeState& server = nodes_[static_cast<std::size_t>(phase_ == MasterPhase::kEnable ? enable_joint_ : sdo_node_)];
  if (co::classify(f.can_id()).node != server.id || server.bus != bus || m.index != sdo_current_.index ||
      m.sub != sdo_current_.sub)
    return;
  if (m.kind == co::SdoKind::kAbort) {
    fail(MasterError::kSdoAbort, server.id, m.index, m.sub, m.value);
  } else if ((sdo_current_.size == 0 && m.kind == co::SdoKind::kUploadReply) ||
             (sdo_current_.size != 0 && m.kind == co::SdoKind::kDownloadReply)) {
    sdo_done(m.value, now_ns);
  }
}

template <int N>
void CanopenMaster<N>::handle(const hal::CanFrame& f, std::uint64_t now_ns, int bus) {
  const co::CobId c = co::classify(f.can_id());
  switch (c.service) {
    case co::Service::kNmt:
    case co::Service::kSdoRx:
    case co::Service::kRpdo:
      if (listener_ != nullptr) listener_->on_frame(f, bus);
      return;
    case co::Service::kHeartbeat: {
      std::uint8_t node = 0;
      co::NmtState state{};
      if (!co::decode_heartbeat(f, node, state)) return;
      for (int i = 0; i < node_count_; ++i) {
        NodeState& n = nodes_[static_cast<std::size_t>(i)];
        if (n.id != node || n.bus != bus) continue;  // the same node-id on another bus is another node
        if (state == co::NmtState::kBootUp) n.booted = true;
        if (state == co::NmtState::kOperational) n.start_confirmed = true;
        // A Pre-operational heartbeat that crossed the NMT start on the bus is not news.
        const bool crossed_start = phase_ >= MasterPhase::kEnable && !n.start_confirmed &&
                                   state == co::NmtState::kPreOperational;
        if (!crossed_start) n.nmt = state;
        n.lost = false;
        n.last_heartbeat_ns = now_ns;
        n.heartbeat_seen = true;
      }
      return;
    }
    case co::Service::kSdoTx: handle_sdo_reply(f, now_ns, bus); return;
    case co::Service::kEmcy: {
      std::uint8_t node = 0;
      co::Emergency e;
      if (!co::decode_emcy(f, node, e)) return;
      int from = -1;
      for (int i = 0; i < node_count_; ++i)
        if (nodes_[static_cast<std::size_t>(i)].id == node && nodes_[static_cast<std::size_t>(i)].bus == bus) from = i;
      if (from < 0) return;  // not one of the master's nodes
      ++counters_.emcy_received;
      const bool error = e.error_code != co::emcy::kNoError;
      if (error) last_emcy_code_ = e.error_code;
      nodes_[static_cast<std::size_t>(from)].emcy_active = error;
      const std::uint8_t joint = joint_of_node_[node & co::kMaxNodeId];
      if (joint != kNoJoint) joints_[joint].emcy_fault = error;
      return;
    }
    case co::Service::kTpdo: {
      if (phase_ != MasterPhase::kOperational) return;
      for (int frame = 0; frame < co::kNavFrames; ++frame) {
        if (config_.navigation_node && f.can_id() == co::nav_frame_id(frame, config_.buses.nav_node)) {
          if (bus == config_.buses.nav_bus) handle_nav(frame, f);
          return;
        }
      }
      const std::uint8_t joint = joint_of_node_[c.node & co::kMaxNodeId];
      if (joint != kNoJoint && config_.buses.joint_bus[joint] == bus) handle_tpdo(joint, c.pdo, f);
      return;
    }
    default: return;
  }
}

template <int N>
void CanopenMaster<N>::handle_tpdo(int joint, int pdo, const hal::CanFrame& f) {
  JointState& j = joints_[static_cast<std::size_t>(joint)];
  const double dt = config_.cycle_period_s;
  if (pdo == 1 && f.len == co::kTpdo1Length) {
    const double v = co::get_i32(f.data.data()) * co::kRadPerSecondPerUnit;
    if (j.have_position && j.have_velocity) j.position_integral += 0.5 * (j.previous_velocity + v) * dt;
    j.previous_velocity = v;
    j.velocity = v;
    j.have_velocity = true;
    j.statusword = co::get_u16(&f.data[4]);
    j.velocity_cycle = cycle_;
    j.stamp_ns = cycle_start_ns_;
    received_ |= 1u << joint;
    ++counters_.tpdo_received;
  } else if (pdo == 2 && f.len == co::kTpdo2Length) {
    // Sampled at this cycle's SYNC, like this cycle's TPDO1: the integral restarts here.
    j.position_sample = co::get_i32(f.data.data()) * co::kRadPerCount;
    j.position_integral = 0.0;
    j.torque = co::get_i16(&f.data[4]) * co::per_mille_unit(config_.rated_torque_mnm);
    j.have_position = true;
    received_ |= 1u << (N + joint);
    ++counters_.tpdo_received;
  }
}

template <int N>
void CanopenMaster<N>::handle_nav(int frame, const hal::CanFrame& f) {
  if (f.len != co::kNavFrameLength[frame]) return;
  if (frame == 0) {
    nav_frames_seen_ = 0;
    nav_sample_ns_ = cycle_start_ns_;  // sampled at the SYNC of the cycle that carries frame 0
  }
  const std::uint8_t* d = f.data.data();
  switch (frame) {
    case 0: nav_pose_raw_[0] = co::get_i32(d); nav_pose_raw_[1] = co::get_i32(d + 4); break;
    case 1: nav_pose_raw_[2] = co::get_i32(d); nav_pose_raw_[3] = co::get_i32(d + 4); break;
    case 2: nav_pose_raw_[4] = co::get_i32(d); nav_pose_raw_[5] = co::get_i32(d + 4); break;
    case 3:
      for (std::size_t i = 0; i < 3; ++i) nav_rate_raw_[i] = co::get_i16(d + 2 * i);
      nav_counter_ = d[6];
      nav_flags_ = d[7];
      break;
    case 4:
      for (std::size_t i = 0; i < 3; ++i) nav_rate_raw_[3 + i] = co::get_i16(d + 2 * i);
      if (d[6] != nav_counter_) return;  // frames of two different samples
      break;
    default: return;
  }
  nav_frames_seen_ = static_cast<std::uint8_t>(nav_frames_seen_ | (1u << frame));
  received_ |= 1u << (2 * N);
  if (frame != co::kNavFrames - 1 || nav_frames_seen_ != (1u << co::kNavFrames) - 1u) return;
  hal::BaseNavState s;
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    s.position_m[u] = nav_pose_raw_[u] * co::kNavMetresPerUnit;
    s.angular_velocity_rad_s[u] = nav_rate_raw_[u] * co::kNavRatePerUnit;
    s.velocity_m_s[u] = nav_rate_raw_[3 + u] * co::kNavRatePerUnit;
  }
  const double x = nav_pose_raw_[3] * co::kNavQuaternionPerUnit;
  const double y = nav_pose_raw_[4] * co::kNavQuaternionPerUnit;
  const double z = nav_pose_raw_[5] * co::kNavQuaternionPerUnit;
  // A unit quaternion has x² + y² + z² <= 1. Frames beyond that (by more than their quantization)
  // do not hold a rotation: the sample is invalid. Either way the attitude handed out is a unit
  // quaternion, as hal::BaseNavState promises.
  const double v2 = x * x + y * y + z * z;
  const double w2 = 1.0 - v2;
  const double scale = w2 < 0.0 ? 1.0 / std::sqrt(v2) : 1.0;
  const bool not_rotation = v2 > 1.0 + 1e-6;
  s.attitude_wxyz = {w2 > 0.0 ? std::sqrt(w2) : 0.0, x * scale, y * scale, z * scale};
  s.stamp_ns = nav_sample_ns_;
  s.health = ((nav_flags_ & co::kNavFlagInvalid) != 0 || not_rotation) ? hal::NavHealth::kInvalid : hal::NavHealth::kOk;
  nav_ = s;
  ++counters_.nav_samples;
}

template <int N>
void CanopenMaster<N>::check_heartbeats(std::uint64_t now_ns) {
  for (int i = 0; i < node_count_; ++i) {
    NodeState& n = nodes_[static_cast<std::size_t>(i)];
    if (n.heartbeat_seen && now_ns - n.last_heartbeat_ns > config_.heartbeat_consumer_ms * kMs) {
      ++counters_.heartbeat_lost;
      n.heartbeat_seen = false;  // counted once per loss
      n.lost = true;
      n.nmt = co::NmtState::kStopped;
    }
  }
}

template <int N>
void CanopenMaster<N>::begin_cycle(std::uint64_t now_ns) {
  if (phase_ != MasterPhase::kOperational) return;
  sync_counter_ = static_cast<std::uint8_t>(sync_counter_ % co::kSyncCounterOverflow + 1);
  ++cycle_;
  ++counters_.cycles;
  cycle_start_ns_ = now_ns;
  check_heartbeats(now_ns);
  received_ = 0;
  due_ = (1u << N) - 1u;
  for (int j = 0; j < N; ++j)
    if (sync_counter_ == co::tpdo2_counter(j)) due_ |= 1u << (N + j);
  if (config_.navigation_node && sync_counter_ >= co::kNavFirstCounter && sync_counter_ < co::kNavFirstCounter + co::kNavFrames)
    due_ |= 1u << (2 * N);
  // The cyclic frames of an FD bus (SYNC and PDOs) are FD frames with BRS.
  for (int b = 0; b < bus_count_; ++b) send_pdo(co::encode_sync(sync_counter_), b);
  if (reenable_) reenable_step();
}

template <int N>
bool CanopenMaster<N>::measurements_ready() const {
  for (const JointState& j : joints_)
    if (!j.have_position || !j.have_velocity) return false;
  return !config_.navigation_node || counters_.nav_samples > 0;
}

template <int N>
bool CanopenMaster<N>::cycle_complete() const {
  return phase_ == MasterPhase::kOperational && (received_ & due_) == due_;
}

template <int N>
bool CanopenMaster<N>::disable_drives() {
  bool ok = true;
  for (int i = 0; i < N; ++i) ok = send_controlword(i, co::controlword::kShutdown) && ok;
  return ok;
}

template <int N>
bool CanopenMaster<N>::send_controlword(int joint, std::uint16_t cw) {
  hal::CanFrame f;
  f.id = co::rpdo_id(2, joint_node(joint));
  f.len = co::kRpdoControlwordLength;
  co::put_u16(f.data.data(), cw);
  if (!send_pdo(f, nodes_[static_cast<std::size_t>(joint)].bus)) return false;
  joints_[static_cast<std::size_t>(joint)].controlword = cw;
  return true;
}

// The same walk over RPDO2, every drive at once, one controlword per drive and cycle from the
// statusword of its last TPDO1, until every drive is in Operation enabled.
template <int N>
void CanopenMaster<N>::reenable_step() {
  bool all_enabled = true;
  for (int i = 0; i < N; ++i) {
    const JointState& j = joints_[static_cast<std::size_t>(i)];
    if (co::decode_statusword(j.statusword) == co::DriveState::kOperationEnabled) continue;
    all_enabled = false;
    const std::uint16_t cw = co::next_controlword(j.statusword, j.controlword);
    if (cw != co::kNoControlword) send_controlword(i, cw);
  }
  reenable_ = !all_enabled;
}

template <int N>
hal::Status CanopenMaster<N>::request(hal::DriveRequest r) {
  if (phase_ != MasterPhase::kOperational) return hal::Status::kNotReady;
  std::uint16_t cw = 0;
  switch (r) {
    case hal::DriveRequest::kQuickStop: cw = co::controlword::kQuickStop; break;
    case hal::DriveRequest::kDisableOperation: cw = co::controlword::kSwitchOn; break;
    case hal::DriveRequest::kFaultReset:
      cw = co::controlword::kFaultReset;
      for (NodeState& n : nodes_) n.emcy_active = false;
      for (JointState& j : joints_) j.emcy_fault = false;
      break;
    case hal::DriveRequest::kEnableOperation: reenable_ = true; return hal::Status::kOk;
  }
  reenable_ = false;
  bool ok = true;
  for (int i = 0; i < N; ++i) ok = send_controlword(i, cw) && ok;
  return ok ? hal::Status::kOk : hal::Status::kBusError;
}

template <int N>
void CanopenMaster<N>::link_health(hal::LinkHealth& out) const {
  out.bus_count = static_cast<std::uint8_t>(bus_count_);
  out.bus_state = hal::BusState::kErrorActive;
  out.tx_timeouts = 0;
  out.rx_overflows = 0;
  out.error_frames = 0;
  for (int b = 0; b < bus_count_; ++b) {
    const hal::CanPort& port = *ports_[static_cast<std::size_t>(b)];
    const hal::CanCounters& c = port.counters();
    hal::BusLinkHealth& h = out.buses[static_cast<std::size_t>(b)];
    h = hal::BusLinkHealth{port.state(), c.tx_timeouts, bus_send_failures_[static_cast<std::size_t>(b)], c.rx_overflows, c.error_frames};
    if (h.state > out.bus_state) out.bus_state = h.state;
    out.tx_timeouts += h.tx_timeouts;
    out.rx_overflows += h.rx_overflows;
    out.error_frames += h.error_frames;
    out.bus_nodes[static_cast<std::size_t>(b)] = 0;
  }
  out.send_failures = counters_.send_failures;
  out.heartbeat_lost = 0;
  out.emcy_active = 0;
  for (int i = 0; i < node_count_ && i < 32; ++i) {
    const NodeState& n = nodes_[static_cast<std::size_t>(i)];
    const std::uint32_t bit = 1u << static_cast<unsigned>(i);
    if (n.lost) out.heartbeat_lost |= bit;
    if (n.emcy_active) out.emcy_active |= bit;
    out.bus_nodes[n.bus] |= bit;
  }
  out.last_emcy_code = last_emcy_code_;
  out.emcy_received = counters_.emcy_received;
  out.command_saturated = counters_.command_saturated;
}

template <int N>
bool CanopenMaster<N>::stop_nodes() {
  return send_all(co::encode_nmt(co::NmtCommand::kStop, 0));
}

template <int N>
hal::Status CanopenMaster<N>::read(std::span<hal::JointMeasurement> out) {
  if (out.size() != static_cast<std::size_t>(N)) return hal::Status::kSizeMismatch;
  if (phase_ != MasterPhase::kOperational) return hal::Status::kNotReady;
  for (int i = 0; i < N; ++i) {
    const JointState& j = joints_[static_cast<std::size_t>(i)];
    const NodeState& n = nodes_[static_cast<std::size_t>(i)];
    hal::JointMeasurement& m = out[static_cast<std::size_t>(i)];
    m.position_rad = j.position_sample + j.position_integral;
    m.velocity_rad_s = j.velocity;
    m.torque_nm = j.torque;
    m.stamp_ns = j.stamp_ns;
    if (!j.have_position || j.velocity_cycle != cycle_) {
      m.health = hal::JointHealth::kNoData;
      if (j.velocity_cycle != cycle_) ++counters_.tpdo_missing;
    } else if (j.emcy_fault || (j.statusword & co::statusword_bit::kFault)) {
      m.health = hal::JointHealth::kDriveFault;
    } else if (co::decode_statusword(j.statusword) != co::DriveState::kOperationEnabled ||
               n.nmt != co::NmtState::kOperational) {
      m.health = hal::JointHealth::kNotOperational;
    } else {
      m.health = hal::JointHealth::kOk;
    }
  }
  return hal::Status::kOk;
}

template <int N>
hal::Status CanopenMaster<N>::write(hal::CommandMode mode, std::span<const double> command) {
  if (command.size() != static_cast<std::size_t>(N)) return hal::Status::kSizeMismatch;
  if (phase_ != MasterPhase::kOperational || mode != config_.mode) return hal::Status::kNotReady;
  bool ok = true;
  for (int i = 0; i < N; ++i) {
    hal::CanFrame f;
    f.id = co::rpdo_id(1, joint_node(i));
    bool saturated = false;
    if (mode == hal::CommandMode::kVelocity) {
      f.len = co::kRpdoVelocityLength;
      co::put_i32(f.data.data(), co::to_fixed<std::int32_t>(command[static_cast<std::size_t>(i)], co::kRadPerSecondPerUnit, saturated));
    } else {
      f.len = co::kRpdoTorqueLength;
      co::put_i16(f.data.data(), co::to_fixed<std::int16_t>(command[static_cast<std::size_t>(i)],
                                                          co::per_mille_unit(config_.rated_torque_mnm), saturated));
    }
    if (saturated) ++counters_.command_saturated;
    ok = send_pdo(f, nodes_[static_cast<std::size_t>(i)].bus) && ok;
  }
  return ok ? hal::Status::kOk : hal::Status::kBusError;
}

template <int N>
hal::Status CanopenMaster<N>::read(hal::BaseNavState& out) {
  if (!config_.navigation_node || counters_.nav_samples == 0) return hal::Status::kNotReady;
  out = nav_;
  return hal::Status::kOk;
}

#define FF_INSTANTIATE(N) template class CanopenMaster<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::canopen
