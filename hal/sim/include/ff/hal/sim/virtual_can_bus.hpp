#pragma once
// An in-process CAN bus with N endpoints, each a hal::CanPort, and a timing model.
//
// Time is the bus's own (simulated) time; it only moves forward, through advance_to() and
// deliver_all(). A frame an endpoint sends at bus time t is pending from t. Whenever the bus is
// idle, the pending frames that are ready arbitrate: the lowest arbitration field wins, as on the
// wire (ISO 11898-1 bitwise arbitration: lower identifier first; for the same base identifier a
// standard data frame beats a standard remote frame, which beats an extended frame; a classic
// frame beats an FD frame with the same identifier). Ties (the same identifier from two
// endpoints, an error on a real bus) go to the frame queued first, then to the lower endpoint
// index. The winner occupies the bus for canopen::frame_duration_ns() under the configured
// BusTiming; a frame on the bus is never preempted. At its end it is delivered, stamped with the
// end time, into the receive queue of every other endpoint whose filters accept it (the sender
// does not receive its own frames, as SocketCAN's default; set_receive_own() changes that).
//
// Frame jitter (config jitter_ns > 0): a frame handed to send() at bus time t becomes ready, and
// so pending, at t + d, with d drawn uniform in [0, jitter_ns] ns (whole nanoseconds) from the
// bus's own generator (random.hpp, seeded with jitter_seed): the sending node's software latency
// between deciding to send and its controller having the frame. An endpoint's pending frames are
// kept in ready order (a frame with the shorter delay may overtake one sent before it; frames
// ready at the same instant stay in send order), and arbitration is as above among the frames
// ready. With jitter_ns = 0 nothing is drawn and every frame is ready when it is sent.
//
// A frame whose arbitration would start exactly at the target time of advance_to(t) waits for the
// next call, so frames sent at that same instant (after the call) still take part in it.
//
// Single-threaded and deterministic: the same calls give the same timeline. Queues are allocated
// when an endpoint is added; send/receive/advance do not allocate (the trace, when enabled, grows
// a vector: reserve_trace() avoids that).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/can_timing.hpp"
#include "ff/hal/sim/random.hpp"

namespace ff::hal::sim {

struct VirtualCanBusConfig {
  canopen::BusTiming timing{};         // bit rates and stuffing model
  std::size_t tx_queue_depth = 32;     // frames an endpoint may have pending; send() beyond: kBusError
  std::size_t rx_queue_depth = 256;    // received frames an endpoint holds; beyond: dropped, counted
  // false: all pending frames of an endpoint compete (a controller with priority-sorted transmit
  // buffers); true: only the oldest pending frame of each endpoint competes (a FIFO, like a
  // SocketCAN socket's queue).
  bool fifo_per_endpoint = false;
  bool trace = false;                  // keep a trace of every frame
  std::uint64_t jitter_ns = 0;         // a sent frame is ready up to this much later (see above)
  std::uint64_t jitter_seed = 0;       // seeds the bus's jitter generator
};

// One frame's passage over the bus.
struct BusTraceEntry {
  std::uint64_t queued_ns = 0;  // when the frame became ready: send() time (plus its jitter)
  std::uint64_t start_ns = 0;   // start of frame (won arbitration)
  std::uint64_t end_ns = 0;     // end of the inter-frame space: delivery time
  std::uint32_t id = 0;         // identifier with CanFrame flags
  std::uint8_t len = 0;
  std::uint8_t flags = 0;
  std::uint16_t sender = 0;     // endpoint index
};

// Sees every frame at the end of its transmission (for a bus-wide candump, a load meter, ...).
class BusMonitor {
 public:
  virtual ~BusMonitor() = default;
  // `frame.stamp_ns` is the end time.
  virtual void on_frame(const CanFrame& frame, const BusTraceEntry& entry) = 0;
};

class VirtualCanBus {
 public:
  class Endpoint final : public CanPort {
   public:
    Status send(const CanFrame& frame) override;
    bool receive(CanFrame& out) override;
    [[nodiscard]] BusState state() const override { return state_; }
    [[nodiscard]] const CanCounters& counters() const override { return counters_; }

    [[nodiscard]] const std::string& name() const { return name_; }
    [[nodiscard]] std::size_t index() const { return index_; }
    // Receive filters (SocketCAN semantics); an empty list receives everything. At most
    // kMaxFilters; returns false (and keeps the old list) beyond.
    bool set_filters(std::span<const CanFilter> filters);
    void set_receive_own(bool on) { receive_own_ = on; }
    // Fault injection: a port in kBusOff refuses to send (kBusError); other states only report.
    void set_state(BusState s) { state_ = s; }
    // Fault injection: while on, every send() times out (counted in counters().tx_timeouts, refused
    // with kBusError, never on the wire), as a controller whose frames are never acknowledged.
    void set_tx_timeout(bool on) { tx_timeout_ = on; }
    [[nodiscard]] std::size_t pending_tx() const { return tx_.size(); }
    // True if the filters accept this identifier.
    [[nodiscard]] bool accepts(std::uint32_t id) const;

