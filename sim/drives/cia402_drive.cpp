#include "ff/sim/drives/cia402_drive.hpp"

#include <cmath>
#include <cstring>
#include <initializer_list>

namespace ff::sim {

namespace co = hal::canopen;
namespace obj = hal::canopen::object;
using co::DriveState;

namespace {

struct VarInfo {
  std::uint16_t index;
  std::uint8_t size;  // bytes
  bool writable;
  bool tpdo;  // mappable into a TPDO
  bool rpdo;  // mappable into an RPDO
};

inline constexpr std::uint16_t kErrorCode = 0x603F;

constexpr VarInfo kVars[] = {
    {kErrorCode, 2, false, true, false},
    {obj::kControlword, 2, true, true, true},
    {obj::kStatusword, 2, false, true, false},
    {obj::kModesOfOperation, 1, true, false, true},
    {obj::kModesOfOperationDisplay, 1, false, true, false},
    {obj::kPositionActual, 4, false, true, false},
    {obj::kVelocityActual, 4, false, true, false},
    {obj::kTargetTorque, 2, true, true, true},
    {obj::kRatedTorque, 4, true, false, false},
    {obj::kTorqueActual, 2, false, true, false},
    {obj::kTargetVelocity, 4, true, true, true},
    {obj::kSupportedDriveModes, 4, false, false, false},
};

const VarInfo* find_var(std::uint16_t index) {
  for (const VarInfo& v : kVars)
    if (v.index == index) return &v;
  return nullptr;
}

constexpr std::uint32_t kSupportedModes = 0x300;  // CSV (bit 8) and CST (bit 9)
constexpr std::uint32_t kCobIdWritableBits = co::kPdoInvalidBit | 0x40000000u | hal::CanFrame::kStandardMask;
constexpr std::uint32_t kCobIdExtendedBit = 0x20000000u;

bool pdo_valid(std::uint32_t cob_id) { return (cob_id & co::kPdoInvalidBit) == 0; }
// CiA 301, "restricted CAN-IDs": NMT, the node-guarding/heartbeat, SDO and LSS ranges. A PDO on
// one of them would pose as another service (a TPDO on 0x000 is an NMT command to every node).
bool restricted_can_id(std::uint32_t id) {
  return id <= 0x07Fu || (id >= 0x101u && id <= 0x180u) || (id >= 0x581u && id <= 0x5FFu) ||
         (id >= 0x601u && id <= 0x67Fu) || (id >= 0x6E0u && id <= 0x6FFu) || id >= 0x701u;
}
bool transmission_type_ok(std::uint32_t t) { return t <= 240u || t == 0xFEu || t == 0xFFu; }

// The PDO number 0..1 of a communication/mapping index with the given base, or -1.
int pdo_of(std::uint16_t index, std::uint16_t base) {
  return (index >= base && index < base + Cia402Drive::kPdoCount) ? index - base : -1;
}

std::uint32_t sign_extend(std::int32_t v) { return static_cast<std::uint32_t>(v); }

}  // namespace

std::uint8_t error_register_for(std::uint16_t code) {
  if (code == co::emcy::kNoError) return 0;
  std::uint8_t reg = 0x01;  // generic error
  switch (code >> 12) {
    case 0x2: reg |= 0x02; break;  // current
    case 0x3: reg |= 0x04; break;  // voltage
    case 0x4: reg |= 0x08; break;  // temperature
    case 0x8: reg |= 0x10; break;  // communication
    case 0xF: reg |= 0x80; break;  // manufacturer-specific
    default: break;
  }
  return reg;
}

std::uint8_t Cia402Drive::Mapping::bytes() const {
  unsigned bits = 0;
  for (std::uint8_t i = 0; i < count; ++i) bits += entry[i] & 0xFFu;
  return static_cast<std::uint8_t>(bits / 8u);
}

Cia402Drive::Cia402Drive(hal::CanPort& port, const Cia402DriveConfig& config)
    : CanopenSlave(port, config.node_id, co::kDeviceTypeDrive, config.identity),
      config_(config),
      rated_torque_mnm_(config.rated_torque_mnm) {
  set_fd_pdos(config.fd_pdos);
  on_reset_communication();
}

// ---------------------------------------------------------------- state and demand

std::uint16_t Cia402Drive::statusword() const {
  std::uint16_t sw = co::statusword_for(state_);
  if (state_ != DriveState::kNotReadyToSwitchOn) sw |= co::statusword_bit::kRemote;
  switch (state_) {
    case DriveState::kReadyToSwitchOn:
    case DriveState::kSwitchedOn:
    case DriveState::kOperationEnabled:
    case DriveState::kQuickStopActive:
    case DriveState::kFaultReactionActive:
      sw |= 0x0010u;  // voltage enabled
      break;
    default:
      break;
  }
  return sw;
}

JointDemand Cia402Drive::demand() const {
  JointDemand d;
  const bool faulted = state_ == DriveState::kFaultReactionActive || state_ == DriveState::kFault;
  // The power stage is off below Operation enabled: the fail-safe holding brake is engaged.
  const bool power_off = state_ == DriveState::kNotReadyToSwitchOn || state_ == DriveState::kSwitchOnDisabled ||
                         state_ == DriveState::kReadyToSwitchOn || state_ == DriveState::kSwitchedOn;
  // Quick stop in CST: the drive decelerates the joint itself (its own velocity loop), it does not
  // just drop the torque.
  const bool cst_quick_stop = state_ == DriveState::kQuickStopActive && mode() == co::OperationMode::kCst;
  if (faulted || brake_hold_ || cst_quick_stop || (power_off && config_.brake_when_disabled)) {
    // the brake (see "Drive protection" in the header)
    if (mode() == co::OperationMode::kCsv) {
      d.kind = JointDemandKind::kVelocity;
      d.value = 0.0;
    } else if (mode() == co::OperationMode::kCst) {
      d.kind = JointDemandKind::kTorque;
      d.value = -config_.brake_damping_nms * last_velocity_;
    }
    return d;
  }
  const bool enabled = state_ == DriveState::kOperationEnabled;
  const bool quick_stop = state_ == DriveState::kQuickStopActive;
  if (!enabled && !quick_stop) return d;
  if (mode() == co::OperationMode::kCsv) {
    d.kind = JointDemandKind::kVelocity;
    d.value = enabled ? static_cast<double>(applied_velocity_) * co::kRadPerSecondPerUnit : 0.0;
  } else if (mode() == co::OperationMode::kCst) {
    d.kind = JointDemandKind::kTorque;
    d.value = enabled ? static_cast<double>(applied_torque_) * co::per_mille_unit(rated_torque_mnm_) : 0.0;
  }
  return d;
}

void Cia402Drive::apply_controlword(std::uint16_t cw) {
  const std::uint16_t previous = controlword_;
  controlword_ = cw;
  const bool reset_edge = (cw & 0x80u) != 0 && (previous & 0x80u) == 0;
  if (state_ == DriveState::kFault) {
    if (reset_edge && !fault_condition_) {  // transition 15 (not while the cause persists)
      state_ = DriveState::kSwitchOnDisabled;
      error_code_ = 0;
      set_error_register(0);
      send_emcy(co::emcy::kNoError, 0);
    }
    return;
  }
  if (state_ == DriveState::kFaultReactionActive || state_ == DriveState::kNotReadyToSwitchOn) return;
  if ((cw & 0x80u) != 0) return;  // fault reset bit high: no other command
  const bool disable_voltage = (cw & 0x02u) == 0;      // 0xxx xx0x
  const bool quick_stop = (cw & 0x06u) == 0x02u;      // 0xxx x01x
  const bool shutdown = (cw & 0x07u) == 0x06u;        // 0xxx x110
  const bool switch_on = (cw & 0x0Fu) == 0x07u;       // 0xxx 0111 (also: disable operation)
  const bool enable = (cw & 0x0Fu) == 0x0Fu;          // 0xxx 1111
  switch (state_) {
    case DriveState::kSwitchOnDisabled:
      if (shutdown) state_ = DriveState::kReadyToSwitchOn;  // 2
      break;
    case DriveState::kReadyToSwitchOn:
      if (disable_voltage || quick_stop) state_ = DriveState::kSwitchOnDisabled;  // 7
      else if (switch_on || enable) state_ = DriveState::kSwitchedOn;            // 3 (one state per write)
      break;
    case DriveState::kSwitchedOn:
      if (disable_voltage || quick_stop) state_ = DriveState::kSwitchOnDisabled;  // 10
      else if (shutdown) state_ = DriveState::kReadyToSwitchOn;                   // 6
      else if (enable) state_ = DriveState::kOperationEnabled;                    // 4
      break;
    case DriveState::kOperationEnabled:
      if (disable_voltage) state_ = DriveState::kSwitchOnDisabled;  // 9
      else if (quick_stop) state_ = DriveState::kQuickStopActive;   // 11
      else if (shutdown) state_ = DriveState::kReadyToSwitchOn;     // 8
      else if (switch_on) state_ = DriveState::kSwitchedOn;         // 5
      break;
    case DriveState::kQuickStopActive:
      if (disable_voltage) state_ = DriveState::kSwitchOnDisabled;  // 12
      else if (enable) state_ = DriveState::kOperationEnabled;      // 16
      break;
    default:
      break;
  }
  if (state_ != DriveState::kOperationEnabled) sync_armed_ = false;  // the SYNC watch (see the header)
}

void Cia402Drive::inject_fault(std::uint16_t code, bool persistent) {
  if (!booted()) return;
  error_code_ = code;
  if (persistent) fault_condition_ = true;
  const auto reg = static_cast<std::uint8_t>(error_register() | error_register_for(code));
  set_error_register(reg);
  if (state_ != DriveState::kFault) state_ = DriveState::kFaultReactionActive;  // brakes at once
  sync_armed_ = false;
  send_emcy(code, reg);
}

void Cia402Drive::leave_operation() {
  switch (state_) {
    case DriveState::kReadyToSwitchOn:
    case DriveState::kSwitchedOn:
    case DriveState::kOperationEnabled:
    case DriveState::kQuickStopActive:
      state_ = DriveState::kSwitchOnDisabled;
      sync_armed_ = false;
      break;
    default:
      break;
  }
}

void Cia402Drive::set_stuck_encoder(bool on) {
  if (on && !stuck_) stuck_latch_ = true;  // latched from the next sample
  stuck_ = on;
}

void Cia402Drive::complete_fault_reaction() {
  if (state_ == DriveState::kFaultReactionActive) state_ = DriveState::kFault;  // transition 14
}

// ---------------------------------------------------------------- object dictionary

std::uint32_t Cia402Drive::var_read(std::uint16_t index, std::uint8_t& size) const {
  const VarInfo* v = find_var(index);
  size = v != nullptr ? v->size : 4;
  switch (index) {
    case kErrorCode: return error_code_;
    case obj::kControlword: return controlword_;
    case obj::kStatusword: return statusword();
    case obj::kModesOfOperation:
    case obj::kModesOfOperationDisplay: return sign_extend(mode_);
    case obj::kPositionActual: return sign_extend(position_counts_);
    case obj::kVelocityActual: return sign_extend(velocity_actual_);
    case obj::kTargetTorque: return sign_extend(target_torque_);
    case obj::kRatedTorque: return rated_torque_mnm_;
    case obj::kTorqueActual: return sign_extend(torque_actual_);
    case obj::kTargetVelocity: return sign_extend(target_velocity_);
    case obj::kSupportedDriveModes: return kSupportedModes;
    default: return 0;
  }
}

std::uint32_t Cia402Drive::var_write(std::uint16_t index, std::uint32_t value, std::uint8_t size,
                                     bool size_indicated) {
  const VarInfo* v = find_var(index);
  if (v == nullptr) return co::sdo::kAbortNoObject;
  if (!v->writable) return co::sdo::kAbortReadOnly;
  if (const std::uint32_t code = od::check_size(v->size, size, size_indicated); code != 0) return code;
  value = od::mask(value, v->size);
  switch (index) {
    case obj::kControlword:
      apply_controlword(static_cast<std::uint16_t>(value));
      return 0;
    case obj::kModesOfOperation: {
      const auto m = static_cast<std::int8_t>(static_cast<std::uint8_t>(value));
      if (m != static_cast<std::int8_t>(co::OperationMode::kCsv) && m != static_cast<std::int8_t>(co::OperationMode::kCst))
        return co::sdo::kAbortValueRange;
      mode_ = m;
      return 0;
    }
    case obj::kTargetTorque:
      target_torque_ = static_cast<std::int16_t>(static_cast<std::uint16_t>(value));
      return 0;
    case obj::kRatedTorque:
      if (value == 0) return co::sdo::kAbortValueTooLow;
      rated_torque_mnm_ = value;
      return 0;
    case obj::kTargetVelocity:
      target_velocity_ = static_cast<std::int32_t>(value);
      return 0;
    default:
      return co::sdo::kAbortReadOnly;
  }
}

std::uint32_t Cia402Drive::od_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) {
  if (index >= 0x1400 && index < 0x1C00) return pdo_read(index, sub, value, size);
  if (find_var(index) == nullptr) return co::sdo::kAbortNoObject;
  if (sub != 0) return co::sdo::kAbortNoSubindex;
  value = var_read(index, size);
  return 0;
}

