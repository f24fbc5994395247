// The stored configuration: scenario → bytes (tools/run/stored_config_writer) → the
// firmware's reader (firmware/app/stored_config) gives back exactly what the host runs are built
// from; a truncated, foreign or out-of-range block is refused with the field named, without a read
// past the end of the input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/firmware/app/stored_config.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/setup.hpp"
#include "ff/tools/run/stored_config_writer.hpp"

namespace {

using ff::description::Mode;
using ff::description::Scenario;
using ff::description::VelocityDrive;

Scenario load(const std::string& name) {
  Scenario s;
  std::string error;
  EXPECT_TRUE(ff::description::load_scenario(std::string(FF_SCENARIOS_DIR) + "/" + name, s, error)) << error;
  return s;
}

// Bit for bit (NaN never appears; infinities must survive as infinities).
bool same(double a, double b) { return ff::app::bits_of(a) == ff::app::bits_of(b); }
#define EXPECT_SAME(a, b) EXPECT_TRUE(same((a), (b))) << #a << " = " << (a) << ", " << #b << " = " << (b)

template <typename M>
void expect_same_matrix(const M& a, const M& b, const char* what) {
  for (Eigen::Index r = 0; r < a.rows(); ++r)
    for (Eigen::Index c = 0; c < a.cols(); ++c) EXPECT_TRUE(same(a(r, c), b(r, c))) << what << "(" << r << ", " << c << ")";
}

void expect_same(const ff::executive::ExecutiveConfig& a, const ff::executive::ExecutiveConfig& b) {
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_SAME(a.inner_period, b.inner_period);
  EXPECT_EQ(a.minor_frames_per_outer, b.minor_frames_per_outer);
  EXPECT_SAME(a.gains.kp, b.gains.kp);
  EXPECT_SAME(a.gains.ko, b.gains.ko);
  expect_same_matrix(a.gains.k_lv, b.gains.k_lv, "k_lv");
  expect_same_matrix(a.gains.k_av, b.gains.k_av, "k_av");
  EXPECT_SAME(a.gains.alpha_l, b.gains.alpha_l);
  EXPECT_SAME(a.gains.alpha_a, b.gains.alpha_a);
  EXPECT_SAME(a.gains.beta_l, b.gains.beta_l);
  EXPECT_SAME(a.gains.beta_a, b.gains.beta_a);
  EXPECT_EQ(a.gains.task_rows, b.gains.task_rows);
  const ff::control::NullSpaceGains& na = a.gains.null_space;
  const ff::control::NullSpaceGains& nb = b.gains.null_space;
  EXPECT_EQ(na.form, nb.form);
  for (std::size_t i = 0; i < na.damping.size(); ++i) EXPECT_SAME(na.damping[i], nb.damping[i]);
  EXPECT_SAME(na.singular_eigenvalue, nb.singular_eigenvalue);
  EXPECT_EQ(na.reaction, nb.reaction);
  EXPECT_SAME(na.attitude_gain, nb.attitude_gain);
  EXPECT_SAME(na.reaction_damping, nb.reaction_damping);
  expect_same_matrix(a.path.displacement, b.path.displacement, "path.displacement");
  EXPECT_SAME(a.path.duration, b.path.duration);
  expect_same_matrix(a.path.rotation_axis, b.path.rotation_axis, "path.rotation_axis");
  EXPECT_SAME(a.path.rotation_angle, b.path.rotation_angle);
}

template <int N>
void expect_same(const ff::fault::FaultConfig<N>& a, const ff::fault::FaultConfig<N>& b) {
  expect_same_matrix(a.position_min, b.position_min, "position_min");
  expect_same_matrix(a.position_max, b.position_max, "position_max");
  expect_same_matrix(a.velocity_max, b.velocity_max, "velocity_max");
  expect_same_matrix(a.torque_max, b.torque_max, "torque_max");
  expect_same_matrix(a.command_max, b.command_max, "command_max");
  EXPECT_EQ(a.joint_stale_ns, b.joint_stale_ns);
  EXPECT_EQ(a.nav_stale_ns, b.nav_stale_ns);
  EXPECT_SAME(a.encoder_tolerance_rad, b.encoder_tolerance_rad);
  EXPECT_SAME(a.implausible_joint_rate, b.implausible_joint_rate);
  EXPECT_SAME(a.nav_position_limit_m, b.nav_position_limit_m);
  EXPECT_SAME(a.implausible_base_speed, b.implausible_base_speed);
  EXPECT_SAME(a.implausible_base_rate, b.implausible_base_rate);
  EXPECT_EQ(a.slip_run_limit, b.slip_run_limit);
  EXPECT_SAME(a.rest_velocity_rad_s, b.rest_velocity_rad_s);
  EXPECT_SAME(a.hold_damping, b.hold_damping);
  EXPECT_EQ(a.safety.rest_frames, b.safety.rest_frames);
  EXPECT_EQ(a.safety.safe_hold_timeout_ns, b.safety.safe_hold_timeout_ns);
}

void expect_same(const ff::model::BodyInertia& a, const ff::model::BodyInertia& b, const char* what) {
  EXPECT_TRUE(same(a.mass, b.mass)) << what;
  expect_same_matrix(a.com, b.com, what);
  expect_same_matrix(a.inertia_com, b.inertia_com, what);
}

template <int N>
void expect_same(const ff::model::ModelParams<N>& a, const ff::model::ModelParams<N>& b) {
  expect_same(a.base, b.base, "base");
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
    expect_same_matrix(a.joint_placement[i].rotation, b.joint_placement[i].rotation, "joint rotation");
    expect_same_matrix(a.joint_placement[i].translation, b.joint_placement[i].translation, "joint translation");
    expect_same_matrix(a.joint_axis[i], b.joint_axis[i], "joint axis");
    expect_same(a.link[i], b.link[i], "link");
  }
  expect_same_matrix(a.end_effector.rotation, b.end_effector.rotation, "end effector rotation");
  expect_same_matrix(a.end_effector.translation, b.end_effector.translation, "end effector translation");
}

