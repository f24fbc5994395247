#include "ff/firmware/app/bus_node.hpp"

#include <cmath>

#include "ff/firmware/fault/fault.hpp"
#include "ff/hal/canopen/profile.hpp"

namespace ff::app {

namespace co = hal::canopen;

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr double kUnit30 = 1.0 / 1073741824.0;  // 2^-30: quaternion and axis components
constexpr double kUnit15 = 1.0 / 32768.0;       // 2^-15: the TPDO's attitude
constexpr std::uint32_t kOne30 = 0x40000000u;   // 1.0 in 2^-30 units

enum class Access : std::uint8_t { kRo, kRw, kWo };

// Every object of the dictionary: its size (bytes) and access. The values live in BusNode.
struct Entry {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;
  Access access;
};

// clang-format off
constexpr Entry kDictionary[] = {
  {0x1000, 0, 4, Access::kRo}, {0x1001, 0, 1, Access::kRo}, {0x1017, 0, 2, Access::kRw},
  {0x1018, 0, 1, Access::kRo}, {0x1018, 1, 4, Access::kRo}, {0x1018, 2, 4, Access::kRo},
  {0x1018, 3, 4, Access::kRo}, {0x1018, 4, 4, Access::kRo},
  {0x1400, 0, 1, Access::kRo}, {0x1400, 1, 4, Access::kRo}, {0x1400, 2, 1, Access::kRo},
  {0x1401, 0, 1, Access::kRo}, {0x1401, 1, 4, Access::kRo}, {0x1401, 2, 1, Access::kRo},
  {0x1600, 0, 1, Access::kRo}, {0x1600, 1, 4, Access::kRo}, {0x1600, 2, 4, Access::kRo},
  {0x1601, 0, 1, Access::kRo}, {0x1601, 1, 4, Access::kRo}, {0x1601, 2, 4, Access::kRo}, {0x1601, 3, 4, Access::kRo},
  {0x1800, 0, 1, Access::kRo}, {0x1800, 1, 4, Access::kRw}, {0x1800, 2, 1, Access::kRw}, {0x1800, 6, 1, Access::kRo},
  {0x1801, 0, 1, Access::kRo}, {0x1801, 1, 4, Access::kRw}, {0x1801, 2, 1, Access::kRw}, {0x1801, 6, 1, Access::kRo},
  {0x1802, 0, 1, Access::kRo}, {0x1802, 1, 4, Access::kRw}, {0x1802, 2, 1, Access::kRw}, {0x1802, 6, 1, Access::kRo},
  {0x1803, 0, 1, Access::kRo}, {0x1803, 1, 4, Access::kRw}, {0x1803, 2, 1, Access::kRw}, {0x1803, 6, 1, Access::kRo},
  {0x1A00, 0, 1, Access::kRo}, {0x1A00, 1, 4, Access::kRo}, {0x1A00, 2, 4, Access::kRo}, {0x1A00, 3, 4, Access::kRo},
  {0x1A00, 4, 4, Access::kRo},
  {0x1A01, 0, 1, Access::kRo}, {0x1A01, 1, 4, Access::kRo}, {0x1A01, 2, 4, Access::kRo},
  {0x1A02, 0, 1, Access::kRo}, {0x1A02, 1, 4, Access::kRo}, {0x1A02, 2, 4, Access::kRo}, {0x1A02, 3, 4, Access::kRo},
  {0x1A03, 0, 1, Access::kRo}, {0x1A03, 1, 4, Access::kRo}, {0x1A03, 2, 4, Access::kRo}, {0x1A03, 3, 4, Access::kRo},
  {0x1A03, 4, 4, Access::kRo}, {0x1A03, 5, 4, Access::kRo},
  {0x2000, 0, 1, Access::kRo}, {0x2000, 1, 2, Access::kRw}, {0x2000, 2, 1, Access::kWo},
  {0x2001, 0, 1, Access::kRo}, {0x2001, 1, 4, Access::kRw}, {0x2001, 2, 4, Access::kRw}, {0x2001, 3, 4, Access::kRw},
  {0x2002, 0, 2, Access::kRw},
  {0x2003, 0, 1, Access::kRo}, {0x2003, 1, 1, Access::kRw}, {0x2003, 2, 1, Access::kRw}, {0x2003, 3, 4, Access::kRw},
  {0x2003, 4, 4, Access::kRw}, {0x2003, 5, 4, Access::kRw}, {0x2003, 6, 4, Access::kRw}, {0x2003, 7, 4, Access::kRw},
  {0x2003, 8, 4, Access::kRw}, {0x2003, 9, 4, Access::kRw}, {0x2003, 10, 4, Access::kRw},
  {0x2004, 0, 1, Access::kRo}, {0x2004, 1, 2, Access::kRo}, {0x2004, 2, 1, Access::kRo}, {0x2004, 3, 1, Access::kRo},
  {0x2005, 0, 1, Access::kRo}, {0x2005, 1, 4, Access::kRo}, {0x2005, 2, 4, Access::kRo}, {0x2005, 3, 4, Access::kRo},
  {0x2005, 4, 4, Access::kRo},
  {0x2100, 0, 1, Access::kRo}, {0x2100, 1, 1, Access::kRo}, {0x2100, 2, 1, Access::kRo}, {0x2100, 3, 4, Access::kRo},
  {0x2100, 4, 1, Access::kRo}, {0x2100, 5, 4, Access::kRo},
  {0x2101, 0, 1, Access::kRo}, {0x2101, 1, 4, Access::kRo}, {0x2101, 2, 4, Access::kRo}, {0x2101, 3, 4, Access::kRo},
  {0x2102, 0, 1, Access::kRo}, {0x2102, 1, 2, Access::kRo}, {0x2102, 2, 2, Access::kRo},
  {0x2103, 0, 1, Access::kRo}, {0x2103, 1, 2, Access::kRo}, {0x2103, 2, 2, Access::kRo}, {0x2103, 3, 2, Access::kRo},
};

// The fixed PDO mappings: RPDO1, RPDO2, TPDO1..4 (index << 16 | sub << 8 | bits).
constexpr std::uint32_t kRpdo1Map[] = {0x20010120, 0x20010220};
constexpr std::uint32_t kRpdo2Map[] = {0x20010320, 0x20020010, 0x20000110};
constexpr std::uint32_t kTpdo1Map[] = {0x21000108, 0x20040208, 0x20040110, 0x21000320};
constexpr std::uint32_t kTpdo2Map[] = {0x21010120, 0x21010220};
constexpr std::uint32_t kTpdo3Map[] = {0x21010320, 0x21020110, 0x21020210};
constexpr std::uint32_t kTpdo4Map[] = {0x21030110, 0x21030210, 0x21030310, 0x21000208, 0x21000408};
// clang-format on

struct Mapping {
  const std::uint32_t* entries;
  std::uint8_t count;
};
constexpr Mapping kMappings[] = {{kRpdo1Map, 2}, {kRpdo2Map, 3}, {kTpdo1Map, 4},
                                 {kTpdo2Map, 2}, {kTpdo3Map, 3}, {kTpdo4Map, 5}};
// 0x1600, 0x1601, 0x1A00..0x1A03 → kMappings index; -1 otherwise.
int mapping_of(std::uint16_t index) {
  if (index == 0x1600 || index == 0x1601) return index - 0x1600;
  if (index >= 0x1A00 && index <= 0x1A03) return 2 + (index - 0x1A00);
  return -1;
}

// 0 if (index, sub) is in the dictionary (and `e` is its entry), else no object / no sub-index.
std::uint32_t lookup(std::uint16_t index, std::uint8_t sub, const Entry*& e) {
  bool index_known = false;
  for (const Entry& d : kDictionary) {
    if (d.index != index) continue;
    index_known = true;
    if (d.sub == sub) {
      e = &d;
      return 0;
    }
  }
  return index_known ? co::sdo::kAbortNoSubindex : co::sdo::kAbortNoObject;
}

// The abort an SDO execute gets for a refusal (the reason itself is in 0x2004:02).
std::uint32_t abort_of(Refusal r) {
  switch (r) {
    case Refusal::kMalformed:
    case Refusal::kNotFinite:
    case Refusal::kOutOfWorkspace:
    case Refusal::kOverDriveLimits:
    case Refusal::kUnknownCommand: return co::sdo::kAbortValueRange;
    case Refusal::kWrongMode:
    case Refusal::kFaultPresent:
    case Refusal::kNotRunning:
    case Refusal::kNoDriveControl: return co::sdo::kAbortDeviceState;
    case Refusal::kQueueFull:
    case Refusal::kReplayed:
    case Refusal::kFlood:
    case Refusal::kAccepted: break;
  }
  return co::sdo::kAbortCannotStore;
}

std::uint16_t to_u16_units(double v, double unit) {
  if (!(v >= 0.0)) return v < 0.0 ? 0 : 0xFFFF;  // NaN: saturated
  const double scaled = std::round(v / unit);
  return scaled >= 65535.0 ? 0xFFFF : static_cast<std::uint16_t>(scaled);
}

}  // namespace