std::uint32_t Cia402Drive::od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                    bool size_indicated) {
  if (index >= 0x1400 && index < 0x1C00) return pdo_write(index, sub, value, size, size_indicated);
  if (find_var(index) == nullptr) return co::sdo::kAbortNoObject;
  if (sub != 0) return co::sdo::kAbortNoSubindex;
  return var_write(index, value, size, size_indicated);
}

std::uint32_t Cia402Drive::pdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                    std::uint8_t& size) const {
  int p = -1;
  const Mapping* map = nullptr;
  if ((p = pdo_of(index, obj::kRpdoCommunication)) >= 0) {
    const Rpdo& r = rpdo_[static_cast<std::size_t>(p)];
    switch (sub) {
      case 0: value = 2; size = 1; return 0;
      case co::kPdoCobIdSub: value = r.cob_id; size = 4; return 0;
      case co::kPdoTransmissionTypeSub: value = r.type; size = 1; return 0;
      default: return co::sdo::kAbortNoSubindex;
    }
  }
  if ((p = pdo_of(index, obj::kTpdoCommunication)) >= 0) {
    const Tpdo& t = tpdo_[static_cast<std::size_t>(p)];
    switch (sub) {
      case 0: value = 6; size = 1; return 0;
      case co::kPdoCobIdSub: value = t.cob_id; size = 4; return 0;
      case co::kPdoTransmissionTypeSub: value = t.type; size = 1; return 0;
      case 3: value = t.inhibit_100us; size = 2; return 0;
      case 5: value = t.event_timer_ms; size = 2; return 0;
      case co::kPdoSyncStartSub: value = t.sync_start; size = 1; return 0;
      default: return co::sdo::kAbortNoSubindex;
    }
  }
  if ((p = pdo_of(index, obj::kRpdoMapping)) >= 0) map = &rpdo_[static_cast<std::size_t>(p)].map;
  else if ((p = pdo_of(index, obj::kTpdoMapping)) >= 0) map = &tpdo_[static_cast<std::size_t>(p)].map;
  if (map == nullptr) return co::sdo::kAbortNoObject;
  if (sub == 0) {
    value = map->count;
    size = 1;
    return 0;
  }
  if (sub > kMaxMapEntries) return co::sdo::kAbortNoSubindex;
  value = map->entry[sub - 1u];
  size = 4;
  return 0;
}

