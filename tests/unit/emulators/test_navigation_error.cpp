// The navigation node's error model: bias and white noise on the sample before it is encoded.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <vector>

#include "ff/sim/sensors/navigation_sensor.hpp"
#include "loopback_port.hpp"

namespace ff::sim::test {
namespace {

namespace co = hal::canopen;

hal::BaseNavState true_state(int sample = 0) {
  hal::BaseNavState s;
  s.position_m = {1.5, -2.25, 0.3 + 1e-3 * sample};
  const double c = std::cos(0.35), sn = std::sin(0.35);  // 0.7 rad about (2, -1, 2)/3
  s.attitude_wxyz = {c, sn * 2.0 / 3.0, -sn / 3.0, sn * 2.0 / 3.0};
  s.velocity_m_s = {0.001, 0.0, -0.1};
  s.angular_velocity_rad_s = {0.01, -0.02, 0.03};
  s.health = hal::NavHealth::kOk;
  return s;
}

NavigationErrorModel dispersed_model(std::uint64_t seed) {
  NavigationErrorModel m;
  m.position_bias = {0.01, -0.02, 0.005};
  m.attitude_bias = {1e-3, -2e-3, 5e-4};
  m.velocity_bias = {1e-4, -3e-4, 2e-4};
  m.angular_velocity_bias = {-5e-5, 1e-5, 2e-5};
  m.position_noise_density = 1e-4;          // sigma 1e-3 m at 100 Hz
  m.attitude_noise_density = 2e-5;          // sigma 2e-4 rad
  m.velocity_noise_density = 1e-5;          // sigma 1e-4 m/s
  m.angular_velocity_noise_density = 3e-6;  // sigma 3e-5 rad/s
  m.seed = seed;
  return m;
}

// The rotation vector d of a ⁻¹ ⊗ b (|d| < π), quaternions (w, x, y, z).
std::array<double, 3> rotation_between(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  const double w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  const std::array<double, 3> v{a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2],
                                a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1],
                                a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0]};
  const double s = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double k = s > 0.0 ? 2.0 * std::atan2(s, w) / s : 2.0;
  return {k * v[0], k * v[1], k * v[2]};
}

struct AxisStats {
  double sum = 0.0, sum_sq = 0.0;
  int n = 0;
  void add(double x) {
    sum += x;
    sum_sq += x * x;
    ++n;
  }
  [[nodiscard]] double mean() const { return sum / n; }
  [[nodiscard]] double stddev() const { return std::sqrt((sum_sq - sum * sum / n) / (n - 1)); }
};

// Mean within 5 standard errors of the bias, standard deviation within 3 % (its standard error is
// 0.5 % at 20000 samples) of density · sqrt(100 Hz).
void expect_axis(const AxisStats& a, double bias, double sigma, const char* what) {
  std::cout << "[ nav error ] " << what << ": mean " << a.mean() << " (bias " << bias << "), std " << a.stddev()
            << " (density * sqrt(f_s) = " << sigma << ")\n";
  EXPECT_NEAR(a.mean(), bias, 5.0 * sigma / std::sqrt(a.n)) << what;
  EXPECT_NEAR(a.stddev(), sigma, 0.03 * sigma) << what;
}

TEST(NavigationError, SampleMeanIsTheBiasAndStdIsDensityTimesRootSampleRate) {
  const NavigationErrorModel m = dispersed_model(7);
  hal::sim::Xoshiro256 rng(m.seed);
  std::array<AxisStats, 12> st;
  const hal::BaseNavState s = true_state();
  for (int k = 0; k < 20000; ++k) {
    const hal::BaseNavState e = apply_nav_error(s, m, rng);
    const std::array<double, 3> d = rotation_between(s.attitude_wxyz, e.attitude_wxyz);
    ASSERT_GE(e.attitude_wxyz[0], 0.0);
    for (std::size_t i = 0; i < 3; ++i) {
      st[i].add(e.position_m[i] - s.position_m[i]);
      st[3 + i].add(d[i]);
      st[6 + i].add(e.velocity_m_s[i] - s.velocity_m_s[i]);
      st[9 + i].add(e.angular_velocity_rad_s[i] - s.angular_velocity_rad_s[i]);
    }
  }
  const char* names[12] = {"position x", "position y", "position z", "attitude x", "attitude y", "attitude z",
                           "velocity x", "velocity y", "velocity z", "rate x", "rate y", "rate z"};
  for (std::size_t i = 0; i < 3; ++i) {
    expect_axis(st[i], m.position_bias[i], 1e-3, names[i]);
    expect_axis(st[3 + i], m.attitude_bias[i], 2e-4, names[3 + i]);
    expect_axis(st[6 + i], m.velocity_bias[i], 1e-4, names[6 + i]);
    expect_axis(st[9 + i], m.angular_velocity_bias[i], 3e-5, names[9 + i]);
  }
}

TEST(NavigationError, NoiseScalesWithTheRootOfTheSampleRate) {
  NavigationErrorModel m;
  m.position_noise_density = 1e-4;
  m.sample_rate_hz = 400.0;  // sigma 2e-3 m
  hal::sim::Xoshiro256 rng(11);
  AxisStats x;
  for (int k = 0; k < 20000; ++k) x.add(apply_nav_error(true_state(), m, rng).position_m[0] - 1.5);
  expect_axis(x, 0.0, 2e-3, "position x at 400 Hz");
}

