#include "ff/hal/canopen/protocol.hpp"

namespace ff::hal::canopen {

namespace {
CanFrame frame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}
bool standard(const CanFrame& f) { return (f.id & (CanFrame::kExtendedFlag | CanFrame::kRemoteFlag | CanFrame::kErrorFlag)) == 0 && !f.is_fd(); }
}  // namespace

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFu);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

CobId classify(std::uint32_t can_id) {
  CobId c;
  const std::uint32_t id = can_id & CanFrame::kStandardMask;
  const auto node = static_cast<std::uint8_t>(id & 0x7Fu);
  const std::uint32_t function = id & 0x780u;
  if (id == kNmtId) {
    c.service = Service::kNmt;
    return c;
  }
  if (id == kSyncId) {
    c.service = Service::kSync;
    return c;
  }
  if (node == 0) return c;
  c.node = node;
  switch (function) {
    case 0x080: c.service = Service::kEmcy; break;
    case 0x180: case 0x280: case 0x380: case 0x480:
      c.service = Service::kTpdo;
      c.pdo = static_cast<int>((function - 0x180u) / 0x100u) + 1;
      break;
    case 0x200: case 0x300: case 0x400: case 0x500:
      c.service = Service::kRpdo;
      c.pdo = static_cast<int>((function - 0x200u) / 0x100u) + 1;
      break;
    case 0x580: c.service = Service::kSdoTx; break;
    case 0x600: c.service = Service::kSdoRx; break;
    case 0x700: c.service = Service::kHeartbeat; break;
    default: c.node = 0; break;
  }
  return c;
}

CanFrame encode_nmt(NmtCommand cs, std::uint8_t node) {
  CanFrame f = frame(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(cs);
  f.data[1] = node;
  return f;
}
bool decode_nmt(const CanFrame& f, NmtCommand& cs, std::uint8_t& node) {
  if (!standard(f) || f.can_id() != kNmtId || f.len != 2) return false;
  switch (f.data[0]) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82: break;
    default: return false;
  }
  cs = static_cast<NmtCommand>(f.data[0]);
  node = f.data[1];
  return true;
}

CanFrame encode_sync(std::uint8_t counter) {
  CanFrame f = frame(kSyncId, counter == 0 ? 0 : 1);
  f.data[0] = counter;
  return f;
}
bool decode_sync(const CanFrame& f, std::uint8_t& counter) {
  // On an FD bus the SYNC is an FD frame like the PDOs it clocks: classic or FD, it is the same SYNC.
  const bool flags_ok = (f.id & (CanFrame::kExtendedFlag | CanFrame::kRemoteFlag | CanFrame::kErrorFlag)) == 0;
  if (!flags_ok || f.can_id() != kSyncId || f.len > 1) return false;
  counter = f.len == 1 ? f.data[0] : 0;
  return true;
}

CanFrame encode_heartbeat(std::uint8_t node, NmtState state) {
  CanFrame f = frame(heartbeat_id(node), 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}
bool decode_heartbeat(const CanFrame& f, std::uint8_t& node, NmtState& state) {
  const CobId c = classify(f.can_id());
  if (!standard(f) || c.service != Service::kHeartbeat || f.len != 1) return false;
  const std::uint8_t s = f.data[0] & 0x7Fu;  // bit 7 is the toggle bit of node guarding
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return false;
  node = c.node;
  state = static_cast<NmtState>(s);
  return true;
}

CanFrame encode_emcy(std::uint8_t node, const Emergency& e) {
  CanFrame f = frame(emcy_id(node), 8);
  put_u16(f.data.data(), e.error_code);
  f.data[2] = e.error_register;
  for (std::size_t i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}
bool decode_emcy(const CanFrame& f, std::uint8_t& node, Emergency& e) {
  const CobId c = classify(f.can_id());
  if (!standard(f) || c.service != Service::kEmcy || f.len != 8) return false;
  node = c.node;
  e.error_code = get_u16(f.data.data());
  e.error_register = f.data[2];
  for (std::size_t i = 0; i < 5; ++i) e.manufacturer[i] = f.data[3 + i];
  return true;
}

namespace {
CanFrame sdo_frame(std::uint32_t id, std::uint8_t cs, std::uint16_t index, std::uint8_t sub) {
  CanFrame f = frame(id, 8);
  f.data[0] = cs;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  return f;
}
std::uint8_t sized(std::uint8_t base4, std::uint8_t size) {
  // Expedited with size indicated: bits 3-2 hold 4 - size.
  return static_cast<std::uint8_t>(base4 | ((4u - size) << 2));
}
}  // namespace

CanFrame encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size) {
  if (size < 1 || size > 4) size = 4;
  CanFrame f = sdo_frame(sdo_rx_id(node), sized(sdo::kDownload4, size), index, sub);
  put_u32(&f.data[4], size == 4 ? value : (value & ((1u << (8u * size)) - 1u)));
  return f;
}
CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  return sdo_frame(sdo_rx_id(node), sdo::kUploadRequest, index, sub);
}
CanFrame encode_sdo_download_reply(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  return sdo_frame(sdo_tx_id(node), sdo::kDownloadReply, index, sub);
}
CanFrame encode_sdo_upload_reply(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                 std::uint8_t size) {
  if (size < 1 || size > 4) size = 4;
  CanFrame f = sdo_frame(sdo_tx_id(node), sized(sdo::kUpload4, size), index, sub);
  put_u32(&f.data[4], size == 4 ? value : (value & ((1u << (8u * size)) - 1u)));
  return f;
}
CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, bool to_server) {
  CanFrame f = sdo_frame(to_server ? sdo_rx_id(node) : sdo_tx_id(node), sdo::kAbort, index, sub);
  put_u32(&f.data[4], code);
  return f;
}

