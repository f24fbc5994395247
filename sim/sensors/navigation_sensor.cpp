#include "ff/sim/sensors/navigation_sensor.hpp"

#include <cmath>

namespace ff::sim {

namespace co = hal::canopen;

bool NavigationErrorModel::noisy() const {
  return position_noise_density != 0.0 || attitude_noise_density != 0.0 || velocity_noise_density != 0.0 ||
         angular_velocity_noise_density != 0.0;
}

bool NavigationErrorModel::active() const {
  const auto nonzero = [](const std::array<double, 3>& a) { return a[0] != 0.0 || a[1] != 0.0 || a[2] != 0.0; };
  return noisy() || nonzero(position_bias) || nonzero(attitude_bias) || nonzero(velocity_bias) ||
         nonzero(angular_velocity_bias);
}

namespace {

// q ⊗ exp(d) for a rotation vector d, quaternions as (w, x, y, z); the result has w >= 0.
std::array<double, 4> compose_rotation(const std::array<double, 4>& q, const std::array<double, 3>& d) {
  const double angle = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  double e[4] = {1.0, 0.0, 0.0, 0.0};
  if (angle > 0.0) {
    const double s = std::sin(0.5 * angle) / angle;
    e[0] = std::cos(0.5 * angle);
    e[1] = s * d[0];
    e[2] = s * d[1];
    e[3] = s * d[2];
  }
  std::array<double, 4> r{q[0] * e[0] - q[1] * e[1] - q[2] * e[2] - q[3] * e[3],
                          q[0] * e[1] + q[1] * e[0] + q[2] * e[3] - q[3] * e[2],
                          q[0] * e[2] - q[1] * e[3] + q[2] * e[0] + q[3] * e[1],
                          q[0] * e[3] + q[1] * e[2] - q[2] * e[1] + q[3] * e[0]};
  if (r[0] < 0.0)
    for (double& c : r) c = -c;
  return r;
}

}  // namespace

hal::BaseNavState apply_nav_error(const hal::BaseNavState& sample, const NavigationErrorModel& m,
                                  hal::sim::Xoshiro256& rng) {
  std::array<double, 12> n{};  // standard normal deviates, zero without noise
  if (m.noisy())
    for (std::size_t i = 0; i < n.size(); i += 2) rng.normal_pair(n[i], n[i + 1]);
  const double root_rate = std::sqrt(m.sample_rate_hz);
  const double sp = m.position_noise_density * root_rate;
  const double sa = m.attitude_noise_density * root_rate;
  const double sv = m.velocity_noise_density * root_rate;
  const double sw = m.angular_velocity_noise_density * root_rate;
  hal::BaseNavState out = sample;
  std::array<double, 3> d{};
  for (std::size_t i = 0; i < 3; ++i) {
    out.position_m[i] += m.position_bias[i] + sp * n[i];
    d[i] = m.attitude_bias[i] + sa * n[3 + i];
    out.velocity_m_s[i] += m.velocity_bias[i] + sv * n[6 + i];
    out.angular_velocity_rad_s[i] += m.angular_velocity_bias[i] + sw * n[9 + i];
  }
  out.attitude_wxyz = compose_rotation(sample.attitude_wxyz, d);
  return out;
}

NavFrames encode_nav_frames(const hal::BaseNavState& s, std::uint8_t sample_counter, std::uint8_t node) {
  NavFrames out;
  bool saturated = false;
  bool invalid = s.health != hal::NavHealth::kOk;
  const auto finite = [&invalid](double v) {
    if (!std::isfinite(v)) invalid = true;
    return v;
  };
  std::int32_t p[3];
  std::int16_t w[3];
  std::int16_t v[3];
  for (std::size_t i = 0; i < 3; ++i) {
    p[i] = co::to_fixed<std::int32_t>(finite(s.position_m[i]), co::kNavMetresPerUnit, saturated);
    w[i] = co::to_fixed<std::int16_t>(finite(s.angular_velocity_rad_s[i]), co::kNavRatePerUnit, saturated);
    v[i] = co::to_fixed<std::int16_t>(finite(s.velocity_m_s[i]), co::kNavRatePerUnit, saturated);
  }
  // Unit quaternion with w >= 0 (q and -q are the same rotation); x, y, z in 2^-31. A component of
  // exactly ±1 saturates to ±(2^31 - 1), an error of one unit that is not flagged.
  double q[4] = {finite(s.attitude_wxyz[0]), finite(s.attitude_wxyz[1]), finite(s.attitude_wxyz[2]),
                 finite(s.attitude_wxyz[3])};
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(norm > 0.5 && norm < 1.5)) {
    invalid = true;
  } else {
    const double sign = q[0] < 0.0 ? -1.0 : 1.0;
    for (double& c : q) c = sign * c / norm;
  }
  std::int32_t qv[3];
  bool quaternion_saturated = false;
  for (std::size_t i = 0; i < 3; ++i)
    qv[i] = co::to_fixed<std::int32_t>(q[i + 1], co::kNavQuaternionPerUnit, quaternion_saturated);
  out.flags = static_cast<std::uint8_t>((saturated ? co::kNavFlagSaturated : 0u) | (invalid ? co::kNavFlagInvalid : 0u));

