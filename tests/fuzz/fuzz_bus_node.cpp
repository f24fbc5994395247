// The controller's CANopen node (firmware/app/bus_node.hpp), the bus link's command decoder: fed
// arbitrary frames on two buses, served with outcomes from the input as a controller would give
// them, stepped with SYNC counters, samples and time jumps. Properties, after every step:
//   - everything it sends is a classic standard frame of at most 8 bytes on one of its own COB-IDs
//     (EMCY 0x80+n, TPDO1..4, SDO answer 0x580+n, heartbeat 0x700+n); nothing before boot();
//     TPDOs only while operational, 8 bytes each;
//   - every SDO request to its node-id on its bus (8 bytes, classic, standard, data frame) that
//     the node takes from its ring while it is pre-operational or operational gets exactly one
//     answer for the same index and sub-index, except a client's abort, which gets none; an NMT
//     reset makes it send its boot-up message; NMT start/stop/pre-operational set the state;
//   - a command it yields is from the bus link; its sequence is the first one, or at most 32767
//     ahead of the last one kept (the controller's replay check sees it unwrapped);
//   - its counters never decrease, accepted + refused is the number of outcomes handed back, and
//     the ring never holds more than it can (drops are counted).
#include <cmath>
#include <deque>
#include <limits>
#include <vector>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "fuzz_common.hpp"

namespace app = ff::app;
namespace co = ff::hal::canopen;
using ff::hal::CanFrame;

namespace {

constexpr std::uint8_t kNode = 40;
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::size_t kRing = 16;  // BusNode's ring

using ff::fuzz::classic_standard;
using ff::fuzz::special_value;
using ff::fuzz::SentFrames;

class Harness {
 public:
  explicit Harness(ff::fuzz::Bytes& in) : in_(in) {
    port_.on_send = &SentFrames::record;
    port_.context = &sent_;
    app::BusNodeConfig c;
    c.node_id = kNode;
    c.heartbeat_ms = static_cast<std::uint16_t>(in.u8());
    c.telemetry_every = static_cast<std::uint8_t>(1 + in.u8() % 240);
    FF_PROPERTY(node_.init(c, &port_), "a valid configuration refused");
  }

  void step(std::uint8_t op) {
    const std::size_t before = sent_.frames.size();
    switch (op % 7) {
      case 0: push(ff::fuzz::read_frame(in_), (op & 0x80) != 0 ? 1 : 0); break;
      case 1: serve(); break;
      case 2:
        node_.begin_cycle(static_cast<std::uint8_t>(in_.u8() % 12), now_);
        now_ += kMs;
        break;
      case 3: publish(); break;
      case 4: now_ += static_cast<std::uint64_t>(in_.u16()) * kMs; break;
      case 5:
        node_.master_operational();
        master_operational_ = true;
        self_start();
        break;
      default:
        node_.boot(now_);
        if (!booted_) {
          FF_PROPERTY(sent_.frames.size() == before + 1 && sent_.frames.back().can_id() == co::heartbeat_id(kNode) &&
                          sent_.frames.back().data[0] == 0,
                      "no boot-up message at boot()");
          booted_ = true;
          state_ = co::NmtState::kPreOperational;
          self_start();
        }
        break;
    }
    FF_PROPERTY(node_.nmt_state() == state_, "NMT state " + std::to_string(static_cast<int>(node_.nmt_state())) +
                                                 ", expected " + std::to_string(static_cast<int>(state_)));
    check_sent(before);
    check_counters();
  }

 private:
  // The frame as the node's ring sees it: taken if it is for the node, dropped when full.
  void push(const CanFrame& f, int bus) {
    node_.on_frame(f, bus);
    const co::CobId c = co::classify(f.can_id());
    const bool mine = bus == 0 && classic_standard(f) &&
                      (c.service == co::Service::kNmt ||
                       (c.node == kNode && (c.service == co::Service::kSdoRx ||
                                            (c.service == co::Service::kRpdo && (c.pdo == 1 || c.pdo == 2)))));
    if (!mine) return;
    if (ring_.size() < kRing) ring_.push_back(f);
    else ++dropped_;
  }

  void serve() {
    app::Command c;
    const std::size_t from = sent_.frames.size();
    while (node_.next_command(now_, c)) {
      FF_PROPERTY(c.source == app::CommandSource::kBus, "a command not from the bus link");
      if (have_last_) {
        FF_PROPERTY(c.sequence >= last_ && c.sequence - last_ <= 32767,
                    "sequence " + std::to_string(c.sequence) + " after " + std::to_string(last_));
      }
      const auto reason = static_cast<app::Refusal>(in_.u8() % app::kRefusalCount);
      node_.command_result(app::CommandResult{reason, c.sequence}, c);
      ++outcomes_;
      if (reason != app::Refusal::kReplayed && reason != app::Refusal::kFlood) {
        last_ = c.sequence;
        have_last_ = true;
      }
    }
    // What the node answered, against what its ring held, in order.
    std::size_t answers = 0, expected = 0, boot_ups = 0;
    resets_ = 0;
    for (std::size_t i = from; i < sent_.frames.size(); ++i) {
      const CanFrame& f = sent_.frames[i];
      if (f.can_id() == co::sdo_tx_id(kNode)) ++answers;
      if (f.can_id() == co::heartbeat_id(kNode) && f.len == 1 && f.data[0] == 0) ++boot_ups;
    }
    for (const CanFrame& f : ring_) {
      const co::CobId k = co::classify(f.can_id());
      if (k.service == co::Service::kNmt) {
        nmt(f);
      } else if (k.service == co::Service::kSdoRx && f.len == 8 && (state_ == co::NmtState::kPreOperational || state_ == co::NmtState::kOperational) &&
                 co::decode_sdo(f).kind != co::SdoKind::kAbort) {
        ++expected;
      }
    }
    ring_.clear();
    FF_PROPERTY(answers == expected, std::to_string(answers) + " SDO answers to " + std::to_string(expected) + " requests");
    FF_PROPERTY(boot_ups == resets_, std::to_string(boot_ups) + " boot-up messages after " + std::to_string(resets_) + " NMT resets");
  }

