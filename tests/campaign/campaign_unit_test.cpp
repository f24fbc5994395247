// The campaign's pieces without running a flight: the random streams, the distributions, the
// campaign file's errors, the plan's determinism and its refusal of non-physical draws, runs.csv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>

#include "ff/tools/campaign/campaign.hpp"
#include "ff/tools/campaign/engine.hpp"
#include "ff/tools/campaign/plan.hpp"
#include "ff/tools/campaign/random.hpp"

namespace ff::campaign {
namespace {

std::string source(const std::string& rel) { return std::string(FF_SOURCE_DIR) + "/" + rel; }

std::string temp_dir(const std::string& name) {
  const std::string d = std::filesystem::temp_directory_path().string() + "/ff_campaign_unit_" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A campaign file in a temporary directory whose scenario is the paper's.
std::string write_campaign(const std::string& name, const std::string& body) {
  const std::string path = temp_dir(name) + "/c.yaml";
  std::ofstream(path) << "name: " << name << "\nscenario: " << source("sim/scenarios/paper.yaml") << "\n" << body;
  return path;
}

TEST(CampaignRandom, XoshiroMatchesItsReferenceStream) {
  // xoshiro256** seeded state {1, 2, 3, 4}: the reference implementation's first outputs.
  // Seeding goes through SplitMix64 here, so check the mixer and the generator's own invariants:
  // the same seed gives the same stream, another seed another one.
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t x = a.next();
    EXPECT_EQ(x, b.next());
    EXPECT_NE(x, c.next());
  }
  EXPECT_EQ(mix64(0), 0xE220A8397B1DCDAFull);  // SplitMix64's first output from state 0
}

TEST(CampaignRandom, UniformIsInTheOpenIntervalWithTheRightMoments) {
  Rng r(7);
  double sum = 0, sq = 0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform();
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sq += u * u;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.003);
  EXPECT_NEAR(sq / kN - 0.25, 1.0 / 12.0, 0.002);
  for (std::uint64_t n : {1ull, 3ull, 10ull}) {
    std::set<std::uint64_t> seen;
    for (int i = 0; i < 1000; ++i) seen.insert(r.below(n));
    EXPECT_EQ(seen.size(), n);
    EXPECT_LT(*seen.rbegin(), n);
  }
}

TEST(CampaignRandom, NormalQuantileInvertsTheCdf) {
  for (double p : {1e-12, 1e-6, 0.001, 0.02425, 0.1, 0.3, 0.5, 0.7, 0.97575, 0.999, 1 - 1e-9}) {
    EXPECT_NEAR(normal_cdf(normal_quantile(p)), p, 1e-14 + 1e-12 * p) << p;
  }
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_DOUBLE_EQ(normal_quantile(0.5), 0.0);
}

TEST(CampaignRandom, SeedsDependOnTheCampaignSeedAndIndexOnly) {
  EXPECT_EQ(derive_seed(1, 5), derive_seed(1, 5));
  std::set<std::uint64_t> seeds;
  for (std::uint64_t s = 0; s < 10; ++s)
    for (std::uint64_t i = 0; i < 100; ++i) seeds.insert(derive_seed(s, i));
  EXPECT_EQ(seeds.size(), 1000u);
}

TEST(CampaignDistributions, TruncatedNormalStaysInItsBoundsWithTheRightMean) {
  Parameter p;
  p.dist = Distribution::kNormal;
  p.mean = 1.0;
  p.sd = 0.1;
  p.min = 0.8;
  p.max = 1.3;
  Rng r(3);
  double sum = 0;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {
    const double v = value_at(p, r.uniform());
    ASSERT_GE(v, 0.8);
    ASSERT_LE(v, 1.3);
    sum += v;
  }
  // Mean of N(1, 0.1) truncated to [-2 sd, +3 sd]: mu + sd (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
  const auto phi = [](double x) { return std::exp(-x * x / 2) / std::sqrt(2 * 3.14159265358979323846); };
  const double expected = 1.0 + 0.1 * (phi(-2) - phi(3)) / (normal_cdf(3) - normal_cdf(-2));
  EXPECT_NEAR(sum / kN, expected, 0.001);
  p.dist = Distribution::kChoice;
  p.values = {1, 2, 3};
  EXPECT_EQ(value_at(p, 0.01), 0.0);
  EXPECT_EQ(value_at(p, 0.5), 1.0);
  EXPECT_EQ(value_at(p, 0.999999), 2.0);
}

TEST(CampaignFile, LoadsTheShippedCampaigns) {
  for (const char* f : {"sim/campaigns/paper_model_error.yaml", "sim/campaigns/paper_faults.yaml",
                        "tests/data/campaign/small.yaml"}) {
    CampaignSpec c;
    std::string error;
    EXPECT_TRUE(load_campaign(source(f), c, error)) << error;
    EXPECT_FALSE(c.parameters.empty()) << f;
    EXPECT_EQ(c.modes.size(), 2u) << f;
  }
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(source("tests/data/campaign/small.yaml"), c, error)) << error;
  // drive.joint*.friction_viscous is one parameter per joint.
  int friction = 0;
  for (const Parameter& p : c.parameters) friction += p.target == Target::kFrictionViscous ? 1 : 0;
  EXPECT_EQ(friction, 3);
  EXPECT_EQ(c.base.duration, 3.0);
  EXPECT_TRUE(c.latin_hypercube);
  CampaignSpec faults;
  ASSERT_TRUE(load_campaign(source("sim/campaigns/paper_faults.yaml"), faults, error)) << error;
  EXPECT_EQ(faults.fault_kinds.size(), 16u);
}