std::uint32_t Cia402Drive::check_entry(std::uint32_t entry, bool transmit) {
  const auto index = static_cast<std::uint16_t>(entry >> 16);
  const auto sub = static_cast<std::uint8_t>((entry >> 8) & 0xFFu);
  const auto bits = static_cast<std::uint8_t>(entry & 0xFFu);
  const VarInfo* v = find_var(index);
  if (v == nullptr) return co::sdo::kAbortNoObject;
  if (sub != 0) return co::sdo::kAbortNoSubindex;
  if (!(transmit ? v->tpdo : v->rpdo) || bits != 8u * v->size) return co::sdo::kAbortNotMappable;
  return 0;
}

std::uint32_t Cia402Drive::pdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                     bool size_indicated) {
  int p = -1;
  if ((p = pdo_of(index, obj::kRpdoCommunication)) >= 0) {
    if (sub > co::kPdoTransmissionTypeSub) return co::sdo::kAbortNoSubindex;
    return pdo_communication_write(&rpdo_[static_cast<std::size_t>(p)], nullptr, sub, value, size, size_indicated);
  }
  if ((p = pdo_of(index, obj::kTpdoCommunication)) >= 0) {
    if (sub == 4 || sub > co::kPdoSyncStartSub) return co::sdo::kAbortNoSubindex;
    return pdo_communication_write(nullptr, &tpdo_[static_cast<std::size_t>(p)], sub, value, size, size_indicated);
  }
  if ((p = pdo_of(index, obj::kRpdoMapping)) >= 0) {
    Rpdo& r = rpdo_[static_cast<std::size_t>(p)];
    return pdo_mapping_write(r.map, pdo_valid(r.cob_id), false, &r, sub, value, size, size_indicated);
  }
  if ((p = pdo_of(index, obj::kTpdoMapping)) >= 0) {
    Tpdo& t = tpdo_[static_cast<std::size_t>(p)];
    return pdo_mapping_write(t.map, pdo_valid(t.cob_id), true, nullptr, sub, value, size, size_indicated);
  }
  return co::sdo::kAbortNoObject;
}

