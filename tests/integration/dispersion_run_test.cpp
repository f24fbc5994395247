// The plant dispersions in whole runs of the paper scenario: a plant robot of its own (the firmware
// keeps the nominal model), joint friction, the navigation node's error model and the virtual
// bus's frame jitter; what each changes, that the same seed repeats a run, and which runs refuse
// which dispersion.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff {
namespace {

namespace fs = std::filesystem;
using description::Mode;

description::Scenario paper() {
  description::Scenario s;
  std::string error;
  EXPECT_TRUE(description::load_scenario(std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml", s, error)) << error;
  return s;
}

tools::RunResult fly(const description::Scenario& s, tools::Bus bus, const std::string& name) {
  const fs::path out = fs::temp_directory_path() / ("ff_dispersion_" + name);
  fs::remove_all(out);
  tools::RunOptions o;
  o.bus = bus;
  o.mode = Mode::kTorque;
  o.out_dir = out.string();
  return tools::run_scenario(s, o);
}

// The paper robot with its last body (link 3 and the 100 kg object) `factor` times as heavy.
description::RobotDescription heavier(const description::RobotDescription& r, double factor) {
  description::RobotDescription h = r;
  h.joints.back().body.mass *= factor;
  h.joints.back().body.inertia_com *= factor;
  return h;
}

TEST(DispersionRun, PlantRobotMovesThePlantWhileTheFirmwareKeepsTheNominalModel) {
  const description::Scenario nominal = paper();
  description::Scenario same = nominal;
  same.plant_robot = nominal.robot;
  description::Scenario plant_heavy = nominal;
  plant_heavy.plant_robot = heavier(nominal.robot, 1.2);
  description::Scenario both_heavy = nominal;
  both_heavy.robot = heavier(nominal.robot, 1.2);
  const tools::RunResult a = fly(nominal, tools::Bus::kDirect, "nominal");
  const tools::RunResult b = fly(same, tools::Bus::kDirect, "same");
  const tools::RunResult c = fly(plant_heavy, tools::Bus::kDirect, "plant_heavy");
  const tools::RunResult d = fly(both_heavy, tools::Bus::kDirect, "both_heavy");
  for (const tools::RunResult* r : {&a, &b, &c, &d}) ASSERT_TRUE(r->error.empty()) << r->error;
  std::cout << "[ plant robot ] base rotation: nominal " << a.summary.base_rotation << " rad, plant 1.2x object "
            << c.summary.base_rotation << " rad, plant and firmware 1.2x " << d.summary.base_rotation
            << " rad; max |e_P| " << a.summary.max_position_error << " / " << c.summary.max_position_error << " / "
            << d.summary.max_position_error << " m\n";
  // The plant robot equal to the robot: the very same run.
  EXPECT_EQ(b.summary.base_rotation, a.summary.base_rotation);
  EXPECT_EQ(b.summary.max_position_error, a.summary.max_position_error);
  // A heavier object in the plant turns the base further. The firmware's model is the nominal one:
  // the run differs from the one whose firmware knows the heavier object.
  EXPECT_GT(c.summary.base_rotation - a.summary.base_rotation, 0.05);
  EXPECT_NE(c.summary.max_position_error, d.summary.max_position_error);
  EXPECT_NE(c.summary.base_rotation, d.summary.base_rotation);
  EXPECT_EQ(c.summary.final_mode, "nominal");
}

TEST(DispersionRun, PlantRobotWithOtherJointsIsRefused) {
  description::Scenario s = paper();
  s.plant_robot = s.robot;
  s.plant_robot->joints[2].name = "wrist";
  const tools::RunResult r = fly(s, tools::Bus::kDirect, "bad_plant");
  EXPECT_NE(r.error.find("paper.yaml: the plant's robot 'paper_planar'"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("joint 3 is 'wrist'"), std::string::npos) << r.error;
}

TEST(DispersionRun, FrictionSlowsTheArmAndTheFirmwareCompensates) {
  const description::Scenario nominal = paper();
  description::Scenario rough = nominal;
  rough.drives.friction_viscous = {50.0, 50.0, 20.0};
  rough.drives.friction_coulomb = {5.0, 5.0, 2.0};
  const tools::RunResult a = fly(nominal, tools::Bus::kDirect, "frictionless");
  const tools::RunResult b = fly(rough, tools::Bus::kDirect, "friction");
  ASSERT_TRUE(b.error.empty()) << b.error;
  std::cout << "[ friction ] max |e_P| " << a.summary.max_position_error << " m without, "
            << b.summary.max_position_error << " m with; at the end " << b.summary.position_error_at_end << " m\n";
  EXPECT_GT(b.summary.max_position_error, a.summary.max_position_error);
  EXPECT_LT(b.summary.position_error_at_end, 1e-3);  // the PD law still brings Σ_E to the target
  EXPECT_EQ(b.summary.final_mode, "nominal");
}

TEST(DispersionRun, ADirectRunRefusesNavigationErrorsAndJitterByName) {
  description::Scenario s = paper();
  s.navigation.attitude_noise_density = 1e-6;
  tools::RunResult r = fly(s, tools::Bus::kDirect, "direct_nav");
  EXPECT_NE(r.error.find("paper.yaml: navigation.attitude_noise_density: "), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("not --bus direct"), std::string::npos) << r.error;
  s = paper();
  s.bus_jitter_s = 1e-5;
  r = fly(s, tools::Bus::kDirect, "direct_jitter");
  EXPECT_NE(r.error.find("paper.yaml: bus_jitter_us: "), std::string::npos) << r.error;
}

// 3 s of the paper run on the virtual bus.
description::Scenario short_can_run() {
  description::Scenario s = paper();
  s.duration = 3.0;
  return s;
}

TEST(DispersionRun, NavigationErrorsAndJitterOnTheVirtualBusAreSeeded) {
  const description::Scenario nominal = short_can_run();
  description::Scenario noisy = nominal;
  noisy.navigation.position_noise_density = 1e-5;  // 0.1 mm per sample
  noisy.navigation.attitude_noise_density = 1e-6;
  noisy.navigation.velocity_bias = {1e-4, 0.0, 0.0};
  noisy.navigation.seed = 1;
  description::Scenario other_seed = noisy;
  other_seed.navigation.seed = 2;
  description::Scenario jittered = nominal;
  jittered.bus_jitter_s = 20e-6;
  jittered.bus_jitter_seed = 3;
  const tools::RunResult a = fly(nominal, tools::Bus::kVirtual, "can_nominal");
  const tools::RunResult b1 = fly(noisy, tools::Bus::kVirtual, "can_noisy_1");
  const tools::RunResult b2 = fly(noisy, tools::Bus::kVirtual, "can_noisy_2");
  const tools::RunResult c = fly(other_seed, tools::Bus::kVirtual, "can_noisy_seed2");
  const tools::RunResult j1 = fly(jittered, tools::Bus::kVirtual, "can_jitter_1");
  const tools::RunResult j2 = fly(jittered, tools::Bus::kVirtual, "can_jitter_2");
  for (const tools::RunResult* r : {&a, &b1, &b2, &c, &j1, &j2}) {
    ASSERT_TRUE(r->error.empty()) << r->error;
    EXPECT_EQ(r->summary.final_mode, "nominal");
  }
  std::cout << "[ can ] max |e_P|: nominal " << a.summary.max_position_error << ", nav errors seed 1 "
            << b1.summary.max_position_error << ", seed 2 " << c.summary.max_position_error << ", jitter 20 us "
            << j1.summary.max_position_error << " m; last TPDO " << a.summary.max_last_tpdo_us << " / "
            << j1.summary.max_last_tpdo_us << " us\n";
  EXPECT_EQ(b1.summary.max_position_error, b2.summary.max_position_error);
  EXPECT_EQ(b1.summary.base_rotation, b2.summary.base_rotation);
  EXPECT_NE(b1.summary.max_position_error, a.summary.max_position_error);
  EXPECT_NE(b1.summary.max_position_error, c.summary.max_position_error);
  EXPECT_EQ(j1.summary.max_last_tpdo_us, j2.summary.max_last_tpdo_us);
  EXPECT_EQ(j1.summary.max_position_error, j2.summary.max_position_error);
  EXPECT_GT(j1.summary.max_last_tpdo_us, a.summary.max_last_tpdo_us);
  // Every frame of a cycle is ready at most 20 µs late, but a lower-priority frame that is ready
  // first holds the bus for its whole length (135 µs for 8 bytes): the last TPDO ends at most that
  // much later than without jitter.
  EXPECT_LE(j1.summary.max_last_tpdo_us, a.summary.max_last_tpdo_us + 20.0 + 135.0 + 1e-9);
}

}  // namespace
}  // namespace ff
