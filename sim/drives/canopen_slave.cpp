#include "ff/sim/drives/canopen_slave.hpp"

namespace ff::sim {

namespace co = hal::canopen;

namespace od {
std::uint32_t check_size(std::uint8_t object_size, std::uint8_t size, bool size_indicated) {
  if (size_indicated && size != object_size) return co::sdo::kAbortLengthMismatch;
  return 0;
}
}  // namespace od

CanopenSlave::CanopenSlave(hal::CanPort& port, std::uint8_t node_id, std::uint32_t device_type,
                           const NodeIdentity& identity)
    : port_(port), node_id_(node_id), device_type_(device_type), identity_(identity) {}

void CanopenSlave::boot(std::uint64_t now_ns) {
  now_ns_ = now_ns;
  booted_ = true;
  nmt_ = co::NmtState::kBootUp;
  error_register_ = 0;
  on_reset_application();
  reset_communication();
  send(co::encode_heartbeat(node_id_, co::NmtState::kBootUp));
  set_nmt(co::NmtState::kPreOperational);
}

void CanopenSlave::reset_communication() {
  heartbeat_ms_ = 0;
  next_heartbeat_ns_ = 0;
  sync_counter_ = 0;
  on_reset_communication();
}

void CanopenSlave::set_nmt(co::NmtState s) {
  if (s == nmt_) return;
  const co::NmtState from = nmt_;
  nmt_ = s;
  on_nmt_state(from, s);
}

bool CanopenSlave::process_rx(std::uint64_t now_ns) {
  hal::CanFrame f;
  if (!booted_) {
    while (port_.receive(f)) ++counters_.frames_ignored;
    return false;
  }
  now_ns_ = now_ns;
  while (port_.receive(f)) {
    ++counters_.frames_received;
    // FD frames only on an FD bus (a node whose PDOs are FD); a classic node ignores them.
    if ((f.id & (hal::CanFrame::kExtendedFlag | hal::CanFrame::kRemoteFlag | hal::CanFrame::kErrorFlag)) != 0 ||
        (f.is_fd() && !fd_pdos_)) {
      ++counters_.frames_ignored;
      continue;
    }
    const std::uint32_t id = f.can_id();
    if (id == co::kNmtId) {
      handle_nmt(f);
    } else if (id == co::kSyncId) {
      std::uint8_t counter = 0;
      if (!co::decode_sync(f, counter)) {
        ++counters_.frames_ignored;
        continue;
      }
      sync_counter_ = counter;
      ++counters_.syncs;
      on_sync(counter);
      return true;
    } else if (id == co::sdo_rx_id(node_id_)) {
      if (nmt_ == co::NmtState::kStopped) {
        ++counters_.frames_ignored;  // SDO is not available in stopped
      } else {
        handle_sdo(f);
      }
    } else {
      on_frame(f);
    }
  }
  return false;
}

void CanopenSlave::tick(std::uint64_t now_ns) {
  if (!booted_) return;
  now_ns_ = now_ns;
  on_tick(now_ns);
  if (heartbeat_ms_ == 0 || now_ns < next_heartbeat_ns_) return;
  send(co::encode_heartbeat(node_id_, nmt_));
  ++counters_.heartbeats;
  const std::uint64_t period = static_cast<std::uint64_t>(heartbeat_ms_) * 1000000u;
  next_heartbeat_ns_ += period;
  if (next_heartbeat_ns_ <= now_ns) next_heartbeat_ns_ = now_ns + period;  // fell behind: no burst
}

void CanopenSlave::handle_nmt(const hal::CanFrame& f) {
  co::NmtCommand cs{};
  std::uint8_t node = 0;
  if (!co::decode_nmt(f, cs, node) || (node != 0 && node != node_id_)) {
    ++counters_.frames_ignored;
    return;
  }
  switch (cs) {
    case co::NmtCommand::kStart: set_nmt(co::NmtState::kOperational); break;
    case co::NmtCommand::kStop: set_nmt(co::NmtState::kStopped); break;
    case co::NmtCommand::kEnterPreOperational: set_nmt(co::NmtState::kPreOperational); break;
    case co::NmtCommand::kResetNode:
      error_register_ = 0;
      on_reset_application();
      [[fallthrough]];
    case co::NmtCommand::kResetCommunication:
      set_nmt(co::NmtState::kBootUp);
      reset_communication();
      send(co::encode_heartbeat(node_id_, co::NmtState::kBootUp));
      set_nmt(co::NmtState::kPreOperational);
      break;
  }
}

void CanopenSlave::handle_sdo(const hal::CanFrame& f) {
  ++counters_.sdo_requests;
  const co::SdoMessage m = co::decode_sdo(f);
  std::uint32_t code = 0;
  switch (m.kind) {
    case co::SdoKind::kUploadRequest: {
      std::uint32_t value = 0;
      std::uint8_t size = 4;
      code = base_read(m.index, m.sub, value, size);
      if (code == 0) {
        send(co::encode_sdo_upload_reply(node_id_, m.index, m.sub, value, size));
        return;
      }
      break;
    }
    case co::SdoKind::kDownloadRequest:
      code = base_write(m.index, m.sub, m.value, m.size, (m.command & 0x01u) != 0);
      if (code == 0) {
        send(co::encode_sdo_download_reply(node_id_, m.index, m.sub));
        return;
      }
      break;
    case co::SdoKind::kAbort:
      return;  // the client gave up a transfer; expedited transfers keep no state
    default:
      if (f.len != 8) {
        ++counters_.frames_ignored;
        return;
      }
      code = co::sdo::kAbortUnknownCommand;  // segmented, block, or unknown command specifier
      break;
  }
  ++counters_.sdo_aborts;
  send(co::encode_sdo_abort(node_id_, co::get_u16(&f.data[1]), f.data[3], code, false));
}

std::uint32_t CanopenSlave::base_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                      std::uint8_t& size) {
  switch (index) {
    case co::object::kDeviceType:
      if (sub != 0) return co::sdo::kAbortNoSubindex;
      value = device_type_;
      size = 4;
      return 0;
    case co::object::kErrorRegister:
      if (sub != 0) return co::sdo::kAbortNoSubindex;
      value = error_register_;
      size = 1;
      return 0;
    case co::object::kHeartbeatProducer:
      if (sub != 0) return co::sdo::kAbortNoSubindex;
      value = heartbeat_ms_;
      size = 2;
      return 0;
    case co::object::kIdentity:
      size = 4;
      switch (sub) {
        case 0: value = 4; size = 1; return 0;
        case 1: value = identity_.vendor_id; return 0;
        case 2: value = identity_.product_code; return 0;
        case 3: value = identity_.revision; return 0;
        case 4: value = identity_.serial; return 0;
        default: return co::sdo::kAbortNoSubindex;
      }
    default:
      return od_read(index, sub, value, size);
  }
}