SdoMessage decode_sdo(const CanFrame& f) {
  SdoMessage m;
  const CobId c = classify(f.can_id());
  if (!standard(f) || f.len != 8 || (c.service != Service::kSdoRx && c.service != Service::kSdoTx)) return m;
  const std::uint8_t cs = f.data[0];
  m.command = cs;
  m.index = get_u16(&f.data[1]);
  m.sub = f.data[3];
  const std::uint32_t raw = get_u32(&f.data[4]);
  const bool from_client = c.service == Service::kSdoRx;
  const std::uint8_t ccs = static_cast<std::uint8_t>(cs >> 5);
  if (cs == sdo::kAbort) {
    m.kind = SdoKind::kAbort;
    m.value = raw;
    return m;
  }
  // Expedited transfers only: e = bit 1, s = bit 0. Without s the size is unspecified: take 4.
  const bool expedited = (cs & 0x02u) != 0;
  const std::uint8_t size = (cs & 0x01u) != 0 ? static_cast<std::uint8_t>(4u - ((cs >> 2) & 0x03u)) : 4u;
  if (from_client && ccs == 1 && expedited) {
    m.kind = SdoKind::kDownloadRequest;
  } else if (from_client && cs == sdo::kUploadRequest) {
    m.kind = SdoKind::kUploadRequest;
    return m;
  } else if (!from_client && cs == sdo::kDownloadReply) {
    m.kind = SdoKind::kDownloadReply;
    return m;
  } else if (!from_client && ccs == 2 && expedited) {
    m.kind = SdoKind::kUploadReply;
  } else {
    m.kind = SdoKind::kUnknown;
    return m;
  }
  m.size = size;
  m.value = size == 4 ? raw : (raw & ((1u << (8u * size)) - 1u));
  return m;
}

DriveState decode_statusword(std::uint16_t statusword) {
  if ((statusword & 0x4Fu) == 0x00u) return DriveState::kNotReadyToSwitchOn;
  if ((statusword & 0x4Fu) == 0x40u) return DriveState::kSwitchOnDisabled;
  if ((statusword & 0x6Fu) == 0x21u) return DriveState::kReadyToSwitchOn;
  if ((statusword & 0x6Fu) == 0x23u) return DriveState::kSwitchedOn;
  if ((statusword & 0x6Fu) == 0x27u) return DriveState::kOperationEnabled;
  if ((statusword & 0x6Fu) == 0x07u) return DriveState::kQuickStopActive;
  if ((statusword & 0x4Fu) == 0x0Fu) return DriveState::kFaultReactionActive;
  if ((statusword & 0x4Fu) == 0x08u) return DriveState::kFault;
  return DriveState::kNotReadyToSwitchOn;
}

std::uint16_t statusword_for(DriveState s) {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return 0x00;
    case DriveState::kSwitchOnDisabled: return 0x40;
    case DriveState::kReadyToSwitchOn: return 0x21;
    case DriveState::kSwitchedOn: return 0x23;
    case DriveState::kOperationEnabled: return 0x27;
    case DriveState::kQuickStopActive: return 0x07;
    case DriveState::kFaultReactionActive: return 0x0F;
    case DriveState::kFault: return 0x08;
  }
  return 0x00;
}

std::uint16_t next_controlword(std::uint16_t statusword, std::uint16_t last_controlword) {
  switch (decode_statusword(statusword)) {
    case DriveState::kSwitchOnDisabled: return controlword::kShutdown;
    case DriveState::kReadyToSwitchOn: return controlword::kSwitchOn;
    case DriveState::kSwitchedOn: return controlword::kEnableOperation;
    case DriveState::kQuickStopActive: return controlword::kDisableVoltage;
    case DriveState::kFault:
      return (last_controlword & controlword::kFaultReset) != 0 ? controlword::kDisableVoltage : controlword::kFaultReset;
    case DriveState::kOperationEnabled:
    case DriveState::kNotReadyToSwitchOn:
    case DriveState::kFaultReactionActive: return kNoControlword;
  }
  return kNoControlword;
}

const char* to_string(DriveState s) {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return "not ready to switch on";
    case DriveState::kSwitchOnDisabled: return "switch on disabled";
    case DriveState::kReadyToSwitchOn: return "ready to switch on";
    case DriveState::kSwitchedOn: return "switched on";
    case DriveState::kOperationEnabled: return "operation enabled";
    case DriveState::kQuickStopActive: return "quick stop active";
    case DriveState::kFaultReactionActive: return "fault reaction active";
    case DriveState::kFault: return "fault";
  }
  return "unknown";
}

}  // namespace ff::hal::canopen
