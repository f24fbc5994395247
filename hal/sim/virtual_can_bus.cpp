#include "ff/hal/sim/virtual_can_bus.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace ff::hal::sim {

// ---------------------------------------------------------------------------------------------
// Endpoint

VirtualCanBus::Endpoint::Endpoint(VirtualCanBus& bus, std::size_t index, std::string name)
    : bus_(bus), index_(index), name_(std::move(name)) {
  tx_.reserve(bus.config_.tx_queue_depth);
  rx_.resize(bus.config_.rx_queue_depth == 0 ? 1 : bus.config_.rx_queue_depth);
}

Status VirtualCanBus::Endpoint::send(const CanFrame& frame) {
  const bool valid = !frame.is_error() && frame.len <= (frame.is_fd() ? 64 : 8);
  if (!valid || state_ == BusState::kBusOff) return Status::kBusError;
  if (tx_timeout_) {
    ++counters_.tx_timeouts;  // the controller gave up on the frame: it never reaches the wire
    return Status::kBusError;
  }
  if (tx_.size() >= bus_.config_.tx_queue_depth) {
    ++counters_.tx_would_block;
    return Status::kBusError;
  }
  Pending p{frame, arbitration_key(frame), bus_.seq_++};
  p.frame.stamp_ns = bus_.now_ns_;
  ++bus_.pending_;
  if (bus_.config_.jitter_ns == 0) {
    tx_.push_back(p);
    bus_.earliest_ = std::min(bus_.earliest_, p.frame.stamp_ns);  // exact unless dirty
    return Status::kOk;
  }
  // Ready after the jitter; the queue stays in ready order (within capacity: no allocation).
  p.frame.stamp_ns += bus_.jitter_rng_.uniform_to(bus_.config_.jitter_ns);
  const auto later = std::upper_bound(tx_.begin(), tx_.end(), p.frame.stamp_ns,
                                      [](std::uint64_t t, const Pending& q) { return t < q.frame.stamp_ns; });
  tx_.insert(later, p);
  bus_.earliest_ = std::min(bus_.earliest_, p.frame.stamp_ns);
  return Status::kOk;
}

bool VirtualCanBus::Endpoint::receive(CanFrame& out) {
  if (rx_count_ == 0) return false;
  out = rx_[rx_head_];
  if (++rx_head_ == rx_.size()) rx_head_ = 0;  // a ring: no division per frame
  --rx_count_;
  return true;
}

bool VirtualCanBus::Endpoint::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxFilters) return false;
  filters_.assign(filters.begin(), filters.end());
  return true;
}

bool VirtualCanBus::Endpoint::accepts(std::uint32_t id) const {
  if (filters_.empty()) return true;
  return std::any_of(filters_.begin(), filters_.end(), [id](const CanFilter& f) { return f.matches(id); });
}

