#pragma once
// Replays a recorded CAN run into the firmware, cycle by cycle, and compares what the firmware
// sends with what it sent in the recorded run. Shared by the bare-metal image
// (hal/baremetal/replay_main.cpp) and the host tool that writes the input (tools/targets/).
//
// The loop is the lockstep loop of the host run (tools/run/bus_run.cpp):
//   start-up record at t:  the frames the drives and the nav node sent since the last poll are
//                          received; master.poll(t)  (NMT, SDO requests out)
//   cycle record at t:     clock = t; master.begin_cycle(t) (SYNC out); the cycle's TPDOs, nav
//                          frames and heartbeats are received; master.poll(t); once warmed up
//                          (every measurement seen and the next SYNC counter is 1) executive.step()
//                          (RPDOs out)
// Every frame the firmware sends is compared with the recorded one: identifier, length and payload,
// bit for bit. No heap: the objects live in the Replay object, which the caller places in static
// storage.
#include <array>
#include <cstdint>
#include <cstdio>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/stored_config.hpp"
#include "ff/firmware/canopen/master.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/clock.hpp"
#include "replay_format.hpp"
#include "timing_stats.hpp"

namespace ff::replay {

inline constexpr std::uint8_t kSteppedUnknown = 0xFF;  // first pass of the host tool: no expectation yet

// The replay input's header: its own magic and version, then the stored configuration's header
// (joint count and mode).
struct Header {
  std::uint32_t version = 0;
  std::uint32_t joints = 0;
  std::uint8_t mode = 0;  // 0 torque, 1 velocity
  app::StoredConfigHeader config;
};

inline bool read_header(Reader& in, Header& h) {
  char magic[8] = {};
  in.bytes(magic, sizeof magic);
  if (!in.ok() || std::memcmp(magic, kMagic, sizeof magic) != 0) return false;
  h.version = in.u32();
  if (!in.ok() || h.version != kVersion) return false;
  if (!app::read_config_header(in, h.config)) return false;
  h.joints = h.config.joints;
  h.mode = h.config.mode;
  return true;
}

// The recorded run's configuration (everything the host run was built with: master, executive,
// fault protection) and the number of records.
template <int N>
struct Setup {
  app::ControllerConfig<N> config;
  std::uint32_t startup_records = 0;
  std::uint32_t cycle_records = 0;
  const char* error = nullptr;  // why read_setup refused the input (a static string)
};

// After read_header: the configuration and the model (the stored configuration), then the record
// counts. False with s.error set: another joint count, a configuration the firmware refuses, or
// the input ended.
template <int N>
bool read_setup(Reader& in, const Header& h, Setup<N>& s, model::ModelParams<N>& p) {
  s.error = nullptr;
  if (!app::read_config<N>(in, h.config, s.config, p, s.error)) return false;
  s.startup_records = in.u32();
  s.cycle_records = in.u32();
  if (!in.ok()) {
    s.error = "replay input: truncated before the record counts";
    return false;
  }
  return true;
}

inline bool read_frame(Reader& in, hal::CanFrame& f) {
  f = hal::CanFrame{};
  f.id = in.u32();
  f.len = in.u8();
  if (f.len > 8) return false;
  in.bytes(f.data.data(), f.len);
  return in.ok();
}

inline bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.len != b.len || a.flags != b.flags) return false;
  for (std::size_t i = 0; i < a.len; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

// The firmware's CAN port during a replay: received frames come from the record, sent frames are
// kept for the comparison.
class ReplayPort final : public hal::CanPort {
 public:
  static constexpr std::size_t kCapacity = kMaxFramesPerRecord;
  hal::Status send(const hal::CanFrame& f) override {
    if (sent_count_ >= kCapacity) {
      ++counters_.tx_would_block;
      return hal::Status::kBusError;
    }
    sent_[sent_count_++] = f;
    ++counters_.tx_frames;
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame& out) override {
    if (rx_next_ >= rx_count_) return false;
    out = rx_[rx_next_++];
    ++counters_.rx_frames;
    return true;
  }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }

  bool push(const hal::CanFrame& f) {
    if (rx_next_ == rx_count_) rx_next_ = rx_count_ = 0;
    if (rx_count_ >= kCapacity) return false;
    rx_[rx_count_++] = f;
    return true;
  }
  void clear_sent() { sent_count_ = 0; }
  [[nodiscard]] std::size_t sent_count() const { return sent_count_; }
  [[nodiscard]] const hal::CanFrame& sent(std::size_t i) const { return sent_[i]; }

 private:
  std::array<hal::CanFrame, kCapacity> rx_{};
  std::size_t rx_count_ = 0, rx_next_ = 0;
  std::array<hal::CanFrame, kCapacity> sent_{};
  std::size_t sent_count_ = 0;
  hal::CanCounters counters_{};
};

