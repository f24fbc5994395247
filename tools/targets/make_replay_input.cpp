// ff-replay-input: turns a host CAN run (candump -L log of `freefloat run ... --bus virtual`) into
// the replay input of the bare-metal image (tools/targets/images/replay_format.hpp), and replays it once on
// the host firmware first: the host must reproduce its own run frame for frame, which proves the
// cut into cycles; the host's commands (doubles) go into the file for the target's tolerance report.
//
//   ff-replay-input --scenario sim/scenarios/paper.yaml --mode velocity [--drive ideal|pi]
//                   --candump DIR/candump.log --out FILE
//
// The configuration in the file is the run's stored configuration (freefloat config: master,
// executive, fault protection, model), for the mode and drive of the recorded run (--drive: the
// scenario's by default, as `freefloat run` without --drive).
//
// Cutting the log (the loop of tools/run/bus_run.cpp):
//  - the firmware's frames are NMT, SDO requests (0x600+n), SYNC and RPDOs; every other frame is a
//    drive's or the nav node's, received by the firmware;
//  - start-up: the master polls once per millisecond at t = k ms and its frames are sent in that
//    millisecond; the nodes answer in the same millisecond and the master receives the answers at
//    the next poll. The cycles start at T0 = the millisecond of the first SYNC;
//  - cycle c (t = T0 + c ms) starts with the firmware's SYNC; the nodes' frames up to the next SYNC
//    are received in that cycle, the RPDOs are sent in it. The log's last SYNC starts a cycle the
//    host run stopped in (after the plant recorded its last frame): it is not replayed.
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "ff/firmware/joint_counts.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/setup.hpp"
#include "ff/tools/run/stored_config_writer.hpp"
#include "replay_engine.hpp"

namespace {

namespace co = ff::hal::canopen;
using ff::hal::CanFrame;
constexpr std::uint64_t kMs = 1'000'000;

struct Record {
  std::uint8_t kind = 0;
  std::uint64_t t_ns = 0;
  std::vector<CanFrame> in, out;
  std::uint8_t stepped = ff::replay::kSteppedUnknown;
  std::vector<double> command;
};

class Writer {
 public:
  std::vector<std::uint8_t> bytes;
  void u8(std::uint8_t v) { bytes.push_back(v); }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v & 0xFF));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
  }
  void u64(std::uint64_t v) {
    u32(static_cast<std::uint32_t>(v & 0xFFFFFFFFu));
    u32(static_cast<std::uint32_t>(v >> 32));
  }
  void f64(double d) { u64(ff::replay::bits_of(d)); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
  void frame(const CanFrame& f) {
    u32(f.id);
    u8(f.len);
    raw(f.data.data(), f.len);
  }
};

bool sent_by_firmware(const CanFrame& f) {
  const co::Service s = co::classify(f.can_id()).service;
  return s == co::Service::kNmt || s == co::Service::kSync || s == co::Service::kRpdo || s == co::Service::kSdoRx;
}

// The start-up records: one poll per millisecond before the first SYNC's, each with the firmware's
// frames of that millisecond and the nodes' frames of the one before; the nodes' frames after the
// last poll go to `carry` (received in cycle 0).
bool cut_startup(const std::vector<ff::hal::log::CandumpRecord>& log, std::size_t first_sync, std::vector<Record>& startup,
                 std::vector<CanFrame>& carry, std::string& error) {
  const std::size_t polls = log[first_sync].time_ns / kMs;
  startup.assign(polls, Record{});
  for (std::size_t k = 0; k < polls; ++k) {
    startup[k].kind = ff::replay::kStartupRecord;
    startup[k].t_ns = k * kMs;
  }
  for (std::size_t i = 0; i < first_sync; ++i) {
    const CanFrame& f = log[i].frame;
    const std::uint64_t ms = log[i].time_ns / kMs;
    if (sent_by_firmware(f)) {
      if (ms >= polls) {
        error = "line " + std::to_string(log[i].line) + ": a firmware frame after the last start-up poll";
        return false;
      }
      startup[ms].out.push_back(f);
    } else if (ms + 1 >= polls) {
      carry.push_back(f);
    } else {
      startup[ms + 1].in.push_back(f);
    }
  }
  return true;
}