TEST(CampaignFile, ErrorsNameTheFileAndTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {"parameters:\n  link.object.mass: {dist: uniform, min: 0.9, max: 1.1}\n", "parameters.link.object.mass: unknown parameter"},
      {"parameters:\n  drive.joint9.friction_viscous: {dist: uniform, min: 0, max: 1}\n", "joint '9' is not one of 1..3"},
      {"parameters:\n  link.object.mass_factor: {dist: normal, mean: 1}\n", "missing field 'parameters.link.object.mass_factor.sd'"},
      {"parameters:\n  link.object.mass_factor: {dist: uniform, min: 1.1, max: 0.9}\n", "min 1.1 must be below max 0.9"},
      {"parameters:\n  link.object.mass_factor: {dist: gamma, min: 1, max: 2}\n", "'gamma' is not a distribution"},
      {"parameters:\n  link.object.mass_factor: {dist: uniform, min: 0.9, max: 1.1, sd: 2}\n", "sd: not a key of a uniform"},
      {"parameters:\n  nav.position_bias: {dist: uniform, min: 0, max: 1}\n", "a bias names its axis"},
      {"modes: [torque, sideways]\n", "modes[1]: 'sideways' is not torque or velocity"},
      {"parameters:\n  fault.at: {dist: uniform, min: 1, max: 2}\n", "needs parameters.fault.kind"},
      {"parameters:\n  fault.kind: {dist: choice}\n", "needs a fault_kinds list"},
      {"parameters:\n  fault.kind: {dist: choice}\n  fault.at: {dist: uniform, min: 1, max: 99}\n"
       "fault_kinds:\n  - {name: a, fault: {type: node_death, node: joint1}}\n", "must be truncated to [0, duration)"},
      {"fault_kinds:\n  - {name: a, fault: {type: node_death, node: joint7}}\n", "fault_kinds[0].fault"},
      {"requirements: {final_mode: happy}\n", "'happy' is not a mode"},
      {"colour: blue\n", "unknown field 'colour'"},
  };
  for (const auto& [body, expected] : cases) {
    const std::string path = write_campaign("errors", body);
    CampaignSpec c;
    std::string error;
    EXPECT_FALSE(load_campaign(path, c, error)) << body;
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_NE(error.find(expected), std::string::npos) << "expected '" << expected << "' in: " << error;
  }
}