    static constexpr std::size_t kMaxFilters = 512;  // as CAN_RAW

    Endpoint(VirtualCanBus& bus, std::size_t index, std::string name);

   private:
    friend class VirtualCanBus;
    struct Pending {
      CanFrame frame;
      std::uint64_t key;  // arbitration key, lower wins
      std::uint64_t seq;  // bus-wide queue order
    };
    bool push_rx(const CanFrame& f);

    VirtualCanBus& bus_;
    std::size_t index_;
    std::string name_;
    std::vector<Pending> tx_;      // capacity tx_queue_depth, kept in queue order
    std::vector<CanFrame> rx_;     // ring of rx_queue_depth
    std::size_t rx_head_ = 0;
    std::size_t rx_count_ = 0;
    std::vector<CanFilter> filters_;
    bool receive_own_ = false;
    BusState state_ = BusState::kErrorActive;
    bool tx_timeout_ = false;
    CanCounters counters_{};
  };

  explicit VirtualCanBus(const VirtualCanBusConfig& config = {});
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;
  ~VirtualCanBus();

  // A new endpoint (an empty name becomes "epN"). References stay valid for the bus's lifetime.
  Endpoint& add_endpoint(std::string name = {});
  // The endpoint with this name, added if there is none.
  Endpoint& endpoint(std::string_view name);
  Endpoint& endpoint(std::size_t index) { return *endpoints_[index]; }
  [[nodiscard]] Endpoint* find(std::string_view name);
  [[nodiscard]] std::size_t endpoint_count() const { return endpoints_.size(); }

  // Runs the bus up to t_ns (frames whose transmission ends at or before t_ns are delivered) and
  // sets the bus time to t_ns. A t_ns in the past is treated as now.
  void advance_to(std::uint64_t t_ns);
  // Runs the bus until no frame is pending or on the wire; the bus time becomes the end of the
  // last frame (or stays if there was none). Returns the new bus time.
  std::uint64_t deliver_all();
  // The lockstep helper: same as deliver_all().
  std::uint64_t run_until_idle() { return deliver_all(); }

  [[nodiscard]] std::uint64_t now_ns() const { return now_ns_; }
  [[nodiscard]] bool idle() const;  // nothing pending, nothing on the wire
  // When the frame on the wire ends, or, if the bus is idle, the earliest a pending frame could
  // start; UINT64_MAX if there is nothing to do.
  [[nodiscard]] std::uint64_t next_event_ns() const;

  [[nodiscard]] const VirtualCanBusConfig& config() const { return config_; }
  [[nodiscard]] std::uint64_t busy_ns() const { return busy_ns_; }      // wire time used so far
  [[nodiscard]] std::uint64_t frames() const { return frames_; }        // frames transmitted

  void set_trace(bool on) { config_.trace = on; }
  void reserve_trace(std::size_t n) { trace_.reserve(n); }
  [[nodiscard]] const std::vector<BusTraceEntry>& trace() const { return trace_; }
  void clear_trace() { trace_.clear(); }
  void set_monitor(BusMonitor* monitor) { monitor_ = monitor; }

  // The arbitration key of a frame: the wire order of its arbitration field (lower wins).
  static std::uint64_t arbitration_key(const CanFrame& f);

 private:
  struct OnWire {
    CanFrame frame;
    std::uint64_t queued_ns = 0;
    std::uint64_t start_ns = 0;
    std::uint64_t end_ns = 0;
    std::size_t sender = 0;
  };
  // Starts the next frame if one can start before `limit` (or at it, when inclusive).
  bool start_next(std::uint64_t limit, bool inclusive);
  void finish_current();
  [[nodiscard]] std::uint64_t earliest_ready() const;

  VirtualCanBusConfig config_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  std::uint64_t now_ns_ = 0;
  std::uint64_t bus_free_ns_ = 0;  // the end of the last frame
  bool busy_ = false;
  OnWire wire_{};
  std::uint64_t seq_ = 0;
  std::size_t pending_ = 0;        // frames queued on every endpoint together (send() to start_next())
  // earliest_ready()'s value, kept until a frame leaves a queue (send() can only lower it).
  mutable std::uint64_t earliest_ = UINT64_MAX;
  mutable bool earliest_dirty_ = false;
  std::uint64_t busy_ns_ = 0;
  std::uint64_t frames_ = 0;
  std::vector<BusTraceEntry> trace_;
  BusMonitor* monitor_ = nullptr;
  Xoshiro256 jitter_rng_;  // draws the frames' jitter; untouched while jitter_ns is 0
};

}  // namespace ff::hal::sim