// Time source for the per-step measurement (the target's CMSDK timer); null on the host.
class StepTimer {
 public:
  virtual std::uint32_t ticks() = 0;

 protected:
  ~StepTimer() = default;
};

using images::TimingStats;

struct Mismatch {
  std::uint32_t record = 0;
  std::uint8_t kind = 0;
  std::uint64_t t_ns = 0;
  std::size_t index = 0;       // position among the frames the firmware sent in that record
  bool missing = false;        // the firmware sent fewer frames than recorded
  bool extra = false;          // ... more
  hal::CanFrame expected{}, got{};
};

struct Result {
  const char* error = nullptr;  // the input could not be read or replayed (not a mismatch)
  std::uint32_t records = 0, startup_polls = 0, cycles = 0, steps = 0, outer_steps = 0;
  std::uint64_t frames_in = 0, frames_out = 0, frames_out_equal = 0;
  std::uint64_t rpdo_frames = 0, rpdo_equal = 0;
  std::uint64_t mismatches = 0;
  bool have_mismatch = false;
  Mismatch first{};
  std::uint64_t stepped_mismatches = 0;
  std::uint64_t commands = 0, commands_bit_equal = 0;
  double max_command_diff = 0.0;
  std::uint32_t max_command_diff_cycle = 0;
  TimingStats poll_outer, poll_inner, step_outer, step_inner, cycle_outer, cycle_inner;
  canopen::MasterPhase final_phase = canopen::MasterPhase::kBoot;
  canopen::MasterFault fault{};
  [[nodiscard]] bool passed() const {
    return error == nullptr && mismatches == 0 && stepped_mismatches == 0 && frames_out > 0 &&
           final_phase == canopen::MasterPhase::kOperational;
  }
};

// What the host tool's first pass collects per cycle record.
template <int N>
class CycleSink {
 public:
  virtual void cycle(std::uint32_t cycle_index, bool stepped, const model::JointVector<N>& command) = 0;

 protected:
  ~CycleSink() = default;
};

template <int N>
class Replay {
 public:
  Replay(const model::ModelParams<N>& params, const Setup<N>& setup)
      : setup_(setup), controller_(params, setup_.config, port_) {}

  // Runs every record of `in` (positioned after the setup). `timer`, `sink`: optional.
  Result run(Reader& in, StepTimer* timer = nullptr, CycleSink<N>* sink = nullptr) {
    Result r;
    if (controller_.init() != executive::ExecutiveStatus::kOk) {
      r.error = "the executive refused the recorded configuration";
      return r;
    }
    const std::uint32_t total = setup_.startup_records + setup_.cycle_records;
    for (std::uint32_t i = 0; i < total; ++i) {
      std::uint8_t kind = 0;
      std::uint64_t t = 0;
      std::uint16_t n_out = 0;
      const char* error = read_record(in, r, kind, t, n_out);
      if (error == nullptr) {
        if (kind == kStartupRecord) error = startup_record(r, i, t);
        else if (kind == kCycleRecord) error = cycle_record(in, r, i, t, timer, sink);
        else error = "unknown record kind";
      }
      if (error != nullptr) return fail(r, error);
      compare(r, i, kind, t, expected_.data(), n_out);
    }
    char end[4] = {};
    in.bytes(end, sizeof end);
    if (!in.ok() || std::memcmp(end, kEndMagic, sizeof end) != 0) return fail(r, "no end marker: truncated input");
    r.final_phase = controller_.master().phase();
    r.fault = controller_.master().fault();
    return r;
  }

  [[nodiscard]] const app::Controller<N>& controller() const { return controller_; }

 private:
  static Result& fail(Result& r, const char* what) {
    r.error = what;
    return r;
  }

  // A record's head and frames: the frames it fed the firmware go into the port, the frames the
  // firmware sent then into expected_. Null, or what is wrong with the record.
  const char* read_record(Reader& in, Result& r, std::uint8_t& kind, std::uint64_t& t, std::uint16_t& n_out) {
    kind = in.u8();
    t = in.u64();
    const std::uint16_t n_in = in.u16();
    if (!in.ok() || n_in > kMaxFramesPerRecord) return "truncated or bad record";
    for (std::uint16_t k = 0; k < n_in; ++k) {
      hal::CanFrame f;
      if (!read_frame(in, f) || !port_.push(f)) return "bad frame in a record";
    }
    r.frames_in += n_in;
    n_out = in.u16();
    if (!in.ok() || n_out > kMaxFramesPerRecord) return "truncated or bad record";
    for (std::uint16_t k = 0; k < n_out; ++k)
      if (!read_frame(in, expected_[k])) return "bad frame in a record";
    port_.clear_sent();
    ++r.records;
    return nullptr;
  }