// A tripwire: a field added to one of the stored structs must be added to the stored
// configuration (writer, reader, layout comment, version) and to the comparisons above; then update
// these sizes (x86-64).
static_assert(sizeof(ff::canopen::MasterConfig) == 80, "MasterConfig changed: store the new field");
static_assert(sizeof(ff::executive::ExecutiveConfig) == 456, "ExecutiveConfig changed: store the new field");
static_assert(sizeof(ff::fault::FaultConfig<3>) == 216, "FaultConfig changed: store the new field");
static_assert(sizeof(ff::fault::FaultConfig<7>) == 376, "FaultConfig changed: store the new field");
static_assert(sizeof(ff::app::CommandLimits) == 40, "CommandLimits changed: store the new field");
static_assert(sizeof(ff::app::BusNodeConfig) == 12, "BusNodeConfig changed: store the new field");
static_assert(sizeof(ff::app::ControllerConfig<3>) == 808, "ControllerConfig changed: store the new field");

// The layout's size (stored_config.hpp): header, master, executive, warm-up, commands, node,
// faults, model, end.
constexpr std::size_t layout_size(int n) {
  const auto N = static_cast<std::size_t>(n);
  return 17 + (29 + 6 + 2 * N) + (268 + 27 + 8 * N) + 4 + 36 + 9 + (40 * N + 88) + (200 + 224 * N) + 4;
}

// A source over exactly `size` bytes that records every call: a read that would pass the end is
// refused (and counted), and nothing may be asked for after that.
class StrictSource final : public ff::app::ByteSource {
 public:
  explicit StrictSource(const std::vector<std::uint8_t>& b) : b_(b) {}
  bool read(void* out, std::size_t size) override {
    if (refused_ > 0) ++calls_after_refusal_;
    if (size > b_.size() - pos_) {
      ++refused_;
      return false;
    }
    std::memcpy(out, b_.data() + pos_, size);
    pos_ += size;
    return true;
  }
  std::size_t pos_ = 0;
  int refused_ = 0, calls_after_refusal_ = 0;

 private:
  const std::vector<std::uint8_t>& b_;
};

template <int N>
bool read_all(const std::vector<std::uint8_t>& bytes, ff::app::ControllerConfig<N>& c, ff::model::ModelParams<N>& p,
              const char*& error) {
  StrictSource src(bytes);
  ff::app::Reader in(src);
  ff::app::StoredConfigHeader h;
  error = nullptr;
  if (!ff::app::read_config_header(in, h)) {
    error = "header";
    return false;
  }
  return ff::app::read_config<N>(in, h, c, p, error);
}

