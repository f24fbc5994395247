// The navigation node emulator: frame bytes and schedule.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ff/sim/sensors/navigation_sensor.hpp"
#include "loopback_port.hpp"

namespace ff::sim::test {
namespace {

namespace co = hal::canopen;
using Bytes = std::vector<std::uint8_t>;

hal::BaseNavState known_state() {
  hal::BaseNavState s;
  s.position_m = {1.5, -2.25, 1e-6};
  s.attitude_wxyz = {-0.6, 0.0, 0.0, -0.8};  // w < 0: sent as (0.6, 0, 0, 0.8), the same rotation
  s.angular_velocity_rad_s = {0.01, -0.02, 0.3};
  s.velocity_m_s = {0.001, 0.0, -0.1};
  s.health = hal::NavHealth::kOk;
  return s;
}

TEST(NavigationSensor, FrameBytesOfAKnownBaseState) {
  const NavFrames f = encode_nav_frames(known_state(), 5);
  EXPECT_EQ(f.flags, 0);
  const std::uint32_t ids[] = {0x1A0, 0x2A0, 0x3A0, 0x4A0, 0x1A1};
  for (int i = 0; i < co::kNavFrames; ++i) {
    const auto u = static_cast<std::size_t>(i);
    EXPECT_EQ(f.frame[u].can_id(), ids[i]);
    EXPECT_EQ(f.frame[u].can_id(), co::nav_frame_id(i));
    EXPECT_EQ(f.frame[u].len, co::kNavFrameLength[i]);
  }
  // Positions in µm, quaternion x, y, z in 2^-31 (0.8 · 2^31 = 0x66666666.66), rates in 1e-5.
  EXPECT_EQ(bytes(f.frame[0]), (Bytes{0x60, 0xE3, 0x16, 0x00, 0xF0, 0xAA, 0xDD, 0xFF}));
  EXPECT_EQ(bytes(f.frame[1]), (Bytes{0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytes(f.frame[2]), (Bytes{0x00, 0x00, 0x00, 0x00, 0x66, 0x66, 0x66, 0x66}));
  EXPECT_EQ(bytes(f.frame[3]), (Bytes{0xE8, 0x03, 0x30, 0xF8, 0x30, 0x75, 0x05, 0x00}));
  EXPECT_EQ(bytes(f.frame[4]), (Bytes{0x64, 0x00, 0x00, 0x00, 0xF0, 0xD8, 0x05}));
}

TEST(NavigationSensor, FlagsForSaturationAndInvalidData) {
  hal::BaseNavState s = known_state();
  s.angular_velocity_rad_s[0] = 1.0;  // beyond ±0.327 rad/s
  NavFrames f = encode_nav_frames(s, 0);
  EXPECT_EQ(f.flags, co::kNavFlagSaturated);
  EXPECT_EQ(f.frame[3].data[7], co::kNavFlagSaturated);
  EXPECT_EQ(co::get_i16(&f.frame[3].data[0]), 32767);
  s = known_state();
  s.health = hal::NavHealth::kStale;
  EXPECT_EQ(encode_nav_frames(s, 0).flags, co::kNavFlagInvalid);
  s = known_state();
  s.position_m[2] = std::nan("");
  EXPECT_EQ(encode_nav_frames(s, 0).flags, co::kNavFlagInvalid | co::kNavFlagSaturated);
  s = known_state();
  s.attitude_wxyz = {0, 0, 0, 0};
  EXPECT_EQ(encode_nav_frames(s, 0).flags, co::kNavFlagInvalid);
  // A half-turn: x = 1 saturates by one unit, not flagged.
  s = known_state();
  s.attitude_wxyz = {0, 1, 0, 0};
  f = encode_nav_frames(s, 0);
  EXPECT_EQ(f.flags, 0);
  EXPECT_EQ(co::get_i32(&f.frame[1].data[4]), 2147483647);
}

TEST(NavigationSensor, OneSampleAtCounterOneFramesAtCountersOneToFive) {
  LoopbackPort port;
  NavigationSensor nav(port);
  nav.boot(0);
  auto out = port.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x720u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x00}));
  SdoClient sdo(port, nav);
  EXPECT_EQ(sdo.read(co::object::kDeviceType, 0), kDeviceTypeNavigation);
  EXPECT_EQ(sdo.read(co::object::kIdentity, 0), 4u);
  EXPECT_EQ(sdo.read(co::object::kStatusword, 0), co::sdo::kAbortNoObject);
  EXPECT_EQ(sdo.write(co::object::kHeartbeatProducer, 0, 100, 2), 0u);

  auto run = [&](std::uint8_t counter, const hal::BaseNavState& s) {
    port.rx.push_back(co::encode_sync(counter));
    EXPECT_TRUE(nav.process_rx(0));
    nav.publish(s, 0);
    return port.take();
  };
  EXPECT_TRUE(run(1, known_state()).empty());  // pre-operational
  port.rx.push_back(co::encode_nmt(co::NmtCommand::kStart, 0));
  nav.process_rx(0);
  // Joined mid-frame: nothing until the next counter 1.
  EXPECT_TRUE(run(3, known_state()).empty());
  for (std::uint8_t c = 4; c <= co::kSyncCounterOverflow; ++c) EXPECT_TRUE(run(c, known_state()).empty());

  const NavFrames expected = encode_nav_frames(known_state(), 0);
  hal::BaseNavState moved = known_state();
  moved.position_m[0] = 99.0;
  for (int round = 0; round < 2; ++round) {
    for (std::uint8_t c = 1; c <= co::kSyncCounterOverflow; ++c) {
      // The state changes after the sample: frames 1..4 still carry the sample of counter 1.
      out = run(c, c == 1 ? known_state() : moved);
      if (c <= co::kNavFrames) {
        ASSERT_EQ(out.size(), 1u) << int(c);
        const auto i = static_cast<std::size_t>(c - 1);
        EXPECT_EQ(out[0].can_id(), co::nav_frame_id(c - 1));
        if (round == 0) {
          EXPECT_EQ(bytes(out[0]), bytes(expected.frame[i])) << int(c);
        }
        if (c == 4) {
          EXPECT_EQ(out[0].data[6], round);  // sample counter
        }
      } else {
        EXPECT_TRUE(out.empty()) << int(c);
      }
    }
  }
  EXPECT_EQ(nav.samples(), 2u);
  // Heartbeat like the drives.
  nav.tick(100000000);
  out = port.take();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].can_id(), 0x720u);
  EXPECT_EQ(bytes(out[0]), (Bytes{0x05}));
}

}  // namespace
}  // namespace ff::sim::test
