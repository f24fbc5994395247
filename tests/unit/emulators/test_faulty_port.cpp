// The fault spec's names and checks, and FaultyPort (the frame-level faults) over a loopback port.
#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "ff/sim/faults/fault_spec.hpp"
#include "ff/sim/faults/faulty_port.hpp"
#include "loopback_port.hpp"

namespace ff::sim::test {
namespace {

constexpr std::uint64_t kMs = 1000000;
constexpr std::uint64_t kT0 = 1000 * kMs;  // frame 0 of the run

hal::CanFrame frame(std::uint32_t id, std::uint8_t len = 4, std::uint8_t fill = 0xA0) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t b = 0; b < len; ++b) f.data[b] = static_cast<std::uint8_t>(fill + b);
  return f;
}

std::uint32_t co_u32(const hal::CanFrame& f) { return hal::canopen::get_u32(f.data.data()); }

std::vector<std::uint32_t> ids(const std::vector<hal::CanFrame>& frames) {
  std::vector<std::uint32_t> out;
  for (const auto& f : frames) out.push_back(f.can_id());
  return out;
}

FaultSpec spec(FaultType t, double at_s, double duration_s = 0.0) {
  FaultSpec f;
  f.type = t;
  f.target = FaultTarget::kJoint;
  f.at_s = at_s;
  f.duration_s = duration_s;
  return f;
}

// ---------------------------------------------------------------- the spec

TEST(FaultSpec, EveryTypeNameRoundTrips) {
  const std::vector<std::string> names = {"drop_frames",     "delay_frames", "reorder_frames",   "corrupt_payload",
                                          "babbling_node",   "stuck_encoder", "drive_fault",     "leave_operation",
                                          "node_death",      "nav_dropout",  "nav_nan",          "bus_error_warning",
                                          "bus_error_passive", "bus_off",    "tx_timeout"};
  std::vector<FaultType> seen;
  for (const std::string& n : names) {
    FaultType t{};
    ASSERT_TRUE(parse_fault_type(n, t)) << n;
    EXPECT_EQ(std::string(to_string(t)), n);
    EXPECT_NE(std::string(fault_type_list()).find(n), std::string::npos) << n;
    for (const FaultType s : seen) EXPECT_NE(s, t) << n;
    seen.push_back(t);
  }
  FaultType t = FaultType::kNavNan;
  EXPECT_FALSE(parse_fault_type("drop-frames", t));
  EXPECT_FALSE(parse_fault_type("", t));
  EXPECT_EQ(t, FaultType::kNavNan);  // untouched
  EXPECT_TRUE(is_controller_fault(FaultType::kBusOff));
  EXPECT_FALSE(is_controller_fault(FaultType::kNodeDeath));
  EXPECT_TRUE(is_frame_fault(FaultType::kBabblingNode));
  EXPECT_FALSE(is_frame_fault(FaultType::kNodeDeath));
  EXPECT_STREQ(to_string(FaultTarget::kNavigation), "navigation");
}

