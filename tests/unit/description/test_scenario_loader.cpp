// load_scenario(): the scenarios of sim/scenarios, and bad input (variants of paper.yaml written to
// a temporary folder; robot fixtures in data/).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"

namespace fd = ff::description;

namespace {

const std::string kData = FF_TEST_DATA_DIR;
const std::string kScenarios = FF_SCENARIOS_DIR;
const std::string kRobots = FF_ROBOTS_DIR;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

fd::Scenario load_ok(const std::string& path) {
  fd::Scenario s;
  std::string error;
  EXPECT_TRUE(fd::load_scenario(path, s, error)) << error;
  return s;
}

std::string load_error(const std::string& path) {
  fd::Scenario s;
  std::string error;
  EXPECT_FALSE(fd::load_scenario(path, s, error)) << path;
  EXPECT_FALSE(error.empty());
  return error;
}

#define EXPECT_CONTAINS(text, part)                          \
  EXPECT_NE(std::string(text).find(part), std::string::npos) \
      << "'" << (part) << "' not in: " << (text)

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// paper.yaml with `from` replaced by `to`, written as `name` into a temporary folder (with the
// robot path made absolute).
std::string paper_variant(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = read(kScenarios + "/paper.yaml");
  auto replace = [&text](const std::string& a, const std::string& b) {
    const auto pos = text.find(a);
    EXPECT_NE(pos, std::string::npos) << a;
    if (pos != std::string::npos) text.replace(pos, a.size(), b);
  };
  replace("robot: ../robots/paper_planar.urdf", "robot: " + kRobots + "/paper_planar.urdf");
  if (!from.empty()) replace(from, to);
  const auto dir = std::filesystem::path(testing::TempDir()) / "ff_description_tests";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST(PaperScenario, LoadsAsWritten) {
  const auto s = load_ok(kScenarios + "/paper.yaml");
  EXPECT_EQ(s.name, "paper");
  EXPECT_EQ(s.source_file, kScenarios + "/paper.yaml");
  ASSERT_EQ(s.robot.joints.size(), 3u);
  EXPECT_EQ(s.robot.end_effector_frame, "poi");
  ASSERT_EQ(s.initial.q.size(), 3u);
  EXPECT_DOUBLE_EQ(s.initial.q[0], 45 * kDeg);
  EXPECT_DOUBLE_EQ(s.initial.q[1], -90 * kDeg);
  EXPECT_DOUBLE_EQ(s.initial.q[2], 45 * kDeg);
  EXPECT_EQ(s.initial.dq, std::vector<double>(3, 0.0));
  EXPECT_FALSE(s.initial.base_velocity.has_value());
  EXPECT_FALSE(s.initial.base_angular_velocity.has_value());
  EXPECT_EQ(s.initial.base_attitude_wxyz, (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(s.path.displacement, (std::array<double, 3>{-1.5, 1.5, 0}));
  EXPECT_DOUBLE_EQ(s.path.duration, 10.0);
  EXPECT_EQ(s.path.orientation, "hold");
  EXPECT_DOUBLE_EQ(s.gains.kp, 50000);
  EXPECT_DOUBLE_EQ(s.gains.ko, 50000);
  EXPECT_EQ(s.gains.k_lv, (std::array<double, 3>{5000, 5000, 5000}));
  EXPECT_EQ(s.gains.k_av, (std::array<double, 3>{5000, 5000, 5000}));
  EXPECT_DOUBLE_EQ(s.gains.alpha_l, 0.8);
  EXPECT_DOUBLE_EQ(s.gains.alpha_a, 0.8);
  EXPECT_DOUBLE_EQ(s.gains.beta_l, 0.3);
  EXPECT_DOUBLE_EQ(s.gains.beta_a, 0.3);
  EXPECT_DOUBLE_EQ(s.rates.outer_period, 0.01);
  EXPECT_DOUBLE_EQ(s.rates.inner_period, 0.001);
  EXPECT_DOUBLE_EQ(s.rates.physics_dt, 5e-4);
  EXPECT_EQ(s.mode, fd::Mode::kTorque);
  EXPECT_EQ(s.drives.velocity_drive, fd::VelocityDrive::kIdeal);
  EXPECT_EQ(s.drives.torque_limit, std::vector<double>(3, 1e5));
  EXPECT_EQ(s.drives.pi_kp.size(), 3u);
  EXPECT_EQ(s.drives.pi_ki.size(), 3u);
  EXPECT_DOUBLE_EQ(s.duration, 15.0);
}

TEST(PaperScenario, PiDriveGainsArePositive) {
  // The PI run is the same scenario with `--drive pi`: its gains live in paper.yaml.
  const auto s = load_ok(kScenarios + "/paper.yaml");
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_GT(s.drives.pi_kp[i], 0.0);
    EXPECT_GT(s.drives.pi_ki[i], 0.0);
  }
}

TEST(Arm7Scenario, LoadsWithSlerpAndUrdfTorqueLimits) {
  const auto s = load_ok(kScenarios + "/arm7_reach.yaml");
  ASSERT_EQ(s.robot.joints.size(), 7u);
  EXPECT_EQ(s.robot.end_effector_frame, "tool");
  EXPECT_EQ(s.initial.q.size(), 7u);
  EXPECT_DOUBLE_EQ(s.initial.q[3], -70 * kDeg);
  EXPECT_EQ(s.path.orientation, "slerp");
  const double n = std::sqrt(0.3 * 0.3 + 0.5 * 0.5 + 0.8 * 0.8);
  EXPECT_NEAR(s.path.rotation_axis[0], 0.3 / n, 1e-15);
  EXPECT_NEAR(s.path.rotation_axis[1], 0.5 / n, 1e-15);
  EXPECT_NEAR(s.path.rotation_axis[2], 0.8 / n, 1e-15);
  EXPECT_NEAR(s.path.rotation_angle, 10 * kDeg, 1e-15);
  EXPECT_EQ(s.drives.torque_limit, (std::vector<double>{320, 320, 176, 176, 110, 40, 40}));
  EXPECT_DOUBLE_EQ(s.duration, 8.0);
}

TEST(Arm7Scenario, NullSpaceGainsAndTaskRowsLoad) {
  const auto singular = load_ok(kScenarios + "/arm7_singular.yaml");
  EXPECT_EQ(singular.gains.task_rows, 0x3F);
  EXPECT_EQ(singular.gains.null_space.form, "projected");
  EXPECT_EQ(singular.gains.null_space.damping, std::vector<double>(7, 20.0));
  EXPECT_DOUBLE_EQ(singular.gains.null_space.singular_eigenvalue, 0.01);
  EXPECT_FALSE(singular.gains.null_space.reaction);
  const auto position = load_ok(kScenarios + "/arm7_reach_position.yaml");
  EXPECT_EQ(position.gains.task_rows, 0x07);
  EXPECT_TRUE(position.gains.null_space.reaction);
  EXPECT_DOUBLE_EQ(position.gains.null_space.attitude_gain, 5.0);
  EXPECT_DOUBLE_EQ(position.gains.null_space.reaction_damping, 1e-3);
  const auto paper = load_ok(kScenarios + "/paper.yaml");  // no term: the paper's law as it was
  EXPECT_EQ(paper.gains.task_rows, 0x3F);
  EXPECT_EQ(paper.gains.null_space.form, "none");
  EXPECT_TRUE(paper.gains.null_space.damping.empty());
}

TEST(ScenarioDefaults, OptionalSectionsTakeDefaults) {
  // No rates and no drives: T = 0.01, T1 = 0.001, dt = 1e-4; URDF effort limits; ideal drive.
  std::string path = paper_variant("defaults.yaml", "rates:", "unused_rates:");
  std::string text = read(path);
  const auto cut = [&text](const std::string& from, const std::string& to) {
    const auto a = text.find(from);
    const auto b = text.find(to, a);
    ASSERT_NE(a, std::string::npos);
    ASSERT_NE(b, std::string::npos);
    text.erase(a, b - a);
  };
  cut("unused_rates:", "\nmode:");
  cut("drives:", "\nduration: 15");
  std::ofstream(path) << text;
  const auto s = load_ok(path);
  EXPECT_DOUBLE_EQ(s.rates.outer_period, 0.01);
  EXPECT_DOUBLE_EQ(s.rates.inner_period, 0.001);
  EXPECT_DOUBLE_EQ(s.rates.physics_dt, 1e-4);
  EXPECT_EQ(s.drives.velocity_drive, fd::VelocityDrive::kIdeal);
  EXPECT_EQ(s.drives.torque_limit, std::vector<double>(3, 1e5));
  EXPECT_TRUE(s.drives.pi_kp.empty());
}

TEST(ScenarioBadInput, MissingField) {
  const auto e = load_error(paper_variant("missing_kp.yaml", "  kp: 50000\n", ""));
  EXPECT_CONTAINS(e, "missing_kp.yaml");
  EXPECT_CONTAINS(e, "missing field 'gains.kp'");
}

TEST(ScenarioBadInput, WrongNumberOfJoints) {
  const auto e = load_error(paper_variant("wrong_q.yaml", "q_deg: [45, -90, 45]", "q_deg: [45, -90]"));
  EXPECT_CONTAINS(e, "wrong_q.yaml");
  EXPECT_CONTAINS(e, "initial.q_deg has 2 values but robot 'paper_planar' has 3 joints");
}

// The scenario's robot line, after paper_variant made it absolute.
std::string robot_line(const std::string& dir, const std::string& file) { return "robot: " + dir + "/" + file; }

TEST(ScenarioBadInput, NonPositiveMassInRobot) {
  const auto e = load_error(paper_variant("bad_mass.yaml", robot_line(kRobots, "paper_planar.urdf"),
                                          robot_line(kData, "negative_mass.urdf")));
  EXPECT_CONTAINS(e, "bad_mass.yaml");
  EXPECT_CONTAINS(e, "negative_mass.urdf");
  EXPECT_CONTAINS(e, "link 'link2' has mass -1 (must be > 0)");
}

TEST(ScenarioBadInput, RobotIsNotUrdf) {
  const auto e = load_error(paper_variant("robot_not_urdf.yaml", robot_line(kRobots, "paper_planar.urdf"),
                                          robot_line(kData, "not_urdf.yaml")));
  EXPECT_CONTAINS(e, "robot_not_urdf.yaml");
  EXPECT_CONTAINS(e, "not_urdf.yaml is not URDF");
}

TEST(ScenarioBadInput, NotAScenario) {
  EXPECT_CONTAINS(load_error(kData + "/garbage.txt"), "garbage.txt");
  EXPECT_CONTAINS(load_error(kRobots + "/paper_planar.urdf"), "paper_planar.urdf");
  EXPECT_CONTAINS(load_error(kData + "/nothing_here.yaml"), "nothing_here.yaml: cannot open");
}

struct Variant {
  const char* file;
  const char* from;
  const char* to;
  const char* message;
};

TEST(ScenarioBadInput, ValidationNamesTheField) {
  const Variant variants[] = {
      {"neg_kp.yaml", "kp: 50000", "kp: -5", "field 'gains.kp' is -5, must be > 0"},
      {"neg_klv.yaml", "k_lv: [5000, 5000, 5000]", "k_lv: [5000, -1, 5000]",
       "'gains.k_lv[1]' is -1"},
      {"klv_size.yaml", "k_lv: [5000, 5000, 5000]", "k_lv: [5000, 5000]",
       "'gains.k_lv' has 2 values, expected 3"},
      {"neg_alpha.yaml", "alpha_l: 0.8", "alpha_l: -0.1", "'gains.alpha_l' is -0.1, must be >= 0"},
      {"beta.yaml", "beta_a: 0.3", "beta_a: 1.5", "'gains.beta_a' is 1.5, must be in [0, 1]"},
      {"kp_text.yaml", "kp: 50000", "kp: lots", "'gains.kp' must be a number, got 'lots'"},
      {"rates_t.yaml", "outer_period: 0.01 ", "outer_period: 0.0105",
       "'rates.outer_period' (0.0105 s) must be a whole multiple of 'rates.inner_period'"},
      {"rates_t1.yaml", "physics_dt: 5.0e-4", "physics_dt: 3.0e-4",
       "'rates.inner_period' (0.001 s) must be a whole multiple of 'rates.physics_dt'"},
      {"neg_dt.yaml", "physics_dt: 5.0e-4", "physics_dt: -1.0e-4",
       "'rates.physics_dt' is -0.0001, must be > 0"},
      {"mode.yaml", "mode: torque ", "mode: current ",
       "field 'mode' is 'current', must be 'torque' or 'velocity'"},
      {"drive.yaml", "velocity_drive: ideal", "velocity_drive: magic",
       "'drives.velocity_drive' is 'magic'"},
      {"orient.yaml", "orientation: hold", "orientation: spin", "'path.orientation' is 'spin'"},
      {"unknown.yaml", "  kp: 50000", "  kpp: 1\n  kp: 50000", "unknown field 'gains.kpp'"},
      {"dq.yaml", "dq: [0, 0, 0]", "dq: [0, 0, 0, 0]",
       "initial.dq has 4 values but robot 'paper_planar' has 3 joints"},
      {"tl.yaml", "torque_limit: [1.0e5, 1.0e5, 1.0e5]", "torque_limit: [1.0e5, 0]",
       "drives.torque_limit has 2 values"},
      {"tl_zero.yaml", "torque_limit: [1.0e5, 1.0e5, 1.0e5]", "torque_limit: [1.0e5, 0, 1.0e5]",
       "'drives.torque_limit[1]' is 0, must be > 0"},
      {"pi_neg.yaml", "pi_kp: [1.441e6, 1.204e6, 4.20e5]", "pi_kp: [1.441e6, -1, 4.20e5]",
       "'drives.pi_kp[1]' is -1, must be > 0"},
      {"both_q.yaml", "q_deg: [45, -90, 45]", "q_deg: [45, -90, 45]\n  q_rad: [1, 2, 3]",
       "either 'initial.q_deg' or 'initial.q_rad'"},
      {"no_q.yaml", "q_deg: [45, -90, 45]", "", "missing field 'initial.q_deg'"},
      {"no_tf.yaml", "  duration: 10 ", "  #", "missing field 'path.duration'"},
      {"no_dur.yaml", "duration: 15 ", "#", "missing field 'duration'"},
      {"dur.yaml", "duration: 15 ", "duration: 0 ", "field 'duration' is 0, must be > 0"},
      {"slerp.yaml", "orientation: hold",
       "orientation: slerp\n  rotation_axis: [0, 0, 0]\n  rotation_angle_deg: 5",
       "'path.rotation_axis' is a zero vector"},
      {"quat.yaml", "base_attitude_wxyz: [1, 0, 0, 0]", "base_attitude_wxyz: [0, 0, 0, 0]",
       "'initial.base_attitude_wxyz' is a zero quaternion"},
      {"ee.yaml", "end_effector: poi", "end_effector: hand", "end-effector link 'hand'"},
      {"robot.yaml", "robot: ", "robot_file: ", "unknown field 'robot_file'"},
      {"bad_yaml.yaml", "gains:", "gains: [", "is not valid YAML"},
      {"rows.yaml", "beta_a: 0.3", "beta_a: 0.3\n  task_rows: [vx, vq]",
       "'gains.task_rows[1]' is 'vq', must be one of vx, vy, vz, wx, wy, wz"},
      {"rows_twice.yaml", "beta_a: 0.3", "beta_a: 0.3\n  task_rows: [vx, vx]", "'gains.task_rows' names 'vx' twice"},
      {"rows_empty.yaml", "beta_a: 0.3", "beta_a: 0.3\n  task_rows: []", "'gains.task_rows' must be a non-empty list"},
      {"ns_form.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: magic\n    damping: 1",
       "'gains.null_space.form' is 'magic', must be 'joint_damping' or 'projected'"},
      {"ns_damping.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: projected\n    damping: [1, -2, 3]",
       "'gains.null_space.damping[1]' is -2, must be >= 0"},
      {"ns_count.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: projected\n    damping: [1, 2]",
       "gains.null_space.damping has 2 values but robot 'paper_planar' has 3 joints"},
      {"ns_missing.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: projected",
       "missing field 'gains.null_space.damping'"},
      {"ns_eps.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: projected\n    damping: 1\n    singular_eigenvalue: 0",
       "'gains.null_space.singular_eigenvalue' is 0, must be > 0"},
      {"ns_reaction.yaml", "beta_a: 0.3",
       "beta_a: 0.3\n  null_space:\n    form: joint_damping\n    damping: 1\n    reaction:\n      attitude_gain: 1",
       "'gains.null_space.reaction' needs form 'projected', not 'joint_damping'"},
      {"ns_att.yaml", "beta_a: 0.3",
       "beta_a: 0.3\n  null_space:\n    form: projected\n    damping: 1\n    reaction:\n      attitude_gain: -1",
       "'gains.null_space.reaction.attitude_gain' is -1, must be >= 0"},
      {"ns_unknown.yaml", "beta_a: 0.3", "beta_a: 0.3\n  null_space:\n    form: projected\n    damping: 1\n    gain: 3",
       "unknown field 'gains.null_space.gain'"},
  };
  for (const Variant& v : variants) {
    const std::string path = paper_variant(v.file, v.from, v.to);
    const std::string e = load_error(path);
    EXPECT_CONTAINS(e, v.file);
    EXPECT_CONTAINS(e, v.message);
  }
}

TEST(ScenarioBadInput, PiDriveNeedsGains) {
  std::string path =
      paper_variant("pi_missing.yaml", "velocity_drive: ideal", "velocity_drive: pi");
  std::string text = read(path);
  const auto a = text.find("  pi_kp:");
  const auto b = text.find("\nduration: 15", a);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  text.erase(a, b - a);
  std::ofstream(path) << text;
  EXPECT_CONTAINS(load_error(path), "missing field 'drives.pi_kp'");
}

TEST(ScenarioNames, ModeAndDriveRoundTrip) {
  fd::Mode m = fd::Mode::kTorque;
  EXPECT_TRUE(fd::parse_mode("velocity", m));
  EXPECT_EQ(m, fd::Mode::kVelocity);
  EXPECT_STREQ(fd::to_string(m), "velocity");
  EXPECT_FALSE(fd::parse_mode("Torque", m));
  fd::VelocityDrive d = fd::VelocityDrive::kIdeal;
  EXPECT_TRUE(fd::parse_velocity_drive("pi", d));
  EXPECT_EQ(d, fd::VelocityDrive::kPi);
  EXPECT_STREQ(fd::to_string(d), "pi");
  EXPECT_FALSE(fd::parse_velocity_drive("PI", d));
}

// ------------------------------------------------------------------------------------------------
// faults:

namespace {

// paper.yaml with a `faults:` section (the YAML lines given) after `duration: 15`.
std::string with_faults(const std::string& name, const std::string& lines) {
  return paper_variant(name, "duration: 15 ", "duration: 15\nfaults:\n" + lines + "\n#");
}

}  // namespace

TEST(ScenarioFaults, NoneByDefault) {
  EXPECT_TRUE(load_ok(kScenarios + "/paper.yaml").faults.empty());
  EXPECT_TRUE(load_ok(with_faults("faults_empty.yaml", "  []")).faults.empty());
}

TEST(ScenarioFaults, EveryTypeAndKeyLoads) {
  const std::string yaml =
      "  - {type: drop_frames, node: joint2, at: 1.5, duration: 0.5, rate: 0.25, seed: 7}\n"
      "  - {type: drop_frames, node: navigation, at: 2, burst: 3}\n"
      "  - {type: delay_frames, node: joint1, at: 1, delay_cycles: 2}\n"
      "  - {type: reorder_frames, node: joint3, at: 1}\n"
      "  - {type: corrupt_payload, node: joint1, at: 1, rate: 0.5, mask: 0x81}\n"
      "  - {type: babbling_node, node: joint3, at: 3, can_id: 0x001, frames_per_cycle: 8}\n"
      "  - {type: stuck_encoder, node: joint1, at: 4}\n"
      "  - {type: drive_fault, node: joint2, at: 5, emcy_code: 0x2310}\n"
      "  - {type: leave_operation, node: joint3, at: 6}\n"
      "  - type: node_death\n"
      "    node: joint1\n"
      "    at: 7\n"
      "    duration: 1\n"
      "  - {type: nav_dropout, node: navigation, at: 8}\n"
      "  - {type: nav_nan, node: navigation, at: 9}\n"
      "  - {type: bus_off, node: firmware, at: 10, duration: 0.1}\n"
      "  - {type: tx_timeout, node: firmware, at: 11}\n"
      "  - {type: bus_error_warning, node: firmware, at: 12}\n"
      "  - {type: bus_error_passive, node: firmware, at: 13}";
  const auto s = load_ok(with_faults("faults_all.yaml", yaml));
  ASSERT_EQ(s.faults.size(), 16u);
  using ff::sim::FaultTarget;
  using ff::sim::FaultType;
  const auto& f = s.faults;
  EXPECT_EQ(f[0].type, FaultType::kDropFrames);
  EXPECT_EQ(f[0].target, FaultTarget::kJoint);
  EXPECT_EQ(f[0].joint, 1);
  EXPECT_DOUBLE_EQ(f[0].at_s, 1.5);
  EXPECT_DOUBLE_EQ(f[0].duration_s, 0.5);
  EXPECT_DOUBLE_EQ(f[0].rate, 0.25);
  EXPECT_EQ(f[0].seed, 7u);
  EXPECT_EQ(f[0].burst, 0);
  EXPECT_EQ(f[1].target, FaultTarget::kNavigation);
  EXPECT_EQ(f[1].burst, 3);
  EXPECT_DOUBLE_EQ(f[1].rate, 1.0);  // the default
  EXPECT_DOUBLE_EQ(f[1].duration_s, 0.0);
  EXPECT_EQ(f[2].type, FaultType::kDelayFrames);
  EXPECT_EQ(f[2].joint, 0);
  EXPECT_EQ(f[2].delay_cycles, 2);
  EXPECT_EQ(f[3].type, FaultType::kReorderFrames);
  EXPECT_EQ(f[3].joint, 2);
  EXPECT_EQ(f[4].mask, 0x81);
  EXPECT_EQ(f[5].type, FaultType::kBabblingNode);
  EXPECT_EQ(f[5].can_id, 0x001u);
  EXPECT_EQ(f[5].frames_per_cycle, 8);
  EXPECT_EQ(f[6].type, FaultType::kStuckEncoder);
  EXPECT_EQ(f[7].emcy_code, 0x2310);
  EXPECT_EQ(f[8].type, FaultType::kLeaveOperation);
  EXPECT_EQ(f[9].type, FaultType::kNodeDeath);
  EXPECT_DOUBLE_EQ(f[9].duration_s, 1.0);
  EXPECT_EQ(f[10].type, FaultType::kNavDropout);
  EXPECT_EQ(f[11].type, FaultType::kNavNan);
  EXPECT_EQ(f[12].type, FaultType::kBusOff);
  EXPECT_EQ(f[12].target, FaultTarget::kFirmware);
  EXPECT_EQ(f[13].type, FaultType::kTxTimeout);
  EXPECT_EQ(f[14].type, FaultType::kBusErrorWarning);
  EXPECT_EQ(f[15].type, FaultType::kBusErrorPassive);
  EXPECT_DOUBLE_EQ(f[15].at_s, 13.0);
}

TEST(ScenarioFaults, BadFaultsNameTheFileTheItemAndTheKey) {
  struct Case {
    const char* file;
    std::string yaml;
    const char* message;
  };
  const std::string ok = "  - {type: reorder_frames, node: joint1, at: 1}\n";
  const Case cases[] = {
      {"f_rate.yaml", "  - {type: drop_frames, node: joint1, at: 1, rate: 1.5}", "faults[0].rate: must be in [0, 1]"},
      {"f_index.yaml", ok + ok + "  - {type: drop_frames, node: joint1, rate: -0.1}", "faults[2].rate: must be in [0, 1]"},
      {"f_unknown.yaml", "  - {type: drop_frames, node: joint1, colour: red}", "faults[0].colour: unknown key"},
      {"f_unused.yaml", "  - {type: drop_frames, node: joint1, delay_cycles: 2}",
       "faults[0].delay_cycles: not used by drop_frames"},
      {"f_ctl_joint.yaml", "  - {type: bus_off, node: joint1}",
       "faults[0].node: a controller fault must name node 'firmware'"},
      {"f_fw.yaml", "  - {type: node_death, node: firmware}",
       "faults[0].node: must be a joint (joint1..jointN) or 'navigation'"},
      {"f_nav.yaml", "  - {type: nav_nan, node: joint2}", "faults[0].node: must be 'navigation'"},
      {"f_stuck_nav.yaml", "  - {type: stuck_encoder, node: navigation}", "faults[0].node: must be a joint"},
      {"f_joint4.yaml", "  - {type: drive_fault, node: joint4}",
       "faults[0].node: 'joint4' does not exist: robot 'paper_planar' has 3 joints (joint1..joint3)"},
      {"f_joint0.yaml", "  - {type: drive_fault, node: joint0}", "faults[0].node: is 'joint0', must be joint1..joint3"},
      {"f_node.yaml", "  - {type: drive_fault, node: elbow}", "faults[0].node: is 'elbow'"},
      {"f_type.yaml", "  - {type: explode, node: joint1}", "faults[0].type: unknown fault type 'explode' (one of: drop_frames"},
      {"f_notype.yaml", "  - {node: joint1, at: 1}", "faults[0].type: missing"},
      {"f_nonode.yaml", "  - {type: drive_fault, at: 1}", "faults[0].node: missing"},
      {"f_at.yaml", "  - {type: drive_fault, node: joint1, at: -1}", "faults[0].at: must be >= 0 s"},
      {"f_at_text.yaml", "  - {type: drive_fault, node: joint1, at: soon}", "faults[0].at: must be a number, got 'soon'"},
      {"f_late.yaml", "  - {type: drive_fault, node: joint1, at: 20}",
       "faults[0].at: 20 s is not before the end of the run (duration 15 s)"},
      {"f_dur.yaml", "  - {type: node_death, node: joint1, duration: -2}", "faults[0].duration: must be >= 0 s"},
      {"f_delay.yaml", "  - {type: delay_frames, node: joint1, delay_cycles: 0}",
       "faults[0].delay_cycles: is 0, must be in [1, 1000]"},
      {"f_mask.yaml", "  - {type: corrupt_payload, node: joint1, mask: 0}", "faults[0].mask: is 0, must be in [1, 255]"},
      {"f_mask_big.yaml", "  - {type: corrupt_payload, node: joint1, mask: 0x100}",
       "faults[0].mask: is 0x100, must be in [1, 255]"},
      {"f_burst.yaml", "  - {type: drop_frames, node: joint1, burst: 1.5}",
       "faults[0].burst: must be a whole number, got '1.5'"},
      {"f_can_id.yaml", "  - {type: babbling_node, node: joint1, can_id: 0x800}",
       "faults[0].can_id: is 0x800, must be in [0, 2047]"},
      {"f_fpc.yaml", "  - {type: babbling_node, node: joint1, frames_per_cycle: 33}",
       "faults[0].frames_per_cycle: is 33, must be in [1, 32]"},
      {"f_emcy.yaml", "  - {type: drive_fault, node: joint1, emcy_code: 0}", "faults[0].emcy_code: is 0, must be in [1, 65535]"},
      {"f_seed.yaml", "  - {type: drop_frames, node: joint1, seed: -1}", "faults[0].seed: is -1, must be in [0, "},
      {"f_list.yaml", "  type: drop_frames", "faults: must be a list of faults"},
      {"f_item.yaml", "  - drop_frames", "faults[0]: must be a mapping"},
  };
  for (const Case& c : cases) {
    const std::string e = load_error(with_faults(c.file, c.yaml));
    EXPECT_CONTAINS(e, std::string(c.file) + ": faults");
    EXPECT_CONTAINS(e, c.message);
  }
}

// ---- the plant dispersions: friction, the navigation error model, the bus jitter ----

TEST(ScenarioDispersions, NoneByDefault) {
  const fd::Scenario s = load_ok(kScenarios + "/paper.yaml");
  EXPECT_TRUE(s.drives.friction_viscous.empty());
  EXPECT_TRUE(s.drives.friction_coulomb.empty());
  EXPECT_EQ(s.drives.friction_velocity_scale, 1e-3);
  EXPECT_EQ(s.navigation.first_active_field(), nullptr);
  EXPECT_EQ(s.bus_jitter_s, 0.0);
  EXPECT_EQ(s.bus_jitter_seed, 0u);
  EXPECT_FALSE(s.plant_robot.has_value());
  EXPECT_EQ(&fd::plant_robot_of(s), &s.robot);
}

TEST(ScenarioDispersions, EveryKeyLoads) {
  const std::string path = paper_variant(
      "dispersed.yaml", "duration: 15 ",
      "duration: 15\n"
      "navigation:\n"
      "  position_bias: [0.01, -0.02, 0.0]\n"
      "  attitude_bias: [0, 0, 1.0e-3]\n"
      "  velocity_bias: [1.0e-4, 0, 0]\n"
      "  angular_velocity_bias: [0, 2.0e-5, 0]\n"
      "  position_noise_density: 1.0e-4\n"
      "  attitude_noise_density: 2.0e-5\n"
      "  velocity_noise_density: 1.0e-5\n"
      "  angular_velocity_noise_density: 3.0e-6\n"
      "  seed: 0x2A\n"
      "bus_jitter_us: 25\n"
      "bus_jitter_seed: 7\n");
  std::string text = read(path);
  const std::string pi = "  pi_kp:";
  text.insert(text.find(pi), "  friction_viscous: [1.5, 2.0, 0]\n  friction_coulomb: 0.5\n  friction_velocity_scale: 0.01\n");
  std::ofstream(path) << text;
  const fd::Scenario s = load_ok(path);
  EXPECT_EQ(s.drives.friction_viscous, (std::vector<double>{1.5, 2.0, 0.0}));
  EXPECT_EQ(s.drives.friction_coulomb, (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_EQ(s.drives.friction_velocity_scale, 0.01);
  const fd::NavigationErrorSpec& n = s.navigation;
  EXPECT_EQ(n.position_bias, (std::array<double, 3>{0.01, -0.02, 0.0}));
  EXPECT_EQ(n.attitude_bias[2], 1e-3);
  EXPECT_EQ(n.velocity_bias[0], 1e-4);
  EXPECT_EQ(n.angular_velocity_bias[1], 2e-5);
  EXPECT_EQ(n.position_noise_density, 1e-4);
  EXPECT_EQ(n.attitude_noise_density, 2e-5);
  EXPECT_EQ(n.velocity_noise_density, 1e-5);
  EXPECT_EQ(n.angular_velocity_noise_density, 3e-6);
  EXPECT_EQ(n.seed, 42u);
  EXPECT_STREQ(n.first_active_field(), "navigation.position_bias");
  EXPECT_NEAR(s.bus_jitter_s, 25e-6, 1e-18);
  EXPECT_EQ(s.bus_jitter_seed, 7u);
}

TEST(ScenarioDispersions, BadValuesNameTheFileAndTheField) {
  const std::string end = "duration: 15 ";
  const std::string pi = "  pi_kp: [1.441e6, 1.204e6, 4.20e5]";
  const Variant variants[] = {
      {"fv_neg.yaml", pi.c_str(), "  friction_viscous: [1, -2, 0]\n  pi_kp: [1.441e6, 1.204e6, 4.20e5]",
       "field 'drives.friction_viscous[1]' is -2, must be >= 0"},
      {"fv_size.yaml", pi.c_str(), "  friction_viscous: [1, 2]\n  pi_kp: [1.441e6, 1.204e6, 4.20e5]",
       "drives.friction_viscous has 2 values but robot 'paper_planar' has 3 joints"},
      {"fc_neg.yaml", pi.c_str(), "  friction_coulomb: -0.5\n  pi_kp: [1.441e6, 1.204e6, 4.20e5]",
       "field 'drives.friction_coulomb[0]' is -0.5, must be >= 0"},
      {"fc_text.yaml", pi.c_str(), "  friction_coulomb: [1, sticky, 1]\n  pi_kp: [1.441e6, 1.204e6, 4.20e5]",
       "field 'drives.friction_coulomb[1]' must be a number, got 'sticky'"},
      {"fvs_zero.yaml", pi.c_str(), "  friction_velocity_scale: 0\n  pi_kp: [1.441e6, 1.204e6, 4.20e5]",
       "field 'drives.friction_velocity_scale' is 0, must be > 0"},
      {"nav_pd.yaml", end.c_str(), "duration: 15\nnavigation:\n  position_noise_density: -1\n",
       "field 'navigation.position_noise_density' is -1, must be >= 0"},
      {"nav_ad.yaml", end.c_str(), "duration: 15\nnavigation:\n  attitude_noise_density: much\n",
       "field 'navigation.attitude_noise_density' must be a number, got 'much'"},
      {"nav_vd.yaml", end.c_str(), "duration: 15\nnavigation:\n  velocity_noise_density: -1.0e-5\n",
       "field 'navigation.velocity_noise_density' is -1e-05, must be >= 0"},
      {"nav_wd.yaml", end.c_str(), "duration: 15\nnavigation:\n  angular_velocity_noise_density: .inf\n",
       "field 'navigation.angular_velocity_noise_density' must be finite"},
      {"nav_pb.yaml", end.c_str(), "duration: 15\nnavigation:\n  position_bias: [1, 2]\n",
       "field 'navigation.position_bias' has 2 values, expected 3"},
      {"nav_ab.yaml", end.c_str(), "duration: 15\nnavigation:\n  attitude_bias: 0.1\n",
       "field 'navigation.attitude_bias' must be a list of numbers"},
      {"nav_vb.yaml", end.c_str(), "duration: 15\nnavigation:\n  velocity_bias: [0, x, 0]\n",
       "field 'navigation.velocity_bias[1]' must be a number, got 'x'"},
      {"nav_wb.yaml", end.c_str(), "duration: 15\nnavigation:\n  angular_velocity_bias: [0, 0, 0, 0]\n",
       "field 'navigation.angular_velocity_bias' has 4 values, expected 3"},
      {"nav_seed.yaml", end.c_str(), "duration: 15\nnavigation:\n  seed: -3\n",
       "navigation.seed: is -3, must be in [0, "},
      {"nav_seed_text.yaml", end.c_str(), "duration: 15\nnavigation:\n  seed: 1.5\n",
       "navigation.seed: must be a whole number, got '1.5'"},
      {"nav_key.yaml", end.c_str(), "duration: 15\nnavigation:\n  position_noise: 1\n",
       "unknown field 'navigation.position_noise'"},
      {"nav_map.yaml", end.c_str(), "duration: 15\nnavigation: [1, 2]\n", "field 'navigation' must be a mapping"},
      {"jit_neg.yaml", end.c_str(), "duration: 15\nbus_jitter_us: -1\n",
       "field 'bus_jitter_us' is -1, must be in [0, 1000] (rates.inner_period)"},
      {"jit_big.yaml", end.c_str(), "duration: 15\nbus_jitter_us: 1500\n",
       "field 'bus_jitter_us' is 1500, must be in [0, 1000]"},
      {"jit_text.yaml", end.c_str(), "duration: 15\nbus_jitter_us: some\n",
       "field 'bus_jitter_us' must be a number, got 'some'"},
      {"jit_seed.yaml", end.c_str(), "duration: 15\nbus_jitter_seed: 0x8000000000000000\n",
       "bus_jitter_seed: is 0x8000000000000000, must be in [0, 9223372036854775807]"},
      {"jit_seed_text.yaml", end.c_str(), "duration: 15\nbus_jitter_seed: many\n",
       "bus_jitter_seed: must be a whole number, got 'many'"},
  };
  for (const Variant& v : variants) {
    const std::string path = paper_variant(v.file, v.from, v.to);
    const std::string e = load_error(path);
    EXPECT_CONTAINS(e, v.file);
    EXPECT_CONTAINS(e, v.message);
  }
}

TEST(ScenarioDispersions, PlantRobotMustHaveTheFirmwareRobotsJoints) {
  fd::Scenario s = load_ok(kScenarios + "/paper.yaml");
  std::string error;
  EXPECT_TRUE(fd::check_plant_robot(s, error)) << error;
  s.plant_robot = s.robot;
  s.plant_robot->joints.back().body.mass *= 1.1;
  EXPECT_TRUE(fd::check_plant_robot(s, error)) << error;
  EXPECT_EQ(&fd::plant_robot_of(s), &*s.plant_robot);
  s.plant_robot->joints[1].name = "elbow";
  EXPECT_FALSE(fd::check_plant_robot(s, error));
  EXPECT_CONTAINS(error, "paper.yaml: the plant's robot 'paper_planar'");
  EXPECT_CONTAINS(error, "joint 2 is 'elbow', the firmware's robot 'paper_planar' has '" + s.robot.joints[1].name + "'");
  s.plant_robot->joints.pop_back();
  EXPECT_FALSE(fd::check_plant_robot(s, error));
  EXPECT_CONTAINS(error, "has 2 joints, the firmware's robot 'paper_planar' 3");
}