std::uint32_t Cia402Drive::pdo_communication_write(Rpdo* rpdo, Tpdo* tpdo, std::uint8_t sub, std::uint32_t value,
                                                   std::uint8_t size, bool size_indicated) {
  switch (sub) {
    case 0:
      return co::sdo::kAbortReadOnly;
    case co::kPdoCobIdSub:
      return pdo_cob_id_write(rpdo, tpdo, value, size, size_indicated);
    case co::kPdoTransmissionTypeSub: {
      if (const std::uint32_t code = od::check_size(1, size, size_indicated); code != 0) return code;
      value = od::mask(value, 1);
      if (!transmission_type_ok(value)) return co::sdo::kAbortValueRange;
      std::uint8_t& type = rpdo != nullptr ? rpdo->type : tpdo->type;
      type = static_cast<std::uint8_t>(value);
      if (tpdo != nullptr) {
        tpdo->started = false;
        tpdo->due = false;
      }
      return 0;
    }
    case 3:
    case 5:
    case co::kPdoSyncStartSub:
      return tpdo_timing_write(*tpdo, sub, value, size, size_indicated);
    default:
      return co::sdo::kAbortNoSubindex;
  }
}

std::uint32_t Cia402Drive::pdo_cob_id_write(Rpdo* rpdo, Tpdo* tpdo, std::uint32_t value, std::uint8_t size,
                                            bool size_indicated) {
  std::uint32_t& cob_id = rpdo != nullptr ? rpdo->cob_id : tpdo->cob_id;
  const bool valid = pdo_valid(cob_id);
  if (const std::uint32_t code = od::check_size(4, size, size_indicated); code != 0) return code;
  if ((value & kCobIdExtendedBit) != 0 || (value & ~kCobIdWritableBits) != 0) return co::sdo::kAbortValueRange;
  const bool becomes_valid = pdo_valid(value);
  const std::uint32_t can_id = value & hal::CanFrame::kStandardMask;
  if (becomes_valid && restricted_can_id(can_id)) return co::sdo::kAbortValueRange;
  // Nor on SYNC or on this node's own EMCY: its frames would pose as the one or the other.
  if (becomes_valid && (can_id == co::kSyncId || can_id == co::emcy_id(node_id())))
    return co::sdo::kAbortValueRange;
  if (valid && becomes_valid && can_id != (cob_id & hal::CanFrame::kStandardMask))
    return co::sdo::kAbortDeviceState;  // the CAN-id of a valid PDO cannot change
  cob_id = value;
  if (tpdo != nullptr) {
    tpdo->started = false;
    tpdo->due = false;
    tpdo->sent_once = false;
  }
  if (rpdo != nullptr) rpdo->pending = false;
  return 0;
}

