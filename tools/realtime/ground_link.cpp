#include "ff/tools/realtime/ground_link.hpp"

#include <poll.h>
#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace ff::tools::rt {

namespace ground = app::ground;

bool GroundLink::start(const GroundLinkConfig& config, double frame_period_s, std::string& error) {
  stop();
  if (!(config.telemetry_rate_hz > 0.0) || !std::isfinite(config.telemetry_rate_hz)) {
    error = "ground link: telemetry rate " + std::to_string(config.telemetry_rate_hz) + " Hz: must be > 0";
    return false;
  }
  if (!port_.open(config.listen, config.send_to, config.device)) {
    error = "ground link: " + port_.error();
    return false;
  }
  const double frames = 1.0 / (config.telemetry_rate_hz * frame_period_s);
  decimation_ = static_cast<std::uint64_t>(std::max(1.0, std::round(frames)));
  out_ = std::make_unique<SpscRing<Outgoing>>(config.out_capacity);
  in_ = std::make_unique<SpscRing<Incoming>>(config.in_capacity);
  poll_ms_ = std::max(1, config.poll_ms);
  cpu_ = config.cpu;
  affinity_errno_ = 0;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
  return true;
}

void GroundLink::stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  port_.close();
}

// Encodes straight into the ring's next slot and publishes it. The sequence number is spent either
// way, so that the ground counts a drop as a loss; a datagram that cannot be encoded spends none.
template <typename Encode>
GroundLink::Queued GroundLink::queue(bool reply, std::uint32_t& sequence, const Encode& encode) {
  Outgoing* o = out_->claim();
  if (o == nullptr) {
    ++sequence;
    return Queued::kDropped;
  }
  o->reply = reply;
  if (!encode(sequence, o->datagram)) return Queued::kNotEncoded;
  ++sequence;
  out_->commit();
  return Queued::kQueued;
}

void GroundLink::count(Queued q, std::atomic<std::uint64_t>& queued, std::atomic<std::uint64_t>& dropped) {
  if (q == Queued::kQueued) queued.fetch_add(1, std::memory_order_relaxed);
  if (q == Queued::kDropped) dropped.fetch_add(1, std::memory_order_relaxed);
}

void GroundLink::queue_telemetry(const ground::Telemetry& t) {
  count(queue(false, telemetry_sequence_,
              [&t](std::uint32_t seq, ground::Datagram& d) { return ground::encode_telemetry(t, seq, d); }),
        counters_.telemetry_queued, counters_.telemetry_dropped);
}

void GroundLink::queue_events(const fault::FaultLog& faults, const app::CommandLog& commands) {
  for (; next_fault_event_ < faults.total(); ++next_fault_event_) {
    const fault::FaultEvent* e = faults.find(next_fault_event_);
    if (e == nullptr) {
      counters_.events_lost.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    count(queue(false, event_sequence_,
                [e](std::uint32_t seq, ground::Datagram& d) { return ground::encode_fault_event(*e, seq, d); }),
          counters_.events_queued, counters_.events_dropped);
  }
  for (; next_command_event_ < commands.total(); ++next_command_event_) {
    const app::CommandEvent* e = commands.find(next_command_event_);
    if (e == nullptr) {
      counters_.events_lost.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    count(queue(false, event_sequence_,
                [e](std::uint32_t seq, ground::Datagram& d) { return ground::encode_command_event(*e, seq, d); }),
          counters_.events_queued, counters_.events_dropped);
  }
}

void GroundLink::queue_ack(const app::CommandResult& r, app::CommandId id) {
  count(queue(true, ack_sequence_,
              [&r, id](std::uint32_t seq, ground::Datagram& d) { return ground::encode_ack(r, id, seq, d); }),
        counters_.acks_queued, counters_.acks_dropped);
}

void GroundLink::receive_one() {
  std::size_t size = 0;
  if (!port_.receive(rx_.data(), rx_.size(), size)) return;
  counters_.received.fetch_add(1, std::memory_order_relaxed);
  Incoming in;
  std::uint32_t sequence = 0;
  // A datagram longer than the buffer was cut: it is not a command of this protocol's lengths.
  const ground::DecodeError e = size > rx_.size() ? ground::DecodeError::kTruncated
                                                  : ground::decode_command(rx_.data(), size, in.command, sequence);
  if (e != ground::DecodeError::kOk) {
    counters_.decode_refused[static_cast<std::size_t>(e)].fetch_add(1, std::memory_order_relaxed);
    if (e == ground::DecodeError::kShort || e == ground::DecodeError::kNotOurs) return;  // nothing to answer
    in.command = app::Command{};
    in.command.source = app::CommandSource::kGround;
    in.command.sequence = sequence;
    in.refused = ground::refusal_of(e);
  } else {
    counters_.commands_decoded.fetch_add(1, std::memory_order_relaxed);
  }
  if (!in_->try_push(in)) counters_.commands_dropped.fetch_add(1, std::memory_order_relaxed);
}

std::string GroundLink::warning() const {
  const int e = affinity_errno_.load();
  if (e == 0) return "";
  return "ground link thread: CPU affinity to CPU " + std::to_string(cpu_) + " refused (" + std::strerror(e) +
         "): running unpinned";
}

void GroundLink::run() {
  if (cpu_ >= 0) {
    if (cpu_ < CPU_SETSIZE) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<std::size_t>(cpu_), &set);
      if (sched_setaffinity(0, sizeof set, &set) != 0) affinity_errno_.store(errno);
    } else {
      affinity_errno_.store(EINVAL);
    }
  }
  Outgoing o;
  while (!stop_.load(std::memory_order_relaxed)) {
    pollfd p{port_.fd(), POLLIN, 0};
    const bool idle = out_->size() == 0;
    if (::poll(&p, 1, idle ? poll_ms_ : 0) > 0 && (p.revents & POLLIN) != 0) receive_one();
    for (int k = 0; k < 64 && out_->try_pop(o); ++k) {
      const hal::Status s = o.reply ? port_.reply(o.datagram.bytes.data(), o.datagram.size)
                                    : port_.send(o.datagram.bytes.data(), o.datagram.size);
      if (s == hal::Status::kOk) {
        counters_.sent.fetch_add(1, std::memory_order_relaxed);
      } else {
        counters_.send_failures.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  // What is still queued goes out before the thread ends (the last events of a run).
  while (out_->try_pop(o)) {
    const hal::Status s = o.reply ? port_.reply(o.datagram.bytes.data(), o.datagram.size)
                                  : port_.send(o.datagram.bytes.data(), o.datagram.size);
    (s == hal::Status::kOk ? counters_.sent : counters_.send_failures).fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace ff::tools::rt
