// The CANopen encode and decode of one cycle: CanopenMaster<N>::begin_cycle (SYNC) + poll (decode
// the TPDOs and navigation frames due at this SYNC counter) + read (the executive's measurement) +
// write (encode the RPDO1s), over an in-memory CanPort with the cycle's frames pre-queued. The
// drive and navigation emulators on the virtual bus would time the simulator, not the master.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <memory>
#include <vector>

#include "bench_common.hpp"
#include "bench_registry.hpp"
#include "ff/firmware/canopen/master.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"

namespace ff::bench {
namespace {

namespace co = hal::canopen;

// Receives from a caller-owned array (set per cycle in O(1)); keeps what was sent in a fixed buffer.
class MemoryCanPort final : public hal::CanPort {
 public:
  static constexpr std::size_t kSentCapacity = 64;
  hal::Status send(const hal::CanFrame& f) override {
    sent_[sent_count_ < kSentCapacity ? sent_count_ : kSentCapacity - 1] = f;
    if (sent_count_ < kSentCapacity) ++sent_count_;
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

  void queue(const hal::CanFrame* frames, std::size_t count) {
    rx_ = frames;
    rx_count_ = count;
    rx_next_ = 0;
  }
  [[nodiscard]] std::size_t sent_count() const { return sent_count_; }
  [[nodiscard]] const hal::CanFrame& sent(std::size_t i) const { return sent_[i]; }
  void clear_sent() { sent_count_ = 0; }

 private:
  const hal::CanFrame* rx_ = nullptr;
  std::size_t rx_count_ = 0, rx_next_ = 0;
  std::array<hal::CanFrame, kSentCapacity> sent_{};
  std::size_t sent_count_ = 0;
  hal::CanCounters counters_{};
};

// Just enough of N drives and the navigation node to take the master through start-up: boot-up on
// NMT reset, every SDO download acknowledged, 0x1000 and 0x6041 uploaded, the CiA 402 walk.
template <int N>
class ScriptedNodes {
 public:
  ScriptedNodes() { state_.fill(co::DriveState::kSwitchOnDisabled); }
  void answer(const hal::CanFrame& f, std::vector<hal::CanFrame>& replies) {
    const co::CobId c = co::classify(f.can_id());
    if (c.service == co::Service::kNmt) {
      co::NmtCommand cs{};
      std::uint8_t node = 0;
      if (co::decode_nmt(f, cs, node) && cs == co::NmtCommand::kResetCommunication) {
        for (int j = 0; j < N; ++j) replies.push_back(co::encode_heartbeat(joint_node(j), co::NmtState::kBootUp));
        replies.push_back(co::encode_heartbeat(co::kNavNode, co::NmtState::kBootUp));
      }
      return;
    }
    if (c.service != co::Service::kSdoRx) return;
    const co::SdoMessage m = co::decode_sdo(f);
    const int j = c.node - co::kFirstJointNode;
    const bool drive = j >= 0 && j < N;
    if (m.kind == co::SdoKind::kDownloadRequest) {
      if (drive && m.index == co::object::kControlword) state_[static_cast<std::size_t>(j)] = next_state(m.value);
      replies.push_back(co::encode_sdo_download_reply(c.node, m.index, m.sub));
    } else if (m.kind == co::SdoKind::kUploadRequest) {
      std::uint32_t value = 0;
      if (m.index == co::object::kDeviceType) value = drive ? co::kDeviceTypeDrive : 0;
      if (m.index == co::object::kStatusword && drive) value = co::statusword_for(state_[static_cast<std::size_t>(j)]);
      replies.push_back(co::encode_sdo_upload_reply(c.node, m.index, m.sub, value, m.index == co::object::kStatusword ? 2 : 4));
    }
  }

 private:
  static std::uint8_t joint_node(int j) { return static_cast<std::uint8_t>(co::kFirstJointNode + j); }
  static co::DriveState next_state(std::uint32_t controlword) {
    switch (controlword) {
      case co::controlword::kShutdown: return co::DriveState::kReadyToSwitchOn;
      case co::controlword::kSwitchOn: return co::DriveState::kSwitchedOn;
      case co::controlword::kEnableOperation: return co::DriveState::kOperationEnabled;
      default: return co::DriveState::kSwitchOnDisabled;
    }
  }
  std::array<co::DriveState, N> state_{};
};

// The frames the nodes send after SYNC counter c (1..10), as the emulators do (profile.hpp).
template <int N>
struct CycleFrames {
  static constexpr std::size_t kMax = N + N + co::kNavFrames + 1;
  std::array<std::array<hal::CanFrame, kMax>, co::kSyncCounterOverflow + 1> frames{};
  std::array<std::size_t, co::kSyncCounterOverflow + 1> count{};