template <int N>
void round_trip(const std::string& scenario_name, Mode mode, VelocityDrive drive) {
  SCOPED_TRACE(scenario_name + " " + ff::description::to_string(mode) + " " + ff::description::to_string(drive));
  const Scenario s = load(scenario_name);
  std::vector<std::uint8_t> bytes;
  std::string error;
  ASSERT_TRUE(ff::tools::write_stored_config(s, mode, drive, bytes, error)) << error;
  EXPECT_EQ(bytes.size(), layout_size(N));

  StrictSource src(bytes);
  ff::app::Reader in(src);
  ff::app::StoredConfigHeader h;
  ASSERT_TRUE(ff::app::read_config_header(in, h));
  EXPECT_EQ(h.version, ff::app::kConfigVersion);
  EXPECT_EQ(h.joints, static_cast<std::uint32_t>(N));
  EXPECT_EQ(h.mode, mode == Mode::kVelocity ? 1 : 0);
  ff::app::ControllerConfig<N> c;
  ff::model::ModelParams<N> p;
  const char* what = nullptr;
  ASSERT_TRUE((ff::app::read_config<N>(in, h, c, p, what))) << what;
  EXPECT_EQ(what, nullptr);
  EXPECT_EQ(src.pos_, bytes.size()) << "the reader stops at the end marker";
  EXPECT_EQ(src.refused_, 0);

  expect_same(ff::tools::executive_config(s, mode), c.executive);
  expect_same<N>(ff::tools::fault_config<N>(s, mode, drive), c.faults);
  ff::model::ModelParams<N> expected_params;
  ASSERT_TRUE(ff::description::to_model_params<N>(s.robot, expected_params, error)) << error;
  expect_same<N>(expected_params, p);

  const ff::canopen::MasterConfig defaults{};
  EXPECT_EQ(c.master.mode, mode == Mode::kVelocity ? ff::hal::CommandMode::kVelocity : ff::hal::CommandMode::kTorque);
  EXPECT_SAME(c.master.cycle_period_s, s.rates.inner_period);
  EXPECT_EQ(c.master.rated_torque_mnm, defaults.rated_torque_mnm);
  EXPECT_EQ(c.master.navigation_node, defaults.navigation_node);
  EXPECT_EQ(c.master.boot_timeout_ms, defaults.boot_timeout_ms);
  EXPECT_EQ(c.master.sdo_timeout_ms, defaults.sdo_timeout_ms);
  EXPECT_EQ(c.master.enable_timeout_ms, defaults.enable_timeout_ms);
  EXPECT_EQ(c.master.heartbeat_consumer_ms, defaults.heartbeat_consumer_ms);
  EXPECT_EQ(c.master.heartbeat_period_ms, defaults.heartbeat_period_ms);
  const ff::canopen::BusAssignment expected_buses = ff::tools::bus_assignment(s.bus, N);
  EXPECT_EQ(c.master.buses.bus_count, expected_buses.bus_count);
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
    EXPECT_EQ(c.master.buses.joint_node[j], expected_buses.joint_node[j]) << "joint " << j;
    EXPECT_EQ(c.master.buses.joint_bus[j], expected_buses.joint_bus[j]) << "joint " << j;
  }
  EXPECT_EQ(c.master.buses.nav_node, expected_buses.nav_node);
  EXPECT_EQ(c.master.buses.nav_bus, expected_buses.nav_bus);
  EXPECT_EQ(c.master.buses.fd_buses, expected_buses.fd_buses);
  EXPECT_EQ(c.warmup_cycle_limit, ff::app::ControllerConfig<N>{}.warmup_cycle_limit);
  const ff::app::CommandLimits cl{};
  EXPECT_SAME(c.commands.max_duration_s, cl.max_duration_s);
  EXPECT_SAME(c.commands.quaternion_tolerance, cl.quaternion_tolerance);
  EXPECT_SAME(c.commands.reach_margin, cl.reach_margin);
  EXPECT_SAME(c.commands.dls_damping, cl.dls_damping);
  EXPECT_EQ(c.commands.per_cycle, cl.per_cycle);
  const ff::app::BusNodeConfig node = ff::tools::bus_node_config(s.bus);
  EXPECT_EQ(c.node.node_id, node.node_id);
  EXPECT_EQ(c.node.bus, node.bus);
  EXPECT_EQ(c.node.heartbeat_ms, node.heartbeat_ms);
  EXPECT_EQ(c.node.telemetry_every, node.telemetry_every);
  EXPECT_EQ(c.node.serial, node.serial);

  // The same through the file helpers' decoder.
  ff::app::ControllerConfig<N> c2;
  ff::model::ModelParams<N> p2;
  ASSERT_TRUE(ff::tools::decode_stored_config<N>(bytes, "mem", c2, p2, error)) << error;
  expect_same<N>(c.faults, c2.faults);
}