  for (int i = 0; i < co::kNavFrames; ++i) {
    hal::CanFrame& f = out.frame[static_cast<std::size_t>(i)];
    f.id = nav_frame_cob_id(i, node);
    f.len = co::kNavFrameLength[i];
    f.stamp_ns = s.stamp_ns;
  }
  std::uint8_t* d0 = out.frame[0].data.data();
  co::put_i32(d0, p[0]);
  co::put_i32(d0 + 4, p[1]);
  std::uint8_t* d1 = out.frame[1].data.data();
  co::put_i32(d1, p[2]);
  co::put_i32(d1 + 4, qv[0]);
  std::uint8_t* d2 = out.frame[2].data.data();
  co::put_i32(d2, qv[1]);
  co::put_i32(d2 + 4, qv[2]);
  std::uint8_t* d3 = out.frame[3].data.data();
  for (std::size_t i = 0; i < 3; ++i) co::put_i16(d3 + 2 * i, w[i]);
  d3[6] = sample_counter;
  d3[7] = out.flags;
  std::uint8_t* d4 = out.frame[4].data.data();
  for (std::size_t i = 0; i < 3; ++i) co::put_i16(d4 + 2 * i, v[i]);
  d4[6] = sample_counter;
  return out;
}

NavigationSensor::NavigationSensor(hal::CanPort& port, const NavigationSensorConfig& config)
    : CanopenSlave(port, config.node_id, kDeviceTypeNavigation, config.identity),
      error_(config.error),
      rng_(config.error.seed) {
  set_fd_pdos(config.fd_pdos);
}

void NavigationSensor::on_sync(std::uint8_t counter) {
  if (counter == 0) {
    own_count_ = static_cast<std::uint8_t>(own_count_ >= co::kSyncCounterOverflow ? 1 : own_count_ + 1);
    phase_ = own_count_;
  } else {
    phase_ = counter;
  }
  synced_ = true;
}

void NavigationSensor::publish(const hal::BaseNavState& state, std::uint64_t now_ns) {
  if (!synced_) return;
  synced_ = false;
  if (!operational()) return;
  const int k = static_cast<int>(phase_) - static_cast<int>(co::kNavFirstCounter);
  if (k == 0) {
    hal::BaseNavState stamped = state;
    stamped.stamp_ns = now_ns;
    if (error_.active()) stamped = apply_nav_error(stamped, error_, rng_);
    frames_ = encode_nav_frames(stamped, sample_counter_, node_id());
    ++sample_counter_;
    ++samples_;
    if (frames_.flags != 0) ++flagged_samples_;
    next_frame_ = 0;
  }
  if (next_frame_ >= 0 && k == next_frame_) {
    send_pdo(frames_.frame[static_cast<std::size_t>(k)]);
    ++frames_sent_;
    next_frame_ = k + 1 < co::kNavFrames ? k + 1 : -1;
  }
}

void NavigationSensor::on_nmt_state(co::NmtState /*from*/, co::NmtState /*to*/) {
  next_frame_ = -1;  // frames of a sample are only sent in one stretch of operational
  synced_ = false;
}

void NavigationSensor::on_reset_communication() {
  own_count_ = 0;
  next_frame_ = -1;
  synced_ = false;
}

}  // namespace ff::sim