std::uint32_t sdo_abort_of(Refusal r) { return abort_of(r); }

bool BusNode::init(const BusNodeConfig& config, hal::CanPort* port) {
  port_ = nullptr;
  if (port == nullptr || config.node_id < 1 || config.node_id > co::kMaxNodeId || config.telemetry_every < 1 ||
      config.telemetry_every > 240)
    return false;
  config_ = config;
  port_ = port;
  nmt_ = co::NmtState::kBootUp;
  booted_ = self_started_ = master_operational_ = false;
  ring_head_ = ring_size_ = 0;
  pending_ = Pending{};
  sequence_ = 0;
  position_um_ = {};
  duration_10ms_ = 100;
  frame_ = 0;
  keep_orientation_ = 1;
  orientation_ = {static_cast<std::int32_t>(kOne30), 0, 0, 0};
  axis_ = {0, 0, static_cast<std::int32_t>(kOne30)};
  angle_urad_ = 0;
  last_sequence32_ = 0;
  seen_sequence_ = false;
  last_result_sequence_ = 0;
  last_result_reason_ = 0;
  last_result_command_ = 0;
  sample_ = NodeSample{};
  wire_ = Wire{};
  reported_faults_ = announced_faults_ = emcy_pending_ = 0;
  reset_pending_ = false;
  counters_ = BusNodeCounters{};
  reset_communication();
  return true;
}