  CycleFrames() {
    for (int c = 1; c <= co::kSyncCounterOverflow; ++c) {
      auto& set = frames[static_cast<std::size_t>(c)];
      std::size_t& n = count[static_cast<std::size_t>(c)];
      for (int j = 0; j < N; ++j) {
        const auto node = static_cast<std::uint8_t>(co::kFirstJointNode + j);
        hal::CanFrame f;
        f.id = co::tpdo_id(1, node);
        f.len = co::kTpdo1Length;
        co::put_i32(&f.data[0], 1000000 * (j + 1) * ((j % 2) ? -1 : 1));  // 0.01·(j+1) rad/s
        co::put_u16(&f.data[4], co::statusword_for(co::DriveState::kOperationEnabled));
        set[n++] = f;
        if (c == co::tpdo2_counter(j)) {  // the master's schedule, wrapped into 1..10
          hal::CanFrame p;
          p.id = co::tpdo_id(2, node);
          p.len = co::kTpdo2Length;
          co::put_i32(&p.data[0], 100000 * (j + 1));
          co::put_i16(&p.data[4], static_cast<std::int16_t>(-12 * (j + 1)));
          set[n++] = p;
        }
      }
      const int nav = c - co::kNavFirstCounter;
      if (nav >= 0 && nav < co::kNavFrames) {
        hal::CanFrame f;
        f.id = co::nav_frame_id(nav);
        f.len = co::kNavFrameLength[nav];
        for (std::size_t b = 0; b < 6; ++b) f.data[b] = static_cast<std::uint8_t>(0x11 * (b + 1) + nav);
        if (nav < 3) {
          co::put_i32(&f.data[0], 120000 + nav);
          co::put_i32(&f.data[4], 1 << 20);  // small quaternion components
        } else {
          f.data[6] = 7;  // sample counter, the same in frames 3 and 4
          if (nav == 3) f.data[7] = 0;  // flags
        }
        set[n++] = f;
      }
    }
  }
};

template <typename T>
void touch(T& x) {
  benchmark::DoNotOptimize(&x);
  benchmark::ClobberMemory();
}

// The master brought to Operational by the scripted nodes, then cycled until every measurement
// has arrived once.
template <int N>
class CanFixture {
 public:
  CanFixture() : master_(port_, canopen::MasterConfig{}) {  // CSV: an RPDO1 per joint every cycle
    ScriptedNodes<N> nodes;
    std::vector<hal::CanFrame> replies, pending;
    for (int k = 0; k < 20000 && master_.phase() != canopen::MasterPhase::kOperational; ++k, now_ += kMs) {
      port_.queue(pending.data(), pending.size());
      master_.poll(now_);
      replies.clear();
      for (std::size_t i = 0; i < port_.sent_count(); ++i) nodes.answer(port_.sent(i), replies);
      port_.clear_sent();
      pending.swap(replies);
    }
    if (master_.phase() != canopen::MasterPhase::kOperational) {
      char text[160];
      canopen::describe(master_.fault(), text, sizeof text);
      die(std::string("canopen benchmark: the master did not start: ") + text);
    }
    for (int i = 0; i < N; ++i) command_[static_cast<std::size_t>(i)] = 0.001 * (i + 1);
    for (int k = 0; k < 2 * co::kSyncCounterOverflow; ++k) one_cycle();
  }

  // One cycle: SYNC, decode what the nodes sent after it, the executive's read and write.
  void one_cycle() {
    master_.begin_cycle(now_);
    const auto c = static_cast<std::size_t>(master_.sync_counter());
    port_.queue(cycle_.frames[c].data(), cycle_.count[c]);
    master_.poll(now_);
    (void)master_.read(std::span<hal::JointMeasurement>(joints_));
    (void)master_.read(nav_);
    (void)master_.write(hal::CommandMode::kVelocity, std::span<const double>(command_));
    port_.clear_sent();
    now_ += kMs;
    touch(joints_);
    touch(nav_);
  }

  [[nodiscard]] int healthy_joints() const {
    int n = 0;
    for (const auto& j : joints_) n += j.health == hal::JointHealth::kOk ? 1 : 0;
    return n;
  }
  [[nodiscard]] double frames_per_cycle() const {
    int n = 0;
    for (int c = 1; c <= co::kSyncCounterOverflow; ++c) n += static_cast<int>(cycle_.count[static_cast<std::size_t>(c)]) + 1 + N;
    return n / static_cast<double>(co::kSyncCounterOverflow);
  }

 private:
  static constexpr std::uint64_t kMs = 1'000'000;
  MemoryCanPort port_;
  canopen::CanopenMaster<N> master_;
  const CycleFrames<N> cycle_;
  std::uint64_t now_ = 0;
  std::array<hal::JointMeasurement, N> joints_{};
  hal::BaseNavState nav_{};
  std::array<double, N> command_{};
};

template <int N>
void register_can() {
  static CanFixture<N> f;
  std::printf("canopen N=%d: %.1f frames per cycle on average (SYNC, TPDOs, navigation, RPDO1s); %d of %d joints healthy\n",
              N, f.frames_per_cycle(), f.healthy_joints(), N);
  CanFixture<N>* p = &f;
  add_piece("canopen/cycle/N=" + std::to_string(N), [p] { p->one_cycle(); });
}

}  // namespace

void register_can_benchmarks() {
  register_can<3>();
  register_can<7>();
}

}  // namespace ff::bench