bool VirtualCanBus::Endpoint::push_rx(const CanFrame& f) {
  if (rx_count_ == rx_.size()) {
    ++counters_.rx_overflows;
    return false;
  }
  std::size_t tail = rx_head_ + rx_count_;
  if (tail >= rx_.size()) tail -= rx_.size();
  rx_[tail] = f;
  ++rx_count_;
  ++counters_.rx_frames;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Bus

VirtualCanBus::VirtualCanBus(const VirtualCanBusConfig& config)
    : config_(config), jitter_rng_(config.jitter_seed) {}
VirtualCanBus::~VirtualCanBus() = default;

VirtualCanBus::Endpoint& VirtualCanBus::add_endpoint(std::string name) {
  const std::size_t index = endpoints_.size();
  if (name.empty()) name = "ep" + std::to_string(index);
  endpoints_.push_back(std::make_unique<Endpoint>(*this, index, std::move(name)));
  return *endpoints_.back();
}

VirtualCanBus::Endpoint* VirtualCanBus::find(std::string_view name) {
  for (auto& e : endpoints_)
    if (e->name_ == name) return e.get();
  return nullptr;
}

VirtualCanBus::Endpoint& VirtualCanBus::endpoint(std::string_view name) {
  if (Endpoint* e = find(name)) return *e;
  return add_endpoint(std::string(name));
}

std::uint64_t VirtualCanBus::arbitration_key(const CanFrame& f) {
  const bool ext = (f.id & CanFrame::kExtendedFlag) != 0;
  const bool fd = f.is_fd();
  const std::uint64_t rtr = (!fd && (f.id & CanFrame::kRemoteFlag) != 0) ? 1u : 0u;  // FD: RRS = 0
  const std::uint64_t base = ext ? ((f.id & CanFrame::kExtendedMask) >> 18) & 0x7FFu : f.id & CanFrame::kStandardMask;
  const std::uint64_t bit12 = ext ? 1u : rtr;  // SRR is recessive
  const std::uint64_t ide = ext ? 1u : 0u;
  const std::uint64_t low18 = ext ? (f.id & 0x3FFFFu) : 0u;
  const std::uint64_t rtr_ext = ext ? rtr : 0u;
  const std::uint64_t fdf = fd ? 1u : 0u;  // FDF recessive vs r0/r1 dominant
  return base << 22 | bit12 << 21 | ide << 20 | low18 << 2 | rtr_ext << 1 | fdf;
}

std::uint64_t VirtualCanBus::earliest_ready() const {
  if (!earliest_dirty_) return earliest_;
  std::uint64_t t = std::numeric_limits<std::uint64_t>::max();
  if (pending_ != 0)
    for (const auto& e : endpoints_)
      if (!e->tx_.empty()) t = std::min(t, e->tx_.front().frame.stamp_ns);  // queue order = time order
  earliest_ = t;
  earliest_dirty_ = false;
  return t;
}

bool VirtualCanBus::idle() const { return !busy_ && pending_ == 0; }

std::uint64_t VirtualCanBus::next_event_ns() const {
  if (busy_) return wire_.end_ns;
  const std::uint64_t ready = earliest_ready();
  if (ready == std::numeric_limits<std::uint64_t>::max()) return ready;
  return std::max(ready, bus_free_ns_);
}

bool VirtualCanBus::start_next(std::uint64_t limit, bool inclusive) {
  const std::uint64_t ready = earliest_ready();
  if (ready == std::numeric_limits<std::uint64_t>::max()) return false;
  const std::uint64_t start = std::max(ready, bus_free_ns_);
  if (inclusive ? start > limit : start >= limit) return false;

  // Arbitration among the frames ready at `start`.
  Endpoint* winner = nullptr;
  std::size_t winner_pos = 0;
  for (auto& e : endpoints_) {
    const std::size_t n = config_.fifo_per_endpoint ? std::min<std::size_t>(1, e->tx_.size()) : e->tx_.size();
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = e->tx_[i];
      if (p.frame.stamp_ns > start) break;  // queue order = time order
      if (winner == nullptr) {
        winner = e.get();
        winner_pos = i;
        continue;
      }
      const auto& w = winner->tx_[winner_pos];
      if (p.key < w.key || (p.key == w.key && p.seq < w.seq)) {
        winner = e.get();
        winner_pos = i;
      }
    }
  }
  // Every other endpoint with a ready frame lost this arbitration round.
  for (auto& e : endpoints_) {
    if (e.get() == winner || e->tx_.empty() || e->tx_.front().frame.stamp_ns > start) continue;
    ++e->counters_.lost_arbitration;
  }

  wire_.frame = winner->tx_[winner_pos].frame;
  wire_.queued_ns = wire_.frame.stamp_ns;
  wire_.sender = winner->index_;
  wire_.start_ns = start;
  wire_.end_ns = start + canopen::frame_duration_ns(wire_.frame, config_.timing);
  winner->tx_.erase(winner->tx_.begin() + static_cast<std::ptrdiff_t>(winner_pos));
  --pending_;
  earliest_dirty_ = true;
  busy_ = true;
  return true;
}

void VirtualCanBus::finish_current() {
  busy_ = false;
  bus_free_ns_ = wire_.end_ns;
  busy_ns_ += wire_.end_ns - wire_.start_ns;
  ++frames_;
  CanFrame f = wire_.frame;
  f.stamp_ns = wire_.end_ns;
  Endpoint& sender = *endpoints_[wire_.sender];
  ++sender.counters_.tx_frames;
  for (auto& e : endpoints_) {
    if (e.get() == &sender && !e->receive_own_) continue;
    if (!e->accepts(f.id)) continue;
    e->push_rx(f);
  }
  BusTraceEntry entry{wire_.queued_ns, wire_.start_ns, wire_.end_ns, f.id, f.len, f.flags,
                      static_cast<std::uint16_t>(wire_.sender)};
  if (config_.trace) trace_.push_back(entry);
  if (monitor_ != nullptr) monitor_->on_frame(f, entry);
}

void VirtualCanBus::advance_to(std::uint64_t t_ns) {
  if (t_ns < now_ns_) t_ns = now_ns_;
  for (;;) {
    if (busy_) {
      if (wire_.end_ns > t_ns) break;
      finish_current();
      continue;
    }
    if (!start_next(t_ns, false)) break;
  }
  now_ns_ = t_ns;
}

std::uint64_t VirtualCanBus::deliver_all() {
  for (;;) {
    if (busy_) {
      finish_current();
      continue;
    }
    if (!start_next(std::numeric_limits<std::uint64_t>::max(), true)) break;
  }
  now_ns_ = std::max(now_ns_, bus_free_ns_);
  return now_ns_;
}

}  // namespace ff::hal::sim
