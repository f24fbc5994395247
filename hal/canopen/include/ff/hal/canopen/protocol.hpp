#pragma once
// CiA 301 / CiA 402 wire formats shared by the firmware's master and the simulator's emulators:
// COB-IDs, object indices, SDO command specifiers and abort codes, NMT and CiA 402 states, and the
// encoders/decoders of every frame type. Pure functions on hal::CanFrame; no allocation.
#include <cstdint>

#include "ff/hal/can_port.hpp"

namespace ff::hal::canopen {

// ---- COB-IDs of the predefined connection set (n = node-id 1..127) ----
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint32_t emcy_id(std::uint8_t n) { return 0x080u + n; }
constexpr std::uint32_t tpdo_id(int pdo, std::uint8_t n) { return 0x180u + 0x100u * static_cast<std::uint32_t>(pdo - 1) + n; }  // pdo 1..4
constexpr std::uint32_t rpdo_id(int pdo, std::uint8_t n) { return 0x200u + 0x100u * static_cast<std::uint32_t>(pdo - 1) + n; }  // pdo 1..4
constexpr std::uint32_t sdo_tx_id(std::uint8_t n) { return 0x580u + n; }  // server -> client
constexpr std::uint32_t sdo_rx_id(std::uint8_t n) { return 0x600u + n; }  // client -> server
constexpr std::uint32_t heartbeat_id(std::uint8_t n) { return 0x700u + n; }

enum class Service : std::uint8_t { kNmt, kSync, kEmcy, kTpdo, kRpdo, kSdoTx, kSdoRx, kHeartbeat, kOther };
struct CobId {
  Service service = Service::kOther;
  std::uint8_t node = 0;
  int pdo = 0;  // 1..4 for PDOs
};
CobId classify(std::uint32_t can_id);

// ---- Object dictionary indices used ----
namespace object {
inline constexpr std::uint16_t kDeviceType = 0x1000;
inline constexpr std::uint16_t kErrorRegister = 0x1001;
inline constexpr std::uint16_t kSyncCobId = 0x1005;
inline constexpr std::uint16_t kSyncPeriod = 0x1006;
inline constexpr std::uint16_t kHeartbeatConsumer = 0x1016;
inline constexpr std::uint16_t kHeartbeatProducer = 0x1017;
inline constexpr std::uint16_t kIdentity = 0x1018;
inline constexpr std::uint16_t kSyncCounterOverflow = 0x1019;
inline constexpr std::uint16_t kRpdoCommunication = 0x1400;  // + pdo - 1
inline constexpr std::uint16_t kRpdoMapping = 0x1600;
inline constexpr std::uint16_t kTpdoCommunication = 0x1800;
inline constexpr std::uint16_t kTpdoMapping = 0x1A00;
inline constexpr std::uint16_t kControlword = 0x6040;
inline constexpr std::uint16_t kStatusword = 0x6041;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActual = 0x6064;
inline constexpr std::uint16_t kVelocityActual = 0x606C;
inline constexpr std::uint16_t kTargetTorque = 0x6071;
inline constexpr std::uint16_t kRatedTorque = 0x6076;
inline constexpr std::uint16_t kTorqueActual = 0x6077;
inline constexpr std::uint16_t kTargetVelocity = 0x60FF;
inline constexpr std::uint16_t kSupportedDriveModes = 0x6502;
}  // namespace object

// PDO communication parameter sub-indices.
inline constexpr std::uint8_t kPdoCobIdSub = 1;
inline constexpr std::uint8_t kPdoTransmissionTypeSub = 2;
inline constexpr std::uint8_t kPdoSyncStartSub = 6;
inline constexpr std::uint32_t kPdoInvalidBit = 0x80000000u;  // in the COB-ID entry: PDO disabled
// A PDO mapping entry: index << 16 | sub << 8 | bits.
constexpr std::uint32_t mapping_entry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}

inline constexpr std::uint32_t kDeviceTypeDrive = 0x00020192;  // CiA 402 (0x0192), servo drive

// ---- NMT ----
enum class NmtCommand : std::uint8_t {
  kStart = 0x01, kStop = 0x02, kEnterPreOperational = 0x80, kResetNode = 0x81, kResetCommunication = 0x82,
};
// The state a node reports in its heartbeat.
enum class NmtState : std::uint8_t { kBootUp = 0x00, kStopped = 0x04, kOperational = 0x05, kPreOperational = 0x7F };

CanFrame encode_nmt(NmtCommand cs, std::uint8_t node);  // node 0: all nodes
bool decode_nmt(const CanFrame& f, NmtCommand& cs, std::uint8_t& node);

// ---- SYNC (with the optional 1-byte counter of 0x1019) ----
CanFrame encode_sync(std::uint8_t counter);  // counter 0: no counter byte
bool decode_sync(const CanFrame& f, std::uint8_t& counter);

// ---- Heartbeat / boot-up ----
CanFrame encode_heartbeat(std::uint8_t node, NmtState state);
bool decode_heartbeat(const CanFrame& f, std::uint8_t& node, NmtState& state);

// ---- EMCY ----
struct Emergency {
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> manufacturer{};
};
CanFrame encode_emcy(std::uint8_t node, const Emergency& e);
bool decode_emcy(const CanFrame& f, std::uint8_t& node, Emergency& e);
namespace emcy {
inline constexpr std::uint16_t kNoError = 0x0000;          // error reset
inline constexpr std::uint16_t kGeneric = 0x1000;
inline constexpr std::uint16_t kCurrent = 0x2300;          // current, device output side
inline constexpr std::uint16_t kPositionEncoder = 0x7305;  // incremental sensor 1 fault
inline constexpr std::uint16_t kCommunication = 0x8100;
inline constexpr std::uint16_t kHeartbeatError = 0x8130;   // life guard / heartbeat error
}  // namespace emcy

