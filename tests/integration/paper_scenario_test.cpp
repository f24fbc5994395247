// The paper's experiment, closed in one process: torque input against velocity input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ff/tools/run/runner.hpp"
#include "robots.hpp"

namespace ff {
namespace {

constexpr double kDeg = M_PI / 180.0;

tools::RunResult run(const std::string& yaml, description::Mode mode, description::VelocityDrive drive) {
  const description::Scenario s = test::load_scenario_file(yaml);
  tools::RunOptions o;
  o.mode = mode;
  o.velocity_drive = drive;
  o.keep_series = true;
  tools::RunResult r = tools::run_scenario(s, o);
  EXPECT_TRUE(r.ok) << r.error;
  return r;
}

// max over steps of |dq_a − dq_b| / peak |dq_a|, the worst joint.
double worst_velocity_difference(const tools::RunResult& a, const tools::RunResult& b) {
  EXPECT_EQ(a.dq.size(), b.dq.size());
  double worst = 0.0;
  const std::size_t n = a.dq.front().size();
  for (std::size_t j = 0; j < n; ++j) {
    double peak = 0.0, diff = 0.0;
    for (std::size_t k = 0; k < a.dq.size() && k < b.dq.size(); ++k) {
      peak = std::max(peak, std::abs(a.dq[k][j]));
      diff = std::max(diff, std::abs(a.dq[k][j] - b.dq[k][j]));
    }
    worst = std::max(worst, diff / peak);
  }
  return worst;
}

class PaperScenario : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    torque_ = new tools::RunResult(run("sim/scenarios/paper.yaml", description::Mode::kTorque, description::VelocityDrive::kIdeal));
    velocity_ = new tools::RunResult(run("sim/scenarios/paper.yaml", description::Mode::kVelocity, description::VelocityDrive::kIdeal));
    pi_ = new tools::RunResult(run("sim/scenarios/paper.yaml", description::Mode::kVelocity, description::VelocityDrive::kPi));
  }
  static void TearDownTestSuite() {
    delete torque_;
    delete velocity_;
    delete pi_;
  }
  static tools::RunResult* torque_;
  static tools::RunResult* velocity_;
  static tools::RunResult* pi_;
};
tools::RunResult* PaperScenario::torque_ = nullptr;
tools::RunResult* PaperScenario::velocity_ = nullptr;
tools::RunResult* PaperScenario::pi_ = nullptr;

TEST_F(PaperScenario, TorqueInputReachesTarget) {
  EXPECT_LT(torque_->summary.position_error_at_end, 1e-3);
  EXPECT_LT(torque_->summary.max_orientation_error, 0.5 * kDeg);
  EXPECT_EQ(torque_->summary.outer_steps, 1500u);
  EXPECT_EQ(torque_->summary.measurement_missing, 0u);
}

TEST_F(PaperScenario, VelocityInputReachesTarget) {
  EXPECT_LT(velocity_->summary.position_error_at_end, 1e-3);
  EXPECT_LT(velocity_->summary.max_orientation_error, 0.5 * kDeg);
  EXPECT_EQ(velocity_->summary.frames, 15000u);
}

TEST_F(PaperScenario, BothModesMoveTheJointsAlike) {
  // The paper's Fig. 8: the joint velocities of the two modes differ by less than 1 % of their peak.
  EXPECT_LT(worst_velocity_difference(*torque_, *velocity_), 0.01);
}

TEST_F(PaperScenario, TrackingErrorDuringTheMotionIsBounded) {
  // Transpose control is a constant-gain law: the error follows the desired speed, tens of mm here.
  EXPECT_LT(torque_->summary.max_position_error, 0.03);
  EXPECT_GT(torque_->summary.max_position_error, 1e-4);  // the arm really moved and lagged
  EXPECT_LT(velocity_->summary.max_position_error, 0.03);
}

TEST_F(PaperScenario, MomentumIsConserved) {
  for (const tools::RunResult* r : {torque_, velocity_}) {
    EXPECT_LT(r->summary.linear_momentum_drift, 1e-8);
    EXPECT_LT(r->summary.angular_momentum_drift, 1e-8);
  }
}

TEST_F(PaperScenario, PiVelocityDriveAlsoReachesTarget) {
  EXPECT_LT(pi_->summary.position_error_at_end, 1e-3);
  EXPECT_LT(pi_->summary.max_orientation_error, 0.5 * kDeg);
  EXPECT_LT(worst_velocity_difference(*torque_, *pi_), 0.05);
}

TEST(Arm7Scenario, ThreeDimensionalPathReachesTarget) {
  const tools::RunResult t = run("sim/scenarios/arm7_reach.yaml", description::Mode::kTorque, description::VelocityDrive::kIdeal);
  const tools::RunResult v = run("sim/scenarios/arm7_reach.yaml", description::Mode::kVelocity, description::VelocityDrive::kIdeal);
  for (const tools::RunResult* r : {&t, &v}) {
    EXPECT_LT(r->summary.position_error_at_end, 1e-3);
    EXPECT_LT(r->summary.linear_momentum_drift, 1e-8);
  }
  // The wrist is fast (smallest operational-space inertia 0.31 kg m²), so the forward-Euler step of
  // Eq. (5) is less exact than on the paper robot: measured 2.1 %.
  EXPECT_LT(worst_velocity_difference(t, v), 0.03);
}

}  // namespace
}  // namespace ff
