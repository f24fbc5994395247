// FloatingBaseDynamics against the classical (non-spatial) reference of test_robots.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "ff/sim/dynamics/floating_base.hpp"
#include "test_robots.hpp"

namespace ff::sim::test {
namespace {

PlantState random_state(const PlantModel& m, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto n = static_cast<Eigen::Index>(m.joints.size());
  PlantState s;
  s.base_position = Eigen::Vector3d(u(gen), u(gen), u(gen)) * 3.0;
  s.base_attitude = Eigen::Quaterniond(Eigen::Vector4d(u(gen), u(gen), u(gen), u(gen))).normalized();
  s.base_velocity = Eigen::Vector3d(u(gen), u(gen), u(gen)) * 0.2;
  s.base_angular_velocity = Eigen::Vector3d(u(gen), u(gen), u(gen)) * 0.1;
  s.q.resize(n);
  s.dq.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    s.q(i) = 2.0 * u(gen);
    s.dq(i) = 0.5 * u(gen);
  }
  return s;
}

Eigen::VectorXd random_tau(Eigen::Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Eigen::VectorXd t(n);
  for (Eigen::Index i = 0; i < n; ++i) t(i) = u(gen);
  return t;
}

std::vector<PlantModel> all_robots() { return {paper_planar_robot(), seven_joint_arm(), dual_arm_tree()}; }

// State moved by eps along its time derivative (positions only change to first order).
PlantState moved(const PlantState& s, const PlantAcceleration& a, double eps) {
  PlantState t = s;
  t.base_position += eps * s.base_velocity;
  const Eigen::Quaterniond wq(0.0, s.base_angular_velocity.x(), s.base_angular_velocity.y(),
                              s.base_angular_velocity.z());
  t.base_attitude.coeffs() += eps * 0.5 * (wq * s.base_attitude).coeffs();
  t.base_attitude.normalize();
  t.base_velocity += eps * a.base_linear;
  t.base_angular_velocity += eps * a.base_angular;
  t.q += eps * s.dq;
  t.dq += eps * a.ddq;
  return t;
}

TEST(FloatingBase, AbaSatisfiesClassicalNewtonEuler) {
  double worst_wrench = 0.0;
  double worst_tau = 0.0;
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const PlantState s = random_state(m, seed);
      const Eigen::VectorXd tau = random_tau(dyn.joint_count(), seed + 100);
      const PlantAcceleration a = dyn.forward_dynamics(s, tau);
      Eigen::Matrix<double, 6, 1> wrench;
      Eigen::VectorXd tau_ne;
      classical_inverse_dynamics(m, s, a, wrench, tau_ne);
      worst_wrench = std::max(worst_wrench, wrench.norm());
      worst_tau = std::max(worst_tau, (tau_ne - tau).norm());
    }
  }
  std::cout << "[ NE check ] max |base wrench| " << worst_wrench << " N/Nm, max |tau_NE - tau| " << worst_tau
            << " Nm\n";
  RecordProperty("max_base_wrench", std::to_string(worst_wrench));
  EXPECT_LT(worst_wrench, 1e-9);
  EXPECT_LT(worst_tau, 1e-9);
}

TEST(FloatingBase, MomentumAndEnergyMatchClassical) {
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const PlantState s = random_state(m, seed);
      const Momentum h = dyn.momentum(s);
      const Momentum hc = classical_momentum(m, s);
      EXPECT_LT((h.linear - hc.linear).norm(), 1e-10 * (1.0 + hc.linear.norm())) << m.name;
      EXPECT_LT((h.angular - hc.angular).norm(), 1e-10 * (1.0 + hc.angular.norm())) << m.name;
      const double e = dyn.kinetic_energy(s);
      EXPECT_NEAR(e, classical_kinetic_energy(m, s), 1e-11 * e) << m.name;
    }
  }
}

TEST(FloatingBase, MomentumDerivativeIsZeroAndPowerBalances) {
  double worst_dh = 0.0;
  double worst_power = 0.0;
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const PlantState s = random_state(m, seed);
      const Eigen::VectorXd tau = random_tau(dyn.joint_count(), seed + 200);
      const PlantAcceleration a = dyn.forward_dynamics(s, tau);
      const double eps = 1e-5;
      const PlantState sp = moved(s, a, eps);
      const PlantState sm = moved(s, a, -eps);
      const Momentum hp = classical_momentum(m, sp);
      const Momentum hm = classical_momentum(m, sm);
      const double dh = ((hp.linear - hm.linear).norm() + (hp.angular - hm.angular).norm()) / (2 * eps);
      const double de = (classical_kinetic_energy(m, sp) - classical_kinetic_energy(m, sm)) / (2 * eps);
      const double power = tau.dot(s.dq);
      worst_dh = std::max(worst_dh, dh);
      worst_power = std::max(worst_power, std::abs(de - power));
    }
  }
  std::cout << "[ FD check ] max |dh/dt| " << worst_dh << ", max |dE/dt - tau.dq| " << worst_power << " W\n";
  EXPECT_LT(worst_dh, 1e-5);
  EXPECT_LT(worst_power, 1e-6);
}