TEST(FaultSpec, ValidationNamesTheKey) {
  struct Case {
    FaultSpec f;
    const char* key;
    const char* problem;
  };
  std::vector<Case> cases;
  auto add = [&](FaultType t, FaultTarget target, auto change, const char* key, const char* problem) {
    FaultSpec f = spec(t, 0.0);
    f.target = target;
    change(f);
    cases.push_back({f, key, problem});
  };
  add(FaultType::kDropFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.rate = 1.5; }, "rate", "must be in [0, 1]");
  add(FaultType::kDropFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.burst = -1; }, "burst", "must be >= 0");
  add(FaultType::kCorruptPayload, FaultTarget::kJoint, [](FaultSpec& f) { f.mask = 0; }, "mask", "must be != 0");
  add(FaultType::kDelayFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.delay_cycles = 0; }, "delay_cycles", "[1, 1000]");
  add(FaultType::kBabblingNode, FaultTarget::kJoint, [](FaultSpec& f) { f.can_id = 0x800; }, "can_id", "11-bit");
  add(FaultType::kBabblingNode, FaultTarget::kJoint, [](FaultSpec& f) { f.frames_per_cycle = 0; }, "frames_per_cycle", "[1, 32]");
  add(FaultType::kDriveFault, FaultTarget::kJoint, [](FaultSpec& f) { f.emcy_code = 0; }, "emcy_code", "!= 0");
  add(FaultType::kDropFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.at_s = -1; }, "at", ">= 0");
  add(FaultType::kDropFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.duration_s = -1; }, "duration", ">= 0");
  add(FaultType::kBusOff, FaultTarget::kJoint, [](FaultSpec&) {}, "node", "must name node 'firmware'");
  add(FaultType::kDropFrames, FaultTarget::kFirmware, [](FaultSpec&) {}, "node", "joint");
  add(FaultType::kNavNan, FaultTarget::kJoint, [](FaultSpec&) {}, "node", "'navigation'");
  add(FaultType::kStuckEncoder, FaultTarget::kNavigation, [](FaultSpec&) {}, "node", "joint");
  add(FaultType::kDropFrames, FaultTarget::kJoint, [](FaultSpec& f) { f.joint = -1; }, "node", ">= 0");
  for (const Case& c : cases) {
    std::string key, problem;
    EXPECT_FALSE(validate_fault(c.f, key, problem)) << to_string(c.f.type);
    EXPECT_EQ(key, c.key) << to_string(c.f.type);
    EXPECT_NE(problem.find(c.problem), std::string::npos) << problem;
  }
  std::string key, problem;
  FaultSpec ok = spec(FaultType::kBusOff, 1.0);
  ok.target = FaultTarget::kFirmware;
  EXPECT_TRUE(validate_fault(ok, key, problem)) << key << ": " << problem;
  ok = spec(FaultType::kNodeDeath, 1.0);
  ok.target = FaultTarget::kNavigation;
  EXPECT_TRUE(validate_fault(ok, key, problem)) << key << ": " << problem;
  EXPECT_EQ(fault_start_ns(spec(FaultType::kDropFrames, 0.0015, 0.002)), 1500000u);
  EXPECT_EQ(fault_end_ns(spec(FaultType::kDropFrames, 0.0015, 0.002)), 3500000u);
  EXPECT_EQ(fault_end_ns(spec(FaultType::kDropFrames, 0.0015)), 0u);
}

// ---------------------------------------------------------------- FaultyPort

class FaultyPortTest : public ::testing::Test {
 protected:
  void make(std::vector<FaultSpec> faults) {
    faults_ = std::move(faults);
    port_ = std::make_unique<FaultyPort>(inner_, faults_);
    port_->start(kT0);
  }
  // Cycle k: begin_cycle at t0 + k ms, the node sends `frames`, end_cycle; what reached the bus.
  std::vector<hal::CanFrame> cycle(int k, const std::vector<hal::CanFrame>& frames) {
    port_->begin_cycle(kT0 + static_cast<std::uint64_t>(k) * kMs);
    for (const auto& f : frames) EXPECT_EQ(port_->send(f), hal::Status::kOk);
    port_->end_cycle();
    return inner_.take();
  }
  LoopbackPort inner_;
  std::vector<FaultSpec> faults_;
  std::unique_ptr<FaultyPort> port_;
};

TEST_F(FaultyPortTest, NothingBeforeStartOrBeforeAtAndEverythingPassesUnchanged) {
  faults_ = {spec(FaultType::kDropFrames, 0.0)};
  port_ = std::make_unique<FaultyPort>(inner_, faults_);
  // Not started: the fault at 0 s is not active.
  port_->begin_cycle(kT0 + 5 * kMs);
  const hal::CanFrame f = frame(0x181, 6);
  EXPECT_EQ(port_->send(f), hal::Status::kOk);
  auto out = inner_.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(bytes(out[0]), bytes(f));
  EXPECT_FALSE(port_->records()[0].started);
  // receive() passes through.
  inner_.rx.push_back(frame(0x080, 1));
  hal::CanFrame r;
  ASSERT_TRUE(port_->receive(r));
  EXPECT_EQ(r.can_id(), 0x080u);
  EXPECT_FALSE(port_->receive(r));

  make({spec(FaultType::kDropFrames, 0.003)});
  EXPECT_EQ(cycle(0, {f, f}).size(), 2u);
  EXPECT_EQ(cycle(2, {f}).size(), 1u);
  EXPECT_EQ(cycle(3, {f}).size(), 0u);  // from t0 + 3 ms on
  EXPECT_TRUE(port_->records()[0].started);
  EXPECT_EQ(port_->records()[0].start_ns, kT0 + 3 * kMs);
}

TEST_F(FaultyPortTest, DropAllInAWindowThenResume) {
  make({spec(FaultType::kDropFrames, 0.002, 0.003)});  // rate 1 by default
  const hal::CanFrame a = frame(0x182), b = frame(0x282);
  EXPECT_EQ(cycle(1, {a, b}).size(), 2u);
  EXPECT_EQ(cycle(2, {a, b}).size(), 0u);
  EXPECT_EQ(cycle(3, {a, b}).size(), 0u);
  EXPECT_EQ(cycle(4, {a}).size(), 0u);
  EXPECT_EQ(cycle(5, {a, b}).size(), 2u);  // ends at t0 + 5 ms
  const FaultRecord& r = port_->records()[0];
  EXPECT_TRUE(r.ended);
  EXPECT_EQ(r.start_ns, kT0 + 2 * kMs);
  EXPECT_EQ(r.end_ns, kT0 + 5 * kMs);
  EXPECT_EQ(r.frames, 5u);
}