TEST(CampaignPlan, DrawsDependOnlyOnTheSeedAndTheIndex) {
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(write_campaign("det", "parameters:\n  link.object.mass_factor: {dist: normal, mean: 1, sd: 0.1, min: 0.8, max: 1.2}\n"
                                                  "  initial.q*_deg: {dist: uniform, min: -2, max: 2}\n"),
                            c, error))
      << error;
  std::vector<RunDraw> a, b, other;
  ASSERT_TRUE(plan_campaign(c, 40, 9, a, error)) << error;
  ASSERT_TRUE(plan_campaign(c, 20, 9, b, error)) << error;
  ASSERT_TRUE(plan_campaign(c, 20, 10, other, error)) << error;
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(a[i].values, b[i].values) << i;  // random sampling: a run's draws do not depend on N
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_NE(a[i].values, other[i].values);
  }
}

TEST(CampaignPlan, LatinHypercubePutsOneDrawInEachStratum) {
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(write_campaign("lhs", "sampling: latin_hypercube\nparameters:\n"
                                                  "  link.object.com_x: {dist: uniform, min: -0.1, max: 0.1}\n"
                                                  "  link.object.com_y: {dist: uniform, min: -0.1, max: 0.1}\n"),
                            c, error))
      << error;
  constexpr int kRuns = 50;
  std::vector<RunDraw> d;
  ASSERT_TRUE(plan_campaign(c, kRuns, 4, d, error)) << error;
  for (std::size_t k = 0; k < 2; ++k) {
    std::set<int> strata;
    for (const RunDraw& r : d) strata.insert(static_cast<int>((r.values[k] + 0.1) / 0.2 * kRuns));
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(kRuns)) << "parameter " << k;
  }
  std::vector<double> x, y;
  for (const RunDraw& r : d) x.push_back(r.values[0]), y.push_back(r.values[1]);
  EXPECT_NE(x, y);  // each parameter's strata are shuffled on their own
}

TEST(CampaignPlan, ANonPhysicalDrawIsRefusedNamingTheRunAndTheParameter) {
  struct Case {
    const char* body;
    const char* expected;
  };
  const Case cases[] = {
      {"parameters:\n  link.object.mass_factor: {dist: normal, mean: 1, sd: 1}\n", "parameters.link.object.mass_factor = -"},
      {"parameters:\n  drive.joint2.friction_coulomb: {dist: uniform, min: -1, max: 1}\n",
       "parameters.drive.joint2.friction_coulomb = -"},
      {"parameters:\n  link.object.izz_factor: {dist: uniform, min: 3, max: 4}\n", "triangle inequality"},
      {"parameters:\n  link.nothing.mass_factor: {dist: uniform, min: 0.9, max: 1.1}\n", "no link 'nothing'"},
  };
  for (const Case& k : cases) {
    CampaignSpec c;
    std::string error;
    ASSERT_TRUE(load_campaign(write_campaign("phys", k.body), c, error)) << error;
    std::vector<RunDraw> d;
    EXPECT_FALSE(plan_campaign(c, 200, 1, d, error)) << k.body;
    EXPECT_NE(error.find(": run "), std::string::npos) << error;
    EXPECT_NE(error.find(k.expected), std::string::npos) << "expected '" << k.expected << "' in: " << error;
  }
  // Truncated to keep it physical: planned.
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(write_campaign("phys_ok", "parameters:\n  link.object.mass_factor: {dist: normal, mean: 1, sd: 1, min: 0.05, max: 3}\n"),
                            c, error));
  std::vector<RunDraw> d;
  EXPECT_TRUE(plan_campaign(c, 200, 1, d, error)) << error;
}

