#pragma once
// The controller as a CANopen node of its own on the bus: an on-board computer on the same bus
// commands it by SDO (any command) or by RPDO (goto targets), and reads its telemetry from TPDOs,
// its heartbeat and its EMCYs. The EDS is sim/eds/freefloat_controller.eds; docs/controller-node.md
// describes the link for the on-board computer's side.
//
// The node shares the port of the controller's master (the frames addressed to it are handed over
// by CanopenMaster::set_listener) and is driven by the controller application:
//   begin_cycle(counter): heartbeat producer, and which TPDOs are due after this SYNC;
//   on_frame():           NMT, SDO requests and RPDOs are buffered (a fixed ring; overflow counted);
//   next_command():       the controller takes the buffered frames one by one; a frame that is a
//                         command yields it, and the controller hands the outcome back with
//                         command_result() (the SDO reply or abort goes out then);
//   publish(sample):      after the step, the due TPDOs and at most one EMCY.
// Pure, fixed-size, allocation-free; talks only to a hal::CanPort.
//
// Object dictionary (manufacturer objects; units on the wire):
//   0x1000      device type         UINT32 ro  0 (no standard device profile)
//   0x1001      error register      UINT8  ro  bit 0 (generic error) while a fault is reported
//   0x1017      heartbeat producer  UINT16 rw  ms, 0 off
//   0x1018      identity            record     vendor 0x00000F1F, product 0x0000C001, revision, serial
//   0x1400/1401 RPDO1/2 comm.       record     COB-ID 0x200+n / 0x300+n (ro), type 0xFF (ro)
//   0x1600/1601 RPDO1/2 mapping     const      RPDO1: 0x2001:01, 0x2001:02 (x, y)
//                                              RPDO2: 0x2001:03 (z), 0x2002:00, 0x2000:01 → goto
//   0x1800..03  TPDO1..4 comm.      record     COB-ID 0x180+n.. (rw: only the invalid bit 31; bit 30 ignored),
//                                              transmission type rw 1..240 (every n-th SYNC),
//                                              SYNC start value ro (3, 4, 5, 6)
//   0x1A00..03  TPDO1..4 mapping    const      see the TPDO table below
//   0x2000      command             record     :01 sequence UINT16 rw; :02 execute UINT8 wo (a
//                                              command id of FF_COMMANDS: writing it submits the
//                                              command with the goto arguments of 0x2001..0x2003)
//   0x2001      goto position       INT32 ×3 rw µm, Σ_I (absolute) or a displacement (relative)
//   0x2002      goto duration       UINT16 rw  10 ms units, 1..65535
//   0x2003      goto options        record rw  :01 frame (0 absolute, 1 relative), :02 keep
//                                              orientation (0/1), :03..06 orientation w, x, y, z
//                                              INT32 2^-30, :07..09 rotation axis x, y, z INT32
//                                              2^-30, :0A rotation angle INT32 µrad
//   0x2004      last bus command    record ro  :01 sequence UINT16, :02 reason UINT8 (Refusal),
//                                              :03 command id UINT8
//   0x2005      bus link counters   record ro  :01 accepted, :02 refused, :03 frames dropped (ring
//                                              full), :04 bad frames (length, unknown SDO) UINT32
//   0x2100      status              record ro  :01 safety mode UINT8, :02 gotos queued UINT8,
//                                              :03 fault mask UINT32, :04 active goto source UINT8
//                                              (0 none, 1 scenario, 2 bus, 3 ground), :05 active
//                                              goto sequence UINT32
//   0x2101      Σ_E position        INT32 ×3 ro µm, Σ_I
//   0x2102      tracking error      record ro  :01 ‖e_P‖ UINT16 10 µm, :02 ‖e_O‖ UINT16 1e-4 rad
//                                              (both saturate at 0xFFFF)
//   0x2103      Σ_E attitude        INT16 ×3 ro x, y, z of the unit quaternion with w >= 0, 2^-15
//
// TPDOs (8 bytes each, sent after compute in the cycle of their SYNC, every `transmission type`
// SYNCs from their start value: 100 Hz each by default; a TPDO keeps its phase across NMT stop and
// start, and after a reset waits for its start value again):
//   TPDO1 0x180+n  status:    mode U8, last bus command reason U8, its sequence U16, fault mask U32
//   TPDO2 0x280+n  position:  Σ_E x, y INT32 µm
//   TPDO3 0x380+n  position:  Σ_E z INT32 µm, ‖e_P‖ UINT16 10 µm, ‖e_O‖ UINT16 1e-4 rad
//   TPDO4 0x480+n  attitude:  quaternion x, y, z INT16 2^-15, gotos queued U8, active source U8
//
// Sequence numbers on the bus are 16-bit serial numbers (RFC 1982): a command's sequence must be
// 1..32767 ahead of the last one taken from the bus (any value for the first); the controller sees
// them unwrapped to 32 bits, so its replay check is the same as on the other links.
//
// NMT: boot-up message and pre-operational at boot, the heartbeat from then on (tick() during the
// master's start-up); the node starts itself (Operational) when the
// controller's master is operational, as CiA 302's self-starting NMT master. NMT commands from the
// bus to its node-id (or to all) are obeyed: start, stop (only NMT and the heartbeat), enter
// pre-operational (SDO, no PDO), reset node / reset communication (the communication objects back
// to their defaults, a boot-up message, pre-operational until the bus starts it again; the
// controller itself is not reset).
//
// A refused SDO execute is aborted with 0x06090030 (value range: malformed, not finite, out of the
// workspace, over the drive limits, unknown command), 0x08000022 (device state: wrong mode, fault
// present, not running, no drive control) or 0x08000020 (cannot be stored: queue full, replayed,
// flood); the reason itself is in 0x2004:02 and TPDO1.
//
// EMCY 0x80+n: once per fault kind that appears while the controller is degraded or in safe hold
// (error code 0xFF00 + the fault's index in FF_FAULTS, error register 0x01, manufacturer bytes:
// fault index, safety mode); when the controller is back in nominal mode, one error-reset EMCY
// (0x0000). Faults that appear once the drives are disabled are not announced: the drives are off
// on purpose, and on recover they report "not operational" until the walk back has enabled them;
// TPDO1's fault mask shows every frame's faults. At most one EMCY per cycle; the rest wait.
#include <array>
#include <cstddef>
#include <cstdint>

