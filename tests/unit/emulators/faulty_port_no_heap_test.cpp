// FaultyPort allocates only at construction: send(), begin_cycle() and end_cycle() with every
// frame-level fault active make no allocation (the replaced allocator counts them).
#include <gtest/gtest.h>

#include <vector>

#include "counting_allocator.hpp"
#include "ff/sim/faults/faulty_port.hpp"

namespace ff::sim::test {
namespace {

// A port that keeps nothing (a LoopbackPort's vectors would allocate).
class SinkPort final : public hal::CanPort {
 public:
  hal::Status send(const hal::CanFrame& f) override {
    ++sent;
    checksum += f.can_id() + f.data[0];
    return hal::Status::kOk;
  }
  bool receive(hal::CanFrame&) override { return false; }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }
  long sent = 0;
  unsigned long checksum = 0;

 private:
  hal::CanCounters counters_;
};

TEST(FaultyPortNoHeap, EveryFrameFaultActiveWithoutAllocation) {
  std::vector<FaultSpec> faults(5);
  faults[0].type = FaultType::kDropFrames;
  faults[0].rate = 0.2;
  faults[1].type = FaultType::kDelayFrames;
  faults[1].delay_cycles = 3;
  faults[2].type = FaultType::kReorderFrames;
  faults[3].type = FaultType::kCorruptPayload;
  faults[3].rate = 0.5;
  faults[4].type = FaultType::kBabblingNode;
  faults[4].frames_per_cycle = 4;
  SinkPort sink;
  FaultyPort port(sink, faults);
  port.start(0);
  hal::CanFrame f;
  f.id = 0x181;
  f.len = 6;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 2000; ++k) {
    port.begin_cycle(static_cast<std::uint64_t>(k) * 1000000u);
    for (int i = 0; i < 5; ++i) {
      f.data[0] = static_cast<std::uint8_t>(i);
      port.send(f);
    }
    port.end_cycle();
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(sink.sent, 2000 * 4);  // the babble alone is 4 per cycle; the node's frames got through too
  EXPECT_GT(port.records()[0].frames, 1500u);  // ~20 % of 10000 dropped
  EXPECT_EQ(port.overflows(), 0u);
}

}  // namespace
}  // namespace ff::sim::test