std::uint32_t Cia402Drive::tpdo_timing_write(Tpdo& tpdo, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                             bool size_indicated) {
  const bool valid = pdo_valid(tpdo.cob_id);
  switch (sub) {
    case 3:
      if (const std::uint32_t code = od::check_size(2, size, size_indicated); code != 0) return code;
      if (valid) return co::sdo::kAbortDeviceState;
      tpdo.inhibit_100us = static_cast<std::uint16_t>(od::mask(value, 2));
      return 0;
    case 5:
      if (const std::uint32_t code = od::check_size(2, size, size_indicated); code != 0) return code;
      tpdo.event_timer_ms = static_cast<std::uint16_t>(od::mask(value, 2));
      return 0;
    case co::kPdoSyncStartSub:
      if (const std::uint32_t code = od::check_size(1, size, size_indicated); code != 0) return code;
      value = od::mask(value, 1);
      if (value > 240u) return co::sdo::kAbortValueRange;
      if (valid) return co::sdo::kAbortDeviceState;
      tpdo.sync_start = static_cast<std::uint8_t>(value);
      tpdo.started = false;
      return 0;
    default:
      return co::sdo::kAbortNoSubindex;
  }
}

std::uint32_t Cia402Drive::pdo_mapping_write(Mapping& map, bool valid, bool transmit, Rpdo* rpdo, std::uint8_t sub,
                                             std::uint32_t value, std::uint8_t size, bool size_indicated) {
  if (sub > kMaxMapEntries) return co::sdo::kAbortNoSubindex;
  if (sub == 0) {
    if (const std::uint32_t code = od::check_size(1, size, size_indicated); code != 0) return code;
    value = od::mask(value, 1);
    if (valid) return co::sdo::kAbortDeviceState;
    if (value > kMaxMapEntries) return co::sdo::kAbortMappingTooLong;
    unsigned bits = 0;
    for (std::uint32_t i = 0; i < value; ++i) {
      if (const std::uint32_t code = check_entry(map.entry[i], transmit); code != 0) return code;
      bits += map.entry[i] & 0xFFu;
    }
    if (bits > 64u) return co::sdo::kAbortMappingTooLong;
    map.count = static_cast<std::uint8_t>(value);
    if (rpdo != nullptr) rpdo->pending = false;
    return 0;
  }
  if (const std::uint32_t code = od::check_size(4, size, size_indicated); code != 0) return code;
  if (valid || map.count != 0) return co::sdo::kAbortDeviceState;  // CiA 301: invalidate, sub0 = 0 first
  if (value != 0) {
    if (const std::uint32_t code = check_entry(value, transmit); code != 0) return code;
  }
  map.entry[sub - 1u] = value;
  return 0;
}

