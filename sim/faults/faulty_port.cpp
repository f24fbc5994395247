#include "ff/sim/faults/faulty_port.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ff::sim {

FaultyPort::FaultyPort(hal::CanPort& inner, std::span<const FaultSpec> faults) : inner_(inner) {
  int max_delay = 0;
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const FaultSpec& f = faults[i];
    const std::string what = "FaultyPort: fault " + std::to_string(i) + " (" + to_string(f.type) + ")";
    if (!is_frame_fault(f.type) && f.type != FaultType::kNodeDeath && f.type != FaultType::kNavDropout)
      throw std::invalid_argument(what + " does not act on frames");
    std::string key, problem;
    if (!validate_fault(f, key, problem)) throw std::invalid_argument(what + ": " + key + ": " + problem);
    if (f.type == FaultType::kDelayFrames) max_delay = std::max(max_delay, f.delay_cycles);
    FaultRecord r;
    r.spec = f;
    records_.push_back(r);
    State st;
    st.rng = SplitMix64(f.seed);
    state_.push_back(st);
  }
  if (max_delay > 0) delay_.resize(static_cast<std::size_t>(max_delay + 1) * kFramesPerCycle);
  reorder_.reserve(kFramesPerCycle);
}

void FaultyPort::start(std::uint64_t t0_ns) {
  started_ = true;
  t0_ns_ = t0_ns;
}

bool FaultyPort::active(FaultType t) const {
  for (std::size_t i = 0; i < records_.size(); ++i)
    if (state_[i].active && records_[i].spec.type == t) return true;
  return false;
}

bool FaultyPort::silent() const { return active(FaultType::kNodeDeath) || active(FaultType::kNavDropout); }
bool FaultyPort::node_death_active() const { return active(FaultType::kNodeDeath); }

void FaultyPort::end_fault(std::size_t i, std::uint64_t now_ns) {
  state_[i].active = false;
  records_[i].ended = true;
  records_[i].end_ns = now_ns;
}

void FaultyPort::begin_cycle(std::uint64_t now_ns) {
  now_ns_ = now_ns;
  ++cycle_;
  // The windows.
  if (started_) {
    for (std::size_t i = 0; i < records_.size(); ++i) {
      FaultRecord& r = records_[i];
      State& st = state_[i];
      if (!r.started && now_ns >= t0_ns_ + fault_start_ns(r.spec)) {
        r.started = true;
        r.start_ns = now_ns;
        st.active = true;
        st.burst_left = r.spec.burst;
      }
      const std::uint64_t end = fault_end_ns(r.spec);
      if (st.active && end != 0 && now_ns >= t0_ns_ + end) end_fault(i, now_ns);
    }
  }
  // Delayed frames whose cycle has come, oldest first.
  while (delay_count_ > 0 && delay_[delay_head_].release_cycle <= cycle_) {
    forward(delay_[delay_head_].frame);
    delay_head_ = (delay_head_ + 1) % delay_.size();
    --delay_count_;
  }
  // The babble, ahead of the node's own frames.
  for (std::size_t i = 0; i < records_.size(); ++i) {
    if (!state_[i].active || records_[i].spec.type != FaultType::kBabblingNode) continue;
    State& st = state_[i];
    for (int k = 0; k < records_[i].spec.frames_per_cycle; ++k) {
      hal::CanFrame f;
      f.id = records_[i].spec.can_id & hal::CanFrame::kStandardMask;
      f.len = 8;
      for (std::size_t b = 0; b < 4; ++b) f.data[b] = static_cast<std::uint8_t>((st.babble_count >> (8 * b)) & 0xFFu);
      f.stamp_ns = now_ns;
      ++st.babble_count;
      if (inner_.send(f) != hal::Status::kOk) break;  // the node's queue is full
      ++records_[i].frames;
    }
  }
}

void FaultyPort::end_cycle() {
  if (reorder_.empty()) return;
  if (reorder_.size() > 1) {
    for (std::size_t i = 0; i < records_.size(); ++i)
      if (state_[i].active && records_[i].spec.type == FaultType::kReorderFrames) {
        records_[i].frames += reorder_.size();
        break;
      }
  }
  for (std::size_t k = reorder_.size(); k-- > 0;) inner_.send(reorder_[k]);
  reorder_.clear();
}

hal::Status FaultyPort::forward(const hal::CanFrame& frame) {
  if (active(FaultType::kReorderFrames) && reorder_.size() < reorder_.capacity()) {
    reorder_.push_back(frame);
    return hal::Status::kOk;
  }
  return inner_.send(frame);
}

bool FaultyPort::silenced() {
  for (std::size_t i = 0; i < records_.size(); ++i) {
    const FaultType t = records_[i].spec.type;
    if (state_[i].active && (t == FaultType::kNodeDeath || t == FaultType::kNavDropout)) {
      ++records_[i].frames;
      return true;
    }
  }
  return false;
}

bool FaultyPort::dropped() {
  for (std::size_t i = 0; i < records_.size(); ++i) {
    if (!state_[i].active || records_[i].spec.type != FaultType::kDropFrames) continue;
    State& st = state_[i];
    if (records_[i].spec.burst > 0) {
      if (st.burst_left > 0) {
        --st.burst_left;
        ++records_[i].frames;
        if (st.burst_left == 0) end_fault(i, now_ns_);
        return true;
      }
    } else if (st.rng.uniform() < records_[i].spec.rate) {
      ++records_[i].frames;
      return true;
    }
  }
  return false;
}

void FaultyPort::corrupt(hal::CanFrame& f) {
  for (std::size_t i = 0; i < records_.size(); ++i) {
    if (!state_[i].active || records_[i].spec.type != FaultType::kCorruptPayload || f.len == 0) continue;
    State& st = state_[i];
    if (st.rng.uniform() < records_[i].spec.rate) {
      const std::size_t byte = static_cast<std::size_t>(st.rng.next() % f.len);
      f.data[byte] = static_cast<std::uint8_t>(f.data[byte] ^ records_[i].spec.mask);
      ++records_[i].frames;
    }
  }
}

bool FaultyPort::enqueue_delayed(const hal::CanFrame& f, std::uint64_t release_cycle) {
  if (delay_count_ == delay_.size()) {
    ++overflows_;
    return false;
  }
  Delayed& d = delay_[(delay_head_ + delay_count_) % delay_.size()];
  d.frame = f;
  d.release_cycle = release_cycle;
  ++delay_count_;
  return true;
}

hal::Status FaultyPort::send(const hal::CanFrame& frame) {
  if (silenced() || dropped()) return hal::Status::kOk;  // the node believes it sent it
  hal::CanFrame f = frame;
  corrupt(f);
  // Delay.
  for (std::size_t i = 0; i < records_.size(); ++i) {
    if (!state_[i].active || records_[i].spec.type != FaultType::kDelayFrames) continue;
    if (!enqueue_delayed(f, cycle_ + static_cast<std::uint64_t>(records_[i].spec.delay_cycles)))
      return hal::Status::kBusError;
    ++records_[i].frames;
    return hal::Status::kOk;
  }
  // After a delay fault has ended, frames queue behind the delayed ones (and leave with the last
  // of them) so that the node's frames keep their order.
  if (delay_count_ > 0) {
    const Delayed& tail = delay_[(delay_head_ + delay_count_ - 1) % delay_.size()];
    return enqueue_delayed(f, tail.release_cycle) ? hal::Status::kOk : hal::Status::kBusError;
  }
  return forward(f);
}

}  // namespace ff::sim