TEST(NavigationError, BiasOnlyDrawsNothingAndComposesTheAttitudeInTheBodyFrame) {
  NavigationErrorModel m;
  m.attitude_bias = {0.0, 0.0, 0.1};
  m.position_bias = {1e-3, 0.0, 0.0};
  hal::sim::Xoshiro256 rng(3);
  hal::BaseNavState s = true_state();
  s.attitude_wxyz = {std::cos(0.2), 0.0, 0.0, std::sin(0.2)};  // 0.4 rad about z
  const hal::BaseNavState e = apply_nav_error(s, m, rng);
  EXPECT_EQ(rng.next(), hal::sim::Xoshiro256(3).next());  // the generator was not touched
  EXPECT_NEAR(e.attitude_wxyz[0], std::cos(0.25), 1e-15);
  EXPECT_NEAR(e.attitude_wxyz[3], std::sin(0.25), 1e-15);
  EXPECT_EQ(e.position_m[0], 1.5 + 1e-3);
  // A turn that crosses w = 0 is flipped back to w >= 0 (the same rotation).
  s.attitude_wxyz = {std::cos(1.55), 0.0, 0.0, std::sin(1.55)};
  const hal::BaseNavState f = apply_nav_error(s, m, rng);
  EXPECT_GE(f.attitude_wxyz[0], 0.0);
  EXPECT_NEAR(f.attitude_wxyz[0], -std::cos(1.6), 1e-15);
  EXPECT_NEAR(f.attitude_wxyz[3], -std::sin(1.6), 1e-15);
  EXPECT_FALSE(NavigationErrorModel{}.active());
  EXPECT_TRUE(m.active());
  EXPECT_FALSE(m.noisy());
}

// The frames a navigation node sends over `samples` samples (ten SYNCs each), operational from
// the start, the true state moving from sample to sample.
std::vector<hal::CanFrame> sensor_frames(const NavigationSensorConfig& config, int samples) {
  LoopbackPort port;
  NavigationSensor nav(port, config);
  nav.boot(0);
  port.take();
  port.rx.push_back(co::encode_nmt(co::NmtCommand::kStart, 0));
  nav.process_rx(0);
  std::vector<hal::CanFrame> out;
  for (int s = 0; s < samples; ++s) {
    for (std::uint8_t c = 1; c <= co::kSyncCounterOverflow; ++c) {
      port.rx.push_back(co::encode_sync(c));
      nav.process_rx(0);
      nav.publish(true_state(s), 0);
      for (const hal::CanFrame& f : port.take()) out.push_back(f);
    }
  }
  return out;
}

bool same_frames(const std::vector<hal::CanFrame>& a, const std::vector<hal::CanFrame>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].id != b[i].id || bytes(a[i]) != bytes(b[i])) return false;
  return true;
}

TEST(NavigationError, ZeroModelSendsTheFramesOfTheTrueState) {
  const std::vector<hal::CanFrame> frames = sensor_frames(NavigationSensorConfig{}, 20);
  ASSERT_EQ(frames.size(), 20u * co::kNavFrames);
  std::vector<hal::CanFrame> expected;
  for (int s = 0; s < 20; ++s) {
    hal::BaseNavState st = true_state(s);
    st.stamp_ns = 0;
    const NavFrames f = encode_nav_frames(st, static_cast<std::uint8_t>(s));
    expected.insert(expected.end(), f.frame.begin(), f.frame.end());
  }
  EXPECT_TRUE(same_frames(frames, expected));
  NavigationSensorConfig seeded;  // a seed alone is no error
  seeded.error.seed = 99;
  EXPECT_TRUE(same_frames(sensor_frames(seeded, 20), expected));
}

TEST(NavigationError, SameSeedSameFramesOtherSeedOtherFrames) {
  NavigationSensorConfig a;
  a.error = dispersed_model(1);
  NavigationSensorConfig b = a;
  b.error.seed = 2;
  const std::vector<hal::CanFrame> a1 = sensor_frames(a, 50);
  EXPECT_TRUE(same_frames(a1, sensor_frames(a, 50)));
  EXPECT_FALSE(same_frames(a1, sensor_frames(b, 50)));
  EXPECT_FALSE(same_frames(a1, sensor_frames(NavigationSensorConfig{}, 50)));
}

TEST(NavigationError, TheBiasIsAppliedBeforeTheQuantisation) {
  NavigationSensorConfig c;
  c.error.position_bias = {2.6e-6, 0.0, -1e-3};  // 2.6 µm: 3 units of 1 µm above the truth
  c.error.velocity_bias = {0.0, 4e-5, 0.0};
  const std::vector<hal::CanFrame> f = sensor_frames(c, 1);
  ASSERT_EQ(f.size(), static_cast<std::size_t>(co::kNavFrames));
  EXPECT_EQ(co::get_i32(&f[0].data[0]), 1500003);  // 1.5 m + 2.6 µm
  EXPECT_EQ(co::get_i32(&f[1].data[0]), 299000);   // 0.3 m - 1 mm
  EXPECT_EQ(co::get_i16(&f[4].data[2]), 4);        // 4e-5 m/s in 1e-5
}

TEST(PortableRandom, SplitmixAndXoshiroAreTheReferenceStreams) {
  std::uint64_t state = 0;
  EXPECT_EQ(hal::sim::splitmix64(state), 0xE220A8397B1DCDAFull);  // splitmix64's first output from 0
  hal::sim::Xoshiro256 a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next(), b.next());
  EXPECT_NE(a.next(), c.next());
  for (int i = 0; i < 10000; ++i) {
    const double u = a.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LE(a.uniform_to(7), 7u);
  }
  EXPECT_NE(hal::sim::derive_seed(5, 0), hal::sim::derive_seed(5, 1));
}

}  // namespace
}  // namespace ff::sim::test
