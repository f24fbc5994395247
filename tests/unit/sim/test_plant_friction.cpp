// Plant: joint friction (viscous and Coulomb) in the drive models.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

#include "ff/sim/dynamics/plant.hpp"
#include "test_robots.hpp"

namespace ff::sim::test {
namespace {

// 50 ms of one drive kind on the paper robot from a moving start: the end state (base pose and
// twist, q, dq) and the last applied torque, as one list of numbers.
std::vector<double> drive_trace(DriveKind kind, const DriveConfig& base) {
  const PlantModel m = paper_planar_robot();
  const PlantState s0 = paper_moving_start(m);
  PlantConfig cfg;
  cfg.drive = base;
  cfg.drive.kind = kind;
  cfg.drive.torque_limit = Eigen::Vector3d(60.0, 60.0, 20.0);
  cfg.drive.pi_kp = Eigen::Vector3d(6e4, 2.4e4, 6e3);
  cfg.drive.pi_ki = Eigen::Vector3d(1.2e5, 4.8e4, 1.2e4);
  Plant plant(m, cfg, s0);
  const Eigen::Vector3d cmd = kind == DriveKind::kTorque ? Eigen::Vector3d(10.0, -5.0, 2.0)
                                                         : Eigen::Vector3d(0.05, -0.03, 0.02);
  for (int i = 0; i < 50; ++i) plant.advance(1e-3, cmd * (1.0 + 0.01 * i));
  const PlantState& s = plant.state();
  std::vector<double> out;
  for (int i = 0; i < 3; ++i) out.push_back(s.base_position(i));
  for (int i = 0; i < 4; ++i) out.push_back(s.base_attitude.coeffs()(i));
  for (int i = 0; i < 3; ++i) out.push_back(s.base_velocity(i));
  for (int i = 0; i < 3; ++i) out.push_back(s.base_angular_velocity(i));
  for (int i = 0; i < 3; ++i) out.push_back(s.q(i));
  for (int i = 0; i < 3; ++i) out.push_back(s.dq(i));
  for (int i = 0; i < 3; ++i) out.push_back(plant.applied_torque()(i));
  return out;
}

// drive_trace() of torque, ideal velocity and PI drives, as the plant computed them before it had
// friction (hex floats: every bit).
const std::vector<double> kBefore[3] = {
{0x1.2f2608bc16bf6p-14, -0x1.ab4a10097d242p-14, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.4650b0d917ec8p-12, 0x1.fffffe600e639p-1, 0x1.97c05d9695039p-10, -0x1.0fa0286ab8af2p-9, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.9c0a2efcb7b63p-7, 0x1.92a6c7de54f53p-1, -0x1.9242c5c700b33p+0, 0x1.92e57e2207909p-1, 0x1.5d236f1444e62p-6, -0x1.790267ac6e6eep-7, 0x1.f1dc1029af25dp-6, 0x1.dcccccccccccdp+3, -0x1.dcccccccccccdp+2, 0x1.7d70a3d70a3d7p+1},
{0x1.1dd1e5e776845p-12, -0x1.fcde5e02f8cafp-13, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.35568cee7d4afp-11, 0x1.fffffa28d7c19p-1, 0x1.ac5a648263383p-8, -0x1.7c6f74a62109cp-8, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.cea7ecd5254e8p-6, 0x1.93b7ab6fadb94p-1, -0x1.929a18b7afb1p+0, 0x1.92c2e488d3fb8p-1, 0x1.3126e978d4fdfp-4, -0x1.6e2eb1c432ca5p-5, 0x1.e83e425aee632p-6, 0x1.0f94cd067807ep+9, 0x1.ed86620001b55p+7, 0x1.bdbb884f5c0b4p+7},
{0x1.9d2a868adcd5ap-14, -0x1.dcdb1d194749p-14, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.5531a09ad528fp-12, 0x1.fffffe3942bfcp-1, 0x1.5a742abdc903bp-9, -0x1.4513e2f35343cp-9, 0x0p+0, 0x0p+0, 0x0p+0, -0x1.bec6ff2a74762p-7, 0x1.92c4369f7debfp-1, -0x1.924e528f0003ap+0, 0x1.92d2d8c53d97bp-1, 0x1.e35524e195c7p-6, -0x1.3a8c7769f10c7p-6, 0x1.c31e407b6d774p-6, 0x1.ep+5, -0x1.ep+5, 0x1.c188a26670da8p+3},
};

TEST(PlantFriction, WithoutFrictionEveryDriveComputesWhatItDidBefore) {
  const DriveKind kinds[3] = {DriveKind::kTorque, DriveKind::kVelocityIdeal, DriveKind::kVelocityPi};
  DriveConfig zeros;  // explicit zero friction: the same arithmetic result
  zeros.friction_viscous = Eigen::Vector3d::Zero();
  zeros.friction_coulomb = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const std::vector<double> none = drive_trace(kinds[k], DriveConfig{});
    ASSERT_EQ(none.size(), kBefore[k].size());
    for (std::size_t i = 0; i < none.size(); ++i) EXPECT_EQ(none[i], kBefore[k][i]) << "drive " << k << " value " << i;
    EXPECT_EQ(drive_trace(kinds[k], zeros), none) << "drive " << k;
  }
}

// One joint whose axis passes through the CoMs of the base and of its link: the base only counter-
// rotates, H* = I_b I_c / (I_b + I_c) = 7.5 kg·m² at every q, and C* = 0, so a free joint under
// friction alone obeys H* ddq = -b dq - f_c tanh(dq / v_s).
PlantModel coaxial_pair() {
  PlantModel m;
  m.name = "coaxial_pair";
  m.base.mass = 100.0;
  m.base.inertia_com = Eigen::Vector3d(40.0, 40.0, 30.0).asDiagonal();
  RevoluteJoint j;
  j.name = "j1";
  j.axis = Eigen::Vector3d::UnitZ();
  j.child.mass = 20.0;
  j.child.inertia_com = Eigen::Vector3d(12.0, 12.0, 10.0).asDiagonal();
  m.joints.push_back(j);
  return m;
}
constexpr double kHStar = 30.0 * 10.0 / 40.0;

PlantState coaxial_start(double dq0) {
  PlantState s;
  s.q = Eigen::VectorXd::Zero(1);
  s.dq = Eigen::VectorXd::Constant(1, dq0);
  FloatingBaseDynamics(coaxial_pair()).set_base_twist_for_momentum(s, Momentum{});
  return s;
}

TEST(PlantFriction, ViscousFrictionDecaysAFreeJointAtRateBOverH) {
  PlantConfig cfg;  // torque drive, zero command: the joint is free
  cfg.drive.friction_viscous = Eigen::VectorXd::Constant(1, 1.5);
  Plant plant(coaxial_pair(), cfg, coaxial_start(0.5));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  for (int i = 0; i < 2000; ++i) plant.advance(1e-3, zero);
  const double expected = 0.5 * std::exp(-1.5 / kHStar * 2.0);
  const double rate = -std::log(plant.state().dq(0) / 0.5) / 2.0;
  std::cout << "[ viscous ] dq(2 s) " << plant.state().dq(0) << " predicted " << expected << ", decay rate " << rate
            << " 1/s, b/H* " << 1.5 / kHStar << "\n";
  EXPECT_NEAR(plant.state().dq(0), expected, 1e-10);
  EXPECT_NEAR(plant.state().q(0), 0.5 * kHStar / 1.5 * (1.0 - std::exp(-0.4)), 1e-10);
  EXPECT_EQ(plant.applied_torque(), zero);  // the drive applies nothing; friction is not the drive's
  EXPECT_LT(plant.dynamics().momentum(plant.state()).angular.norm(), 1e-12);  // internal torques
}

TEST(PlantFriction, CoulombFrictionStopsAFreeJointInHDqOverFc) {
  PlantConfig cfg;
  cfg.drive.friction_coulomb = Eigen::VectorXd::Constant(1, 0.75);  // 0.1 rad/s² on H* = 7.5
  Plant plant(coaxial_pair(), cfg, coaxial_start(0.5));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  const double decel = 0.75 / kHStar;
  double t_below = -1.0;  // when dq fell below 0.01 rad/s
  double min_dq = 1.0;
  for (int i = 1; i <= 5200; ++i) {
    plant.advance(1e-3, zero);
    if (i == 2000) {
      EXPECT_NEAR(plant.state().dq(0), 0.5 - decel * 2.0, 1e-12);  // a constant deceleration
    }
    if (t_below < 0.0 && plant.state().dq(0) < 0.01) t_below = i * 1e-3;
    min_dq = std::min(min_dq, plant.state().dq(0));
  }
  const double t_stop = 0.5 / decel;  // 5 s
  std::cout << "[ coulomb ] dq < 0.01 rad/s at " << t_below << " s (predicted " << (0.5 - 0.01) / decel
            << " s; stop at " << t_stop << " s), dq(5.2 s) " << plant.state().dq(0) << " rad/s, q " << plant.state().q(0)
            << " rad (predicted " << 0.5 * 0.5 / (2.0 * decel) << ")\n";
  EXPECT_NEAR(t_below, (0.5 - 0.01) / decel, 2e-3);
  EXPECT_LT(std::abs(plant.state().dq(0)), 1e-6);  // at rest 0.2 s after t_stop (decay 100/s below v_s)
  EXPECT_GE(min_dq, 0.0);                           // and it never turned back
  EXPECT_NEAR(plant.state().q(0), 0.5 * 0.5 / (2.0 * decel), 1e-3);
}

TEST(PlantFriction, PiDriveOvercomesTheFrictionAtSteadyState) {
  PlantConfig cfg;
  cfg.drive.kind = DriveKind::kVelocityPi;
  cfg.drive.pi_kp = Eigen::VectorXd::Constant(1, 300.0);
  cfg.drive.pi_ki = Eigen::VectorXd::Constant(1, 3000.0);
  cfg.drive.friction_viscous = Eigen::VectorXd::Constant(1, 1.5);
  cfg.drive.friction_coulomb = Eigen::VectorXd::Constant(1, 0.75);
  Plant plant(coaxial_pair(), cfg, coaxial_start(0.0));
  const Eigen::VectorXd cmd = Eigen::VectorXd::Constant(1, 0.2);
  for (int i = 0; i < 5000; ++i) plant.advance(1e-3, cmd);
  const double friction = 1.5 * 0.2 + 0.75 * std::tanh(0.2 / 1e-3);
  std::cout << "[ PI friction ] dq " << plant.state().dq(0) << ", drive torque " << plant.applied_torque()(0)
            << " N·m, friction at the command " << friction << " N·m\n";
  EXPECT_NEAR(plant.state().dq(0), 0.2, 1e-9);
  EXPECT_NEAR(plant.applied_torque()(0), friction, 1e-6);
}

TEST(PlantFriction, IdealVelocityDriveMovesAsWithoutAndReportsTheFrictionItOvercomes) {
  const PlantModel m = paper_planar_robot();
  const PlantState s0 = paper_moving_start(m);
  PlantConfig plain;
  plain.drive.kind = DriveKind::kVelocityIdeal;
  PlantConfig rough = plain;
  rough.drive.friction_viscous = Eigen::Vector3d(20.0, 10.0, 5.0);
  rough.drive.friction_coulomb = Eigen::Vector3d(3.0, 2.0, 1.0);
  rough.drive.friction_velocity_scale = 0.01;
  Plant a(m, plain, s0);
  Plant b(m, rough, s0);
  const Eigen::Vector3d cmd(0.03, -0.004, 0.01);
  for (int i = 0; i < 20; ++i) {
    a.advance(1e-3, cmd);
    b.advance(1e-3, cmd);
  }
  EXPECT_EQ(a.state().q, b.state().q);
  EXPECT_EQ(a.state().base_attitude.coeffs(), b.state().base_attitude.coeffs());
  Eigen::Vector3d friction;
  for (int i = 0; i < 3; ++i)
    friction(i) = rough.drive.friction_viscous(i) * cmd(i) + rough.drive.friction_coulomb(i) * std::tanh(cmd(i) / 0.01);
  EXPECT_LT((b.applied_torque() - a.applied_torque() - friction).norm(), 1e-12);
}

TEST(PlantFriction, BadFrictionIsRefused) {
  PlantState s0;
  s0.q = paper_q0();
  s0.dq = Eigen::Vector3d::Zero();
  const PlantModel m = paper_planar_robot();
  PlantConfig cfg;
  cfg.drive.friction_viscous = Eigen::Vector3d(1.0, -1.0, 0.0);
  EXPECT_THROW(Plant(m, cfg, s0), std::invalid_argument);
  cfg.drive.friction_viscous = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(Plant(m, cfg, s0), std::invalid_argument);
  cfg.drive.friction_viscous.resize(0);
  cfg.drive.friction_coulomb = Eigen::Vector3d(1.0, 1.0, 1.0);
  cfg.drive.friction_velocity_scale = 0.0;
  EXPECT_THROW(Plant(m, cfg, s0), std::invalid_argument);
}

}  // namespace
}  // namespace ff::sim::test
