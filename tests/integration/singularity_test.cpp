// The paper's singularity claim on sim/scenarios/singular.yaml: the path drives the
// planar arm through its stretched-out configuration, where J* is singular, and on out of reach.
//   - the transpose law (through the executive; velocity and torque input): its joint-velocity
//     demand and torque stay bounded, well inside the drive's limit; its tracking error stays
//     small while the target is reachable and never exceeds the final, unreachable gap;
//   - the RMRC baseline in the same plant: it tracks better than the transpose law while J* is
//     well conditioned (so it is a working baseline, not a broken one), then its demand explodes
//     (orders of magnitude above the transpose law's) and is clipped at the drive limit from the
//     stretch on, chattering across the singular configuration.
// The three runs are shared by every case: one process (WHOLE).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/studies/singularity.hpp"

namespace ff::tools {
namespace {

const std::string kScenario = std::string(FF_SOURCE_DIR) + "/sim/scenarios/singular.yaml";

class Singularity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string error;
    scenario_ = new description::Scenario();
    ASSERT_TRUE(description::load_scenario(kScenario, *scenario_, error)) << error;
    result_ = new SingularityResult(run_singularity(*scenario_, SingularityOptions{}));
    ASSERT_TRUE(result_->ok) << result_->error;
    ASSERT_EQ(result_->runs.size(), 3u);
  }
  static void TearDownTestSuite() {
    delete result_;
    delete scenario_;
  }
  static const LawRun& run(const std::string& name) {
    for (const LawRun& r : result_->runs)
      if (r.summary.name == name) return r;
    ADD_FAILURE() << "no run " << name;
    return result_->runs.front();
  }
  // max ‖e_P‖ over the rows with t < t_end.
  static double max_error_before(const LawRun& r, double t_end) {
    double m = 0.0;
    for (std::size_t k = 0; k < r.series.t.size() && r.series.t[k] < t_end; ++k) m = std::max(m, r.series.e_p[k]);
    return m;
  }
  static description::Scenario* scenario_;
  static SingularityResult* result_;
};
description::Scenario* Singularity::scenario_ = nullptr;
SingularityResult* Singularity::result_ = nullptr;

// Before the stretch: J* is well conditioned until about 6.5 s (σ_min ≈ 0.47..0.55).
constexpr double kReachable = 6.5;

TEST_F(Singularity, ThePlanarTaskAndTheDriveLimitComeFromTheRobot) {
  EXPECT_EQ(result_->task_rows, (std::vector<int>{0, 1, 5}));
  EXPECT_EQ(result_->velocity_limit, (std::vector<double>{2.0, 2.0, 2.0}));  // paper_planar.urdf
  EXPECT_EQ(result_->rmrc_period, result_->inner_period);  // the baseline runs every 1 ms by default
}

TEST_F(Singularity, ThePathGoesThroughASingularConfigurationOfTheGjm) {
  const LawRun& v = run("transpose-velocity");
  const double sigma0 = v.series.sigma_min.front();
  EXPECT_GT(sigma0, 0.4);
  EXPECT_LT(v.summary.min_sigma, 1e-4 * sigma0);
  // The arm is held there: σ_min at the end is as small.
  EXPECT_LT(v.series.sigma_min.back(), 1e-4 * sigma0);
  // The RMRC run gets there too (it chatters across it).
  EXPECT_LT(run("rmrc").summary.min_sigma, 1e-2 * sigma0);
}

TEST_F(Singularity, TheTransposeLawsCommandsStayBounded) {
  for (const char* name : {"transpose-velocity", "transpose-torque"}) {
    const LawSummary& m = run(name).summary;
    for (std::size_t i = 0; i < m.peak_dq.size(); ++i)
      EXPECT_LT(m.peak_dq[i], 0.6 * result_->velocity_limit[i]) << name << " joint " << i + 1;
    EXPECT_LT(m.peak_tau_norm, 3000.0) << name;  // N·m; Eq. (2) at the paper's gains
  }
  const LawSummary& v = run("transpose-velocity").summary;
  EXPECT_LT(v.peak_demand_norm, 1.5);  // rad/s
  EXPECT_EQ(v.over_limit_frames, 0);
}