// ---------------------------------------------------------------- process data

void Cia402Drive::unpack(const Mapping& map, const std::uint8_t* data) {
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < map.count; ++i) {
    const auto index = static_cast<std::uint16_t>(map.entry[i] >> 16);
    const auto size = static_cast<std::uint8_t>((map.entry[i] & 0xFFu) / 8u);
    std::uint32_t value = 0;
    for (std::uint8_t b = 0; b < size; ++b) value |= static_cast<std::uint32_t>(data[offset + b]) << (8u * b);
    offset += size;
    if (var_write(index, value, size, true) != 0) ++mutable_counters().rpdo_errors;
  }
}

std::uint8_t Cia402Drive::pack(const Mapping& map, std::uint8_t* data) const {
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < map.count; ++i) {
    const auto index = static_cast<std::uint16_t>(map.entry[i] >> 16);
    const auto size = static_cast<std::uint8_t>((map.entry[i] & 0xFFu) / 8u);
    std::uint8_t object_size = 0;
    const std::uint32_t value = var_read(index, object_size);
    for (std::uint8_t b = 0; b < size; ++b) data[offset + b] = static_cast<std::uint8_t>((value >> (8u * b)) & 0xFFu);
    offset += size;
  }
  return static_cast<std::uint8_t>(offset);
}