TEST(StoredConfig, RoundTripPaperN3) {
  round_trip<3>("paper.yaml", Mode::kTorque, VelocityDrive::kIdeal);
  round_trip<3>("paper.yaml", Mode::kVelocity, VelocityDrive::kIdeal);
  round_trip<3>("paper.yaml", Mode::kVelocity, VelocityDrive::kPi);
  round_trip<3>("singular.yaml", Mode::kVelocity, VelocityDrive::kIdeal);
}

TEST(StoredConfig, RoundTripArm7N7) {
  round_trip<7>("arm7_reach.yaml", Mode::kTorque, VelocityDrive::kIdeal);
  round_trip<7>("arm7_reach.yaml", Mode::kVelocity, VelocityDrive::kIdeal);
  round_trip<7>("arm7_singular.yaml", Mode::kVelocity, VelocityDrive::kIdeal);
}

// The fault limits carry infinities (no limit) through unchanged, and the torque limit follows
// the mode and drive as fault_config() sets it.
TEST(StoredConfig, InfiniteLimitsSurvive) {
  const Scenario s = load("paper.yaml");
  std::vector<std::uint8_t> bytes;
  std::string error;
  ASSERT_TRUE(ff::tools::write_stored_config(s, Mode::kVelocity, VelocityDrive::kIdeal, bytes, error)) << error;
  ff::app::ControllerConfig<3> c;
  ff::model::ModelParams<3> p;
  const char* what = nullptr;
  ASSERT_TRUE(read_all<3>(bytes, c, p, what)) << what;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isinf(c.faults.torque_max(i)) && c.faults.torque_max(i) > 0);  // ideal drive
}

template <int N>
void truncated_everywhere(const std::string& scenario_name) {
  const Scenario s = load(scenario_name);
  std::vector<std::uint8_t> bytes;
  std::string error;
  ASSERT_TRUE(ff::tools::write_stored_config(s, Mode::kVelocity, VelocityDrive::kIdeal, bytes, error)) << error;
  for (std::size_t k = 0; k < bytes.size(); ++k) {
    // A block of exactly k bytes of its own: a read past its end is a heap overflow under ASan.
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(k));
    StrictSource src(cut);
    ff::app::Reader in(src);
    ff::app::StoredConfigHeader h;
    const bool header = ff::app::read_config_header(in, h);
    if (k < 17) {
      EXPECT_FALSE(header) << "k = " << k;
    } else {
      ASSERT_TRUE(header) << "k = " << k;
      ff::app::ControllerConfig<N> c;
      ff::model::ModelParams<N> p;
      const char* what = nullptr;
      EXPECT_FALSE((ff::app::read_config<N>(in, h, c, p, what))) << "k = " << k;
      ASSERT_NE(what, nullptr) << "k = " << k;
      EXPECT_NE(std::string(what).find("truncated"), std::string::npos) << "k = " << k << ": " << what;
    }
    EXPECT_LE(src.pos_, k);
    EXPECT_EQ(src.refused_, 1) << "k = " << k << ": the read that passed the end";
    EXPECT_EQ(src.calls_after_refusal_, 0) << "k = " << k << ": nothing is read after the end";
  }
}

TEST(StoredConfig, TruncatedAtEveryOffsetN3) { truncated_everywhere<3>("paper.yaml"); }
TEST(StoredConfig, TruncatedAtEveryOffsetN7) { truncated_everywhere<7>("arm7_reach.yaml"); }