// ---- SDO, expedited transfers ----
namespace sdo {
inline constexpr std::uint8_t kDownload1 = 0x2F, kDownload2 = 0x2B, kDownload3 = 0x27, kDownload4 = 0x23;
inline constexpr std::uint8_t kDownloadReply = 0x60;
inline constexpr std::uint8_t kUploadRequest = 0x40;
inline constexpr std::uint8_t kUpload1 = 0x4F, kUpload2 = 0x4B, kUpload3 = 0x47, kUpload4 = 0x43;
inline constexpr std::uint8_t kAbort = 0x80;

inline constexpr std::uint32_t kAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kAbortUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kAbortWriteOnly = 0x06010001;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kAbortNotMappable = 0x06040041;
inline constexpr std::uint32_t kAbortMappingTooLong = 0x06040042;
inline constexpr std::uint32_t kAbortLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kAbortValueRange = 0x06090030;
inline constexpr std::uint32_t kAbortValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kAbortValueTooLow = 0x06090032;
inline constexpr std::uint32_t kAbortGeneral = 0x08000000;
inline constexpr std::uint32_t kAbortCannotStore = 0x08000020;  // data cannot be transferred or stored to the application
inline constexpr std::uint32_t kAbortLocalControl = 0x08000021;
inline constexpr std::uint32_t kAbortDeviceState = 0x08000022;
}  // namespace sdo

enum class SdoKind : std::uint8_t { kDownloadRequest, kDownloadReply, kUploadRequest, kUploadReply, kAbort, kUnknown };
struct SdoMessage {
  SdoKind kind = SdoKind::kUnknown;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t size = 0;      // 1..4 data bytes (download request, upload reply)
  std::uint32_t value = 0;    // data (little endian, zero-extended) or abort code
  std::uint8_t command = 0;   // the raw command specifier byte
};
// Client -> server (COB-ID 0x600 + n).
CanFrame encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size);
CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
// Server -> client (COB-ID 0x580 + n).
CanFrame encode_sdo_download_reply(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
CanFrame encode_sdo_upload_reply(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                 std::uint8_t size);
// Either direction: `to_server` picks the COB-ID (0x600 + n if true, else 0x580 + n).
CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, bool to_server);
// Decodes an 8-byte SDO payload (either direction); kUnknown on a command it does not know.
SdoMessage decode_sdo(const CanFrame& f);

// ---- CiA 402 power state machine ----
enum class DriveState : std::uint8_t {
  kNotReadyToSwitchOn, kSwitchOnDisabled, kReadyToSwitchOn, kSwitchedOn, kOperationEnabled,
  kQuickStopActive, kFaultReactionActive, kFault,
};
DriveState decode_statusword(std::uint16_t statusword);
std::uint16_t statusword_for(DriveState s);  // the canonical statusword of a state (bits 0-6)
const char* to_string(DriveState s);
namespace controlword {
inline constexpr std::uint16_t kShutdown = 0x06;
inline constexpr std::uint16_t kSwitchOn = 0x07;
inline constexpr std::uint16_t kEnableOperation = 0x0F;
inline constexpr std::uint16_t kDisableVoltage = 0x00;
inline constexpr std::uint16_t kQuickStop = 0x02;
inline constexpr std::uint16_t kFaultReset = 0x80;
}  // namespace controlword
// The walk to Operation enabled, one CiA 402 transition per controlword: the controlword to write
// next to a drive whose statusword is `statusword`, given the controlword last written to it.
//   Switch on disabled → shutdown (transition 2); Ready to switch on → switch on (3);
//   Switched on → enable operation (4); Quick stop active → disable voltage (12, to Switch on
//   disabled: the way back by enable operation, 16, exists only with quick stop option codes 5..8);
//   Fault → fault reset (15). A fault reset acts on the rising edge of bit 7, so if the last
//   controlword had bit 7 set already (a reset that did not take), disable voltage first: bit 7
//   low, and a drive in Fault takes no other command.
// kNoControlword where there is nothing to write: Operation enabled (the walk is over), and Not
// ready to switch on and Fault reaction active, which the drive leaves by itself (1 and 14).
inline constexpr std::uint16_t kNoControlword = 0xFFFF;
std::uint16_t next_controlword(std::uint16_t statusword, std::uint16_t last_controlword);
namespace statusword_bit {
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kInternalLimit = 1u << 11;
}  // namespace statusword_bit
enum class OperationMode : std::int8_t { kNone = 0, kProfilePosition = 1, kProfileVelocity = 3, kCsp = 8, kCsv = 9, kCst = 10 };

// ---- Little-endian packing of PDO payloads ----
void put_u16(std::uint8_t* p, std::uint16_t v);
void put_u32(std::uint8_t* p, std::uint32_t v);
std::uint16_t get_u16(const std::uint8_t* p);
std::uint32_t get_u32(const std::uint8_t* p);
inline void put_i16(std::uint8_t* p, std::int16_t v) { put_u16(p, static_cast<std::uint16_t>(v)); }
inline void put_i32(std::uint8_t* p, std::int32_t v) { put_u32(p, static_cast<std::uint32_t>(v)); }
inline std::int16_t get_i16(const std::uint8_t* p) { return static_cast<std::int16_t>(get_u16(p)); }
inline std::int32_t get_i32(const std::uint8_t* p) { return static_cast<std::int32_t>(get_u32(p)); }

}  // namespace ff::hal::canopen
