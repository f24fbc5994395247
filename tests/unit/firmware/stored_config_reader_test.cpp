// The firmware's reader of the stored configuration on the target CPU: a block written on the host
// (tests/data/stored_config/paper-velocity.cfg, `freefloat config sim/scenarios/paper.yaml --mode
// velocity`; stored_config_tests checks that the writer still gives these bytes) decodes to the
// paper scenario's values. Cross-built and run under qemu-user on aarch64 and on big-endian s390x:
// the little-endian layout does not depend on the CPU.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/firmware/app/stored_config.hpp"

namespace {

std::vector<std::uint8_t> golden() {
  std::vector<std::uint8_t> b;
  std::FILE* f = std::fopen(FF_STORED_CONFIG_GOLDEN, "rb");
  if (f == nullptr) return b;
  std::uint8_t block[512];
  for (std::size_t k; (k = std::fread(block, 1, sizeof block, f)) > 0;) b.insert(b.end(), block, block + k);
  std::fclose(f);
  return b;
}

TEST(StoredConfigReader, DecodesThePaperScenarioOnThisCpu) {
  const std::vector<std::uint8_t> bytes = golden();
  ASSERT_EQ(bytes.size(), 1510u) << FF_STORED_CONFIG_GOLDEN;
  ff::app::MemorySource src(bytes.data(), bytes.size());
  ff::app::Reader in(src);
  ff::app::StoredConfigHeader h;
  ASSERT_TRUE(ff::app::read_config_header(in, h));
  EXPECT_EQ(h.version, ff::app::kConfigVersion);
  EXPECT_EQ(h.joints, 3u);
  EXPECT_EQ(h.mode, 1);
  ff::app::ControllerConfig<3> c;
  ff::model::ModelParams<3> p;
  const char* error = nullptr;
  ASSERT_TRUE((ff::app::read_config<3>(in, h, c, p, error))) << error;
  EXPECT_EQ(src.position(), bytes.size());

  EXPECT_EQ(c.master.mode, ff::hal::CommandMode::kVelocity);
  EXPECT_EQ(c.master.rated_torque_mnm, 100000u);
  EXPECT_TRUE(c.master.navigation_node);
  EXPECT_EQ(c.master.boot_timeout_ms, 1000u);
  EXPECT_EQ(c.master.cycle_period_s, 0.001);
  EXPECT_EQ(c.executive.mode, ff::executive::InputMode::kVelocity);
  EXPECT_EQ(c.executive.inner_period, 0.001);
  EXPECT_EQ(c.executive.minor_frames_per_outer, 10);
  EXPECT_EQ(c.executive.gains.kp, 50000.0);
  EXPECT_EQ(c.executive.gains.k_lv(1, 1), 5000.0);
  EXPECT_EQ(c.executive.gains.k_lv(0, 1), 0.0);
  EXPECT_EQ(c.executive.gains.alpha_l, 0.8);
  EXPECT_EQ(c.executive.gains.beta_a, 0.3);
  EXPECT_EQ(c.executive.gains.task_rows, 0x3F);  // paper.yaml: every row, no null-space term
  EXPECT_EQ(c.executive.gains.null_space.form, ff::control::NullSpaceForm::kNone);
  EXPECT_EQ(c.executive.gains.null_space.damping[0], 0.0);
  EXPECT_FALSE(c.executive.gains.null_space.reaction);
  EXPECT_EQ(c.executive.path.displacement(0), -1.5);
  EXPECT_EQ(c.executive.path.displacement(1), 1.5);
  EXPECT_EQ(c.executive.path.duration, 10.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c.faults.position_min(i), -3.14159265358979);
    EXPECT_EQ(c.faults.position_max(i), 3.14159265358979);
    EXPECT_EQ(c.faults.velocity_max(i), 2.0);
    EXPECT_EQ(c.faults.command_max(i), 2.0);  // velocity input: the URDF velocity limit
    EXPECT_TRUE(std::isinf(c.faults.torque_max(i)));  // the ideal drive's torque is not checked
  }
  EXPECT_EQ(c.node.node_id, 0);  // the paper bus has no controller node
  EXPECT_EQ(c.node.heartbeat_ms, 100);
  EXPECT_EQ(c.node.telemetry_every, 10);
  EXPECT_EQ(c.faults.nav_stale_ns, 25'000'000u);
  EXPECT_EQ(c.faults.hold_damping, 0.05);
  EXPECT_EQ(c.faults.safety.rest_frames, 50);
  EXPECT_EQ(p.base.mass, 2000.0);
  EXPECT_EQ(p.base.inertia_com(2, 2), 3587.9);
  EXPECT_EQ(p.link[0].mass, 50.0);
  EXPECT_EQ(p.link[2].mass, 105.0);  // link 3 with the grasped object merged into it
  EXPECT_EQ(p.joint_placement[0].translation(0), 1.75);
  EXPECT_EQ(p.joint_axis[1](2), 1.0);
  EXPECT_NEAR(p.end_effector.translation(0), 2.5, 1e-12);
}

TEST(StoredConfigReader, RefusesEveryTruncationOnThisCpu) {
  const std::vector<std::uint8_t> bytes = golden();
  ASSERT_FALSE(bytes.empty());
  for (std::size_t k = 0; k < bytes.size(); ++k) {
    ff::app::MemorySource src(bytes.data(), k);
    ff::app::Reader in(src);
    ff::app::StoredConfigHeader h;
    ff::app::ControllerConfig<3> c;
    ff::model::ModelParams<3> p;
    const char* error = nullptr;
    const bool ok = ff::app::read_config_header(in, h) && ff::app::read_config<3>(in, h, c, p, error);
    EXPECT_FALSE(ok) << "k = " << k;
    EXPECT_LE(src.position(), k);
  }
}

}  // namespace