std::vector<std::uint8_t> paper_bytes(Mode mode = Mode::kTorque) {
  const Scenario s = load("paper.yaml");
  std::vector<std::uint8_t> bytes;
  std::string error;
  EXPECT_TRUE(ff::tools::write_stored_config(s, mode, VelocityDrive::kIdeal, bytes, error)) << error;
  return bytes;
}

TEST(StoredConfig, WrongMagicOrVersionRefusedByTheHeader) {
  std::vector<std::uint8_t> bytes = paper_bytes();
  {
    std::vector<std::uint8_t> b = bytes;
    b[0] = 'X';
    StrictSource src(b);
    ff::app::Reader in(src);
    ff::app::StoredConfigHeader h;
    EXPECT_FALSE(ff::app::read_config_header(in, h));
  }
  {
    std::vector<std::uint8_t> b = bytes;
    b[8] = 1;  // version 1: the layout before the bus assignment was stored
    StrictSource src(b);
    ff::app::Reader in(src);
    ff::app::StoredConfigHeader h;
    EXPECT_FALSE(ff::app::read_config_header(in, h));
    EXPECT_EQ(h.version, 1u);
  }
  // A replay input is not a stored configuration.
  std::vector<std::uint8_t> replay = {'F', 'F', 'R', 'E', 'P', 'L', 'A', 'Y', 2, 0, 0, 0};
  StrictSource src(replay);
  ff::app::Reader in(src);
  ff::app::StoredConfigHeader h;
  EXPECT_FALSE(ff::app::read_config_header(in, h));
}

TEST(StoredConfig, WrongJointCountRefused) {
  const std::vector<std::uint8_t> bytes = paper_bytes();
  ff::app::ControllerConfig<7> c7;
  ff::model::ModelParams<7> p7;
  const char* what = nullptr;
  EXPECT_FALSE(read_all<7>(bytes, c7, p7, what));
  ASSERT_NE(what, nullptr);
  EXPECT_NE(std::string(what).find("joint count"), std::string::npos) << what;

  std::vector<std::uint8_t> b = bytes;
  b[12] = 4;  // joints = 4, read by the N = 3 firmware
  ff::app::ControllerConfig<3> c3;
  ff::model::ModelParams<3> p3;
  EXPECT_FALSE(read_all<3>(b, c3, p3, what));
  ASSERT_NE(what, nullptr);
  EXPECT_NE(std::string(what).find("joint count"), std::string::npos) << what;
}

TEST(StoredConfig, BadModeAndEndMarkerRefused) {
  std::vector<std::uint8_t> b = paper_bytes();
  ff::app::ControllerConfig<3> c;
  ff::model::ModelParams<3> p;
  const char* what = nullptr;
  b[16] = 2;
  EXPECT_FALSE(read_all<3>(b, c, p, what));
  EXPECT_NE(std::string(what).find("mode"), std::string::npos) << what;
  b = paper_bytes();
  b[b.size() - 1] = '?';
  EXPECT_FALSE(read_all<3>(b, c, p, what));
  EXPECT_NE(std::string(what).find("end marker"), std::string::npos) << what;
}

