#pragma once
// FaultyPort: a hal::CanPort decorator on a node's side of the bus. It wraps the node's real port
// (a virtual-bus endpoint or a SocketCAN socket) and applies, to the frames the node sends, the
// faults of the scenario that act on frames (fault_spec.hpp): dropped frames (a rate, or a burst),
// delayed frames (whole SYNC cycles), reordered frames (reverse order within a cycle), corrupted
// payloads, a babbling node (extra frames at every SYNC), and silence (node death, nav dropout).
// receive() passes through: a dead node still receives, it just never answers.
//
// Time: the owner (BusPlant) calls start(t0) with the time of frame 0 of the run (before it no
// fault is active), begin_cycle(now) at every SYNC the node handles, before the node sends its
// TPDOs, and end_cycle() after the node has sent what it sends in that poll. A fault's window is
// checked at begin_cycle(): it starts at the first SYNC at or after t0 + at and ends at the first
// SYNC at or after t0 + at + duration (duration 0: never). Frames sent between two SYNCs (SDO
// replies, heartbeats) see the faults active at the last SYNC.
//
// Per frame, in this order: silence (node death / nav dropout: swallowed) → drop (burst: the first
// `burst` frames, then the fault ends; else each frame with probability `rate`) → corrupt (with
// probability `rate`, one payload byte, chosen at random, XORed with `mask`; empty frames pass) →
// delay (held, sent at the SYNC `delay_cycles` cycles later, in order; once the fault has ended,
// frames queue behind the ones still held, so order is kept) → reorder (buffered, sent
// in reverse order at end_cycle()). Babble: at each begin_cycle(), `frames_per_cycle` data frames
// of `can_id` (8 bytes: a running count, little-endian) straight to the real port, ahead of the
// node's own frames. Random draws come from a per-fault splitmix64 stream seeded with `seed`, so a
// run is repeatable and one fault's draws do not depend on another's.
//
// Host code: the queues are allocated at construction; send(), begin_cycle() and end_cycle() do not
// allocate. A full delay queue refuses the frame (kBusError, counted in overflows()).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "ff/hal/can_port.hpp"
#include "ff/sim/faults/fault_spec.hpp"

namespace ff::sim {

// What a fault did, on the owner's clock (the times given to begin_cycle(), i.e. BusPlant::poll()).
struct FaultRecord {
  FaultSpec spec;
  bool started = false;
  bool ended = false;          // false while active (or never started)
  std::uint64_t start_ns = 0;  // the SYNC at which it started
  std::uint64_t end_ns = 0;    // the SYNC at which it ended (burst: the cycle of the last dropped frame)
  // Frames affected: dropped, swallowed (silence), corrupted, delayed, reordered (buffered in a
  // cycle with two or more frames), or sent by the babble. For the drive and navigation faults of
  // BusPlant: the drive's TPDOs sent with a stuck encoder, the nav frames sent from a NaN solution,
  // 0 for the events (drive fault, leave operation: see the EMCY / statusword).
  std::uint64_t frames = 0;
};

// splitmix64 (Steele, Lea, Flood 2014): small, fast, fully specified, so runs repeat everywhere.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed = 0) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)

 private:
  std::uint64_t state_;
};

class FaultyPort final : public hal::CanPort {
 public:
  static constexpr std::size_t kFramesPerCycle = 32;  // queue sizing: frames a node sends per cycle

  // `faults` must all act on frames or silence the node (is_frame_fault, kNodeDeath, kNavDropout)
  // and be valid (rate in [0, 1], delay_cycles >= 1, frames_per_cycle >= 1, burst >= 0, mask != 0,
  // can_id <= 0x7FF); else std::invalid_argument. `inner` must outlive the FaultyPort.
  FaultyPort(hal::CanPort& inner, std::span<const FaultSpec> faults);

  void start(std::uint64_t t0_ns);
  void begin_cycle(std::uint64_t now_ns);
  void end_cycle();

  hal::Status send(const hal::CanFrame& frame) override;
  bool receive(hal::CanFrame& out) override { return inner_.receive(out); }
  [[nodiscard]] hal::BusState state() const override { return inner_.state(); }
  [[nodiscard]] const hal::CanCounters& counters() const override { return inner_.counters(); }

  // Node death or nav dropout is active: the node sends nothing.
  [[nodiscard]] bool silent() const;
  [[nodiscard]] bool node_death_active() const;
  [[nodiscard]] std::span<const FaultRecord> records() const { return records_; }
  [[nodiscard]] std::size_t delayed_pending() const { return delay_count_; }
  [[nodiscard]] std::uint64_t overflows() const { return overflows_; }
  [[nodiscard]] std::uint64_t cycles() const { return cycle_; }

 private:
  struct State {
    SplitMix64 rng;
    bool active = false;
    int burst_left = 0;
    std::uint32_t babble_count = 0;
  };
  struct Delayed {
    hal::CanFrame frame;
    std::uint64_t release_cycle = 0;
  };
  hal::Status forward(const hal::CanFrame& frame);
  // send()'s faults in their order. silenced / dropped: an active fault swallows the frame (and
  // counts it); corrupt: each active payload fault flips bits of f at its rate.
  bool silenced();
  bool dropped();
  void corrupt(hal::CanFrame& f);
  // f into the delay ring, to leave at release_cycle; false (an overflow) if the ring is full.
  bool enqueue_delayed(const hal::CanFrame& f, std::uint64_t release_cycle);
  void end_fault(std::size_t i, std::uint64_t now_ns);
  [[nodiscard]] bool active(FaultType t) const;

  hal::CanPort& inner_;
  std::vector<FaultRecord> records_;
  std::vector<State> state_;
  bool started_ = false;
  std::uint64_t t0_ns_ = 0;
  std::uint64_t now_ns_ = 0;
  std::uint64_t cycle_ = 0;
  std::vector<Delayed> delay_;  // ring
  std::size_t delay_head_ = 0;
  std::size_t delay_count_ = 0;
  std::vector<hal::CanFrame> reorder_;  // capacity kFramesPerCycle
  std::uint64_t overflows_ = 0;
};

}  // namespace ff::sim
