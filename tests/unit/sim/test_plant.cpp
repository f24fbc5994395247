// Plant: RK4 integration and the drive models.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "ff/sim/dynamics/plant.hpp"
#include "test_robots.hpp"

namespace ff::sim::test {
namespace {

struct PassiveResult {
  double p_norm = 0.0;
  double l_norm = 0.0;
  double p_norm_classical = 0.0;
  double l_norm_classical = 0.0;
  double energy_drift = 0.0;  // max relative
  double quat_error = 0.0;    // max | |q| - 1 |
  double base_rotation = 0.0; // base rotation angle at the end, rad (shows the motion is not trivial)
};

PassiveResult run_passive(const PlantModel& m, PlantState s0, double duration) {
  const FloatingBaseDynamics dyn(m);
  dyn.set_base_twist_for_momentum(s0, Momentum{});
  PlantConfig cfg;  // physics_dt 1e-4, torque drive, no limit
  Plant plant(m, cfg, s0);
  const double e0 = plant.dynamics().kinetic_energy(plant.state());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(dyn.joint_count());
  PassiveResult r;
  const double interval = 0.01;
  const auto intervals = static_cast<int>(std::lround(duration / interval));
  for (int i = 0; i < intervals; ++i) {
    plant.advance(interval, zero);
    const PlantState& s = plant.state();
    const Momentum h = plant.dynamics().momentum(s);
    r.p_norm = std::max(r.p_norm, h.linear.norm());
    r.l_norm = std::max(r.l_norm, h.angular.norm());
    r.energy_drift = std::max(r.energy_drift, std::abs(plant.dynamics().kinetic_energy(s) - e0) / e0);
    r.quat_error = std::max(r.quat_error, std::abs(s.base_attitude.norm() - 1.0));
  }
  const Momentum hc = classical_momentum(m, plant.state());
  r.p_norm_classical = hc.linear.norm();
  r.l_norm_classical = hc.angular.norm();
  r.base_rotation = plant.state().base_attitude.angularDistance(s0.base_attitude);
  EXPECT_NEAR(plant.time(), duration, 1e-12);
  return r;
}

void report(const char* name, const PassiveResult& r) {
  std::cout << "[ passive ] " << name << ": max|P| " << r.p_norm << " max|L| " << r.l_norm
            << " (classical at end " << r.p_norm_classical << ", " << r.l_norm_classical << ")"
            << " max rel. energy drift " << r.energy_drift << " max quat err " << r.quat_error
            << " base rotation " << r.base_rotation << " rad\n";
  ::testing::Test::RecordProperty("max_P", std::to_string(r.p_norm));
  ::testing::Test::RecordProperty("max_L", std::to_string(r.l_norm));
  ::testing::Test::RecordProperty("energy_drift", std::to_string(r.energy_drift));
}

// The bounds for 10 s of passive motion, checked by both the ABA-side and the classical
// momentum; the base must really have turned.
void expect_conserved(const PassiveResult& r) {
  EXPECT_LT(r.p_norm, 1e-8);
  EXPECT_LT(r.l_norm, 1e-8);
  EXPECT_LT(r.p_norm_classical, 1e-8);
  EXPECT_LT(r.l_norm_classical, 1e-8);
  EXPECT_LT(r.energy_drift, 1e-9);
  EXPECT_LT(r.quat_error, 1e-12);
  EXPECT_GT(r.base_rotation, 1e-3);
}

TEST(Plant, PassiveMotionPaperPlanarRobot10s) {
  PlantState s0;
  s0.q = paper_q0();
  s0.dq = Eigen::Vector3d(0.05, -0.08, 0.1);
  const PassiveResult r = run_passive(paper_planar_robot(), s0, 10.0);
  report("paper planar 3-link", r);
  expect_conserved(r);
}

TEST(Plant, PassiveMotionSevenJointArm10s) {
  PlantState s0;
  s0.base_position = Eigen::Vector3d(0.3, -0.2, 0.1);
  s0.base_attitude = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s0.q.resize(7);
  s0.q << 0.3, -0.6, 0.9, 1.2, -0.4, 0.5, 0.1;
  s0.dq.resize(7);
  s0.dq << 0.2, -0.15, 0.3, 0.25, -0.4, 0.5, 0.6;
  const PassiveResult r = run_passive(seven_joint_arm(), s0, 10.0);
  report("7-joint arm", r);
  expect_conserved(r);
}

TEST(Plant, PassiveMotionDualArmTree2s) {
  PlantState s0;
  s0.q.resize(6);
  s0.q << 0.4, 0.3, -0.5, -0.4, -0.2, 0.6;
  s0.dq.resize(6);
  s0.dq << 0.3, -0.2, 0.5, -0.1, 0.4, -0.3;
  const PassiveResult r = run_passive(dual_arm_tree(), s0, 2.0);
  report("dual-arm tree", r);
  EXPECT_LT(r.p_norm, 1e-8);
  EXPECT_LT(r.l_norm, 1e-8);
  EXPECT_LT(r.energy_drift, 1e-9);
}

TEST(Plant, TorqueDrivePowerBalanceAndMomentum) {
  // Constant torque: E(T) - E(0) = tau . (q(T) - q(0)) exactly; momentum (nonzero) is conserved.
  const PlantModel m = seven_joint_arm();
  PlantState s0;
  s0.q = Eigen::VectorXd::Constant(7, 0.2);
  s0.dq = Eigen::VectorXd::Constant(7, 0.05);
  s0.base_velocity = Eigen::Vector3d(0.01, 0.02, -0.01);
  s0.base_angular_velocity = Eigen::Vector3d(0.001, -0.002, 0.003);
  PlantConfig cfg;
  cfg.drive.torque_limit = Eigen::VectorXd::Constant(7, 5.0);
  cfg.drive.torque_limit(3) = 0.15;
  cfg.drive.torque_limit(4) = 0.08;
  Plant plant(m, cfg, s0);
  const Momentum h0 = plant.dynamics().momentum(plant.state());
  const double e0 = plant.dynamics().kinetic_energy(plant.state());
  Eigen::VectorXd cmd(7);
  cmd << 0.5, -0.4, 0.3, 0.2, -0.1, 0.05, -0.02;  // joints 4, 5 beyond their limits
  for (int i = 0; i < 200; ++i) plant.advance(0.01, cmd);
  Eigen::VectorXd tau = cmd;
  tau(3) = 0.15;
  tau(4) = -0.08;
  EXPECT_LT((plant.applied_torque() - tau).norm(), 1e-15);
  const double work = tau.dot(plant.state().q - s0.q);
  const double de = plant.dynamics().kinetic_energy(plant.state()) - e0;
  const Momentum h = plant.dynamics().momentum(plant.state());
  const double dh = (h.linear - h0.linear).norm() + (h.angular - h0.angular).norm();
  std::cout << "[ torque ] work " << work << " J, dE " << de << " J, |dE - work| " << std::abs(de - work)
            << ", |h - h0| " << dh << ", max |dq| " << plant.state().dq.cwiseAbs().maxCoeff() << "\n";
  EXPECT_GT(std::abs(work), 0.1);
  EXPECT_NEAR(de, work, 1e-9 * std::abs(work));
  EXPECT_LT(dh, 1e-9);
}

TEST(Plant, IdealVelocityDriveConservesMomentumAndTracksExactly) {
  const PlantModel m = seven_joint_arm();
  PlantState s0;
  s0.q = Eigen::VectorXd::Constant(7, 0.3);
  s0.dq = Eigen::VectorXd::Zero(7);
  s0.base_velocity = Eigen::Vector3d(0.01, 0.0, 0.02);  // nonzero momentum
  s0.base_angular_velocity = Eigen::Vector3d(0.0, 0.003, -0.001);
  PlantConfig cfg;
  cfg.drive.kind = DriveKind::kVelocityIdeal;
  Plant plant(m, cfg, s0);
  const Momentum h0 = plant.dynamics().momentum(plant.state());
  double worst_dh = 0.0;
  Eigen::VectorXd q_expected = s0.q;
  for (int i = 0; i < 300; ++i) {
    const double t = 0.01 * i;
    Eigen::VectorXd cmd(7);
    for (Eigen::Index j = 0; j < 7; ++j) cmd(j) = 0.3 * std::sin(1.3 * t + static_cast<double>(j));
    plant.advance(0.01, cmd);
    q_expected += cmd * 0.01;
    EXPECT_EQ(plant.state().dq, cmd);
    const Momentum h = plant.dynamics().momentum(plant.state());
    worst_dh = std::max(worst_dh, (h.linear - h0.linear).norm() + (h.angular - h0.angular).norm());
  }
  std::cout << "[ ideal ] max |h - h0| " << worst_dh << ", |q - q_expected| "
            << (plant.state().q - q_expected).norm() << ", |q unit err| "
            << std::abs(plant.state().base_attitude.norm() - 1.0) << "\n";
  EXPECT_LT(worst_dh, 1e-10);
  EXPECT_LT((plant.state().q - q_expected).norm(), 1e-12);
  EXPECT_LT(std::abs(plant.state().base_attitude.norm() - 1.0), 1e-14);
}

TEST(Plant, IdealVelocityDriveTorqueRealisesTheStep) {
  // The reported torque, applied by the torque drive from the same state over the same interval,
  // takes dq to (nearly) the command.
  const PlantModel m = paper_planar_robot();
  const PlantState s0 = paper_moving_start(m);
  PlantConfig ideal;
  ideal.drive.kind = DriveKind::kVelocityIdeal;
  Plant pi(m, ideal, s0);
  const Eigen::Vector3d cmd(0.03, -0.02, 0.01);
  const double dur = 0.01;
  pi.advance(dur, cmd);
  Plant pt(m, PlantConfig{}, s0);
  pt.advance(dur, pi.applied_torque());
  const double err = (pt.state().dq - cmd).norm();
  const double step = (cmd - s0.dq).norm();
  std::cout << "[ ideal torque ] tau = " << pi.applied_torque().transpose() << " N·m, |dq_torque - cmd| "
            << err << " vs step " << step << "\n";
  EXPECT_LT(err, 1e-3 * step);
  // Under the torque the joint velocity ramps (nearly) linearly: q moves by the trapezoid.
  const Eigen::VectorXd dq_trap = pt.state().q - s0.q - 0.5 * (s0.dq + cmd) * dur;
  EXPECT_LT(dq_trap.norm(), 1e-3 * 0.5 * step * dur);
}

TEST(Plant, PiDriveTracksConstantVelocityAndRespectsLimit) {
  const PlantModel m = paper_planar_robot();
  PlantState s0;
  s0.q = paper_q0();
  s0.dq = Eigen::Vector3d::Zero();
  PlantConfig cfg;
  cfg.drive.kind = DriveKind::kVelocityPi;
  cfg.drive.torque_limit = Eigen::Vector3d(60.0, 60.0, 20.0);
  cfg.drive.pi_kp = Eigen::Vector3d(6e4, 2.4e4, 6e3);  // H*(q0) diagonal is ~(1441, 1204, 420)
  cfg.drive.pi_ki = Eigen::Vector3d(1.2e5, 4.8e4, 1.2e4);
  Plant plant(m, cfg, s0);
  const Momentum h0 = plant.dynamics().momentum(plant.state());
  const Eigen::Vector3d cmd(0.02, -0.03, 0.04);
  bool saturated_once = false;
  double worst_over = 0.0;
  for (int i = 0; i < 1000; ++i) {  // 10 s
    plant.advance(0.01, cmd);
    const Eigen::VectorXd& tau = plant.applied_torque();
    for (Eigen::Index j = 0; j < 3; ++j) {
      worst_over = std::max(worst_over, std::abs(tau(j)) - cfg.drive.torque_limit(j));
      if (std::abs(tau(j)) > cfg.drive.torque_limit(j) - 1e-9) saturated_once = true;
    }
  }
  const double err = (plant.state().dq - cmd).norm();
  const Momentum h = plant.dynamics().momentum(plant.state());
  std::cout << "[ PI ] |dq - cmd| after 10 s " << err << " rad/s, limit exceedance " << worst_over
            << ", saturated at some point: " << saturated_once << ", |h - h0| "
            << (h.linear - h0.linear).norm() + (h.angular - h0.angular).norm() << "\n";
  EXPECT_TRUE(saturated_once);
  EXPECT_LE(worst_over, 0.0);
  EXPECT_LT(err, 1e-5);
  EXPECT_LT((h.linear - h0.linear).norm() + (h.angular - h0.angular).norm(), 1e-9);
}

TEST(Plant, AdvanceRejectsNonMultipleDurationsAndKeepsTime) {
  PlantState s0;
  s0.q = paper_q0();
  s0.dq = Eigen::Vector3d::Zero();
  Plant plant(paper_planar_robot(), PlantConfig{}, s0);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  EXPECT_THROW(plant.advance(1.5e-4, zero), std::invalid_argument);
  EXPECT_THROW(plant.advance(-1e-3, zero), std::invalid_argument);
  EXPECT_THROW(plant.advance(1e-3, Eigen::VectorXd::Zero(2)), std::invalid_argument);
  for (int i = 0; i < 1000; ++i) plant.advance(1e-3, zero);
  EXPECT_DOUBLE_EQ(plant.time(), 1.0);
  EXPECT_EQ(plant.state().q, paper_q0());  // at rest, nothing moves
}

}  // namespace
}  // namespace ff::sim::test