// The cycle records: one per SYNC, from the SYNC to the next, with what the firmware sent and
// received in it.
bool cut_cycles(const std::vector<ff::hal::log::CandumpRecord>& log, std::size_t first_sync,
                const std::vector<CanFrame>& carry, std::vector<Record>& cycles, std::string& error) {
  const std::uint64_t t0 = log[first_sync].time_ns / kMs * kMs;
  for (std::size_t i = first_sync; i < log.size(); ++i) {
    const CanFrame& f = log[i].frame;
    if (f.can_id() == co::kSyncId) {
      Record r;
      r.kind = ff::replay::kCycleRecord;
      r.t_ns = t0 + cycles.size() * kMs;
      if (log[i].time_ns < r.t_ns || log[i].time_ns >= r.t_ns + kMs) {
        error = "line " + std::to_string(log[i].line) + ": SYNC outside its millisecond (not a lockstep run?)";
        return false;
      }
      if (cycles.empty()) r.in = carry;
      r.out.push_back(f);
      cycles.push_back(std::move(r));
    } else if (sent_by_firmware(f)) {
      cycles.back().out.push_back(f);
    } else {
      cycles.back().in.push_back(f);
    }
  }
  if (!cycles.empty()) cycles.pop_back();  // the cycle the host run stopped in
  return true;
}

bool cut(const std::vector<ff::hal::log::CandumpRecord>& log, std::vector<Record>& startup, std::vector<Record>& cycles,
         std::string& error) {
  std::size_t first_sync = log.size();
  for (std::size_t i = 0; i < log.size(); ++i)
    if (log[i].frame.can_id() == co::kSyncId) {
      first_sync = i;
      break;
    }
  if (first_sync == log.size()) {
    error = "no SYNC in the log: not a CAN run that reached its cycles";
    return false;
  }
  std::vector<CanFrame> carry;
  if (!cut_startup(log, first_sync, startup, carry, error) || !cut_cycles(log, first_sync, carry, cycles, error))
    return false;
  for (const auto* list : {&startup, &cycles})
    for (const Record& r : *list)
      if (r.in.size() > ff::replay::kMaxFramesPerRecord || r.out.size() > ff::replay::kMaxFramesPerRecord) {
        error = "a cycle with more than " + std::to_string(ff::replay::kMaxFramesPerRecord) + " frames";
        return false;
      }
  return true;
}

// The replay input: header, the run's stored configuration (`config`, written by
// tools/run/stored_config_writer), the records.
std::vector<std::uint8_t> serialize(const std::vector<std::uint8_t>& config, const std::vector<Record>& startup,
                                    const std::vector<Record>& cycles) {
  Writer w;
  w.raw(ff::replay::kMagic, sizeof ff::replay::kMagic);
  w.u32(ff::replay::kVersion);
  w.raw(config.data(), config.size());
  w.u32(static_cast<std::uint32_t>(startup.size()));
  w.u32(static_cast<std::uint32_t>(cycles.size()));
  for (const auto* list : {&startup, &cycles})
    for (const Record& r : *list) {
      w.u8(r.kind);
      w.u64(r.t_ns);
      w.u16(static_cast<std::uint16_t>(r.in.size()));
      for (const CanFrame& f : r.in) w.frame(f);
      w.u16(static_cast<std::uint16_t>(r.out.size()));
      for (const CanFrame& f : r.out) w.frame(f);
      if (r.kind == ff::replay::kCycleRecord) {
        w.u8(r.stepped);
        if (r.stepped == 1)
          for (double d : r.command) w.f64(d);
      }
    }
  w.raw(ff::replay::kEndMagic, sizeof ff::replay::kEndMagic);
  return w.bytes;
}

template <int N>
class Collect final : public ff::replay::CycleSink<N> {
 public:
  explicit Collect(std::vector<Record>& cycles) : cycles_(cycles) {}
  void cycle(std::uint32_t i, bool stepped, const ff::model::JointVector<N>& command) override {
    Record& r = cycles_.at(i);
    r.stepped = stepped ? 1 : 0;
    r.command.assign(command.data(), command.data() + N);
  }

 private:
  std::vector<Record>& cycles_;
};

void print_result(const ff::replay::Result& r) {
  std::printf("host replay: %u start-up polls, %u cycles, %u steps (%u outer); firmware frames %llu/%llu equal, "
              "RPDOs %llu/%llu\n",
              r.startup_polls, r.cycles, r.steps, r.outer_steps, static_cast<unsigned long long>(r.frames_out_equal),
              static_cast<unsigned long long>(r.frames_out), static_cast<unsigned long long>(r.rpdo_equal),
              static_cast<unsigned long long>(r.rpdo_frames));
  if (r.error) std::printf("host replay: error: %s\n", r.error);
  if (r.have_mismatch) {
    char want[40] = "-", got[40] = "-";
    if (!r.first.missing) ff::replay::format_frame(r.first.got, got, sizeof got);
    if (!r.first.extra) ff::replay::format_frame(r.first.expected, want, sizeof want);
    std::printf("host replay: first mismatch in record %u (%c, t = %llu ns), frame %zu: recorded %s, firmware %s\n",
                r.first.record, r.first.kind, static_cast<unsigned long long>(r.first.t_ns), r.first.index, want, got);
  }
}