void BusNode::reset_communication() {
  heartbeat_ms_ = config_.heartbeat_ms;
  heartbeat_changed_ = false;
  tpdo_valid_.fill(true);
  tpdo_every_.fill(config_.telemetry_every);
  tpdo_countdown_.fill(0);
  tpdo_started_.fill(false);
  tpdo_due_.fill(false);
}

bool BusNode::send(const hal::CanFrame& f) {
  if (port_->send(f) == hal::Status::kOk) return true;
  ++counters_.send_failures;
  return false;
}

void BusNode::boot(std::uint64_t now_ns) {
  if (!enabled() || booted_) return;
  booted_ = true;
  (void)send(co::encode_heartbeat(config_.node_id, co::NmtState::kBootUp));
  nmt_ = co::NmtState::kPreOperational;
  next_heartbeat_ns_ = now_ns + static_cast<std::uint64_t>(heartbeat_ms_) * kMs;
  if (master_operational_) master_operational();
}

void BusNode::master_operational() {
  master_operational_ = true;
  if (!booted_ || self_started_) return;
  self_started_ = true;
  nmt_ = co::NmtState::kOperational;
}

void BusNode::on_frame(const hal::CanFrame& f, int bus) {
  if (!enabled() || bus != config_.bus || f.is_fd() ||
      (f.id & (hal::CanFrame::kExtendedFlag | hal::CanFrame::kRemoteFlag | hal::CanFrame::kErrorFlag)) != 0)
    return;
  const co::CobId c = co::classify(f.can_id());
  const bool mine = c.service == co::Service::kNmt ||
                    (c.node == config_.node_id &&
                     (c.service == co::Service::kSdoRx || (c.service == co::Service::kRpdo && (c.pdo == 1 || c.pdo == 2))));
  if (!mine) return;
  if (ring_size_ == kRing) {
    ++counters_.dropped;
    return;
  }
  ring_[(ring_head_ + ring_size_) % kRing] = f;
  ++ring_size_;
}