#include "ff/firmware/app/commands.hpp"
#include "ff/firmware/canopen/frame_listener.hpp"
#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::app {

inline constexpr std::uint32_t kNodeVendorId = 0x00000F1F;
inline constexpr std::uint32_t kNodeProductCode = 0x0000C001;
inline constexpr std::uint32_t kNodeRevision = 0x00010000;
inline constexpr int kNodeTpdos = 4;
inline constexpr std::uint8_t kNodeTpdoSyncStart[kNodeTpdos] = {3, 4, 5, 6};
inline constexpr std::uint16_t kNodeEmcyFaultBase = 0xFF00;

struct BusNodeConfig {
  std::uint8_t node_id = 0;          // 1..127; 0: the controller is not a node on the bus
  std::uint8_t bus = 0;              // which of the controller's buses carries it
  std::uint16_t heartbeat_ms = 100;  // 0x1017 after a reset
  std::uint8_t telemetry_every = 10; // every TPDO's transmission type after a reset: SYNCs, 1..240
  std::uint32_t serial = 0;          // 0x1018:04
};

// What the node publishes, from the controller after a step.
struct NodeSample {
  std::uint8_t mode = 0;           // fault::SafetyMode
  std::uint32_t faults = 0;        // the frame's fault mask
  std::uint8_t queued = 0;
  std::uint8_t active_source = 0;  // 0 none, else CommandSource + 1
  std::uint32_t active_sequence = 0;
  std::array<double, 3> ee_position{};       // m
  std::array<double, 4> ee_quaternion{1, 0, 0, 0};  // w, x, y, z
  double position_error = 0.0;     // m
  double orientation_error = 0.0;  // rad
};

struct BusNodeCounters {
  std::uint32_t accepted = 0;
  std::uint32_t refused = 0;
  std::uint32_t dropped = 0;     // frames lost because the ring was full
  std::uint32_t bad_frames = 0;  // SDO frames not 8 bytes long or of a kind the server does not take, RPDOs of a wrong length
  std::uint32_t tpdo_sent = 0;
  std::uint32_t emcy_sent = 0;
  std::uint32_t send_failures = 0;
};

// The SDO abort code a refused execute is answered with.
[[nodiscard]] std::uint32_t sdo_abort_of(Refusal r);

class BusNode final : public canopen::FrameListener {
 public:
  // Checks the configuration; false (and the node stays off) for a node-id outside 1..127, a
  // telemetry_every outside 1..240.
  bool init(const BusNodeConfig& config, hal::CanPort* port);
  [[nodiscard]] bool enabled() const { return port_ != nullptr; }
  [[nodiscard]] std::uint8_t node_id() const { return config_.node_id; }
  [[nodiscard]] hal::canopen::NmtState nmt_state() const { return nmt_; }
  [[nodiscard]] const BusNodeCounters& counters() const { return counters_; }

