// The simulator's CANopen slave side (sim/drives/canopen_slave.*, cia402_drive.*): a CiA 402 drive
// emulator (node 1) fed arbitrary frames, stepped as a runner steps it (process_rx up to each SYNC,
// publish() after it, tick()), with measurements, time jumps and injected faults from the input.
// Properties, after every frame or step:
//   - every SDO request addressed to the node (while it is booted and not stopped) gets exactly one
//     answer, from 0x580 + n, for the same index and sub-index; an SDO abort from the client or a
//     frame of the wrong length gets none; a statusword upload agrees with the power state;
//   - an NMT reset (node or communication) addressed to the node makes it send its boot-up
//     message; start/stop/pre-operational put it in that state;
//   - everything it sends is a classic standard frame of at most 8 bytes; nothing before boot();
//     process data (anything but its heartbeat, EMCY and SDO answers) only while operational and
//     never on a CAN-ID that CiA 301 restricts (NMT 0x000, 0x001-0x07F, 0x101-0x180, the SDO,
//     heartbeat and LSS ranges), where it would pose as another service;
//   - the statusword decodes to the drive's state; the demand is finite; its counters never
//     decrease.
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "ff/hal/canopen/protocol.hpp"
#include "ff/sim/drives/cia402_drive.hpp"
#include "fuzz_common.hpp"

namespace co = ff::hal::canopen;
using ff::hal::CanFrame;
using ff::fuzz::describe_frame;

namespace {

constexpr std::uint8_t kNode = 1;
constexpr std::uint64_t kMs = 1'000'000;

bool restricted_can_id(std::uint32_t id) {  // CiA 301, Table 3 "restricted CAN-IDs"
  return id == 0x000 || (id >= 0x001 && id <= 0x07F) || (id >= 0x101 && id <= 0x180) || (id >= 0x581 && id <= 0x5FF) ||
         (id >= 0x601 && id <= 0x67F) || (id >= 0x6E0 && id <= 0x6FF) || (id >= 0x701 && id <= 0x77F) ||
         (id >= 0x780 && id <= 0x7FF);
}

using ff::fuzz::classic_standard;
using ff::fuzz::special_value;
using ff::fuzz::SentFrames;

class Harness {
 public:
  explicit Harness(bool encoder_velocity) {
    ff::sim::Cia402DriveConfig c;
    c.node_id = kNode;
    c.velocity_feedback = encoder_velocity ? ff::sim::VelocityFeedback::kEncoderDifference : ff::sim::VelocityFeedback::kQuantized;
    port_.on_send = &SentFrames::record;
    port_.context = &sent_;
    drive_.emplace(port_, c);
  }

  void boot() {
    drive_->boot(now_);
    check_sent_from(0);
    FF_PROPERTY(!sent_.frames.empty() && sent_.frames.back().id == co::heartbeat_id(kNode) &&
                    sent_.frames.back().data[0] == 0x00,
                "no boot-up message at boot()");
    check_state();
  }

  // One frame, handled completely (SYNC by SYNC, with a publish after each).
  void frame(const CanFrame& f) {
    const std::size_t before = sent_.frames.size();
    const bool booted = drive_->booted();
    const co::NmtState nmt = drive_->nmt_state();
    const bool sdo_request = booted && nmt != co::NmtState::kStopped && classic_standard(f) &&
                             f.can_id() == co::sdo_rx_id(kNode) && f.len == 8;
    const bool answer_expected = sdo_request && f.data[0] != co::sdo::kAbort;
    co::NmtCommand cs{};
    std::uint8_t target = 0;
    const bool nmt_for_us = booted && classic_standard(f) && co::decode_nmt(f, cs, target) && (target == 0 || target == kNode);

    port_.push(f);
    while (drive_->process_rx(now_)) drive_->publish(sample_, now_);
    const auto what = [&f] { return describe_frame(f); };
    check_sent_from(before);

    std::size_t answers = 0, bootups = 0;
    const CanFrame* answer = nullptr;
    for (std::size_t i = before; i < sent_.frames.size(); ++i) {
      const CanFrame& s = sent_.frames[i];
      if (s.can_id() == co::sdo_tx_id(kNode)) {
        ++answers;
        answer = &s;
      }
      if (s.can_id() == co::heartbeat_id(kNode) && s.len == 1 && s.data[0] == 0x00) ++bootups;
    }
    FF_PROPERTY(answers == (answer_expected ? 1u : 0u),
                what() + ": " + std::to_string(answers) + " SDO answers, expected " + std::to_string(answer_expected));
    if (answer != nullptr) {
      FF_PROPERTY(std::memcmp(&answer->data[1], &f.data[1], 3) == 0, what() + " answered for another object: " + describe_frame(*answer));
      const co::SdoMessage a = co::decode_sdo(*answer);
      FF_PROPERTY(a.kind == co::SdoKind::kUploadReply || a.kind == co::SdoKind::kDownloadReply || a.kind == co::SdoKind::kAbort,
                  what() + " answered with " + describe_frame(*answer));
      if (f.data[0] == co::sdo::kUploadRequest && a.kind == co::SdoKind::kUploadReply && a.index == co::object::kStatusword &&
          a.sub == 0) {
        FF_PROPERTY(co::decode_statusword(static_cast<std::uint16_t>(a.value)) == drive_->drive_state(),
                    "statusword upload " + ff::fuzz::hex(a.value) + " in state " + co::to_string(drive_->drive_state()));
      }
    }
    if (nmt_for_us) {
      switch (cs) {
        case co::NmtCommand::kStart: FF_PROPERTY(drive_->nmt_state() == co::NmtState::kOperational, what()); break;
        case co::NmtCommand::kStop: FF_PROPERTY(drive_->nmt_state() == co::NmtState::kStopped, what()); break;
        case co::NmtCommand::kEnterPreOperational:
          FF_PROPERTY(drive_->nmt_state() == co::NmtState::kPreOperational, what());
          break;
        case co::NmtCommand::kResetNode:
        case co::NmtCommand::kResetCommunication:
          FF_PROPERTY(bootups == 1 && drive_->nmt_state() == co::NmtState::kPreOperational, what() + ": no boot-up message");
          break;
      }
    }
    check_state();
  }