TEST_F(FaultyPortTest, DropAtARateIsSeededAndRepeatable) {
  FaultSpec f = spec(FaultType::kDropFrames, 0.0);
  f.rate = 0.3;
  f.seed = 42;
  make({f});
  port_->begin_cycle(kT0);
  std::vector<bool> passed;
  constexpr int kFrames = 20000;
  for (int i = 0; i < kFrames; ++i) {
    port_->send(frame(0x181));
    passed.push_back(!inner_.take().empty());
  }
  const double dropped = static_cast<double>(port_->records()[0].frames) / kFrames;
  EXPECT_NEAR(dropped, 0.3, 0.015);  // 3.4 sigma of a binomial(20000, 0.3)
  // The same seed drops the same frames; another seed does not.
  auto pattern = [&](std::uint64_t seed) {
    FaultSpec g = f;
    g.seed = seed;
    LoopbackPort inner;
    std::vector<FaultSpec> v{g};
    FaultyPort p(inner, v);
    p.start(kT0);
    p.begin_cycle(kT0);
    std::vector<bool> out;
    for (int i = 0; i < kFrames; ++i) {
      p.send(frame(0x181));
      out.push_back(!inner.take().empty());
    }
    return out;
  };
  EXPECT_EQ(pattern(42), passed);
  EXPECT_NE(pattern(43), passed);
  // Rate 0 drops nothing.
  f.rate = 0.0;
  make({f});
  port_->begin_cycle(kT0);
  for (int i = 0; i < 1000; ++i) port_->send(frame(0x181));
  EXPECT_EQ(inner_.take().size(), 1000u);
}

TEST_F(FaultyPortTest, BurstDropsTheFirstFramesThenEnds) {
  FaultSpec f = spec(FaultType::kDropFrames, 0.001);
  f.burst = 3;
  make({f});
  const hal::CanFrame a = frame(0x183), b = frame(0x283);
  EXPECT_EQ(cycle(0, {a, b}).size(), 2u);
  EXPECT_EQ(cycle(1, {a, b}).size(), 0u);
  const auto out = cycle(2, {a, b});  // the third frame dropped, the fourth passes
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x283u);
  EXPECT_EQ(cycle(3, {a, b}).size(), 2u);
  const FaultRecord& r = port_->records()[0];
  EXPECT_EQ(r.frames, 3u);
  EXPECT_TRUE(r.ended);
  EXPECT_EQ(r.end_ns, kT0 + 2 * kMs);
}

TEST_F(FaultyPortTest, DelayByWholeCyclesKeepsOrder) {
  FaultSpec f = spec(FaultType::kDelayFrames, 0.001, 0.002);
  f.delay_cycles = 2;
  make({f});
  const hal::CanFrame a = frame(0x181, 2, 0x10), b = frame(0x281, 2, 0x20), c = frame(0x181, 2, 0x30),
                      d = frame(0x181, 2, 0x40), e = frame(0x181, 2, 0x50);
  EXPECT_EQ(cycle(0, {a}).size(), 1u);
  EXPECT_TRUE(cycle(1, {a, b}).empty());  // held
  EXPECT_TRUE(cycle(2, {c}).empty());
  EXPECT_EQ(port_->delayed_pending(), 3u);
  // Cycle 3: the fault has ended; cycle 1's frames come out, d queues behind cycle 2's frame c.
  auto out = cycle(3, {d});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(bytes(out[0]), bytes(a));
  EXPECT_EQ(bytes(out[1]), bytes(b));
  out = cycle(4, {e});
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(bytes(out[0]), bytes(c));
  EXPECT_EQ(bytes(out[1]), bytes(d));
  EXPECT_EQ(bytes(out[2]), bytes(e));  // the queue is empty again: e goes straight out
  EXPECT_EQ(port_->delayed_pending(), 0u);
  EXPECT_EQ(port_->records()[0].frames, 3u);
}

