#pragma once
// The CiA 301 slave side shared by every emulated node (the joint drives and the navigation
// sensor): NMT slave, boot-up, heartbeat producer, expedited SDO server and EMCY producer, on one
// hal::CanPort endpoint. The object dictionary beyond the communication objects every node has
// (0x1000, 0x1001, 0x1017, 0x1018) belongs to the derived node, through od_read()/od_write().
//
// Host code: it may allocate at construction, the per-frame work does not allocate.
//
// Time: the node has no clock of its own. boot(), process_rx() and tick() are given the caller's
// time in ns (the simulated time in a lockstep run, the wall clock in a real-time run).
#include <cstdint>

#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::sim {

struct NodeIdentity {  // 0x1018
  std::uint32_t vendor_id = 0x00000F1F;  // not a registered CiA vendor-id: an emulator
  std::uint32_t product_code = 0;
  std::uint32_t revision = 0x00010000;
  std::uint32_t serial = 0;
};

struct SlaveCounters {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_ignored = 0;   // not addressed to this node, or received before boot()
  std::uint64_t tx_refused = 0;       // CanPort::send() did not return kOk
  std::uint64_t syncs = 0;
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;       // aborts this server sent
  std::uint64_t heartbeats = 0;
  std::uint64_t emcys = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t rpdo_errors = 0;      // too short for the mapping, or a value the object refused
  std::uint64_t tpdos = 0;
};

class CanopenSlave {
 public:
  // 0x1000 holds `device_type`. The node stays silent (and discards what it receives) until boot().
  CanopenSlave(hal::CanPort& port, std::uint8_t node_id, std::uint32_t device_type, const NodeIdentity& identity);
  virtual ~CanopenSlave() = default;
  CanopenSlave(const CanopenSlave&) = delete;
  CanopenSlave& operator=(const CanopenSlave&) = delete;

  // Power-on: initialisation (reset node), boot-up message 0x700+n [0x00], pre-operational.
  void boot(std::uint64_t now_ns);
  // Takes frames from the port in order and handles them (NMT, SYNC, SDO, the node's RPDOs) up to
  // and including the first SYNC; returns true if it stopped at a SYNC (false: the port is empty).
  // A runner calls it again after handling that SYNC, so that a backlog of several SYNCs is
  // processed one SYNC at a time. Before boot() every frame is discarded and false is returned.
  bool process_rx(std::uint64_t now_ns);
  // Heartbeat producer: sends 0x700+n [state] when the period of 0x1017 has elapsed (0 = off);
  // also completes time-driven transitions of the derived node (on_tick()).
  void tick(std::uint64_t now_ns);

  [[nodiscard]] std::uint8_t node_id() const { return node_id_; }
  [[nodiscard]] bool booted() const { return booted_; }
  [[nodiscard]] hal::canopen::NmtState nmt_state() const { return nmt_; }
  [[nodiscard]] bool operational() const { return booted_ && nmt_ == hal::canopen::NmtState::kOperational; }
  // Counter of the last SYNC (0 if the SYNC had no counter byte).
  [[nodiscard]] std::uint8_t sync_counter() const { return sync_counter_; }
  [[nodiscard]] std::uint16_t heartbeat_period_ms() const { return heartbeat_ms_; }
  [[nodiscard]] std::uint8_t error_register() const { return error_register_; }
  [[nodiscard]] const SlaveCounters& counters() const { return counters_; }

 protected:
  // ---- object dictionary hooks (index/sub beyond 0x1000, 0x1001, 0x1017, 0x1018) ----
  // Return 0 or an SDO abort code. Reads give the raw little-endian value and its size (1, 2, 4).
  virtual std::uint32_t od_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size);
  // `size_indicated` false: the client sent an expedited download without a size; `value` then
  // holds 4 bytes and the object takes its own size from them.
  virtual std::uint32_t od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                 bool size_indicated);
  // ---- events ----
  // A frame that is not NMT, SYNC or this node's SDO request (the derived node's RPDOs).
  virtual void on_frame(const hal::CanFrame& /*frame*/) {}
  virtual void on_sync(std::uint8_t /*counter*/) {}
  virtual void on_nmt_state(hal::canopen::NmtState /*from*/, hal::canopen::NmtState /*to*/) {}
  // Reset communication: restore the derived node's communication objects (0x1400..0x1BFF).
  virtual void on_reset_communication() {}
  // Reset node / power-on: restore the application objects (0x2000..) as well.
  virtual void on_reset_application() {}
  virtual void on_tick(std::uint64_t /*now_ns*/) {}

  // Sends, counting refusals; never blocks.
  void send(const hal::CanFrame& frame);
  // A PDO: sent as a CAN FD frame with bit-rate switch when the node's PDOs are on FD
  // (set_fd_pdos), else as given. NMT, SDO, heartbeat and EMCY stay classic frames.
  void send_pdo(hal::CanFrame frame);
  void set_fd_pdos(bool on) { fd_pdos_ = on; }
  // EMCY 0x80+n [code, error register, manufacturer bytes], in pre-operational and operational.
  void send_emcy(std::uint16_t code, std::uint8_t error_register);
  void set_error_register(std::uint8_t reg) { error_register_ = reg; }
  [[nodiscard]] std::uint64_t now_ns() const { return now_ns_; }
  SlaveCounters& mutable_counters() { return counters_; }

 private:
  void handle_nmt(const hal::CanFrame& f);
  void handle_sdo(const hal::CanFrame& f);
  void set_nmt(hal::canopen::NmtState s);
  void reset_communication();
  std::uint32_t base_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size);
  std::uint32_t base_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                           bool size_indicated);

  hal::CanPort& port_;
  const std::uint8_t node_id_;
  const std::uint32_t device_type_;
  const NodeIdentity identity_;
  bool booted_ = false;
  bool fd_pdos_ = false;
  hal::canopen::NmtState nmt_ = hal::canopen::NmtState::kBootUp;
  std::uint8_t error_register_ = 0;
  std::uint16_t heartbeat_ms_ = 0;
  std::uint64_t next_heartbeat_ns_ = 0;
  std::uint64_t now_ns_ = 0;
  std::uint8_t sync_counter_ = 0;
  SlaveCounters counters_;
};

// Helpers for the derived nodes' object dictionaries.
namespace od {
// The value of a download, cut to `object_size` bytes, or the abort code of a size mismatch.
std::uint32_t check_size(std::uint8_t object_size, std::uint8_t size, bool size_indicated);
inline std::uint32_t mask(std::uint32_t value, std::uint8_t size) {
  return size >= 4 ? value : (value & ((1u << (8u * size)) - 1u));
}
}  // namespace od

}  // namespace ff::sim