// Each value out of its range, written by the encoder and refused by the reader with its field.
TEST(StoredConfig, OutOfRangeValuesRefusedNamingTheField) {
  const Scenario s = load("paper.yaml");
  ff::model::ModelParams<3> params;
  std::string error;
  ASSERT_TRUE(ff::description::to_model_params<3>(s.robot, params, error)) << error;
  const ff::app::ControllerConfig<3> good = ff::tools::controller_config<3>(s, Mode::kTorque, VelocityDrive::kIdeal);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  struct Case {
    const char* field;
    void (*change)(ff::app::ControllerConfig<3>&, ff::model::ModelParams<3>&, double nan, double inf);
  };
  const Case cases[] = {
      {"master.rated_torque_mnm", [](auto& c, auto&, double, double) { c.master.rated_torque_mnm = 0; }},
      {"master.navigation_node", [](auto&, auto&, double, double) {}},  // patched in the bytes below
      {"master.sdo_timeout_ms", [](auto& c, auto&, double, double) { c.master.sdo_timeout_ms = 0; }},
      {"master.cycle_period_s", [](auto& c, auto&, double, double i) { c.master.cycle_period_s = i; }},
      {"executive.inner_period", [](auto& c, auto&, double, double) { c.executive.inner_period = -0.001; }},
      {"differs from master.cycle_period_s", [](auto& c, auto&, double, double) { c.executive.inner_period = 0.002; }},
      {"executive.minor_frames_per_outer", [](auto& c, auto&, double, double) { c.executive.minor_frames_per_outer = 0; }},
      {"executive.gains.kp", [](auto& c, auto&, double n, double) { c.executive.gains.kp = n; }},
      {"executive.gains.ko", [](auto& c, auto&, double, double i) { c.executive.gains.ko = i; }},
      {"executive.gains.k_lv", [](auto& c, auto&, double, double) { c.executive.gains.k_lv(1, 1) = -1.0; }},
      {"executive.gains.k_av", [](auto& c, auto&, double, double) { c.executive.gains.k_av(0, 1) = 10.0; }},
      {"executive.gains.beta_l", [](auto& c, auto&, double, double) { c.executive.gains.beta_l = 1.5; }},
      {"executive.gains.alpha_a", [](auto& c, auto&, double n, double) { c.executive.gains.alpha_a = n; }},
      {"executive.gains.task_rows", [](auto& c, auto&, double, double) { c.executive.gains.task_rows = 0x40; }},
      {"executive.gains.null_space.form",
       [](auto& c, auto&, double, double) { c.executive.gains.null_space.form = static_cast<ff::control::NullSpaceForm>(3); }},
      {"executive.gains.null_space.damping", [](auto& c, auto&, double n, double) { c.executive.gains.null_space.damping[1] = n; }},
      {"executive.gains.null_space.singular_eigenvalue",
       [](auto& c, auto&, double, double) { c.executive.gains.null_space.singular_eigenvalue = 0.0; }},
      {"executive.gains.null_space.attitude_gain",
       [](auto& c, auto&, double, double i) { c.executive.gains.null_space.attitude_gain = -i; }},
      {"executive.gains.null_space.reaction_damping",
       [](auto& c, auto&, double n, double) { c.executive.gains.null_space.reaction_damping = n; }},
      {"executive.gains.null_space.reaction", [](auto& c, auto&, double, double) {
         c.executive.gains.null_space.form = ff::control::NullSpaceForm::kJointDamping;
         c.executive.gains.null_space.reaction = true;
       }},
      {"executive.path.duration", [](auto& c, auto&, double, double) { c.executive.path.duration = 0.0; }},
      {"executive.path.displacement", [](auto& c, auto&, double n, double) { c.executive.path.displacement(2) = n; }},
      {"executive.path.rotation_axis",
       [](auto& c, auto&, double, double) {
         c.executive.path.rotation_angle = 0.5;
         c.executive.path.rotation_axis = Eigen::Vector3d(0, 0, 2);
       }},
      {"warmup_cycle_limit", [](auto& c, auto&, double, double) { c.warmup_cycle_limit = 0; }},
      {"commands.max_duration_s", [](auto& c, auto&, double, double i) { c.commands.max_duration_s = i; }},
      {"commands.quaternion_tolerance", [](auto& c, auto&, double, double) { c.commands.quaternion_tolerance = 0.0; }},
      {"commands.reach_margin", [](auto& c, auto&, double n, double) { c.commands.reach_margin = n; }},
      {"commands.dls_damping", [](auto& c, auto&, double, double) { c.commands.dls_damping = -1.0; }},
      {"commands.per_cycle", [](auto& c, auto&, double, double) { c.commands.per_cycle = 0; }},
      {"node.node_id", [](auto& c, auto&, double, double) { c.node.node_id = 128; }},
      {"node.node_id", [](auto& c, auto&, double, double) { c.node.node_id = 2; }},   // joint 2's
      {"node.node_id", [](auto& c, auto&, double, double) { c.node.node_id = 33; }},  // the navigation node's second
      {"node.bus", [](auto& c, auto&, double, double) {
         c.node.node_id = 40;
         c.node.bus = 1;  // the paper layout has one bus
       }},
      {"node.telemetry_every", [](auto& c, auto&, double, double) {
         c.node.node_id = 40;
         c.node.telemetry_every = 0;
       }},
      {"node.telemetry_every", [](auto& c, auto&, double, double) {
         c.node.node_id = 40;
         c.node.telemetry_every = 241;
       }},
      {"faults.position_min/position_max", [](auto& c, auto&, double, double) { c.faults.position_min(1) = 4.0; }},
      {"faults.position_min/position_max", [](auto& c, auto&, double n, double) { c.faults.position_max(2) = n; }},
      {"faults.velocity_max", [](auto& c, auto&, double, double) { c.faults.velocity_max(0) = 0.0; }},
      {"faults.torque_max", [](auto& c, auto&, double n, double) { c.faults.torque_max(2) = n; }},
      {"faults.command_max", [](auto& c, auto&, double, double i) { c.faults.command_max(1) = -i; }},
      {"faults.joint_stale_ns", [](auto& c, auto&, double, double) { c.faults.joint_stale_ns = 0; }},
      {"faults.encoder_tolerance_rad", [](auto& c, auto&, double n, double) { c.faults.encoder_tolerance_rad = n; }},
      {"faults.slip_run_limit", [](auto& c, auto&, double, double) { c.faults.slip_run_limit = 0; }},
      {"faults.rest_velocity_rad_s", [](auto& c, auto&, double, double i) { c.faults.rest_velocity_rad_s = i; }},
      {"faults.hold_damping", [](auto& c, auto&, double, double) { c.faults.hold_damping = 0.9; }},
      {"faults.safety.rest_frames", [](auto& c, auto&, double, double) { c.faults.safety.rest_frames = -1; }},
      {"faults.safety.safe_hold_timeout_ns", [](auto& c, auto&, double, double) { c.faults.safety.safe_hold_timeout_ns = 0; }},
      {"model.base", [](auto&, auto& p, double, double i) { p.base.mass = i; }},
      {"model.base", [](auto&, auto& p, double, double) { p.base.inertia_com(0, 1) = 5.0; }},
      {"model.link", [](auto&, auto& p, double, double) { p.link[1].mass = 0.0; }},
      {"model.link", [](auto&, auto& p, double n, double) { p.link[2].com(0) = n; }},
      {"model.joint_axis", [](auto&, auto& p, double, double) { p.joint_axis[0] = Eigen::Vector3d(0, 0.5, 0.5); }},
      {"model.joint_placement.rotation", [](auto&, auto& p, double, double) { p.joint_placement[1].rotation(0, 0) = 1.1; }},
      {"model.joint_placement.translation", [](auto&, auto& p, double n, double) { p.joint_placement[2].translation(1) = n; }},
      {"model.end_effector.rotation",
       [](auto&, auto& p, double, double) { p.end_effector.rotation = -Eigen::Matrix3d::Identity(); }},
      {"model.end_effector.translation", [](auto&, auto& p, double, double i) { p.end_effector.translation(0) = i; }},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.field);
    ff::app::ControllerConfig<3> c = good;
    ff::model::ModelParams<3> p = params;
    k.change(c, p, nan, inf);
    std::vector<std::uint8_t> bytes;
    ff::tools::encode_stored_config<3>(c, p, bytes);
    if (std::string(k.field) == "master.navigation_node") bytes[17 + 4] = 7;
    ff::app::ControllerConfig<3> back;
    ff::model::ModelParams<3> back_params;
    const char* what = nullptr;
    EXPECT_FALSE(read_all<3>(bytes, back, back_params, what));
    ASSERT_NE(what, nullptr);
    EXPECT_NE(std::string(what).find(k.field), std::string::npos) << what;
  }
  // And the unchanged configuration passes.
  std::vector<std::uint8_t> bytes;
  ff::tools::encode_stored_config<3>(good, params, bytes);
  ff::app::ControllerConfig<3> back;
  ff::model::ModelParams<3> back_params;
  const char* what = nullptr;
  EXPECT_TRUE(read_all<3>(bytes, back, back_params, what)) << what;
}