std::uint32_t CanopenSlave::base_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                       std::uint8_t size, bool size_indicated) {
  switch (index) {
    case co::object::kDeviceType:
    case co::object::kErrorRegister:
      return sub == 0 ? co::sdo::kAbortReadOnly : co::sdo::kAbortNoSubindex;
    case co::object::kIdentity:
      return sub <= 4 ? co::sdo::kAbortReadOnly : co::sdo::kAbortNoSubindex;
    case co::object::kHeartbeatProducer: {
      if (sub != 0) return co::sdo::kAbortNoSubindex;
      if (const std::uint32_t code = od::check_size(2, size, size_indicated); code != 0) return code;
      heartbeat_ms_ = static_cast<std::uint16_t>(od::mask(value, 2));
      // The producer starts (or restarts) with the new period from the time of the write.
      next_heartbeat_ns_ = now_ns_ + static_cast<std::uint64_t>(heartbeat_ms_) * 1000000u;
      return 0;
    }
    default:
      return od_write(index, sub, value, size, size_indicated);
  }
}

std::uint32_t CanopenSlave::od_read(std::uint16_t /*index*/, std::uint8_t /*sub*/, std::uint32_t& /*value*/,
                                    std::uint8_t& /*size*/) {
  return co::sdo::kAbortNoObject;
}

std::uint32_t CanopenSlave::od_write(std::uint16_t /*index*/, std::uint8_t /*sub*/, std::uint32_t /*value*/,
                                     std::uint8_t /*size*/, bool /*size_indicated*/) {
  return co::sdo::kAbortNoObject;
}

void CanopenSlave::send_pdo(hal::CanFrame frame) {
  if (fd_pdos_) frame.flags = hal::CanFrame::kFdFlag | hal::CanFrame::kBrsFlag;
  send(frame);
}

void CanopenSlave::send(const hal::CanFrame& frame) {
  if (port_.send(frame) != hal::Status::kOk) ++counters_.tx_refused;
}

void CanopenSlave::send_emcy(std::uint16_t code, std::uint8_t error_register) {
  if (!booted_ || nmt_ == co::NmtState::kStopped) return;
  co::Emergency e;
  e.error_code = code;
  e.error_register = error_register;
  send(co::encode_emcy(node_id_, e));
  ++counters_.emcys;
}

}  // namespace ff::sim
