#pragma once
// The simulator side of one SocketCAN (or slcan) link shared by several emulated nodes: each node
// gets a RoutedPort, whose receive queue holds the frames of the link that its filters pass (handed
// over by route(), in bus order), and whose sends go out on the link. Host code.
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::tools {

class RoutedPort final : public hal::CanPort {
 public:
  RoutedPort(hal::CanPort& bus, std::vector<hal::CanFilter> filters) : bus_(bus), filters_(std::move(filters)) {}
  hal::Status send(const hal::CanFrame& f) override {
    const hal::Status s = bus_.send(f);
    if (s == hal::Status::kOk) ++counters_.tx_frames;
    return s;
  }
  bool receive(hal::CanFrame& out) override {
    if (rx_.empty()) return false;
    out = rx_.front();
    rx_.pop_front();
    return true;
  }
  [[nodiscard]] hal::BusState state() const override { return bus_.state(); }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }
  // Queues `f` if one of the filters passes it.
  void route(const hal::CanFrame& f) {
    for (const hal::CanFilter& filter : filters_) {
      if (filter.matches(f.id)) {
        rx_.push_back(f);
        ++counters_.rx_frames;
        return;
      }
    }
  }

 private:
  hal::CanPort& bus_;
  std::vector<hal::CanFilter> filters_;
  std::deque<hal::CanFrame> rx_;
  hal::CanCounters counters_{};
};

// What a CANopen node at `node` receives: NMT, SYNC, its SDO requests and its RPDO1..4.
inline std::vector<hal::CanFilter> node_filters(std::uint8_t node) {
  namespace co = hal::canopen;
  std::vector<hal::CanFilter> f{hal::CanFilter::standard(co::kNmtId), hal::CanFilter::standard(co::kSyncId),
                                hal::CanFilter::standard(co::sdo_rx_id(node))};
  for (int pdo = 1; pdo <= 4; ++pdo) f.push_back(hal::CanFilter::standard(co::rpdo_id(pdo, node)));
  return f;
}

}  // namespace ff::tools