void Cia402Drive::send_tpdo(Tpdo& t) {
  hal::CanFrame f;
  f.id = t.cob_id & hal::CanFrame::kStandardMask;
  f.len = pack(t.map, f.data.data());
  const bool on_change = t.type == 0 || t.type >= 0xFE;
  if (on_change && t.sent_once && std::memcmp(t.last.data(), f.data.data(), f.len) == 0) return;
  std::memcpy(t.last.data(), f.data.data(), f.len);
  t.sent_once = true;
  f.stamp_ns = now_ns();
  send_pdo(f);
  ++mutable_counters().tpdos;
}

void Cia402Drive::service_event_tpdos() {
  if (!operational()) return;
  for (Tpdo& t : tpdo_)
    if (pdo_valid(t.cob_id) && t.type >= 0xFE) send_tpdo(t);
}

void Cia402Drive::on_frame(const hal::CanFrame& f) {
  if (operational()) {
    for (Rpdo& r : rpdo_) {
      if (!pdo_valid(r.cob_id) || f.can_id() != (r.cob_id & hal::CanFrame::kStandardMask)) continue;
      if (f.len < r.map.bytes()) {  // CiA 301 would send EMCY 0x8210; counted instead
        ++mutable_counters().rpdo_errors;
        return;
      }
      ++mutable_counters().rpdos;
      if (r.type <= 240u) {
        r.data = {};
        std::memcpy(r.data.data(), f.data.data(), r.map.bytes());
        r.pending = true;
      } else {
        unpack(r.map, f.data.data());
      }
      return;
    }
  }
  ++mutable_counters().frames_ignored;
}

void Cia402Drive::on_sync(std::uint8_t counter) {
  complete_fault_reaction();
  last_sync_ns_ = now_ns();
  if (state_ == DriveState::kOperationEnabled) sync_armed_ = true;
  const bool op = operational();
  if (op) {
    for (Rpdo& r : rpdo_) {
      if (r.pending) unpack(r.map, r.data.data());
      r.pending = false;
    }
  }
  // The targets received since the previous SYNC act from this SYNC on.
  applied_velocity_ = target_velocity_;
  applied_torque_ = target_torque_;
  if (!op) return;
  for (Tpdo& t : tpdo_) {
    if (!pdo_valid(t.cob_id)) continue;
    if (t.type == 0) {
      t.due = true;
    } else if (t.type <= 240u) {
      if (!t.started && (t.sync_start == 0 || counter == 0 || counter == t.sync_start)) {
        t.started = true;
        t.remaining = 1;
      }
      if (t.started && --t.remaining == 0) {
        t.due = true;
        t.remaining = t.type;
      }
    }
  }
}

