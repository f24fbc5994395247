#pragma once
// A queue pair standing in for a CAN endpoint: the test pushes the frames a node receives into
// `rx` and finds what the node sent in `tx`.
#include <deque>
#include <vector>

#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/sim/drives/cia402_drive.hpp"

namespace ff::sim::test {

class LoopbackPort final : public hal::CanPort {
 public:
  hal::Status send(const hal::CanFrame& f) override {
    tx.push_back(f);
    ++counters_.tx_frames;
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame& out) override {
    if (rx.empty()) return false;
    out = rx.front();
    rx.pop_front();
    ++counters_.rx_frames;
    return true;
  }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }

  std::vector<hal::CanFrame> take() {
    std::vector<hal::CanFrame> out;
    out.swap(tx);
    return out;
  }

  std::deque<hal::CanFrame> rx;
  std::vector<hal::CanFrame> tx;

 private:
  hal::CanCounters counters_;
};

// Frames of `frames` with COB-ID `id`.
inline std::vector<hal::CanFrame> with_id(const std::vector<hal::CanFrame>& frames, std::uint32_t id) {
  std::vector<hal::CanFrame> out;
  for (const hal::CanFrame& f : frames)
    if (f.can_id() == id) out.push_back(f);
  return out;
}

inline std::vector<std::uint8_t> bytes(const hal::CanFrame& f) { return {f.data.begin(), f.data.begin() + f.len}; }

// A master-side SDO exchange with one node on its own loopback port: 0 or the abort code.
// Non-SDO frames the node sends meanwhile stay in port.tx.
class SdoClient {
 public:
  SdoClient(LoopbackPort& port, CanopenSlave& node) : port_(port), node_(node) {}

  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    hal::canopen::SdoMessage m;
    if (!exchange(hal::canopen::encode_sdo_download(node_.node_id(), index, sub, value, size), m)) return 0xFFFFFFFFu;
    if (m.kind == hal::canopen::SdoKind::kAbort) return m.value;
    return m.kind == hal::canopen::SdoKind::kDownloadReply && m.index == index && m.sub == sub ? 0u : 0xFFFFFFFEu;
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value) {
    hal::canopen::SdoMessage m;
    if (!exchange(hal::canopen::encode_sdo_upload_request(node_.node_id(), index, sub), m)) return 0xFFFFFFFFu;
    if (m.kind == hal::canopen::SdoKind::kAbort) return m.value;
    value = m.value;
    return m.kind == hal::canopen::SdoKind::kUploadReply && m.index == index && m.sub == sub ? 0u : 0xFFFFFFFEu;
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub) {
    std::uint32_t v = 0xDEADBEEFu;
    const std::uint32_t code = read(index, sub, v);
    return code == 0 ? v : code;
  }
  // Sends a raw request frame and returns the reply frame (len 0 if none).
  hal::CanFrame raw(const hal::CanFrame& request, std::uint64_t now_ns = 0) {
    port_.rx.push_back(request);
    node_.process_rx(now_ns);
    hal::CanFrame reply;
    for (auto it = port_.tx.begin(); it != port_.tx.end(); ++it) {
      if (it->can_id() == hal::canopen::sdo_tx_id(node_.node_id())) {
        reply = *it;
        port_.tx.erase(it);
        break;
      }
    }
    return reply;
  }

 private:
  bool exchange(const hal::CanFrame& request, hal::canopen::SdoMessage& m) {
    const hal::CanFrame reply = raw(request);
    if (reply.len == 0) return false;
    m = hal::canopen::decode_sdo(reply);
    return true;
  }
  LoopbackPort& port_;
  CanopenSlave& node_;
};

// What freefloat's master does to a drive in pre-operational: the profile's PDO mapping by the
// CiA 301 procedure, the mode, the heartbeat. Returns the first abort code (0: all accepted).
inline std::uint32_t configure_profile(SdoClient& sdo, std::uint8_t node, int joint, bool csv) {
  namespace co = hal::canopen;
  const std::uint32_t entries_tpdo1[] = {co::kTpdo1Map[0], co::kTpdo1Map[1]};
  const std::uint32_t entries_tpdo2[] = {co::kTpdo2Map[0], co::kTpdo2Map[1]};
  std::uint32_t code = 0;
  auto w = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    if (code == 0) code = sdo.write(index, sub, value, size);
  };
  auto map_pdo = [&](std::uint16_t comm, std::uint16_t mapping, std::uint32_t cob, const std::uint32_t* e, int count,
                     std::uint8_t type, int sync_start) {
    w(comm, co::kPdoCobIdSub, cob | co::kPdoInvalidBit, 4);
    w(mapping, 0, 0, 1);
    for (int i = 0; i < count; ++i) w(mapping, static_cast<std::uint8_t>(i + 1), e[i], 4);
    w(mapping, 0, static_cast<std::uint32_t>(count), 1);
    w(comm, co::kPdoTransmissionTypeSub, type, 1);
    if (sync_start >= 0) w(comm, co::kPdoSyncStartSub, static_cast<std::uint32_t>(sync_start), 1);
    w(comm, co::kPdoCobIdSub, cob, 4);
  };
  map_pdo(co::object::kTpdoCommunication, co::object::kTpdoMapping, co::tpdo_id(1, node), entries_tpdo1, 2, 1, 0);
  map_pdo(co::object::kTpdoCommunication + 1, co::object::kTpdoMapping + 1, co::tpdo_id(2, node), entries_tpdo2, 2,
          10, co::tpdo2_counter(joint));
  const std::uint32_t rpdo1 = csv ? co::kRpdoVelocityMap[0] : co::kRpdoTorqueMap[0];
  map_pdo(co::object::kRpdoCommunication, co::object::kRpdoMapping, co::rpdo_id(1, node), &rpdo1, 1, 1, -1);
  map_pdo(co::object::kRpdoCommunication + 1, co::object::kRpdoMapping + 1, co::rpdo_id(2, node), co::kRpdo2Map, 1,
          0xFF, -1);
  w(co::object::kModesOfOperation, 0, csv ? 9u : 10u, 1);
  w(co::object::kHeartbeatProducer, 0, co::kHeartbeatPeriodMs, 2);
  return code;
}

}  // namespace ff::sim::test