bool BusNode::next_command(std::uint64_t now_ns, Command& out) {
  if (!enabled()) return false;
  while (ring_size_ > 0) {
    const hal::CanFrame f = ring_[ring_head_];
    ring_head_ = (ring_head_ + 1) % kRing;
    --ring_size_;
    bool is_command = false;
    serve(f, now_ns, is_command, out);
    if (is_command) return true;
  }
  return false;
}

void BusNode::serve(const hal::CanFrame& f, std::uint64_t now_ns, bool& is_command, Command& out) {
  const co::CobId c = co::classify(f.can_id());
  if (c.service == co::Service::kNmt) {
    serve_nmt(f, now_ns);
  } else if (c.service == co::Service::kSdoRx) {
    serve_sdo(f, is_command, out);
  } else {
    serve_rpdo(f, c.pdo, is_command, out);
  }
}

void BusNode::serve_nmt(const hal::CanFrame& f, std::uint64_t now_ns) {
  co::NmtCommand cs{};
  std::uint8_t node = 0;
  if (!booted_ || !co::decode_nmt(f, cs, node) || (node != 0 && node != config_.node_id)) return;
  switch (cs) {
    case co::NmtCommand::kStart: nmt_ = co::NmtState::kOperational; return;
    case co::NmtCommand::kStop: nmt_ = co::NmtState::kStopped; return;
    case co::NmtCommand::kEnterPreOperational: nmt_ = co::NmtState::kPreOperational; return;
    case co::NmtCommand::kResetNode:
    case co::NmtCommand::kResetCommunication:
      // The communication objects go back to their defaults; the controller runs on. The node
      // stays pre-operational until the bus starts it (it starts itself only at power-on).
      reset_communication();
      (void)send(co::encode_heartbeat(config_.node_id, co::NmtState::kBootUp));
      nmt_ = co::NmtState::kPreOperational;
      next_heartbeat_ns_ = now_ns + static_cast<std::uint64_t>(heartbeat_ms_) * kMs;
      return;
  }
}

void BusNode::serve_sdo(const hal::CanFrame& f, bool& is_command, Command& out) {
  if (nmt_ == co::NmtState::kStopped || nmt_ == co::NmtState::kBootUp) return;
  if (f.len != 8) {  // an SDO frame is 8 bytes long (CiA 301): this one is no request to answer
    ++counters_.bad_frames;
    return;
  }
  const std::uint8_t id = config_.node_id;
  const co::SdoMessage m = co::decode_sdo(f);
  if (m.kind == co::SdoKind::kAbort) return;  // the client gave up a transfer: nothing to answer
  if (m.kind == co::SdoKind::kUploadRequest) {
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    const std::uint32_t code = read_object(m.index, m.sub, value, size);
    (void)send(code == 0 ? co::encode_sdo_upload_reply(id, m.index, m.sub, value, size)
                         : co::encode_sdo_abort(id, m.index, m.sub, code, false));
    return;
  }
  if (m.kind != co::SdoKind::kDownloadRequest || m.size == 0) {
    // Segmented and block transfers, and frames that are not an SDO request: the server takes
    // expedited transfers only.
    ++counters_.bad_frames;
    (void)send(co::encode_sdo_abort(id, m.index, m.sub, co::sdo::kAbortUnknownCommand, false));
    return;
  }
  if (m.index == 0x2000 && m.sub == 2) {
    if ((m.command & 0x01u) != 0 && m.size != 1) {
      (void)send(co::encode_sdo_abort(id, m.index, m.sub, co::sdo::kAbortLengthMismatch, false));
      return;
    }
    out = Command{};
    out.id = static_cast<CommandId>(m.value & 0xFFu);
    out.source = CommandSource::kBus;
    out.sequence = unwrap(sequence_);
    if (out.id == CommandId::kGoto) out.go = goto_args();
    pending_.sdo = true;
    is_command = true;
    return;
  }
  // An expedited download without a size indication (CiA 301: s = 0) takes the object's size.
  const bool sized = (m.command & 0x01u) != 0;
  const std::uint32_t code = write_object(m.index, m.sub, m.value, sized ? m.size : 0);
  (void)send(code == 0 ? co::encode_sdo_download_reply(id, m.index, m.sub)
                       : co::encode_sdo_abort(id, m.index, m.sub, code, false));
}