TEST_F(Singularity, TheTransposeLawsErrorStaysBounded) {
  for (const char* name : {"transpose-velocity", "transpose-torque"}) {
    const LawRun& r = run(name);
    EXPECT_LT(max_error_before(r, kReachable), 0.015) << name;  // m, as in the paper run
    // Past the stretch the target is out of reach: the arm stops at the singular configuration and
    // the error settles at the gap, never (by more than 1 %) above it.
    EXPECT_GT(r.summary.e_p_at_end, 0.1) << name;
    EXPECT_LT(r.summary.e_p_at_end, 0.2) << name;
    EXPECT_LT(r.summary.max_e_p, 1.01 * r.summary.e_p_at_end) << name;
    EXPECT_LT(r.summary.max_e_o, 2.0 * M_PI / 180.0) << name;
  }
  // Torque and velocity input alike, as in the paper.
  EXPECT_NEAR(run("transpose-torque").summary.e_p_at_end, run("transpose-velocity").summary.e_p_at_end, 1e-3);
}

TEST_F(Singularity, TheBaselineTracksWhileTheGjmIsWellConditioned) {
  const LawRun& r = run("rmrc");
  EXPECT_LT(max_error_before(r, kReachable), 1e-3);  // m: better than the transpose law here
  for (std::size_t k = 0; k < r.series.t.size() && r.series.t[k] < kReachable; ++k)
    ASSERT_EQ(r.series.clipped[k], 0) << "t = " << r.series.t[k];
}

TEST_F(Singularity, TheBaselinesDemandExplodesAndIsClippedFromTheStretchOn) {
  const LawSummary& rmrc = run("rmrc").summary;
  const LawSummary& tr = run("transpose-velocity").summary;
  EXPECT_GT(rmrc.peak_demand_norm, 100.0 * tr.peak_demand_norm);
  EXPECT_GT(rmrc.first_clip_time, kReachable);
  EXPECT_LT(rmrc.first_clip_time, 8.0);
  // From the first clip on it is clipped at (nearly) every step: it chatters across the singularity.
  const auto steps_after = static_cast<double>(std::lround((result_->duration - rmrc.first_clip_time) / result_->rmrc_period));
  EXPECT_GT(static_cast<double>(rmrc.clipped_steps), 0.9 * steps_after);
  // The clip holds: no command beyond the drive's limit, and the drive then runs at it.
  EXPECT_EQ(rmrc.over_limit_frames, 0);
  for (std::size_t i = 0; i < rmrc.peak_dq.size(); ++i)
    EXPECT_DOUBLE_EQ(rmrc.peak_dq[i], result_->velocity_limit[i]) << "joint " << i + 1;
  // Reversing ±2 rad/s every 10 ms takes torques three orders of magnitude above Eq. (2)'s.
  EXPECT_GT(rmrc.peak_tau_norm, 1000.0 * run("transpose-torque").summary.peak_tau_norm);
}

