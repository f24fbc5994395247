// UartSlcanPort (hal/baremetal): frames both ways as slcan lines, and every link error counted,
// over a software CMSDK UART.
#include "ff/hal/baremetal/uart_slcan_port.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "fake_uart.hpp"

namespace bm = ff::hal::baremetal;
using ff::hal::CanFrame;
using ff::hal::Status;
using ff::test::FakeUart;

namespace {

class FixedClock final : public ff::hal::Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override { return now; }
  std::uint64_t now = 0;
};

class UartSlcanPortTest : public ::testing::Test {
 protected:
  void SetUp() override { uart.init(16); }
  void arrive(const std::string& text) {
    for (const char c : text) fake.incoming.push_back(static_cast<std::uint8_t>(c));
  }
  FakeUart fake;
  bm::CmsdkUart uart{reinterpret_cast<std::uintptr_t>(&fake)};
  FixedClock clock;
  bm::UartSlcanPort port{uart, &clock};
};

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST_F(UartSlcanPortTest, SendsEachFrameAsOneSlcanLine) {
  EXPECT_EQ(port.send(frame(0x080, {0x01})), Status::kOk);
  EXPECT_EQ(port.send(frame(0x201, {0x10, 0x27, 0x00, 0x00})), Status::kOk);
  EXPECT_EQ(fake.sent, "t080101\rt201410270000\r");
  EXPECT_EQ(port.counters().tx_frames, 2u);
  EXPECT_EQ(port.tx_pending(), 0u);
  EXPECT_EQ(port.link_errors().total(), 0u);
}

TEST_F(UartSlcanPortTest, ReceivesFramesStampedWithItsClock) {
  clock.now = 123'000'000;
  arrive("t1816A08601000037\rt2A1");  // a whole line and the start of the next
  port.poll();
  EXPECT_TRUE(port.frame_pending());
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.can_id(), 0x181u);
  EXPECT_EQ(f.len, 6);
  EXPECT_EQ(f.data[0], 0xA0);
  EXPECT_EQ(f.data[5], 0x37);
  EXPECT_EQ(f.stamp_ns, 123'000'000u);
  EXPECT_FALSE(port.frame_pending());
  EXPECT_FALSE(port.receive(f));  // the second line is not complete
  arrive("80102030405060708\r");
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.can_id(), 0x2A1u);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(port.counters().rx_frames, 2u);
  EXPECT_EQ(port.link_errors().total(), 0u);
}

TEST_F(UartSlcanPortTest, MalformedLineIsALinkErrorWithItsTextAndError) {
  arrive("t12G0\rt0800\r");
  CanFrame f;
  ASSERT_TRUE(port.receive(f));  // the malformed line is skipped, the next one decoded
  EXPECT_EQ(f.can_id(), 0x080u);
  const bm::SlcanLinkErrors& e = port.link_errors();
  EXPECT_EQ(e.line_errors, 1u);
  EXPECT_EQ(e.total(), 1u);
  EXPECT_EQ(e.last_line_error, ff::hal::slcan::Error::kBadCharacter);
  EXPECT_STREQ(e.last_line.data(), "t12G0");
  EXPECT_EQ(port.counters().error_frames, 1u);
}

TEST_F(UartSlcanPortTest, AnOverlongLineIsReportedOnceWithItsBeginning) {
  arrive("t123" + std::string(400, '0') + "\rt0800\r");
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.can_id(), 0x080u);
  EXPECT_EQ(port.link_errors().line_errors, 1u);
  EXPECT_EQ(port.link_errors().last_line_error, ff::hal::slcan::Error::kTooLong);
  EXPECT_EQ(std::strncmp(port.link_errors().last_line.data(), "t1230000", 8), 0);
}

TEST_F(UartSlcanPortTest, AdapterAnswersAndCommandsAreIgnoredNotErrors) {
  arrive("\r\aV1013\rt0800\r");
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(port.ignored_lines(), 3u);
  EXPECT_EQ(port.link_errors().total(), 0u);
}

TEST_F(UartSlcanPortTest, UartRxOverrunIsALinkError) {
  fake.rx_overrun = true;
  port.poll();
  EXPECT_EQ(port.link_errors().rx_overruns, 1u);
  EXPECT_EQ(port.counters().rx_overflows, 1u);
  port.poll();  // the flag was cleared: counted once
  EXPECT_EQ(port.link_errors().rx_overruns, 1u);
}

TEST_F(UartSlcanPortTest, RingOverflowDropsBytesAndCountsThem) {
  // More than the RX ring holds, and nobody decodes: poll() moves at most one ring's worth a call.
  const std::size_t extra = 100;
  arrive(std::string(bm::UartSlcanPort::kRxBytes + extra, 'x'));
  port.poll();
  EXPECT_EQ(port.link_errors().rx_ring_overflows, 0u);
  EXPECT_EQ(fake.incoming.size(), extra);  // bounded: the rest waits in the UART's line
  port.poll();
  EXPECT_EQ(port.link_errors().rx_ring_overflows, extra);
  EXPECT_GT(port.link_errors().total(), 0u);
}

TEST_F(UartSlcanPortTest, AStalledTransmitterRefusesFramesAfterABoundedSpin) {
  fake.tx_stuck = true;
  const CanFrame f = frame(0x201, {1, 2, 3, 4});
  // The TX ring fills up (each line 14 characters), then send() gives up instead of waiting.
  std::size_t accepted = 0;
  for (int i = 0; i < 200; ++i)
    if (port.send(f) == Status::kOk) ++accepted;
  EXPECT_EQ(accepted, bm::UartSlcanPort::kTxBytes / 14);
  EXPECT_EQ(port.link_errors().tx_refused, 200u - accepted);
  EXPECT_EQ(port.counters().tx_would_block, 200u - accepted);
  EXPECT_LE(fake.state_reads, 200u * (bm::UartSlcanOptions{}.tx_spin_limit + 2u));
  EXPECT_FALSE(port.flush());
  fake.tx_stuck = false;
  EXPECT_TRUE(port.flush());
  EXPECT_EQ(fake.sent.size(), accepted * 14);
}

TEST_F(UartSlcanPortTest, AFrameSlcanCannotCarryIsRefused) {
  CanFrame f = frame(0x123, {});
  f.len = 9;  // classic frame longer than 8 bytes
  EXPECT_EQ(port.send(f), Status::kBusError);
  EXPECT_EQ(port.link_errors().tx_unencodable, 1u);
  EXPECT_TRUE(fake.sent.empty());
}

}  // namespace
