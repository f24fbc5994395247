// The in-process virtual CAN bus: arbitration, timing, delivery, queues, filters, trace.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include "ff/hal/sim/virtual_can_bus.hpp"

namespace ff::hal::sim {
namespace {

using canopen::StuffingModel;

CanFrame frame(std::uint32_t id, std::uint8_t len = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(i + 1);
  return f;
}

VirtualCanBusConfig worst_case_1m(bool trace = true) {
  VirtualCanBusConfig c;
  c.timing = canopen::BusTiming{1'000'000, 0, StuffingModel::kWorstCase};
  c.trace = trace;
  return c;
}

std::vector<std::uint32_t> drain_ids(CanPort& p, std::vector<std::uint64_t>* stamps = nullptr) {
  std::vector<std::uint32_t> ids;
  CanFrame f;
  while (p.receive(f)) {
    ids.push_back(f.id);
    if (stamps != nullptr) stamps->push_back(f.stamp_ns);
  }
  return ids;
}

TEST(VirtualCanBus, SyncTakes55MicrosecondsWorstCase) {
  VirtualCanBus bus(worst_case_1m());
  auto& master = bus.add_endpoint("master");
  auto& drive = bus.add_endpoint("drive1");
  ASSERT_EQ(master.send(frame(0x080)), Status::kOk);
  bus.advance_to(54'999);
  CanFrame f;
  EXPECT_FALSE(drive.receive(f)) << "delivered before the end of the frame";
  bus.advance_to(55'000);
  ASSERT_TRUE(drive.receive(f));
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(f.stamp_ns, 55'000u);
  EXPECT_EQ(bus.now_ns(), 55'000u);
  EXPECT_EQ(master.counters().tx_frames, 1u);
  EXPECT_EQ(drive.counters().rx_frames, 1u);
}

TEST(VirtualCanBus, DeliveryStampIsStartPlusDuration) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint("a");
  auto& b = bus.add_endpoint("b");
  bus.advance_to(1'000'000);  // 1 ms
  ASSERT_EQ(a.send(frame(0x181, 8)), Status::kOk);  // 135 us
  ASSERT_EQ(a.send(frame(0x201, 4)), Status::kOk);  // 95 us, after it
  EXPECT_EQ(bus.deliver_all(), 1'000'000u + 135'000u + 95'000u);
  std::vector<std::uint64_t> stamps;
  EXPECT_EQ(drain_ids(b, &stamps), (std::vector<std::uint32_t>{0x181, 0x201}));
  EXPECT_EQ(stamps, (std::vector<std::uint64_t>{1'135'000, 1'230'000}));
  ASSERT_EQ(bus.trace().size(), 2u);
  EXPECT_EQ(bus.trace()[0].start_ns, 1'000'000u);
  EXPECT_EQ(bus.trace()[0].end_ns, 1'135'000u);
  EXPECT_EQ(bus.trace()[1].start_ns, 1'135'000u);
  EXPECT_EQ(bus.trace()[1].sender, 0u);
  EXPECT_EQ(bus.busy_ns(), 230'000u);
}

TEST(VirtualCanBus, ExactStuffingIsShorter) {
  VirtualCanBusConfig c = worst_case_1m();
  c.timing.stuffing = StuffingModel::kExact;
  VirtualCanBus bus(c);
  auto& a = bus.add_endpoint();
  bus.add_endpoint();
  ASSERT_EQ(a.send(frame(0x080)), Status::kOk);
  EXPECT_EQ(bus.deliver_all(), 51'000u);  // SYNC: 34 bits + 4 stuff + 13
}

TEST(VirtualCanBus, LowestIdentifierWinsWhenSentTogether) {
  VirtualCanBus bus(worst_case_1m());
  auto& d1 = bus.add_endpoint("d1");
  auto& d2 = bus.add_endpoint("d2");
  auto& d3 = bus.add_endpoint("d3");
  auto& master = bus.add_endpoint("master");
  ASSERT_EQ(d3.send(frame(0x183, 8)), Status::kOk);
  ASSERT_EQ(d1.send(frame(0x181, 8)), Status::kOk);
  ASSERT_EQ(d2.send(frame(0x182, 8)), Status::kOk);
  ASSERT_EQ(master.send(frame(0x080)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(drain_ids(master), (std::vector<std::uint32_t>{0x181, 0x182, 0x183}));
  EXPECT_EQ(drain_ids(d1), (std::vector<std::uint32_t>{0x080, 0x182, 0x183}));
  // Lost arbitration: at t=0 d1, d2, d3 lose to SYNC; then d2, d3; then d3.
  EXPECT_EQ(d1.counters().lost_arbitration, 1u);
  EXPECT_EQ(d2.counters().lost_arbitration, 2u);
  EXPECT_EQ(d3.counters().lost_arbitration, 3u);
  EXPECT_EQ(master.counters().lost_arbitration, 0u);
}

TEST(VirtualCanBus, IsoPriorityStandardBeforeExtendedRemoteAfterData) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint();
  auto& b = bus.add_endpoint();
  auto& c = bus.add_endpoint();
  auto& d = bus.add_endpoint();
  auto& rx = bus.add_endpoint();
  // Extended 0x12345678 has base id 0x48D; standard 0x48D data < 0x48D remote < extended.
  const std::uint32_t ext = 0x12345678u | CanFrame::kExtendedFlag;
  ASSERT_EQ(a.send(frame(ext)), Status::kOk);
  ASSERT_EQ(b.send(frame(0x48D | CanFrame::kRemoteFlag)), Status::kOk);
  ASSERT_EQ(c.send(frame(0x48D)), Status::kOk);
  ASSERT_EQ(d.send(frame(0x48E)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(drain_ids(rx), (std::vector<std::uint32_t>{0x48D, 0x48D | CanFrame::kRemoteFlag, ext, 0x48E}));
  EXPECT_LT(VirtualCanBus::arbitration_key(frame(0x7FF)), VirtualCanBus::arbitration_key(frame(0x1FFFFFFF | CanFrame::kExtendedFlag)));
  EXPECT_LT(VirtualCanBus::arbitration_key(frame(0x100 << 18 | CanFrame::kExtendedFlag)), VirtualCanBus::arbitration_key(frame(0x101)));
}

TEST(VirtualCanBus, FrameOnTheBusIsNotPreempted) {
  VirtualCanBus bus(worst_case_1m());
  auto& drive = bus.add_endpoint("drive");
  auto& master = bus.add_endpoint("master");
  auto& monitor = bus.add_endpoint("monitor");
  ASSERT_EQ(drive.send(frame(0x181, 8)), Status::kOk);
  bus.advance_to(10'000);  // 0x181 started at 0
  ASSERT_EQ(master.send(frame(0x080)), Status::kOk);
  bus.advance_to(1'000'000);
  std::vector<std::uint64_t> stamps;
  EXPECT_EQ(drain_ids(monitor, &stamps), (std::vector<std::uint32_t>{0x181, 0x080}));
  EXPECT_EQ(stamps, (std::vector<std::uint64_t>{135'000, 190'000}));
  EXPECT_EQ(master.counters().lost_arbitration, 0u) << "waiting for a busy bus is not losing arbitration";
}

TEST(VirtualCanBus, FramesSentAtTheTargetTimeStillArbitrate) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint();
  auto& b = bus.add_endpoint();
  auto& rx = bus.add_endpoint();
  bus.advance_to(5'000);
  ASSERT_EQ(a.send(frame(0x300)), Status::kOk);  // ready at 5 us
  bus.advance_to(5'000);                          // does not start it yet
  ASSERT_EQ(b.send(frame(0x100)), Status::kOk);  // also at 5 us, lower id
  bus.advance_to(200'000);
  EXPECT_EQ(drain_ids(rx), (std::vector<std::uint32_t>{0x100, 0x300}));
}

TEST(VirtualCanBus, SenderDoesNotReceiveItsOwnFrameUnlessAsked) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint("a");
  auto& b = bus.add_endpoint("b");
  auto& c = bus.add_endpoint("c");
  ASSERT_EQ(a.send(frame(0x123, 2)), Status::kOk);
  bus.deliver_all();
  CanFrame f;
  EXPECT_FALSE(a.receive(f));
  EXPECT_EQ(drain_ids(b), std::vector<std::uint32_t>{0x123});
  EXPECT_EQ(drain_ids(c), std::vector<std::uint32_t>{0x123});
  a.set_receive_own(true);
  ASSERT_EQ(a.send(frame(0x124, 2)), Status::kOk);
  bus.deliver_all();
  ASSERT_TRUE(a.receive(f));
  EXPECT_EQ(f.id, 0x124u);
  EXPECT_EQ(f.len, 2u);
  EXPECT_EQ(f.data[1], 2u);
}

TEST(VirtualCanBus, ReceiveFilters) {
  VirtualCanBus bus(worst_case_1m());
  auto& master = bus.add_endpoint("master");
  auto& drive = bus.add_endpoint("drive1");
  const CanFilter filters[] = {CanFilter::standard(0x000), CanFilter::standard(0x080), CanFilter::standard(0x201)};
  ASSERT_TRUE(drive.set_filters(filters));
  for (std::uint32_t id : {0x000u, 0x080u, 0x201u, 0x202u, 0x201u | CanFrame::kExtendedFlag}) ASSERT_EQ(master.send(frame(id)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(drain_ids(drive), (std::vector<std::uint32_t>{0x000, 0x080, 0x201}));
  // A range: the whole TPDO1 block 0x180..0x1FF.
  auto& logger = bus.add_endpoint("logger");
  const CanFilter tpdo1[] = {{0x180, 0x780 | CanFrame::kExtendedFlag}};
  ASSERT_TRUE(logger.set_filters(tpdo1));
  for (std::uint32_t id : {0x17Fu, 0x180u, 0x1FFu, 0x200u}) ASSERT_EQ(master.send(frame(id)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(drain_ids(logger), (std::vector<std::uint32_t>{0x180, 0x1FF}));
}

TEST(VirtualCanBus, FullTransmitQueueRefusesAndCounts) {
  VirtualCanBusConfig c = worst_case_1m();
  c.tx_queue_depth = 3;
  VirtualCanBus bus(c);
  auto& a = bus.add_endpoint();
  auto& b = bus.add_endpoint();
  for (int i = 0; i < 3; ++i) ASSERT_EQ(a.send(frame(0x100 + static_cast<std::uint32_t>(i))), Status::kOk);
  EXPECT_EQ(a.send(frame(0x110)), Status::kBusError);
  EXPECT_EQ(a.send(frame(0x111)), Status::kBusError);
  EXPECT_EQ(a.counters().tx_would_block, 2u);
  EXPECT_EQ(a.pending_tx(), 3u);
  bus.advance_to(60'000);  // the first one has gone
  EXPECT_EQ(a.send(frame(0x112)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(drain_ids(b), (std::vector<std::uint32_t>{0x100, 0x101, 0x102, 0x112}));
  EXPECT_EQ(a.counters().tx_frames, 4u);
}

TEST(VirtualCanBus, FullReceiveQueueDropsAndCounts) {
  VirtualCanBusConfig c = worst_case_1m();
  c.rx_queue_depth = 2;
  VirtualCanBus bus(c);
  auto& a = bus.add_endpoint();
  auto& b = bus.add_endpoint();
  for (std::uint32_t id : {0x101u, 0x102u, 0x103u}) ASSERT_EQ(a.send(frame(id)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(b.counters().rx_overflows, 1u);
  EXPECT_EQ(drain_ids(b), (std::vector<std::uint32_t>{0x101, 0x102}));
}

TEST(VirtualCanBus, InvalidFramesAndBusOffAreRefused) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint();
  EXPECT_EQ(a.send(frame(0x100, 9)), Status::kBusError);
  CanFrame err = frame(CanFrame::kErrorFlag | 0x4);
  EXPECT_EQ(a.send(err), Status::kBusError);
  a.set_state(BusState::kBusOff);
  EXPECT_EQ(a.state(), BusState::kBusOff);
  EXPECT_EQ(a.send(frame(0x100)), Status::kBusError);
  EXPECT_EQ(a.counters().tx_would_block, 0u);
}

TEST(VirtualCanBus, PriorityVersusFifoWithinAnEndpoint) {
  for (bool fifo : {false, true}) {
    VirtualCanBusConfig c = worst_case_1m();
    c.fifo_per_endpoint = fifo;
    VirtualCanBus bus(c);
    auto& a = bus.add_endpoint();
    auto& b = bus.add_endpoint();
    ASSERT_EQ(a.send(frame(0x601, 8)), Status::kOk);
    ASSERT_EQ(a.send(frame(0x201, 4)), Status::kOk);
    bus.deliver_all();
    const auto expected = fifo ? std::vector<std::uint32_t>{0x601, 0x201} : std::vector<std::uint32_t>{0x201, 0x601};
    EXPECT_EQ(drain_ids(b), expected) << (fifo ? "fifo" : "priority");
  }
}

TEST(VirtualCanBus, EndpointsByName) {
  VirtualCanBus bus;
  auto& m = bus.endpoint("master");
  EXPECT_EQ(&bus.endpoint("master"), &m);
  EXPECT_EQ(bus.find("nobody"), nullptr);
  auto& x = bus.add_endpoint();
  EXPECT_EQ(x.name(), "ep1");
  EXPECT_EQ(bus.endpoint_count(), 2u);
  EXPECT_EQ(&bus.endpoint(std::size_t{0}), &m);
}

TEST(VirtualCanBus, IdleBusAndNextEvent) {
  VirtualCanBus bus(worst_case_1m());
  auto& a = bus.add_endpoint();
  bus.add_endpoint();
  EXPECT_TRUE(bus.idle());
  EXPECT_EQ(bus.next_event_ns(), UINT64_MAX);
  EXPECT_EQ(bus.deliver_all(), 0u);
  bus.advance_to(1000);
  ASSERT_EQ(a.send(frame(0x080)), Status::kOk);
  EXPECT_FALSE(bus.idle());
  EXPECT_EQ(bus.next_event_ns(), 1000u);
  bus.advance_to(2000);
  EXPECT_EQ(bus.next_event_ns(), 56'000u);
  bus.advance_to(100);  // the past: no effect
  EXPECT_EQ(bus.now_ns(), 2000u);
  bus.deliver_all();
  EXPECT_TRUE(bus.idle());
}

// A 1 ms cycle of the paper robot's schedule: SYNC, three 8-byte TPDOs, three 4-byte RPDOs.
TEST(VirtualCanBus, OneMillisecondCycleTimelineIsDeterministic) {
  auto run = [] {
    VirtualCanBus bus(worst_case_1m());
    auto& master = bus.add_endpoint("master");
    VirtualCanBus::Endpoint* drives[3] = {&bus.add_endpoint("d1"), &bus.add_endpoint("d2"), &bus.add_endpoint("d3")};
    EXPECT_EQ(master.send(frame(0x080)), Status::kOk);
    bus.advance_to(55'000);
    for (std::uint32_t n = 0; n < 3; ++n) {  // drives answer the SYNC
      CanFrame f;
      EXPECT_TRUE(drives[n]->receive(f));
      EXPECT_EQ(drives[n]->send(frame(0x181 + n, 8)), Status::kOk);
    }
    const std::uint64_t last_tpdo = bus.deliver_all();
    for (std::uint32_t n = 0; n < 3; ++n) EXPECT_EQ(master.send(frame(0x201 + n, 4)), Status::kOk);
    const std::uint64_t last_rpdo = bus.deliver_all();
    return std::pair{last_tpdo, last_rpdo};
  };
  const auto [tpdo, rpdo] = run();
  EXPECT_EQ(tpdo, 55'000u + 3u * 135'000u);
  EXPECT_EQ(rpdo, tpdo + 3u * 95'000u);
  EXPECT_EQ(rpdo, 745'000u);  // the 74.5 % of the reference figures
  EXPECT_EQ(run(), std::pair(tpdo, rpdo));
}

TEST(VirtualCanBus, MonitorSeesEveryFrame) {
  struct Count : BusMonitor {
    std::vector<std::uint64_t> ends;
    void on_frame(const CanFrame& f, const BusTraceEntry& e) override {
      EXPECT_EQ(f.stamp_ns, e.end_ns);
      ends.push_back(e.end_ns);
    }
  } monitor;
  VirtualCanBus bus(worst_case_1m(false));
  bus.set_monitor(&monitor);
  auto& a = bus.add_endpoint();
  ASSERT_EQ(a.send(frame(0x080)), Status::kOk);
  ASSERT_EQ(a.send(frame(0x081)), Status::kOk);
  bus.deliver_all();
  EXPECT_EQ(monitor.ends, (std::vector<std::uint64_t>{55'000, 110'000}));
  EXPECT_TRUE(bus.trace().empty());
}

TEST(VirtualCanBus, FdFramesUseTheDataRate) {
  VirtualCanBusConfig c = worst_case_1m();
  c.timing.data_bit_rate = 5'000'000;
  VirtualCanBus bus(c);
  auto& a = bus.add_endpoint();
  auto& b = bus.add_endpoint();
  CanFrame f = frame(0x181, 64);
  f.flags = CanFrame::kFdFlag | CanFrame::kBrsFlag;
  ASSERT_EQ(a.send(f), Status::kOk);
  EXPECT_EQ(bus.deliver_all(), 31'000u + 681u * 200u);
  CanFrame r;
  ASSERT_TRUE(b.receive(r));
  EXPECT_TRUE(r.is_fd());
  EXPECT_EQ(r.len, 64u);
  EXPECT_EQ(r.data[63], 64u);
}

// Frame jitter: each frame is ready a uniform [0, J] later than it was sent.
TEST(VirtualCanBus, JitterDelaysEveryFrameWithinItsBound) {
  VirtualCanBusConfig c = worst_case_1m();
  c.jitter_ns = 50'000;
  c.jitter_seed = 1;
  VirtualCanBus bus(c);
  auto& a = bus.add_endpoint("a");
  bus.add_endpoint("b");
  const int frames = 4000;
  double sum = 0.0;
  std::uint64_t lo = ~0ull, hi = 0;
  for (int k = 0; k < frames; ++k) {  // one frame per idle millisecond: it starts when it is ready
    const auto t = static_cast<std::uint64_t>(k) * 1'000'000u;
    bus.advance_to(t);
    ASSERT_EQ(a.send(frame(0x181, 8)), Status::kOk);
    bus.deliver_all();
    const BusTraceEntry& e = bus.trace().back();
    ASSERT_EQ(e.start_ns, e.queued_ns);
    const std::uint64_t d = e.start_ns - t;
    ASSERT_LE(d, c.jitter_ns);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    sum += static_cast<double>(d);
  }
  const double mean = sum / frames;
  std::cout << "[ jitter ] J = 50 us: delay min " << lo << " ns, max " << hi << " ns, mean " << mean
            << " ns (J/2 = 25000)\n";
  EXPECT_LT(lo, 500u);  // 1 % of J: 4000 draws reach both ends
  EXPECT_GT(hi, 49'500u);
  EXPECT_NEAR(mean, 25'000.0, 5.0 * 50'000.0 / std::sqrt(12.0 * frames));
  // A bound of 2 ns: every one of 0, 1, 2 is drawn.
  c.jitter_ns = 2;
  VirtualCanBus small(c);
  auto& s = small.add_endpoint("s");
  small.add_endpoint("r");
  std::vector<int> seen(3, 0);
  for (int k = 0; k < 300; ++k) {
    const auto t = static_cast<std::uint64_t>(k) * 1'000'000u;
    small.advance_to(t);
    ASSERT_EQ(s.send(frame(0x080)), Status::kOk);
    small.deliver_all();
    ++seen[static_cast<std::size_t>(small.trace().back().start_ns - t)];
  }
  EXPECT_GT(seen[0], 0);
  EXPECT_GT(seen[1], 0);
  EXPECT_GT(seen[2], 0);
}

// 20 cycles of 2 ms: a SYNC, two TPDOs from each of three drives, three RPDOs (1.15 ms of frames
// without jitter), on a bus with the given jitter.
std::vector<BusTraceEntry> cycle_trace(std::uint64_t jitter_ns, std::uint64_t seed, bool fifo) {
  VirtualCanBusConfig c = worst_case_1m();
  c.jitter_ns = jitter_ns;
  c.jitter_seed = seed;
  c.fifo_per_endpoint = fifo;
  VirtualCanBus bus(c);
  auto& master = bus.add_endpoint("master");
  VirtualCanBus::Endpoint* drives[3] = {&bus.add_endpoint("d1"), &bus.add_endpoint("d2"), &bus.add_endpoint("d3")};
  for (int cycle = 0; cycle < 20; ++cycle) {
    const auto t = static_cast<std::uint64_t>(cycle) * 2'000'000u;
    bus.advance_to(t);
    EXPECT_EQ(master.send(frame(0x080)), Status::kOk);
    bus.deliver_all();
    for (std::uint32_t n = 0; n < 3; ++n) {
      CanFrame f;
      while (drives[n]->receive(f)) {
      }
      EXPECT_EQ(drives[n]->send(frame(0x181 + n, 8)), Status::kOk);
      EXPECT_EQ(drives[n]->send(frame(0x281 + n, 8)), Status::kOk);
    }
    bus.deliver_all();
    for (std::uint32_t n = 0; n < 3; ++n) EXPECT_EQ(master.send(frame(0x201 + n, 4)), Status::kOk);
    bus.deliver_all();
  }
  return bus.trace();
}

bool same_trace(const std::vector<BusTraceEntry>& a, const std::vector<BusTraceEntry>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].queued_ns != b[i].queued_ns || a[i].start_ns != b[i].start_ns || a[i].end_ns != b[i].end_ns ||
        a[i].id != b[i].id || a[i].sender != b[i].sender)
      return false;
  return true;
}

TEST(VirtualCanBus, ZeroJitterKeepsTheTimelineWhateverTheSeed) {
  const std::vector<BusTraceEntry> plain = cycle_trace(0, 0, false);
  ASSERT_EQ(plain.size(), 20u * 10u);
  EXPECT_EQ(plain[9].end_ns, 55'000u + 6u * 135'000u + 3u * 95'000u);
  EXPECT_TRUE(same_trace(cycle_trace(0, 12345, false), plain));
  EXPECT_TRUE(same_trace(cycle_trace(0, 12345, true), cycle_trace(0, 0, true)));
}

TEST(VirtualCanBus, JitteredTimelineIsSeededAndStillArbitratesTheReadyFrames) {
  for (const bool fifo : {false, true}) {
    const std::vector<BusTraceEntry> a = cycle_trace(40'000, 5, fifo);
    EXPECT_TRUE(same_trace(a, cycle_trace(40'000, 5, fifo)));
    EXPECT_FALSE(same_trace(a, cycle_trace(40'000, 6, fifo)));
    EXPECT_FALSE(same_trace(a, cycle_trace(0, 5, fifo)));
    ASSERT_EQ(a.size(), 200u);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_GE(a[i].start_ns, a[i].queued_ns);  // never on the wire before it is ready
      if (i == 0) continue;
      EXPECT_GE(a[i].start_ns, a[i - 1].end_ns);
      // The bus idles only until the next frame is ready: a gap ends with a frame that just got ready.
      if (a[i].start_ns > a[i - 1].end_ns) {
        EXPECT_EQ(a[i].start_ns, a[i].queued_ns);
      }
    }
  }
}

}  // namespace
}  // namespace ff::hal::sim