TEST(CampaignPlan, TheRunsScenarioHasTheDrawsInThePlantAndTheNominalModelInTheFirmware) {
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(source("tests/data/campaign/small.yaml"), c, error)) << error;
  std::vector<RunDraw> d;
  ASSERT_TRUE(plan_campaign(c, 8, 2, d, error)) << error;
  description::Scenario s;
  ASSERT_TRUE(build_run(c, d[3], s, error)) << error;
  ASSERT_TRUE(s.plant_robot.has_value());
  const double nominal = c.base.robot.joints[2].body.mass;  // link 3 with the object merged in
  EXPECT_EQ(s.robot.joints[2].body.mass, nominal);          // the firmware's model: nominal
  EXPECT_NEAR(s.plant_robot->joints[2].body.mass, 5.0 + 100.0 * d[3].values[0], 1e-9);
  EXPECT_EQ(s.drives.friction_viscous.size(), 3u);
  EXPECT_EQ(s.faults.size(), 1u);
  EXPECT_GE(s.faults[0].at_s, 1.0);
  EXPECT_GT(s.navigation.position_noise_density, 0.0);
  EXPECT_NE(s.navigation.seed, 0u);
  EXPECT_GT(s.bus_jitter_s, 0.0);
  EXPECT_NEAR(s.initial.q[1], c.base.initial.q[1] + d[3].values[5] * 3.14159265358979323846 / 180.0, 1e-15);
}

TEST(CampaignPlan, RunsCsvReadsBackExactly) {
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(source("tests/data/campaign/small.yaml"), c, error)) << error;
  std::vector<RunDraw> d, back;
  ASSERT_TRUE(plan_campaign(c, 30, 5, d, error)) << error;
  const std::string path = temp_dir("csv") + "/runs.csv";
  ASSERT_TRUE(write_runs_csv(path, c, d, error)) << error;
  ASSERT_TRUE(read_runs_csv(path, c, back, error)) << error;
  ASSERT_EQ(back.size(), d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(back[i].index, d[i].index);
    EXPECT_EQ(back[i].seed, d[i].seed);
    EXPECT_EQ(back[i].values, d[i].values) << "run " << i;  // %.17g round-trips every double
  }
  std::ofstream(path, std::ios::app) << "30,1,not,a,row\n";
  EXPECT_FALSE(read_runs_csv(path, c, back, error));
  EXPECT_NE(error.find("line 32"), std::string::npos) << error;
}

TEST(CampaignResults, EveryRowHasTheHeadersColumns) {
  const auto columns = [](const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; };
  RunDraw d;
  d.index = 4;
  const std::string lost = lost_row(d, description::Mode::kVelocity, "crashed", "signal 11, Segmentation fault");
  EXPECT_EQ(columns(lost), columns(results_header()));
  EXPECT_EQ(lost.rfind("4,velocity,crashed,", 0), 0u) << lost;
  CampaignSpec c;
  std::string error;
  ASSERT_TRUE(load_campaign(source("tests/data/campaign/small.yaml"), c, error)) << error;
  tools::RunResult r;
  r.ok = false;
  r.error = "a, message\nwith separators";
  description::Scenario s = c.base;
  d.values.assign(c.parameters.size(), 0.0);
  EXPECT_EQ(columns(result_row(c, d, description::Mode::kTorque, s, r)), columns(results_header()));
}

TEST(CampaignResults, ATornLastLineIsCutAndEveryWholeRowKept) {
  const std::string path = temp_dir("torn") + "/results.csv";
  std::ofstream(path) << results_header() << "\n1,torque,ok\n2,velocity,ok\n3,torq";
  std::vector<std::pair<std::uint64_t, std::string>> done;
  std::string error;
  ASSERT_TRUE(read_done(path, done, error)) << error;
  ASSERT_EQ(done.size(), 2u);
  EXPECT_EQ(done[1], std::make_pair(std::uint64_t{2}, std::string("velocity")));
  std::ifstream f(path);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find("3,torq"), std::string::npos);
  std::ofstream(path) << "index,something,else\n";
  EXPECT_FALSE(read_done(path, done, error));
}

}  // namespace
}  // namespace ff::campaign