void BusNode::serve_rpdo(const hal::CanFrame& f, int pdo, bool& is_command, Command& out) {
  if (nmt_ != co::NmtState::kOperational) return;
  if (f.len != 8) {
    ++counters_.bad_frames;
    return;
  }
  if (pdo == 1) {
    position_um_[0] = co::get_i32(f.data.data());
    position_um_[1] = co::get_i32(&f.data[4]);
    return;
  }
  position_um_[2] = co::get_i32(f.data.data());
  const std::uint16_t duration = co::get_u16(&f.data[4]);
  sequence_ = co::get_u16(&f.data[6]);
  out = Command{};
  out.id = CommandId::kGoto;
  out.source = CommandSource::kBus;
  out.sequence = unwrap(sequence_);
  if (duration == 0) {
    // 0x2002 takes 1..65535: a zero duration from the RPDO is passed on as it is, for the
    // controller to refuse as malformed.
    out.go = goto_args();
    out.go.duration_s = 0.0;
  } else {
    duration_10ms_ = duration;
    out.go = goto_args();
  }
  pending_.sdo = false;
  is_command = true;
}

GotoArgs BusNode::goto_args() const {
  GotoArgs g;
  g.frame = frame_ == 0 ? GotoFrame::kAbsolute : GotoFrame::kRelative;
  for (std::size_t i = 0; i < 3; ++i) {
    g.position[i] = static_cast<double>(position_um_[i]) * 1e-6;
    g.rotation_axis[i] = static_cast<double>(axis_[i]) * kUnit30;
  }
  g.keep_orientation = keep_orientation_ != 0;
  for (std::size_t i = 0; i < 4; ++i) g.orientation_wxyz[i] = static_cast<double>(orientation_[i]) * kUnit30;
  g.rotation_angle = static_cast<double>(angle_urad_) * 1e-6;
  g.duration_s = static_cast<double>(duration_10ms_) * 0.01;
  return g;
}

// 16-bit serial number arithmetic: 1..32767 ahead of the last one taken is newer; anything else
// (the same number, or one behind) is passed on as the last one, which the controller refuses as
// replayed.
std::uint32_t BusNode::unwrap(std::uint16_t sequence) const {
  if (!seen_sequence_) return sequence;
  const auto ahead = static_cast<std::uint16_t>(sequence - static_cast<std::uint16_t>(last_sequence32_));
  return ahead >= 1 && ahead <= 32767 ? last_sequence32_ + ahead : last_sequence32_;
}

void BusNode::command_result(const CommandResult& r, const Command& c) {
  if (r.accepted()) {
    ++counters_.accepted;
  } else {
    ++counters_.refused;
  }
  // The controller keeps the sequence of every command it checked (all but floods and replays).
  if (r.reason != Refusal::kReplayed && r.reason != Refusal::kFlood) {
    last_sequence32_ = c.sequence;
    seen_sequence_ = true;
  }
  last_result_sequence_ = sequence_;  // as the bus sent it (a replay's own number, not the last one taken)
  last_result_reason_ = static_cast<std::uint8_t>(r.reason);
  last_result_command_ = static_cast<std::uint8_t>(c.id);
  if (pending_.sdo) {
    const std::uint8_t id = config_.node_id;
    (void)send(r.accepted() ? co::encode_sdo_download_reply(id, 0x2000, 2)
                            : co::encode_sdo_abort(id, 0x2000, 2, abort_of(r.reason), false));
  }
  pending_.sdo = false;
}

