// The null-space terms on the 7-joint arm, closed in one process with fault protection on: the
// singular path stays within every drive velocity limit in both input modes and ends nominal (and
// without the term it does not), and the reaction null space keeps the base's attitude within
// 0.01° on a position-only task, while on the 6-D task it cannot (A = J_ω N* has rank 1).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ff/tools/run/runner.hpp"
#include "robots.hpp"

namespace ff {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Outcome {
  tools::RunResult result;
  double max_base_rotation = 0.0;  // rad, the largest attitude change since t = 0 over the run
};

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  return cells;
}

// The largest angle between the base's attitude at t = 0 and at any row of the run's log.
double max_base_rotation(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line;
  EXPECT_TRUE(static_cast<bool>(std::getline(in, line))) << log_path;
  const std::vector<std::string> header = cells_of(line);
  std::size_t qw = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == "base_qw") qw = i;
  EXPECT_LT(qw + 3, header.size()) << "no base_qw..base_qz in " << log_path;
  if (qw + 3 >= header.size()) return 1e9;
  Eigen::Quaterniond first = Eigen::Quaterniond::Identity();
  bool have_first = false;
  double worst = 0.0;
  while (std::getline(in, line)) {
    const std::vector<std::string> c = cells_of(line);
    const Eigen::Quaterniond q(std::stod(c[qw]), std::stod(c[qw + 1]), std::stod(c[qw + 2]), std::stod(c[qw + 3]));
    if (!have_first) {
      first = q.normalized();
      have_first = true;
    }
    // 2 atan2(|v|, |w|) of q0⁻¹ q: exact for small angles, where the log prints w = 1.
    const Eigen::Quaterniond r = first.conjugate() * q.normalized();
    worst = std::max(worst, 2.0 * std::atan2(r.vec().norm(), std::abs(r.w())));
  }
  return worst;
}

// One run; with_log: also the largest base rotation over the run, from its log (else only the
// summary is kept, which is quicker).
Outcome run(description::Scenario s, description::Mode mode, const std::string& tag, bool with_log = true) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("ff_redundancy_" + tag)).string();
  tools::RunOptions o;
  o.mode = mode;
  o.out_dir = dir;
  o.force = true;
  o.summary_only = !with_log;
  Outcome r{tools::run_scenario(s, o), 0.0};
  EXPECT_TRUE(r.result.ok) << r.result.error;
  if (with_log) r.max_base_rotation = max_base_rotation(dir + "/log.csv");
  std::filesystem::remove_all(dir);
  return r;
}

const char* name_of(description::Mode m) { return m == description::Mode::kTorque ? "torque" : "velocity"; }

TEST(Redundancy, TheSingularPathStaysWithinEveryLimitInBothModesAndEndsNominal) {
  const description::Scenario s = test::load_scenario_file("sim/scenarios/arm7_singular.yaml");
  ASSERT_EQ(s.gains.null_space.form, "projected");
  for (const description::Mode mode : {description::Mode::kTorque, description::Mode::kVelocity}) {
    const Outcome r = run(s, mode, std::string("singular_") + name_of(mode), false);
    EXPECT_EQ(r.result.summary.final_mode, "nominal") << name_of(mode);
    EXPECT_EQ(r.result.summary.commands_clamped, 0u) << name_of(mode);
    ASSERT_EQ(r.result.summary.max_abs_velocity.size(), 7u);
    for (std::size_t j = 0; j < 7; ++j) {
      // Measured: at most 0.78 of the limit (joint 5).
      EXPECT_LT(r.result.summary.max_abs_velocity[j], 0.9 * s.robot.joints[j].velocity_limit)
          << name_of(mode) << ", joint " << j + 1;
    }
    // The target ends ~30 mm past the reach: the arm holds the nearest point it can.
    EXPECT_LT(r.result.summary.position_error_at_end, 0.06) << name_of(mode);
  }
}

TEST(Redundancy, WithoutTheTermTheSingularPathRunsIntoTheLimits) {
  description::Scenario s = test::load_scenario_file("sim/scenarios/arm7_singular.yaml");
  s.gains.null_space = description::NullSpaceSpec{};
  for (const description::Mode mode : {description::Mode::kTorque, description::Mode::kVelocity}) {
    const Outcome r = run(s, mode, std::string("singular_none_") + name_of(mode), false);
    EXPECT_NE(r.result.summary.final_mode, "nominal") << name_of(mode);
    EXPECT_GT(r.result.summary.safe_hold_frame + r.result.summary.degraded_frame, 0) << name_of(mode);
  }
}

TEST(Redundancy, TheReactionNullSpaceKeepsTheBaseStillOnAPositionOnlyTask) {
  const description::Scenario s = test::load_scenario_file("sim/scenarios/arm7_reach_position.yaml");
  ASSERT_EQ(s.gains.task_rows, 0x07);
  ASSERT_TRUE(s.gains.null_space.reaction);
  description::Scenario off = s;
  off.gains.null_space.reaction = false;
  for (const description::Mode mode : {description::Mode::kTorque, description::Mode::kVelocity}) {
    const Outcome with = run(s, mode, std::string("position_") + name_of(mode));
    EXPECT_EQ(with.result.summary.final_mode, "nominal");
    EXPECT_LT(with.max_base_rotation, 0.01 * kDeg) << name_of(mode);  // measured 0.0035°
    EXPECT_LT(with.result.summary.position_error_at_end, 1e-3) << name_of(mode);
    EXPECT_LT(with.result.summary.max_position_error, 0.02) << name_of(mode);  // 15.9 mm, 15.8 without
  }
  const Outcome without = run(off, description::Mode::kTorque, "position_off");
  EXPECT_GT(without.max_base_rotation, 1.0 * kDeg);  // measured 1.33°
}

// 6-D task, 7 joints: one null-space direction, so at most one component of the base's rotation
// can be cancelled at any time. The option turns the base less, nowhere near tenfold.
TEST(Redundancy, OnTheSixDimensionalTaskTheReactionNullSpaceCanOnlyReduceTheRotation) {
  description::Scenario s = test::load_scenario_file("sim/scenarios/arm7_reach.yaml");
  s.gains.null_space.form = "projected";
  s.gains.null_space.damping.assign(7, 20.0);
  s.gains.null_space.singular_eigenvalue = 0.01;
  const Outcome projected = run(s, description::Mode::kTorque, "reach_projected");
  s.gains.null_space.reaction = true;
  s.gains.null_space.attitude_gain = 5.0;
  const Outcome reaction = run(s, description::Mode::kTorque, "reach_reaction");
  EXPECT_EQ(reaction.result.summary.final_mode, "nominal");
  // Measured: 2.62° → 1.88° at most over the run.
  EXPECT_LT(reaction.max_base_rotation, 0.85 * projected.max_base_rotation);
  EXPECT_GT(reaction.max_base_rotation, 0.5 * projected.max_base_rotation);
}

}  // namespace
}  // namespace ff