// The controller's own node survives the block: every field, at the edges of its ranges; node-id 0
// (no node) takes any other value as it is.
TEST(StoredConfig, ControllerNodeRoundTrip) {
  const Scenario s = load("paper.yaml");
  ff::model::ModelParams<3> params;
  std::string error;
  ASSERT_TRUE(ff::description::to_model_params<3>(s.robot, params, error)) << error;
  ff::app::ControllerConfig<3> good = ff::tools::controller_config<3>(s, Mode::kVelocity, VelocityDrive::kIdeal);
  EXPECT_EQ(good.node.node_id, 0);  // the paper layout has no controller node
  const ff::app::BusNodeConfig nodes[] = {
      {40, 0, 100, 10, 0x12345678u}, {127, 0, 0, 1, 0xFFFFFFFFu}, {4, 0, 65535, 240, 1u}, {0, 9, 7, 0, 3u}};
  for (const ff::app::BusNodeConfig& n : nodes) {
    SCOPED_TRACE(static_cast<int>(n.node_id));
    good.node = n;
    std::vector<std::uint8_t> bytes;
    ff::tools::encode_stored_config<3>(good, params, bytes);
    EXPECT_EQ(bytes.size(), layout_size(3));
    ff::app::ControllerConfig<3> back;
    ff::model::ModelParams<3> back_params;
    const char* what = nullptr;
    ASSERT_TRUE(read_all<3>(bytes, back, back_params, what)) << what;
    EXPECT_EQ(back.node.node_id, n.node_id);
    EXPECT_EQ(back.node.bus, n.bus);
    EXPECT_EQ(back.node.heartbeat_ms, n.heartbeat_ms);
    EXPECT_EQ(back.node.telemetry_every, n.telemetry_every);
    EXPECT_EQ(back.node.serial, n.serial);
    EXPECT_EQ(back.commands.per_cycle, good.commands.per_cycle);  // the fields around it are in place
    EXPECT_SAME(back.faults.position_min(0), good.faults.position_min(0));
  }
}