void BusNode::tick(std::uint64_t now_ns) {
  if (!enabled() || !booted_) return;
  const std::uint64_t period = static_cast<std::uint64_t>(heartbeat_ms_) * kMs;
  if (heartbeat_changed_) {  // a new 0x1017 counts from the first tick after its write
    heartbeat_changed_ = false;
    next_heartbeat_ns_ = now_ns + period;
  }
  if (heartbeat_ms_ == 0 || now_ns < next_heartbeat_ns_) return;
  (void)send(co::encode_heartbeat(config_.node_id, nmt_));
  next_heartbeat_ns_ += period;
  if (next_heartbeat_ns_ <= now_ns) next_heartbeat_ns_ = now_ns + period;  // after a pause: no burst
}

void BusNode::begin_cycle(std::uint8_t counter, std::uint64_t now_ns) {
  if (!enabled() || !booted_) return;
  tick(now_ns);
  for (std::size_t k = 0; k < kNodeTpdos; ++k) {
    if (!tpdo_started_[k]) {
      if (counter != kNodeTpdoSyncStart[k]) continue;
      tpdo_started_[k] = true;
      tpdo_countdown_[k] = 0;
    }
    if (tpdo_countdown_[k] == 0) {
      tpdo_due_[k] = nmt_ == co::NmtState::kOperational && tpdo_valid_[k];
      tpdo_countdown_[k] = static_cast<std::uint16_t>(tpdo_every_[k] - 1);
    } else {
      --tpdo_countdown_[k];
    }
  }
}

void BusNode::publish(const NodeSample& s) {
  if (!enabled() || !booted_) return;
  sample_ = s;
  bool saturated = false;
  for (std::size_t i = 0; i < 3; ++i) wire_.position_um[i] = co::to_fixed<std::int32_t>(s.ee_position[i], 1e-6, saturated);
  wire_.position_error = to_u16_units(s.position_error, 1e-5);
  wire_.orientation_error = to_u16_units(s.orientation_error, 1e-4);
  const double sign = s.ee_quaternion[0] < 0.0 ? -1.0 : 1.0;  // the one with w >= 0
  for (std::size_t i = 0; i < 3; ++i)
    wire_.attitude[i] = co::to_fixed<std::int16_t>(sign * s.ee_quaternion[i + 1], kUnit15, saturated);
  for (std::size_t k = 0; k < kNodeTpdos; ++k) {
    if (!tpdo_due_[k]) continue;
    tpdo_due_[k] = false;
    // An NMT stop or a cleared valid bit served since the SYNC holds back the TPDO it was due.
    if (nmt_ == co::NmtState::kOperational && tpdo_valid_[k]) send_tpdo(static_cast<int>(k));
  }
  // EMCY: each fault kind once while out of nominal mode, the error reset once back in it.
  if (s.mode == static_cast<std::uint8_t>(fault::SafetyMode::kNominal)) {
    if (announced_faults_ != 0) reset_pending_ = true;  // only after a fault EMCY that went out
    reported_faults_ = announced_faults_ = 0;
    emcy_pending_ = 0;
  } else if (s.mode != static_cast<std::uint8_t>(fault::SafetyMode::kDisabled)) {
    // Disabled: the drives are off on purpose (and walk back on recover): nothing to announce.
    const std::uint32_t fresh = s.faults & ~reported_faults_;
    reported_faults_ |= fresh;
    emcy_pending_ |= fresh;
  }
  if (nmt_ != co::NmtState::kStopped && (reset_pending_ || emcy_pending_ != 0)) send_emcy();
}