// summary.json holds each law's figures under its name; a non-finite figure (the peak velocity
// demand of the torque-input law, which has none) is null.
TEST_F(Singularity, TheSummaryJsonHoldsEveryLaw) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "singularity_summary";
  std::filesystem::create_directories(dir);
  std::string error;
  ASSERT_TRUE(write_singularity_outputs(*result_, dir.string(), error)) << error;
  std::ifstream f(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.value("joints", 0), 3);
  EXPECT_EQ(j.value("task_rows", std::vector<std::string>{}), (std::vector<std::string>{"v_x", "v_y", "w_z"}));
  EXPECT_EQ(j.value("velocity_limit_rad_s", std::vector<double>{}), result_->velocity_limit);
  ASSERT_TRUE(j.contains("laws") && j["laws"].is_object());
  for (const LawRun& r : result_->runs) {
    ASSERT_TRUE(j["laws"].contains(r.summary.name)) << r.summary.name;
    const nlohmann::json& l = j["laws"][r.summary.name];
    EXPECT_EQ(l.value("input", ""), r.summary.input);
    EXPECT_EQ(l.value("eP_at_end_m", -1.0), r.summary.e_p_at_end);
    EXPECT_EQ(l.value("clipped_steps", -1L), r.summary.clipped_steps);
    EXPECT_EQ(l.value("law_steps", -1L), r.summary.law_steps);
    ASSERT_TRUE(l.contains("peak_demand_norm_rad_s"));
    if (std::isfinite(r.summary.peak_demand_norm))
      EXPECT_EQ(l["peak_demand_norm_rad_s"].get<double>(), r.summary.peak_demand_norm);
    else
      EXPECT_TRUE(l["peak_demand_norm_rad_s"].is_null()) << r.summary.name;
    EXPECT_EQ(l["first_clip_time_s"].is_null(), r.summary.first_clip_time < 0.0) << r.summary.name;
  }
  std::filesystem::remove_all(dir);
}

// The 7-joint arm stretched to the edge of its workspace (6×7 J*, minimum-norm RMRC). With the
// projected null-space term (arm7_singular.yaml) the transpose law stays within every drive
// velocity limit through the near-singular stretch; the baseline is far worse in demand and error.
TEST(SingularityArm7, TheBaselineFailsFarWorseThanTheTransposeLaw) {
  description::Scenario s;
  std::string error;
  ASSERT_TRUE(description::load_scenario(std::string(FF_SOURCE_DIR) + "/sim/scenarios/arm7_singular.yaml", s, error)) << error;
  SingularityOptions o;
  o.torque_run = false;
  const SingularityResult r = run_singularity(s, o);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.task_rows, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  const LawSummary& tr = r.runs[0].summary;
  const LawSummary& rm = r.runs[1].summary;
  ASSERT_EQ(tr.name, "transpose-velocity");
  ASSERT_EQ(rm.name, "rmrc");
  // Near the singularity: the damped term keeps σ_min above the baseline's, 40x below its start.
  EXPECT_LT(tr.min_sigma, 0.05 * r.runs[0].series.sigma_min.front());
  EXPECT_EQ(tr.over_limit_frames, 0);
  EXPECT_EQ(tr.clipped_steps, 0);
  EXPECT_GT(rm.peak_demand_norm, 1000.0 * tr.peak_demand_norm);
  EXPECT_GT(rm.clipped_steps, 0);
  EXPECT_EQ(rm.over_limit_frames, 0);
  EXPECT_LT(tr.e_p_at_end, 0.05);                 // m: the gap to the unreachable target
  EXPECT_GT(rm.e_p_at_end, 5.0 * tr.e_p_at_end);  // the baseline is lost
  EXPECT_LT(tr.peak_tau_norm, 100.0);             // N·m, against the baseline's 1e5
  EXPECT_GT(rm.peak_tau_norm, 1000.0 * tr.peak_tau_norm);
}

TEST(SingularityInput, BadOptionsAndRobotsAreRefusedWithTheirName) {
  description::Scenario s;
  std::string error;
  ASSERT_TRUE(description::load_scenario(kScenario, s, error)) << error;
  SingularityOptions o;
  o.rmrc_gain = -1.0;
  SingularityResult r = run_singularity(s, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("--rmrc-gain"), std::string::npos) << r.error;
  s.robot.joints[1].velocity_limit = 0.0;
  r = run_singularity(s, SingularityOptions{});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("joint2"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("paper_planar.urdf"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("--velocity-limit"), std::string::npos) << r.error;
}

TEST(SingularityInput, TheProgramExitsWith2OnABadScenario) {
  const std::string cmd = std::string(FF_SINGULARITY_EXE) + " /nonexistent/singular.yaml --out /tmp/unused 2>&1";
  std::FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("/nonexistent/singular.yaml"), std::string::npos) << out;
}

}  // namespace
}  // namespace ff::tools