// The writer refuses what the firmware would refuse, naming the scenario's file.
TEST(StoredConfig, WriterRefusesNamingTheFile) {
  Scenario s = load("paper.yaml");
  s.gains.beta_l = 2.0;  // past the loader's check: the firmware's own range
  std::vector<std::uint8_t> bytes;
  std::string error;
  EXPECT_FALSE(ff::tools::write_stored_config(s, Mode::kTorque, VelocityDrive::kIdeal, bytes, error));
  EXPECT_NE(error.find("paper.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("executive.gains.beta_l"), std::string::npos) << error;

  s = load("paper.yaml");
  s.robot.joints.pop_back();  // two joints: not a joint count the firmware is built for
  EXPECT_FALSE(ff::tools::write_stored_config(s, Mode::kTorque, VelocityDrive::kIdeal, bytes, error));
  EXPECT_NE(error.find("paper_planar.urdf"), std::string::npos) << error;
  EXPECT_NE(error.find("2 joints"), std::string::npos) << error;
}

// Trailing bytes after the end marker are refused by the file decoder (a file of its own holds
// exactly one configuration).
TEST(StoredConfig, DecoderRefusesTrailingBytes) {
  std::vector<std::uint8_t> b = paper_bytes(Mode::kVelocity);
  b.push_back(0);
  ff::app::ControllerConfig<3> c;
  ff::model::ModelParams<3> p;
  std::string error;
  EXPECT_FALSE(ff::tools::decode_stored_config<3>(b, "x.cfg", c, p, error));
  EXPECT_NE(error.find("x.cfg: 1 bytes after the end"), std::string::npos) << error;
}

// The golden block the firmware's cross tests decode (stored_config_reader_tests) is what the
// writer gives today: regenerate it with `freefloat config sim/scenarios/paper.yaml --mode
// velocity --out tests/data/stored_config/paper-velocity.cfg` when the layout changes.
TEST(StoredConfig, WriterGivesTheGoldenBlock) {
  const std::vector<std::uint8_t> bytes = paper_bytes(Mode::kVelocity);
  std::vector<std::uint8_t> golden;
  std::FILE* f = std::fopen(FF_STORED_CONFIG_GOLDEN, "rb");
  ASSERT_NE(f, nullptr) << FF_STORED_CONFIG_GOLDEN;
  std::uint8_t block[512];
  for (std::size_t k; (k = std::fread(block, 1, sizeof block, f)) > 0;) golden.insert(golden.end(), block, block + k);
  std::fclose(f);
  EXPECT_TRUE(bytes == golden) << "the writer's bytes differ from " << FF_STORED_CONFIG_GOLDEN;
}

}  // namespace