void BusNode::send_tpdo(int k) {
  hal::CanFrame f;
  f.id = co::tpdo_id(k + 1, config_.node_id);
  f.len = 8;
  std::uint8_t* d = f.data.data();
  switch (k) {
    case 0:
      d[0] = sample_.mode;
      d[1] = last_result_reason_;
      co::put_u16(&d[2], last_result_sequence_);
      co::put_u32(&d[4], sample_.faults);
      break;
    case 1:
      co::put_i32(&d[0], wire_.position_um[0]);
      co::put_i32(&d[4], wire_.position_um[1]);
      break;
    case 2:
      co::put_i32(&d[0], wire_.position_um[2]);
      co::put_u16(&d[4], wire_.position_error);
      co::put_u16(&d[6], wire_.orientation_error);
      break;
    default:
      co::put_i16(&d[0], wire_.attitude[0]);
      co::put_i16(&d[2], wire_.attitude[1]);
      co::put_i16(&d[4], wire_.attitude[2]);
      d[6] = sample_.queued;
      d[7] = sample_.active_source;
      break;
  }
  if (send(f)) ++counters_.tpdo_sent;
}

void BusNode::send_emcy() {
  co::Emergency e;
  if (reset_pending_) {
    reset_pending_ = false;
    e.error_code = co::emcy::kNoError;
  } else {
    int bit = 0;
    while ((emcy_pending_ & (1u << bit)) == 0) ++bit;  // emcy_pending_ != 0: ends below 32
    emcy_pending_ &= ~(1u << bit);
    announced_faults_ |= 1u << bit;
    e.error_code = static_cast<std::uint16_t>(kNodeEmcyFaultBase + bit);
    e.error_register = 0x01;  // generic error
    e.manufacturer[0] = static_cast<std::uint8_t>(bit);
    e.manufacturer[1] = sample_.mode;
  }
  if (send(co::encode_emcy(config_.node_id, e))) ++counters_.emcy_sent;
}

std::uint32_t BusNode::read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const {
  const Entry* e = nullptr;
  if (const std::uint32_t code = lookup(index, sub, e); code != 0) return code;
  if (e->access == Access::kWo) return co::sdo::kAbortWriteOnly;
  size = e->size;
  const std::uint8_t n = config_.node_id;
  const int map = mapping_of(index);
  if (map >= 0) {
    const Mapping& m = kMappings[map];
    value = sub == 0 ? m.count : m.entries[sub - 1];
    return 0;
  }
  if (index >= 0x1800 && index <= 0x1803) {
    const std::size_t k = index - 0x1800u;
    if (sub == 0) value = 6;
    if (sub == 1) value = co::tpdo_id(static_cast<int>(k) + 1, n) | (tpdo_valid_[k] ? 0u : co::kPdoInvalidBit);
    if (sub == 2) value = tpdo_every_[k];
    if (sub == 6) value = kNodeTpdoSyncStart[k];
    return 0;
  }
  if (index == 0x1400 || index == 0x1401) {
    value = sub == 0 ? 2u : sub == 1 ? co::rpdo_id(index - 0x1400 + 1, n) : 0xFFu;
    return 0;
  }
  value = object_value(index, sub);
  return 0;
}