  void publish(std::uint16_t p, std::uint16_t v, std::uint16_t t) {
    sample_.position = special_value(p, 1e-3);
    sample_.velocity = special_value(v, 1e-4);
    sample_.torque = special_value(t, 1e-2);
    const std::size_t before = sent_.frames.size();
    drive_->publish(sample_, now_);
    check_sent_from(before);
    check_state();
  }

  void tick(std::uint64_t dt_ns) {
    now_ += dt_ns;
    const std::size_t before = sent_.frames.size();
    drive_->tick(now_);
    check_sent_from(before);
    check_state();
  }

  void fault(std::uint16_t code) {
    const std::size_t before = sent_.frames.size();
    drive_->inject_fault(code);
    check_sent_from(before);
    check_state();
  }

 private:
  void check_sent_from(std::size_t from) {
    for (std::size_t i = from; i < sent_.frames.size(); ++i) {
      const CanFrame& s = sent_.frames[i];
      const auto what = [&s] { return "sent " + describe_frame(s); };
      FF_PROPERTY(drive_->booted(), what() + " before boot()");
      FF_PROPERTY(classic_standard(s) && s.len <= 8, what());
      const std::uint32_t id = s.can_id();
      if (id == co::heartbeat_id(kNode)) {
        FF_PROPERTY(s.len == 1 && (s.data[0] == 0x00 || s.data[0] == 0x04 || s.data[0] == 0x05 || s.data[0] == 0x7F), what());
      } else if (id == co::emcy_id(kNode) || id == co::sdo_tx_id(kNode)) {
        FF_PROPERTY(s.len == 8, what());
      } else {
        FF_PROPERTY(drive_->operational(), what() + " while not operational");
        FF_PROPERTY(!restricted_can_id(id), what() + ": process data on a restricted CAN-ID (CiA 301)");
        FF_PROPERTY(id != co::kSyncId, what() + ": process data on the SYNC CAN-ID");
      }
    }
    // Bounded work: a frame or a step makes a handful of frames, not a flood.
    FF_PROPERTY(sent_.frames.size() - from <= 16, std::to_string(sent_.frames.size() - from) + " frames in one step");
  }

  void check_state() {
    const ff::sim::SlaveCounters& c = drive_->counters();
    const std::uint64_t now[] = {c.frames_received, c.frames_ignored, c.tx_refused, c.syncs, c.sdo_requests, c.sdo_aborts,
                                 c.heartbeats, c.emcys, c.rpdos, c.rpdo_errors, c.tpdos};
    for (std::size_t i = 0; i < std::size(now); ++i)
      FF_PROPERTY(now[i] >= last_[i], "slave counter " + std::to_string(i) + " decreased");
    std::memcpy(last_, now, sizeof(now));
    FF_PROPERTY(co::decode_statusword(drive_->statusword()) == drive_->drive_state(),
                "statusword " + ff::fuzz::hex(drive_->statusword()) + " in state " + co::to_string(drive_->drive_state()));
    FF_PROPERTY(std::isfinite(drive_->demand().value), "non-finite demand");
    FF_PROPERTY(drive_->rated_torque_mnm() > 0, "rated torque 0");
  }

  ff::fuzz::QueuePort port_;
  SentFrames sent_;
  std::optional<ff::sim::Cia402Drive> drive_;
  ff::sim::JointSample sample_{};
  std::uint64_t now_ = 0;
  std::uint64_t last_[11] = {};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ff::fuzz::Bytes in(data, size);
  const std::uint8_t head = in.u8();
  Harness h((head & 0x01u) != 0);
  if ((head & 0x02u) == 0) h.boot();  // else: frames before boot() are discarded
  bool booted = (head & 0x02u) == 0;
  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    switch (op & 0x07u) {
      case 0: case 1: case 2: case 3: h.frame(ff::fuzz::read_frame(in)); break;
      case 4: {
        const std::uint16_t p = in.u16(), v = in.u16(), t = in.u16();
        h.publish(p, v, t);
        break;
      }
      case 5: h.tick(static_cast<std::uint64_t>(in.u16()) * 10'000u); break;
      case 6: h.fault(in.u16()); break;
      case 7:
        if (!booted) {
          h.boot();
          booted = true;
        } else {
          h.tick(static_cast<std::uint64_t>(in.u16()) * kMs);
        }
        break;
    }
  }
  return 0;
}