  const char* startup_record(Result& r, std::uint32_t i, std::uint64_t t) {
    if (i >= setup_.startup_records) return "start-up record after the cycles began";
    if (controller_.operational()) return "start-up finished before the recorded one";
    controller_.startup_tick(t);
    ++r.startup_polls;
    return nullptr;
  }

  // One cycle: SYNC, receive, compute (timed if there is a timer), then the recorded command
  // compared with the one computed.
  const char* cycle_record(Reader& in, Result& r, std::uint32_t i, std::uint64_t t, StepTimer* timer,
                           CycleSink<N>* sink) {
    if (i == setup_.startup_records && !controller_.operational()) {
      r.final_phase = controller_.master().phase();
      r.fault = controller_.master().fault();
      return "start-up did not finish where the recorded one did";
    }
    controller_.begin_cycle(t);
    const std::uint32_t t0 = timer ? timer->ticks() : 0;
    controller_.receive();
    const std::uint32_t t1 = timer ? timer->ticks() : 0;
    const bool stepped = controller_.compute() == app::CycleOutcome::kStepped;
    if (stepped) {
      const std::uint32_t t2 = timer ? timer->ticks() : 0;
      ++r.steps;
      const bool outer = controller_.executive().last_record().outer_step;
      if (outer) ++r.outer_steps;
      if (timer) {
        (outer ? r.poll_outer : r.poll_inner).add(t1 - t0);
        (outer ? r.step_outer : r.step_inner).add(t2 - t1);
        (outer ? r.cycle_outer : r.cycle_inner).add(t2 - t0);
      }
    }
    const std::uint8_t recorded_stepped = in.u8();
    model::JointVector<N> recorded = model::JointVector<N>::Zero();
    if (recorded_stepped == 1)
      for (int j = 0; j < N; ++j) recorded(j) = in.f64();
    if (!in.ok()) return "truncated cycle record";
    if (recorded_stepped != kSteppedUnknown && (recorded_stepped == 1) != stepped) ++r.stepped_mismatches;
    if (stepped && recorded_stepped == 1) compare_command(r, recorded);
    if (sink) sink->cycle(r.cycles, stepped, controller_.executive().last_record().command);
    ++r.cycles;
    return nullptr;
  }

  // The command of this cycle against the recorded one: bit equality and the largest difference.
  void compare_command(Result& r, const model::JointVector<N>& recorded) {
    const model::JointVector<N>& got = controller_.executive().last_record().command;
    bool equal = true;
    for (int j = 0; j < N; ++j) {
      if (bits_of(got(j)) != bits_of(recorded(j))) equal = false;
      const double d = got(j) > recorded(j) ? got(j) - recorded(j) : recorded(j) - got(j);
      if (d > r.max_command_diff) {
        r.max_command_diff = d;
        r.max_command_diff_cycle = r.cycles;
      }
    }
    ++r.commands;
    if (equal) ++r.commands_bit_equal;
  }

  void compare(Result& r, std::uint32_t record, std::uint8_t kind, std::uint64_t t, const hal::CanFrame* expected,
               std::size_t n_expected) {
    const std::size_t n_sent = port_.sent_count();
    const std::size_t n = n_sent > n_expected ? n_sent : n_expected;
    for (std::size_t k = 0; k < n; ++k) {
      const bool have_sent = k < n_sent, have_expected = k < n_expected;
      bool equal = have_sent && have_expected && same_frame(port_.sent(k), expected[k]);
      if (have_expected) {
        ++r.frames_out;
        if (equal) ++r.frames_out_equal;
        if (hal::canopen::classify(expected[k].can_id()).service == hal::canopen::Service::kRpdo) {
          ++r.rpdo_frames;
          if (equal) ++r.rpdo_equal;
        }
      }
      if (equal) continue;
      ++r.mismatches;
      if (r.have_mismatch) continue;
      r.have_mismatch = true;
      r.first.record = record;
      r.first.kind = kind;
      r.first.t_ns = t;
      r.first.index = k;
      r.first.missing = !have_sent;
      r.first.extra = !have_expected;
      if (have_expected) r.first.expected = expected[k];
      if (have_sent) r.first.got = port_.sent(k);
    }
  }

  Setup<N> setup_;
  std::array<hal::CanFrame, kMaxFramesPerRecord> expected_{};  // the record's recorded output
  ReplayPort port_;
  app::Controller<N> controller_;
};

// "123#0A0B0C" for reports.
inline void format_frame(const hal::CanFrame& f, char* out, std::size_t size) {
  int n = std::snprintf(out, size, "%03X#", static_cast<unsigned>(f.can_id()));
  for (std::size_t i = 0; i < f.len && n > 0 && static_cast<std::size_t>(n) + 3 < size; ++i)
    n += std::snprintf(out + n, size - static_cast<std::size_t>(n), "%02X", f.data[i]);
}

}  // namespace ff::replay