// The value of an object that is not a PDO parameter (read_object has checked that it exists).
std::uint32_t BusNode::object_value(std::uint16_t index, std::uint8_t sub) const {
  const auto u = [](std::int32_t v) { return static_cast<std::uint32_t>(v); };
  switch (index) {
    case 0x1000: return 0;
    case 0x1001: return announced_faults_ != 0 ? 0x01u : 0x00u;
    case 0x1017: return heartbeat_ms_;
    case 0x1018: {
      const std::uint32_t identity[] = {4, kNodeVendorId, kNodeProductCode, kNodeRevision, config_.serial};
      return identity[sub];
    }
    case 0x2000: return sub == 0 ? 2u : sequence_;
    case 0x2001: return sub == 0 ? 3u : u(position_um_[sub - 1u]);
    case 0x2002: return duration_10ms_;
    case 0x2003:
      if (sub == 0) return 10;
      if (sub == 1) return frame_;
      if (sub == 2) return keep_orientation_;
      if (sub <= 6) return u(orientation_[sub - 3u]);
      if (sub <= 9) return u(axis_[sub - 7u]);
      return u(angle_urad_);
    case 0x2004: {
      const std::uint32_t last[] = {3, last_result_sequence_, last_result_reason_, last_result_command_};
      return last[sub];
    }
    case 0x2005: {
      const std::uint32_t c[] = {4, counters_.accepted, counters_.refused, counters_.dropped, counters_.bad_frames};
      return c[sub];
    }
    case 0x2100: {
      const std::uint32_t st[] = {5, sample_.mode, sample_.queued, sample_.faults, sample_.active_source,
                                  sample_.active_sequence};
      return st[sub];
    }
    case 0x2101: return sub == 0 ? 3u : u(wire_.position_um[sub - 1u]);
    case 0x2102: return sub == 0 ? 2u : sub == 1 ? wire_.position_error : wire_.orientation_error;
    case 0x2103: return sub == 0 ? 3u : static_cast<std::uint16_t>(wire_.attitude[sub - 1u]);
    default: return 0;
  }
}

std::uint32_t BusNode::write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
  const Entry* e = nullptr;
  if (const std::uint32_t code = lookup(index, sub, e); code != 0) return code;
  if (e->access == Access::kRo) return co::sdo::kAbortReadOnly;
  if (size != 0 && size != e->size) return co::sdo::kAbortLengthMismatch;
  if (size == 0 && e->size < 4) value &= (1u << (8u * e->size)) - 1u;  // no size given: the object's bytes
  const auto s32 = static_cast<std::int32_t>(value);
  if (index == 0x1017) {
    heartbeat_ms_ = static_cast<std::uint16_t>(value);
    heartbeat_changed_ = true;
    return 0;
  }
  if (index >= 0x1800 && index <= 0x1803) {
    const std::size_t k = index - 0x1800u;
    if (sub == 1) {
      // Only the valid bit may change: the COB-IDs are the predefined connection set's. Bit 30
      // (no RTR) is taken either way: the node answers no remote frame in any case.
      constexpr std::uint32_t kNoRtrBit = 0x40000000u;
      if ((value & ~(co::kPdoInvalidBit | kNoRtrBit)) != co::tpdo_id(static_cast<int>(k) + 1, config_.node_id))
        return co::sdo::kAbortValueRange;
      tpdo_valid_[k] = (value & co::kPdoInvalidBit) == 0;
      return 0;
    }
    if (value < 1) return co::sdo::kAbortValueTooLow;
    if (value > 240) return co::sdo::kAbortValueTooHigh;
    tpdo_every_[k] = static_cast<std::uint8_t>(value);
    return 0;
  }
  switch (index) {
    case 0x2000:
      // The execute (sub 2) is a command, taken only through the SDO server, which hands it to
      // the controller: there is nothing to store for it here.
      if (sub == 2) return co::sdo::kAbortCannotStore;
      sequence_ = static_cast<std::uint16_t>(value);
      return 0;
    case 0x2001: position_um_[sub - 1u] = s32; return 0;
    case 0x2002:
      if (value < 1) return co::sdo::kAbortValueTooLow;
      duration_10ms_ = static_cast<std::uint16_t>(value);
      return 0;
    default: break;  // 0x2003, the only other writable object
  }
  if (sub <= 2) {
    if (value > 1) return co::sdo::kAbortValueTooHigh;
    (sub == 1 ? frame_ : keep_orientation_) = static_cast<std::uint8_t>(value);
  } else if (sub <= 6) {
    orientation_[sub - 3u] = s32;
  } else if (sub <= 9) {
    axis_[sub - 7u] = s32;
  } else {
    angle_urad_ = s32;
  }
  return 0;
}

}  // namespace ff::app
