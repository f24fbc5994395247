#pragma once
// The ground link of a Linux target: telemetry, events and command acknowledgements out over UDP,
// commands in, in the datagrams of firmware/app/ground_protocol.hpp.
//
// The real-time loop never blocks on it. After each frame the loop's thread encodes what is due
// (telemetry decimated to the configured rate, every event new in the fault and command logs) into
// a lock-free SPSC ring, and takes the commands the link thread has decoded from a second one,
// submitting each to the controller and queueing its acknowledgement. A non-real-time link thread
// drains the first ring into the socket and fills the second from it. A full ring drops the
// datagram and counts it; the on-board log (the controller's fault and command logs, telemetry.csv)
// is not touched by the link and loses nothing.
//
// Bad input from the ground (a datagram too short for the header, not this protocol, not a
// command, an unknown command id, a wrong length) is counted by kind and, where the header could
// be read, answered with an acknowledgement naming the refusal (sent by the loop's thread, so that
// acknowledgements are one numbered stream); a replayed sequence number and a flood (more than the
// controller takes per cycle) are refused by the controller the same way. A command that finds
// the command ring full is dropped and counted (commands_dropped) without an answer.
// Acknowledgements go to the sender of the last datagram received (one ground station).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/ground_protocol.hpp"
#include "ff/hal/linux/udp_port.hpp"
#include "ff/tools/realtime/spsc_ring.hpp"

namespace ff::tools::rt {

struct GroundLinkConfig {
  std::string send_to;                // "HOST:PORT" telemetry and events go to
  std::string listen = "127.0.0.1:0";  // "HOST:PORT" commands are taken on (port 0: any)
  std::string device;                 // bind to this interface (SO_BINDTODEVICE), "" any
  double telemetry_rate_hz = 50.0;    // 1000 with a 1 ms frame: every record
  // Datagrams waiting for the link thread: 128 is 64 ms of telemetry at every record, far more
  // than the thread's 2 ms poll lets pile up, and small enough (66 KiB) that the loop's writes
  // stay in cache instead of walking a ring larger than it.
  std::size_t out_capacity = 128;
  std::size_t in_capacity = 16;       // decoded commands waiting for the loop
  int poll_ms = 2;                    // the link thread's longest wait for a datagram
  // Pin the link thread to this CPU (-1: no affinity). With the loop pinned, the link goes to
  // another CPU, so that its system calls and the network stack's work stay off the loop's core.
  int cpu = -1;
};

struct GroundLinkCounters {
  std::atomic<std::uint64_t> telemetry_queued{0}, telemetry_dropped{0};
  std::atomic<std::uint64_t> events_queued{0}, events_dropped{0}, events_lost{0};
  std::atomic<std::uint64_t> acks_queued{0}, acks_dropped{0};
  std::atomic<std::uint64_t> sent{0}, send_failures{0};
  std::atomic<std::uint64_t> received{0}, commands_decoded{0}, commands_dropped{0};
  // By ground::DecodeError (index 0, kOk, unused).
  std::array<std::atomic<std::uint64_t>, 6> decode_refused{};
};

class GroundLink {
 public:
  GroundLink() = default;
  ~GroundLink() { stop(); }
  GroundLink(const GroundLink&) = delete;
  GroundLink& operator=(const GroundLink&) = delete;

  // Opens the socket and starts the link thread; `frame_period_s` sets the telemetry decimation.
  bool start(const GroundLinkConfig& config, double frame_period_s, std::string& error);
  void stop();
  [[nodiscard]] bool running() const { return thread_.joinable(); }
  [[nodiscard]] std::uint16_t command_port() const { return port_.local_port(); }

  // ---- the real-time loop's thread, after each frame ----
  // The record of a frame of the outer law is taken in that frame but encoded in the next one,
  // with that frame's own: the link's work never adds to the frame that is the loop's longest,
  // and a datagram leaves at most one frame later. Events wait for the next frame likewise.
  template <int N>
  void after_frame(app::Controller<N>& c, double bus_load = -1.0) {
    take_commands(c);
    if (frame_ % decimation_ == 0 && deferred_ < telemetry_.size()) {
      app::ground::Telemetry& t = telemetry_[deferred_++];
      c.telemetry(t);
      if (bus_load >= 0.0) t.bus_load = bus_load;
    }
    ++frame_;
    if (c.executive().last_record().outer_step && deferred_ < telemetry_.size()) return;
    for (std::size_t i = 0; i < deferred_; ++i) queue_telemetry(telemetry_[i]);
    deferred_ = 0;
    queue_events(c.executive().fault_log(), c.command_log());
  }

  // After the last frame: what the last frame deferred goes out (call before stop()).
  template <int N>
  void flush(app::Controller<N>& c) {
    for (std::size_t i = 0; i < deferred_; ++i) queue_telemetry(telemetry_[i]);
    deferred_ = 0;
    queue_events(c.executive().fault_log(), c.command_log());
  }

  [[nodiscard]] const GroundLinkCounters& counters() const { return counters_; }
  // Non-empty if the link thread could not be pinned to config.cpu (it then runs unpinned).
  [[nodiscard]] std::string warning() const;

 private:
  struct Outgoing {
    bool reply = false;  // to the last sender (an acknowledgement), else to send_to
    app::ground::Datagram datagram;
  };
  enum class Queued : std::uint8_t { kQueued, kDropped, kNotEncoded };
  // A datagram from the ground as the link thread decoded it: a command, or the refusal of one.
  struct Incoming {
    app::Command command;
    app::Refusal refused = app::Refusal::kAccepted;  // not kAccepted: not submitted, only answered
  };
  template <int N>
  void take_commands(app::Controller<N>& c) {
    Incoming in;
    for (int k = 0; k < kCommandsPerFrame && in_->try_pop(in); ++k) {
      if (in.refused != app::Refusal::kAccepted) {
        queue_ack(app::CommandResult{in.refused, in.command.sequence}, in.command.id);
      } else {
        queue_ack(c.submit(in.command), in.command.id);
      }
    }
  }
  template <typename Encode>
  Queued queue(bool reply, std::uint32_t& sequence, const Encode& encode);
  static void count(Queued q, std::atomic<std::uint64_t>& queued, std::atomic<std::uint64_t>& dropped);
  void queue_telemetry(const app::ground::Telemetry& t);
  void queue_events(const fault::FaultLog& faults, const app::CommandLog& commands);
  void queue_ack(const app::CommandResult& r, app::CommandId id);
  void run();
  void receive_one();

  static constexpr int kCommandsPerFrame = 8;  // more than the controller takes: it counts the flood

  hal::udp::UdpPort port_;
  std::unique_ptr<SpscRing<Outgoing>> out_;  // allocated by start(), before the loop
  std::unique_ptr<SpscRing<Incoming>> in_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  int poll_ms_ = 2;
  int cpu_ = -1;
  std::atomic<int> affinity_errno_{0};
  GroundLinkCounters counters_;
  // The loop's side.
  std::array<app::ground::Telemetry, 2> telemetry_{};  // records waiting for their encoding
  std::size_t deferred_ = 0;
  std::uint64_t frame_ = 0;
  std::uint64_t decimation_ = 1;
  std::uint32_t telemetry_sequence_ = 0, event_sequence_ = 0, ack_sequence_ = 0;
  std::uint64_t next_fault_event_ = 0, next_command_event_ = 0;
  // The link thread's side.
  std::array<std::uint8_t, app::ground::kMaxDatagram> rx_{};
};

}  // namespace ff::tools::rt