  // Boot-up message, pre-operational. Called once by the controller at its first start-up tick.
  void boot(std::uint64_t now_ns);
  // The controller's master is operational: start (once after each boot).
  void master_operational();
  // A frame the master does not take: NMT, and this node's SDO requests and RPDOs on its bus, are
  // kept for next_command(); the rest is ignored.
  void on_frame(const hal::CanFrame& f, int bus) override;
  // The next buffered frame that is a command (SDO write of 0x2000:02, RPDO2); every other frame
  // buffered before it is served on the way (SDO reads and writes, NMT, RPDO1). False when none is
  // left. After a true return, command_result() must follow before the next call.
  bool next_command(std::uint64_t now_ns, Command& out);
  void command_result(const CommandResult& r, const Command& c);
  // The heartbeat producer alone, for the ticks of the master's start-up (no SYNC yet).
  void tick(std::uint64_t now_ns);
  // After SYNC `counter` (1..overflow): the heartbeat if due, and which TPDOs go out at publish().
  void begin_cycle(std::uint8_t counter, std::uint64_t now_ns);
  // After the step: the TPDOs due this cycle, and at most one EMCY.
  void publish(const NodeSample& s);

  // The object dictionary, for the SDO server and the tests: 0 or the SDO abort code.
  std::uint32_t read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const;
  std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size);

 private:
  static constexpr std::size_t kRing = 16;
  struct Pending {
    bool sdo = false;  // an SDO execute is waiting for command_result()
  };
  // The published sample in its wire units (TPDOs and SDO reads of 0x2101..0x2103).
  struct Wire {
    std::array<std::int32_t, 3> position_um{};
    std::array<std::int16_t, 3> attitude{};
    std::uint16_t position_error = 0;     // 10 µm
    std::uint16_t orientation_error = 0;  // 1e-4 rad
  };
  void reset_communication();
  void serve(const hal::CanFrame& f, std::uint64_t now_ns, bool& is_command, Command& out);
  void serve_nmt(const hal::CanFrame& f, std::uint64_t now_ns);
  void serve_sdo(const hal::CanFrame& f, bool& is_command, Command& out);
  void serve_rpdo(const hal::CanFrame& f, int pdo, bool& is_command, Command& out);
  [[nodiscard]] GotoArgs goto_args() const;
  [[nodiscard]] std::uint32_t unwrap(std::uint16_t sequence) const;
  [[nodiscard]] std::uint32_t object_value(std::uint16_t index, std::uint8_t sub) const;
  void send_tpdo(int k);
  void send_emcy();
  bool send(const hal::CanFrame& f);

  BusNodeConfig config_{};
  hal::CanPort* port_ = nullptr;
  hal::canopen::NmtState nmt_ = hal::canopen::NmtState::kBootUp;
  bool booted_ = false;
  bool self_started_ = false;
  bool master_operational_ = false;

  std::array<hal::CanFrame, kRing> ring_{};
  std::size_t ring_head_ = 0, ring_size_ = 0;
  Pending pending_{};

  // Communication objects.
  std::uint16_t heartbeat_ms_ = 100;
  std::uint64_t next_heartbeat_ns_ = 0;
  bool heartbeat_changed_ = false;  // 0x1017 written: reschedule from the next tick
  std::array<bool, kNodeTpdos> tpdo_valid_{};
  std::array<std::uint8_t, kNodeTpdos> tpdo_every_{};
  std::array<std::uint16_t, kNodeTpdos> tpdo_countdown_{};  // SYNCs to the next transmission
  std::array<bool, kNodeTpdos> tpdo_started_{};             // its SYNC start value has come
  std::array<bool, kNodeTpdos> tpdo_due_{};

  // Command objects.
  std::uint16_t sequence_ = 0;                 // 0x2000:01
  std::array<std::int32_t, 3> position_um_{};  // 0x2001
  std::uint16_t duration_10ms_ = 100;          // 0x2002
  std::uint8_t frame_ = 0, keep_orientation_ = 1;
  std::array<std::int32_t, 4> orientation_{};  // 0x2003:03..06, 2^-30
  std::array<std::int32_t, 3> axis_{};         // 0x2003:07..09, 2^-30
  std::int32_t angle_urad_ = 0;                // 0x2003:0A
  std::uint32_t last_sequence32_ = 0;
  bool seen_sequence_ = false;
  std::uint16_t last_result_sequence_ = 0;     // 0x2004
  std::uint8_t last_result_reason_ = 0;
  std::uint8_t last_result_command_ = 0;

  // Published state.
  NodeSample sample_{};
  Wire wire_{};
  std::uint32_t reported_faults_ = 0;  // faults taken for an EMCY since nominal mode
  std::uint32_t announced_faults_ = 0; // of those, the ones whose EMCY went out
  std::uint32_t emcy_pending_ = 0;     // faults still to announce
  bool reset_pending_ = false;         // the error-reset EMCY is still to be sent
  BusNodeCounters counters_{};
};

}  // namespace ff::app