template <int N>
int make(const std::vector<std::uint8_t>& config, std::vector<Record>& startup, std::vector<Record>& cycles,
         const std::string& out_path) {
  // First pass on the host firmware: the frames must come back equal; collect the commands.
  std::vector<std::uint8_t> bytes = serialize(config, startup, cycles);
  {
    ff::app::MemorySource src(bytes.data(), bytes.size());
    ff::replay::Reader in(src);
    ff::replay::Header h;
    ff::replay::Setup<N> s;
    ff::model::ModelParams<N> p;
    if (!ff::replay::read_header(in, h) || !ff::replay::read_setup<N>(in, h, s, p)) {
      std::fprintf(stderr, "ff-replay-input: internal error: cannot read back the input (%s)\n",
                   s.error != nullptr ? s.error : "header");
      return 1;
    }
    auto replay = std::make_unique<ff::replay::Replay<N>>(p, s);
    Collect<N> sink(cycles);
    const ff::replay::Result r = replay->run(in, nullptr, &sink);
    print_result(r);
    if (!r.passed()) {
      std::fprintf(stderr, "ff-replay-input: the host firmware does not reproduce the recorded run\n");
      return 1;
    }
  }
  bytes = serialize(config, startup, cycles);
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() || std::fclose(f) != 0) {
    std::fprintf(stderr, "ff-replay-input: %s: cannot write\n", out_path.c_str());
    return 2;
  }
  std::printf("wrote %s: %zu bytes, %zu start-up polls, %zu cycles\n", out_path.c_str(), bytes.size(), startup.size(),
              cycles.size());
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: ff-replay-input --scenario YAML --mode torque|velocity [--drive ideal|pi] --candump LOG --out FILE\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path, mode_text, drive_text, candump_path, out_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--scenario") scenario_path = v;
    else if (k == "--mode") mode_text = v;
    else if (k == "--drive") drive_text = v;
    else if (k == "--candump") candump_path = v;
    else if (k == "--out") out_path = v;
    else return usage();
  }
  if (argc % 2 == 0 || scenario_path.empty() || mode_text.empty() || candump_path.empty() || out_path.empty()) return usage();
  ff::description::Scenario scenario;
  std::string error;
  ff::description::Mode mode{};
  if (!ff::description::parse_mode(mode_text, mode)) {
    std::fprintf(stderr, "ff-replay-input: --mode: '%s' is not torque or velocity\n", mode_text.c_str());
    return 2;
  }
  if (!ff::description::load_scenario(scenario_path, scenario, error)) {
    std::fprintf(stderr, "ff-replay-input: %s\n", error.c_str());
    return 2;
  }
  ff::description::VelocityDrive drive = scenario.drives.velocity_drive;
  if (!drive_text.empty() && !ff::description::parse_velocity_drive(drive_text, drive)) {
    std::fprintf(stderr, "ff-replay-input: --drive: '%s' is not ideal or pi\n", drive_text.c_str());
    return 2;
  }
  std::vector<std::uint8_t> config;
  if (!ff::tools::write_stored_config(scenario, mode, drive, config, error)) {
    std::fprintf(stderr, "ff-replay-input: %s\n", error.c_str());
    return 2;
  }
  std::vector<ff::hal::log::CandumpRecord> log;
  if (!ff::hal::log::read_candump(candump_path, log, error)) {
    std::fprintf(stderr, "ff-replay-input: %s\n", error.c_str());
    return 2;
  }
  std::vector<Record> startup, cycles;
  if (!cut(log, startup, cycles, error)) {
    std::fprintf(stderr, "ff-replay-input: %s: %s\n", candump_path.c_str(), error.c_str());
    return 2;
  }
  const std::size_t n = scenario.robot.joints.size();
#define FF_DISPATCH(N) \
  if (n == N) return make<N>(config, startup, cycles, out_path);
  FF_FOR_EACH_JOINT_COUNT(FF_DISPATCH)
#undef FF_DISPATCH
  std::fprintf(stderr, "ff-replay-input: %zu joints: the firmware is not built for that N\n", n);
  return 2;
}