TEST_F(FaultyPortTest, ReorderReversesTheFramesOfACycle) {
  make({spec(FaultType::kReorderFrames, 0.001, 0.001)});
  const hal::CanFrame a = frame(0x181), b = frame(0x281), c = frame(0x701, 1);
  EXPECT_EQ(ids(cycle(0, {a, b, c})), (std::vector<std::uint32_t>{0x181, 0x281, 0x701}));
  EXPECT_EQ(ids(cycle(1, {a, b, c})), (std::vector<std::uint32_t>{0x701, 0x281, 0x181}));
  EXPECT_EQ(ids(cycle(2, {a, b, c})), (std::vector<std::uint32_t>{0x181, 0x281, 0x701}));
  EXPECT_EQ(port_->records()[0].frames, 3u);
}

TEST_F(FaultyPortTest, CorruptXorsOneByteWithTheMask) {
  FaultSpec f = spec(FaultType::kCorruptPayload, 0.0);
  f.mask = 0x81;
  f.seed = 7;
  make({f});
  port_->begin_cycle(kT0);
  std::vector<int> hits(8, 0);
  for (int i = 0; i < 800; ++i) {
    const hal::CanFrame in = frame(0x182, 8, static_cast<std::uint8_t>(i));
    port_->send(in);
    const auto out = inner_.take();
    ASSERT_EQ(out.size(), 1u);
    int changed = 0;
    for (std::size_t b = 0; b < 8; ++b) {
      if (out[0].data[b] != in.data[b]) {
        ++changed;
        ++hits[b];
        EXPECT_EQ(out[0].data[b] ^ in.data[b], 0x81);
      }
    }
    EXPECT_EQ(changed, 1);
  }
  for (int b = 0; b < 8; ++b) EXPECT_GT(hits[static_cast<std::size_t>(b)], 50) << b;  // ~100 each
  // An empty frame has nothing to corrupt.
  port_->send(frame(0x182, 0));
  EXPECT_EQ(inner_.take().size(), 1u);
  EXPECT_EQ(port_->records()[0].frames, 800u);
}

TEST_F(FaultyPortTest, BabbleFloodsAheadOfTheNodesFramesAtEverySync) {
  FaultSpec f = spec(FaultType::kBabblingNode, 0.001);
  f.can_id = 0x001;
  f.frames_per_cycle = 4;
  make({f});
  EXPECT_EQ(ids(cycle(0, {frame(0x181)})), (std::vector<std::uint32_t>{0x181}));
  auto out = cycle(1, {frame(0x181)});
  EXPECT_EQ(ids(out), (std::vector<std::uint32_t>{0x001, 0x001, 0x001, 0x001, 0x181}));
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(out[i].len, 8);
    EXPECT_EQ(co_u32(out[i]), i);
  }
  out = cycle(2, {});
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(co_u32(out[0]), 4u);  // a running count
  EXPECT_EQ(port_->records()[0].frames, 8u);
}

TEST_F(FaultyPortTest, NodeDeathSendsNothingButStillReceives) {
  make({spec(FaultType::kNodeDeath, 0.001, 0.002)});
  EXPECT_FALSE(port_->silent());
  EXPECT_EQ(cycle(0, {frame(0x181), frame(0x701, 1)}).size(), 2u);
  EXPECT_TRUE(cycle(1, {frame(0x181), frame(0x701, 1)}).empty());
  EXPECT_TRUE(port_->silent());
  EXPECT_TRUE(port_->node_death_active());
  inner_.rx.push_back(frame(0x080, 1));
  hal::CanFrame r;
  EXPECT_TRUE(port_->receive(r));
  EXPECT_TRUE(cycle(2, {frame(0x181)}).empty());
  EXPECT_EQ(cycle(3, {frame(0x181)}).size(), 1u);  // resumes at at + duration
  EXPECT_FALSE(port_->silent());
  EXPECT_EQ(port_->records()[0].frames, 3u);
  // Nav dropout silences too, but is no node death (no brake).
  FaultSpec dropout = spec(FaultType::kNavDropout, 0.0);
  dropout.target = FaultTarget::kNavigation;
  make({dropout});
  EXPECT_TRUE(cycle(0, {frame(0x1A0, 8)}).empty());
  EXPECT_TRUE(port_->silent());
  EXPECT_FALSE(port_->node_death_active());
}

TEST_F(FaultyPortTest, RefusesFaultsThatAreNotOnFramesAndBadSpecs) {
  std::vector<FaultSpec> v{spec(FaultType::kStuckEncoder, 0.0)};
  EXPECT_THROW(FaultyPort(inner_, v), std::invalid_argument);
  v = {spec(FaultType::kDropFrames, 0.0)};
  v[0].rate = 2.0;
  try {
    FaultyPort p(inner_, v);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rate: must be in [0, 1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ff::sim::test