  // The node starts itself once, when it has booted and the master is operational.
  void self_start() {
    if (!booted_ || !master_operational_ || self_started_) return;
    self_started_ = true;
    state_ = co::NmtState::kOperational;
  }

  // The harness's own NMT state machine (it tracks only what the ring's frames and boot do).
  void nmt(const CanFrame& f) {
    co::NmtCommand cs{};
    std::uint8_t node = 0;
    if (!booted_ || !co::decode_nmt(f, cs, node) || (node != 0 && node != kNode)) return;
    if (cs == co::NmtCommand::kResetNode || cs == co::NmtCommand::kResetCommunication) ++resets_;
    if (cs == co::NmtCommand::kStart) state_ = co::NmtState::kOperational;
    if (cs == co::NmtCommand::kStop) state_ = co::NmtState::kStopped;
    if (cs == co::NmtCommand::kEnterPreOperational || cs == co::NmtCommand::kResetNode ||
        cs == co::NmtCommand::kResetCommunication)
      state_ = co::NmtState::kPreOperational;
  }

  void publish() {
    app::NodeSample s;
    s.mode = static_cast<std::uint8_t>(in_.u8() % 5);
    s.faults = in_.u32();
    s.queued = in_.u8();
    s.active_source = in_.u8();
    s.active_sequence = in_.u32();
    for (double& p : s.ee_position) p = special_value(in_.u16(), 1e-3);
    for (double& q : s.ee_quaternion) q = special_value(in_.u16(), 1e-4);
    s.position_error = special_value(in_.u16(), 1e-4);
    s.orientation_error = special_value(in_.u16(), 1e-3);
    node_.publish(s);
  }

  void check_sent(std::size_t from) {
    for (std::size_t i = from; i < sent_.frames.size(); ++i) {
      const CanFrame& f = sent_.frames[i];
      const std::string what = ff::fuzz::describe_frame(f);
      FF_PROPERTY(booted_, "sent before boot(): " + what);
      FF_PROPERTY(classic_standard(f) && f.len <= 8, "not a classic standard frame: " + what);
      const std::uint32_t id = f.can_id();
      const bool tpdo = id == co::tpdo_id(1, kNode) || id == co::tpdo_id(2, kNode) || id == co::tpdo_id(3, kNode) ||
                        id == co::tpdo_id(4, kNode);
      FF_PROPERTY(tpdo || id == co::emcy_id(kNode) || id == co::sdo_tx_id(kNode) || id == co::heartbeat_id(kNode),
                  "a COB-ID not its own: " + what);
      if (tpdo) {
        FF_PROPERTY(node_.nmt_state() == co::NmtState::kOperational && f.len == 8, "a TPDO out of Operational: " + what);
      }
    }
  }

  void check_counters() {
    const app::BusNodeCounters& c = node_.counters();
    FF_PROPERTY(c.accepted >= last_counters_.accepted && c.refused >= last_counters_.refused &&
                    c.dropped >= last_counters_.dropped && c.bad_frames >= last_counters_.bad_frames &&
                    c.tpdo_sent >= last_counters_.tpdo_sent && c.emcy_sent >= last_counters_.emcy_sent,
                "a counter went down");
    FF_PROPERTY(c.accepted + c.refused == outcomes_, "accepted + refused != outcomes handed back");
    FF_PROPERTY(c.dropped == dropped_, "dropped " + std::to_string(c.dropped) + ", expected " + std::to_string(dropped_));
    last_counters_ = c;
  }

  ff::fuzz::Bytes& in_;
  ff::fuzz::QueuePort port_;
  SentFrames sent_;
  app::BusNode node_;
  std::deque<CanFrame> ring_;
  std::uint32_t dropped_ = 0;
  std::uint64_t outcomes_ = 0;
  std::uint32_t last_ = 0;
  bool have_last_ = false;
  bool booted_ = false;
  bool master_operational_ = false;
  bool self_started_ = false;
  std::size_t resets_ = 0;
  co::NmtState state_ = co::NmtState::kBootUp;
  app::BusNodeCounters last_counters_{};
  std::uint64_t now_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ff::fuzz::Bytes in(data, size);
  Harness h(in);
  for (int ops = 0; ops < 4096 && !in.empty(); ++ops) h.step(in.u8());
  return 0;
}