void Cia402Drive::publish(const JointSample& sample, std::uint64_t now_ns) {
  bool saturated = false;
  if (!stuck_ || stuck_latch_) position_counts_ = co::to_fixed<std::int32_t>(sample.position, co::kRadPerCount, saturated);
  if (stuck_latch_) {
    stuck_counts_ = position_counts_;
    stuck_latch_ = false;
  }
  if (stuck_) position_counts_ = stuck_counts_;
  if (config_.velocity_feedback == VelocityFeedback::kEncoderDifference) {
    double v = 0.0;
    if (have_previous_sample_ && now_ns > previous_sample_ns_) {
      const double dt = static_cast<double>(now_ns - previous_sample_ns_) * 1e-9;
      v = static_cast<double>(static_cast<std::int64_t>(position_counts_) - previous_counts_) * co::kRadPerCount / dt;
    }
    velocity_actual_ = co::to_fixed<std::int32_t>(v, co::kRadPerSecondPerUnit, saturated);
  } else {
    velocity_actual_ = co::to_fixed<std::int32_t>(sample.velocity, co::kRadPerSecondPerUnit, saturated);
  }
  torque_actual_ = co::to_fixed<std::int16_t>(sample.torque, co::per_mille_unit(rated_torque_mnm_), saturated);
  // The brake damps the joint's velocity; a non-finite sample must not reach the plant as a brake
  // torque (found by fuzz_drive_slave): then it damps what the drive reports (finite, saturated).
  last_velocity_ = std::isfinite(sample.velocity) ? sample.velocity
                                                  : static_cast<double>(velocity_actual_) * co::kRadPerSecondPerUnit;
  if (saturated) ++saturations_;
  have_previous_sample_ = true;
  previous_counts_ = position_counts_;
  previous_sample_ns_ = now_ns;
  if (operational()) {
    for (Tpdo& t : tpdo_) {
      if (t.due && pdo_valid(t.cob_id)) send_tpdo(t);
      t.due = false;
    }
  }
  service_event_tpdos();
}

void Cia402Drive::on_tick(std::uint64_t now_ns) {
  complete_fault_reaction();
  if (state_ != DriveState::kOperationEnabled) sync_armed_ = false;
  if (sync_armed_ && config_.sync_timeout_ms > 0 && now_ns > last_sync_ns_ &&
      now_ns - last_sync_ns_ > static_cast<std::uint64_t>(config_.sync_timeout_ms) * 1000000u) {
    ++sync_timeouts_;
    inject_fault(co::emcy::kCommunication);  // SYNC loss: the drive protects itself (→ Fault at the next tick)
  }
  service_event_tpdos();
}

void Cia402Drive::on_nmt_state(co::NmtState /*from*/, co::NmtState /*to*/) {
  // Entering or leaving operational restarts the PDO machinery (power state is not affected).
  for (Tpdo& t : tpdo_) {
    t.started = false;
    t.due = false;
    t.sent_once = false;
  }
  for (Rpdo& r : rpdo_) r.pending = false;
}

void Cia402Drive::on_reset_communication() {
  const std::uint8_t n = node_id();
  auto set_map = [](Mapping& m, std::initializer_list<std::uint32_t> entries) {
    m = Mapping{};
    for (const std::uint32_t e : entries) m.entry[m.count++] = e;
  };
  for (int i = 0; i < kPdoCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    rpdo_[u] = Rpdo{};
    rpdo_[u].cob_id = co::rpdo_id(i + 1, n);
    tpdo_[u] = Tpdo{};
    tpdo_[u].cob_id = co::tpdo_id(i + 1, n);
  }
  // A generic CiA 402 default, not freefloat's profile.
  set_map(rpdo_[0].map, {co::mapping_entry(obj::kControlword, 0, 16)});
  set_map(rpdo_[1].map, {co::mapping_entry(obj::kControlword, 0, 16), co::mapping_entry(obj::kModesOfOperation, 0, 8)});
  set_map(tpdo_[0].map, {co::mapping_entry(obj::kStatusword, 0, 16)});
  set_map(tpdo_[1].map, {co::mapping_entry(obj::kStatusword, 0, 16), co::mapping_entry(obj::kModesOfOperationDisplay, 0, 8)});
}

void Cia402Drive::on_reset_application() {
  state_ = DriveState::kSwitchOnDisabled;  // Not ready to switch on → (1) automatically
  controlword_ = 0;
  mode_ = 0;
  target_velocity_ = 0;
  target_torque_ = 0;
  applied_velocity_ = 0;
  applied_torque_ = 0;
  rated_torque_mnm_ = config_.rated_torque_mnm;
  error_code_ = 0;
  fault_condition_ = false;
  sync_armed_ = false;
}

}  // namespace ff::sim