TEST(FloatingBase, SetBaseTwistForMomentumHitsTarget) {
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    PlantState s = random_state(m, 7);
    Momentum target;
    target.linear = Eigen::Vector3d(10.0, -20.0, 5.0);
    target.angular = Eigen::Vector3d(-3.0, 40.0, 12.0);
    dyn.set_base_twist_for_momentum(s, target);
    const Momentum h = classical_momentum(m, s);
    EXPECT_LT((h.linear - target.linear).norm(), 1e-9) << m.name;
    EXPECT_LT((h.angular - target.angular).norm(), 1e-9) << m.name;
    dyn.set_base_twist_for_momentum(s, Momentum{});
    const Momentum h0 = dyn.momentum(s);
    EXPECT_LT(h0.linear.norm() + h0.angular.norm(), 1e-10) << m.name;
  }
}

TEST(FloatingBase, ReducedDynamicsIsSchurComplementOfMassMatrix) {
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    const Eigen::Index n = dyn.joint_count();
    const PlantState s = random_state(m, 3);
    Eigen::MatrixXd h_star;
    Eigen::VectorXd c_star;
    dyn.reduced_dynamics(s, h_star, c_star);
    const Eigen::MatrixXd mm = classical_mass_matrix(m, s);
    const Eigen::MatrixXd mbb = mm.topLeftCorner(6, 6);
    const Eigen::MatrixXd mbq = mm.topRightCorner(6, n);
    const Eigen::MatrixXd mqq = mm.bottomRightCorner(n, n);
    const Eigen::MatrixXd schur = mqq - mbq.transpose() * mbb.ldlt().solve(mbq);
    const double rel = (h_star - schur).norm() / schur.norm();
    std::cout << "[ H* check ] " << m.name << " |H* - Schur(M)|/|Schur| = " << rel << "\n";
    EXPECT_LT(rel, 1e-9) << m.name;
    // And the model it defines reproduces ABA for another torque.
    const Eigen::VectorXd tau = random_tau(n, 11);
    const Eigen::VectorXd ddq = dyn.forward_dynamics(s, tau).ddq;
    const Eigen::VectorXd ddq_r = h_star.ldlt().solve(tau - c_star);
    EXPECT_LT((ddq - ddq_r).norm(), 1e-9 * (1.0 + ddq.norm())) << m.name;
  }
}

TEST(FloatingBase, PlanarPaperRobotGeometry) {
  const PlantModel m = paper_planar_robot();
  const FloatingBaseDynamics dyn(m);
  PlantState s;
  s.q = paper_q0();
  s.dq = Eigen::Vector3d::Zero();
  const auto pts = dyn.skeleton_points(s);
  ASSERT_EQ(pts.size(), 4u);
  const double r = std::sqrt(0.5);
  EXPECT_LT((pts[0] - Eigen::Vector3d(1.75, 0, 0)).norm(), 1e-12);
  EXPECT_LT((pts[1] - Eigen::Vector3d(1.75 + 2.5 * r, 2.5 * r, 0)).norm(), 1e-12);
  EXPECT_LT((pts[2] - Eigen::Vector3d(1.75 + 5.0 * r, 0, 0)).norm(), 1e-12);
  // Link 3 points along +x at q0 (45 - 90 + 45 = 0); Σ_E is 2.5 m beyond joint 3.
  EXPECT_LT((pts[3] - Eigen::Vector3d(1.75 + 5.0 * r + 2.5, 0, 0)).norm(), 1e-12);
  const FramePose e = dyn.end_effector_pose(s);
  EXPECT_LT((e.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Merged link 3 + object: 105 kg.
  EXPECT_DOUBLE_EQ(m.joints[2].child.mass, 105.0);
}

TEST(FloatingBase, TwistsMatchFiniteDifferencesOfPoses) {
  for (const PlantModel& m : all_robots()) {
    const FloatingBaseDynamics dyn(m);
    const PlantState s = random_state(m, 5);
    PlantAcceleration zero;
    zero.ddq = Eigen::VectorXd::Zero(dyn.joint_count());
    const double eps = 1e-6;
    const PlantState sp = moved(s, zero, eps);
    const PlantState sm = moved(s, zero, -eps);
    Eigen::Vector3d v;
    Eigen::Vector3d w;
    dyn.end_effector_twist(s, v, w);
    const FramePose pp = dyn.end_effector_pose(sp);
    const FramePose pm = dyn.end_effector_pose(sm);
    const Eigen::Vector3d v_fd = (pp.position - pm.position) / (2 * eps);
    const Eigen::Matrix3d rdot = (pp.rotation - pm.rotation) / (2 * eps);
    const Eigen::Matrix3d wx = rdot * dyn.end_effector_pose(s).rotation.transpose();
    const Eigen::Vector3d w_fd(wx(2, 1), wx(0, 2), wx(1, 0));
    EXPECT_LT((v - v_fd).norm(), 1e-7) << m.name;
    EXPECT_LT((w - w_fd).norm(), 1e-7) << m.name;
    const Eigen::Vector3d vc_fd = (dyn.base_com_position(sp) - dyn.base_com_position(sm)) / (2 * eps);
    EXPECT_LT((dyn.base_com_velocity(s) - vc_fd).norm(), 1e-7) << m.name;
  }
}

TEST(FloatingBase, RejectsBadModelsAndStates) {
  PlantModel m = paper_planar_robot();
  m.joints[1].parent = 1;  // not before itself
  EXPECT_THROW(FloatingBaseDynamics{m}, std::invalid_argument);
  const FloatingBaseDynamics dyn(paper_planar_robot());
  PlantState s;
  s.q = Eigen::VectorXd::Zero(2);
  s.dq = Eigen::VectorXd::Zero(2);
  EXPECT_THROW((void)dyn.momentum(s), std::invalid_argument);
}

}  // namespace
}  // namespace ff::sim::test
